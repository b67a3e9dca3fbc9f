//! Calibration: fits the twin's physical parameters to lab runs with argmin's Nelder-Mead,
//! every parameter kept inside its physical range by a smooth map from the optimiser's
//! unbounded space. The drive's dead time (`command_delay`) is read off the logs first
//! ([`super::drive_delay`]); then two stages:
//! - the speed loop and drive (`speed_kp`, `speed_ki`, `speed_feedforward`,
//!   `coulomb_friction`, `viscous_friction`) on every run with logged motor speeds
//!   (identification runs and camera runs alike): the whole twin replayed, its motor
//!   speeds against the logged ones;
//! - traction (`floor.mu`, `floor.slip_stiffness`, `floor.roller_resistance`,
//!   `floor.rolling_resistance`), the load distribution (`chassis.centre_of_mass`) and again
//!   the drive's dry friction on runs with a camera: the whole twin replayed, its track
//!   against the camera's; with `calibrate --fit-also`, terms of the floor left off in the
//!   shipped recipe then refine that stage's end ([`ExtraTerm`]);
//!
//! and the floor spreads solved from what the fitted twin still misses
//! ([`super::spread_fit`]).
//!
//! Same inputs give the same parameter file: the optimiser is deterministic and the runs
//! are evaluated in a fixed order.

use super::lab_run::LabRun;
use super::profile_digest::profile_digest;
use super::replay;
use super::run_metrics::{commanded_distance, steady_wheel_speed_mse, track_error};
use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use omni_twin::profile::{ActuatorParams, RobotProfile};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One fitted parameter: its place in the profile and its physical range.
#[derive(Clone, Copy, Debug)]
struct Bound {
    name: &'static str,
    lo: f64,
    hi: f64,
    /// Searched on a log scale (the range spans decades).
    log: bool,
    /// A profile value of 0 switches the term off at the top of the range (a grip force of
    /// 0 is the straight line F = C s, which a large one is nearest to): the search starts
    /// there, not at the bottom.
    off_at_top: bool,
}

/// A bound of `name` from `lo` to `hi`, searched on a log scale when `log`.
const fn bound(name: &'static str, lo: f64, hi: f64, log: bool) -> Bound {
    Bound {
        name,
        lo,
        hi,
        log,
        off_at_top: false,
    }
}

/// `b`, whose profile value 0 means the term is off, which the top of its range is nearest.
const fn off_at_top(b: Bound) -> Bound {
    Bound { off_at_top: true, ..b }
}

// No `command_delay`: the cost waits `SETTLE_S` after each set-speed change, so it cannot
// see a dead time shorter than that (a search wandered to the range's end on camera runs
// alone); it is read off the logs instead.
const MOTOR: [Bound; 5] = [
    bound("dc_motor.speed_kp", 0.01, 5.0, true),
    bound("dc_motor.speed_ki", 1e-4, 50.0, true),
    bound("dc_motor.speed_feedforward", 0.0, 0.1, false),
    bound("dc_motor.coulomb_friction", 1e-4, 0.02, true),
    bound("dc_motor.viscous_friction", 1e-7, 1e-3, true),
];

const FLOOR: [Bound; 10] = [
    // The first three are gridded before the simplex starts.
    bound("floor.slip_stiffness", 10.0, 1e5, true),
    bound("floor.roller_resistance", 0.1, 1e3, true),
    bound("floor.rolling_resistance", 0.0, 0.3, false),
    bound("floor.mu", 0.05, 1.5, false),
    // The slip curve's bend: the Robotino's heading drift changes with speed as only a
    // curve that flattens gives.
    off_at_top(bound("floor.grip_force", 1.0, 300.0, true)),
    bound("chassis.centre_of_mass[1]", -0.06, 0.06, false),
    bound("chassis.centre_of_mass[2]", -0.06, 0.06, false),
    // Refitted here: the drive's dry friction also decides how the robot turns (each wheel
    // falls short by a sign-dependent amount), which only the tracks show.
    bound("dc_motor.coulomb_friction", 1e-4, 0.02, true),
    bound("dc_motor.current_droop", 0.0, 40.0, false),
    bound("wheels.radius", 0.036, 0.05, false),
];

/// Terms the floor stage leaves at the profile's values unless a recipe asks for them
/// (`calibrate --fit-also`): tried on the slippery floor (docs/lab-logs.md), not kept.
const EXTRA: [Bound; 2] = [
    bound("floor.slip_ratio", 0.0, 1.0, false),
    bound("floor.roller_bias", -0.9, 0.9, false),
];

/// A term of [`EXTRA`] that a recipe adds to the floor stage, after the shipped ten.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExtraTerm(usize);

impl ExtraTerm {
    /// The term fitting profile field `name` (as `floor.roller_bias`).
    pub fn parse(name: &str) -> Result<Self, FitError> {
        EXTRA
            .iter()
            .position(|b| b.name == name)
            .map(Self)
            .ok_or_else(|| FitError::UnknownTerm {
                name: name.into(),
                known: Self::names().join(", "),
            })
    }

    /// Every term a recipe can add.
    pub fn names() -> Vec<&'static str> {
        EXTRA.iter().map(|b| b.name).collect()
    }
}

/// The floor stage's bounds: the shipped ten, then `also` in the order given (each once).
fn floor_bounds(also: &[ExtraTerm]) -> Vec<Bound> {
    let mut bounds = FLOOR.to_vec();
    for t in also {
        if !bounds.iter().any(|b| b.name == EXTRA[t.0].name) {
            bounds.push(EXTRA[t.0]);
        }
    }
    bounds
}

/// Not searched: solved from the fitted twin's misses (`spread_fit`); the ranges are the
/// profile's.
const SPREAD: [Bound; 3] = [
    bound("floor.load_spread", 0.0, 0.05, false),
    bound("floor.grip_spread", 0.0, 0.5, false),
    bound("floor.turn_spread", 0.0, 0.2, false),
];

impl Bound {
    /// Where the search starts for a profile value `v`.
    fn start(&self, v: f64) -> f64 {
        if self.off_at_top && v <= 0.0 { self.hi } else { v }
    }

    /// The physical value of the optimiser's coordinate `x` (any real).
    fn value(&self, x: f64) -> f64 {
        let u = 0.5 + 0.5 * x.tanh();
        let v = if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        };
        // exp(ln) can land an ulp outside the range.
        v.clamp(self.lo, self.hi)
    }

    /// The coordinate of physical value `v` (clamped into the range).
    fn coordinate(&self, v: f64) -> f64 {
        let v = v.clamp(self.lo, self.hi);
        let u = if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        // Kept off the flat ends of tanh, where the simplex could not move a value that
        // starts at a bound.
        (2.0 * u.clamp(0.05, 0.95) - 1.0).atanh()
    }
}

/// Reads and writes the fitted fields of a profile by name.
fn field<'a>(p: &'a mut RobotProfile, name: &str) -> Option<&'a mut f64> {
    match name {
        "floor.mu" => Some(&mut p.floor.mu),
        "floor.slip_stiffness" => Some(&mut p.floor.slip_stiffness),
        "floor.roller_resistance" => Some(&mut p.floor.roller_resistance),
        "floor.rolling_resistance" => Some(&mut p.floor.rolling_resistance),
        "floor.grip_force" => Some(&mut p.floor.grip_force),
        "floor.slip_ratio" => Some(&mut p.floor.slip_ratio),
        "floor.roller_bias" => Some(&mut p.floor.roller_bias),
        "floor.load_spread" => Some(&mut p.floor.load_spread),
        "floor.grip_spread" => Some(&mut p.floor.grip_spread),
        "floor.turn_spread" => Some(&mut p.floor.turn_spread),
        "chassis.centre_of_mass[1]" => Some(&mut p.chassis.centre_of_mass[0]),
        "chassis.centre_of_mass[2]" => Some(&mut p.chassis.centre_of_mass[1]),
        "wheels.radius" => Some(&mut p.wheels.radius),
        _ => match &mut p.actuator {
            ActuatorParams::DcMotor(d) => match name {
                "dc_motor.speed_kp" => Some(&mut d.speed_kp),
                "dc_motor.speed_ki" => Some(&mut d.speed_ki),
                "dc_motor.speed_feedforward" => Some(&mut d.speed_feedforward),
                "dc_motor.coulomb_friction" => Some(&mut d.coulomb_friction),
                "dc_motor.viscous_friction" => Some(&mut d.viscous_friction),
                "dc_motor.command_delay" => Some(&mut d.command_delay),
                "dc_motor.current_droop" => Some(&mut d.current_droop),
                _ => None,
            },
            ActuatorParams::Servo(_) => None,
        },
    }
}

/// A parameter file: fitted values by profile field, and how the fit went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibratedParams {
    /// The profile they belong to.
    pub profile: String,
    /// Field (as `floor.mu`) and value, in the profile's units.
    pub values: Vec<(String, f64)>,
    /// [`unfitted_digest`] of the profile the fit started from: the digest of every field
    /// `values` does not name. [`CalibratedParams::apply`] refuses a profile whose digest
    /// differs, as a modified profile file of the same name gives; the values themselves
    /// may be edited. Files without it are not checked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_digest: Option<String>,
    /// Runs fitted per stage, costs before and after.
    pub fit: Vec<StageReport>,
}

/// One stage of a fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageReport {
    /// `motor` or `floor`.
    pub stage: String,
    /// Runs used.
    pub runs: usize,
    /// Cost with the profile's own values.
    pub initial_cost: f64,
    /// Cost with the fitted values.
    pub final_cost: f64,
    /// Cost evaluations.
    pub evaluations: u64,
    /// What the cost is.
    pub cost: String,
}

/// Why a fit of the twin to lab logs, or a parameter file it wrote, cannot be used (the
/// camera's calibration files have `omni_camera::CalibrationError`).
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// Nothing to fit on.
    #[error("no usable runs: give logs with a camera (traction) or motor identification logs (speed loop)")]
    NoRuns,
    /// The profile is not one the fit knows.
    #[error("the calibration fits DC-motor profiles (robotino); `{0}` has servos")]
    Unsupported(String),
    /// The parameter file is unreadable or does not fit the profile.
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// Why, and the fix.
        message: String,
    },
    /// The optimiser failed.
    #[error("optimiser: {0}")]
    Optimiser(String),
    /// A stage's cost could not be evaluated anywhere it searched.
    #[error("the {stage} stage did not converge: {why}; the parameter file was not written")]
    NotConverged {
        /// `motor` or `floor`.
        stage: String,
        /// What went wrong, and what to try.
        why: String,
    },
    /// Cross-validation cannot be made as asked.
    #[error("--cross-validate: {0}")]
    CrossValidation(String),
    /// A term no recipe can add.
    #[error("--fit-also {name}: not a term the fit can add; the terms are {known}")]
    UnknownTerm {
        /// The name given.
        name: String,
        /// The terms there are.
        known: String,
    },
    /// A log holds too little to fit anything to.
    #[error("{file}: {why}: it cannot identify the parameters; leave it out of the fit")]
    Unidentifiable {
        /// The log.
        file: String,
        /// What it lacks.
        why: String,
    },
}

/// The shortest log a fit uses (s): the speed loop settles in about half a second.
pub const MIN_FIT_SPAN_S: f64 = 1.0;

/// The least a camera run must move to say anything of traction (m).
pub const MIN_FIT_TRAVEL_M: f64 = 0.05;

/// Why `run` cannot take part in a fit, if it cannot.
fn unidentifiable(run: &LabRun) -> Option<String> {
    let span = run.duration();
    if span < MIN_FIT_SPAN_S {
        return Some(format!("spans {span:.3} s, less than {MIN_FIT_SPAN_S} s"));
    }
    if run.samples.iter().all(|s| s.shaft_commands.iter().all(|w| *w == 0.0)) {
        return Some("commands no wheel speed at all".into());
    }
    if let Some(k) = stalled_wheel(run) {
        return Some(format!(
            "wheel {} is commanded but its measured speed is 0 throughout: a stalled wheel or a \
             disconnected encoder, which no speed loop or floor explains",
            k + 1
        ));
    }
    if let Some((_, first)) = run.first_pose() {
        let last = run.samples.iter().rev().find_map(|s| s.camera)?;
        let moved = (last.x - first.x).hypot(last.y - first.y);
        if moved < MIN_FIT_TRAVEL_M {
            return Some(format!(
                "the camera saw the robot move {:.1} mm, less than {:.0} mm",
                moved * 1e3,
                MIN_FIT_TRAVEL_M * 1e3
            ));
        }
    }
    None
}

/// Shaft speed command (rad/s) above which a wheel that never turns is stalled: the
/// Robotino's drive turns every wheel set above about 0.35 rad/s.
const STALL_COMMAND: f64 = 1.0;

/// The first wheel (from 0) commanded above [`STALL_COMMAND`] whose logged speed never
/// leaves 0, in a log with measured speeds.
fn stalled_wheel(run: &LabRun) -> Option<usize> {
    let measured: Vec<[f64; 3]> = run.samples.iter().filter_map(|s| s.shaft_speeds).collect();
    if measured.is_empty() {
        return None;
    }
    (0..3).find(|&k| {
        run.samples.iter().any(|s| s.shaft_commands[k].abs() > STALL_COMMAND) && measured.iter().all(|m| m[k] == 0.0)
    })
}

/// The fitted parameters that ended within 1 % of an end of their range, with the range:
/// the logs pushed them there, so the range (or the model) is what they say, not the
/// robot.
pub fn at_bounds(params: &CalibratedParams) -> Vec<(String, f64, f64, f64)> {
    params
        .values
        .iter()
        .filter_map(|(name, v)| {
            let b = MOTOR.iter().chain(&FLOOR).chain(&EXTRA).find(|b| b.name == name)?;
            let u = if b.log && b.lo > 0.0 {
                (v.ln() - b.lo.ln()) / (b.hi.ln() - b.lo.ln())
            } else {
                (v - b.lo) / (b.hi - b.lo)
            };
            (!(0.01..=0.99).contains(&u)).then(|| (name.clone(), *v, b.lo, b.hi))
        })
        .collect()
}

impl CalibratedParams {
    /// Applies the values to `profile` and checks the result: the profile must be the one
    /// the fit started from (by name, and by [`Self::profile_digest`] where the file has
    /// it). On an error `profile` is left as it was.
    pub fn apply(&self, profile: &mut RobotProfile) -> Result<(), String> {
        if self.profile != profile.name {
            return Err(format!(
                "made for profile `{}`, not `{}`: use --profile {}",
                self.profile, profile.name, self.profile
            ));
        }
        let fitted = with_values(profile, &self.values)?;
        if let Some(want) = &self.profile_digest {
            let here = unfitted_digest(profile, &self.values)?;
            if *want != here {
                return Err(format!(
                    "fitted on another `{}` profile than this one (profile_digest {want}, here {here}): a \
                     field the fit does not set differs; give --profile the profile file the fit was made with",
                    self.profile
                ));
            }
        }
        fitted.validate().map_err(|e| e.to_string())?;
        *profile = fitted;
        Ok(())
    }

    /// Reads a parameter file.
    pub fn load(path: &Path) -> Result<Self, FitError> {
        let bad = |message: String| FitError::File {
            file: path.display().to_string(),
            message,
        };
        let text = omni_logs::files::read_capped(path, 1 << 20).map_err(|e| bad(format!("cannot read: {e}")))?;
        Self::parse(&text, path)
    }

    /// Parses a parameter file's text; `path` names it in errors. Every value must be a
    /// finite number of a field the fit sets (checked against a profile by `apply`).
    pub fn parse(text: &str, path: &Path) -> Result<Self, FitError> {
        let bad = |message: String| FitError::File {
            file: path.display().to_string(),
            message,
        };
        let p: Self =
            serde_json::from_str(text).map_err(|e| bad(format!("{e}: write it with `omnitwin calibrate`")))?;
        for (name, v) in &p.values {
            if !v.is_finite() {
                return Err(bad(format!("`{name}` is {v}: every value must be a finite number")));
            }
        }
        Ok(p)
    }
}

/// The digest of what a parameter file's `values` leave of `profile`: every field the fit
/// does not set, those it sets held at 0. A file whose values are edited (as
/// `scripts/coverage-scan` scales its spreads) still applies; one fitted on a profile that
/// differs anywhere else does not.
pub fn unfitted_digest(profile: &RobotProfile, values: &[(String, f64)]) -> Result<String, String> {
    let held: Vec<(String, f64)> = values.iter().map(|(name, _)| (name.clone(), 0.0)).collect();
    with_values(profile, &held).map(|p| profile_digest(&p))
}

/// A copy of `base` with each named field set to its value.
fn with_values(base: &RobotProfile, values: &[(String, f64)]) -> Result<RobotProfile, String> {
    let mut p = base.clone();
    for (name, v) in values {
        *field(&mut p, name).ok_or_else(|| format!("`{name}` is not a field the fit sets"))? = *v;
    }
    Ok(p)
}

/// Applies coordinates `x` of `bounds` to a copy of `base`.
fn with(base: &RobotProfile, bounds: &[Bound], x: &[f64]) -> RobotProfile {
    let mut p = base.clone();
    for (b, &xi) in bounds.iter().zip(x) {
        if let Some(slot) = field(&mut p, b.name) {
            *slot = b.value(xi);
        }
    }
    p
}

/// Mean square motor speed error ((rad/s)^2 at the motor) of the twin's replay of `run`
/// against the logged measured speeds; a run without a camera starts at the origin (the
/// identification runs turn the robot on the spot).
pub fn motor_cost(run: &LabRun, profile: &RobotProfile) -> f64 {
    let ActuatorParams::DcMotor(d) = &profile.actuator else {
        return f64::NAN;
    };
    let (start, p0) = run
        .first_pose()
        .unwrap_or((0, omni_controllers::Pose2::new(0.0, 0.0, 0.0)));
    let Ok(track) = replay::twin_from(run, profile, start, p0) else {
        return f64::NAN;
    };
    steady_wheel_speed_mse(run, &track, SETTLE_S) * d.gear_ratio.powi(2)
}

/// Time after a set-speed change before the motor speeds count in the fit (s): the
/// response's first 0.1 s varies by a sample or two from step to step, and would drown
/// the offsets the speed loop leaves under load, which decide the distance travelled.
pub const SETTLE_S: f64 = 0.4;

/// Squared final and trajectory errors of the twin's replay of `run`, relative to the
/// commanded distance.
pub fn floor_cost(run: &LabRun, profile: &RobotProfile) -> f64 {
    let Ok(track) = replay::twin(run, profile) else {
        return f64::NAN;
    };
    let e = track_error(run, &track);
    let d = commanded_distance(run).max(0.05);
    (e.final_error_m / d).powi(2) + (e.ate_m / d).powi(2)
}

/// The cost of parameters under which some run could not be replayed to a finite cost.
const FAILED_COST: f64 = 1e9;

#[derive(Clone, Copy)]
struct Stage<'a> {
    runs: &'a [LabRun],
    base: &'a RobotProfile,
    bounds: &'a [Bound],
    cost: fn(&LabRun, &RobotProfile) -> f64,
}

impl Stage<'_> {
    fn mean_cost(&self, x: &[f64]) -> f64 {
        let p = with(self.base, self.bounds, x);
        let costs: Vec<f64> = self.runs.par_iter().map(|r| (self.cost)(r, &p)).collect();
        let c = costs.iter().sum::<f64>() / costs.len() as f64;
        if c.is_finite() { c } else { FAILED_COST }
    }
}

impl CostFunction for Stage<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Self::Param) -> Result<f64, ArgminError> {
        Ok(self.mean_cost(x))
    }
}

/// Grid points each stage's simplex starts from: 6, not 3, for the lower training cost
/// (the gray split's floor stage 0.00419 with 3 and the identification log, 0.00341 with 6).
const GRID_STARTS: usize = 6;

/// Nelder-Mead from `x0` with one vertex a step of 0.6 (a good part of each range) along
/// each axis: the best point, its cost and the evaluations spent.
fn simplex_search(problem: Stage, x0: &[f64], iterations: u64) -> Result<(Vec<f64>, f64, u64), FitError> {
    let mut simplex = vec![x0.to_vec()];
    for i in 0..x0.len() {
        let mut v = x0.to_vec();
        v[i] += if v[i] > 0.0 { -0.6 } else { 0.6 };
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-7)
        .map_err(|e| FitError::Optimiser(e.to_string()))?;
    let result = Executor::new(problem, solver)
        .configure(|s| s.max_iters(iterations))
        .run()
        .map_err(|e| FitError::Optimiser(e.to_string()))?;
    let state = result.state();
    let best = state.get_best_param().cloned().unwrap_or_else(|| x0.to_vec());
    Ok((
        best,
        state.get_best_cost(),
        state.get_func_counts().values().sum::<u64>(),
    ))
}

/// Fits `bounds` on `runs` from `base`'s values; returns the fitted profile and the report.
fn fit(
    stage: &str,
    what: &str,
    problem: Stage,
    from: &[f64],
    iterations: u64,
    grid: usize,
) -> Result<(RobotProfile, StageReport, Vec<f64>), FitError> {
    let (base, bounds, n_runs) = (problem.base, problem.bounds, problem.runs.len());
    let mut probe = base.clone();
    // The first coordinates from `from` (an earlier stage's end, exactly), the rest from
    // the profile's values.
    let x0: Vec<f64> = bounds
        .iter()
        .enumerate()
        .map(|(i, b)| {
            from.get(i)
                .copied()
                .unwrap_or_else(|| b.coordinate(b.start(field(&mut probe, b.name).map_or(b.lo, |v| *v))))
        })
        .collect();
    let initial_cost = problem.mean_cost(&x0);
    let mut grid_evaluations = 1u64;
    // Nelder-Mead is local: start it from each of the best few points of a coarse grid over
    // the first `grid` parameters (low, middle, high of each range; the rest at the
    // profile's values), keep the best end, and start it once more from there (it shrinks
    // its simplex onto the first valley it meets; a fresh one walks on where it bends).
    let mut starts = vec![(initial_cost, x0.clone())];
    if grid > 0 {
        for k in 0..3usize.pow(grid as u32) {
            let mut x = x0.clone();
            let mut code = k;
            for xi in x.iter_mut().take(grid) {
                *xi = [-1.2, 0.0, 1.2][code % 3];
                code /= 3;
            }
            let c = problem.mean_cost(&x);
            grid_evaluations += 1;
            starts.push((c, x));
        }
    }
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let firsts: Vec<Vec<f64>> = starts.into_iter().take(GRID_STARTS).map(|(_, x)| x).collect();
    let (mut best, mut final_cost, mut evaluations) = (x0, f64::INFINITY, grid_evaluations);
    for pass in 0..=firsts.len() {
        // The last pass starts again from the best end.
        let from = firsts.get(pass).unwrap_or(&best).clone();
        let (x, cost, n) = simplex_search(problem, &from, iterations)?;
        evaluations += n;
        if cost <= final_cost {
            (best, final_cost) = (x, cost);
        }
    }
    // `mean_cost` stands 1e9 in for a replay that failed or went non-finite.
    if final_cost.is_nan() || final_cost >= FAILED_COST {
        return Err(FitError::NotConverged {
            stage: stage.into(),
            why: format!(
                "no parameters it tried replayed all {n_runs} runs to a finite cost (best {final_cost}); \
                 check the runs with `omnitwin compare` and leave out those it cannot replay"
            ),
        });
    }
    Ok((
        with(base, bounds, &best),
        StageReport {
            stage: stage.into(),
            runs: n_runs,
            initial_cost,
            final_cost,
            evaluations,
            cost: what.into(),
        },
        best,
    ))
}

/// Fits `profile` to `runs`: the speed loop on the runs without a camera, then traction and
/// load on those with one, with the terms `also` beside the shipped ones.
pub fn calibrate(runs: &[LabRun], profile: &RobotProfile, also: &[ExtraTerm]) -> Result<CalibratedParams, FitError> {
    if !matches!(profile.actuator, ActuatorParams::DcMotor(_)) {
        return Err(FitError::Unsupported(profile.name.clone()));
    }
    if let Some((run, why)) = runs.iter().find_map(|r| unidentifiable(r).map(|w| (r, w))) {
        return Err(FitError::Unidentifiable {
            file: run.file.display().to_string(),
            why,
        });
    }
    let tracked: Vec<LabRun> = runs.iter().filter(|r| r.first_pose().is_some()).cloned().collect();
    // The speed loop: the runs without a camera and every third camera run (their motor
    // speeds vary little between neighbouring directions; this keeps the fit fast).
    let with_speeds: Vec<LabRun> = runs
        .iter()
        .filter(|r| r.samples.iter().any(|s| s.shaft_speeds.is_some()))
        .enumerate()
        .filter(|(k, r)| r.first_pose().is_none() || k % 3 == 0)
        .map(|(_, r)| r.clone())
        .collect();
    if tracked.is_empty() && with_speeds.is_empty() {
        return Err(FitError::NoRuns);
    }
    let mut p = profile.clone();
    let mut fit_reports = Vec::new();
    let mut names: Vec<&Bound> = Vec::new();
    let mut values: Vec<(String, f64)> = Vec::new();
    if let (Some(dead), ActuatorParams::DcMotor(d)) = (super::drive_delay::dead_time(runs), &mut p.actuator) {
        d.command_delay = dead.seconds;
        values.push(("dc_motor.command_delay".into(), dead.seconds));
    }
    if !with_speeds.is_empty() {
        let (q, r, _) = fit(
            "motor",
            "mean square motor speed error ((rad/s)^2 at the motor), twin replay",
            Stage {
                runs: &with_speeds,
                base: &p,
                bounds: &MOTOR,
                cost: motor_cost,
            },
            &[],
            120,
            3,
        )?;
        p = q;
        fit_reports.push(r);
        names.extend(MOTOR.iter());
    }
    let floor = floor_bounds(also);
    if !tracked.is_empty() {
        const COST: &str = "mean of (final error / commanded distance)^2 + (ATE / commanded distance)^2";
        let stage = |base: &RobotProfile, bounds: &[Bound], from: &[f64]| {
            let problem = Stage {
                runs: &tracked,
                base,
                bounds,
                cost: floor_cost,
            };
            let grid = if from.is_empty() { 3 } else { 0 };
            let name = if grid == 0 { "floor, added terms" } else { "floor" };
            fit(name, COST, problem, from, 120, grid)
        };
        let (q, r, best) = stage(&p, &FLOOR, &[])?;
        let shipped_cost = r.final_cost;
        p = q;
        fit_reports.push(r);
        // Added terms refine the shipped recipe's end, from exactly there with each term
        // at its profile value, and are kept only where they lower the cost: a search of
        // all of them from the grid ended above the recipe without them (the simplex took
        // another path into another valley), which judged the search, not the term.
        if floor.len() > FLOOR.len() {
            let (q, r, _) = stage(&p, &floor, &best)?;
            if r.final_cost < shipped_cost {
                p = q;
            }
            fit_reports.push(r);
        }
        names.extend(floor.iter());
        // What the fitted twin still misses on these runs, as seeded spread.
        if let Some(s) = super::spread_fit::fit_spreads(&tracked, &p, floor.len()) {
            p.floor.load_spread = s.load_spread;
            p.floor.grip_spread = s.grip_spread;
            p.floor.turn_spread = s.turn_spread;
            fit_reports.push(StageReport {
                stage: "spread".into(),
                runs: s.runs,
                initial_cost: s.miss_m2,
                final_cost: s.spread_m2,
                evaluations: 5 * s.runs as u64,
                cost: "mean square end miss of the fitted twin, along plus across its track (m^2, scaled by n/(n-k)), \
                       against the variance the spreads give"
                    .into(),
            });
            names.extend(SPREAD.iter());
        }
    }
    for b in names {
        if !values.iter().any(|(n, _)| n == b.name) {
            values.push((b.name.to_string(), field(&mut p, b.name).map_or(f64::NAN, |v| *v)));
        }
    }
    // Every value is a field of a DC-motor profile (the only kind `calibrate` takes).
    let digest = unfitted_digest(profile, &values).map_err(|_| FitError::Unsupported(profile.name.clone()))?;
    Ok(CalibratedParams {
        profile: profile.name.clone(),
        values,
        profile_digest: Some(digest),
        fit: fit_reports,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stage_whose_runs_never_replay_does_not_converge() {
        let profile = RobotProfile::built_in("robotino").unwrap();
        let run = LabRun {
            file: "never.csv".into(),
            samples: Vec::new(),
        };
        let stage = Stage {
            runs: std::slice::from_ref(&run),
            base: &profile,
            bounds: &FLOOR,
            cost: |_, _| f64::NAN,
        };
        let err = fit("floor", "test", stage, &[], 5, 0).unwrap_err();
        assert!(
            matches!(err, FitError::NotConverged { ref stage, .. } if stage == "floor"),
            "{err}"
        );
        assert!(err.to_string().contains("parameter file was not written"), "{err}");
    }

    #[test]
    fn extra_terms_are_profile_fields_off_by_default_and_added_once() {
        let mut p = RobotProfile::built_in("robotino").unwrap();
        for name in ExtraTerm::names() {
            assert_eq!(
                field(&mut p, name).copied(),
                Some(0.0),
                "{name}: a field, off in the profile"
            );
        }
        let bias = ExtraTerm::parse("floor.roller_bias").unwrap();
        let bounds = floor_bounds(&[bias, bias]);
        assert_eq!(bounds.len(), FLOOR.len() + 1);
        assert_eq!(bounds.last().unwrap().name, "floor.roller_bias");
        assert_eq!(floor_bounds(&[]).len(), FLOOR.len());
        let err = ExtraTerm::parse("floor.mu").unwrap_err().to_string();
        assert!(err.contains("floor.slip_ratio, floor.roller_bias"), "{err}");
    }

    #[test]
    fn bounds_map_every_real_into_the_physical_range_and_back() {
        for b in MOTOR.iter().chain(&FLOOR).chain(&EXTRA) {
            for x in [-50.0, -1.0, 0.0, 0.3, 2.0, 50.0] {
                let v = b.value(x);
                assert!(v >= b.lo && v <= b.hi, "{} = {v}", b.name);
            }
            let mid = b.value(0.2);
            assert!((b.value(b.coordinate(mid)) - mid).abs() <= 1e-9 * mid.abs().max(1.0));
        }
    }
}
