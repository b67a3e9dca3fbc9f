//! Wheel-floor traction: drive force from slip, bounded by friction; free rolling across.
//!
//! Rapier has no anisotropic friction, so each omniwheel contact is a soft velocity
//! constraint solved here, before rapier's step, over the three wheels (they are coupled
//! through the chassis): in one 3 x 3 product while last step's rows at their limits stay
//! there (steady driving), else by projected Gauss-Seidel:
//! - along the drive direction `d_i` the floor pushes with `F = C s` (slip stiffness `C`,
//!   slip `s = w_i r - d_i . v_contact`), at most `mu N_i`; with a grip force `G` the
//!   curve bends over as a tyre's does, `F = G tanh(C s / G)`: the linear row then aims at
//!   the rim speed less `s0 - (G / C) tanh(C s0 / G)` for the step's starting slip `s0`,
//!   which at steady slip is that curve exactly and keeps the solve implicit and linear;
//! - across it (along the axle) the rollers resist with `F = -c (a_i . v_contact)`.
//!
//! Both are solved implicitly (the force uses the velocity after it acts), so the model is
//! stable for any step and stiffness.

use crate::profile::{Floor, Wheels};

/// Constraints per robot: drive (0..3), viscous roller resistance (3..6) and dry rolling
/// resistance (6..9), all along a wheel's drive or axle direction.
pub const ROWS: usize = 9;

/// Most Gauss-Seidel sweeps over the wheel constraints.
const ITERATIONS: usize = 50;

/// Sweeps stop once no impulse changes by more than this (N s).
const CONVERGED: f64 = 1e-10;

/// One wheel in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelGeometry {
    /// Contact point (m, body frame).
    pub position: [f64; 2],
    /// Drive direction (unit, body frame): CCW tangent.
    pub drive: [f64; 2],
    /// Axle direction (unit, body frame): radial.
    pub axle: [f64; 2],
}

/// The three wheels of a profile.
pub fn wheel_geometry(w: &Wheels) -> [WheelGeometry; 3] {
    w.angles_deg.map(|deg| {
        let (s, c) = deg.to_radians().sin_cos();
        WheelGeometry {
            position: [w.centre_to_wheel * c, w.centre_to_wheel * s],
            drive: [-s, c],
            axle: [c, s],
        }
    })
}

/// Static normal load on each wheel (N) for a chassis of `mass` (kg) with its centre of mass
/// at `com` (m, body frame): the unique split of `m g` over three non-collinear supports.
pub fn static_normal_loads(wheels: &[WheelGeometry; 3], mass: f64, com: [f64; 2]) -> [f64; 3] {
    const G: f64 = 9.81;
    // Barycentric coordinates of the centre of mass in the wheel triangle.
    let [a, b, c] = wheels.map(|w| w.position);
    let det = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
    let l1 = ((b[1] - c[1]) * (com[0] - c[0]) + (c[0] - b[0]) * (com[1] - c[1])) / det;
    let l2 = ((c[1] - a[1]) * (com[0] - c[0]) + (a[0] - c[0]) * (com[1] - c[1])) / det;
    let l3 = 1.0 - l1 - l2;
    [l1, l2, l3].map(|l| l * mass * G)
}

/// The chassis' motion as traction sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyMotion {
    /// Velocity of the centre (m/s, world).
    pub velocity: [f64; 2],
    /// Yaw rate (rad/s).
    pub yaw_rate: f64,
    /// Yaw (rad).
    pub psi: f64,
    /// 1 / mass (1/kg).
    pub inv_mass: f64,
    /// 1 / yaw inertia (1/(kg m^2)).
    pub inv_inertia: f64,
}

/// What the floor does at one wheel during one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelTraction {
    /// Total impulse on the chassis over the step (N s, world).
    pub impulse: [f64; 2],
    /// Contact point offset from the centre (m, world).
    pub offset: [f64; 2],
    /// Drive force along the wheel's direction (N).
    pub drive_force: f64,
    /// Slip at the start of the step: rim speed minus ground speed (m/s).
    pub slip: f64,
    /// Torque the floor puts on the wheel (N m), opposing positive rotation when positive.
    pub load_torque: f64,
}

fn rot((s, c): (f64, f64), v: [f64; 2]) -> [f64; 2] {
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// A robot's wheels as the floor meets them.
#[derive(Debug, Clone, Copy)]
pub struct WheelSet<'a> {
    /// The three wheels.
    pub wheels: &'a [WheelGeometry; 3],
    /// Normal load on each (N).
    pub loads: [f64; 3],
    /// Wheel radius (m).
    pub radius: f64,
    /// Traction parameters.
    pub floor: &'a Floor,
}

/// Solves the traction of the three wheels over `dt` (s) for rim speeds (m/s). `warm`
/// holds the impulses of the previous step to start from, and receives this step's: in
/// steady motion one sweep then suffices.
pub fn solve(
    body: &BodyMotion,
    set: &WheelSet,
    rim_speeds: [f64; 3],
    dt: f64,
    warm: &mut [f64; ROWS],
) -> [WheelTraction; 3] {
    TractionRows::new(set, body.inv_mass, body.inv_inertia, dt).solve(body, rim_speeds, warm)
}

/// One wheel constraint in the body frame, with everything the sweeps need hoisted out.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Row {
    /// Direction (unit, body frame).
    dir: [f64; 2],
    /// Contact point (m, body frame).
    arm: [f64; 2],
    /// Softness: impulse per unit speed error is `1 / gamma` (0 for a hard row).
    gamma: f64,
    /// 1 / (effective inverse mass + gamma).
    inv_den: f64,
    /// Impulse limit (N s).
    limit: f64,
    /// Chassis velocity change per unit impulse (m/s per N s, body frame).
    dv: [f64; 2],
    /// Yaw rate change per unit impulse.
    dw: f64,
}

/// The nine wheel constraints of a robot in its own frame, where they do not change as it
/// turns: built once per floor and step length, then [`TractionRows::solve`] each step
/// only rotates the chassis velocity in and the impulses out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TractionRows {
    rows: [Row; ROWS],
    radius: f64,
    dt: f64,
    /// Chassis mass and yaw inertia (kg, kg m^2).
    inertia: [f64; 3],
    /// Each row's Jacobian: its contact speed is `jacobian . (vx, vy, yaw rate)`, body frame.
    jacobian: [[f64; 3]; ROWS],
    /// `(M + sum of J^T J / gamma over the soft rows)^-1`: with no drive or roller row at
    /// its limit and every dry row at its limit, the step's velocity in one product.
    soft_inverse: [[f64; 3]; 3],
    /// Each wheel's slip stiffness (N s/m) and grip force (N, 0 for a linear curve).
    curve: [(f64, f64); 3],
    /// [`Floor::slip_ratio`]: how far the stiffness falls as the wheel's speed grows.
    slip_ratio: f64,
    /// [`Floor::roller_bias`]: the rollers' resistance outward against inward.
    roller_bias: f64,
}

/// The speed at which a slip-ratio curve's stiffness is the floor's `slip_stiffness`
/// (m/s): the middle of the Robotino lab's rim speeds.
pub const SLIP_RATIO_SPEED: f64 = 0.2;

/// The least speed a slip ratio divides by (m/s): a wheel starting from rest has a
/// stiffness at most `SLIP_RATIO_SPEED / SLIP_RATIO_FLOOR` = 10 times the floor's, which
/// the implicit row still holds steady at the lab's 1 ms step.
const SLIP_RATIO_FLOOR: f64 = 0.02;

impl TractionRows {
    /// The rows of `set` for a chassis of inverse mass `inv_mass` (1/kg) and inverse yaw
    /// inertia `inv_inertia` (1/(kg m^2)), over steps of `dt` (s).
    pub fn new(set: &WheelSet, inv_mass: f64, inv_inertia: f64, dt: f64) -> Self {
        let WheelSet {
            wheels,
            loads,
            radius,
            floor,
        } = *set;
        // Slip stiffness and roller resistance (a rolling friction) both scale with each
        // wheel's share of the load; an off-centre mass then turns the robot as it drives.
        let mean_load = (loads.iter().sum::<f64>() / 3.0).max(1e-9);
        let share = |k: usize| loads[k % 3].max(0.0) / mean_load;
        let curve = std::array::from_fn(|k| (floor.slip_stiffness * share(k), floor.grip_force * share(k)));
        let rows = std::array::from_fn(|k| {
            // Drive (0..3), then the axle twice (3..9).
            let w = &wheels[k % 3];
            let dir = if k < 3 { w.drive } else { w.axle };
            let load = loads[k % 3].max(0.0);
            let (gamma, limit) = match k {
                0..3 => (
                    1.0 / ((floor.slip_stiffness * share(k)).max(1e-9) * dt),
                    floor.mu * load * dt,
                ),
                3..6 => (
                    1.0 / ((floor.roller_resistance * share(k)).max(1e-9) * dt),
                    floor.mu * load * dt,
                ),
                // Dry rolling resistance: holds the axle still up to `c_rr N`.
                _ => (0.0, floor.rolling_resistance * load * dt),
            };
            let turn = cross(w.position, dir);
            Row {
                dir,
                arm: w.position,
                gamma,
                inv_den: 1.0 / (inv_mass + turn * turn * inv_inertia + gamma),
                limit,
                dv: [dir[0] * inv_mass, dir[1] * inv_mass],
                dw: turn * inv_inertia,
            }
        });
        let jacobian = rows.map(|r: Row| [r.dir[0], r.dir[1], cross(r.arm, r.dir)]);
        let inertia = [1.0 / inv_mass, 1.0 / inv_mass, 1.0 / inv_inertia];
        let mut a = [[0.0; 3]; 3];
        for (i, row) in a.iter_mut().enumerate() {
            row[i] = inertia[i];
        }
        for (r, j) in rows.iter().zip(&jacobian).take(6) {
            for (p, row) in a.iter_mut().enumerate() {
                for (q, x) in row.iter_mut().enumerate() {
                    *x += j[p] * j[q] / r.gamma;
                }
            }
        }
        Self {
            rows,
            radius,
            dt,
            inertia,
            jacobian,
            soft_inverse: inverse3(&a),
            curve,
            slip_ratio: floor.slip_ratio,
            roller_bias: floor.roller_bias,
        }
    }

    /// How far below the rim speed `rim` (m/s) wheel `k`'s linear row aims so that its
    /// force follows the curve at slip `s0`: `s0 - (G / C) tanh(C' s0 / G)`, with `C'` the
    /// stiffness at the larger of rim and ground speed `u` ([`Floor::slip_ratio`]); 0 for
    /// a straight line of the row's own stiffness.
    fn curve_offset(&self, k: usize, s0: f64, rim: f64) -> f64 {
        let (c, g) = self.curve[k];
        if !(c > 0.0 && s0.is_finite()) {
            return 0.0;
        }
        if self.slip_ratio > 0.0 {
            let w = self.slip_ratio;
            let u = rim.abs().max((rim - s0).abs());
            let at_u = c / (1.0 - w + w * u.max(SLIP_RATIO_FLOOR) / SLIP_RATIO_SPEED);
            let force = if g > 0.0 { g * (at_u * s0 / g).tanh() } else { at_u * s0 };
            s0 - force / c
        } else if g > 0.0 {
            s0 - g / c * (c * s0 / g).tanh()
        } else {
            0.0
        }
    }

    /// Solves one step for `body` (its inverse mass and inertia are those of
    /// [`TractionRows::new`]) at rim speeds (m/s), warm-started from `warm`, which receives
    /// this step's impulses.
    pub fn solve(&self, body: &BodyMotion, rim_speeds: [f64; 3], warm: &mut [f64; ROWS]) -> [WheelTraction; 3] {
        let rows = &self.rows;
        let sc = body.psi.sin_cos();
        let contact_speed = |v: [f64; 2], wz: f64, k: usize| {
            let Row { dir, arm, .. } = rows[k];
            dot(dir, [v[0] - wz * arm[1], v[1] + wz * arm[0]])
        };
        // The chassis velocity in its own frame.
        let (s, c) = sc;
        let [vx, vy] = body.velocity;
        let v = [c * vx + s * vy, c * vy - s * vx];
        let wz = body.yaw_rate;
        let slip0: [f64; 3] = std::array::from_fn(|i| rim_speeds[i] - contact_speed(v, wz, i));
        // What each soft row aims its contact speed at: the drive rows the rim speed less
        // the curve's offset, the roller rows 0, or with a roller bias `-b |v_a|` at the
        // step's axle speed `v_a`, which gives `-R v_a - b R |v_a|`.
        let mut aim = [0.0; ROWS];
        for i in 0..3 {
            aim[i] = rim_speeds[i] - self.curve_offset(i, slip0[i], rim_speeds[i]);
            if self.roller_bias != 0.0 {
                let axle = contact_speed(v, wz, i + 3);
                if axle.is_finite() {
                    aim[i + 3] = -self.roller_bias * axle.abs();
                }
            }
        }
        let lambda = match self.direct([v[0], v[1], wz], &aim, warm) {
            Some(l) => l,
            None => self.sweeps([v[0], v[1], wz], &aim, warm),
        };
        *warm = lambda;
        let dt = self.dt;
        std::array::from_fn(|i| {
            let (d, a) = (rows[i].dir, rows[i + 3].dir);
            let (ld, la) = (lambda[i], lambda[i + 3] + lambda[i + 6]);
            WheelTraction {
                impulse: rot(sc, [d[0] * ld + a[0] * la, d[1] * ld + a[1] * la]),
                offset: rot(sc, rows[i].arm),
                drive_force: ld / dt,
                slip: slip0[i],
                load_torque: ld / dt * self.radius,
            }
        })
    }

    /// The impulses in one solve, when last step's set of rows at their limits still
    /// holds: every dry row at its limit (the rollers turning), no drive or roller row at
    /// its limit. Then the soft rows are linear in the velocity, which comes out of one
    /// 3 x 3 product; `None` when the result breaks the assumption (the sweeps decide).
    fn direct(&self, u: [f64; 3], aim: &[f64; ROWS], warm: &[f64; ROWS]) -> Option<[f64; ROWS]> {
        let (rows, j) = (&self.rows, &self.jacobian);
        let mut lambda = [0.0; ROWS];
        let mut b: [f64; 3] = std::array::from_fn(|p| self.inertia[p] * u[p]);
        for k in 0..ROWS {
            let limit = rows[k].limit;
            if k < 6 {
                if warm[k].abs() >= limit {
                    return None;
                }
                (0..3).for_each(|p| b[p] += j[k][p] * aim[k] / rows[k].gamma);
            } else {
                if warm[k].abs() != limit {
                    return None;
                }
                lambda[k] = warm[k];
                (0..3).for_each(|p| b[p] += j[k][p] * lambda[k]);
            }
        }
        let m = &self.soft_inverse;
        let next: [f64; 3] = std::array::from_fn(|p| m[p][0] * b[0] + m[p][1] * b[1] + m[p][2] * b[2]);
        let speed = |k: usize| j[k][0] * next[0] + j[k][1] * next[1] + j[k][2] * next[2];
        for k in 0..ROWS {
            if k < 6 {
                lambda[k] = (aim[k] - speed(k)) / rows[k].gamma;
                if lambda[k].abs() > rows[k].limit {
                    return None;
                }
            } else if lambda[k] * speed(k) > 0.0 {
                // The dry resistance must oppose the axle's motion to stay at its limit.
                return None;
            }
        }
        Some(lambda)
    }

    /// Projected Gauss-Seidel over the nine rows from `warm`, for velocity `u`.
    fn sweeps(&self, u: [f64; 3], aim: &[f64; ROWS], warm: &[f64; ROWS]) -> [f64; ROWS] {
        let rows = &self.rows;
        let contact_speed = |v: [f64; 2], wz: f64, k: usize| {
            let Row { dir, arm, .. } = rows[k];
            dot(dir, [v[0] - wz * arm[1], v[1] + wz * arm[0]])
        };
        let (mut v, mut wz) = ([u[0], u[1]], u[2]);
        let mut lambda = [0.0f64; ROWS];
        for k in 0..ROWS {
            let Row { limit, dv, dw, .. } = rows[k];
            lambda[k] = warm[k].clamp(-limit, limit);
            v = [v[0] + dv[0] * lambda[k], v[1] + dv[1] * lambda[k]];
            wz += dw * lambda[k];
        }
        for _ in 0..ITERATIONS {
            let mut largest = 0.0f64;
            for k in 0..ROWS {
                let Row {
                    gamma,
                    inv_den,
                    limit,
                    dv,
                    dw,
                    ..
                } = rows[k];
                let error = aim[k] - contact_speed(v, wz, k);
                let new = (lambda[k] + (error - gamma * lambda[k]) * inv_den).clamp(-limit, limit);
                let d = new - lambda[k];
                lambda[k] = new;
                v = [v[0] + dv[0] * d, v[1] + dv[1] * d];
                wz += dw * d;
                largest = largest.max(d.abs());
            }
            if largest < CONVERGED {
                break;
            }
        }
        lambda
    }
}

/// The inverse of a symmetric positive definite 3 x 3 matrix (by cofactors).
fn inverse3(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]
    };
    let det = a[0][0] * c(0, 0) + a[0][1] * c(0, 1) + a[0][2] * c(0, 2);
    std::array::from_fn(|i| std::array::from_fn(|j| c(j, i) / det))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::RobotProfile;

    #[test]
    fn symmetric_robot_loads_each_wheel_equally() {
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let loads = static_normal_loads(&wheel_geometry(&p.wheels), 1.5, [0.0, 0.0]);
        for l in loads {
            assert!((l - 1.5 * 9.81 / 3.0).abs() < 1e-9);
        }
        let off = static_normal_loads(&wheel_geometry(&p.wheels), 1.5, [0.02, 0.0]);
        assert!(off[0] > off[1] && (off.iter().sum::<f64>() - 1.5 * 9.81).abs() < 1e-9);
    }

    /// The lab robot's rows with an off-centre load, at 1 kHz.
    fn lab_rows() -> TractionRows {
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let wheels = wheel_geometry(&p.wheels);
        let set = WheelSet {
            wheels: &wheels,
            loads: [4.0, 5.0, 5.7],
            radius: 0.0177,
            floor: &p.floor,
        };
        TractionRows::new(&set, 1.0 / 1.5, 1.0 / 0.0113, 0.001)
    }

    /// The thesis robot's wheels on `floor` with unequal loads (mean 5 N), under a chassis
    /// so heavy (1e9 kg) that one 1 ms step leaves its velocity as it was: every force is
    /// then the constitutive law's at the step's slip. The implicit solve returns
    /// `F = C s / (1 + C dt / m_eff)`, so the law holds to about `C dt 1e-9 < 1e-9` of `F`.
    fn heavy_rows(floor: &Floor) -> (TractionRows, [WheelGeometry; 3], [f64; 3]) {
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let wheels = wheel_geometry(&p.wheels);
        let loads = [4.0, 5.0, 6.0];
        let set = WheelSet {
            wheels: &wheels,
            loads,
            radius: 0.0177,
            floor,
        };
        (TractionRows::new(&set, 1e-9, 1e-9, 0.001), wheels, loads)
    }

    fn moving(velocity: [f64; 2], yaw_rate: f64, psi: f64) -> BodyMotion {
        BodyMotion {
            velocity,
            yaw_rate,
            psi,
            inv_mass: 1e-9,
            inv_inertia: 1e-9,
        }
    }

    /// The rows' aims for rims at `rim` (m/s) on a linear curve without roller bias.
    fn aims(rim: [f64; 3]) -> [f64; ROWS] {
        std::array::from_fn(|k| if k < 3 { rim[k] } else { 0.0 })
    }

    /// Relative agreement the heavy chassis allows (see [`heavy_rows`]).
    const LAW: f64 = 1e-8;

    #[test]
    fn drive_force_is_the_profiles_slip_stiffness_times_slip_scaled_by_load() {
        // docs/physics.md: F = C s below saturation, C scaled by the wheel's share of the
        // load (4, 5, 6 N of a 5 N mean: 0.8, 1.0, 1.2 C).
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let (rows, _, loads) = heavy_rows(&p.floor);
        let c = p.floor.slip_stiffness;
        assert_eq!(c, 400.0, "the profile's slope, which this test pins");
        for k in 0..3 {
            for s in [0.001, 0.004, -0.002, -0.005] {
                let mut rim = [0.0; 3];
                rim[k] = s;
                let t = rows.solve(&moving([0.0; 2], 0.0, 0.0), rim, &mut [0.0; ROWS]);
                let expected = c * loads[k] / 5.0 * s;
                assert!(expected.abs() < p.floor.mu * loads[k], "below saturation");
                assert!(
                    (t[k].drive_force - expected).abs() <= LAW * expected.abs(),
                    "wheel {k}, slip {s}: {} N against C N_k / N s = {expected} N",
                    t[k].drive_force
                );
                assert!((t[k].slip - s).abs() < 1e-15);
                assert!((t[k].load_torque - expected * 0.0177).abs() <= LAW * expected.abs() * 0.0177);
                for j in (0..3).filter(|&j| j != k) {
                    assert!(
                        t[j].drive_force.abs() < 1e-9,
                        "wheel {j} has no slip: {}",
                        t[j].drive_force
                    );
                }
            }
        }
    }

    /// Regression (mutants of `TractionRows::solve`'s contact speed: the yaw terms and the
    /// body-frame velocity's sign survived the crate's tests): rims turning at what a rigid
    /// body's contact points do, `v + w x r` in the body frame of a robot turned `psi`,
    /// slip on no wheel and are driven by no force.
    #[test]
    fn rims_at_a_turning_and_spinning_body_s_contact_speeds_have_no_slip() {
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let (rows, wheels, _) = heavy_rows(&p.floor);
        let (psi, v_world, wz) = (0.7f64, [0.05, -0.03], 0.4);
        let (s, c) = psi.sin_cos();
        let v = [c * v_world[0] + s * v_world[1], -s * v_world[0] + c * v_world[1]];
        let rim: [f64; 3] = std::array::from_fn(|k| {
            let [x, y] = wheels[k].position;
            dot(wheels[k].drive, [v[0] - wz * y, v[1] + wz * x])
        });
        assert!(rim.iter().all(|r| r.abs() > 1e-3), "every wheel turns: {rim:?}");
        let t = rows.solve(&moving(v_world, wz, psi), rim, &mut [0.0; ROWS]);
        for (k, w) in t.iter().enumerate() {
            assert!(w.slip.abs() < 1e-12, "wheel {k} slips {} m/s", w.slip);
            assert!(w.drive_force.abs() < 1e-6, "wheel {k} drives {} N", w.drive_force);
        }
        // The same rims on the body turned the other way, or spinning the other way, slip.
        for (psi, wz) in [(-psi, wz), (psi, -wz)] {
            let t = rows.solve(&moving(v_world, wz, psi), rim, &mut [0.0; ROWS]);
            assert!(t.iter().any(|w| w.slip.abs() > 1e-3), "psi {psi}, w {wz}: {t:?}");
        }
    }

    #[test]
    fn every_wheel_saturates_at_mu_times_its_own_load() {
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let (rows, _, loads) = heavy_rows(&p.floor);
        // Slips of metres per second: far past C s = mu N on each wheel.
        let rim = [3.0, -2.0, 5.0];
        let t = rows.solve(&moving([0.0; 2], 0.0, 0.0), rim, &mut [0.0; ROWS]);
        for k in 0..3 {
            let limit = p.floor.mu * loads[k] * rim[k].signum();
            assert!(
                (t[k].drive_force - limit).abs() < 1e-12,
                "wheel {k}: {} N against mu N_k = {limit} N",
                t[k].drive_force
            );
        }
        // The same through the sweeps, which meet the limits as clamps.
        let lambda = rows.sweeps([0.0; 3], &aims(rim), &[0.0; ROWS]);
        for k in 0..3 {
            assert!((lambda[k] / 0.001 - p.floor.mu * loads[k] * rim[k].signum()).abs() < 1e-12);
        }
    }

    /// The force along wheel `k`'s axle (N) in the result of a solve at yaw `psi`.
    fn axle_force(t: &WheelTraction, w: &WheelGeometry, psi: f64) -> f64 {
        let a = rot(psi.sin_cos(), w.axle);
        dot(t.impulse, a) / 0.001
    }

    #[test]
    fn rollers_resist_sideways_motion_viscously_by_direction_and_by_dry_rolling_resistance() {
        // docs/physics.md: across the drive direction F = -c (1 + b sign(a . v)) N_k / N
        // (a . v), and the dry part -c_rr N_k sign(a . v); the rims turn at the ground
        // speed (no drive slip).
        let mut floor = RobotProfile::built_in("ntnu-omni").unwrap().floor;
        floor.roller_resistance = 3.0;
        for (c_rr, bias) in [(0.0, 0.0), (0.02, 0.0), (0.0, 0.4), (0.02, -0.3)] {
            floor.rolling_resistance = c_rr;
            floor.roller_bias = bias;
            let (rows, wheels, loads) = heavy_rows(&floor);
            for (v, psi) in [([0.03, 0.0], 0.0), ([-0.01, 0.02], 0.0), ([0.02, 0.015], 1.1)] {
                let body = moving(v, 0.0, psi);
                let rim = wheels.map(|w| dot(rot(psi.sin_cos(), w.drive), v));
                let t = rows.solve(&body, rim, &mut [0.0; ROWS]);
                for k in 0..3 {
                    let across = dot(rot(psi.sin_cos(), wheels[k].axle), v);
                    let viscous = floor.roller_resistance * (1.0 + bias * across.signum()) * loads[k] / 5.0;
                    let expected = -viscous * across - c_rr * loads[k] * across.signum();
                    let got = axle_force(&t[k], &wheels[k], psi);
                    assert!(
                        (got - expected).abs() <= LAW * expected.abs() + 1e-12,
                        "c_rr {c_rr}, bias {bias}, v {v:?}, wheel {k}: {got} N against {expected} N"
                    );
                    assert!(t[k].drive_force.abs() < 1e-9, "no drive slip: {}", t[k].drive_force);
                }
            }
        }
    }

    #[test]
    fn a_drive_force_pushes_along_the_wheels_direction_turned_by_the_yaw() {
        // The impulse of a slipping wheel is F dt along its drive direction in the world,
        // R(psi) d_k, applied at R(psi) p_k: it turns with the robot.
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let (rows, wheels, _) = heavy_rows(&p.floor);
        for psi in [0.0f64, 0.5, 2.0, -2.6] {
            let (s, c) = psi.sin_cos();
            for (k, w) in wheels.iter().enumerate() {
                let mut rim = [0.0; 3];
                rim[k] = 0.003;
                let t = rows.solve(&moving([0.0; 2], 0.0, psi), rim, &mut [0.0; ROWS]);
                let f = t[k].drive_force;
                assert!(f > 0.0);
                let along = [c * w.drive[0] - s * w.drive[1], s * w.drive[0] + c * w.drive[1]];
                let at = [
                    c * w.position[0] - s * w.position[1],
                    s * w.position[0] + c * w.position[1],
                ];
                for i in 0..2 {
                    assert!(
                        (t[k].impulse[i] - f * 0.001 * along[i]).abs() < 1e-15,
                        "yaw {psi}, wheel {k}: impulse {:?} against F dt R d = {:?}",
                        t[k].impulse,
                        along.map(|x| x * f * 0.001)
                    );
                    assert!((t[k].offset[i] - at[i]).abs() < 1e-15);
                }
                // Drive directions are CCW tangents: a forward wheel turns the robot CCW.
                assert!(cross(t[k].offset, t[k].impulse) > 0.0);
            }
        }
    }

    #[test]
    fn with_a_grip_force_the_drive_force_follows_the_bent_curve() {
        // A chassis so heavy that one step does not change its speed: the drive force is
        // the curve's at the step's slip, G tanh(C s / G), not the line's C s.
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let wheels = wheel_geometry(&p.wheels);
        let (c, g) = (100.0, 10.0);
        let floor = Floor {
            mu: 2.0,
            slip_stiffness: c,
            roller_resistance: 0.0,
            rolling_resistance: 0.0,
            grip_force: g,
            slip_ratio: 0.0,
            roller_bias: 0.0,
            load_spread: 0.0,
            grip_spread: 0.0,
            turn_spread: 0.0,
            turn_rate: 0.0,
        };
        let set = WheelSet {
            wheels: &wheels,
            loads: [5.0; 3],
            radius: 0.0177,
            floor: &floor,
        };
        let rows = TractionRows::new(&set, 1e-9, 1e-9, 0.001);
        let at_rest = BodyMotion {
            velocity: [0.0; 2],
            yaw_rate: 0.0,
            psi: 0.0,
            inv_mass: 1e-9,
            inv_inertia: 1e-9,
        };
        for s in [0.01, 0.05, 0.2, -0.08] {
            let t = rows.solve(&at_rest, [s, 0.0, 0.0], &mut [0.0; ROWS]);
            let bent = g * (c * s / g).tanh();
            assert!(
                (t[0].drive_force - bent).abs() < 1e-6 * g,
                "slip {s}: {} against {bent}",
                t[0].drive_force
            );
            assert!(t[1].drive_force.abs() < 1e-6 && t[2].drive_force.abs() < 1e-6);
        }
        // Without one, the line.
        let linear = Floor {
            grip_force: 0.0,
            ..floor
        };
        let rows = TractionRows::new(&WheelSet { floor: &linear, ..set }, 1e-9, 1e-9, 0.001);
        let t = rows.solve(&at_rest, [0.05, 0.0, 0.0], &mut [0.0; ROWS]);
        assert!((t[0].drive_force - c * 0.05).abs() < 1e-6, "{}", t[0].drive_force);
    }

    #[test]
    fn on_a_slip_ratio_curve_the_same_slip_ratio_gives_the_same_force_at_any_speed() {
        // docs/physics.md: at `slip_ratio` 1 the force is C (0.2 m/s / u) s, which is a
        // function of s / u alone; at 0 it is C s however fast the wheel turns.
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let ratio = Floor {
            mu: 2.0,
            grip_force: 0.0,
            slip_ratio: 1.0,
            ..p.floor.clone()
        };
        let force = |floor: &Floor, ground: f64, slip: f64| {
            let (rows, wheels, _) = heavy_rows(floor);
            let v = [wheels[0].drive[0] * ground, wheels[0].drive[1] * ground];
            let mut rim: [f64; 3] = std::array::from_fn(|k| dot(wheels[k].drive, v));
            rim[0] += slip;
            rows.solve(&moving(v, 0.0, 0.0), rim, &mut [0.0; ROWS])[0].drive_force
        };
        let c0 = p.floor.slip_stiffness * 4.0 / 5.0;
        for (ground, slip) in [(0.1f64, 0.005), (0.3, 0.015), (0.2, -0.01)] {
            let rim = ground + slip;
            let expected = c0 * SLIP_RATIO_SPEED / rim.abs().max(ground) * slip;
            let f = force(&ratio, ground, slip);
            assert!(
                (f - expected).abs() < LAW * expected.abs(),
                "{ground} m/s: {f} N, not {expected} N"
            );
        }
        assert!((force(&ratio, 0.1, 0.005) - force(&ratio, 0.3, 0.015)).abs() < 1e-6);
        // Near rest the speed it divides by stops at SLIP_RATIO_FLOOR.
        let f = force(&ratio, 0.0, 0.001);
        let expected = c0 * SLIP_RATIO_SPEED / SLIP_RATIO_FLOOR * 0.001;
        assert!((f - expected).abs() < LAW * expected, "{f} N, not {expected} N");
        // Half way: the stiffness at 0.2 m/s is C, at 0.6 m/s C / 2.
        let half = Floor {
            slip_ratio: 0.5,
            ..ratio.clone()
        };
        let f = force(&half, 0.58, 0.02);
        assert!((f - c0 / 2.0 * 0.02).abs() < LAW * c0 * 0.02, "{f} N");
        // Off, the slip speed's line.
        let line = Floor {
            slip_ratio: 0.0,
            ..ratio
        };
        let f = force(&line, 0.3, 0.01);
        assert!((f - c0 * 0.01).abs() < LAW * c0 * 0.01, "{f} N");
    }

    #[test]
    fn turning_the_robot_turns_its_traction() {
        // The rows live in the robot's frame: the same motion seen at another yaw gives
        // the same wheel forces, and the impulses turned with it.
        let rows = lab_rows();
        let body = |psi: f64| {
            let (s, c) = psi.sin_cos();
            BodyMotion {
                velocity: [c * 0.05 - s * 0.02, s * 0.05 + c * 0.02],
                yaw_rate: 0.3,
                psi,
                inv_mass: 1.0 / 1.5,
                inv_inertia: 1.0 / 0.0113,
            }
        };
        let rim = [0.04, -0.07, 0.02];
        let flat = rows.solve(&body(0.0), rim, &mut [0.0; ROWS]);
        let psi = 2.1f64;
        let turned = rows.solve(&body(psi), rim, &mut [0.0; ROWS]);
        let (s, c) = psi.sin_cos();
        for (a, b) in flat.iter().zip(&turned) {
            assert!((a.drive_force - b.drive_force).abs() < 1e-9 && (a.slip - b.slip).abs() < 1e-12);
            let i = [c * a.impulse[0] - s * a.impulse[1], s * a.impulse[0] + c * a.impulse[1]];
            assert!((i[0] - b.impulse[0]).abs() < 1e-12 && (i[1] - b.impulse[1]).abs() < 1e-12);
        }
        assert!(flat.iter().any(|t| t.drive_force.abs() > 0.1), "{flat:?}");
    }

    #[test]
    fn one_product_gives_the_impulses_the_sweeps_converge_to() {
        // Driving states of the lab robot, each after a step that put the rollers' dry
        // resistance at its limit: the direct solve must agree with Gauss-Seidel.
        let rows = lab_rows();
        let mut direct = 0;
        for k in 0..200 {
            let a = k as f64 * 0.7;
            let u = [0.08 * a.cos(), 0.08 * a.sin(), 0.2 * (1.3 * a).sin()];
            // Rims turning at the ground speed give or take a few mm/s of slip.
            let slip = [0.003 * (a + 1.0).sin(), 0.002 * (a + 2.0).cos(), -0.004 * a.sin()];
            let rim: [f64; 3] = std::array::from_fn(|i| {
                let j = rows.jacobian[i];
                j[0] * u[0] + j[1] * u[1] + j[2] * u[2] + slip[i]
            });
            let warm = rows.sweeps(u, &aims(rim), &[0.0; ROWS]);
            let Some(fast) = rows.direct(u, &aims(rim), &warm) else {
                continue;
            };
            direct += 1;
            let slow = rows.sweeps(u, &aims(rim), &warm);
            for (f, s) in fast.iter().zip(&slow) {
                assert!((f - s).abs() < 1e-9, "state {k}: {fast:?} against {slow:?}");
            }
        }
        assert!(direct > 150, "the direct solve applied in {direct} of 200 states");
    }

    #[test]
    fn traction_is_bounded_by_friction() {
        let p = RobotProfile::built_in("ntnu-omni").unwrap();
        let body = BodyMotion {
            velocity: [0.0, 0.0],
            yaw_rate: 0.0,
            psi: 0.0,
            inv_mass: 1.0 / 1.5,
            inv_inertia: 1.0 / 0.0113,
        };
        let loads = [4.9; 3];
        // A huge rim speed: every wheel saturates at mu N.
        let wheels = wheel_geometry(&p.wheels);
        let set = WheelSet {
            wheels: &wheels,
            loads,
            radius: 0.0177,
            floor: &p.floor,
        };
        let t = solve(&body, &set, [100.0, 0.0, 0.0], 0.001, &mut [0.0; ROWS]);
        assert!(t[0].drive_force <= p.floor.mu * 4.9 + 1e-9);
        assert!(t[0].drive_force > 0.0 && t[0].load_torque > 0.0);
    }
}
