//! A large group's robots are handed only their neighbourhood's broadcasts (and those they
//! listen to): the commands, and so the run, are exactly those of handing everyone
//! everything.

use omni_scenes::runner::agents::Network;
use omni_scenes::runner::{Fidelity, build_app, run_to_end, true_states};
use omni_scenes::scene::scene_family::ring_grid;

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
