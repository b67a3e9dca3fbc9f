//! The synthetic overhead camera's renderer: marker outlines projected through the
//! calibration (lens distortion included) and filled with anti-aliasing by tiny-skia.
//!
//! Straight marker edges bend under distortion, so every outline is subdivided before
//! projection. Ground truth comes with every frame.

use crate::camera_calibration::CameraCalibration;
pub use omni_twin_model::frame_scene::{DiscMarker, FrameScene, MAX_PATTERN_DOTS, PatternDot, RobotMarkers};
use serde::Serialize;
use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Transform};

/// Segments per straight marker edge and per circle, so distorted edges curve correctly.
const EDGE_SEGMENTS: usize = 8;
const CIRCLE_SEGMENTS: usize = 48;

/// The floor: a dull, unsaturated grey the colour ranges never match.
pub const FLOOR_RGB: [u8; 3] = [105, 105, 100];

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

/// Draws every marker with robots moved `dt` seconds along their velocity.
fn draw(pixmap: &mut Pixmap, calib: &CameraCalibration, scene: &FrameScene, dt: f64) {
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
    for d in &scene.discs {
        if let Some(outline) = project(&mut circle(d.centre, d.radius, d.height)) {
            fill(pixmap, &outline, d.colour);
        }
    }
    for m in &scene.robots {
        let [x, y, psi] = pose_at(m, dt);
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
            fill(pixmap, &outline, m.colour);
        }
        let head = [x + c * m.heading_offset, y + s * m.heading_offset];
        if let Some(outline) = project(&mut circle(head, m.heading_diameter / 2.0, m.height)) {
            fill(pixmap, &outline, m.heading_colour);
        }
        for d in m.dots.iter().flatten() {
            let [ox, oy] = d.offset;
            let at = [x + c * ox - s * oy, y + s * ox + c * oy];
            if let Some(outline) = project(&mut circle(at, d.diameter / 2.0, m.height)) {
                fill(pixmap, &outline, d.colour);
            }
        }
    }
}

/// A circle's outline at height `z`.
fn circle(c: [f64; 2], radius: f64, z: f64) -> impl Iterator<Item = [f64; 3]> {
    (0..CIRCLE_SEGMENTS).map(move |i| {
        let a = i as f64 * std::f64::consts::TAU / CIRCLE_SEGMENTS as f64;
        [c[0] + radius * a.cos(), c[1] + radius * a.sin(), z]
    })
}

/// A robot's pose `dt` seconds on at its constant velocity.
fn pose_at(m: &RobotMarkers, dt: f64) -> [f64; 3] {
    let [x, y, psi] = m.pose;
    let [vx, vy, w] = m.velocity;
    [x + vx * dt, y + vy * dt, psi + w * dt]
}

/// Where the centres of `scene`'s markers project.
fn truth(calib: &CameraCalibration, scene: &FrameScene) -> (Vec<MarkerTruth>, Vec<MarkerTruth>) {
    let r = calib.rotation();
    let discs = scene
        .discs
        .iter()
        .enumerate()
        .filter_map(|(i, d)| {
            let world = [d.centre[0], d.centre[1], d.height];
            calib.project_with(&r, world).map(|pixel| MarkerTruth {
                index: i,
                world,
                pixel,
                psi: None,
            })
        })
        .collect();
    let robots = scene
        .robots
        .iter()
        .filter_map(|m| {
            let world = [m.pose[0], m.pose[1], m.height];
            calib.project_with(&r, world).map(|pixel| MarkerTruth {
                index: m.robot,
                world,
                pixel,
                psi: Some(m.pose[2]),
            })
        })
        .collect();
    (robots, discs)
}

/// Drops the alpha byte of opaque RGBA.
fn rgba_to_rgb(rgba: &[u8]) -> Vec<u8> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { rgba_to_rgb_avx2(rgba) };
    }
    rgba_to_rgb_any(rgba)
}

/// [`rgba_to_rgb`] with one byte shuffle per four pixels (SSSE3's `pshufb`, part of AVX2).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rgba_to_rgb_avx2(rgba: &[u8]) -> Vec<u8> {
    use std::arch::x86_64::{__m128i, _mm_loadu_si128, _mm_setr_epi8, _mm_shuffle_epi8, _mm_storeu_si128};
    let n = rgba.len() / 4;
    let mut rgb = vec![0u8; n * 3];
    // Bytes 0-11 are the four pixels' colours; 12-15 are zeros the next store overwrites.
    let keep = _mm_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
    let mut i = 0;
    // A block reads 16 bytes at 4i and writes 16 at 3i: both in bounds while i + 6 <= n.
    while i + 6 <= n {
        // SAFETY: 4i + 16 <= 4n = rgba's length and 3i + 16 <= 3n = rgb's (i + 6 <= n);
        // unaligned loads and stores.
        unsafe {
            let v = _mm_loadu_si128(rgba.as_ptr().add(4 * i) as *const __m128i);
            _mm_storeu_si128(rgb.as_mut_ptr().add(3 * i) as *mut __m128i, _mm_shuffle_epi8(v, keep));
        }
        i += 4;
    }
    for k in i..n {
        rgb[3 * k..3 * k + 3].copy_from_slice(&rgba[4 * k..4 * k + 3]);
    }
    rgb
}

#[inline(always)]
fn rgba_to_rgb_any(rgba: &[u8]) -> Vec<u8> {
    let mut rgb = vec![0u8; rgba.len() / 4 * 3];
    // Four pixels at a time: four words in, their 12 colour bytes packed into three words.
    let (blocks, rest) = (rgba.len() / 16, rgba.len() / 4 % 4);
    for (o, p) in rgb.chunks_exact_mut(12).zip(rgba.chunks_exact(16)) {
        let word = |k: usize| u32::from_le_bytes([p[4 * k], p[4 * k + 1], p[4 * k + 2], p[4 * k + 3]]);
        let (a, b, c, d) = (word(0), word(1), word(2), word(3));
        o[0..4].copy_from_slice(&(a & 0x00ff_ffff | b << 24).to_le_bytes());
        o[4..8].copy_from_slice(&((b >> 8) & 0xffff | c << 16).to_le_bytes());
        o[8..12].copy_from_slice(&((c >> 16) & 0xff | d << 8).to_le_bytes());
    }
    for k in 0..rest {
        let (i, j) = ((blocks * 4 + k) * 4, (blocks * 4 + k) * 3);
        rgb[j..j + 3].copy_from_slice(&rgba[i..i + 3]);
    }
    rgb
}

thread_local! {
    /// The last frame's canvas of this thread, reused: a fresh 5 MB canvas a frame costs
    /// the kernel's page faults and a zeroing pass that `draw`'s own fill repeats.
    static CANVAS: std::cell::RefCell<Option<Pixmap>> = const { std::cell::RefCell::new(None) };
}

/// Renders `scene` as the camera of `calib` sees it in an instant (no degradations).
pub fn render(calib: &CameraCalibration, scene: &FrameScene) -> RenderedFrame {
    render_exposure(calib, scene, 0.0, 1)
}

/// Renders `scene` over an exposure of `exposure` seconds centred on its poses: the mean
/// of `samples` instants, so moving markers smear as they do on a sensor (motion blur).
/// Ground truth is the pose at the exposure's centre.
pub fn render_exposure(calib: &CameraCalibration, scene: &FrameScene, exposure: f64, samples: u32) -> RenderedFrame {
    let [w, h] = calib.image_size;
    let mut pixmap = CANVAS
        .with_borrow_mut(Option::take)
        .filter(|p| (p.width(), p.height()) == (w, h))
        .unwrap_or_else(|| Pixmap::new(w, h).expect("validated image size"));
    let moving = scene.robots.iter().any(|m| m.velocity != [0.0; 3]);
    let samples = if exposure > 0.0 && moving { samples.max(1) } else { 1 };
    let rgb = if samples == 1 {
        draw(&mut pixmap, calib, scene, 0.0);
        // tiny-skia stores premultiplied RGBA; everything here is opaque, so RGB is direct.
        rgba_to_rgb(pixmap.data())
    } else {
        let mut sum = vec![0u16; w as usize * h as usize * 3];
        for k in 0..samples {
            let dt = exposure * ((k as f64 + 0.5) / samples as f64 - 0.5);
            draw(&mut pixmap, calib, scene, dt);
            for (acc, p) in sum.chunks_exact_mut(3).zip(pixmap.data().chunks_exact(4)) {
                for c in 0..3 {
                    acc[c] += p[c] as u16;
                }
            }
        }
        let half = samples as u16 / 2;
        sum.iter().map(|&s| ((s + half) / samples as u16) as u8).collect()
    };
    // `draw` fills the whole canvas first, so the next frame may start from this one.
    CANVAS.set(Some(pixmap));
    let (robots, discs) = truth(calib, scene);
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

    #[test]
    fn dropping_alpha_four_pixels_at_a_time_keeps_every_colour_byte() {
        // Lengths around the blocks of four and the last block the shuffle may write.
        for pixels in [0usize, 1, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 1001] {
            let rgba: Vec<u8> = (0..pixels * 4).map(|i| (i * 37 % 251) as u8).collect();
            let want: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| p[..3].to_vec()).collect();
            assert_eq!(rgba_to_rgb(&rgba), want, "{pixels} pixels");
            assert_eq!(rgba_to_rgb_any(&rgba), want, "{pixels} pixels");
        }
    }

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
            velocity: [0.0; 3],
            dots: [None; MAX_PATTERN_DOTS],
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

    #[test]
    fn moving_markers_smear_over_the_exposure() {
        let c = CameraCalibration::default_lab();
        let mut m = robot(0.0, 0.0);
        m.velocity = [1.0, 0.0, 0.0];
        let scene = FrameScene {
            robots: vec![m],
            discs: vec![],
        };
        let still = render(&c, &scene);
        let smeared = render_exposure(&c, &scene, 0.04, 16);
        assert_eq!(still.robots, smeared.robots, "truth at the exposure centre");
        // 15 mm behind the square: floor when still, part green when it moves 40 mm.
        let p = c.project([-0.045, 0.0, 0.12]).unwrap();
        let i = (p[1].round() as usize * 640 + p[0].round() as usize) * 3;
        assert_eq!(&still.rgb[i..i + 3], &FLOOR_RGB);
        let g = smeared.rgb[i + 1];
        assert!(
            g > FLOOR_RGB[1] + 10 && g < 190,
            "a blend of floor and marker: {:?}",
            &smeared.rgb[i..i + 3]
        );
    }
}
