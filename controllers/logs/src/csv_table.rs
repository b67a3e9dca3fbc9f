//! The one CSV reader of the logs read back (the `csv` crate's): the header checked by the
//! rule its file needs, every row's fields counted, each value parsed with an error naming
//! file, line and column.
//!
//! The rules, said once: a log this version writes ([`HeaderRule::Exactly`],
//! [`HeaderRule::Agents`]) must have its header and end in a line end, as a finished run
//! leaves it; a log from elsewhere ([`HeaderRule::Naming`]) needs only the columns read,
//! in any order, and may end without a line end. Either way every row has the header's
//! fields, and blank lines are skipped. A field in double quotes may hold commas.

use std::path::{Path, PathBuf};

/// The largest log read (bytes): a day of four robots at full fidelity is well below.
pub const MAX_CSV_BYTES: u64 = 4 << 30;

/// What the first line of a log must be.
#[derive(Clone, Copy, Debug)]
pub enum HeaderRule<'a> {
    /// Exactly this header: a log of this version.
    Exactly(&'a str),
    /// An `agents.csv`: the common columns of every controller's and, between them, the
    /// controller's own (letters, digits and `_`).
    Agents,
    /// At least these columns, in any order, others beside them: a log this version need
    /// not have written.
    Naming(&'a [&'a str]),
}

/// Why a log cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// Not readable.
    #[error("{path}: {source}")]
    Read {
        /// The log.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Its header does not fit the rule.
    #[error("{path}: header `{found}` is not `{expected}`")]
    Header {
        /// The log.
        path: PathBuf,
        /// Its first line.
        found: String,
        /// What the rule asks for.
        expected: String,
    },
    /// A column the rule needs is not in the header.
    #[error("{path}:1: column `{column}`: missing from the header, which needs columns {needed}")]
    MissingColumn {
        /// The log.
        path: PathBuf,
        /// The first column missing, in the rule's order.
        column: String,
        /// Every column the rule needs.
        needed: String,
    },
    /// Cut short, or not text.
    #[error("{path}: truncated: {why}")]
    Truncated {
        /// The log.
        path: PathBuf,
        /// What shows it.
        why: String,
    },
    /// A row with more or fewer fields than the header.
    #[error("{path}:{line}: {found} fields where the header has {expected}")]
    Fields {
        /// The log.
        path: PathBuf,
        /// Line (from 1).
        line: usize,
        /// Fields in the row.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A row or value that is not what its column holds.
    #[error("{path}:{line}: column `{column}`: {why}")]
    Field {
        /// The log.
        path: PathBuf,
        /// Line (from 1).
        line: usize,
        /// Column name (empty for the row as a whole).
        column: String,
        /// What is wrong.
        why: String,
    },
}

/// A log's rows, each with its line number.
#[derive(Debug)]
pub struct CsvTable {
    path: PathBuf,
    columns: Vec<String>,
    rows: Vec<(usize, csv::StringRecord)>,
}

/// One row of a [`CsvTable`], with its line number for errors.
#[derive(Clone, Copy, Debug)]
pub struct CsvRow<'a> {
    table: &'a CsvTable,
    line: usize,
    record: &'a csv::StringRecord,
}

impl CsvTable {
    /// Reads `path` under `rule`.
    pub fn read(path: &Path, rule: HeaderRule) -> Result<Self, CsvError> {
        let bytes = crate::files::read_bytes_capped(path, MAX_CSV_BYTES).map_err(|source| CsvError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| CsvError::Truncated {
            path: path.to_path_buf(),
            why: format!("byte {} is not UTF-8 text", e.utf8_error().valid_up_to()),
        })?;
        Self::parse(path, &text, rule)
    }

    /// Parses `text`, read from `path`, under `rule`.
    pub fn parse(path: &Path, text: &str, rule: HeaderRule) -> Result<Self, CsvError> {
        let own = !matches!(rule, HeaderRule::Naming(_));
        if own && !text.is_empty() && !text.ends_with('\n') {
            return Err(CsvError::Truncated {
                path: path.to_path_buf(),
                why: format!("its last line ({}) has no line end", text.lines().count()),
            });
        }
        let found = text.split('\n').next().unwrap_or("");
        if let HeaderRule::Naming(names) = rule
            && let Some(column) = names.iter().find(|n| !found.split(',').any(|h| h == **n))
        {
            return Err(CsvError::MissingColumn {
                path: path.to_path_buf(),
                column: column.to_string(),
                needed: names.join(", "),
            });
        }
        if !fits(rule, found) {
            return Err(CsvError::Header {
                path: path.to_path_buf(),
                found: found.to_string(),
                expected: expected(rule),
            });
        }
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .terminator(csv::Terminator::Any(b'\n'))
            .from_reader(text.as_bytes());
        let columns: Vec<String> = match reader.headers() {
            Ok(h) => h.iter().map(str::to_string).collect(),
            Err(e) => return Err(field_error(path, 1, String::new(), e.to_string())),
        };
        // Lines from the record's byte offset (which can sit before the blank lines the
        // reader skips): the reader's own line count leaves those out.
        let bytes = text.as_bytes();
        let mut cursor = (0usize, 1usize);
        let mut line_at = |mut byte: usize| {
            while bytes.get(byte) == Some(&b'\n') {
                byte += 1;
            }
            let (at, line) = cursor;
            let line = line + bytes[at.min(byte)..byte].iter().filter(|b| **b == b'\n').count();
            cursor = (byte, line);
            line
        };
        let mut rows = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| line_at(p.byte() as usize));
                field_error(path, line, String::new(), e.to_string())
            })?;
            let line = record.position().map_or(0, |p| line_at(p.byte() as usize));
            if record.len() != columns.len() {
                return Err(CsvError::Fields {
                    path: path.to_path_buf(),
                    line,
                    found: record.len(),
                    expected: columns.len(),
                });
            }
            rows.push((line, record));
        }
        Ok(Self {
            path: path.to_path_buf(),
            columns,
            rows,
        })
    }

    /// The columns of its header.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The rows in file order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = CsvRow<'_>> + DoubleEndedIterator {
        self.rows.iter().map(move |(line, record)| CsvRow {
            table: self,
            line: *line,
            record,
        })
    }

    /// The file read.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

fn field_error(path: &Path, line: usize, column: String, why: String) -> CsvError {
    CsvError::Field {
        path: path.to_path_buf(),
        line,
        column,
        why,
    }
}

fn fits(rule: HeaderRule, found: &str) -> bool {
    use crate::agent_log::{AGENTS_HEAD, AGENTS_TAIL};
    match rule {
        HeaderRule::Exactly(h) => found == h,
        HeaderRule::Agents => {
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
        }
        // Each named column is checked, and named when missing, before the header is.
        HeaderRule::Naming(_) => true,
    }
}

fn expected(rule: HeaderRule) -> String {
    use crate::agent_log::{AGENTS_HEAD, AGENTS_TAIL};
    match rule {
        HeaderRule::Exactly(h) => h.to_string(),
        HeaderRule::Agents => format!("{AGENTS_HEAD},<the controller's columns>,{AGENTS_TAIL}"),
        HeaderRule::Naming(names) => format!("columns {}", names.join(", ")),
    }
}

impl<'a> CsvRow<'a> {
    /// Its line (from 1).
    pub fn line(&self) -> usize {
        self.line
    }

    fn index(&self, column: &str) -> Option<usize> {
        self.table.columns.iter().position(|c| c == column)
    }

    /// The error for `column` of this row.
    pub fn error(&self, column: &str, why: impl Into<String>) -> CsvError {
        field_error(&self.table.path, self.line, column.to_string(), why.into())
    }

    /// The text in `column`; the error names a column the header lacks.
    pub fn text(&self, column: &str) -> Result<&'a str, CsvError> {
        self.index(column)
            .and_then(|i| self.record.get(i))
            .ok_or_else(|| self.error(column, "not in the header"))
    }

    /// A finite number in `column`.
    pub fn number(&self, column: &str) -> Result<f64, CsvError> {
        self.maybe_number(column)?
            .ok_or_else(|| self.error(column, "empty where a number belongs"))
    }

    /// A finite number in `column`, `None` when empty.
    pub fn maybe_number(&self, column: &str) -> Result<Option<f64>, CsvError> {
        let text = self.text(column)?;
        if text.is_empty() {
            return Ok(None);
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(self.error(column, format!("`{text}` is not a finite number"))),
        }
    }

    /// A whole number in `column`.
    pub fn count(&self, column: &str) -> Result<u64, CsvError> {
        let text = self.text(column)?;
        text.parse::<u64>()
            .map_err(|_| self.error(column, format!("`{text}` is not a whole number")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str, rule: HeaderRule) -> Result<CsvTable, CsvError> {
        CsvTable::parse(Path::new("log.csv"), text, rule)
    }

    #[test]
    fn an_own_log_needs_its_header_and_its_last_line_end() {
        let t = parse("t,x\n0,1.5\n\n0.1,2\n", HeaderRule::Exactly("t,x")).unwrap();
        assert_eq!(t.columns(), ["t", "x"]);
        assert_eq!(t.path(), Path::new("log.csv"));
        let rows: Vec<_> = t.rows().map(|r| (r.line(), r.number("x").unwrap())).collect();
        assert_eq!(rows, [(2, 1.5), (4, 2.0)], "blank lines skipped, lines counted");
        let e = parse("t,x\n0,1", HeaderRule::Exactly("t,x")).unwrap_err().to_string();
        assert!(e.contains("truncated") && e.contains("no line end"), "{e}");
        let e = parse("t,y\n0,1\n", HeaderRule::Exactly("t,x")).unwrap_err().to_string();
        assert!(e.contains("header `t,y` is not `t,x`"), "{e}");
    }

    #[test]
    fn every_row_has_the_header_s_fields_and_values_are_named_where_wrong() {
        let e = parse("t,x\n0,1\n0.1\n", HeaderRule::Exactly("t,x"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("log.csv:3") && e.contains("1 fields where the header has 2"),
            "{e}"
        );
        let t = parse("t,x,n\n0,inf,x\n", HeaderRule::Exactly("t,x,n")).unwrap();
        let r = t.rows().next().unwrap();
        assert!(
            r.number("x")
                .unwrap_err()
                .to_string()
                .contains("`inf` is not a finite number")
        );
        assert!(r.count("n").unwrap_err().to_string().contains("log.csv:2: column `n`"));
        assert!(r.text("z").unwrap_err().to_string().contains("not in the header"));
        assert_eq!(r.maybe_number("t").unwrap(), Some(0.0));
    }

    #[test]
    fn a_quoted_field_keeps_its_commas() {
        let t = parse("t,detail\n0,\"area [0, 1] mu 0.2\"\n", HeaderRule::Exactly("t,detail")).unwrap();
        assert_eq!(t.rows().next().unwrap().text("detail").unwrap(), "area [0, 1] mu 0.2");
    }

    #[test]
    fn a_foreign_log_needs_only_the_columns_read_in_any_order() {
        let t = parse("x,extra,t\n1,a,0", HeaderRule::Naming(&["t", "x"])).unwrap();
        assert_eq!(t.rows().next().unwrap().number("t").unwrap(), 0.0);
        let e = parse("x,extra\n1,a\n", HeaderRule::Naming(&["t", "x"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("columns t, x"), "{e}");
    }

    #[test]
    fn an_agents_log_takes_any_controller_s_own_columns() {
        use crate::agent_log::{AGENTS_HEAD, AGENTS_TAIL};
        for own in [",", ",gain_k,x2,"] {
            let head = format!("{AGENTS_HEAD}{own}{AGENTS_TAIL}");
            assert!(parse(&format!("{head}\n"), HeaderRule::Agents).is_ok(), "{head}");
        }
        let bad = format!("{AGENTS_HEAD},a b,{AGENTS_TAIL}\n");
        assert!(matches!(parse(&bad, HeaderRule::Agents), Err(CsvError::Header { .. })));
    }
}
