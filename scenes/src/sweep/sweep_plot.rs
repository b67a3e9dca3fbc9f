//! `sweep.png`: each run's closest robot approach (with its run's `d_c`) and final
//! formation error against the first swept field (or the repeat, without one), each run
//! marked by its outcome: safe, a breach of a safety distance without a touch, a contact,
//! a missed target, a failed run.

use super::SweepRow;
use omni_runner::output::trajectory_plot::{PlotError, ensure_font};
use plotters::prelude::*;
use std::path::Path;

const OK: RGBColor = RGBColor(31, 119, 180);
const BREACH: RGBColor = RGBColor(255, 127, 14);
const CONTACT: RGBColor = RGBColor(214, 39, 40);
const MISSED: RGBColor = RGBColor(148, 103, 189);
const FAILED: RGBColor = RGBColor(0, 0, 0);
const SAFETY: RGBColor = RGBColor(110, 110, 110);

/// How a run is marked: by its outcome.
fn mark(outcome: &str) -> RGBColor {
    match outcome {
        "ok" => OK,
        "breach" => BREACH,
        "contact" => CONTACT,
        "missed-target" => MISSED,
        _ => FAILED,
    }
}

/// The caption's key of the marks.
const KEY: &str = "blue: safe, orange: breach of d_c or d_o (no touch), red: contact, purple: missed target, black: failed; grey: each run's d_c";

/// One plotted figure of a row.
type Figure = fn(&SweepRow) -> Option<f64>;

/// Draws the figure for `rows`; `field` names the x axis (the first swept field).
pub fn draw(path: &Path, field: Option<&str>, rows: &[SweepRow]) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |x: &dyn std::fmt::Display| PlotError(format!("{}: {x}", path.display()));
    // x: the first value as a number where every row has one, else the value's rank.
    let numeric: Option<Vec<f64>> = rows
        .iter()
        .map(|r| r.values.first().and_then(|v| v.parse::<f64>().ok()))
        .collect();
    let xs: Vec<f64> = match (field, numeric) {
        (Some(_), Some(v)) => v,
        (Some(_), None) => {
            let mut names: Vec<&String> = rows.iter().filter_map(|r| r.values.first()).collect();
            names.dedup();
            rows.iter()
                .map(|r| names.iter().position(|n| Some(*n) == r.values.first()).unwrap_or(0) as f64)
                .collect()
        }
        (None, _) => rows.iter().map(|r| r.repeat as f64).collect(),
    };
    let x_name = field.unwrap_or("repeat");
    let (lo, hi) = xs.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
    let (x0, x1) = if rows.is_empty() {
        (0.0, 1.0)
    } else {
        (lo - pad, hi + pad)
    };
    let root = BitMapBackend::new(path, (1100, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let series: [(&str, Figure); 2] = [
        ("closest robot pair (m)", |r| r.min_robot_distance_m),
        ("final formation error (m)", |r| r.formation_error_m),
    ];
    let (root, footer) = root.split_vertically(770);
    footer
        .draw_text(KEY, &("sans-serif", 15).into_font().color(&BLACK), (20, 6))
        .map_err(|x| e(&x))?;
    let panels = root.split_evenly((2, 1));
    // Each run's d_c: its closest approach less its margin.
    let safety: Vec<(f64, f64)> = rows
        .iter()
        .zip(&xs)
        .filter_map(|(r, &x)| Some((x, r.min_robot_distance_m? - r.min_robot_margin_m?)))
        .collect();
    for (k, (area, (label, value))) in panels.iter().zip(series).enumerate() {
        let pts: Vec<(f64, f64, RGBColor)> = rows
            .iter()
            .zip(&xs)
            .filter_map(|(r, &x)| value(r).map(|v| (x, v, mark(&r.outcome))))
            .collect();
        let drawn_safety = if k == 0 { &safety[..] } else { &[] };
        let top = pts
            .iter()
            .map(|p| p.1)
            .chain(drawn_safety.iter().map(|s| s.1))
            .fold(0.0f64, f64::max)
            .max(1e-3)
            * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{label} per run ({} runs)", rows.len()), ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, 0.0..top)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(x_name)
            .y_desc(label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|x| e(&x))?;
        // The safety distance as a short level mark at each run's x.
        let half = 0.012 * (x1 - x0);
        chart
            .draw_series(
                drawn_safety
                    .iter()
                    .map(|&(x, d)| PathElement::new([(x - half, d), (x + half, d)], SAFETY.stroke_width(2))),
            )
            .map_err(|x| e(&x))?;
        chart
            .draw_series(pts.iter().map(|&(x, y, c)| Circle::new((x, y), 4, c.filled())))
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))
}
