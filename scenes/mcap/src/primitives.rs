//! Small builders of Foxglove's message parts: times, planar poses, colours, circles.

use foxglove::messages::{Color, Point3, Pose, Quaternion, Timestamp, Vector3};
use omni_scene::Colour;

/// Simulated time `t` (ns) as a Foxglove timestamp.
pub fn stamp(t: u64) -> Option<Timestamp> {
    Some(Timestamp::new((t / 1_000_000_000) as u32, (t % 1_000_000_000) as u32))
}

/// The rotation by `psi` (rad) about the world's z axis.
pub fn yaw(psi: f64) -> Quaternion {
    let (s, c) = (psi / 2.0).sin_cos();
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

/// A pose at `[x, y, z]` (m) turned by `psi` (rad) about z.
pub fn pose(p: [f64; 3], psi: f64) -> Option<Pose> {
    Some(Pose {
        position: Some(vector(p)),
        orientation: Some(yaw(psi)),
    })
}

/// A vector `[x, y, z]`.
pub fn vector(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// A point `[x, y, z]`.
pub fn point(p: [f64; 3]) -> Point3 {
    Point3 {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// An RGBA colour, components in [0, 1].
pub fn rgba(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

/// The screen colour of a marker colour (the trajectory plot's), with opacity `a`.
pub fn colour(c: Colour, a: f64) -> Option<Color> {
    let [r, g, b] = c.screen_rgb();
    rgba(r as f64 / 255.0, g as f64 / 255.0, b as f64 / 255.0, a)
}

/// 48 points around the circle of radius `r` (m) about `c` at height `z`, for a line loop.
pub fn circle(c: [f64; 2], r: f64, z: f64) -> Vec<Point3> {
    (0..48)
        .map(|i| i as f64 * std::f64::consts::TAU / 48.0)
        .map(|a| point([c[0] + r * a.cos(), c[1] + r * a.sin(), z]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stamp_splits_seconds_and_nanoseconds() {
        let t = stamp(12_345_000_001).unwrap();
        assert_eq!((t.sec(), t.nsec()), (12, 345_000_001));
    }

    #[test]
    fn yaw_turns_the_x_axis_by_psi() {
        let q = yaw(1.0);
        // x axis rotated by q: (1 - 2 z^2, 2 z w)
        let (x, y) = (1.0 - 2.0 * q.z * q.z, 2.0 * q.z * q.w);
        assert!((x - 1f64.cos()).abs() < 1e-12 && (y - 1f64.sin()).abs() < 1e-12);
        assert!((q.z * q.z + q.w * q.w - 1.0).abs() < 1e-12);
    }
}
