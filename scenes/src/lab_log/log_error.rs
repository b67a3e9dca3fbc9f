//! Why a lab log cannot be read: the file, the line and the column, and what to do.

use std::path::{Path, PathBuf};

/// A log that cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{}{}{}: {message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default(),
    column.as_ref().map(|c| format!(" column `{c}`")).unwrap_or_default())]
pub struct LogError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line, when the problem has one.
    pub line: Option<usize>,
    /// The column's short name, when the problem has one.
    pub column: Option<String>,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl LogError {
    /// A problem at `line` (1-based) and `column`.
    pub fn at(file: &Path, line: usize, column: Option<&str>, message: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            line: Some(line),
            column: column.map(str::to_string),
            message: message.into(),
        }
    }

    /// A problem with the whole file.
    pub fn file(file: &Path, message: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            line: None,
            column: None,
            message: message.into(),
        }
    }

    /// The file could not be read.
    pub fn io(file: &Path, e: std::io::Error) -> Self {
        Self::file(file, format!("cannot read: {e}"))
    }
}

/// Checks a header row: the format's separator `sep` (the format named `format` in the
/// message), and each column named once. `line` is its line (from 1).
pub fn check_header(
    path: &Path,
    line: usize,
    raw: &str,
    names: &[&str],
    sep: char,
    format: &str,
) -> Result<(), LogError> {
    if names.len() == 1 {
        for (other, what) in [(',', "commas"), (';', "semicolons"), ('\t', "tabs")] {
            if other != sep && raw.contains(other) {
                return Err(LogError::at(
                    path,
                    line,
                    None,
                    format!("fields are separated by {what}; {format} separates them by `{sep}`"),
                ));
            }
        }
    }
    let twice = names
        .iter()
        .enumerate()
        .find(|(i, n)| !n.is_empty() && names[..*i].contains(n));
    if let Some((i, name)) = twice {
        let first = names.iter().position(|n| n == name).unwrap_or(0);
        return Err(LogError::at(
            path,
            line,
            Some(name),
            format!(
                "appears twice in the header (fields {} and {}): each column once",
                first + 1,
                i + 1
            ),
        ));
    }
    Ok(())
}

/// The longest gap between two samples of a log (s): lab logs sample every few tens of
/// milliseconds; a longer gap is a corrupt timestamp, which would stretch the replay.
pub const MAX_SAMPLE_GAP_S: f64 = 5.0;

/// Checks a sample's time `t` (s) against the one before, `last`, in column `t` of
/// `line`: in order, and at most [`MAX_SAMPLE_GAP_S`] later (`hint` ends that message).
pub fn check_sample_time(path: &Path, line: usize, last: Option<f64>, t: f64, hint: &str) -> Result<(), LogError> {
    let Some(last) = last else { return Ok(()) };
    if t < last {
        return Err(LogError::at(
            path,
            line,
            Some("t"),
            "time goes backwards: rows must be in time order",
        ));
    }
    if t - last > MAX_SAMPLE_GAP_S {
        return Err(LogError::at(
            path,
            line,
            Some("t"),
            format!(
                "{:.3} s after the row before, more than {MAX_SAMPLE_GAP_S} s: a corrupt timestamp?{hint}",
                t - last
            ),
        ));
    }
    Ok(())
}
