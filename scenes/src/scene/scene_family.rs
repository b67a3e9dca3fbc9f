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
    let mut t = format!(
        "name = \"ring-{n}\"\nduration = {seconds}\n[world]\nstep = 0.01\nspeed_limit = 0.085\nphysics_rate = 1000.0\n\
         [controller]\nrate = 10.0\nheading_gain = 5.0\nobserver = {{ k_pos = 5.0, k_heading = 5.0 }}\n\
         collision = {{ distance = 0.3, gain = 1.0 }}\n[formation]\ntopology = \"ring\"\n\
         [[formation.shapes]]\nname = \"spread\"\npositions = ["
    );
    for i in 0..n {
        let p = at(i, 1.1);
        let _ = write!(t, "[{}, {}],", p[0], p[1]);
    }
    t.push_str("]\n");
    for i in 0..n {
        let p = at(i, 1.0);
        let _ = write!(t, "[[robots]]\nstart = [{}, {}]\ncolour = \"blue\"\n", p[0], p[1]);
    }
    Scene::parse(&t, Path::new("ring-grid.toml")).expect("the generated ring-grid scene is valid")
}

/// Marker colours the camera tells apart (yellow marks headings).
const MARKER_COLOURS: [&str; 5] = ["blue", "red", "green", "cyan", "magenta"];

/// `n` robots (3..=5) in a row 0.45 m apart under the lab camera, a ring formation asked
/// to spread to 0.5 m, for `seconds`: the `full` stress family. Each robot needs a marker
/// colour of its own, so larger groups are refused.
pub fn camera_grid(n: usize, seconds: f64) -> Result<Scene, String> {
    if !(3..=MARKER_COLOURS.len()).contains(&n) {
        return Err(format!(
            "{n} robots under the camera: a ring needs 3 and the one-colour markers tell {} apart",
            MARKER_COLOURS.len()
        ));
    }
    let x = |i: usize, s: f64| (i as f64 - (n - 1) as f64 / 2.0) * s;
    let mut t = format!(
        "name = \"camera-{n}\"\nduration = {seconds}\n[camera]\nrate = 4.0\n[world]\nstep = 0.01\n\
         arena = [-1.2, -0.9, 1.2, 0.9]\nspeed_limit = 0.085\nphysics_rate = 1000.0\n\
         [controller]\nrate = 10.0\nheading_gain = 5.0\nobserver = {{ k_pos = 5.0, k_heading = 5.0 }}\n\
         collision = {{ distance = 0.3, gain = 1.0 }}\n[formation]\ntopology = \"ring\"\n\
         [[formation.shapes]]\nname = \"spread\"\npositions = ["
    );
    for i in 0..n {
        let _ = write!(t, "[{}, 0.0],", x(i, 0.5));
    }
    t.push_str("]\n");
    for (i, colour) in MARKER_COLOURS.iter().take(n).enumerate() {
        let _ = write!(t, "[[robots]]\nstart = [{}, 0.0]\ncolour = \"{colour}\"\n", x(i, 0.45));
    }
    Scene::parse(&t, Path::new("camera-grid.toml")).map_err(|e| e.to_string())
}
