//! Checks shared by the rendering tests.
#![allow(dead_code)]

use omni_runner::render::top_view::ViewMapping;
use omni_scene::Scene;
use std::path::Path;

/// Asserts that each robot's colour is drawn around its true pose at time `t` (s) of the
/// run in `dir`, in `dir/last_frame.png` (which must be `w x h` px).
pub fn robots_drawn_where_they_are(scene: &Scene, dir: &Path, t: f64, w: u32, h: u32) {
    let img = image::open(dir.join("last_frame.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (w, h));
    let last = poses_at(dir, t);
    assert_eq!(last.len(), scene.robots.len(), "{last:?}");
    let map = ViewMapping::fit(scene, w, h);
    for row in &last {
        let robot = &scene.robots[row[1] as usize - 1];
        let p = map.px(row[2], row[3]);
        let (cx, cy) = (w as f32 / 2.0 + p.x, h as f32 / 2.0 - p.y);
        let want = robot.colour.camera_rgb();
        let near = |x: u32, y: u32| {
            let q = img.get_pixel(x, y).0;
            (0..3).all(|c| (q[c] as i32 - want[c] as i32).abs() < 40)
        };
        let r = map.len(0.05) as i32;
        let found = (-r..=r)
            .flat_map(|dx| (-r..=r).map(move |dy| (dx, dy)))
            .filter(|(dx, dy)| near((cx as i32 + dx) as u32, (cy as i32 + dy) as u32))
            .count();
        assert!(
            found >= 10,
            "robot {} ({:?}) not drawn at ({cx:.0}, {cy:.0}): {found} pixels",
            row[1],
            robot.colour
        );
    }
}

/// Asserts that each robot's pattern dots are drawn in their colours around where its true
/// pose at time `t` (s) puts them, in `dir/last_frame.png` (`w x h` px).
pub fn pattern_dots_drawn_where_they_are(scene: &Scene, dir: &Path, t: f64, w: u32, h: u32) {
    use omni_scene::marker_layout::{pattern_dots, robot_codes};
    let img = image::open(dir.join("last_frame.png")).unwrap().to_rgb8();
    let rows = poses_at(dir, t);
    assert_eq!(rows.len(), scene.robots.len());
    let codes = robot_codes(&scene.robots.iter().map(|r| r.colour).collect::<Vec<_>>());
    let map = ViewMapping::fit(scene, w, h);
    let mut dots = 0;
    for row in &rows {
        let robot = row[1] as usize - 1;
        let (s, c) = row[4].sin_cos();
        for d in pattern_dots(codes[robot]).into_iter().flatten() {
            let [ox, oy] = d.offset;
            let p = map.px(row[2] + c * ox - s * oy, row[3] + s * ox + c * oy);
            let (cx, cy) = (w as f32 / 2.0 + p.x, h as f32 / 2.0 - p.y);
            let r = map.len(d.diameter) as i32 + 1;
            let found = (-r..=r)
                .flat_map(|dx| (-r..=r).map(move |dy| (dx, dy)))
                .filter(|(dx, dy)| {
                    let q = img.get_pixel((cx as i32 + dx) as u32, (cy as i32 + dy) as u32).0;
                    (0..3).all(|k| (q[k] as i32 - d.colour[k] as i32).abs() < 40)
                })
                .count();
            assert!(
                found >= 3,
                "robot {} dot {:?} not drawn at ({cx:.0}, {cy:.0}): {found} px",
                robot + 1,
                d
            );
            dots += 1;
        }
    }
    assert_eq!(dots, 4 * scene.robots.len());
}

/// The rows of `dir/poses.csv` (t, robot, x, y, psi) at time `t` (s).
fn poses_at(dir: &Path, t: f64) -> Vec<Vec<f64>> {
    let poses = std::fs::read_to_string(dir.join("poses.csv")).unwrap();
    poses
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|f| f.parse().unwrap()).collect())
        .filter(|r: &Vec<f64>| (r[0] - t).abs() < 1e-9)
        .collect()
}
