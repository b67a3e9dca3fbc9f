//! Large groups: the robots are handed only their neighbourhood's broadcasts (and those
//! they listen to), and controllers and wheels run on several threads; the run is exactly
//! that of handing everyone everything on one thread.

use omni_runner::runner::agents::Network;
use omni_runner::runner::{Fidelity, build_app, run_to_end, true_states};
use omni_scene::scene_family::ring_grid;

fn final_states(n: usize, fidelity: Fidelity, sparse: bool) -> Vec<(f64, f64, f64)> {
    let scene = ring_grid(n, 3.0);
    let mut app = build_app(&scene, fidelity, None).unwrap();
    if !sparse {
        app.world_mut().resource_mut::<Network>().sparse_above = usize::MAX;
    }
    run_to_end(&mut app, |_| {});
    true_states(app.world_mut()).iter().map(|s| (s.x, s.y, s.psi)).collect()
}

#[test]
fn neighbourhood_broadcasts_give_the_same_run_as_all_broadcasts() {
    for fidelity in [Fidelity::Kinematic, Fidelity::Dynamic] {
        let (sparse, all) = (final_states(100, fidelity, true), final_states(100, fidelity, false));
        assert_eq!(sparse, all, "{fidelity:?}");
        // The robots moved (the ring spreads), so the comparison means something.
        let start = ring_grid(100, 3.0).robots[99].pose;
        assert!(
            (sparse[99].0 - start.x).hypot(sparse[99].1 - start.y) > 0.05,
            "{fidelity:?}"
        );
    }
}

fn final_states_on(threads: usize, n: usize, seconds: f64, fidelity: Fidelity) -> Vec<(f64, f64, f64)> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut app = build_app(&ring_grid(n, seconds), fidelity, None).unwrap();
        run_to_end(&mut app, |_| {});
        true_states(app.world_mut()).iter().map(|s| (s.x, s.y, s.psi)).collect()
    })
}

#[test]
fn two_threads_give_the_same_run_as_one() {
    use omni_runner::runner::{agents::PARALLEL_TICKS, kinematic_plant::PARALLEL_PLANTS};
    use omni_twin::world::PARALLEL_ROBOTS;
    // Sizes above the thresholds for parallel controller ticks, plants and wheel steps.
    for (fidelity, n, seconds) in [
        (Fidelity::Kinematic, PARALLEL_PLANTS.max(PARALLEL_TICKS) + 100, 3.0),
        (Fidelity::Dynamic, PARALLEL_ROBOTS.max(PARALLEL_TICKS) + 100, 0.3),
    ] {
        assert!(n > PARALLEL_TICKS);
        let one = final_states_on(1, n, seconds, fidelity);
        assert_eq!(one, final_states_on(2, n, seconds, fidelity), "{fidelity:?}");
        assert_eq!(one, final_states_on(3, n, seconds, fidelity), "{fidelity:?}");
        let start = ring_grid(n, seconds).robots[n - 1].pose;
        assert!(
            (one[n - 1].0 - start.x).hypot(one[n - 1].1 - start.y) > 1e-3,
            "{fidelity:?}"
        );
    }
}
