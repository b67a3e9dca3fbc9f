//! The `kinematic` fidelity: each base follows its velocity command, `x' = u`, saturated.

use super::clock::{SimClock, SimSet};
use super::robot::{BaseCommand, TrueState};
use bevy::prelude::*;
use omni_twin::KinematicBase;

/// The plant of one robot in `kinematic` mode.
#[derive(Component, Debug)]
pub struct KinematicPlant(pub KinematicBase);

fn integrate(clock: Res<SimClock>, mut robots: Query<(&mut KinematicPlant, &BaseCommand, &mut TrueState)>) {
    for (mut plant, command, mut truth) in &mut robots {
        plant
            .0
            .command(command.velocity[0], command.velocity[1], command.yaw_rate);
        plant.0.step(clock.step);
        truth.0 = plant.0.state();
    }
}

/// Moves kinematic plants every world step.
pub struct KinematicPlantPlugin;

impl Plugin for KinematicPlantPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, integrate.in_set(SimSet::Physics));
    }
}
