//! The lab's key on a lab command's line: the file `omnitwin robot-config` writes beside
//! the robots' configurations, never the key itself (a command line is seen by every
//! user of the machine).

use omni_protocol::LabKey;
use std::path::PathBuf;

/// `--key-file`, as the world, the lab PC and the operator take it.
#[derive(Clone, Debug, clap::Args)]
pub struct LabKeyArg {
    /// The lab's key: a file of 64 hexadecimal digits, the same for every program of the
    /// lab (`omnitwin robot-config --out DIR` writes DIR/lab.key); a world that starts its
    /// robots itself (`--controller-cmd`) makes one of its own.
    #[arg(long, value_name = "FILE")]
    pub key_file: Option<PathBuf>,
}

impl LabKeyArg {
    /// The key in the file, or what is wrong with it, the flag named.
    pub fn load(&self) -> Result<LabKey, String> {
        let Some(path) = &self.key_file else {
            return Err(
                "give the lab's key: --key-file DIR/lab.key (`omnitwin robot-config --out DIR` writes it)".into(),
            );
        };
        LabKey::load(path).map_err(|e| format!("--key-file {e}"))
    }
}
