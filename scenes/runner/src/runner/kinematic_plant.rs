//! The `kinematic` fidelity: each base follows its velocity command, `x' = u`, saturated.

use super::clock::{SimClock, SimSet};
use super::fault_injector::FaultInjector;
use super::robot::{BaseCommand, Removed, RobotIndex, TrueState};
use bevy::prelude::*;
use omni_twin::KinematicBase;

/// Above this many robots the plants integrate on several threads.
pub const PARALLEL_PLANTS: usize = 4096;

/// The plant of one robot in `kinematic` mode.
#[derive(Component, Debug)]
pub struct KinematicPlant(pub KinematicBase);

fn integrate(
    clock: Res<SimClock>,
    mut faults: Option<ResMut<FaultInjector>>,
    mut robots: Query<(&RobotIndex, &mut KinematicPlant, Ref<BaseCommand>, &mut TrueState), Without<Removed>>,
    mut faulted_before: Local<bool>,
) {
    let step = |plant: &mut KinematicPlant, v: Option<[f64; 3]>, truth: &mut TrueState| {
        if let Some(v) = v {
            plant.0.command(v[0], v[1], v[2]);
        }
        plant.0.step(clock.step);
        truth.0 = plant.0.state();
    };
    let velocity = |c: &BaseCommand| [c.velocity[0], c.velocity[1], c.yaw_rate];
    let faulted = faults.as_ref().is_some_and(|f| f.drives_faulted());
    // After a faulted step every plant takes its command again (a fault may have held it).
    let resync = std::mem::replace(&mut *faulted_before, faulted);
    if !faulted && robots.iter().len() > PARALLEL_PLANTS {
        // Each plant is its own: a large group integrates on rayon's threads. Without
        // faults a command is taken up (saturated) only when its controller wrote it.
        use rayon::prelude::*;
        let mut all: Vec<_> = robots.iter_mut().collect();
        all.par_iter_mut()
            .with_min_len(256)
            .for_each(|(_, plant, command, truth)| {
                let fresh = resync || command.is_changed();
                step(plant, fresh.then(|| velocity(command)), truth)
            });
        return;
    }
    for (index, mut plant, command, mut truth) in &mut robots {
        let mut v = velocity(&command);
        if let Some(f) = faults.as_mut() {
            // No wheels here: a stuck wheel holds the whole body velocity.
            v = f.drive(index.0, v, true);
        }
        step(&mut plant, Some(v), &mut truth);
    }
}

/// Moves kinematic plants every world step.
pub struct KinematicPlantPlugin;

impl Plugin for KinematicPlantPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, integrate.in_set(SimSet::Physics));
    }
}

#[cfg(test)]
mod tests {
    use super::super::clock::ClockPlugin;
    use super::*;
    use bevy::time::TimeUpdateStrategy;

    #[test]
    fn plant_follows_its_command_on_the_fixed_step() {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .add_plugins((ClockPlugin { step: 0.01, steps: 100 }, KinematicPlantPlugin));
        let robot = app
            .world_mut()
            .spawn((
                RobotIndex(0),
                KinematicPlant(KinematicBase::new(0.0, 0.0, 0.0, 1.0)),
                BaseCommand {
                    velocity: [3.0, 4.0],
                    yaw_rate: 0.0,
                    wheel_speeds: [0.0; 3],
                    servo_commands: [0.0; 3],
                },
                TrueState::default(),
            ))
            .id();
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(10));
        app.update(); // bevy's first update only starts the clock
        app.update();
        app.update();
        let s = app.world().get::<TrueState>(robot).unwrap().0;
        // 20 steps of 10 ms at the saturated 1 m/s along (0.6, 0.8).
        assert!((s.x - 0.12).abs() < 1e-12 && (s.y - 0.16).abs() < 1e-12, "{s:?}");
        assert_eq!(app.world().resource::<SimClock>().tick, 20);
    }

    #[test]
    fn a_large_group_takes_up_each_new_command() {
        // Above PARALLEL_PLANTS a plant re-reads its command only when it was written.
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .add_plugins((ClockPlugin { step: 0.01, steps: 100 }, KinematicPlantPlugin));
        let command = |vx: f64, vy: f64| BaseCommand {
            velocity: [vx, vy],
            yaw_rate: 0.0,
            wheel_speeds: [0.0; 3],
            servo_commands: [0.0; 3],
        };
        let robots: Vec<Entity> = (0..PARALLEL_PLANTS + 10)
            .map(|i| {
                app.world_mut()
                    .spawn((
                        RobotIndex(i),
                        KinematicPlant(KinematicBase::new(0.0, 0.0, 0.0, 1.0)),
                        command(0.5, 0.0),
                        TrueState::default(),
                    ))
                    .id()
            })
            .collect();
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(10));
        app.update();
        app.update(); // 10 steps at 0.5 m/s along x
        *app.world_mut().get_mut::<BaseCommand>(robots[7]).unwrap() = command(0.0, 3.0);
        app.update(); // 10 more: robot 7 turns to y, saturated at 1 m/s
        let at = |app: &App, e: Entity| app.world().get::<TrueState>(e).unwrap().0;
        let (moved, other) = (at(&app, robots[7]), at(&app, robots[8]));
        assert!(
            (moved.x - 0.05).abs() < 1e-12 && (moved.y - 0.1).abs() < 1e-12,
            "{moved:?}"
        );
        assert!((other.x - 0.1).abs() < 1e-12 && other.y == 0.0, "{other:?}");
    }
}
