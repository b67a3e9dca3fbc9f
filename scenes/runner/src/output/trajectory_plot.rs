//! `trajectories.png`: the thesis-style figure of a run, drawn with plotters.
//!
//! Paths are dashed, solid where an avoidance task was active (thesis figures 3.7, 5.8);
//! obstacles are filled discs with their `d_o` circles; final positions are the robots'
//! footprints, joined by the final formation's links; starts are crosses.

use super::summary::Summary;
use super::track_point::TrackPoint;
use omni_scene::{Colour, Scene};
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::OnceLock;

/// The figure could not be drawn or saved.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PlotError(pub String);

static FONT: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the bundled DejaVu Sans once (no system fonts needed).
pub fn ensure_font() -> Result<(), PlotError> {
    FONT.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../assets/DejaVuSans.ttf"),
        )
        .map_err(|_| "the bundled font could not be loaded".to_string())
    })
    .clone()
    .map_err(PlotError)
}

/// Screen colour of a marker colour (yellow darkened to show on white).
pub fn rgb(c: Colour) -> RGBColor {
    let [r, g, b] = c.screen_rgb();
    RGBColor(r, g, b)
}

/// Colours for robots whose markers do not tell them apart on paper (patterns, or
/// centres shared): one per robot, cycling past ten.
const ROBOT_PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Robot `i`'s colour in a figure: its centre colour when every robot's centre differs
/// (the thesis' layout), else a colour of its own, so that no two robots share one.
pub fn robot_colour(scene: &Scene, i: usize) -> RGBColor {
    let centre = scene.robots[i].colour;
    let unique = scene.markers == omni_scene::MarkerLayout::Colour
        && scene.robots.iter().filter(|r| r.colour == centre).count() == 1;
    if unique {
        rgb(centre)
    } else {
        ROBOT_PALETTE[i % ROBOT_PALETTE.len()]
    }
}

/// The target's colour in a figure: its marker's, or dark grey for the grey disc.
pub fn target_colour(scene: &Scene) -> RGBColor {
    scene
        .target
        .as_ref()
        .and_then(|t| t.colour)
        .map_or(RGBColor(80, 80, 80), rgb)
}

/// A closed polygon approximating the circle of radius `r` (m) around `c`.
pub fn circle(c: (f64, f64), r: f64) -> Vec<(f64, f64)> {
    (0..=72)
        .map(|i| i as f64 * std::f64::consts::TAU / 72.0)
        .map(|a| (c.0 + r * a.cos(), c.1 + r * a.sin()))
        .collect()
}

/// A chart of the floor in metres on `area`: the caption, margins, axes `x (m)` and
/// `y (m)` and a light grid that every figure of a run shares.
pub fn floor_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: String,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
) -> Result<FloorChart<'a, 'b>, String> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 26))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x, y)
        .map_err(|x| x.to_string())?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| x.to_string())?;
    Ok(chart)
}

/// The scene's obstacles on a floor chart: filled discs, and dashed red `d_o` circles
/// `d_o_stroke` px wide where the robots avoid obstacles.
pub fn draw_obstacles(chart: &mut FloorChart, scene: &Scene, d_o_stroke: u32) -> Result<(), String> {
    for o in &scene.obstacles {
        let c = (o.position.x, o.position.y);
        chart
            .draw_series(std::iter::once(Polygon::new(
                circle(c, o.radius),
                RGBColor(90, 90, 90).filled(),
            )))
            .map_err(|x| x.to_string())?;
        if let Some(d) = scene.obstacle_distance() {
            chart
                .draw_series(DashedLineSeries::new(circle(c, d), 6, 5, RED.stroke_width(d_o_stroke)))
                .map_err(|x| x.to_string())?;
        }
    }
    Ok(())
}

/// The legend of a floor chart, in its upper right corner.
pub fn draw_legend<'a, 'b: 'a>(chart: &mut FloorChart<'a, 'b>) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| x.to_string())
}

/// The chart [`floor_chart`] draws on.
pub type FloorChart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The points of `track` at least `min_step` (m) apart, always keeping both ends.
fn thin(track: &[TrackPoint], min_step: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(track.len());
    for (i, p) in track.iter().enumerate() {
        let far = out.last().is_none_or(|q| (p.x - q.0).hypot(p.y - q.1) >= min_step);
        if far || i + 1 == track.len() {
            out.push((p.x, p.y));
        }
    }
    out
}

/// The widest area a figure draws (m): past it plotters' axis ticks take minutes and the
/// robots are less than a pixel.
pub const MAX_DRAWN_SPAN: f64 = 1e5;

/// The floor window of a figure (m) and its size (px): everything drawn fits, and one
/// metre is as long in x as in y.
struct FigureFrame {
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    /// Width of the plot area (px).
    plot_w: f64,
    /// The image (px).
    size: (u32, u32),
}

impl FigureFrame {
    /// Bounds over the tracks (with the chassis), obstacles (with `d_o`), target and arena,
    /// padded and widened to equal scales; an error when they span more than
    /// [`MAX_DRAWN_SPAN`].
    fn fit(scene: &Scene, tracks: &[Vec<TrackPoint>]) -> Result<Self, String> {
        let d_o = scene.obstacle_distance().unwrap_or(0.0);
        let foot = scene.profile.footprint_radius;
        let mut lo = (f64::INFINITY, f64::INFINITY);
        let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        let mut grow = |x: f64, y: f64, r: f64| {
            lo = (lo.0.min(x - r), lo.1.min(y - r));
            hi = (hi.0.max(x + r), hi.1.max(y + r));
        };
        tracks.iter().flatten().for_each(|p| grow(p.x, p.y, foot));
        scene
            .obstacles
            .iter()
            .for_each(|o| grow(o.position.x, o.position.y, o.radius.max(d_o)));
        if let Some(t) = &scene.target {
            grow(t.position.x, t.position.y, 0.1);
        }
        if let Some(a) = scene.arena {
            grow(a[0], a[1], 0.0);
            grow(a[2], a[3], 0.0);
        }
        let span = (hi.0 - lo.0).max(hi.1 - lo.1);
        if !(span.is_finite() && span <= MAX_DRAWN_SPAN) {
            return Err(format!(
                "the run spans {} m, more than the {MAX_DRAWN_SPAN} m a plot of millimetre tracks can show; the logs are written (run with --no-plot to skip the figure)",
                omni_scene::number(span)
            ));
        }
        let pad = 0.06 * span.max(0.5);
        let (mut x0, mut x1, mut y0, mut y1) = (lo.0 - pad, hi.0 + pad, lo.1 - pad, hi.1 + pad);
        let (plot_w, plot_h_max, plot_h_min) = (1300.0, 1100.0, 350.0);
        let mut plot_h = plot_w * (y1 - y0) / (x1 - x0);
        if plot_h > plot_h_max {
            let want = (y1 - y0) * plot_w / plot_h_max;
            let c = 0.5 * (x0 + x1);
            (x0, x1) = (c - want / 2.0, c + want / 2.0);
            plot_h = plot_h_max;
        } else if plot_h < plot_h_min {
            let want = (x1 - x0) * plot_h_min / plot_w;
            let c = 0.5 * (y0 + y1);
            (y0, y1) = (c - want / 2.0, c + want / 2.0);
            plot_h = plot_h_min;
        }
        Ok(Self {
            x: x0..x1,
            y: y0..y1,
            plot_w,
            size: (plot_w as u32 + 120, plot_h as u32 + 170),
        })
    }
}

/// Draws the figure of a run into `path`.
pub fn draw(path: &Path, scene: &Scene, tracks: &[Vec<TrackPoint>], summary: &Summary) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |e: &dyn std::fmt::Display| PlotError(format!("{}: {e}", path.display()));
    let frame = FigureFrame::fit(scene, tracks).map_err(|x| e(&x))?;
    let (w, h) = frame.size;
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (main, footer) = root.split_vertically(h - 40);
    let title = format!(
        "{}: {} fidelity, {:.1} s",
        scene.name, summary.fidelity, summary.duration_s
    );
    // Thick polylines of many sub-pixel segments draw ragged; keep points ~2 px apart.
    let min_step = 2.0 * (frame.x.end - frame.x.start) / frame.plot_w;
    let mut chart = floor_chart(&main, title, frame.x, frame.y).map_err(|x| e(&x))?;
    draw_floor(&mut chart, scene, tracks).map_err(|x| e(&x))?;
    for (i, track) in tracks.iter().enumerate() {
        draw_track(&mut chart, scene, i, track, min_step).map_err(|x| e(&x))?;
    }
    if let Some(t) = &scene.target {
        let c = (t.position.x, t.position.y);
        let tc = target_colour(scene);
        chart
            .draw_series(std::iter::once(Cross::new(c, 10, tc.stroke_width(3))))
            .map_err(|x| e(&x))?
            .label("target")
            .legend(move |(x, y)| Cross::new((x + 10, y), 6, tc.stroke_width(3)));
    }
    draw_legend(&mut chart).map_err(|x| e(&x))?;
    footer
        .draw_text(
            &notes(scene, summary),
            &("sans-serif", 16).into_font().color(&BLACK),
            (20, 10),
        )
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// The arena's walls, the obstacles and the final formation's links.
fn draw_floor(chart: &mut FloorChart, scene: &Scene, tracks: &[Vec<TrackPoint>]) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    if let Some(a) = scene.arena {
        let walls = [(a[0], a[1]), (a[2], a[1]), (a[2], a[3]), (a[0], a[3]), (a[0], a[1])];
        chart
            .draw_series(std::iter::once(PathElement::new(
                walls,
                RGBColor(60, 60, 60).stroke_width(4),
            )))
            .map_err(|x| e(&x))?;
    }
    draw_obstacles(chart, scene, 2)?;
    for l in scene.formation.iter().flat_map(|f| f.graph.links()) {
        let end_of = |robot: usize| tracks.get(robot).and_then(|t| t.last());
        if let (Some(a), Some(b)) = (end_of(l.tail), end_of(l.head)) {
            chart
                .draw_series(LineSeries::new(
                    [(a.x, a.y), (b.x, b.y)],
                    RGBColor(160, 160, 160).stroke_width(2),
                ))
                .map_err(|x| e(&x))?;
        }
    }
    Ok(())
}

/// Robot `i`'s path (dashed, solid while it avoids), its start cross and its final
/// footprint, with its legend entry.
fn draw_track<'a, 'b: 'a>(
    chart: &mut FloorChart<'a, 'b>,
    scene: &Scene,
    i: usize,
    track: &[TrackPoint],
    min_step: f64,
) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let colour = robot_colour(scene, i);
    let marker = rgb(scene.robots[i].colour);
    // Runs of equal avoidance state; each run shares its end point with the next.
    let mut start = 0;
    while start + 1 < track.len() {
        let avoiding = track[start + 1].avoiding;
        let mut end = start + 1;
        while end + 1 < track.len() && track[end + 1].avoiding == avoiding {
            end += 1;
        }
        let pts = thin(&track[start..=end], min_step);
        if avoiding {
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(3)))
                .map_err(|x| e(&x))?;
        } else {
            chart
                .draw_series(DashedLineSeries::new(pts, 7, 5, colour.stroke_width(2)))
                .map_err(|x| e(&x))?;
        }
        start = end;
    }
    let (Some(first), Some(last)) = (track.first(), track.last()) else {
        return Ok(());
    };
    chart
        .draw_series(std::iter::once(Cross::new(
            (first.x, first.y),
            6,
            colour.stroke_width(2),
        )))
        .map_err(|x| e(&x))?;
    chart
        .draw_series(std::iter::once(Circle::new((last.x, last.y), 5, colour.filled())))
        .map_err(|x| e(&x))?
        .label(legend_label(scene, i))
        .legend(move |(x, y)| {
            // The robot's colour here, its marker's centre colour as a dot on it.
            EmptyElement::at((x, y))
                + Rectangle::new([(2, -6), (18, 6)], colour.filled())
                + Circle::new((10, 0), 3, marker.filled())
        });
    chart
        .draw_series(std::iter::once(PathElement::new(
            circle((last.x, last.y), scene.profile.footprint_radius),
            colour.stroke_width(2),
        )))
        .map_err(|x| e(&x))?;
    Ok(())
}

/// Robot `i`'s legend entry: its number, and its marker (centre colour, pattern code).
fn legend_label(scene: &Scene, i: usize) -> String {
    let centre = scene.robots[i].colour.name();
    if scene.markers == omni_scene::MarkerLayout::Pattern {
        let colours: Vec<Colour> = scene.robots.iter().map(|r| r.colour).collect();
        let code = omni_scene::marker_layout::robot_codes(&colours)[i];
        format!("robot {} ({centre} centre, code {code})", i + 1)
    } else {
        format!("robot {} ({centre})", i + 1)
    }
}

/// The footer: the legend of the line styles and the run's outcome.
fn notes(scene: &Scene, summary: &Summary) -> String {
    let mut notes = vec!["dashed: path, solid: avoidance active, x: start, circle: final footprint".to_string()];
    if let Some(f) = &summary.final_formation {
        notes.push(format!("formation '{}' error {:.4} m", f.shape, f.error_m));
    }
    if let Some(r) = &summary.min_robot_distance {
        notes.push(format!("closest robots {:.3} m", r.distance_m));
    }
    if let Some(o) = &summary.min_obstacle_distance {
        let d_o = scene.obstacle_distance().unwrap_or(0.0);
        notes.push(format!("closest to obstacle {:.3} m (d_o {:.2})", o.distance_m, d_o));
    }
    notes.join("   |   ")
}
