//! A small, fast CSV row writer. Numbers are written in fixed point with at most six
//! decimals (1 um, 1 urad, 1 us), trailing zeros trimmed: exact, deterministic, and several
//! times faster than shortest-round-trip float formatting, which dominated run time.

use crate::files::PartialFile;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes a temporary file of its own and renames it to its final name on
/// [`CsvWriter::finish`], so a crashed or interrupted run never leaves a truncated file
/// under the final name; dropped unfinished (an error, a panic) it removes the file.
pub struct CsvWriter {
    out: BufWriter<File>,
    file: PartialFile,
    line: Vec<u8>,
}

impl std::fmt::Debug for CsvWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvWriter").field("path", &self.file.path()).finish()
    }
}

/// Appends `v` with at most six decimals to `buf`; non-finite and huge values (above
/// 9e9) in exponent form, short (`1e308`, never its 309 digits).
pub fn push_number(buf: &mut Vec<u8>, v: f64) {
    let scaled = v * 1e6;
    if scaled.is_nan() || scaled.abs() >= 9.0e15 {
        buf.extend_from_slice(format!("{v:e}").as_bytes());
        return;
    }
    // Round half away from zero without a libm call (this is the hot loop of logging).
    let n = if scaled >= 0.0 {
        (scaled + 0.5) as i64
    } else {
        (scaled - 0.5) as i64
    };

    if n < 0 {
        buf.push(b'-');
    }
    let m = n.unsigned_abs();
    buf.extend_from_slice(itoa::Buffer::new().format(m / 1_000_000).as_bytes());
    let mut frac = m % 1_000_000;
    if frac == 0 {
        return;
    }
    let mut digits = [b'0'; 6];
    for d in digits.iter_mut().rev() {
        *d = b'0' + (frac % 10) as u8;
        frac /= 10;
    }
    let keep = 6 - digits.iter().rev().take_while(|&&d| d == b'0').count();
    buf.push(b'.');
    buf.extend_from_slice(&digits[..keep]);
}

impl CsvWriter {
    /// Creates the file with its header line.
    pub fn create(path: &Path, header: &str) -> io::Result<Self> {
        let file = PartialFile::new(path);
        let mut out = BufWriter::with_capacity(1 << 16, File::create(file.partial())?);
        out.write_all(header.as_bytes())?;
        out.write_all(b"\n")?;
        Ok(Self {
            out,
            file,
            line: Vec::with_capacity(512),
        })
    }

    fn sep(&mut self) {
        if !self.line.is_empty() {
            self.line.push(b',');
        }
    }

    /// A number field.
    pub fn f(&mut self, v: f64) {
        self.sep();
        push_number(&mut self.line, v);
    }

    /// An integer field.
    pub fn u(&mut self, v: u64) {
        self.sep();
        self.line.extend_from_slice(itoa::Buffer::new().format(v).as_bytes());
    }

    /// A text field (must not contain commas or quotes).
    pub fn s(&mut self, v: &str) {
        self.sep();
        self.line.extend_from_slice(v.as_bytes());
    }

    /// Any text as one field, in double quotes (quotes doubled) when it holds a comma, a
    /// quote or a line end (RFC 4180), so that it reads back unaltered.
    pub fn text(&mut self, v: &str) {
        self.sep();
        if v.contains([',', '"', '\n', '\r']) {
            self.line.push(b'"');
            self.line.extend_from_slice(v.replace('"', "\"\"").as_bytes());
            self.line.push(b'"');
        } else {
            self.line.extend_from_slice(v.as_bytes());
        }
    }

    /// An empty field.
    pub fn empty(&mut self) {
        self.line.push(b',');
    }

    /// Ends the row and hands it to the file.
    pub fn end(&mut self) -> io::Result<()> {
        self.line.push(b'\n');
        let r = self.out.write_all(&self.line);
        self.line.clear();
        r
    }

    /// Flushes and moves the file to its final name.
    pub fn finish(mut self) -> io::Result<PathBuf> {
        self.out.flush()?;
        drop(self.out);
        self.file.commit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn show(v: f64) -> String {
        let mut b = Vec::new();
        push_number(&mut b, v);
        String::from_utf8(b).unwrap()
    }

    #[test]
    fn each_field_kind_is_written_as_it_reads() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.csv");
        let mut w = CsvWriter::create(&path, "t,name,gap,n").unwrap();
        w.f(0.25);
        w.s("start");
        w.empty();
        w.u(7);
        w.end().unwrap();
        w.finish().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "t,name,gap,n\n0.25,start,,7\n");
    }

    #[test]
    fn text_with_commas_and_quotes_reads_back_unaltered() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("faults.csv");
        let details = ["area [0.0, 1.0, 2.0, 3.0] mu 0.2", "a \"quoted\" word", "plain", ""];
        let mut w = CsvWriter::create(&path, "index,detail").unwrap();
        for (i, d) in details.iter().enumerate() {
            w.u(i as u64);
            w.text(d);
            w.end().unwrap();
        }
        w.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("0,\"area [0.0, 1.0, 2.0, 3.0] mu 0.2\"\n"), "{text}");
        assert!(text.contains("2,plain\n"), "unquoted when it needs none: {text}");
        let table =
            crate::csv_table::CsvTable::read(&path, crate::csv_table::HeaderRule::Exactly("index,detail")).unwrap();
        let read: Vec<&str> = table.rows().map(|r| r.text("detail").unwrap()).collect();
        assert_eq!(read, details);
    }

    #[test]
    fn fixed_point_with_trimmed_zeros() {
        assert_eq!(show(0.0), "0");
        assert_eq!(show(-0.0), "0");
        assert_eq!(show(1.5), "1.5");
        assert_eq!(show(-2.25), "-2.25");
        assert_eq!(show(0.07), "0.07");
        assert_eq!(show(0.30000000000000004), "0.3");
        assert_eq!(show(1e-7), "0");
        assert_eq!(show(-1.2345678), "-1.234568");
        assert_eq!(show(12345.000001), "12345.000001");
        assert_eq!(show(f64::INFINITY), "inf");
        // Regression: a pose at 1e308 filled agents.csv with 309-digit cells.
        assert_eq!(show(1e20), "1e20");
        assert_eq!(show(-1e308), "-1e308");
        assert_eq!(show(f64::NAN), "NaN");
    }
}
