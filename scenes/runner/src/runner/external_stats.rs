//! The report of the robots outside as a resource of the run, for its summary; the
//! figures themselves are `output::external_stats`.

pub use crate::output::external_stats::*;

/// The [`ExternalStats`] of a run, inserted for its summary, with the mission states an
/// external leader broadcast (entered at, s), which the summary takes instead of the
/// twin's idle copy of its agent.
#[derive(bevy::prelude::Resource, Clone, Debug, Default)]
pub struct ExternalReport(
    pub ExternalStats,
    pub Vec<(omni_controllers::mission::MissionState, f64)>,
);
