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

/// Checks a header row: the format's separator (`sep`, named `sep_name` in the message,
/// the format `format`), and each column named once. `line` is its line (from 1).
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
