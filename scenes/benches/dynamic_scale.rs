//! `dynamic` fidelity throughput: the 4-robot lab scene (thesis 4.7) and ring formations of
//! 10 to 10000 robots, 1 kHz physics, one thread. Prints wall seconds per simulated second.
//!
//! Run: `cargo bench --bench dynamic_scale` (add `-- 10 100` to pick sizes).

use omni_scenes::Scene;
use omni_scenes::runner::{Fidelity, build_app, run_to_end};
use std::path::Path;
use std::time::Instant;

/// A ring formation of `n` robots on a square grid, 1 m apart, asked to spread to 1.1 m.
fn ring_scene(n: usize, seconds: f64) -> Scene {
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
        t.push_str(&format!("[{}, {}],", p[0], p[1]));
    }
    t.push_str("]\n");
    for i in 0..n {
        let p = at(i, 1.0);
        t.push_str(&format!(
            "[[robots]]\nstart = [{}, {}]\ncolour = \"blue\"\n",
            p[0], p[1]
        ));
    }
    Scene::parse(&t, Path::new("ring.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn wall_per_sim_second(scene: &Scene) -> f64 {
    let mut app = build_app(scene, Fidelity::Dynamic, None).unwrap();
    let start = Instant::now();
    run_to_end(&mut app, |_| {});
    start.elapsed().as_secs_f64() / scene.duration
}

fn main() {
    let sizes: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() {
        vec![10, 100, 1000, 10000]
    } else {
        sizes
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let lab = Scene::load(&root.join("thesis/4.7-four-robot-square-lab.toml")).unwrap();
    let w = (0..3).map(|_| wall_per_sim_second(&lab)).fold(f64::INFINITY, f64::min);
    println!(
        "4.7 lab scene, 4 robots, 30 s, 1 kHz physics, 1 thread: {:.5} s per simulated s ({:.0}x real time)",
        w,
        1.0 / w
    );
    println!("| robots | simulated s | wall s per simulated s | real-time factor |");
    println!("|---|---|---|---|");
    for n in sizes {
        let seconds = match n {
            0..=100 => 10.0,
            101..=1000 => 2.0,
            _ => 0.3,
        };
        let scene = ring_scene(n, seconds);
        let w = wall_per_sim_second(&scene);
        println!("| {n} | {seconds} | {w:.4} | {:.2}x |", 1.0 / w);
    }
}
