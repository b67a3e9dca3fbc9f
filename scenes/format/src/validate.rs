//! From TOML text to a [`Scene`]: syntax, types, ranges, geometry and formation checks,
//! each failure located at file, line, column and field.

use super::error::{SceneError, line_column};
use super::field_check::{Ctx, number};
use super::placement;
use super::profile::RobotHardware;
use super::schema::*;
use super::span_index::SpanIndex;
use super::{Scene, SceneFormation, Target};
use omni_controllers::agent_config::AvoidanceMode;
use omni_controllers::agent_config::{FormationConfig, TargetParams};
use omni_controllers::controller_kind::ControllerChoice;
use omni_controllers::formation::{FormationGraph, FormationShape, GraphError, Link, ShapeError};
use omni_controllers::mission::{InitMovePlan, MissionPlan, SearchRescuePlan};
use omni_controllers::nsb::AvoidanceParams;
use omni_controllers::observer::ObserverGains;
use omni_controllers::{AgentConfig, Vec2};
use std::path::Path;

/// The finest physics rate allowed (Hz): 100 physics steps a millisecond of a lab robot.
pub const MAX_PHYSICS_RATE: f64 = 100_000.0;

/// The coarsest physics rate allowed (Hz); see `twin/tests/it/contacts.rs`.
pub const MIN_PHYSICS_RATE: f64 = 500.0;

pub(super) fn parse(text: &str, file: &Path) -> Result<Scene, SceneError> {
    let syntax = |e: toml::de::Error| {
        let (line, column) = line_column(text, e.span().map_or(0, |s| s.start));
        let mut message = e.message().trim_end().to_string();
        // toml says "duplicate key" and points at it: name it.
        if message.starts_with("duplicate key")
            && let Some(key) = e
                .span()
                .and_then(|s| text.get(s))
                .map(str::trim)
                .filter(|k| !k.is_empty())
            && !message.contains(key)
        {
            message = format!("duplicate key `{key}`: give each key once in its table");
        }
        SceneError::Invalid {
            file: file.to_path_buf(),
            line,
            column,
            field: None,
            message,
        }
    };
    let doc = toml::de::DeTable::parse(text).map_err(syntax)?;
    let ctx = Ctx {
        text,
        file,
        index: SpanIndex::build(doc.get_ref()),
    };
    if let Some((field, span)) = &ctx.index.non_finite {
        return Err(ctx.at(
            span.start,
            Some(field.clone()),
            "must be a finite number, not inf or nan",
        ));
    }
    if let Some((field, span, v)) = &ctx.index.too_large {
        return Err(ctx.at(
            span.start,
            Some(field.clone()),
            format!(
                "{} is beyond +-{:e}: no number in a lab scene is that large",
                number(*v),
                super::span_index::MAX_MAGNITUDE
            ),
        ));
    }
    let raw: SceneFile = toml::from_str(text).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        let field = ctx.index.field_at(offset).map(str::to_string);
        ctx.at(offset, field, e.message().to_string())
    })?;
    build(&ctx, raw)
}

/// The `[world]` section and `duration`: the run's length, the world and physics steps,
/// the log period and the arena.
struct WorldSection {
    duration: f64,
    step: f64,
    speed_limit: f64,
    log_every: u64,
    physics_every: u64,
    arena: Option<[f64; 4]>,
}

fn world(ctx: &Ctx, raw: &SceneFile) -> Result<WorldSection, SceneError> {
    let duration = ctx.positive("duration", raw.duration)?;
    let step = ctx.positive("world.step", raw.world.step)?;
    if step > 0.1 {
        return Err(ctx.err("world.step", "must be at most 0.1 s"));
    }
    if step < 1.0 / raw.world.physics_rate.max(MIN_PHYSICS_RATE) {
        return Err(ctx.err(
            "world.step",
            format!(
                "{} s is shorter than one physics step (1/{} Hz): the world step must be a whole number of physics steps",
                number(step),
                raw.world.physics_rate.max(MIN_PHYSICS_RATE)
            ),
        ));
    }
    let duration = super::duration_in_steps(duration, step).map_err(|m| ctx.err("duration", m))?;
    let speed_limit = ctx.speed("world.speed_limit", raw.world.speed_limit)?;
    ctx.positive("world.log_period", raw.world.log_period)?;
    let log_every = ctx.multiple_of_step("world.log_period", raw.world.log_period, step)?;
    let physics_rate = ctx.positive("world.physics_rate", raw.world.physics_rate)?;
    if physics_rate > MAX_PHYSICS_RATE {
        return Err(ctx.err(
            "world.physics_rate",
            format!("must be at most {MAX_PHYSICS_RATE} Hz, found {}", number(physics_rate)),
        ));
    }
    if physics_rate < MIN_PHYSICS_RATE {
        return Err(ctx.err(
            "world.physics_rate",
            format!("must be at least {MIN_PHYSICS_RATE} Hz: coarser steps let traction push chassis into contacts"),
        ));
    }
    let physics_every = ctx
        .multiple_of_step("world.physics_rate", step, 1.0 / physics_rate)
        .map_err(|_| {
            ctx.err(
                "world.physics_rate",
                format!("the world step {step} s must be a whole number of physics steps"),
            )
        })?;
    let arena = match raw.world.arena {
        Some(a) if !(a[2] > a[0] && a[3] > a[1]) => {
            return Err(ctx.err("world.arena", "must be [x_min, y_min, x_max, y_max] with max > min"));
        }
        other => other,
    };
    Ok(WorldSection {
        duration,
        step,
        speed_limit,
        log_every,
        physics_every,
        arena,
    })
}

/// The `[controller]` section: the tick rate, the observer's gains, the command limit and
/// the avoidance tasks.
struct ControllerSection {
    agent_every: u64,
    command_limit: f64,
    obstacle: Option<AvoidanceParams>,
    collision: Option<AvoidanceParams>,
}

fn controller(ctx: &Ctx, c: &ControllerSpec, step: f64, speed_limit: f64) -> Result<ControllerSection, SceneError> {
    let rate = ctx.positive("controller.rate", c.rate)?;
    let agent_every = ctx.multiple_of_step("controller.rate", 1.0 / rate, step).map_err(|_| {
        let slower = 1.0 / (step * ((1.0 / rate) / step).ceil().max(1.0));
        let faster = 1.0 / (step * ((1.0 / rate) / step).floor().max(1.0));
        let pick = if format!("{slower:.2}") == format!("{faster:.2}") {
            format!("{slower:.2} Hz")
        } else {
            format!("{slower:.2} Hz or {faster:.2} Hz")
        };
        ctx.err(
            "controller.rate",
            format!(
                "{} Hz has a period of {:.4} s, not a whole number of world steps ({step} s); pick a rate such as {pick}",
                number(rate),
                1.0 / rate,
            ),
        )
    })?;

    if c.heading_gain < 0.0 {
        return Err(ctx.err("controller.heading_gain", "must be 0 or more"));
    }
    for (f, k) in [
        ("controller.observer.k_pos", c.observer.k_pos),
        ("controller.observer.k_heading", c.observer.k_heading),
    ] {
        if !(k > 0.0 && k <= rate * (1.0 + 1e-9)) {
            return Err(ctx.err(
                f,
                format!("must be in (0, rate = {rate}] so that the corrector weight k/rate is in (0, 1]"),
            ));
        }
    }
    let command_limit = ctx.speed("controller.speed_limit", c.speed_limit.unwrap_or(speed_limit))?;
    let obstacle = c
        .obstacle
        .as_ref()
        .map(|a| ctx.avoidance("controller.obstacle", a))
        .transpose()?;
    let collision = c
        .collision
        .as_ref()
        .map(|a| ctx.avoidance("controller.collision", a))
        .transpose()?;
    Ok(ControllerSection {
        agent_every,
        command_limit,
        obstacle,
        collision,
    })
}

fn build(ctx: &Ctx, raw: SceneFile) -> Result<Scene, SceneError> {
    if let Err(why) = check_name(&raw.name) {
        return Err(ctx.err("name", why));
    }
    let WorldSection {
        duration,
        step,
        speed_limit,
        log_every,
        physics_every,
        arena,
    } = world(ctx, &raw)?;
    let scene_dir = ctx.file.parent().unwrap_or(Path::new("."));
    let shaft_override = raw
        .robot
        .max_shaft_speed
        .map(|w| ctx.positive("robot.max_shaft_speed", w))
        .transpose()?;
    let profile = RobotHardware::load(&raw.robot.profile, scene_dir, shaft_override)
        .map_err(|e| e.into_scene_error(&raw.robot.profile, |f, m| ctx.err(f, m)))?;
    let c = &raw.controller;
    let ControllerSection {
        agent_every,
        command_limit,
        obstacle,
        collision,
    } = controller(ctx, c, step, speed_limit)?;

    // Robots, obstacles and target, and where they start relative to each other.
    if raw.robots.is_empty() {
        return Err(ctx.err("robots", "a scene needs at least one [[robots]] entry"));
    }
    placement::positions_on_the_floor(ctx, &raw)?;
    let robots = placement::robots(ctx, &raw)?;
    let obstacles = placement::obstacles(ctx, &raw)?;
    placement::starts_clear(ctx, &robots, &obstacles, arena, profile.footprint_radius)?;
    let (target, goto) = target_and_goto(ctx, &raw)?;

    let formation = raw
        .formation
        .as_ref()
        .map(|f| formation(ctx, f, robots.len(), collision, c.avoidance))
        .transpose()?;
    let dynamic_collision_distance = dynamic_collision_distance(ctx, &raw, collision, formation.as_ref())?;
    let mission = mission(
        ctx,
        raw.mission.as_ref(),
        formation.as_ref(),
        target.as_ref(),
        robots.len(),
    )?;

    let faults = super::fault::validate(&raw.faults, robots.len(), |f, m| ctx.err(f, m))?;
    let agents = AgentParts {
        period: agent_every as f64 * step,
        command_limit,
        obstacle,
        collision,
        goto,
    }
    .configs(ctx, &raw, &profile, formation.as_ref(), mission, robots.len())?;
    let controller = controller_choice(ctx, c)?;
    Ok(Scene {
        controller,
        file: ctx.file.to_path_buf(),
        overrides: Vec::new(),
        markers: raw.robot.markers,
        name: raw.name,
        description: raw.description,
        duration,
        seed: raw.seed,
        step,
        log_every,
        agent_every,
        speed_limit,
        profile,
        physics_substeps: physics_every,
        arena,
        robots,
        obstacles,
        target,
        agents,
        formation: formation.map(|f| f.0),
        mission,
        dynamic_collision_distance,
        fidelity: raw.fidelity,
        camera: camera(ctx, &raw.camera, scene_dir)?,
        network: network(ctx, &raw.network)?,
        faults,
    })
}

/// `[controller] kind` and its `params`: a law this program knows, its parameters checked
/// by the law itself (the field named within `controller.params`).
fn controller_choice(ctx: &Ctx, c: &ControllerSpec) -> Result<ControllerChoice, SceneError> {
    let params = match &c.params {
        None => serde_json::Value::Null,
        Some(t) => serde_json::to_value(t).map_err(|e| ctx.err("controller.params", e.to_string()))?,
    };
    let choice = ControllerChoice {
        kind: c.kind.clone(),
        params,
    };
    let law = choice.law().map_err(|why| ctx.err("controller.kind", why))?;
    law.check(&choice.params).map_err(|e| {
        let field = if e.field.is_empty() {
            "controller.params".to_string()
        } else {
            format!("controller.params.{}", e.field)
        };
        ctx.err(&field, e.message)
    })?;
    Ok(choice)
}

/// The `[target]` and the controller's go-to task towards it (which needs one).
fn target_and_goto(ctx: &Ctx, raw: &SceneFile) -> Result<(Option<Target>, Option<TargetParams>), SceneError> {
    let c = &raw.controller;
    let target = match &raw.target {
        Some(t) => Some(Target {
            position: Vec2::from(t.position),
            tolerance: ctx.positive("target.tolerance", t.tolerance)?,
            colour: t.colour.or_else(|| {
                let robots: Vec<_> = raw.robots.iter().map(|r| r.colour).collect();
                crate::free_colour(&robots, raw.robot.markers)
            }),
        }),
        None => None,
    };
    let goto = match &c.goto {
        Some(g) => {
            let Some(t) = &target else {
                return Err(ctx.err("controller.goto", "a go-to task needs a [target] section"));
            };
            Some(TargetParams {
                position: [t.position.x, t.position.y],
                gain: ctx.positive("controller.goto.gain", g.gain)?,
                speed_limit: ctx.speed("controller.goto.speed_limit", g.speed_limit)?,
            })
        }
        None => None,
    };

    Ok((target, goto))
}

/// `[dynamic] collision_distance`: positive, for a controller with a collision task, and
/// leaving every formation shape reachable.
fn dynamic_collision_distance(
    ctx: &Ctx,
    raw: &SceneFile,
    collision: Option<AvoidanceParams>,
    formation: Option<&(SceneFormation, FormationMode)>,
) -> Result<Option<f64>, SceneError> {
    let Some(d) = raw.dynamic.as_ref().and_then(|d| d.collision_distance) else {
        return Ok(None);
    };
    let field = "dynamic.collision_distance";
    let d = ctx.positive(field, d)?;
    if collision.is_none() {
        return Err(ctx.err(field, "the controller has no collision task to change"));
    }
    // The formations must stay reachable with the larger distance too.
    for (name, shape) in formation.iter().flat_map(|(f, _)| &f.shapes) {
        let close = placement::pairs_closer_than(shape.positions(), d);
        let closest = close.iter().map(|c| c.2).fold(f64::INFINITY, f64::min);
        if closest < d {
            return Err(ctx.err(
                field,
                format!("shape `{name}` puts robots {closest:.3} m apart, closer than {d}"),
            ));
        }
    }
    Ok(Some(d))
}

/// What every robot's controller configuration shares, validated.
struct AgentParts {
    /// Controller period (s).
    period: f64,
    command_limit: f64,
    obstacle: Option<AvoidanceParams>,
    collision: Option<AvoidanceParams>,
    goto: Option<TargetParams>,
}

impl AgentParts {
    /// One [`AgentConfig`] per robot (robot 1 leads), each checked by the controllers.
    fn configs(
        self,
        ctx: &Ctx,
        raw: &SceneFile,
        profile: &RobotHardware,
        formation: Option<&(SceneFormation, FormationMode)>,
        mission: MissionPlan,
        robots: usize,
    ) -> Result<Vec<AgentConfig>, SceneError> {
        let c = &raw.controller;
        let shared_formation = formation.map(|(sf, spec)| {
            std::sync::Arc::new(FormationConfig {
                graph: sf.graph.clone(),
                shapes: sf.shapes.iter().map(|s| s.1.clone()).collect(),
                mission_velocity_in_chain: spec.mission_velocity == MissionVelocitySpec::InChain,
                leader_feedback: spec.leader_feedback,
            })
        });
        let agents: Vec<AgentConfig> = (0..robots)
            .map(|i| AgentConfig {
                robot: i,
                period: self.period,
                geometry: profile.geometry,
                servo: profile.servo.clone(),
                max_shaft_speed: profile.max_shaft_speed,
                speed_limit: self.command_limit,
                heading_gain: c.heading_gain,
                observer: ObserverGains {
                    k_pos: c.observer.k_pos,
                    k_heading: c.observer.k_heading,
                },
                obstacle: self.obstacle,
                collision: self.collision,
                avoidance: c.avoidance,
                target: self.goto,
                formation: shared_formation.clone(),
                mission,
                leader: 0,
            })
            .collect();
        for a in &agents {
            a.validate().map_err(|e| ctx.err("controller", e.to_string()))?;
        }
        Ok(agents)
    }
}

/// The characters a scene name may hold: it names the default output folder
/// `runs/<name>`, so it must be one safe path component on every system.
pub const NAME_CHARACTERS: &str = "letters a-z and A-Z, digits, `-`, `_` and `.` (not first)";

/// The longest scene name (characters).
pub const MAX_NAME_LENGTH: usize = 100;

/// Whether `name` can be a folder of its own under `runs/`: ASCII letters, digits, `-`,
/// `_` and `.`, not starting with `.` (no `..`, no hidden folder), at most
/// [`MAX_NAME_LENGTH`] characters.
pub fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("must not be empty".into());
    }
    let bad = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')));
    if let Some(c) = bad {
        return Err(format!(
            "{c:?} cannot be in a name: it names the output folder runs/<name>; use {NAME_CHARACTERS}"
        ));
    }
    if name.starts_with('.') {
        return Err(format!(
            "must not start with `.` (`{name}` would be a hidden or parent folder); use {NAME_CHARACTERS}"
        ));
    }
    if name.len() > MAX_NAME_LENGTH {
        return Err(format!("is {} characters long; at most {MAX_NAME_LENGTH}", name.len()));
    }
    Ok(())
}

fn camera(ctx: &Ctx, c: &CameraSpec, dir: &Path) -> Result<super::SceneCamera, SceneError> {
    if !(c.rate > 0.0 && c.rate <= 120.0) {
        return Err(ctx.err(
            "camera.rate",
            format!("must be in (0, 120] frames per second, found {}", c.rate),
        ));
    }
    if !(c.phase >= 0.0 && c.phase < 1.0 / c.rate) {
        return Err(ctx.err(
            "camera.phase",
            format!("must be in [0, 1/rate) = [0, {:.4}) s, found {}", 1.0 / c.rate, c.phase),
        ));
    }
    use omni_camera::CameraCalibration;
    // A shipped camera by its name, else a file relative to the scene's folder.
    let calibration = match &c.calibration {
        None => CameraCalibration::default_lab(),
        Some(p) => match CameraCalibration::built_in(p) {
            Some(c) => c,
            None => CameraCalibration::load(&dir.join(p)).map_err(|e| {
                ctx.err(
                    "camera.calibration",
                    format!(
                        "{e} (a file relative to the scene's folder, or a camera that ships: {})",
                        omni_camera::BUILT_IN_CAMERAS.join(", ")
                    ),
                )
            })?,
        },
    };
    let local = dir.join(&c.degrade);
    let named = if omni_twin_model::degradation_preset::preset(&c.degrade).is_some() || !local.exists() {
        c.degrade.clone()
    } else {
        local.display().to_string()
    };
    let degradations = omni_twin_model::degradation::Degradations::named_or_file(&named)
        .map_err(|e| ctx.err("camera.degrade", e.to_string()))?;
    Ok(super::SceneCamera {
        rate: c.rate,
        phase: c.phase,
        calibration,
        degradations,
        fast_tracker: c.tracker == TrackerSpec::Fast,
    })
}

fn network(ctx: &Ctx, n: &NetworkSpec) -> Result<super::SceneNetwork, SceneError> {
    let check = |field: &str, v: f64, ok: bool, range: &str| {
        if ok && v.is_finite() {
            Ok(())
        } else {
            Err(ctx.err(field, format!("must be in {range}, found {v}")))
        }
    };
    check("network.delay", n.delay, (0.0..=2.0).contains(&n.delay), "[0, 2] s")?;
    check("network.jitter", n.jitter, (0.0..=1.0).contains(&n.jitter), "[0, 1] s")?;
    check("network.loss", n.loss, (0.0..1.0).contains(&n.loss), "[0, 1)")?;
    Ok(super::SceneNetwork {
        delay: n.delay,
        jitter: n.jitter,
        loss: n.loss,
    })
}

struct FormationMode {
    mission_velocity: MissionVelocitySpec,
    leader_feedback: bool,
}

/// Every pair `(a, b, distance)`, `a < b`, of points closer than `distance`; sorted by x
/// first, so that large groups are checked in O(n log n) when few pairs are close.
fn formation(
    ctx: &Ctx,
    f: &FormationSpec,
    robots: usize,
    collision: Option<AvoidanceParams>,
    avoidance: AvoidanceMode,
) -> Result<(SceneFormation, FormationMode), SceneError> {
    let pairs: Vec<[usize; 2]> = match (&f.links, f.topology) {
        (Some(l), None) => l.clone(),
        (None, Some(Topology::Ring)) => (0..robots).map(|i| [i + 1, (i + 1) % robots + 1]).collect(),
        (None, Some(Topology::Complete)) => (1..=robots)
            .flat_map(|i| (i + 1..=robots).map(move |j| [i, j]))
            .collect(),
        _ => return Err(ctx.err("formation", "give exactly one of `links` or `topology`")),
    };
    if pairs.is_empty() && robots > 1 {
        return Err(ctx.err("formation.links", "a formation of several robots needs links"));
    }
    let gains = match &f.gains {
        Some(g) if g.len() != pairs.len() => {
            return Err(ctx.err(
                "formation.gains",
                format!("has {} entries for {} links", g.len(), pairs.len()),
            ));
        }
        Some(g) => g.clone(),
        None => vec![1.0; pairs.len()],
    };
    let mut links = Vec::with_capacity(pairs.len());
    for (k, p) in pairs.iter().enumerate() {
        if p[0] == 0 || p[1] == 0 {
            return Err(ctx.err(&format!("formation.links[{}]", k + 1), "robots are numbered from 1"));
        }
        links.push(Link {
            tail: p[0] - 1,
            head: p[1] - 1,
            gain: gains[k],
        });
    }
    let graph = FormationGraph::new(robots, links).map_err(|e| {
        let field = match &e {
            GraphError::UnknownRobot { link, .. } | GraphError::SelfLoop { link } => {
                format!("formation.links[{}]", link + 1)
            }
            GraphError::Duplicate { second, .. } => format!("formation.links[{}]", second + 1),
            GraphError::BadGain { link } => format!("formation.gains[{}]", link + 1),
            GraphError::Disconnected { .. } => "formation.links".to_string(),
        };
        ctx.err(&field, e.to_string())
    })?;
    if f.shapes.is_empty() {
        return Err(ctx.err("formation", "needs at least one [[formation.shapes]]"));
    }
    let mut shapes: Vec<(String, FormationShape)> = Vec::new();
    for (i, s) in f.shapes.iter().enumerate() {
        let base = format!("formation.shapes[{}]", i + 1);
        if shapes.iter().any(|(n, _)| *n == s.name) {
            return Err(ctx.err(
                &format!("{base}.name"),
                format!("shape name `{}` is used twice", s.name),
            ));
        }
        let to_vec = |v: &Vec<[f64; 2]>| v.iter().map(|p| Vec2::from(*p)).collect::<Vec<_>>();
        let shape = match (&s.positions, &s.offsets) {
            (Some(p), None) => {
                FormationShape::from_positions(&graph, &to_vec(p)).map_err(|e| (format!("{base}.positions"), e))
            }
            (None, Some(o)) => FormationShape::from_link_offsets(&graph, &to_vec(o)).map_err(|e| match e {
                ShapeError::Infeasible { link, .. } => (format!("{base}.offsets[{}]", link + 1), e),
                other => (format!("{base}.offsets"), other),
            }),
            _ => return Err(ctx.err(&base, "give exactly one of `positions` or `offsets`")),
        }
        .map_err(|(field, e)| ctx.err(&field, e.to_string()))?;
        // Thesis 5.2.1 assumes the formation respects d_c (the default avoidance keeps its
        // margin beyond it); otherwise it can never be reached.
        if let Some(cp) = collision {
            let (floor, beyond) = match avoidance {
                AvoidanceMode::Thesis => (cp.distance, String::new()),
                AvoidanceMode::Repel => (
                    omni_controllers::nsb::kept(cp.distance),
                    format!(
                        " and the {} % the avoidance keeps beyond it",
                        omni_controllers::nsb::keep_out::MARGIN * 100.0
                    ),
                ),
            };
            let close = placement::pairs_closer_than(shape.positions(), floor);
            if let Some(&(a, b, d)) = close.iter().min_by_key(|c| (c.0, c.1)) {
                return Err(ctx.err(
                    &format!("{base}.{}", if s.positions.is_some() { "positions" } else { "offsets" }),
                    format!(
                        "puts robots {} and {} {d:.3} m apart, closer than controller.collision.distance {}{beyond}: it can never be reached",
                        a + 1,
                        b + 1,
                        cp.distance
                    ),
                ));
            }
        }
        shapes.push((s.name.clone(), shape));
    }
    let mode = FormationMode {
        mission_velocity: f.mission_velocity,
        leader_feedback: f.leader_feedback,
    };
    Ok((SceneFormation { graph, shapes }, mode))
}

fn mission(
    ctx: &Ctx,
    m: Option<&MissionSpec>,
    formation: Option<&(SceneFormation, FormationMode)>,
    target: Option<&Target>,
    _robots: usize,
) -> Result<MissionPlan, SceneError> {
    let Some(m) = m else { return Ok(MissionPlan::Hold) };
    let kind_name = match m.kind {
        MissionKind::Hold => return Ok(MissionPlan::Hold),
        MissionKind::InitMove => "init-move",
        MissionKind::SearchAndRescue => "search-and-rescue",
    };
    let Some((f, _)) = formation else {
        return Err(ctx.err("mission.kind", format!("a `{kind_name}` mission needs a [formation]")));
    };
    let Some(target) = target else {
        return Err(ctx.err("mission.kind", format!("a `{kind_name}` mission needs a [target]")));
    };
    let gain = ctx.positive("mission.gain", ctx.need("gain", m.gain, kind_name)?)?;
    let speed_limit = ctx.speed(
        "mission.speed_limit",
        ctx.need("speed_limit", m.speed_limit, kind_name)?,
    )?;
    let formation_tolerance = ctx.positive(
        "mission.formation_tolerance",
        ctx.need("formation_tolerance", m.formation_tolerance, kind_name)?,
    )?;
    let t = [target.position.x, target.position.y];
    Ok(match m.kind {
        MissionKind::InitMove => MissionPlan::InitMove(InitMovePlan {
            target: t,
            gain,
            speed_limit,
            formation_tolerance,
        }),
        _ => {
            let names = m.formations.as_ref().ok_or_else(|| {
                ctx.err(
                    "mission",
                    "missing field `formations` (travel, search, enclose shape names)",
                )
            })?;
            let mut formations = [0; 3];
            for (i, n) in names.iter().enumerate() {
                formations[i] = f.shapes.iter().position(|s| s.0 == *n).ok_or_else(|| {
                    let known: Vec<&str> = f.shapes.iter().map(|s| s.0.as_str()).collect();
                    ctx.err(
                        &format!("mission.formations[{}]", i + 1),
                        format!("no shape named `{n}`; shapes are {known:?}"),
                    )
                })?;
            }
            MissionPlan::SearchRescue(SearchRescuePlan {
                search_area: ctx.need("search_area", m.search_area, kind_name)?,
                search_end: ctx.need("search_end", m.search_end, kind_name)?,
                target: t,
                gain,
                speed_limit,
                formation_tolerance,
                arrive_tolerance: ctx.positive(
                    "mission.arrive_tolerance",
                    ctx.need("arrive_tolerance", m.arrive_tolerance, kind_name)?,
                )?,
                detection_radius: ctx.positive(
                    "mission.detection_radius",
                    ctx.need("detection_radius", m.detection_radius, kind_name)?,
                )?,
                group_obstacle: m
                    .group_obstacle
                    .as_ref()
                    .map(|a| ctx.avoidance("mission.group_obstacle", a))
                    .transpose()?,
                formations,
            })
        }
    })
}
