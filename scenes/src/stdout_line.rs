//! A command's lines on standard output that outlive their reader: piped into `head`,
//! the command stops printing when the pipe closes and goes on with its work (its files
//! are still written whole), where `println!` would panic on the broken pipe.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once standard output refused a line: later lines are not tried.
static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `line` and a newline to standard output, quietly dropping it (and every later
/// one) once the reader has gone.
pub fn write_line(line: std::fmt::Arguments<'_>) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if writeln!(out, "{line}").and_then(|()| out.flush()).is_err() {
        CLOSED.store(true, Ordering::Relaxed);
    }
}

/// `println!` for commands: see [`write_line`].
#[macro_export]
macro_rules! outln {
    () => {
        $crate::stdout_line::write_line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::stdout_line::write_line(format_args!($($arg)*))
    };
}
