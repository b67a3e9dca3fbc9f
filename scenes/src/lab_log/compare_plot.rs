//! The comparison's figures: lab and twin trajectories overlaid for a few runs, and speed
//! ratio against commanded direction as a polar plot.

use super::run_comparison::{ComparedTracks, RunComparison};
use omni_runner::output::trajectory_plot::{PlotError, circle, ensure_font};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

const LAB: RGBColor = RGBColor(20, 20, 20);
const TWIN: RGBColor = RGBColor(31, 119, 180);
const KINEMATIC: RGBColor = RGBColor(150, 150, 150);
const ODOMETRY: RGBColor = RGBColor(255, 127, 14);

/// A chart in metres or seconds on both axes, drawn into a PNG.
pub(super) type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws `points` as a 2 px line labelled `label` in the legend.
pub(super) fn labelled_line(
    chart: &mut Chart,
    points: impl IntoIterator<Item = (f64, f64)>,
    colour: RGBColor,
    label: &str,
) -> Result<(), String> {
    chart
        .draw_series(LineSeries::new(points, colour.stroke_width(2)))
        .map_err(|x| x.to_string())?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    Ok(())
}

/// Draws the legend at `position` with `size` px text.
pub(super) fn legend<'a>(chart: &mut Chart<'a, 'a>, position: SeriesLabelPosition, size: u32) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", size))
        .draw()
        .map_err(|x| x.to_string())
}

/// Up to four runs, evenly spread over the batch, each in its own panel.
pub fn overlays(path: &Path, runs: &[RunComparison], tracks: &[ComparedTracks]) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |x: &dyn std::fmt::Display| PlotError(format!("{}: {x}", path.display()));
    let root = BitMapBackend::new(path, (1400, 1100)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let panels = root.split_evenly((2, 2));
    let n = runs.len().min(4);
    for (k, area) in panels.iter().enumerate().take(n) {
        let i = if n > 1 { k * (runs.len() - 1) / (n - 1) } else { 0 };
        let (r, t) = (&runs[i], &tracks[i]);
        let all = t.lab.iter().chain(&t.twin).chain(&t.kinematic).chain(&t.odometry);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in all {
            (x0, x1, y0, y1) = (x0.min(p.0), x1.max(p.0), y0.min(p.1), y1.max(p.1));
        }
        // Equal scales: pad the shorter side.
        let side = (x1 - x0).max(y1 - y0).max(0.2) * 1.1;
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let name = Path::new(&r.file)
            .file_name()
            .map_or(r.file.clone(), |f| f.to_string_lossy().into_owned());
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!(
                    "{name}: {:.0} deg, {:.1} m/s; twin {:.3} m, kinematic {:.3} m final",
                    r.direction_deg, r.speed_mps, r.twin_final_error_m, r.kinematic_final_error_m
                ),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(cx - side / 2.0..cx + side / 2.0, cy - side / 2.0..cy + side / 2.0)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|x| e(&x))?;
        for (pts, colour, label) in [
            (&t.kinematic, KINEMATIC, "kinematic replay"),
            (&t.odometry, ODOMETRY, "wheel odometry"),
            (&t.twin, TWIN, "twin"),
            (&t.lab, LAB, "lab camera"),
        ] {
            if pts.is_empty() {
                continue;
            }
            labelled_line(&mut chart, pts.iter().copied(), colour, label).map_err(|x| e(&x))?;
        }
        legend(&mut chart, SeriesLabelPosition::MiddleRight, 13).map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))
}

/// Speed ratio (distance / commanded distance) at each run's commanded direction: lab,
/// twin and kinematic replay.
pub fn polar(path: &Path, runs: &[RunComparison]) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |x: &dyn std::fmt::Display| PlotError(format!("{}: {x}", path.display()));
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "speed ratio against commanded direction (robot frame)",
            ("sans-serif", 22),
        )
        .margin(20)
        .build_cartesian_2d(-1.15..1.15, -1.15..1.15)
        .map_err(|x| e(&x))?;
    for r in [0.25, 0.5, 0.75, 1.0] {
        chart
            .draw_series(std::iter::once(PathElement::new(
                circle((0.0, 0.0), r),
                RGBColor(215, 215, 215),
            )))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{r}"),
                (r * 0.707 + 0.01, r * 0.707),
                ("sans-serif", 13),
            )))
            .map_err(|x| e(&x))?;
    }
    for deg in (0..360).step_by(30) {
        let a = (deg as f64).to_radians();
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (1.05 * a.cos(), 1.05 * a.sin())],
                RGBColor(230, 230, 230),
            )))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{deg}"),
                (1.1 * a.cos() - 0.03, 1.1 * a.sin() + 0.02),
                ("sans-serif", 14),
            )))
            .map_err(|x| e(&x))?;
    }
    let at = |ratio: f64, deg: f64| {
        let a = deg.to_radians();
        (ratio * a.cos(), ratio * a.sin())
    };
    for (colour, label, f) in [
        (
            KINEMATIC,
            "kinematic replay",
            (|r: &RunComparison| r.kinematic_speed_ratio) as fn(&RunComparison) -> f64,
        ),
        (LAB, "lab", |r: &RunComparison| r.lab_speed_ratio),
        (TWIN, "twin", |r: &RunComparison| r.twin_speed_ratio),
    ] {
        // A ratio off the chart (a run that did not move, a corrupt log) is left out, not
        // handed to the backend as an infinite coordinate.
        chart
            .draw_series(
                runs.iter()
                    .filter(|r| f(r).is_finite() && f(r).abs() <= 1.15 && r.direction_deg.is_finite())
                    .map(|r| Circle::new(at(f(r), r.direction_deg), 3, colour.filled())),
            )
            .map_err(|x| e(&x))?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight, 15).map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}
