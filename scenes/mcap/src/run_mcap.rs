//! `run.mcap`: a finished run's logs, scene and camera frames as Foxglove's messages, on
//! topics a viewer shows without set-up. Written from the CSV logs, so that `omnitwin run`
//! and `omnitwin export` of the same folder give the same file.

use crate::camera_topics::{calibration, camera_transform, detections_on_floor, detections_on_image, image};
use crate::custom_schema::{AGENT_RECORD, CustomSchema, Kind, WHEEL_STATE};
use crate::error::ExportError;
use crate::primitives::{stamp, vector, yaw};
use crate::recording::{McapReport, Recording, Topic};
use crate::run_logs::{AgentRow, OwnCells, RunLogs, ThesisCells, TrackerRow, WheelRow};
use crate::scene_layer::{Avoiding, avoidance_layer, belief_frame, links_layer, static_layer, truth_frame};
use foxglove::messages::{FrameTransform, FrameTransforms, Log, SceneUpdate, log};
use omni_logs::camera_image::CameraImage;
use omni_scene::Scene;
use std::collections::BTreeMap;
use std::path::Path;

/// The file's name in the run folder.
pub const MCAP_FILE: &str = "run.mcap";

/// The formation's links are drawn at most this often (ns): 10 Hz moves them smoothly in a
/// viewer, where the log period (100 Hz) made them half the file.
pub const LINKS_PERIOD_NS: u64 = 100_000_000;

/// Writes `dir/run.mcap` for the finished run in `dir` of `scene` (as run: the fidelity's
/// changes applied), with `images` the camera frames its lab PC received (none: no image
/// topic). The file appears whole or not at all.
pub fn write_run_mcap(dir: &Path, scene: &Scene, images: &[CameraImage]) -> Result<McapReport, ExportError> {
    let logs = RunLogs::read(dir, scene.step * scene.log_every as f64)?;
    check_scene(&logs, scene)?;
    let mut rec = Recording::default();
    world_and_scene(&mut rec, &logs, scene);
    agents(&mut rec, &logs, &scene.controller.kind);
    wheels(&mut rec, &logs.wheels);
    camera(&mut rec, &logs, scene, images);
    log_messages(&mut rec, &logs);
    let mut meta = BTreeMap::new();
    for key in ["scene", "file", "fidelity", "seed"] {
        let v = &logs.summary[key];
        meta.insert(
            key.to_string(),
            v.as_str().map_or_else(|| v.to_string(), str::to_string),
        );
    }
    meta.insert(
        "summary.json".into(),
        serde_json::to_string_pretty(&logs.summary).expect("JSON serialises"),
    );
    rec.metadata("omnitwin", meta);
    rec.write(&dir.join(MCAP_FILE))
}

fn check_scene(logs: &RunLogs, scene: &Scene) -> Result<(), ExportError> {
    let named = logs.summary["scene"].as_str().unwrap_or("");
    if named != scene.name || logs.robots != scene.robots.len() {
        return Err(ExportError::Summary {
            path: logs.dir.join("summary.json"),
            field: "scene",
            why: format!(
                "the run is of `{named}` with {} robots, the scene given is `{}` with {}: give the run's scene file (--scene)",
                logs.robots,
                scene.name,
                scene.robots.len()
            ),
        });
    }
    Ok(())
}

/// Consecutive runs of `rows` with the same `key`.
fn groups<T, K: PartialEq>(rows: &[T], key: impl Fn(&T) -> K) -> impl Iterator<Item = &[T]> {
    rows.chunk_by(move |a, b| key(a) == key(b))
}

fn transform(t: u64, child: String, p: [f64; 3]) -> FrameTransform {
    FrameTransform {
        timestamp: stamp(t),
        parent_frame_id: "world".into(),
        child_frame_id: child,
        translation: Some(vector([p[0], p[1], 0.0])),
        rotation: Some(yaw(p[2])),
    }
}

/// `/tf` (true poses at the log period, beliefs at each tick, the camera at 0) and the
/// scene's layers (the links at the first pose time of every [`LINKS_PERIOD_NS`]).
fn world_and_scene(rec: &mut Recording, logs: &RunLogs, scene: &Scene) {
    let tf = rec.foxglove::<FrameTransforms>("/tf");
    let fixed = rec.foxglove::<SceneUpdate>("/scene/static");
    rec.log(fixed, 0, &static_layer(scene));
    if logs.fidelity() == "full" {
        let camera = camera_transform(&scene.camera.calibration);
        rec.log(
            tf,
            0,
            &FrameTransforms {
                transforms: vec![camera],
            },
        );
    }
    let links = scene
        .formation
        .as_ref()
        .map(|_| rec.foxglove::<SceneUpdate>("/scene/links"));
    let mut next_links = 0;
    for rows in groups(&logs.poses, |p| p.t) {
        let t = rows[0].t;
        let transforms = rows
            .iter()
            .map(|p| transform(t, truth_frame(p.robot), p.pose))
            .collect();
        rec.log(tf, t, &FrameTransforms { transforms });
        if let Some(links) = links.filter(|_| t >= next_links) {
            next_links = t + LINKS_PERIOD_NS;
            let mut at = vec![[f64::NAN; 2]; logs.robots];
            for p in rows {
                at[p.robot] = [p.pose[0], p.pose[1]];
            }
            rec.log(links, t, &links_layer(scene, &at));
        }
    }
    let avoidance = rec.foxglove::<SceneUpdate>("/scene/avoidance");
    let mut shown: Option<Vec<Avoiding>> = None;
    for rows in groups(&logs.agents, |a| a.t) {
        let t = rows[0].t;
        let transforms = rows
            .iter()
            .map(|a| transform(t, belief_frame(a.robot), a.estimate))
            .collect();
        rec.log(tf, t, &FrameTransforms { transforms });
        let active = avoiding(scene, rows);
        if shown.as_ref() != Some(&active) {
            rec.log(avoidance, t, &avoidance_layer(scene, &active));
            shown = Some(active);
        }
    }
}

/// The avoidance tasks active in one tick's rows.
fn avoiding(scene: &Scene, rows: &[AgentRow]) -> Vec<Avoiding> {
    let estimate = |robot: u64| {
        rows.iter()
            .find(|r| r.robot as u64 + 1 == robot)
            .map(|r| [r.estimate[0], r.estimate[1]])
    };
    let obstacle = |k: usize| scene.obstacles.get(k).map(|o| [o.position.x, o.position.y]);
    let mut active = Vec::new();
    for (r, c) in rows.iter().filter_map(|r| Some((r, r.thesis()?))) {
        let from = [r.estimate[0], r.estimate[1]];
        if let Some(what) = (c.obstacle_active > 0)
            .then(|| obstacle(c.obstacle_active as usize - 1))
            .flatten()
        {
            active.push(Avoiding {
                from,
                what,
                robot: false,
            });
        } else if c.group_obstacle_active {
            // The group's task avoids the obstacle nearest the group; shown from each robot.
            let nearest = scene
                .obstacles
                .iter()
                .map(|o| [o.position.x, o.position.y])
                .min_by(|a, b| {
                    let d = |p: &[f64; 2]| (p[0] - from[0]).hypot(p[1] - from[1]);
                    d(a).total_cmp(&d(b))
                });
            active.extend(nearest.map(|what| Avoiding {
                from,
                what,
                robot: false,
            }));
        }
        if let Some(what) = (c.collision_with > 0).then(|| estimate(c.collision_with)).flatten() {
            active.push(Avoiding {
                from,
                what,
                robot: true,
            });
        }
    }
    active
}

/// `/robotN/agent`: every controller tick's record; the thesis controller's as
/// [`AGENT_RECORD`], another's with its own columns from the log's header.
fn agents(rec: &mut Recording, logs: &RunLogs, kind: &str) {
    if logs.agents.iter().all(|a| a.thesis().is_some()) {
        let topics: Vec<Topic> = (0..logs.robots)
            .map(|i| rec.custom(&format!("/robot{}/agent", i + 1), &AGENT_RECORD))
            .collect();
        for a in &logs.agents {
            let bytes = thesis_record(a, a.thesis().expect("checked above"));
            rec.raw(topics[a.robot], a.t, a.t, bytes);
        }
        return;
    }
    let fields = own_fields(logs);
    let name = format!("AgentRecord{}", camel_case(kind));
    let schema = CustomSchema {
        name: &name,
        fields: &fields,
    };
    let topics: Vec<Topic> = (0..logs.robots)
        .map(|i| rec.custom(&format!("/robot{}/agent", i + 1), &schema))
        .collect();
    for a in &logs.agents {
        let (camera, exposed) = a.camera.unwrap_or(([0.0; 3], None));
        let mut m = schema.message().count(a.robot as u64 + 1).flag(a.camera.is_some());
        for v in camera.into_iter().chain([exposed.unwrap_or(0.0)]).chain(a.estimate) {
            m = m.number(v);
        }
        if let OwnCells::Columns(cells) = &a.own {
            for (cell, (_, kind)) in cells.iter().zip(&fields[COMMON_HEAD.len()..]) {
                m = match kind {
                    Kind::Number => m.number(cell.parse().unwrap_or(f64::NAN)),
                    _ => m.text(cell),
                };
            }
        }
        for v in a.command {
            m = m.number(v);
        }
        let bytes = m.numbers(&a.wheel_speeds).numbers(&a.servo_commands).finish();
        rec.raw(topics[a.robot], a.t, a.t, bytes);
    }
}

/// The fields every controller's record starts with.
const COMMON_HEAD: [(&str, Kind); 9] = [
    ("robot", Kind::Count),
    ("camera_pose", Kind::Flag),
    ("camera_x", Kind::Number),
    ("camera_y", Kind::Number),
    ("camera_psi", Kind::Number),
    ("camera_exposed", Kind::Number),
    ("est_x", Kind::Number),
    ("est_y", Kind::Number),
    ("est_psi", Kind::Number),
];

/// The fields every controller's record ends with.
const COMMON_TAIL: [(&str, Kind); 5] = [
    ("vx", Kind::Number),
    ("vy", Kind::Number),
    ("r", Kind::Number),
    ("wheel_speeds", Kind::Numbers),
    ("servo_commands", Kind::Numbers),
];

/// A controller's record fields: its own columns numbers where every row's cell is a
/// finite number (a plot in a viewer), text otherwise.
fn own_fields(logs: &RunLogs) -> Vec<(&str, Kind)> {
    let numeric = |k: usize| {
        logs.agents.iter().all(|a| match &a.own {
            OwnCells::Columns(c) => c[k].parse::<f64>().is_ok_and(f64::is_finite),
            OwnCells::Thesis(_) => false,
        })
    };
    let own = logs.agent_columns.iter().enumerate().map(|(k, c)| {
        let kind = if numeric(k) { Kind::Number } else { Kind::Text };
        (c.as_str(), kind)
    });
    COMMON_HEAD.into_iter().chain(own).chain(COMMON_TAIL).collect()
}

/// `rendezvous` -> `Rendezvous`, `my_law` -> `MyLaw`: a protobuf message name's part.
fn camel_case(kind: &str) -> String {
    kind.split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map_or_else(String::new, |f| f.to_ascii_uppercase().to_string() + c.as_str())
        })
        .collect()
}

fn thesis_record(a: &AgentRow, c: &ThesisCells) -> Vec<u8> {
    let (camera, exposed) = a.camera.unwrap_or(([0.0; 3], None));
    let mut m = AGENT_RECORD
        .message()
        .count(a.robot as u64 + 1)
        .text(&c.mission_state)
        .count(c.formation)
        .flag(a.camera.is_some());
    for v in camera.into_iter().chain([exposed.unwrap_or(0.0)]).chain(a.estimate) {
        m = m.number(v);
    }
    m = m.count(c.neighbours);
    for v in c.mission_velocity.into_iter().chain(c.lowest_velocity) {
        m = m.number(v);
    }
    m = m
        .count(c.obstacle_active)
        .count(c.collision_with)
        .flag(c.group_obstacle_active);
    for v in a.command {
        m = m.number(v);
    }
    m.numbers(&a.wheel_speeds).numbers(&a.servo_commands).finish()
}

/// `/robotN/wheels`: each robot's three wheels at each log period (`dynamic`, `full`).
fn wheels(rec: &mut Recording, rows: &[WheelRow]) {
    let mut topics: BTreeMap<usize, Topic> = BTreeMap::new();
    for group in groups(rows, |w| (w.t, w.robot)) {
        let robot = group[0].robot;
        let topic = *topics
            .entry(robot)
            .or_insert_with(|| rec.custom(&format!("/robot{}/wheels", robot + 1), &WHEEL_STATE));
        let mut m = WHEEL_STATE.message().count(robot as u64 + 1);
        for k in 0..7 {
            let mut values = [0.0; 3];
            for w in group {
                values[w.wheel] = w.values[k];
            }
            m = m.numbers(&values);
        }
        rec.raw(topic, group[0].t, group[0].t, m.finish());
    }
}

/// The camera's calibration, its frames and the tracker's detections (`full` fidelity).
fn camera(rec: &mut Recording, logs: &RunLogs, scene: &Scene, images: &[CameraImage]) {
    if logs.fidelity() != "full" {
        return;
    }
    let lens = &scene.camera.calibration;
    let topic = rec.foxglove::<foxglove::messages::CameraCalibration>("/camera/calibration");
    rec.log(topic, 0, &calibration(lens, 0));
    if !images.is_empty() {
        let topic = rec.foxglove::<foxglove::messages::CompressedImage>("/camera/image");
        for f in images {
            let (exposed, delivered) = (crate::nanos(f.exposed_at), crate::nanos(f.delivered_at));
            rec.log_at(topic, delivered, exposed, &image(&f.jpeg, exposed));
        }
    }
    if logs.tracker.is_empty() {
        return;
    }
    let on_image = rec.foxglove::<foxglove::messages::ImageAnnotations>("/camera/detections");
    let on_floor = rec.foxglove::<foxglove::messages::PosesInFrame>("/tracker/poses");
    let height = scene.profile.physical.chassis.height;
    for frame in groups(&logs.tracker, |r: &TrackerRow| r.frame) {
        let (exposed, delivered) = (frame[0].exposed, frame[0].delivered);
        rec.log_at(on_image, delivered, exposed, &detections_on_image(lens, frame, height));
        rec.log_at(on_floor, delivered, exposed, &detections_on_floor(frame));
    }
}

fn entry(t: u64, level: log::Level, name: &str, message: String) -> Log {
    Log {
        timestamp: stamp(t),
        level: level as i32,
        message,
        name: name.into(),
        file: String::new(),
        line: 0,
    }
}

/// `/log`: mission state changes, contacts and faults as they happen, the summary at the end.
fn log_messages(rec: &mut Recording, logs: &RunLogs) {
    let topic = rec.foxglove::<Log>("/log");
    let mut entries: Vec<(u64, Log)> = Vec::new();
    let mut state: Vec<Option<&str>> = vec![None; logs.robots];
    for (a, c) in logs.agents.iter().filter_map(|a| Some((a, a.thesis()?))) {
        if state[a.robot] != Some(c.mission_state.as_str()) {
            state[a.robot] = Some(&c.mission_state);
            let text = format!("robot {}: mission state {}", a.robot + 1, c.mission_state);
            entries.push((a.t, entry(a.t, log::Level::Info, "mission", text)));
        }
    }
    for c in &logs.contacts {
        let (level, what) = match c.event.as_str() {
            "start" => (log::Level::Warning, "contact"),
            _ => (log::Level::Info, "contact ended"),
        };
        let text = format!(
            "{what}: {} and {}, peak {:.3} N, impact {:.3} m/s",
            c.between[0], c.between[1], c.peak_force_n, c.impact_speed
        );
        entries.push((c.t, entry(c.t, level, "contacts", text)));
    }
    for f in &logs.faults {
        let level = if f.event == "start" {
            log::Level::Warning
        } else {
            log::Level::Info
        };
        let text = format!("fault {} ({}) {}: {}", f.index, f.fault, f.event, f.detail);
        entries.push((f.t, entry(f.t, level, "faults", text)));
    }
    // Stable: at one time, mission before contacts before faults.
    entries.sort_by_key(|e| e.0);
    let end = logs
        .poses
        .last()
        .map_or(0, |p| p.t)
        .max(logs.agents.last().map_or(0, |a| a.t));
    let summary = serde_json::to_string(&logs.summary).expect("JSON serialises");
    entries.push((end, entry(end, log::Level::Info, "summary", summary)));
    for (t, e) in entries {
        rec.log(topic, t, &e);
    }
}
