//! A closest approach of two parties, and keeping the closer of two: the one fact both
//! the safety metrics and their list of close pairs are about.

/// A closest approach: distance (m), time (s) and the two parties (0-based).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approach {
    /// Centre-to-centre distance (m).
    pub distance: f64,
    /// When (s).
    pub time: f64,
    /// First party (robot).
    pub a: usize,
    /// Second party (robot or obstacle).
    pub b: usize,
}

/// Keeps the closer of `slot` and `candidate` (the earlier one on a tie).
pub fn closer(slot: &mut Option<Approach>, candidate: Approach) {
    if slot.is_none_or(|s| candidate.distance < s.distance) {
        *slot = Some(candidate);
    }
}
