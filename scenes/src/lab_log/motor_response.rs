//! Logs without a camera (the motor identification runs): the twin's motor speeds against
//! the logged ones, as numbers and as a figure of each step response.

use super::calibration::SETTLE_S;
use super::compare_plot::{labelled_line, legend};
use super::lab_run::LabRun;
use super::replay;
use super::run_metrics::{steady_wheel_speed_mse, wheel_speed_rmse};
use omni_controllers::Pose2;
use omni_runner::output::trajectory_plot::{PlotError, ensure_font};
use omni_twin::profile::{ActuatorParams, RobotProfile};
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// How the twin's drives follow a motor log.
#[derive(Clone, Debug, Serialize)]
pub struct MotorComparison {
    /// The log.
    pub file: String,
    /// RMSE over every sample (rad/s at the motor).
    pub motor_speed_rmse: f64,
    /// RMSE over samples 0.4 s or more after a set-speed change (rad/s at the motor).
    pub steady_motor_speed_rmse: f64,
}

/// One sample of motor 1 at the motor side: (t, set, logged, twin) (s, rad/s).
pub type MotorSample = (f64, f64, f64, f64);

/// Motor 1's speeds over time.
pub type MotorSeries = Vec<MotorSample>;

/// Replays `run` through the twin (the robot turning on the spot from the origin) and
/// compares its motor speeds with the logged ones.
pub fn compare_motors(run: &LabRun, profile: &RobotProfile) -> Result<(MotorComparison, MotorSeries), String> {
    let ActuatorParams::DcMotor(d) = &profile.actuator else {
        return Err("motor logs compare with DC-motor profiles (robotino)".into());
    };
    let g = d.gear_ratio;
    let track = replay::twin_from(run, profile, 0, Pose2::new(0.0, 0.0, 0.0)).map_err(|e| e.to_string())?;
    let all = wheel_speed_rmse(run, &track).ok_or("the log has no measured motor speeds")?;
    let steady = steady_wheel_speed_mse(run, &track, SETTLE_S).sqrt();
    let series = run
        .samples
        .iter()
        .zip(&track.shaft_speeds)
        .filter_map(|(s, w)| {
            s.shaft_speeds
                .map(|m| (s.t, s.shaft_commands[0] * g, m[0] * g, w[0] * g))
        })
        .collect();
    Ok((
        MotorComparison {
            file: run.file.display().to_string(),
            motor_speed_rmse: all * g,
            steady_motor_speed_rmse: steady * g,
        },
        series,
    ))
}

/// Draws motor 1's set, logged and twin speeds over time.
pub fn draw(path: &Path, title: &str, series: &MotorSeries) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |x: &dyn std::fmt::Display| PlotError(format!("{}: {x}", path.display()));
    let t1 = series.last().map_or(1.0, |s| s.0);
    let (lo, hi) = series.iter().fold((0.0f64, 0.0f64), |(lo, hi), s| {
        (lo.min(s.1).min(s.2).min(s.3), hi.max(s.1).max(s.2).max(s.3))
    });
    let pad = 0.05 * (hi - lo).max(1.0);
    let root = BitMapBackend::new(path, (1400, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t1, lo - pad..hi + pad)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("motor 1 speed (rad/s, motor side)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|x| e(&x))?;
    type Pick = fn(&MotorSample) -> f64;
    let lines: [(RGBColor, &str, Pick); 3] = [
        (RGBColor(150, 150, 150), "set", |s| s.1),
        (RGBColor(20, 20, 20), "logged", |s| s.2),
        (RGBColor(31, 119, 180), "twin", |s| s.3),
    ];
    for (colour, label, f) in lines {
        labelled_line(&mut chart, series.iter().map(|s| (s.0, f(s))), colour, label).map_err(|x| e(&x))?;
    }
    legend(&mut chart, SeriesLabelPosition::MiddleRight, 15).map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}
