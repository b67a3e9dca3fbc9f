//! A run's CSV logs read back by the one reader (`omni_logs::csv_table`), under this
//! version's headers, with times as the MCAP file keeps them (nanoseconds).

use crate::error::ExportError;
pub use omni_logs::csv_table::{CsvError, CsvRow, CsvTable, HeaderRule};
use std::path::Path;

/// Reads the log at `path`, which this version wrote under `header`.
pub fn read(path: &Path, header: &str) -> Result<CsvTable, ExportError> {
    Ok(CsvTable::read(path, HeaderRule::Exactly(header))?)
}

/// Reads an `agents.csv` (any controller's own columns).
pub fn read_agents(path: &Path) -> Result<CsvTable, ExportError> {
    Ok(CsvTable::read(path, HeaderRule::Agents)?)
}

/// The time in `column` of `row` (s, at least 0) as nanoseconds.
pub fn time_ns(row: &CsvRow<'_>, column: &str) -> Result<u64, ExportError> {
    let t = row.number(column)?;
    if !(0.0..=crate::MAX_TIME_S).contains(&t) {
        let text = row.text(column)?;
        return Err(row
            .error(column, format!("{text} s is outside 0 to {:e} s", crate::MAX_TIME_S))
            .into());
    }
    Ok(crate::nanos(t))
}
