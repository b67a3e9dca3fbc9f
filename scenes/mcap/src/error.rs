//! Why a run folder could not become `run.mcap`, each naming the file (and line, column or
//! field) and what to do.

use std::path::PathBuf;

/// An export that failed; nothing was written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The folder holds no run.
    #[error("{dir}: not a run folder: no summary.json (`omnitwin run` writes one; a sweep's runs are under runs/)")]
    NotARun {
        /// The folder given.
        dir: PathBuf,
    },
    /// A file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A log whose header is not this version's.
    #[error(
        "{path}: header `{found}` is not this version's `{expected}`: the run was written by another omnitwin version; run its scene again with this one"
    )]
    Header {
        /// The log.
        path: PathBuf,
        /// Its first line.
        found: String,
        /// This version's header.
        expected: String,
    },
    /// A log cut short.
    #[error("{path}: truncated: {why}; run the scene again (the run that wrote it did not finish)")]
    Truncated {
        /// The log.
        path: PathBuf,
        /// What shows it.
        why: String,
    },
    /// A value in a log that is not what its column holds.
    #[error("{path}:{line}: column `{column}`: {why}")]
    Csv {
        /// The log.
        path: PathBuf,
        /// Line (from 1).
        line: usize,
        /// Column name (empty for the row as a whole).
        column: String,
        /// What is wrong.
        why: String,
    },
    /// `summary.json` lacking what the export needs.
    #[error("{path}: field `{field}`: {why}")]
    Summary {
        /// The summary.
        path: PathBuf,
        /// The field.
        field: &'static str,
        /// What is wrong, with the fix.
        why: String,
    },
    /// The MCAP file could not be written.
    #[error("{path}: {why}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
}

impl From<omni_logs::csv_table::CsvError> for ExportError {
    fn from(e: omni_logs::csv_table::CsvError) -> Self {
        use omni_logs::csv_table::CsvError;
        match e {
            CsvError::Read { path, source } => Self::Read { path, source },
            CsvError::Header { path, found, expected } => Self::Header { path, found, expected },
            CsvError::Truncated { path, why } => Self::Truncated { path, why },
            CsvError::MissingColumn { path, column, needed } => Self::Csv {
                path,
                line: 1,
                column,
                why: format!("missing from the header, which needs columns {needed}"),
            },
            CsvError::Fields {
                path,
                line,
                found,
                expected,
            } => Self::Csv {
                path,
                line,
                column: String::new(),
                why: format!("{found} fields where the header has {expected}"),
            },
            CsvError::Field {
                path,
                line,
                column,
                why,
            } => Self::Csv {
                path,
                line,
                column,
                why,
            },
        }
    }
}
