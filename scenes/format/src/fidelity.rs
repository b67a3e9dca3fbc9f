//! How faithfully the lab is simulated: one type for the scene file (`fidelity = ...`),
//! the command line (`--fidelity ...`) and the runner.

use serde::Deserialize;

/// How faithfully the lab is simulated (ordered: each level has what the one below has).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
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
    /// Every level, lowest first.
    pub const ALL: [Fidelity; 3] = [Self::Kinematic, Self::Dynamic, Self::Full];

    /// Lower-case name, as the scene file and the command line spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Kinematic => "kinematic",
            Self::Dynamic => "dynamic",
            Self::Full => "full",
        }
    }

    /// One line on what the level simulates, for `--help`.
    pub fn summary(self) -> &'static str {
        match self {
            Self::Kinematic => "`x' = u` with speed saturation and ideal sensing (the thesis' simulations)",
            Self::Dynamic => "Rapier chassis, wheel traction, servo or DC-motor actuators, contacts; ideal sensing",
            Self::Full => "The dynamic plant seen only through the camera and tracker, over the lab network",
        }
    }
}

impl std::fmt::Display for Fidelity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Fidelity {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| format!("unknown fidelity `{s}`: use kinematic, dynamic or full"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_level_parses_from_its_name_and_nothing_else_does() {
        for f in Fidelity::ALL {
            assert_eq!(f.name().parse::<Fidelity>(), Ok(f));
            assert_eq!(f.to_string(), f.name());
        }
        let err = "Full".parse::<Fidelity>().unwrap_err();
        assert!(
            err.contains("`Full`") && err.contains("kinematic, dynamic or full"),
            "{err}"
        );
        assert!(Fidelity::ALL.windows(2).all(|w| w[0] < w[1]), "ordered lowest first");
    }
}
