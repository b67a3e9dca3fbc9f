//! Scene errors that name the file, line, column and field, and say how to fix it.

use std::path::PathBuf;

/// A scene file that cannot be used, with where and why.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read the scene file: {source}")]
    Read {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is read but something in it is wrong.
    #[error("{}:{line}:{column}: {}{message}", file.display(), field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
    Invalid {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Path of the field, e.g. `robots[2].start` (array indices from 1), if known.
        field: Option<String>,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A `--set` that cannot be applied to the file.
    #[error("{}: {source}", file.display())]
    Override {
        /// The file.
        file: PathBuf,
        /// Which `--set` and why.
        source: super::scene_override::OverrideError,
    },
    /// The file with its `--set` changes applied is wrong (lines would point into the
    /// changed text, so only the field is named).
    #[error("{} with {sets}: {}{message}", file.display(), field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
    Overridden {
        /// The file.
        file: PathBuf,
        /// The changes, as given.
        sets: String,
        /// Path of the field, if known.
        field: Option<String>,
        /// What is wrong and how to fix it.
        message: String,
    },
}

impl SceneError {
    /// The field path named by the error, if any.
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Invalid { field, .. } | Self::Overridden { field, .. } => field.as_deref(),
            Self::Read { .. } | Self::Override { .. } => None,
        }
    }

    /// The 1-based line of the error (0 if the file could not be read).
    pub fn line(&self) -> usize {
        match self {
            Self::Invalid { line, .. } => *line,
            Self::Read { .. } | Self::Override { .. } | Self::Overridden { .. } => 0,
        }
    }
}

/// 1-based line and column of byte `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(offset, |nl| offset - nl - 1) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_from_one() {
        let t = "a = 1\nbb = 2\n";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, 6), (2, 1));
        assert_eq!(line_column(t, 9), (2, 4));
    }
}
