//! The `dynamic` world: one rapier rigid body per robot, static obstacles and walls, wheel
//! actuators and traction applied at the contact points, contacts recorded as events.
//! Robots clear of everything are stepped outside rapier's solver ([`free_drive`]).

use crate::actuator::{ActuatorState, WheelActuator};
use crate::dc_motor::DcMotorActuator;
use crate::free_drive::{self, FreeMotion, StaticShape};
use crate::planar_state::PlanarState;
use crate::profile::{ActuatorParams, Floor, RobotProfile};
use crate::servo_actuator::ServoActuator;
use crate::servo_table::ServoTable;
use crate::traction::{self, BodyMotion, TractionRows, WheelGeometry, WheelTraction};
use rapier2d::prelude::*;
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

/// Contact skin of a robot's collider (m): contacts act this far out, which keeps them
/// from being lost between polygon edges; small against any distance a lab measures.
const ROBOT_CONTACT_SKIN: Real = 0.001;

/// Contact points closer than this (m) count as touching even before any force: the
/// solver holds a robot about its skin away, so touching is the skin plus half a millimetre.
const TOUCHING_GAP: Real = ROBOT_CONTACT_SKIN + 5e-4;

/// Something a robot can touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Party {
    /// A robot (0-based).
    Robot(usize),
    /// An obstacle (0-based).
    Obstacle(usize),
    /// The arena wall.
    Wall,
}

/// Whether a contact began or ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactPhase {
    /// The two began touching.
    Started,
    /// They parted; `peak_force_n` covers the whole contact.
    Ended,
}

/// A contact, as a fact for the logs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// When (s).
    pub time: f64,
    /// Start or end.
    pub phase: ContactPhase,
    /// First party (the robot).
    pub a: Party,
    /// Second party.
    pub b: Party,
    /// Largest contact force so far in this contact (N).
    pub peak_force_n: f64,
    /// Relative speed of the two centres when it started (m/s).
    pub impact_speed: f64,
}

/// One wheel's state after a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelState {
    /// Its actuator.
    pub actuator: ActuatorState,
    /// Slip: rim speed minus ground speed along the drive direction (m/s).
    pub slip: f64,
    /// Drive force the floor applied (N).
    pub drive_force: f64,
    /// Static normal load (N).
    pub normal_load: f64,
}

/// One wheel's actuator, held in place rather than boxed: a robot's three sit with the rest
/// of its state in memory, which thousands of robots stepped at 1 kHz notice.
enum Actuator {
    Servo(ServoActuator),
    /// Boxed: its parameters would triple the size of every robot's wheels.
    DcMotor(Box<DcMotorActuator>),
}

impl Actuator {
    fn get(&self) -> &dyn WheelActuator {
        match self {
            Actuator::Servo(s) => s,
            Actuator::DcMotor(d) => d.as_ref(),
        }
    }

    fn get_mut(&mut self) -> &mut dyn WheelActuator {
        match self {
            Actuator::Servo(s) => s,
            Actuator::DcMotor(d) => d.as_mut(),
        }
    }

    #[inline]
    fn step(&mut self, dt: f64, load_torque: f64) -> f64 {
        // Matched, not dispatched through the trait object, so the servo step inlines.
        match self {
            Actuator::Servo(s) => s.step(dt, load_torque),
            Actuator::DcMotor(d) => d.step(dt, load_torque),
        }
    }
}

/// What a robot's traction rows are built from: read when the floor under it changes,
/// kept apart from [`RobotBody`] so that the state stepped 1000 times a second packs tight.
struct RobotSpec {
    wheels: [WheelGeometry; 3],
    /// Static normal loads (N).
    loads: [f64; 3],
    floor: Floor,
}

struct RobotBody {
    body: RigidBodyHandle,
    actuators: [Actuator; 3],
    wheel_radius: f64,
    inv_mass: f64,
    inv_inertia: f64,
    traction: [WheelTraction; 3],
    /// Last step's wheel impulses, to warm-start the traction solve.
    warm: [f64; traction::ROWS],
    /// Taken off the floor: no traction, no collisions.
    lifted: bool,
    /// Its traction rows, shared by every robot on the same floor with the same wheels
    /// and loads: one copy stays in cache where thousands of robots drive.
    rows: Arc<TractionRows>,
    /// Its chassis while it drives clear of everything (its rapier body is disabled then);
    /// `None` while rapier steps it.
    free: Option<FreeMotion>,
    /// Bounding radius of its outline (m).
    radius: f64,
    /// How much faster than its drive each wheel's rim meets the floor (m/s): the floor's
    /// `turn_rate` times the wheels' distance from the centre.
    turn_rim_speed: f64,
}

impl RobotBody {
    /// Steps the actuators against last step's load and solves this step's traction on
    /// `rb` (the robot's body), leaving the wheel impulses in `self.traction`.
    fn drive(&mut self, bodies: &RigidBodySet, dt: f64) {
        let (v, wz, psi) = match &self.free {
            Some(f) => (f.velocity, f.yaw_rate, f.psi),
            None => {
                let rb = &bodies[self.body];
                let v = rb.linvel();
                (
                    [v.x as f64, v.y as f64],
                    rb.angvel() as f64,
                    rb.rotation().angle() as f64,
                )
            }
        };
        let mut rim: [f64; 3] =
            std::array::from_fn(|i| self.actuators[i].step(dt, self.traction[i].load_torque) * self.wheel_radius);
        if self.turn_rim_speed != 0.0 {
            // Every wheel's drive direction is its CCW tangent: the same rim speed on all
            // three turns the robot about its centre.
            rim.iter_mut().for_each(|r| *r += self.turn_rim_speed);
        }
        let motion = BodyMotion {
            velocity: v,
            yaw_rate: wz,
            psi,
            inv_mass: self.inv_mass,
            inv_inertia: self.inv_inertia,
        };
        self.traction = self.rows.solve(&motion, rim, &mut self.warm);
        // Clear of everything, the chassis takes its step here, as rapier would take it.
        if let Some(f) = self.free.as_mut() {
            for t in &self.traction {
                f.apply_impulse(t.impulse, t.offset, self.inv_mass, self.inv_inertia);
            }
            f.integrate(dt);
        }
    }
}

/// Above this many robots the wheels are stepped on several threads.
pub const PARALLEL_ROBOTS: usize = 1024;

#[derive(Debug, Clone, Copy)]
struct Touch {
    peak: f64,
    impact: f64,
}

impl Touch {
    /// This contact between `key`'s parties as an event at `time`.
    fn event(&self, key: (Party, Party), phase: ContactPhase, time: f64) -> ContactEvent {
        ContactEvent {
            time,
            phase,
            a: key.0,
            b: key.1,
            peak_force_n: self.peak,
            impact_speed: self.impact,
        }
    }
}

/// Restitution and friction of obstacles and walls.
const STATIC_RESTITUTION: Real = 0.1;
const STATIC_FRICTION: Real = 0.5;

/// The physical world of a `dynamic` run.
pub struct TwinWorld {
    physics: PhysicsWorld,
    robots: Vec<RobotBody>,
    /// What each robot's traction rows are built from, by robot.
    specs: Vec<RobotSpec>,
    parties: HashMap<ColliderHandle, Party>,
    obstacles: usize,
    touching: BTreeMap<(Party, Party), Touch>,
    events: Vec<ContactEvent>,
    dt: f64,
    steps: u64,
    /// Traction rows by everything they are built from (as bits), shared between robots.
    shared_rows: HashMap<Vec<u64>, Arc<TractionRows>>,
    /// Obstacles and walls, for the clearance check.
    statics: Vec<StaticShape>,
    /// The step of the next clearance check.
    next_check: u64,
    /// The robots rapier steps (not driving free), in robot order.
    engaged: Vec<usize>,
}

impl TwinWorld {
    /// An empty plane without gravity (the floor is modelled by traction) stepped every `dt` s.
    pub fn new(dt: f64) -> Self {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::ZERO;
        physics.integration_parameters.dt = dt as Real;
        Self {
            physics,
            robots: Vec::new(),
            specs: Vec::new(),
            parties: HashMap::new(),
            obstacles: 0,
            touching: BTreeMap::new(),
            events: Vec::new(),
            dt,
            steps: 0,
            shared_rows: HashMap::new(),
            statics: Vec::new(),
            next_check: 0,
            engaged: Vec::new(),
        }
    }

    /// Adds a robot at `(x, y, psi)`; `servo_gains` scale each servo's curve (1 nominal).
    pub fn add_robot(&mut self, profile: &RobotProfile, x: f64, y: f64, psi: f64, servo_gains: [f64; 3]) -> usize {
        let c = &profile.chassis;
        let rb = RigidBodyBuilder::dynamic()
            .translation(Vector::new(x as Real, y as Real))
            .rotation(psi as Real)
            .additional_mass_properties(MassProperties::new(Vector::ZERO, c.mass as Real, c.inertia as Real))
            .can_sleep(false)
            .ccd_enabled(true)
            .build();
        let body = self.physics.bodies.insert(rb);
        let outline: Vec<Vector> = c
            .outline
            .iter()
            .map(|v| Vector::new(v[0] as Real, v[1] as Real))
            .collect();
        let collider = ColliderBuilder::convex_hull(&outline)
            .expect("validated convex outline")
            // Without a skin, parry's polygon contact was lost when a turning chassis
            // brought an edge parallel to a wall, and the robot drove into it (500 Hz).
            .contact_skin(ROBOT_CONTACT_SKIN)
            .density(0.0)
            .restitution(profile.contact.restitution as Real)
            .friction(profile.contact.friction as Real)
            .build();
        let handle = self
            .physics
            .colliders
            .insert_with_parent(collider, body, &mut self.physics.bodies);
        let index = self.robots.len();
        self.parties.insert(handle, Party::Robot(index));
        // Rapier steps it until the next check, which comes at once.
        self.engaged.push(index);
        self.next_check = self.steps;
        let wheels = traction::wheel_geometry(&profile.wheels);
        let actuators: [Actuator; 3] = match &profile.actuator {
            ActuatorParams::Servo(s) => servo_gains.map(|g| {
                let table = ServoTable::new(s.curve.clone()).expect("validated curve");
                Actuator::Servo(ServoActuator::new(table, s.time_constant, s.max_shaft_speed, g))
            }),
            ActuatorParams::DcMotor(d) => {
                std::array::from_fn(|_| Actuator::DcMotor(Box::new(DcMotorActuator::new(d.clone()))))
            }
        };
        let loads = traction::static_normal_loads(&wheels, c.mass, c.centre_of_mass);
        let rows = self.rows_for(
            &wheels,
            loads,
            &profile.floor,
            profile.wheels.radius,
            1.0 / c.mass,
            1.0 / c.inertia,
        );
        self.specs.push(RobotSpec {
            wheels,
            loads,
            floor: profile.floor.clone(),
        });
        self.robots.push(RobotBody {
            body,
            actuators,
            wheel_radius: profile.wheels.radius,
            inv_mass: 1.0 / c.mass,
            inv_inertia: 1.0 / c.inertia,
            traction: [WheelTraction::default(); 3],
            warm: [0.0; traction::ROWS],
            lifted: false,
            rows: Arc::clone(&rows),
            free: None,
            radius: c.outline.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max),
            turn_rim_speed: profile.floor.turn_rate * profile.wheels.centre_to_wheel,
        });
        index
    }

    /// Adds a fixed disc obstacle of `radius` (m) at `(x, y)`.
    pub fn add_obstacle(&mut self, x: f64, y: f64, radius: f64) -> usize {
        let body = self
            .physics
            .bodies
            .insert(RigidBodyBuilder::fixed().translation(Vector::new(x as Real, y as Real)));
        self.add_static(
            ColliderBuilder::ball(radius as Real),
            body,
            Party::Obstacle(self.obstacles),
        );
        self.statics.push(StaticShape::Disc([x, y], radius));
        self.obstacles += 1;
        self.obstacles - 1
    }

    /// Adds walls (0.05 m thick) around the rectangle `min..max` (m).
    pub fn add_walls(&mut self, min: [f64; 2], max: [f64; 2]) {
        let t = 0.05;
        let (cx, cy) = ((min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0);
        let (hx, hy) = ((max[0] - min[0]) / 2.0 + t, (max[1] - min[1]) / 2.0 + t);
        let body = self.physics.bodies.insert(RigidBodyBuilder::fixed());
        for (x, y, w, h) in [
            (cx, max[1] + t / 2.0, hx, t / 2.0),
            (cx, min[1] - t / 2.0, hx, t / 2.0),
            (max[0] + t / 2.0, cy, t / 2.0, hy),
            (min[0] - t / 2.0, cy, t / 2.0, hy),
        ] {
            let col = ColliderBuilder::cuboid(w as Real, h as Real).translation(Vector::new(x as Real, y as Real));
            self.add_static(col, body, Party::Wall);
            self.statics.push(StaticShape::Box([x, y], [w, h]));
        }
    }

    /// Attaches a static collider to `body` and remembers whom it stands for.
    fn add_static(&mut self, col: ColliderBuilder, body: RigidBodyHandle, party: Party) {
        let col = col.restitution(STATIC_RESTITUTION).friction(STATIC_FRICTION).build();
        let handle = self
            .physics
            .colliders
            .insert_with_parent(col, body, &mut self.physics.bodies);
        self.parties.insert(handle, party);
    }

    /// Sets the three wheel commands of `robot` (servo table units, or wheel rad/s).
    pub fn set_commands(&mut self, robot: usize, commands: [f64; 3]) {
        for (a, c) in self.robots[robot].actuators.iter_mut().zip(commands) {
            a.get_mut().set_command(c);
        }
    }

    /// Takes `robot` off the floor: its body leaves the simulation (it stops, and nothing
    /// touches it any more); its state stays where it was lifted.
    pub fn lift_robot(&mut self, robot: usize) {
        let r = &mut self.robots[robot];
        if !r.lifted {
            r.lifted = true;
            if let Some(f) = r.free.as_mut() {
                f.velocity = [0.0; 2];
                f.yaw_rate = 0.0;
            }
            let rb = &mut self.physics.bodies[r.body];
            rb.set_linvel(Vector::ZERO, false);
            rb.set_angvel(0.0, false);
            rb.set_enabled(false);
        }
    }

    /// Sets the wheel-floor friction coefficient under `robot` (a floor patch it drives
    /// onto); the profile's other floor parameters stay.
    pub fn set_floor_mu(&mut self, robot: usize, mu: f64) {
        let (r, spec) = (&self.robots[robot], &self.specs[robot]);
        if spec.floor.mu != mu {
            let floor = Floor {
                mu,
                ..spec.floor.clone()
            };
            let (wheels, loads, radius, inv_mass, inv_inertia) =
                (spec.wheels, spec.loads, r.wheel_radius, r.inv_mass, r.inv_inertia);
            let rows = self.rows_for(&wheels, loads, &floor, radius, inv_mass, inv_inertia);
            self.specs[robot].floor = floor;
            self.robots[robot].rows = rows;
        }
    }

    /// The traction rows of a robot with these wheels, loads (N), floor, wheel radius (m),
    /// inverse mass and inertia, over this world's step: shared with any robot alike.
    fn rows_for(
        &mut self,
        wheels: &[WheelGeometry; 3],
        loads: [f64; 3],
        floor: &Floor,
        radius: f64,
        inv_mass: f64,
        inv_inertia: f64,
    ) -> Arc<TractionRows> {
        let mut key: Vec<f64> = wheels
            .iter()
            .flat_map(|w| [w.position, w.drive, w.axle])
            .flatten()
            .collect();
        key.extend(loads);
        key.extend([
            floor.mu,
            floor.slip_stiffness,
            floor.roller_resistance,
            floor.rolling_resistance,
        ]);
        key.extend([radius, inv_mass, inv_inertia, self.dt]);
        let key: Vec<u64> = key.into_iter().map(f64::to_bits).collect();
        let dt = self.dt;
        let rows = self.shared_rows.entry(key).or_insert_with(|| {
            let set = traction::WheelSet {
                wheels,
                loads,
                radius,
                floor,
            };
            Arc::new(TractionRows::new(&set, inv_mass, inv_inertia, dt))
        });
        Arc::clone(rows)
    }

    /// Physics step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// One physics step: clearance check (when due), actuators, traction, the chassis of
    /// robots driving clear, rapier for the others, contact bookkeeping.
    ///
    /// Each robot's actuators and traction depend only on its own body, so above
    /// [`PARALLEL_ROBOTS`] robots they run on rayon's threads; the impulses are applied in
    /// robot order afterwards, so the result does not depend on the thread count.
    pub fn step(&mut self) {
        if self.steps >= self.next_check {
            self.check_clearances();
        }
        let dt = self.dt;
        let bodies = &self.physics.bodies;
        let drive = |r: &mut RobotBody| {
            if !r.lifted {
                r.drive(bodies, dt);
            }
        };
        if self.robots.len() > PARALLEL_ROBOTS {
            self.robots.par_iter_mut().with_min_len(64).for_each(drive);
        } else {
            self.robots.iter_mut().for_each(drive);
        }
        for r in self.engaged.iter().map(|&i| &self.robots[i]).filter(|r| !r.lifted) {
            let rb = &mut self.physics.bodies[r.body];
            let centre = rb.translation();
            for t in &r.traction {
                let point = centre + Vector::new(t.offset[0] as Real, t.offset[1] as Real);
                rb.apply_impulse_at_point(Vector::new(t.impulse[0] as Real, t.impulse[1] as Real), point, true);
            }
        }
        self.physics.step();
        self.steps += 1;
        self.record_contacts();
    }

    /// Hands robots that came near something to rapier and takes those clear of
    /// everything out of it ([`free_drive`]), and sets the next check.
    fn check_clearances(&mut self) {
        let centres: Vec<Option<[f64; 2]>> = (0..self.robots.len())
            .map(|i| {
                let s = self.state(i);
                (!self.robots[i].lifted).then_some([s.x, s.y])
            })
            .collect();
        let radii: Vec<f64> = self.robots.iter().map(|r| r.radius).collect();
        let gaps = free_drive::clearances(&centres, &radii, &self.statics);
        let mut fastest = 0.0f64;
        let bodies = &mut self.physics.bodies;
        for (r, gap) in self.robots.iter_mut().zip(gaps) {
            if r.lifted {
                continue;
            }
            // Only a hand-over touches the body mutably: rapier revisits every body
            // borrowed so at its next step.
            match r.free {
                Some(f) if gap < free_drive::ENGAGE_MARGIN => {
                    let rb = &mut bodies[r.body];
                    rb.set_translation(Vector::new(f.position[0] as Real, f.position[1] as Real), false);
                    rb.set_rotation(Rotation::new(f.psi as Real), false);
                    rb.set_linvel(Vector::new(f.velocity[0] as Real, f.velocity[1] as Real), false);
                    rb.set_angvel(f.yaw_rate as Real, false);
                    rb.set_enabled(true);
                    r.free = None;
                }
                None if gap > free_drive::RELEASE_MARGIN => {
                    let rb = &mut bodies[r.body];
                    let (p, v) = (rb.translation(), rb.linvel());
                    r.free = Some(FreeMotion {
                        position: [p.x as f64, p.y as f64],
                        psi: rb.rotation().angle() as f64,
                        velocity: [v.x as f64, v.y as f64],
                        yaw_rate: rb.angvel() as f64,
                    });
                    rb.set_enabled(false);
                }
                _ => {}
            }
            let s = match &r.free {
                Some(f) => (f.velocity[0].hypot(f.velocity[1]), f.yaw_rate),
                None => {
                    let rb = &bodies[r.body];
                    let v = rb.linvel();
                    ((v.x as f64).hypot(v.y as f64), rb.angvel() as f64)
                }
            };
            fastest = fastest.max(s.0 + s.1.abs() * r.radius);
        }
        self.next_check = self.steps + free_drive::check_interval(fastest, self.dt);
        self.engaged.clear();
        self.engaged
            .extend((0..self.robots.len()).filter(|&i| self.robots[i].free.is_none()));
    }

    fn record_contacts(&mut self) {
        let time = self.time();
        let mut now: BTreeMap<(Party, Party), f64> = BTreeMap::new();
        for pair in self.physics.narrow_phase.contact_pairs() {
            if !pair.has_any_active_contact() {
                continue;
            }
            let (Some(&a), Some(&b)) = (self.parties.get(&pair.collider1), self.parties.get(&pair.collider2)) else {
                continue;
            };
            let key = if a <= b { (a, b) } else { (b, a) };
            // Rapier also keeps speculative contacts a little apart, and its solver gives
            // some of them an impulse while the shapes are still centimetres apart
            // (robots 21 mm apart in crossing-triangles.toml): only touching counts.
            let (impulse, gap): (Real, Real) = match &pair.contacts {
                PairContacts::Rigid(r) => r
                    .manifolds
                    .iter()
                    .flat_map(|m| m.points.iter())
                    .fold((0.0, Real::MAX), |(i, g), p| (i + p.data.impulse, g.min(p.dist))),
                PairContacts::Soft { .. } => (pair.total_impulse_magnitude(), 0.0),
            };
            if gap > TOUCHING_GAP {
                continue;
            }
            let force = impulse as f64 / self.dt;

            let f = now.entry(key).or_insert(0.0);
            *f = f.max(force);
        }
        let ended: Vec<(Party, Party)> = self.touching.keys().filter(|k| !now.contains_key(k)).copied().collect();
        for key in ended {
            let t = self.touching.remove(&key).expect("present");
            self.events.push(t.event(key, ContactPhase::Ended, time));
        }
        for (key, force) in now {
            match self.touching.get_mut(&key) {
                Some(t) => t.peak = t.peak.max(force),
                None => {
                    let speed = |p: Party| match p {
                        Party::Robot(i) => {
                            let v = self.physics.bodies[self.robots[i].body].linvel();
                            [v.x as f64, v.y as f64]
                        }
                        _ => [0.0, 0.0],
                    };
                    let (va, vb) = (speed(key.0), speed(key.1));
                    let impact = (va[0] - vb[0]).hypot(va[1] - vb[1]);
                    let touch = Touch { peak: force, impact };
                    self.touching.insert(key, touch);
                    self.events.push(touch.event(key, ContactPhase::Started, time));
                }
            }
        }
    }

    /// Contacts still open now, as `Ended` events stamped with the current time (for the
    /// end of a run, so every contact in the log has its peak force).
    pub fn open_contacts(&self) -> Vec<ContactEvent> {
        self.touching
            .iter()
            .map(|(k, t)| t.event(*k, ContactPhase::Ended, self.time()))
            .collect()
    }

    /// Contact events since the last call, in time order.
    pub fn take_events(&mut self) -> Vec<ContactEvent> {
        std::mem::take(&mut self.events)
    }

    /// Whether `robot` drives clear of everything, stepped outside rapier ([`free_drive`]).
    pub fn is_free(&self, robot: usize) -> bool {
        self.robots[robot].free.is_some()
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.robots.len()
    }

    /// True state of `robot`.
    pub fn state(&self, robot: usize) -> PlanarState {
        if let Some(f) = &self.robots[robot].free {
            return PlanarState {
                x: f.position[0],
                y: f.position[1],
                psi: f.psi,
                vx: f.velocity[0],
                vy: f.velocity[1],
                r: f.yaw_rate,
            };
        }
        let rb = &self.physics.bodies[self.robots[robot].body];
        let (p, v) = (rb.translation(), rb.linvel());
        PlanarState {
            x: p.x as f64,
            y: p.y as f64,
            psi: rb.rotation().angle() as f64,
            vx: v.x as f64,
            vy: v.y as f64,
            r: rb.angvel() as f64,
        }
    }

    /// Wheel states of `robot`.
    pub fn wheels(&self, robot: usize) -> [WheelState; 3] {
        let r = &self.robots[robot];
        std::array::from_fn(|i| WheelState {
            actuator: r.actuators[i].get().state(),
            slip: r.traction[i].slip,
            drive_force: r.traction[i].drive_force,
            normal_load: self.specs[robot].loads[i],
        })
    }
}
