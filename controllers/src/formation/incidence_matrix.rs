//! The N x l incidence matrix `D` (A.1) and the graph Laplacian built from it.

use super::graph::FormationGraph;
use nalgebra::{DMatrix, DVector};

/// `d_ik = +1` if robot `i` is the head of link `k`, `-1` if the tail, else 0.
#[derive(Clone, Debug, PartialEq)]
pub struct IncidenceMatrix(pub DMatrix<f64>);

impl IncidenceMatrix {
    /// `D` of a graph.
    pub fn of(graph: &FormationGraph) -> Self {
        let mut d = DMatrix::zeros(graph.robots(), graph.links().len());
        for (k, l) in graph.links().iter().enumerate() {
            d[(l.tail, k)] = -1.0;
            d[(l.head, k)] = 1.0;
        }
        Self(d)
    }

    /// The weighted Laplacian `L = D diag(delta) D^T` (N x N).
    pub fn laplacian(&self, gains: &[f64]) -> DMatrix<f64> {
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(gains));
        &self.0 * w * self.0.transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::graph::Link;

    #[test]
    fn matches_thesis_4_37_and_4_39() {
        let l = |t: usize, h: usize| Link {
            tail: t - 1,
            head: h - 1,
            gain: 1.0,
        };
        let ring = FormationGraph::new(4, vec![l(1, 2), l(2, 3), l(3, 4), l(4, 1)]).unwrap();
        #[rustfmt::skip]
        let expected = DMatrix::from_row_slice(4, 4, &[
            -1.0, 0.0, 0.0, 1.0,
            1.0, -1.0, 0.0, 0.0,
            0.0, 1.0, -1.0, 0.0,
            0.0, 0.0, 1.0, -1.0,
        ]);
        assert_eq!(IncidenceMatrix::of(&ring).0, expected);
        let full = FormationGraph::new(4, vec![l(1, 2), l(2, 3), l(3, 4), l(4, 1), l(1, 3), l(4, 2)]).unwrap();
        #[rustfmt::skip]
        let expected = DMatrix::from_row_slice(4, 6, &[
            -1.0, 0.0, 0.0, 1.0, -1.0, 0.0,
            1.0, -1.0, 0.0, 0.0, 0.0, 1.0,
            0.0, 1.0, -1.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 1.0, -1.0, 0.0, -1.0,
        ]);
        assert_eq!(IncidenceMatrix::of(&full).0, expected);
    }

    #[test]
    fn columns_sum_to_zero_and_laplacian_kills_ones() {
        let g = FormationGraph::complete(5).unwrap();
        let d = IncidenceMatrix::of(&g);
        for c in d.0.column_iter() {
            assert_eq!(c.sum(), 0.0);
        }
        let lap = d.laplacian(&vec![1.0; g.links().len()]);
        assert!((lap * DVector::from_element(5, 1.0)).norm() < 1e-12);
    }
}
