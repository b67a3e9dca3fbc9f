//! The `omnitwin` binary as the tests start it: from the repository root, so that scene
//! paths read as a user types them.

use std::process::Command;

/// A command for the `omnitwin` binary of this build, in the repository root.
pub fn omnitwin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_omnitwin"));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    c
}
