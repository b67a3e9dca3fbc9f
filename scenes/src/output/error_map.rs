//! `error_map_<preset>.png`: the tracker's position error over the image plane, one dot
//! per robot and frame at its marker's pixel, coloured by error; misses are black crosses.

use omni_runner::output::trajectory_plot::{PlotError, ensure_font};
use omni_vision_check::VisionReport;
use plotters::prelude::*;
use std::path::Path;

/// Blue (no error) through green and yellow to red (`full_scale` and above).
fn heat(error: f64, full_scale: f64) -> RGBColor {
    let t = (error / full_scale).clamp(0.0, 1.0);
    let stops = [(40, 60, 220), (40, 180, 90), (240, 200, 40), (220, 40, 40)];
    let x = t * 3.0;
    let i = (x.floor() as usize).min(2);
    let f = x - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draws `report`'s samples over a `width x height` image plane into `path`.
pub fn draw(path: &Path, report: &VisionReport, width: u32, height: u32) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |e: &dyn std::fmt::Display| PlotError(format!("{}: {e}", path.display()));
    let full_scale = report.position_mm[2].max(1.0);
    let root = BitMapBackend::new(path, (1000, 860)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (plot, legend) = root.split_vertically(800);
    let mut chart = ChartBuilder::on(&plot)
        .caption(
            format!(
                "{}: position error over the image, {} frames ({} delivered)",
                report.preset, report.frames, report.delivered
            ),
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..width as f64, height as f64..0.0)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .max_light_lines(1)
        .x_desc("u (px)")
        .y_desc("v (px)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|x| e(&x))?;
    chart
        .draw_series(report.samples.iter().filter_map(|s| {
            s.error
                .map(|err| Circle::new((s.u, s.v), 3, heat(err * 1e3, full_scale).filled()))
        }))
        .map_err(|x| e(&x))?;
    chart
        .draw_series(
            report
                .samples
                .iter()
                .filter(|s| s.error.is_none())
                .map(|s| Cross::new((s.u, s.v), 5, BLACK.stroke_width(2))),
        )
        .map_err(|x| e(&x))?;
    let text = format!(
        "position median {:.2} / p95 {:.2} / max {:.2} mm   heading median {:.2} / p95 {:.2} / max {:.2} deg   detected {:.1} %   false positives {}",
        report.position_mm[0],
        report.position_mm[1],
        report.position_mm[2],
        report.heading_deg[0],
        report.heading_deg[1],
        report.heading_deg[2],
        report.detection_rate * 100.0,
        report.false_positives
    );
    legend
        .draw(&Text::new(text, (20, 5), ("sans-serif", 15)))
        .map_err(|x| e(&x))?;
    for k in 0..=10 {
        let v = full_scale * k as f64 / 10.0;
        let x = 20 + k * 70;
        legend
            .draw(&Rectangle::new([(x, 30), (x + 70, 45)], heat(v, full_scale).filled()))
            .map_err(|x| e(&x))?;
        legend
            .draw(&Text::new(format!("{v:.1}"), (x, 48), ("sans-serif", 13)))
            .map_err(|x| e(&x))?;
    }
    legend
        .draw(&Text::new("mm (crosses: not found)", (800, 32), ("sans-serif", 14)))
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}
