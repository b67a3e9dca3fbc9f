//! The 3-D panel's layers: the arena, obstacles with their `d_o` circles, the target and
//! each robot's footprint (true and believed) once; the formation links and the active
//! avoidance tasks as they change.

use crate::primitives::{circle, colour, point, pose, rgba, vector};
use foxglove::messages::{
    ArrowPrimitive, CylinderPrimitive, LinePrimitive, SceneEntity, SceneUpdate, TextPrimitive, line_primitive,
};
use omni_scene::Scene;
use omni_scene::camera_view::OBSTACLE_HEIGHT;

/// The frame of robot `i` (from 0) where it truly is.
pub fn truth_frame(i: usize) -> String {
    format!("robot{}", i + 1)
}

/// The frame of robot `i` (from 0) where its observer believes it is.
pub fn belief_frame(i: usize) -> String {
    format!("robot{}_belief", i + 1)
}

fn entity(id: String, frame_id: &str) -> SceneEntity {
    SceneEntity {
        id,
        frame_id: frame_id.into(),
        ..Default::default()
    }
}

fn line(
    kind: line_primitive::Type,
    points: Vec<foxglove::messages::Point3>,
    thickness: f64,
    c: Option<foxglove::messages::Color>,
) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: pose([0.0; 3], 0.0),
        thickness,
        scale_invariant: false,
        points,
        color: c,
        ..Default::default()
    }
}

fn disc(at: [f64; 2], radius: f64, height: f64, c: Option<foxglove::messages::Color>) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: pose([at[0], at[1], height / 2.0], 0.0),
        size: Some(vector([2.0 * radius, 2.0 * radius, height])),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: c,
    }
}

/// What does not move, and the robots' footprints, which follow their frames.
pub fn static_layer(scene: &Scene) -> SceneUpdate {
    let mut entities = Vec::new();
    if let Some([x0, y0, x1, y1]) = scene.arena {
        let mut e = entity("arena".into(), "world");
        let corners = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]].map(|[x, y]| point([x, y, 0.0]));
        e.lines.push(line(
            line_primitive::Type::LineLoop,
            corners.to_vec(),
            0.02,
            rgba(0.3, 0.3, 0.3, 1.0),
        ));
        entities.push(e);
    }
    let d_o = scene.obstacle_distance();
    for (k, o) in scene.obstacles.iter().enumerate() {
        let mut e = entity(format!("obstacle{}", k + 1), "world");
        let c = [o.position.x, o.position.y];
        e.cylinders
            .push(disc(c, o.radius, OBSTACLE_HEIGHT, colour(o.colour, 0.9)));
        if let Some(d) = d_o {
            // d_o is measured from the obstacle's centre (thesis (3.10)).
            e.lines.push(line(
                line_primitive::Type::LineLoop,
                circle(c, d, 0.001),
                0.01,
                rgba(0.85, 0.2, 0.2, 0.8),
            ));
        }
        entities.push(e);
    }
    if let Some(t) = &scene.target {
        let mut e = entity("target".into(), "world");
        let c = [t.position.x, t.position.y];
        // The target's marker colour, or the figure's dark grey for its grey disc.
        let tc = |a| t.colour.map_or(rgba(0.31, 0.31, 0.31, a), |c| colour(c, a));
        e.cylinders.push(disc(c, 0.03, 0.005, tc(1.0)));
        e.lines.push(line(
            line_primitive::Type::LineLoop,
            circle(c, t.tolerance, 0.001),
            0.01,
            tc(0.8),
        ));
        entities.push(e);
    }
    let radius = scene.profile.footprint_radius;
    let height = scene.profile.physical.chassis.height;
    for (i, r) in scene.robots.iter().enumerate() {
        let heading = |length: f64, z: f64, a: f64| ArrowPrimitive {
            pose: pose([0.0, 0.0, z], 0.0),
            shaft_length: length * 0.7,
            shaft_diameter: 0.01,
            head_length: length * 0.3,
            head_diameter: 0.025,
            color: rgba(0.1, 0.1, 0.1, a),
        };
        let mut truth = entity(format!("robot{}", i + 1), &truth_frame(i));
        truth.frame_locked = true;
        truth
            .cylinders
            .push(disc([0.0, 0.0], radius, height, colour(r.colour, 0.85)));
        truth.arrows.push(heading(radius, height + 0.005, 1.0));
        truth.texts.push(TextPrimitive {
            pose: pose([0.0, 0.0, height + 0.05], 0.0),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: rgba(0.0, 0.0, 0.0, 1.0),
            text: format!("{}", i + 1),
        });
        entities.push(truth);
        let mut belief = entity(format!("robot{}_belief", i + 1), &belief_frame(i));
        belief.frame_locked = true;
        belief.lines.push(line(
            line_primitive::Type::LineLoop,
            circle([0.0, 0.0], radius, 0.002),
            0.008,
            colour(r.colour, 1.0),
        ));
        belief.arrows.push(heading(radius, 0.004, 0.5));
        entities.push(belief);
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// The formation's links between the robots' true positions `at` (m).
pub fn links_layer(scene: &Scene, at: &[[f64; 2]]) -> SceneUpdate {
    let mut e = entity("formation_links".into(), "world");
    if let Some(f) = &scene.formation {
        let points = f
            .graph
            .links()
            .iter()
            .filter(|l| l.tail < at.len() && l.head < at.len())
            .flat_map(|l| [at[l.tail], at[l.head]])
            .map(|p| point([p[0], p[1], 0.01]))
            .collect();
        e.lines.push(line(
            line_primitive::Type::LineList,
            points,
            0.006,
            rgba(0.4, 0.4, 0.4, 0.8),
        ));
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// One robot's active avoidance at a tick: where it believes it is and what it avoids.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Avoiding {
    /// The robot's estimate (m).
    pub from: [f64; 2],
    /// The obstacle's centre or the other robot's estimate (m).
    pub what: [f64; 2],
    /// `true` for a robot (`d_c`), `false` for an obstacle (`d_o`).
    pub robot: bool,
}

/// The active avoidance tasks: a line from each avoiding robot to what it avoids (red for
/// an obstacle, orange for a robot) and a ring around it; empty when none is active.
pub fn avoidance_layer(scene: &Scene, active: &[Avoiding]) -> SceneUpdate {
    let mut e = entity("avoidance".into(), "world");
    let ring = scene.profile.footprint_radius * 1.3;
    for a in active {
        let c = if a.robot {
            rgba(1.0, 0.55, 0.0, 1.0)
        } else {
            rgba(0.9, 0.1, 0.1, 1.0)
        };
        let ends = vec![point([a.from[0], a.from[1], 0.02]), point([a.what[0], a.what[1], 0.02])];
        e.lines.push(line(line_primitive::Type::LineStrip, ends, 0.012, c));
        e.lines.push(line(
            line_primitive::Type::LineLoop,
            circle(a.from, ring, 0.02),
            0.012,
            c,
        ));
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}
