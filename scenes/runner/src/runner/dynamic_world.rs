//! The physical world of a dynamic run as a bevy resource: the twin's rapier world, the
//! physics steps per world step and the contacts so far. Its own file, so that the plant
//! that steps it and the faults that reach into it (a robot lifted away) both look down
//! at it and not at each other.

use bevy::prelude::*;
use omni_twin::TwinWorld;
use omni_twin::world::ContactEvent;

/// The physical world and how many physics steps make one world step.
#[derive(Resource)]
pub struct DynamicWorld {
    /// The twin's world.
    pub world: TwinWorld,
    /// Physics steps per world step.
    pub substeps: u64,
    /// The actuators take wheel speeds instead of servo commands.
    pub speed_commanded: bool,
    /// The profile's floor friction, where no low-friction patch acts.
    pub floor_mu: f64,
    /// Every contact event of the run.
    pub contacts: Vec<ContactEvent>,
}
