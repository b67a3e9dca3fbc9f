//! Passivity-based formation control (thesis chapter 4): graph, incidence matrix, shapes, law.

pub mod graph;
pub mod incidence_matrix;
pub mod law;
pub mod shape;

pub use graph::{FormationGraph, GraphError, Link};
pub use incidence_matrix::IncidenceMatrix;
pub use law::{LocalLink, formation_feedback};
pub use shape::{FormationShape, ShapeError};
