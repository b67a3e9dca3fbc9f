//! How faithfully the lab is simulated: one type for the scene file (`fidelity = ...`),
//! the command line (`--fidelity ...`) and the runner.

use serde::Deserialize;

/// How faithfully the lab is simulated (ordered: each level has what the one below has).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Fidelity {
    /// `x' = u` with speed saturation and ideal sensing (the thesis' simulations).
    #[default]
    Kinematic,
    /// Rapier chassis, wheel traction, servo or DC-motor actuators, contacts; ideal sensing.
    Dynamic,
    /// The dynamic plant seen only through the camera and tracker, over the lab network.
    Full,
}

impl Fidelity {
    /// Lower-case name, as the scene file and the command line spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Kinematic => "kinematic",
            Self::Dynamic => "dynamic",
            Self::Full => "full",
        }
    }
}
