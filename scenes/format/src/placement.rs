//! Where a scene's robots and obstacles stand: start poses, marker colours the camera can
//! tell apart, and no robot starting outside the arena or inside another body.

use super::field_check::Ctx;
use super::marker_layout::{PATTERN_DOT_COLOURS, pattern_layout, robot_codes, robots_told_apart};
use super::schema::SceneFile;
use super::{Colour, MarkerLayout, Obstacle, RobotStart};
use omni_controllers::{Pose2, Vec2};

/// Every position of the file is a point of a lab floor.
pub(super) fn positions_on_the_floor(ctx: &Ctx, raw: &SceneFile) -> Result<(), crate::SceneError> {
    for (i, r) in raw.robots.iter().enumerate() {
        ctx.point(&format!("robots[{}].start", i + 1), &r.start)?;
    }
    for (i, o) in raw.obstacles.iter().enumerate() {
        ctx.point(&format!("obstacles[{}].position", i + 1), &o.position)?;
    }
    if let Some(t) = &raw.target {
        ctx.point("target.position", &t.position)?;
    }
    if let Some(a) = &raw.world.arena {
        ctx.point("world.arena", a)?;
    }
    Ok(())
}

/// The robots' start poses and colours, with markers the camera can read: pattern
/// robots in blue or red and few enough per colour, and (at `full` fidelity) every robot
/// told apart from the others.
pub(super) fn robots(ctx: &Ctx, raw: &SceneFile) -> Result<Vec<RobotStart>, crate::SceneError> {
    let robots: Vec<RobotStart> = raw
        .robots
        .iter()
        .map(|r| RobotStart {
            pose: Pose2::new(r.start[0], r.start[1], r.heading),
            colour: r.colour,
        })
        .collect();
    let colours: Vec<Colour> = robots.iter().map(|r| r.colour).collect();
    let colour_field = |i: usize| format!("robots[{}].colour", i + 1);
    if raw.robot.markers == MarkerLayout::Pattern {
        let codes = robot_codes(&colours);
        let most = pattern_layout().codes();
        for (i, &c) in colours.iter().enumerate() {
            if c == Colour::Yellow || PATTERN_DOT_COLOURS.contains(&c) {
                let why = "marks headings or pattern dots: with `markers = \"pattern\"` give robots blue or red";
                return Err(ctx.err(&colour_field(i), format!("{} {why}", c.name())));
            }
            if codes[i] as u64 >= most {
                let why = format!("patterns number {most} robots per colour");
                let nth = codes[i] + 1;
                return Err(ctx.err(&colour_field(i), format!("is the {nth}th {} robot: {why}", c.name())));
            }
        }
    }
    if raw.fidelity == crate::Fidelity::Full
        && let Err((i, why)) = robots_told_apart(&colours, raw.robot.markers)
    {
        return Err(ctx.err(&colour_field(i), format!("{why} (fidelity = \"full\")")));
    }
    Ok(robots)
}

/// The obstacles, each with a positive radius.
pub(super) fn obstacles(ctx: &Ctx, raw: &SceneFile) -> Result<Vec<Obstacle>, crate::SceneError> {
    raw.obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| {
            Ok(Obstacle {
                position: Vec2::from(o.position),
                radius: ctx.positive(&format!("obstacles[{}].radius", i + 1), o.radius)?,
                colour: o.colour,
            })
        })
        .collect()
}

/// Each robot's chassis (of radius `footprint`, m) starts inside the arena and clear of
/// every other robot and obstacle.
pub(super) fn starts_clear(
    ctx: &Ctx,
    robots: &[RobotStart],
    obstacles: &[Obstacle],
    arena: Option<[f64; 4]>,
    footprint: f64,
) -> Result<(), crate::SceneError> {
    let start_field = |j: usize| format!("robots[{}].start", j + 1);
    if let Some(a) = arena {
        for (j, r) in robots.iter().enumerate() {
            let (x, y) = (r.pose.x, r.pose.y);
            if x - footprint < a[0] || x + footprint > a[2] || y - footprint < a[1] || y + footprint > a[3] {
                let why = format!("does not fit inside world.arena {a:?}; move it or enlarge the arena");
                return Err(ctx.err(&start_field(j), format!("robot {} {why}", j + 1)));
            }
        }
    }
    let starts: Vec<Vec2> = robots.iter().map(|r| r.pose.position()).collect();
    // The first robot (in file order) that starts inside an earlier one.
    let overlap = pairs_closer_than(&starts, 2.0 * footprint)
        .into_iter()
        .min_by_key(|c| (c.1, c.0));
    for (j, r) in robots.iter().enumerate() {
        if let Some((i, _, d)) = overlap.filter(|o| o.1 == j) {
            let need = 2.0 * footprint;
            return Err(ctx.err(
                &start_field(j),
                format!(
                    "robot {} starts inside robot {} (centres {d:.3} m apart, the chassis need {need:.3} m); move it",
                    j + 1,
                    i + 1,
                ),
            ));
        }
        for (k, o) in obstacles.iter().enumerate() {
            let (d, need) = ((r.pose.position() - o.position).norm(), o.radius + footprint);
            if d < need {
                return Err(ctx.err(
                    &start_field(j),
                    format!(
                        "robot {} starts inside obstacle {} (centres {d:.3} m apart, need {need:.3} m); move the robot or the obstacle",
                        j + 1,
                        k + 1,
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Every pair of points closer than `distance` (indices in order, and how far apart),
/// found by a sweep along x.
pub(super) fn pairs_closer_than(p: &[Vec2], distance: f64) -> Vec<(usize, usize, f64)> {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_unstable_by(|&a, &b| p[a].x.total_cmp(&p[b].x));
    let mut close = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if p[j].x - p[i].x >= distance {
                break;
            }
            let d = (p[i] - p[j]).norm();
            if d < distance {
                close.push((i.min(j), i.max(j), d));
            }
        }
    }
    close
}
