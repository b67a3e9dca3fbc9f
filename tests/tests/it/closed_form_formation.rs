//! Unsaturated formation law against its closed form (thesis 4.6.1, 4.6.2):
//! `x(t) = x_f + c + expm(-L t) (x_0 - x_f - c)`, `L = D diag(delta) D^T`, `c` the mean offset;
//! with the scenes' unit gains and with unequal link gains `delta_k`.

use nalgebra::{DMatrix, DVector};
use omni_controllers::formation::IncidenceMatrix;
use omni_scene::{Scene, SceneOverride};
use omni_tests::{repo_root, run, thesis_scene};

fn check(stem: &str) {
    check_scene(stem, thesis_scene(stem));
}

/// `stem` with link `k`'s gain `delta_k = gains[k]` (1/s), set as a user does:
/// `--set formation.gains=[...]`.
fn with_gains(stem: &str, gains: &[f64]) -> Scene {
    let path = repo_root().join("scenes/thesis").join(format!("{stem}.toml"));
    let list: Vec<String> = gains.iter().map(|g| g.to_string()).collect();
    let set = SceneOverride::parse(&format!("formation.gains=[{}]", list.join(", "))).unwrap();
    let scene = Scene::load_with(&path, &[set]).unwrap_or_else(|e| panic!("{e}"));
    let graph = &scene.formation.as_ref().expect("formation scene").graph;
    let got: Vec<f64> = graph.links().iter().map(|l| l.gain).collect();
    assert_eq!(got, gains, "{stem}: the gains reach the graph");
    scene
}

fn check_scene(stem: &str, mut scene: Scene) {
    scene.remove_speed_limits();
    let f = scene.formation.clone().expect("formation scene");
    let n = scene.robots.len();
    let gains: Vec<f64> = f.graph.links().iter().map(|l| l.gain).collect();
    let lap = IncidenceMatrix::of(&f.graph).laplacian(&gains);
    let eig = lap.symmetric_eigen();
    // The shape's positions (about their centroid) and the start positions, per axis.
    let xf = f.shapes[0].1.positions().to_vec();
    let x0: Vec<[f64; 2]> = scene.robots.iter().map(|r| [r.pose.x, r.pose.y]).collect();
    let run = run(&scene);
    let mut worst = 0.0f64;
    for t in [0.5, 2.0, 5.0] {
        let decay = &eig.eigenvectors
            * DMatrix::from_diagonal(&eig.eigenvalues.map(|l| (-l * t).exp()))
            * eig.eigenvectors.transpose();
        let got = run.positions_at(t);
        for axis in 0..2 {
            let offset = DVector::from_iterator(n, (0..n).map(|i| x0[i][axis] - xf[i][axis]));
            let c = offset.mean();
            let e0 = offset.map(|v| v - c);
            let expected = DVector::from_iterator(n, (0..n).map(|i| xf[i][axis] + c)) + &decay * e0;
            for i in 0..n {
                let err = (got[i][axis] - expected[i]).abs();
                worst = worst.max(err);
                assert!(
                    err < 1e-3,
                    "{stem}: robot {} axis {axis} at t = {t}: {} vs {} (error {err:.2e})",
                    i + 1,
                    got[i][axis],
                    expected[i]
                );
            }
        }
    }
    eprintln!("{stem}: largest deviation from the closed form {worst:.2e} m");
    // The centroid never moves under the unsaturated law.
    let c0: f64 = x0.iter().map(|p| p[0]).sum::<f64>() / n as f64;
    let c_end: f64 = run.positions_at(run.last_time()).iter().map(|p| p[0]).sum::<f64>() / n as f64;
    assert!((c0 - c_end).abs() < 1e-9);
}

#[test]
fn ring_square_matches_closed_form() {
    check("4.6.1-ring-square");
}

#[test]
fn full_graph_square_matches_closed_form() {
    check("4.6.2-full-square");
}

/// Unequal gains change how the square forms, not where: a regression that ignored the
/// gains, squared them or flipped a link's sign would leave the robots off the closed form
/// at 0.5 and 2 s by centimetres (the test holds 1 mm).
#[test]
fn ring_square_with_unequal_link_gains_matches_closed_form() {
    check_scene(
        "4.6.1-ring-square",
        with_gains("4.6.1-ring-square", &[0.3, 2.5, 0.8, 1.6]),
    );
}

#[test]
fn full_graph_square_with_unequal_link_gains_matches_closed_form() {
    check_scene(
        "4.6.2-full-square",
        with_gains("4.6.2-full-square", &[0.4, 1.9, 0.7, 2.6, 0.25, 1.3]),
    );
}
