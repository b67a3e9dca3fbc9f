//! The simulated clock: integer ticks of the world step, and the fixed-step system order.

use bevy::prelude::*;

/// Simulated time as a whole number of world steps, so that no rounding accumulates.
#[derive(Resource, Clone, Copy, Debug)]
pub struct SimClock {
    /// Steps done so far.
    pub tick: u64,
    /// World step (s).
    pub step: f64,
    /// The run ends at this tick.
    pub end: u64,
}

impl SimClock {
    /// Current simulated time (s).
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.step
    }
}

/// The order of work within one world step. Sensing and control happen at the step's
/// start time, then the world records itself, then physics moves it to the next step.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimSet {
    /// Measurements for the robots that tick now.
    Sense,
    /// Agents tick.
    Control,
    /// Logs and metrics of the state at this step's start.
    Record,
    /// Plants integrate over the step.
    Physics,
    /// The clock moves on.
    Advance,
}

/// True while steps remain; the final (`tick == end`) pass only records.
pub fn stepping(clock: Res<SimClock>) -> bool {
    clock.tick < clock.end
}

/// True up to and including the final pass.
pub fn recording(clock: Res<SimClock>) -> bool {
    clock.tick <= clock.end
}

fn advance(mut clock: ResMut<SimClock>) {
    clock.tick += 1;
}

/// Installs the clock and orders [`SimSet`] in `FixedUpdate`.
pub struct ClockPlugin {
    /// World step (s).
    pub step: f64,
    /// Number of steps to run.
    pub steps: u64,
}

impl Plugin for ClockPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(SimClock {
            tick: 0,
            step: self.step,
            end: self.steps,
        })
        .insert_resource(Time::<Fixed>::from_seconds(self.step))
        .configure_sets(
            FixedUpdate,
            (
                SimSet::Sense.run_if(stepping),
                SimSet::Control.run_if(stepping),
                SimSet::Record.run_if(recording),
                SimSet::Physics.run_if(stepping),
                SimSet::Advance.run_if(recording),
            )
                .chain(),
        )
        .add_systems(FixedUpdate, advance.in_set(SimSet::Advance));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::time::TimeUpdateStrategy;

    /// (tick, set) of every pass, in the order the sets ran.
    #[derive(Resource, Default)]
    struct Passes(Vec<(u64, SimSet)>);

    fn note(set: SimSet) -> impl FnMut(Res<SimClock>, ResMut<Passes>) {
        move |clock, mut passes| passes.0.push((clock.tick, set))
    }

    #[test]
    fn the_sets_run_in_order_and_the_final_pass_only_records() {
        use SimSet::*;
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .add_plugins(ClockPlugin { step: 0.01, steps: 2 })
            .init_resource::<Passes>();
        for set in [Sense, Control, Record, Physics] {
            app.add_systems(FixedUpdate, note(set).in_set(set));
        }
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(0));
        app.update();
        // More fixed steps than the run has: the clock stops after its final pass.
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(6));
        app.update();
        let expected = [
            (0, Sense),
            (0, Control),
            (0, Record),
            (0, Physics),
            (1, Sense),
            (1, Control),
            (1, Record),
            (1, Physics),
            (2, Record),
        ];
        assert_eq!(app.world().resource::<Passes>().0, expected);
        let clock = app.world().resource::<SimClock>();
        assert_eq!((clock.tick, clock.end), (3, 2));
        assert!((clock.time() - 0.03).abs() < 1e-15);
        assert_eq!(app.world().resource::<Time<Fixed>>().timestep().as_secs_f64(), 0.01);
    }
}
