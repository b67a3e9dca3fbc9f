//! `dynamic` fidelity throughput: the 4-robot lab scene (thesis 4.7) and ring formations of
//! 10 to 10000 robots, 1 kHz physics, one thread. Prints wall seconds per simulated second.
//!
//! Run: `cargo bench --bench dynamic_scale` (add `-- 10 100` to pick sizes).

use omni_runner::runner::{Fidelity, build_app, run_to_end};
use omni_scenes::Scene;
use std::path::Path;
use std::time::Instant;

use omni_scene::scene_family::ring_grid as ring_scene;

fn wall_per_sim_second(scene: &Scene) -> f64 {
    // `OMNI_BENCH_KINEMATIC=1`: the same scenes at kinematic fidelity.
    let fidelity = if std::env::var_os("OMNI_BENCH_KINEMATIC").is_some() {
        Fidelity::Kinematic
    } else {
        Fidelity::Dynamic
    };
    let mut app = build_app(scene, fidelity, None).unwrap();
    // `OMNI_ALL_BROADCASTS=1`: every robot is handed every broadcast (the old way), for
    // comparison with the neighbourhood query.
    if std::env::var_os("OMNI_ALL_BROADCASTS").is_some() {
        app.world_mut()
            .resource_mut::<omni_runner::runner::agents::Network>()
            .sparse_above = usize::MAX;
    }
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
