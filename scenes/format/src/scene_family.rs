//! Generated scenes for scaling (the stress families): `ring_grid(n)`, a ring formation of
//! `n` robots on a square grid 1 m apart asked to spread to 1.1 m, collision avoidance on;
//! `camera_grid(n)`, the same under the lab camera, each robot with its own marker.

use super::Scene;
use std::fmt::Write;
use std::path::Path;

/// The ring-grid scene of `n` robots (n >= 3) for `seconds` simulated seconds.
pub fn ring_grid(n: usize, seconds: f64) -> Scene {
    let cols = (n as f64).sqrt().ceil() as usize;
    let at = |i: usize, s: f64| [(i % cols) as f64 * s, (i / cols) as f64 * s];
    let top = format!(
        "name = \"ring-{n}\"\nduration = {seconds}\n[world]\nstep = 0.01\nspeed_limit = 0.085\nphysics_rate = 1000.0\n"
    );
    let t = ring_text(top, n, at, |_| "blue");
    Scene::parse(&t, Path::new("ring-grid.toml")).expect("the generated ring-grid scene is valid")
}

/// `top` (name, duration, world and camera) with the families' common part: controllers
/// with collision avoidance, a ring asked to spread from `at(i, 1.0)` to `at(i, 1.1)`, and
/// the robots at `at(i, 1.0)` in `colour(i)`.
fn ring_text(
    mut t: String,
    n: usize,
    at: impl Fn(usize, f64) -> [f64; 2],
    colour: impl Fn(usize) -> &'static str,
) -> String {
    t.push_str(
        "[controller]\nrate = 10.0\nheading_gain = 5.0\nobserver = { k_pos = 5.0, k_heading = 5.0 }\navoidance = \"thesis\"\n\
         collision = { distance = 0.3, gain = 1.0 }\n[formation]\ntopology = \"ring\"\n\
         [[formation.shapes]]\nname = \"spread\"\npositions = [",
    );
    for i in 0..n {
        let p = at(i, 1.1);
        let _ = write!(t, "[{}, {}],", p[0], p[1]);
    }
    t.push_str("]\n");
    for i in 0..n {
        let p = at(i, 1.0);
        let _ = write!(
            t,
            "[[robots]]\nstart = [{}, {}]\ncolour = \"{}\"\n",
            p[0],
            p[1],
            colour(i)
        );
    }
    t
}

/// Marker colours the camera tells apart (yellow marks headings).
const MARKER_COLOURS: [&str; 5] = ["blue", "red", "green", "cyan", "magenta"];

/// Columns of the large `full` family's grid (0.5 m apart; 11 x 6 fit the wide view).
const WIDE_COLUMNS: usize = 11;

/// The `full` stress family, for `seconds`: a ring formation asked to spread by a tenth.
/// - 3 to 5 robots: a row 0.45 m apart under the lab camera, one marker colour each (the
///   thesis' layout).
/// - 6 to 66 robots: a grid 0.5 m apart under a 1920x1080 camera, blue and red robots
///   numbered by marker patterns.
pub fn camera_grid(n: usize, seconds: f64) -> Result<Scene, String> {
    let wide = n > MARKER_COLOURS.len();
    if !(3..=WIDE_COLUMNS * 6).contains(&n) {
        return Err(format!(
            "{n} robots under the camera: a ring needs 3 and the 1920x1080 view holds {}",
            WIDE_COLUMNS * 6
        ));
    }
    let (cols, spacing) = if wide { (WIDE_COLUMNS.min(n), 0.5) } else { (n, 0.45) };
    let rows = n.div_ceil(cols);
    let at = |i: usize, scale: f64| {
        let (c, r) = ((i % cols) as f64, (i / cols) as f64);
        [
            (c - (cols - 1) as f64 / 2.0) * spacing * scale,
            (r - (rows - 1) as f64 / 2.0) * spacing * scale,
        ]
    };
    let (arena, markers) = if wide {
        ("[-2.9, -1.6, 2.9, 1.6]", "pattern")
    } else {
        ("[-1.2, -0.9, 1.2, 0.9]", "colour")
    };
    let top = format!(
        "name = \"camera-{n}\"\nduration = {seconds}\n[camera]\nrate = 4.0\n[world]\nstep = 0.01\n\
         arena = {arena}\nspeed_limit = 0.085\nphysics_rate = 1000.0\n[robot]\nmarkers = \"{markers}\"\n"
    );
    let t = ring_text(top, n, at, |i| {
        if wide {
            ["blue", "red"][i % 2]
        } else {
            MARKER_COLOURS[i]
        }
    });
    let mut scene = Scene::parse(&t, Path::new("camera-grid.toml")).map_err(|e| e.to_string())?;
    if wide {
        // The 1920x1080 camera: 2.5 m up, about 6 x 3.4 m of floor.
        scene.camera.calibration =
            omni_camera::CameraCalibration::built_in("wide-1080p").expect("the wide camera ships");
    }
    Ok(scene)
}
