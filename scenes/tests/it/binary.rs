//! The `omnitwin` binary as the tests start it: from the repository root, so that scene
//! paths read as a user types them.

use std::process::Command;

/// A command for the `omnitwin` binary of this build, in the repository root.
pub fn omnitwin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_omnitwin"));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    c
}

/// The lab key of these tests (32 bytes of 0x42).
pub fn test_key() -> omni_protocol::LabKey {
    omni_protocol::LabKey::new([0x42; 32])
}

/// Writes [`test_key`] to `dir/lab.key` and returns the file, for `--key-file`.
pub fn key_file(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("lab.key");
    std::fs::write(&path, test_key().to_hex()).unwrap();
    path
}
