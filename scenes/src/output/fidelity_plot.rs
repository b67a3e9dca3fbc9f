//! `kinematic-vs-dynamic.png`: one scene's trajectories at two fidelities in one figure.

use omni_runner::output::track_point::TrackPoint;
use omni_runner::output::trajectory_plot::{PlotError, draw_legend, draw_obstacles, ensure_font, floor_chart, rgb};
use omni_scene::Scene;
use plotters::prelude::*;
use std::path::Path;

/// Draws `kinematic` paths dashed and `dynamic` paths solid, per robot colour.
pub fn draw(
    path: &Path,
    scene: &Scene,
    kinematic: &[Vec<TrackPoint>],
    dynamic: &[Vec<TrackPoint>],
) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |e: &dyn std::fmt::Display| PlotError(format!("{}: {e}", path.display()));
    let all = kinematic.iter().chain(dynamic).flatten();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in all {
        (x0, x1, y0, y1) = (x0.min(p.x), x1.max(p.x), y0.min(p.y), y1.max(p.y));
    }
    for o in &scene.obstacles {
        let r = scene.obstacle_distance().unwrap_or(o.radius);
        (x0, x1, y0, y1) = (
            x0.min(o.position.x - r),
            x1.max(o.position.x + r),
            y0.min(o.position.y - r),
            y1.max(o.position.y + r),
        );
    }
    let pad = 0.08 * (x1 - x0).max(y1 - y0).max(0.5);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let w = 1400u32;
    let h = ((w as f64 - 120.0) * (y1 - y0) / (x1 - x0) + 120.0).clamp(450.0, 1300.0) as u32;
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let title = format!("{}: kinematic (dashed) vs dynamic (solid)", scene.name);
    let mut chart = floor_chart(&root, title, x0..x1, y0..y1).map_err(|x| e(&x))?;
    draw_obstacles(&mut chart, scene, 1).map_err(|x| e(&x))?;
    for (i, (k, d)) in kinematic.iter().zip(dynamic).enumerate() {
        let colour = rgb(scene.robots[i].colour);
        let pts = |t: &[TrackPoint]| t.iter().step_by(2).map(|p| (p.x, p.y)).collect::<Vec<_>>();
        chart
            .draw_series(DashedLineSeries::new(pts(k), 8, 6, colour.stroke_width(2)))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(LineSeries::new(pts(d), colour.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(format!("robot {}", i + 1))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3)));
        if let (Some(a), Some(b)) = (k.last(), d.last()) {
            chart
                .draw_series([
                    Circle::new((a.x, a.y), 5, colour.stroke_width(2)),
                    Circle::new((b.x, b.y), 5, colour.filled()),
                ])
                .map_err(|x| e(&x))?;
        }
    }
    draw_legend(&mut chart).map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}
