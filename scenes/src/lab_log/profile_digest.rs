//! A profile's mark: a digest of every field, with which a parameter file names the
//! profile it was fitted on, so that values fitted on a modified profile are not applied
//! to another one.

use omni_twin::profile::RobotProfile;
use omni_twin::seed::fnv1a;

/// FNV-1a (64 bits, hex) of every field of `profile`, in its `Debug` form (each `f64`
/// written in its shortest round-trip digits). Two profiles with the same digest give the
/// same twin; any field that differs, by one bit of a value, changes it.
pub fn profile_digest(profile: &RobotProfile) -> String {
    format!("{:016x}", fnv1a(format!("{profile:?}").as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_digest_is_stable_and_moves_with_any_field() {
        let p = RobotProfile::built_in("robotino").unwrap();
        assert_eq!(profile_digest(&p), profile_digest(&p.clone()));
        assert_eq!(profile_digest(&p).len(), 16);
        let mut q = p.clone();
        q.floor.slip_ratio = 1.0;
        assert_ne!(profile_digest(&p), profile_digest(&q));
        let mut r = p.clone();
        r.floor.mu = f64::from_bits(p.floor.mu.to_bits() + 1);
        assert_ne!(profile_digest(&p), profile_digest(&r), "one bit of one value");
        let other = RobotProfile::built_in("ntnu-omni").unwrap();
        assert_ne!(profile_digest(&p), profile_digest(&other));
    }
}
