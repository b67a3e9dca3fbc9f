//! The drive's dead time, read off the logs: how long after a set-speed change the
//! measured wheel speed first answers it. The Robotino's speed answers within one 30 ms
//! sample once it moves, but only about 0.11 s after the change: a pure delay, which no
//! speed loop's rise gives and which a cost that waits for the speed to settle cannot see.

use super::curve_fit_baseline::median_p90;
use super::lab_run::LabRun;
use omni_logs::quantiles::quantiles;
use serde::{Deserialize, Serialize};

/// Smallest change of a wheel's set speed that is timed (rad/s at the shaft): well above
/// the measured speed's resolution (the Robotino's 27 rpm at the motor, 0.18 rad/s here).
pub const MIN_CHANGE_RAD_S: f64 = 1.0;

/// Longest answer looked for (s): a change unanswered by then is not timed.
pub const MAX_DELAY_S: f64 = 1.0;

/// The dead time of a batch's drive.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeadTime {
    /// Median over the timed changes (s).
    pub seconds: f64,
    /// The 10th and 90th percentiles (s): how much the timings scatter.
    pub p10_p90: [f64; 2],
    /// Set-speed changes timed, all wheels and runs.
    pub changes: usize,
}

/// When each timed set-speed change of `run` was answered (s after the change): the middle
/// of the sample interval in which the measured speed first moved half the change its way.
/// A run's first sample counts as a change from rest when its wheels are still.
pub fn answer_delays(run: &LabRun) -> Vec<f64> {
    let s = &run.samples;
    let mut delays = Vec::new();
    for k in 0..3 {
        for i0 in 0..s.len() {
            let Some(m0) = s[i0].shaft_speeds.map(|m| m[k]) else {
                continue;
            };
            let before = match i0 {
                0 if m0 == 0.0 => 0.0,
                0 => continue,
                _ => s[i0 - 1].shaft_commands[k],
            };
            let change = s[i0].shaft_commands[k] - before;
            if change.abs() < MIN_CHANGE_RAD_S {
                continue;
            }
            let answered = (i0 + 1..s.len())
                .take_while(|&i| s[i].shaft_commands[k] == s[i0].shaft_commands[k] && s[i].t - s[i0].t <= MAX_DELAY_S)
                .find(|&i| {
                    s[i].shaft_speeds
                        .is_some_and(|m| (m[k] - m0) * change.signum() >= 0.5 * change.abs())
                });
            if let Some(i1) = answered {
                delays.push(0.5 * (s[i1 - 1].t + s[i1].t) - s[i0].t);
            }
        }
    }
    delays
}

/// The median answer delay over every timed change of `runs`; `None` when none is timed.
pub fn dead_time<'a>(runs: impl IntoIterator<Item = &'a LabRun>) -> Option<DeadTime> {
    let mut delays: Vec<f64> = runs
        .into_iter()
        .flat_map(answer_delays)
        .filter(|d| d.is_finite())
        .collect();
    if delays.is_empty() {
        return None;
    }
    let p10_p90 = quantiles(&mut delays, [0.1, 0.9], f64::NAN);
    let changes = delays.len();
    Some(DeadTime {
        seconds: median_p90(delays).0,
        p10_p90,
        changes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab_log::lab_run::LabSample;

    /// A run sampled every 30 ms: wheel 1 set to `set` from `change_at` (s) on, its speed
    /// answering fully from `answer_at` on; the other wheels still.
    fn stepped(set: f64, change_at: f64, answer_at: f64, from_rest: bool) -> LabRun {
        let samples = (0..40)
            .map(|i| {
                let t = 0.03 * i as f64;
                let on = t >= change_at - 1e-9;
                let moving = t >= answer_at - 1e-9;
                let (c, m) = if from_rest {
                    (if on { set } else { 0.0 }, if moving { 0.7 * set } else { 0.0 })
                } else {
                    (if on { 0.0 } else { set }, if moving { 0.0 } else { 0.7 * set })
                };
                LabSample {
                    t,
                    shaft_commands: [c, 0.0, 0.0],
                    servo_commands: None,
                    body_command: [0.0; 3],
                    camera: None,
                    wheel_angles: None,
                    shaft_speeds: Some([m, 0.0, 0.0]),
                    motor_currents: None,
                }
            })
            .collect();
        LabRun {
            file: "stepped.csv".into(),
            samples,
        }
    }

    #[test]
    fn a_start_and_a_stop_are_timed_at_the_middle_of_the_interval_that_answers() {
        // Set at 0.30 s, first answered at the sample of 0.45 s: (0.42 + 0.45) / 2 - 0.30.
        let start = answer_delays(&stepped(-2.0, 0.30, 0.45, true));
        assert_eq!(start.len(), 1);
        assert!((start[0] - 0.135).abs() < 1e-9, "{start:?}");
        // A stop from 2 rad/s answered at 0.42 s.
        let stop = answer_delays(&stepped(2.0, 0.30, 0.42, false));
        assert_eq!(stop.len(), 1);
        assert!((stop[0] - 0.105).abs() < 1e-9, "{stop:?}");
    }

    #[test]
    fn a_log_that_starts_with_the_command_set_times_its_first_sample() {
        let d = answer_delays(&stepped(3.0, 0.0, 0.12, true));
        assert_eq!(d.len(), 1);
        assert!((d[0] - 0.105).abs() < 1e-9, "{d:?}");
    }

    #[test]
    fn small_changes_and_unanswered_ones_are_not_timed() {
        assert!(answer_delays(&stepped(0.5, 0.3, 0.45, true)).is_empty());
        // Never answers within the log.
        assert!(answer_delays(&stepped(2.0, 0.3, 5.0, true)).is_empty());
        assert_eq!(dead_time(&[stepped(0.5, 0.3, 0.45, true)]), None);
    }

    #[test]
    fn the_dead_time_is_the_median_over_runs() {
        let runs = [
            stepped(2.0, 0.30, 0.45, true),
            stepped(2.0, 0.30, 0.42, true),
            stepped(-2.0, 0.30, 0.51, true),
        ];
        let d = dead_time(&runs).unwrap();
        assert_eq!(d.changes, 3);
        assert!((d.seconds - 0.135).abs() < 1e-9, "{d:?}");
        // Nearest ranks of 3: the first and the last.
        assert!(
            (d.p10_p90[0] - 0.105).abs() < 1e-9 && (d.p10_p90[1] - 0.195).abs() < 1e-9,
            "{d:?}"
        );
    }
}
