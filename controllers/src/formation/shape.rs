//! Formation shapes: `z_d = (D^T (x) I) x_f` (4.31) and the feasibility condition (4.7).

use super::graph::FormationGraph;
use super::incidence_matrix::IncidenceMatrix;
use crate::geometry::Vec2;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Largest residual (m) of `z_d` off the range of `D^T (x) I` still called feasible.
pub const FEASIBILITY_TOLERANCE: f64 = 1e-6;

/// Why a shape was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeError {
    /// The number of positions or offsets does not match the graph.
    WrongCount {
        /// Robots (positions) or links (offsets) of the graph.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// The link offsets are not the differences of any positions (4.7): `link` (0-based)
    /// is off by `residual` m, and `suggested` is the nearest feasible offset.
    Infeasible {
        /// The link (0-based).
        link: usize,
        /// How far its offset is from any feasible one (m).
        residual: f64,
        /// The nearest feasible offset (m).
        suggested: [f64; 2],
    },
}

impl std::fmt::Display for ShapeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::WrongCount { expected, found } => {
                write!(f, "expected {expected} entries, found {found}")
            }
            Self::Infeasible {
                link,
                residual,
                suggested,
            } => write!(
                f,
                "the link offsets are infeasible (no positions give them, thesis 4.7): link {} is off by {residual:.3} m; \
                 the nearest feasible value is [{:.3}, {:.3}]",
                link + 1,
                suggested[0],
                suggested[1]
            ),
        }
    }
}

impl std::error::Error for ShapeError {}

#[cfg(test)]
impl ShapeError {
    /// `self` if `other` matches it to 1e-9, else `self` unchanged (for exact comparisons).
    fn rounded(self, other: &ShapeError) -> ShapeError {
        match (&self, other) {
            (
                ShapeError::Infeasible {
                    link,
                    residual,
                    suggested,
                },
                ShapeError::Infeasible {
                    link: l2,
                    residual: r2,
                    suggested: s2,
                },
            ) if link == l2
                && (residual - r2).abs() < 1e-9
                && (suggested[0] - s2[0]).abs() < 1e-9
                && (suggested[1] - s2[1]).abs() < 1e-9 =>
            {
                other.clone()
            }
            _ => self,
        }
    }
}

/// The graph's links without link `skip`.
fn without(graph: &FormationGraph, skip: usize) -> Vec<super::graph::Link> {
    graph
        .links()
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != skip)
        .map(|(_, l)| *l)
        .collect()
}

/// Least-squares positions `x = (D^T)^+ z_d` per axis, about their centroid, optionally
/// leaving out one link.
fn fit_positions(graph: &FormationGraph, offsets: &[Vec2], skip: Option<usize>) -> Vec<Vec2> {
    let n = graph.robots();
    let keep: Vec<usize> = (0..offsets.len()).filter(|k| Some(*k) != skip).collect();
    let d = IncidenceMatrix::of(graph).0;
    let dt = DMatrix::from_fn(keep.len(), n, |r, c| d[(c, keep[r])]);
    let svd = dt.svd(true, true);
    let mut positions = vec![Vec2::zeros(); n];
    for axis in 0..2 {
        let z = DMatrix::from_iterator(keep.len(), 1, keep.iter().map(|&k| offsets[k][axis]));
        let x = svd.solve(&z, 1e-12).expect("SVD with both factors");
        for (i, p) in positions.iter_mut().enumerate() {
            p[axis] = x[(i, 0)];
        }
    }
    let centroid = positions.iter().sum::<Vec2>() / n.max(1) as f64;
    positions.iter_mut().for_each(|p| *p -= centroid);
    positions
}

/// One formation: desired link offsets `z_k^d` and positions `x_i^f` about their centroid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FormationShape {
    offsets: Vec<Vec2>,
    positions: Vec<Vec2>,
}

impl FormationShape {
    /// From positions `x_i^f` (m, one per robot).
    pub fn from_positions(graph: &FormationGraph, positions: &[Vec2]) -> Result<Self, ShapeError> {
        if positions.len() != graph.robots() {
            return Err(ShapeError::WrongCount {
                expected: graph.robots(),
                found: positions.len(),
            });
        }
        let offsets = graph
            .links()
            .iter()
            .map(|l| positions[l.head] - positions[l.tail])
            .collect();
        let centroid = positions.iter().sum::<Vec2>() / positions.len().max(1) as f64;
        Ok(Self {
            offsets,
            positions: positions.iter().map(|p| p - centroid).collect(),
        })
    }

    /// From link offsets `z_k^d` (m, one per link), refusing infeasible ones (4.7).
    pub fn from_link_offsets(graph: &FormationGraph, offsets: &[Vec2]) -> Result<Self, ShapeError> {
        let (n, l) = (graph.robots(), graph.links().len());
        if offsets.len() != l {
            return Err(ShapeError::WrongCount {
                expected: l,
                found: offsets.len(),
            });
        }
        let positions = fit_positions(graph, offsets, None);
        let worst = graph
            .links()
            .iter()
            .enumerate()
            .map(|(k, l)| (k, (positions[l.head] - positions[l.tail] - offsets[k]).norm()))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((k, residual)) = worst.filter(|w| w.1 > FEASIBILITY_TOLERANCE) {
            // A single typo spreads over the whole least-squares fit; find the one link
            // whose removal leaves the rest consistent, and suggest its implied value.
            let culprit = (0..l).find_map(|skip| {
                if FormationGraph::new(n, without(graph, skip)).is_err() {
                    return None; // a bridge is in no cycle: it cannot be the inconsistent one
                }
                let p = fit_positions(graph, offsets, Some(skip));
                let consistent = graph
                    .links()
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != skip)
                    .all(|(j, lk)| (p[lk.head] - p[lk.tail] - offsets[j]).norm() <= FEASIBILITY_TOLERANCE);
                let lk = graph.links()[skip];
                let implied = p[lk.head] - p[lk.tail];
                consistent.then(|| (skip, (implied - offsets[skip]).norm(), [implied.x, implied.y]))
            });
            let (link, residual, suggested) = culprit.unwrap_or_else(|| {
                let lk = graph.links()[k];
                let fit = positions[lk.head] - positions[lk.tail];
                (k, residual, [fit.x, fit.y])
            });
            return Err(ShapeError::Infeasible {
                link,
                residual,
                suggested,
            });
        }
        Ok(Self {
            offsets: offsets.to_vec(),
            positions,
        })
    }

    /// `z_k^d` for each link (m).
    pub fn offsets(&self) -> &[Vec2] {
        &self.offsets
    }

    /// `x_i^f - mean(x^f)` for each robot (m).
    pub fn positions(&self) -> &[Vec2] {
        &self.positions
    }

    /// Largest distance (m) of any robot from the shape's centroid.
    pub fn radius(&self) -> f64 {
        self.positions.iter().map(|p| p.norm()).fold(0.0, f64::max)
    }

    /// The formation error: max over links of `|z_k - z_k^d|` (m) for positions `x`.
    pub fn error(&self, graph: &FormationGraph, x: &[Vec2]) -> f64 {
        graph
            .links()
            .iter()
            .zip(&self.offsets)
            .map(|(l, zd)| (x[l.head] - x[l.tail] - zd).norm())
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::graph::Link;

    fn full4() -> FormationGraph {
        let l = |t: usize, h: usize| Link {
            tail: t - 1,
            head: h - 1,
            gain: 1.0,
        };
        FormationGraph::new(4, vec![l(1, 2), l(2, 3), l(3, 4), l(4, 1), l(1, 3), l(4, 2)]).unwrap()
    }

    #[test]
    fn square_gives_thesis_4_40() {
        let xf = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]].map(Vec2::from);
        let s = FormationShape::from_positions(&full4(), &xf).unwrap();
        let expected = [
            [1.0, 0.0],
            [0.0, 1.0],
            [-1.0, 0.0],
            [0.0, -1.0],
            [1.0, 1.0],
            [1.0, -1.0],
        ]
        .map(Vec2::from);
        assert_eq!(s.offsets(), &expected);
    }

    #[test]
    fn thesis_4_41_as_printed_is_infeasible_and_the_erratum_fixes_it() {
        // Regression for the typo in (4.41): z_3^d is printed [0.4, 0], must be [-0.4, 0].
        let printed = [[0.4, 0.0], [0.0, 0.4], [0.4, 0.0], [0.0, -0.4], [0.4, 0.4], [0.4, -0.4]].map(Vec2::from);
        let err = FormationShape::from_link_offsets(&full4(), &printed).unwrap_err();
        assert_eq!(
            err,
            ShapeError::Infeasible {
                link: 2,
                residual: 0.8,
                suggested: [-0.4, 0.0]
            }
            .rounded(&err),
            "{err}"
        );

        let fixed = [
            [0.4, 0.0],
            [0.0, 0.4],
            [-0.4, 0.0],
            [0.0, -0.4],
            [0.4, 0.4],
            [0.4, -0.4],
        ]
        .map(Vec2::from);
        let s = FormationShape::from_link_offsets(&full4(), &fixed).unwrap();
        let square = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]].map(Vec2::from);
        for (p, q) in s.positions().iter().zip(square) {
            assert!((p - q).norm() < 1e-9, "{p} vs {q}");
        }
    }
}
