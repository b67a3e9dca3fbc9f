//! Generated scenes for scaling: `ring_grid(n)`, a ring formation of `n` robots on a square
//! grid 1 m apart asked to spread to 1.1 m, collision avoidance on (the stress family).

use super::Scene;
use std::fmt::Write;
use std::path::Path;

/// The ring-grid scene of `n` robots (n >= 2) for `seconds` simulated seconds.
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
