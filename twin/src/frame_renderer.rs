//! The synthetic overhead camera's renderer: marker outlines projected through the
//! calibration (lens distortion included) and filled with anti-aliasing by tiny-skia.
//!
//! Straight marker edges bend under distortion, so every outline is subdivided before
//! projection. Ground truth comes with every frame.

use crate::camera_calibration::CameraCalibration;
use serde::Serialize;
use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Transform};

/// Segments per straight marker edge and per circle, so distorted edges curve correctly.
const EDGE_SEGMENTS: usize = 8;
const CIRCLE_SEGMENTS: usize = 48;

/// The floor: a dull, unsaturated grey the colour ranges never match.
pub const FLOOR_RGB: [u8; 3] = [105, 105, 100];

/// What one robot shows the camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotMarkers {
    /// Robot index (0-based).
    pub robot: usize,
    /// Pose: x, y (m), yaw (rad).
    pub pose: [f64; 3],
    /// Height of the top plate (m).
    pub height: f64,
    /// Centre square colour (RGB).
    pub colour: [u8; 3],
    /// Centre square side (m).
    pub centre_size: f64,
    /// Heading disc: distance ahead of the centre (m), diameter (m), colour (RGB).
    pub heading_offset: f64,
    /// Heading disc diameter (m).
    pub heading_diameter: f64,
    /// Heading disc colour (RGB).
    pub heading_colour: [u8; 3],
}

/// A coloured disc: an obstacle or a target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiscMarker {
    /// Centre (m).
    pub centre: [f64; 2],
    /// Radius (m).
    pub radius: f64,
    /// Height of its top (m).
    pub height: f64,
    /// Colour (RGB).
    pub colour: [u8; 3],
}

/// Everything in view.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FrameScene {
    /// Robots.
    pub robots: Vec<RobotMarkers>,
    /// Obstacles and targets.
    pub discs: Vec<DiscMarker>,
}

/// Where a marker's centre landed in the image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MarkerTruth {
    /// Robot (robots) or disc index.
    pub index: usize,
    /// World position of the marker centre (m).
    pub world: [f64; 3],
    /// Its projection (px), distortion included.
    pub pixel: [f64; 2],
    /// Yaw (rad), robots only.
    pub psi: Option<f64>,
}

/// A rendered RGB8 frame (row-major, 3 bytes a pixel) with its ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedFrame {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// RGB8 pixels.
    pub rgb: Vec<u8>,
    /// Robot centre markers.
    pub robots: Vec<MarkerTruth>,
    /// Discs.
    pub discs: Vec<MarkerTruth>,
}

fn fill(pixmap: &mut Pixmap, outline: &[[f64; 2]], rgb: [u8; 3]) {
    let mut pb = PathBuilder::new();
    for (i, p) in outline.iter().enumerate() {
        if i == 0 {
            pb.move_to(p[0] as f32, p[1] as f32);
        } else {
            pb.line_to(p[0] as f32, p[1] as f32);
        }
    }
    pb.close();
    if let Some(path) = pb.finish() {
        let mut paint = Paint::default();
        paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
        paint.anti_alias = true;
        // OpenCV puts pixel (i, j)'s centre at (i, j); tiny-skia at (i + 0.5, j + 0.5).
        pixmap.fill_path(
            &path,
            &paint,
            FillRule::Winding,
            Transform::from_translate(0.5, 0.5),
            None,
        );
    }
}

/// Renders `scene` as the camera of `calib` sees it (no degradations).
pub fn render(calib: &CameraCalibration, scene: &FrameScene) -> RenderedFrame {
    let [w, h] = calib.image_size;
    let mut pixmap = Pixmap::new(w, h).expect("validated image size");
    pixmap.fill(tiny_skia::Color::from_rgba8(
        FLOOR_RGB[0],
        FLOOR_RGB[1],
        FLOOR_RGB[2],
        255,
    ));
    let r = calib.rotation();
    let project = |pts: &mut dyn Iterator<Item = [f64; 3]>| -> Option<Vec<[f64; 2]>> {
        pts.map(|p| calib.project_with(&r, p)).collect()
    };
    let circle = |c: [f64; 2], radius: f64, z: f64| {
        (0..CIRCLE_SEGMENTS).map(move |i| {
            let a = i as f64 * std::f64::consts::TAU / CIRCLE_SEGMENTS as f64;
            [c[0] + radius * a.cos(), c[1] + radius * a.sin(), z]
        })
    };
    let mut discs = Vec::new();
    for (i, d) in scene.discs.iter().enumerate() {
        if let Some(outline) = project(&mut circle(d.centre, d.radius, d.height)) {
            fill(&mut pixmap, &outline, d.colour);
        }
        let world = [d.centre[0], d.centre[1], d.height];
        if let Some(pixel) = calib.project_with(&r, world) {
            discs.push(MarkerTruth {
                index: i,
                world,
                pixel,
                psi: None,
            });
        }
    }
    let mut robots = Vec::new();
    for m in &scene.robots {
        let [x, y, psi] = m.pose;
        let (s, c) = psi.sin_cos();
        let half = m.centre_size / 2.0;
        let corners = [[-half, -half], [half, -half], [half, half], [-half, half]];
        let square = (0..4).flat_map(|k| {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            (0..EDGE_SEGMENTS).map(move |j| {
                let t = j as f64 / EDGE_SEGMENTS as f64;
                let (bx, by) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
                [x + c * bx - s * by, y + s * bx + c * by, m.height]
            })
        });
        if let Some(outline) = project(&mut square.into_iter()) {
            fill(&mut pixmap, &outline, m.colour);
        }
        let head = [x + c * m.heading_offset, y + s * m.heading_offset];
        if let Some(outline) = project(&mut circle(head, m.heading_diameter / 2.0, m.height)) {
            fill(&mut pixmap, &outline, m.heading_colour);
        }
        let world = [x, y, m.height];
        if let Some(pixel) = calib.project_with(&r, world) {
            robots.push(MarkerTruth {
                index: m.robot,
                world,
                pixel,
                psi: Some(psi),
            });
        }
    }
    // tiny-skia stores premultiplied RGBA; everything here is opaque, so RGB is direct.
    let rgb = pixmap.data().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    RenderedFrame {
        width: w,
        height: h,
        rgb,
        robots,
        discs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(x: f64, y: f64) -> RobotMarkers {
        RobotMarkers {
            robot: 0,
            pose: [x, y, 0.0],
            height: 0.12,
            colour: [0, 200, 0],
            centre_size: 0.06,
            heading_offset: 0.08,
            heading_diameter: 0.04,
            heading_colour: [255, 230, 0],
        }
    }

    #[test]
    fn markers_land_where_the_calibration_projects_them() {
        let c = CameraCalibration::default_lab();
        let f = render(
            &c,
            &FrameScene {
                robots: vec![robot(0.3, -0.2)],
                discs: vec![],
            },
        );
        assert_eq!(f.rgb.len(), 640 * 480 * 3);
        let [u, v] = f.robots[0].pixel;
        let at = |u: f64, v: f64| {
            let i = (v as usize * 640 + u as usize) * 3;
            [f.rgb[i], f.rgb[i + 1], f.rgb[i + 2]]
        };
        assert_eq!(at(u, v), [0, 200, 0], "centre square under its projected centre");
        assert_eq!(at(5.0, 5.0), FLOOR_RGB);
        let head = c.project([0.38, -0.2, 0.12]).unwrap();
        assert_eq!(at(head[0], head[1]), [255, 230, 0], "heading disc ahead of the centre");
    }
}
