//! Unsaturated formation law against its closed form (thesis 4.6.1, 4.6.2):
//! `x(t) = x_f + c + expm(-L t) (x_0 - x_f - c)`, `L = D diag(delta) D^T`, `c` the mean offset.

use nalgebra::{DMatrix, DVector};
use omni_controllers::formation::IncidenceMatrix;
use omni_tests::{run, thesis_scene};

fn check(stem: &str) {
    let mut scene = thesis_scene(stem);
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
