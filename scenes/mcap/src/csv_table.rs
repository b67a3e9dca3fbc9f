//! One of a run's CSV logs read back: its header checked against this version's, every
//! row's fields counted, and each value parsed with an error naming file, line and column.

use crate::error::ExportError;
use std::path::{Path, PathBuf};

/// A CSV log's rows, split into fields: the text once, each field a span of it.
#[derive(Debug)]
pub struct CsvTable {
    path: PathBuf,
    columns: Vec<String>,
    text: String,
    /// Each row's line number and the index of its first field in `spans`.
    rows: Vec<(usize, usize)>,
    /// Byte ranges of every field, row after row (`columns.len()` a row).
    spans: Vec<(u32, u32)>,
}

/// One row of a [`CsvTable`], with its line number for errors.
#[derive(Clone, Copy, Debug)]
pub struct CsvRow<'a> {
    table: &'a CsvTable,
    line: usize,
    fields: &'a [(u32, u32)],
}

/// The largest log exported (bytes): a day of four robots at full fidelity is well below.
pub const MAX_CSV_BYTES: u64 = 4 << 30;

impl CsvTable {
    /// Reads `path`, which must start with `header` (this version's) and end with a line
    /// end (a file cut short mid-row is refused).
    pub fn read(path: &Path, header: &str) -> Result<Self, ExportError> {
        Self::read_checked(path, &|found| found == header, header)
    }

    /// Reads an `agents.csv`: the common columns of every controller's and, between them,
    /// the controller's own (letters, digits and `_`).
    pub fn read_agents(path: &Path) -> Result<Self, ExportError> {
        use omni_logs::agent_log::{AGENTS_HEAD, AGENTS_TAIL};
        let fits = |found: &str| {
            let Some(own) = found
                .strip_prefix(AGENTS_HEAD)
                .and_then(|rest| rest.strip_suffix(AGENTS_TAIL))
            else {
                return false;
            };
            own == ","
                || own
                    .strip_prefix(',')
                    .and_then(|o| o.strip_suffix(','))
                    .is_some_and(|o| {
                        o.split(',')
                            .all(|c| !c.is_empty() && c.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_'))
                    })
        };
        Self::read_checked(
            path,
            &fits,
            &format!("{AGENTS_HEAD},<the controller's columns>,{AGENTS_TAIL}"),
        )
    }

    /// The columns of its header.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    fn read_checked(path: &Path, fits: &dyn Fn(&str) -> bool, expected: &str) -> Result<Self, ExportError> {
        let bytes = omni_logs::files::read_bytes_capped(path, MAX_CSV_BYTES).map_err(|source| ExportError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ExportError::Truncated {
            path: path.to_path_buf(),
            why: format!("byte {} is not UTF-8 text", e.utf8_error().valid_up_to()),
        })?;
        if !text.is_empty() && !text.ends_with('\n') {
            return Err(ExportError::Truncated {
                path: path.to_path_buf(),
                why: format!("its last line ({}) has no line end", text.lines().count()),
            });
        }
        // Split at '\n' only: a '\r' stays in its field and is refused there, so the spans
        // below stay byte-exact.
        let body = text.strip_suffix('\n').unwrap_or(&text);
        let mut lines = body.split('\n').take_while(|_| !text.is_empty());
        let found = lines.next().unwrap_or("");
        if !fits(found) {
            return Err(ExportError::Header {
                path: path.to_path_buf(),
                found: found.to_string(),
                expected: expected.to_string(),
            });
        }
        let columns: Vec<String> = found.split(',').map(str::to_string).collect();
        if text.len() > u32::MAX as usize {
            return Err(ExportError::Truncated {
                path: path.to_path_buf(),
                why: "larger than 4 GiB, more than a run's log holds".into(),
            });
        }
        let mut rows = Vec::new();
        let mut spans = Vec::new();
        let mut start = found.len() + 1;
        for (i, line) in lines.enumerate() {
            let first = spans.len();
            let mut at = start;
            for field in line.split(',') {
                spans.push((at as u32, (at + field.len()) as u32));
                at += field.len() + 1;
            }
            if spans.len() - first != columns.len() {
                return Err(ExportError::Csv {
                    path: path.to_path_buf(),
                    line: i + 2,
                    column: String::new(),
                    why: format!("{} fields where the header has {}", spans.len() - first, columns.len()),
                });
            }
            rows.push((i + 2, first));
            start += line.len() + 1;
        }
        Ok(Self {
            path: path.to_path_buf(),
            columns,
            text,
            rows,
            spans,
        })
    }

    /// The rows in file order.
    pub fn rows(&self) -> impl Iterator<Item = CsvRow<'_>> {
        let n = self.columns.len();
        self.rows.iter().map(move |&(line, first)| CsvRow {
            table: self,
            line,
            fields: &self.spans[first..first + n],
        })
    }

    /// The file read.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl<'a> CsvRow<'a> {
    fn index(&self, column: &str) -> usize {
        self.table.columns.iter().position(|c| c == column).unwrap_or_else(|| {
            panic!(
                "column `{column}` is not in the header of {}",
                self.table.path.display()
            )
        })
    }

    /// The error for `column` of this row.
    pub fn error(&self, column: &str, why: impl Into<String>) -> ExportError {
        ExportError::Csv {
            path: self.table.path.clone(),
            line: self.line,
            column: column.to_string(),
            why: why.into(),
        }
    }

    /// The text in `column`.
    pub fn text(&self, column: &str) -> &'a str {
        let (a, b) = self.fields[self.index(column)];
        &self.table.text[a as usize..b as usize]
    }

    /// A finite number in `column`.
    pub fn number(&self, column: &str) -> Result<f64, ExportError> {
        self.maybe_number(column)?
            .ok_or_else(|| self.error(column, "empty where a number belongs"))
    }

    /// A finite number in `column`, `None` when empty.
    pub fn maybe_number(&self, column: &str) -> Result<Option<f64>, ExportError> {
        let text = self.text(column);
        if text.is_empty() {
            return Ok(None);
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            Ok(_) => Err(self.error(column, format!("`{text}` is not a finite number"))),
            Err(_) => Err(self.error(column, format!("`{text}` is not a number"))),
        }
    }

    /// A whole number in `column`.
    pub fn count(&self, column: &str) -> Result<u64, ExportError> {
        let text = self.text(column);
        text.parse::<u64>()
            .map_err(|_| self.error(column, format!("`{text}` is not a whole number")))
    }

    /// A time in `column` (s, at least 0) as nanoseconds.
    pub fn time_ns(&self, column: &str) -> Result<u64, ExportError> {
        let t = self.number(column)?;
        if !(0.0..=crate::MAX_TIME_S).contains(&t) {
            let text = self.text(column);
            return Err(self.error(column, format!("{text} s is outside 0 to {:e} s", crate::MAX_TIME_S)));
        }
        Ok(crate::nanos(t))
    }
}
