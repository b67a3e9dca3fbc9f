//! The top-down view drawn with bevy's renderer: arena, obstacles with their `d_o` circles,
//! the target, each robot as its triangle with its markers and pattern dots, trajectories,
//! formation links and active avoidance tasks in red (the status line is stamped on the frame).

use super::status_line::StatusLine;
use crate::runner::RunScene;
use crate::runner::clock::SimClock;
use crate::runner::robot::{Controller, RobotIndex, TrueState};
use bevy::camera::RenderTarget;
use bevy::prelude::*;
use omni_scene::{Colour, Scene};

/// World (m) to image (px, y up, origin at the view's centre).
#[derive(Resource, Clone, Copy, Debug)]
pub struct ViewMapping {
    centre: [f64; 2],
    /// Pixels per metre.
    pub scale: f64,
}

impl ViewMapping {
    /// The mapping that fits `scene` (its arena, else everything in it) into `w x h` px.
    pub fn fit(scene: &Scene, w: u32, h: u32) -> Self {
        let (mut x0, mut y0, mut x1, mut y1) = match scene.arena {
            Some(a) => (a[0], a[1], a[2], a[3]),
            None => (f64::MAX, f64::MAX, f64::MIN, f64::MIN),
        };
        let mut grow = |x: f64, y: f64, r: f64| {
            (x0, y0, x1, y1) = (x0.min(x - r), y0.min(y - r), x1.max(x + r), y1.max(y + r));
        };
        for r in &scene.robots {
            grow(r.pose.x, r.pose.y, 0.2);
        }
        for o in &scene.obstacles {
            grow(
                o.position.x,
                o.position.y,
                scene.obstacle_distance().unwrap_or(o.radius),
            );
        }
        if let Some(t) = &scene.target {
            grow(t.position.x, t.position.y, 0.1);
        }
        let (sw, sh) = ((x1 - x0) * 1.08, (y1 - y0) * 1.08 + 0.2);
        Self {
            centre: [(x0 + x1) / 2.0, (y0 + y1) / 2.0 + 0.06],
            scale: (w as f64 / sw).min(h as f64 / sh),
        }
    }

    /// A world point in image space.
    pub fn px(&self, x: f64, y: f64) -> Vec2 {
        Vec2::new(
            ((x - self.centre[0]) * self.scale) as f32,
            ((y - self.centre[1]) * self.scale) as f32,
        )
    }

    /// A length in pixels.
    pub fn len(&self, m: f64) -> f32 {
        (m * self.scale) as f32
    }
}

/// The image the camera renders into.
#[derive(Resource, Clone, Debug)]
pub struct ViewTarget(pub Handle<Image>);

/// Each robot's path so far and its pattern dots (the scene itself is the [`RunScene`]).
#[derive(Resource)]
pub struct ViewState {
    trails: Vec<Vec<Vec2>>,
    /// Each robot's pattern dots (body frame, m) in their colours; empty without patterns.
    dots: Vec<Vec<([f64; 2], f64, Color)>>,
}

fn colour(c: Colour) -> Color {
    let [r, g, b] = c.camera_rgb();
    Color::srgb_u8(r, g, b)
}

/// Spawns the camera rendering into `target` (the primary window when `None`).
pub fn setup(commands: &mut Commands, target: Option<Handle<Image>>) {
    match target {
        Some(image) => commands.spawn((Camera2d, RenderTarget::Image(image.into()))),
        None => commands.spawn(Camera2d),
    };
    commands.insert_resource(ClearColor(Color::srgb_u8(245, 245, 240)));
}

impl ViewState {
    /// The view of `scene`.
    pub fn new(scene: &Scene) -> Self {
        let patterned = scene.markers == omni_scene::MarkerLayout::Pattern;
        let codes = omni_scene::marker_layout::robot_codes(&scene.robots.iter().map(|r| r.colour).collect::<Vec<_>>());
        let dots = codes
            .iter()
            .map(|&code| {
                let dots = patterned.then(|| omni_scene::marker_layout::pattern_dots(code));
                dots.into_iter()
                    .flatten()
                    .flatten()
                    .map(|d| {
                        let [r, g, b] = d.colour;
                        (d.offset, d.diameter, Color::srgb_u8(r, g, b))
                    })
                    .collect()
            })
            .collect();
        Self {
            trails: vec![Vec::new(); scene.robots.len()],
            dots,
        }
    }
}

/// Draws the current state (an `Update` system).
pub fn draw(
    clock: Res<SimClock>,
    map: Res<ViewMapping>,
    scene: Res<RunScene>,
    view: ResMut<ViewState>,
    robots: Query<(&RobotIndex, &TrueState, &Controller)>,
    mut status: ResMut<StatusLine>,
    mut gizmos: Gizmos,
) {
    let view = view.into_inner();
    let scene = &*scene.0;
    let grey = Color::srgb_u8(110, 110, 110);
    if let Some(a) = scene.arena {
        let (p0, p1) = (map.px(a[0], a[1]), map.px(a[2], a[3]));
        gizmos.rect_2d((p0 + p1) / 2.0, p1 - p0, grey);
    }
    for o in &scene.obstacles {
        let c = map.px(o.position.x, o.position.y);
        for k in 0..4 {
            gizmos.circle_2d(c, map.len(o.radius) - k as f32 * 2.0, colour(o.colour));
        }
        if let Some(d) = scene.obstacle_distance() {
            gizmos.circle_2d(c, map.len(d), Color::srgba_u8(200, 60, 60, 160));
        }
    }
    if let Some(t) = &scene.target {
        let c = map.px(t.position.x, t.position.y);
        let [r, g, b] = t.colour.map_or(omni_scene::TARGET_GREY, Colour::camera_rgb);
        let tc = Color::srgb_u8(r, g, b);
        gizmos.circle_2d(c, map.len(t.tolerance.max(0.02)), tc);
        gizmos.line_2d(c - Vec2::X * 8.0, c + Vec2::X * 8.0, tc);
        gizmos.line_2d(c - Vec2::Y * 8.0, c + Vec2::Y * 8.0, tc);
    }
    let mut rows: Vec<_> = robots.iter().collect();
    rows.sort_by_key(|r| r.0.0);
    let at: Vec<Vec2> = rows.iter().map(|(_, s, _)| map.px(s.0.x, s.0.y)).collect();
    if let Some(f) = &scene.formation {
        for l in f.graph.links() {
            if let (Some(a), Some(b)) = (at.get(l.tail), at.get(l.head)) {
                gizmos.line_2d(*a, *b, Color::srgba_u8(90, 90, 200, 110));
            }
        }
    }
    let mut leader_state = None;
    for (i, s, c) in &rows {
        let robot = &scene.robots[i.0];
        let p = at[i.0];
        let trail = &mut view.trails[i.0];
        if trail.last().is_none_or(|q| q.distance(p) > 1.5) {
            trail.push(p);
        }
        gizmos.linestrip_2d(view.trails[i.0].iter().copied(), colour(robot.colour).with_alpha(0.6));
        let (sn, cs) = (s.0.psi.sin() as f32, s.0.psi.cos() as f32);
        // The chassis outline (a triangle for the lab robots) in the robot's colour.
        let outline = &scene.profile.physical.chassis.outline;
        let body = |q: &[f64; 2]| {
            p + map.len(1.0) * Vec2::new(cs * q[0] as f32 - sn * q[1] as f32, sn * q[0] as f32 + cs * q[1] as f32)
        };
        gizmos.linestrip_2d(outline.iter().chain(outline.first()).map(body), colour(robot.colour));
        let r = outline.iter().map(|q| q[0].hypot(q[1])).fold(0.0, f64::max) as f32 * map.len(1.0);
        gizmos.rect_2d(
            Isometry2d::new(p, Rot2::radians(s.0.psi as f32)),
            Vec2::splat(map.len(scene.profile.physical.markers.centre_size)),
            colour(robot.colour),
        );
        let head = p + map.len(scene.profile.physical.markers.heading_offset) * Vec2::new(cs, sn);
        gizmos.circle_2d(
            head,
            map.len(scene.profile.physical.markers.heading_diameter / 2.0),
            colour(Colour::Yellow),
        );
        // Marker patterns: the dots that number robots sharing a centre colour.
        for &(offset, diameter, dot) in &view.dots[i.0] {
            gizmos.circle_2d(body(&offset), map.len(diameter / 2.0), dot);
        }
        if let Some(rec) = &c.last {
            if rec.avoiding {
                gizmos.circle_2d(p, r + 6.0, Color::srgb_u8(220, 30, 30));
            }
            if i.0 == 0 {
                leader_state = rec.status;
            }
        }
    }
    status.set_if_neq(StatusLine::of(&scene.name, clock.time(), leader_state));
}
