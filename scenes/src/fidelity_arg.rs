//! `--fidelity`'s parser: the scene format's level names, each with its line in `--help`,
//! so that the scene format itself needs no command-line library.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use omni_scene::Fidelity;

/// Parses `kinematic`, `dynamic` or `full`; clap lists them (with [`Fidelity::summary`])
/// and refuses anything else before the command runs.
pub fn fidelity_parser() -> impl TypedValueParser<Value = Fidelity> {
    PossibleValuesParser::new(Fidelity::ALL.map(|f| PossibleValue::new(f.name()).help(f.summary())))
        .try_map(|s| s.parse::<Fidelity>())
}
