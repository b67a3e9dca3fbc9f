//! A small, fast CSV row writer: shortest round-trip floats (ryu), no allocation per row.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `<name>.partial` and renames it to `<name>` on [`CsvWriter::finish`], so a
/// crashed or interrupted run never leaves a truncated file under the final name.
pub struct CsvWriter {
    out: BufWriter<File>,
    partial: PathBuf,
    path: PathBuf,
    first: bool,
    float: ryu::Buffer,
    int: itoa::Buffer,
}

impl std::fmt::Debug for CsvWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvWriter").field("path", &self.path).finish()
    }
}

impl CsvWriter {
    /// Creates the file with its header line.
    pub fn create(path: &Path, header: &str) -> io::Result<Self> {
        let partial = path.with_extension("csv.partial");
        let mut out = BufWriter::with_capacity(1 << 16, File::create(&partial)?);
        out.write_all(header.as_bytes())?;
        out.write_all(b"\n")?;
        Ok(Self {
            out,
            partial,
            path: path.to_path_buf(),
            first: true,
            float: ryu::Buffer::new(),
            int: itoa::Buffer::new(),
        })
    }

    fn sep(&mut self) -> io::Result<()> {
        if !self.first {
            self.out.write_all(b",")?;
        }
        self.first = false;
        Ok(())
    }

    /// A float field (shortest representation that reads back exactly).
    pub fn f(&mut self, v: f64) -> io::Result<()> {
        self.sep()?;
        if v.is_finite() {
            self.out.write_all(self.float.format_finite(v).as_bytes())
        } else {
            write!(self.out, "{v}")
        }
    }

    /// A time field with fixed microsecond resolution.
    pub fn t(&mut self, v: f64) -> io::Result<()> {
        self.sep()?;
        write!(self.out, "{v:.6}")
    }

    /// An integer field.
    pub fn u(&mut self, v: u64) -> io::Result<()> {
        self.sep()?;
        self.out.write_all(self.int.format(v).as_bytes())
    }

    /// A text field (must not contain commas or quotes).
    pub fn s(&mut self, v: &str) -> io::Result<()> {
        self.sep()?;
        self.out.write_all(v.as_bytes())
    }

    /// An empty field.
    pub fn empty(&mut self) -> io::Result<()> {
        self.sep()
    }

    /// Ends the row.
    pub fn end(&mut self) -> io::Result<()> {
        self.first = true;
        self.out.write_all(b"\n")
    }

    /// Flushes and moves the file to its final name.
    pub fn finish(mut self) -> io::Result<PathBuf> {
        self.out.flush()?;
        drop(self.out);
        std::fs::rename(&self.partial, &self.path)?;
        Ok(self.path)
    }
}
