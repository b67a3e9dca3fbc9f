//! What the overhead camera sees of a scene at one moment: robots' markers and discs.

use crate::Scene;
use omni_twin_model::PlanarState;
use omni_twin_model::frame_scene::{DiscMarker, FrameScene, RobotMarkers};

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
                None => [None; omni_twin_model::frame_scene::MAX_PATTERN_DOTS],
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
            colour: t.colour.map_or(crate::TARGET_GREY, crate::Colour::camera_rgb),
        });
    }
    FrameScene { robots, discs }
}

/// The floor a camera sees at height `h` (m), as the stretches of x and y through the
/// point below it that project into the image (m), found by bisection to a millimetre;
/// `None` for a camera that does not see the point below it.
pub fn footprint(c: &omni_camera::CameraCalibration, h: f64) -> Option<[[f64; 2]; 2]> {
    let [w, hgt] = c.image_size;
    let inside = |x: f64, y: f64| {
        c.project([x, y, h])
            .is_some_and(|p| p[0] >= 0.0 && p[1] >= 0.0 && p[0] < w as f64 && p[1] < hgt as f64)
    };
    let [cx, cy, _] = c.centre();
    if !inside(cx, cy) {
        return None;
    }
    // The farthest point still seen from the nadir along (dx, dy), within 100 m.
    let reach = |dx: f64, dy: f64| {
        let (mut lo, mut hi) = (0.0, 100.0);
        while hi - lo > 1e-3 {
            let mid = 0.5 * (lo + hi);
            if inside(cx + dx * mid, cy + dy * mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    Some([
        [cx - reach(-1.0, 0.0), cx + reach(1.0, 0.0)],
        [cy - reach(0.0, -1.0), cy + reach(0.0, 1.0)],
    ])
}

/// What of a scene the camera does not see: the field that puts it there and the point.
#[derive(Clone, Debug, PartialEq)]
pub struct OutOfView {
    /// The scene field (`world.arena`, `robots[2].start`, ...).
    pub field: String,
    /// The point the camera does not see (m).
    pub point: [f64; 2],
}

/// The first part of `scene` its camera cannot see (`None` when it sees all): the arena's
/// corners, or for a scene without one every robot start, obstacle and target, projected
/// into the image at marker height.
pub fn out_of_view(scene: &Scene) -> Option<OutOfView> {
    let c = &scene.camera.calibration;
    let h = scene.profile.physical.chassis.height;
    let [w, hgt] = c.image_size;
    let inside = |p: &[f64; 2]| {
        c.project([p[0], p[1], h])
            .is_some_and(|p| p[0] >= 0.0 && p[1] >= 0.0 && p[0] < w as f64 && p[1] < hgt as f64)
    };
    let mut points: Vec<(String, [f64; 2])> = Vec::new();
    match scene.arena {
        Some(a) => {
            points.extend([[a[0], a[1]], [a[2], a[1]], [a[2], a[3]], [a[0], a[3]]].map(|p| ("world.arena".into(), p)))
        }
        None => {
            let robots = scene.robots.iter().enumerate();
            points.extend(robots.map(|(i, r)| (format!("robots[{}].start", i + 1), [r.pose.x, r.pose.y])));
            let obstacles = scene.obstacles.iter().enumerate();
            points.extend(
                obstacles.map(|(i, o)| (format!("obstacles[{}].position", i + 1), [o.position.x, o.position.y])),
            );
            points.extend(
                scene
                    .target
                    .iter()
                    .map(|t| ("target.position".into(), [t.position.x, t.position.y])),
            );
        }
    }
    points
        .into_iter()
        .find(|(_, p)| !inside(p))
        .map(|(field, point)| OutOfView { field, point })
}

/// The message for `what` out of `scene`'s camera's view: the field, what the camera
/// sees, and the fixes.
pub fn out_of_view_message(scene: &Scene, what: &OutOfView) -> String {
    let h = scene.profile.physical.chassis.height;
    let sees = footprint(&scene.camera.calibration, h).map_or_else(
        || "the camera does not see the floor below it".to_string(),
        |[x, y]| {
            format!(
                "the camera sees the floor from x = {:.2} to {:.2} m and y = {:.2} to {:.2} m at marker height",
                x[0], x[1], y[0], y[1]
            )
        },
    );
    format!(
        "{}: field `{}`: ({:.2}, {:.2}) m is out of the camera's view ({sees}); move it into view, \
         give `[camera] calibration` a camera that covers the scene (`calibration = \"wide-1080p\"` ships and sees \
         about 6 x 3.4 m), or run it at --fidelity dynamic",
        scene.file.display(),
        what.field,
        what.point[0],
        what.point[1]
    )
}

/// Why `scene` cannot run at `fidelity`, if it cannot: at full fidelity the camera must see
/// the whole scene and tell every robot apart (the robots see only through it), and at
/// any fidelity no fault may act on a part it does not simulate. The one check that
/// `run`, `sweep` and `soak` make before they start; the message names the file.
pub fn cannot_run_at(scene: &Scene, fidelity: crate::Fidelity) -> Option<String> {
    if fidelity == crate::Fidelity::Full {
        if let Some(what) = out_of_view(scene) {
            return Some(out_of_view_message(scene, &what));
        }
        let colours: Vec<crate::Colour> = scene.robots.iter().map(|r| r.colour).collect();
        if let Err((i, why)) = crate::marker_layout::robots_told_apart(&colours, scene.markers) {
            return Some(format!(
                "{}: field `robots[{}].colour`: {why}",
                scene.file.display(),
                i + 1
            ));
        }
        if let Some(c) = scene.target.as_ref().and_then(|t| t.colour)
            && crate::marker_colour(c, &colours, scene.markers)
        {
            let fix = crate::free_colour(&colours, scene.markers)
                .map_or("leave it out (a grey disc no tracker looks for)".to_string(), |f| {
                    format!("give `{}`, or leave it out", f.name())
                });
            return Some(format!(
                "{}: field `target.colour`: `{}` is a robot's marker colour, and the tracker would take the target for a robot; {fix}",
                scene.file.display(),
                c.name()
            ));
        }
    }
    scene.inert_fault(fidelity)
}
