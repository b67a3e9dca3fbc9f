//! What the overhead camera sees of a scene at one moment: robots' markers and discs.

use crate::Scene;
use omni_twin::PlanarState;
use omni_twin::frame_renderer::{DiscMarker, FrameScene, RobotMarkers};

/// Height of obstacle tops (m): the scene gives obstacles no height yet.
pub const OBSTACLE_HEIGHT: f64 = 0.1;

/// Radius of a target's disc on the floor (m).
pub const TARGET_RADIUS: f64 = 0.05;

/// The camera's view of `scene` with robots at `states` (robot order).
pub fn frame_scene(scene: &Scene, states: &[PlanarState]) -> FrameScene {
    let p = &scene.profile.physical;
    let codes = (scene.markers == crate::MarkerLayout::Pattern)
        .then(|| crate::marker_layout::robot_codes(&scene.robots.iter().map(|r| r.colour).collect::<Vec<_>>()));
    let robots = states
        .iter()
        .enumerate()
        .map(|(i, s)| RobotMarkers {
            robot: i,
            pose: [s.x, s.y, s.psi],
            height: p.chassis.height,
            colour: scene.robots[i].colour.camera_rgb(),
            centre_size: p.markers.centre_size,
            heading_offset: p.markers.heading_offset,
            heading_diameter: p.markers.heading_diameter,
            heading_colour: crate::Colour::Yellow.camera_rgb(),
            velocity: [s.vx, s.vy, s.r],
            dots: match &codes {
                Some(c) => crate::marker_layout::pattern_dots(c[i]),
                None => [None; omni_twin::frame_renderer::MAX_PATTERN_DOTS],
            },
        })
        .collect();
    let mut discs: Vec<DiscMarker> = scene
        .obstacles
        .iter()
        .map(|o| DiscMarker {
            centre: [o.position.x, o.position.y],
            radius: o.radius,
            height: OBSTACLE_HEIGHT,
            colour: o.colour.camera_rgb(),
        })
        .collect();
    if let Some(t) = &scene.target {
        discs.push(DiscMarker {
            centre: [t.position.x, t.position.y],
            radius: TARGET_RADIUS,
            height: 0.0,
            colour: t.colour.camera_rgb(),
        });
    }
    FrameScene { robots, discs }
}

/// Why the scene's camera cannot see all of it (`None` when it can): the arena, or for a
/// scene without one every robot start, obstacle and target, must project into the image
/// at marker height.
pub fn out_of_view(scene: &Scene) -> Option<String> {
    let c = &scene.camera.calibration;
    let h = scene.profile.physical.chassis.height;
    let [w, hgt] = c.image_size;
    let inside = |x: f64, y: f64| {
        c.project([x, y, h])
            .is_some_and(|p| p[0] >= 0.0 && p[1] >= 0.0 && p[0] < w as f64 && p[1] < hgt as f64)
    };
    let mut points: Vec<[f64; 2]> = match scene.arena {
        Some(a) => vec![[a[0], a[1]], [a[2], a[1]], [a[2], a[3]], [a[0], a[3]]],
        None => scene.robots.iter().map(|r| [r.pose.x, r.pose.y]).collect(),
    };
    if scene.arena.is_none() {
        points.extend(scene.obstacles.iter().map(|o| [o.position.x, o.position.y]));
        points.extend(scene.target.iter().map(|t| [t.position.x, t.position.y]));
    }
    points.iter().find(|p| !inside(p[0], p[1])).map(|p| {
        format!(
            "the camera does not see ({:.2}, {:.2}) m of the scene (one camera covers the lab arena only)",
            p[0], p[1]
        )
    })
}

/// Why `scene` cannot run at `fidelity`, if it cannot: at full fidelity the camera must see
/// the whole scene and tell every robot apart (the robots see only through it), and at
/// any fidelity no fault may act on a part it does not simulate. The one check that
/// `run`, `sweep` and `soak` make before they start; the message names the file.
pub fn cannot_run_at(scene: &Scene, fidelity: crate::Fidelity) -> Option<String> {
    if fidelity == crate::Fidelity::Full {
        if let Some(why) = out_of_view(scene) {
            return Some(format!(
                "{}: {why}; move it into view, or run it at --fidelity dynamic",
                scene.file.display()
            ));
        }
        let colours: Vec<crate::Colour> = scene.robots.iter().map(|r| r.colour).collect();
        if let Err((i, why)) = crate::marker_layout::robots_told_apart(&colours, scene.markers) {
            return Some(format!(
                "{}: field `robots[{}].colour`: {why}",
                scene.file.display(),
                i + 1
            ));
        }
    }
    scene.inert_fault(fidelity)
}
