//! What the robot's own wheel-speed control reaches for a commanded speed, from the logs'
//! commanded and measured wheel speeds: each constant command's settled mean, and the line
//! `|reached| = gain |set| - deficit` through them (a dead zone of `deficit / gain`).

use super::compare_plot::{labelled_line, legend};
use super::lab_run::LabRun;
use omni_runner::output::trajectory_plot::{PlotError, ensure_font};
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// Commanded speeds below this (rad/s at the wheel shaft) are left out of the line: the
/// dead zone, where the wheel does not turn at all.
pub const FIT_FROM_RAD_S: f64 = 0.5;

/// One wheel held at one command: the command and the settled mean of the measured speed
/// (rad/s at the wheel shaft).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DrivePoint {
    /// Commanded shaft speed (rad/s).
    pub set: f64,
    /// Mean measured shaft speed once settled (rad/s).
    pub reached: f64,
    /// Mean magnitude of the motor current once settled (A), where logged.
    pub current: Option<f64>,
}

/// The line through the points above [`FIT_FROM_RAD_S`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DriveFit {
    /// Slope of reached against commanded speed.
    pub gain: f64,
    /// Speed lost at every command (rad/s at the shaft).
    pub deficit_rad_s: f64,
    /// Commands below this reach nothing (rad/s): `deficit / gain`.
    pub dead_zone_rad_s: f64,
    /// Standard deviation of the points about the line (rad/s).
    pub residual_sd_rad_s: f64,
    /// Points the line was fitted to.
    pub points: usize,
}

/// Each stretch of `run` with one constant command, per wheel: the mean measured speed
/// from `settle_s` after the command changed to the stretch's end (stretches of at least
/// `settle_s + 0.5` s only). Empty for logs without measured speeds.
pub fn settled_points(run: &LabRun, settle_s: f64) -> Vec<DrivePoint> {
    let mut out = Vec::new();
    let s = &run.samples;
    let mut start = 0;
    while start < s.len() {
        let mut end = start;
        while end + 1 < s.len() && s[end + 1].shaft_commands == s[start].shaft_commands {
            end += 1;
        }
        let t0 = s[start].t;
        if s[end].t - t0 >= settle_s + 0.5 {
            let settled: Vec<[f64; 3]> = s[start..=end]
                .iter()
                .filter(|x| x.t >= t0 + settle_s)
                .filter_map(|x| x.shaft_speeds)
                .collect();
            let currents: Vec<[f64; 3]> = s[start..=end]
                .iter()
                .filter(|x| x.t >= t0 + settle_s)
                .filter_map(|x| x.motor_currents)
                .collect();
            if !settled.is_empty() {
                for k in 0..3 {
                    let reached = settled.iter().map(|v| v[k]).sum::<f64>() / settled.len() as f64;
                    let current = (!currents.is_empty())
                        .then(|| currents.iter().map(|c| c[k].abs()).sum::<f64>() / currents.len() as f64);
                    out.push(DrivePoint {
                        set: s[start].shaft_commands[k],
                        reached,
                        current,
                    });
                }
            }
        }
        start = end + 1;
    }
    out
}

/// The least-squares line of `|reached|` on `|set|` over the points commanded at least
/// [`FIT_FROM_RAD_S`]; `None` with fewer than three such points or a degenerate spread.
pub fn fit(points: &[DrivePoint]) -> Option<DriveFit> {
    let used: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.set.abs() >= FIT_FROM_RAD_S && p.set.is_finite() && p.reached.is_finite())
        .map(|p| (p.set.abs(), p.reached.abs()))
        .collect();
    let n = used.len() as f64;
    if used.len() < 3 {
        return None;
    }
    let (mx, my) = used.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let sxx: f64 = used.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 1e-12 {
        return None;
    }
    let gain = used.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / sxx;
    let intercept = my - gain * mx;
    let residual = (used.iter().map(|p| (p.1 - gain * p.0 - intercept).powi(2)).sum::<f64>() / n).sqrt();
    Some(DriveFit {
        gain,
        deficit_rad_s: -intercept,
        dead_zone_rad_s: if gain > 0.0 { -intercept / gain } else { f64::NAN },
        residual_sd_rad_s: residual,
        points: used.len(),
    })
}

/// The figure: every point (reached against commanded, by magnitude), the identity and the
/// fitted line.
pub fn draw(path: &Path, points: &[DrivePoint], line: Option<&DriveFit>) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |x: &dyn std::fmt::Display| PlotError(format!("{}: {x}", path.display()));
    let top = points
        .iter()
        .map(|p| p.set.abs().max(p.reached.abs()))
        .filter(|v| v.is_finite())
        .fold(1.0f64, f64::max)
        * 1.05;
    let root = BitMapBackend::new(path, (900, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let title = match line {
        Some(f) => format!(
            "wheel speed reached: {:.3} |set| - {:.3} rad/s (dead zone {:.2} rad/s, sd {:.3}, {} points)",
            f.gain, f.deficit_rad_s, f.dead_zone_rad_s, f.residual_sd_rad_s, f.points
        ),
        None => "wheel speed reached against commanded".into(),
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..top, 0.0..top)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("|commanded| wheel shaft speed (rad/s)")
        .y_desc("|reached|, settled mean of the measured (rad/s)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|x| e(&x))?;
    chart
        .draw_series(
            points
                .iter()
                .map(|p| Circle::new((p.set.abs(), p.reached.abs()), 2, RGBColor(31, 119, 180).filled())),
        )
        .map_err(|x| e(&x))?;
    labelled_line(
        &mut chart,
        [(0.0, 0.0), (top, top)],
        RGBColor(150, 150, 150),
        "reached = set",
    )
    .map_err(|x| e(&x))?;
    if let Some(f) = line {
        let from = f.dead_zone_rad_s.max(0.0);
        let fitted = [(from, 0.0), (top, f.gain * top - f.deficit_rad_s)];
        labelled_line(&mut chart, fitted, RGBColor(214, 39, 40), "fitted line").map_err(|x| e(&x))?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft, 15).map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab_log::lab_run::LabSample;

    fn sample(t: f64, set: f64, reached: f64) -> LabSample {
        LabSample {
            t,
            shaft_commands: [set, -set, 0.0],
            servo_commands: None,
            body_command: [0.0; 3],
            camera: None,
            wheel_angles: None,
            shaft_speeds: Some([reached, -reached, 0.0]),
            motor_currents: Some([0.5, 0.5, 0.0]),
        }
    }

    #[test]
    fn each_held_command_gives_its_settled_mean_and_the_line_recovers_gain_and_deficit() {
        // A drive that reaches 0.9 |set| - 0.3: commands of 1, 2, 4 rad/s held 2 s each,
        // the first 0.4 s of each still accelerating (0 rad/s).
        let mut samples = Vec::new();
        for (k, set) in [1.0, 2.0, 4.0].into_iter().enumerate() {
            for i in 0..200 {
                let t = k as f64 * 2.0 + i as f64 * 0.01;
                let reached = if i < 40 { 0.0 } else { 0.9 * set - 0.3 };
                samples.push(sample(t, set, reached));
            }
        }
        let run = LabRun {
            file: "synthetic".into(),
            samples,
        };
        let points = settled_points(&run, 0.4);
        assert_eq!(points.len(), 9);
        assert!((points[3].reached - (0.9 * 2.0 - 0.3)).abs() < 1e-12, "{:?}", points[3]);
        assert!(
            (points[4].reached + (0.9 * 2.0 - 0.3)).abs() < 1e-12,
            "the sign is kept"
        );
        let f = fit(&points).unwrap();
        assert_eq!(f.points, 6, "the idle wheel's zero command is below the fit's range");
        assert!(
            (f.gain - 0.9).abs() < 1e-9 && (f.deficit_rad_s - 0.3).abs() < 1e-9,
            "{f:?}"
        );
        assert!((f.dead_zone_rad_s - 0.3 / 0.9).abs() < 1e-9 && f.residual_sd_rad_s < 1e-9);
        let dir = tempfile::tempdir().unwrap();
        draw(&dir.path().join("d.png"), &points, Some(&f)).unwrap();
        assert!(dir.path().join("d.png").metadata().unwrap().len() > 1000);
    }

    #[test]
    fn too_few_or_degenerate_points_give_no_line() {
        assert_eq!(fit(&[]), None);
        let same = [DrivePoint {
            set: 2.0,
            reached: 1.5,
            current: None,
        }; 5];
        assert_eq!(fit(&same), None);
        let short = LabRun {
            file: "s".into(),
            samples: (0..50).map(|i| sample(i as f64 * 0.01, 1.0, 0.8)).collect(),
        };
        assert!(
            settled_points(&short, 0.4).is_empty(),
            "0.5 s is shorter than settling + 0.5 s"
        );
    }
}
