//! The formation feedback `u_i = -sum_k d_ik delta_k (z_k - z_k^d)` (4.30), from local data.

use super::graph::FormationGraph;
use super::shape::FormationShape;
use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// One link as robot `i` sees it: the neighbour, `d_ik`, `delta_k` and `z_k^d`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalLink {
    /// The neighbour's index (0-based).
    pub neighbour: usize,
    /// `d_ik`: +1 if robot `i` is the link's head, -1 if its tail.
    pub sign: f64,
    /// `delta_k` (1/s).
    pub gain: f64,
    /// `z_k^d` (m).
    pub offset: Vec2,
}

impl LocalLink {
    /// The links of robot `i` in a shape, in link order.
    pub fn of(graph: &FormationGraph, shape: &FormationShape, i: usize) -> Vec<LocalLink> {
        graph
            .incident_links(i)
            .iter()
            .map(|&k| (&graph.links()[k], &shape.offsets()[k]))
            .filter_map(|(l, zd)| {
                let (neighbour, sign) = if l.head == i {
                    (l.tail, 1.0)
                } else if l.tail == i {
                    (l.head, -1.0)
                } else {
                    return None;
                };
                Some(LocalLink {
                    neighbour,
                    sign,
                    gain: l.gain,
                    offset: *zd,
                })
            })
            .collect()
    }
}

/// `u_i` (m/s) for robot at `own` given a lookup of neighbour positions (m). A link whose
/// neighbour is unknown (no message yet) contributes nothing.
pub fn formation_feedback(own: Vec2, links: &[LocalLink], neighbour: impl Fn(usize) -> Option<Vec2>) -> Vec2 {
    let mut u = Vec2::zeros();
    for l in links {
        if let Some(other) = neighbour(l.neighbour) {
            // z_k = x_head - x_tail; from robot i: z_k = d_ik (x_i - x_other).
            let z = (own - other) * l.sign;
            u -= (z - l.offset) * (l.sign * l.gain);
        }
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::graph::Link;
    use proptest::prelude::*;

    /// A graph on `n` robots: the chain 0-1-...-(n-1) and the `extra` pairs not yet linked,
    /// with gains in order.
    fn graph_of(n: usize, gains: &[f64], extra: &[(usize, usize)]) -> FormationGraph {
        let mut links: Vec<Link> = (0..n - 1)
            .map(|i| Link {
                tail: i,
                head: i + 1,
                gain: gains[i],
            })
            .collect();
        for (k, (a, b)) in extra.iter().enumerate() {
            let (a, b) = (a % n, b % n);
            if a != b
                && !links
                    .iter()
                    .any(|l| (l.tail.min(l.head), l.tail.max(l.head)) == (a.min(b), a.max(b)))
            {
                links.push(Link {
                    tail: a,
                    head: b,
                    gain: gains[n + k],
                });
            }
        }
        FormationGraph::new(n, links).unwrap()
    }

    prop_compose! {
        /// 2 to 6 robots at random places, a random shape, a connected graph with gains
        /// from 0.1 to 5 (1/s).
        fn formation_case()(
            pos in proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 2..7),
            shape in proptest::collection::vec((-2.0f64..2.0, -2.0f64..2.0), 7),
            gains in proptest::collection::vec(0.1f64..5.0, 21),
            extra in proptest::collection::vec((0usize..7, 0usize..7), 0..6),
        ) -> (FormationGraph, FormationShape, Vec<Vec2>) {
            let n = pos.len();
            let g = graph_of(n, &gains, &extra);
            let xf: Vec<Vec2> = shape[..n].iter().map(|&(x, y)| Vec2::new(x, y)).collect();
            let s = FormationShape::from_positions(&g, &xf).unwrap();
            (g, s, pos.iter().map(|&(a, b)| Vec2::new(a, b)).collect())
        }
    }

    proptest! {
        /// 1^T D = 0, so the unsaturated law never moves the centroid.
        #[test]
        fn centroid_is_invariant_under_the_formation_law((g, s, x) in formation_case()) {
            let total: Vec2 = (0..x.len())
                .map(|i| formation_feedback(x[i], &LocalLink::of(&g, &s, i), |j| Some(x[j])))
                .sum();
            prop_assert!(total.norm() < 1e-9, "sum u_i = {total}");
        }

        /// Each robot's input is its row of `-D diag(delta) (D^T x - z^d)` (4.30): built
        /// from the incidence matrix, not from the law's own loop. Gains from 0.1 to 5, so
        /// ignoring them, squaring them or flipping a link's sign fails.
        #[test]
        fn feedback_is_the_incidence_form_with_the_link_gains((g, s, x) in formation_case()) {
            use crate::formation::IncidenceMatrix;
            use nalgebra::DVector;
            let n = x.len();
            let d = IncidenceMatrix::of(&g).0;
            let delta = DVector::from_iterator(g.links().len(), g.links().iter().map(|l| l.gain));
            for axis in 0..2 {
                let xa = DVector::from_iterator(n, x.iter().map(|p| p[axis]));
                let zd = DVector::from_iterator(g.links().len(), s.offsets().iter().map(|z| z[axis]));
                let expected = -(&d * (delta.component_mul(&(d.transpose() * &xa - zd))));
                for i in 0..n {
                    let u = formation_feedback(x[i], &LocalLink::of(&g, &s, i), |j| Some(x[j]));
                    prop_assert!(
                        (u[axis] - expected[i]).abs() <= 1e-9 * (1.0 + expected[i].abs()),
                        "robot {i} axis {axis}: {} against {}", u[axis], expected[i]
                    );
                }
            }
        }
    }

    #[test]
    fn zero_at_the_formation() {
        let g = FormationGraph::complete(3).unwrap();
        let xf = [[-1.0, -0.5], [1.0, -0.5], [0.0, 0.5]].map(Vec2::from);
        let s = FormationShape::from_positions(&g, &xf).unwrap();
        let shifted: Vec<Vec2> = xf.iter().map(|p| p + Vec2::new(3.0, -2.0)).collect();
        for i in 0..3 {
            let u = formation_feedback(shifted[i], &LocalLink::of(&g, &s, i), |j| Some(shifted[j]));
            assert!(u.norm() < 1e-12);
        }
    }
}
