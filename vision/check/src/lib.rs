//! Vision checking, above the tracker and the renderer (`omnitwin vision-check`): random
//! placements of 4 robots and 2 obstacles, exposed through a degraded camera, tracked by
//! the reference and the fast tracker, scored against the ground truth. The same code backs
//! the integration tests of every preset's budget.

use omni_controllers::geometry::wrap_angle;
use omni_scene::Colour;
use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::camera_stream::{CameraStream, Exposure};
use omni_twin::degradation::Degradations;
use omni_twin::frame_renderer::{DiscMarker, FrameScene, RobotMarkers};
use omni_twin::seed::SplitMix64;
use omni_vision::{Calibration, Detections, FastTracker, PixelFormat, PlaneMapping, TrackError, TrackerConfig};
use serde::Serialize;
use std::f64::consts::PI;

/// The robots' centre colours in every placement.
pub const ROBOT_COLOURS: [Colour; 4] = [Colour::Green, Colour::Magenta, Colour::Blue, Colour::Cyan];

/// A detection farther than this from every true marker is a false positive (m).
pub const MATCH_DISTANCE: f64 = 0.05;

/// Top speed (m/s) and yaw rate (rad/s) of the random robot velocities: the lab robots'.
const TOP_SPEED: f64 = 0.085;
const TOP_YAW_RATE: f64 = 0.5;

/// What a preset must achieve (the integration tests check it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorBudget {
    /// Position error median (mm).
    pub position_median_mm: f64,
    /// Position error 95th percentile (mm).
    pub position_p95_mm: f64,
    /// Position error maximum (mm).
    pub position_max_mm: f64,
    /// Heading error median (deg).
    pub heading_median_deg: f64,
    /// Robots found in delivered frames, at least (fraction).
    pub detection_rate: f64,
    /// False positives per delivered frame, at most.
    pub false_positives_per_frame: f64,
}

/// The budget of a built-in preset.
pub fn budget(preset: &str) -> Option<ErrorBudget> {
    let b = |median, p95, max, heading, rate, fp| ErrorBudget {
        position_median_mm: median,
        position_p95_mm: p95,
        position_max_mm: max,
        heading_median_deg: heading,
        detection_rate: rate,
        false_positives_per_frame: fp,
    };
    Some(match preset {
        "clean" => b(1.0, 1.5, 3.0, 0.5, 1.0, 0.0),
        "lab" | "bright" | "warm" | "defocus" | "motion" | "noisy" | "dropped" => b(1.0, 1.5, 4.0, 0.6, 1.0, 0.0),
        "jpeg" => b(1.0, 2.0, 5.0, 0.8, 1.0, 0.0),
        // Dark corners (gain and vignetting) break markers up near the value threshold:
        // the few broken ones are centimetres off, the rest as good as in the lab.
        "dim" => b(1.0, 2.0, 15.0, 0.8, 1.0, 0.0),
        // Glare washes out markers under the hot spot: a few are lost or cut in part.
        "glare" => b(1.0, 2.0, 25.0, 0.6, 0.95, 0.02),
        // The robot moves on while the frame travels: up to top speed x latency.
        "latency" => b(6.0, 12.0, 14.0, 2.5, 1.0, 0.0),
        _ => return None,
    })
}

/// One robot's outcome in one frame, for the error map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotSample {
    /// Where its centre marker is in the image (px).
    pub u: f64,
    /// (px)
    pub v: f64,
    /// Position error (m), `None` when it was not found.
    pub error: Option<f64>,
}

/// Error statistics of one preset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VisionReport {
    /// Preset name or file.
    pub preset: String,
    /// Frames exposed.
    pub frames: usize,
    /// Frames that arrived (the rest were dropped).
    pub delivered: usize,
    /// Position error median, 95th percentile and max (mm) of found robots.
    pub position_mm: [f64; 3],
    /// Heading error median, 95th percentile and max (deg).
    pub heading_deg: [f64; 3],
    /// Median error (mm) had the same pixels been mapped on the floor plane instead of the
    /// marker plane (0.12 m up): what the marker-plane mapping saves.
    pub floor_plane_median_mm: f64,
    /// Robots found / robots in delivered frames.
    pub detection_rate: f64,
    /// Obstacles found / obstacles in delivered frames.
    pub obstacle_rate: f64,
    /// Detections that match no true marker.
    pub false_positives: usize,
    /// The fast tracker's own position error against the truth (mm): median, 95th
    /// percentile and max, over the robots it found.
    pub fast_position_mm: [f64; 3],
    /// The fast tracker's own heading error against the truth (deg): median, p95, max.
    pub fast_heading_deg: [f64; 3],
    /// Robots the fast tracker found / robots in delivered frames.
    pub fast_detection_rate: f64,
    /// Largest centroid difference between the fast and the reference tracker (px), over
    /// robots both found; `f64::INFINITY` if they found different sets.
    pub fast_vs_reference_px: f64,
    /// Per robot and frame, for the error map.
    #[serde(skip)]
    pub samples: Vec<RobotSample>,
}

impl VisionReport {
    /// Whether the report meets `b`.
    pub fn within(&self, b: &ErrorBudget) -> bool {
        self.position_mm[0] <= b.position_median_mm
            && self.position_mm[1] <= b.position_p95_mm
            && self.position_mm[2] <= b.position_max_mm
            && self.heading_deg[0] <= b.heading_median_deg
            && self.detection_rate >= b.detection_rate
            && self.false_positives as f64 <= b.false_positives_per_frame * self.delivered as f64
            && self.fast_vs_reference_px <= 0.1
    }
}

/// A random placement: 4 robots (random yaw and velocity) and 2 red obstacles, all apart.
pub fn placement(rng: &mut SplitMix64) -> FrameScene {
    let mut taken: Vec<[f64; 2]> = Vec::new();
    let mut spot = |rng: &mut SplitMix64, clearance: f64| loop {
        let p = [rng.uniform(-1.1, 1.1), rng.uniform(-0.8, 0.8)];
        if taken.iter().all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > clearance) {
            taken.push(p);
            return p;
        }
    };
    let robots = ROBOT_COLOURS
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let p = spot(rng, 0.35);
            let (speed, dir) = (rng.uniform(0.0, TOP_SPEED), rng.uniform(-PI, PI));
            RobotMarkers {
                robot: i,
                pose: [p[0], p[1], rng.uniform(-PI, PI)],
                height: 0.12,
                colour: c.camera_rgb(),
                centre_size: 0.06,
                heading_offset: 0.08,
                heading_diameter: 0.04,
                heading_colour: Colour::Yellow.camera_rgb(),
                velocity: [
                    speed * dir.cos(),
                    speed * dir.sin(),
                    rng.uniform(-TOP_YAW_RATE, TOP_YAW_RATE),
                ],
                dots: [None; omni_twin::frame_renderer::MAX_PATTERN_DOTS],
            }
        })
        .collect();
    let discs = (0..2)
        .map(|_| DiscMarker {
            centre: spot(rng, 0.35),
            radius: 0.08,
            height: 0.1,
            colour: Colour::Red.camera_rgb(),
        })
        .collect();
    FrameScene { robots, discs }
}

pub use omni_logs::quantiles::percentiles;

/// Renders, degrades, tracks and scores `frames` placements drawn from `seed`.
pub fn check(
    calib: &CameraCalibration,
    tracker_calib: &Calibration,
    config: &TrackerConfig,
    preset: &str,
    degradations: &Degradations,
    frames: usize,
    seed: u64,
) -> Result<VisionReport, TrackError> {
    let mut fast = FastTracker::new(tracker_calib.clone(), config.clone())?;
    let mut camera = CameraStream::new(calib.clone(), degradations.clone(), seed);
    let latency = degradations.latency;
    let mut rng = SplitMix64::new(seed);
    let (mut pos, mut head, mut floor) = (Vec::new(), Vec::new(), Vec::new());
    let (mut fast_pos, mut fast_head, mut fast_found) = (Vec::new(), Vec::new(), 0);
    let (mut expected, mut found, mut discs, mut discs_found, mut ghosts) = (0, 0, 0, 0, 0);
    let (mut delivered, mut fast_diff) = (0, 0.0f64);
    let mut samples = Vec::new();
    for k in 0..frames {
        let scene = placement(&mut rng);
        // Frames are exposed one second apart, so each is delivered before the next.
        let t = k as f64;
        if camera.expose(t, &scene) == Exposure::Dropped {
            continue;
        }
        let Some(shot) = camera.deliver(t + latency) else {
            continue;
        };
        delivered += 1;
        let f = &shot.frame;
        let d = fast.reference().track(&f.rgb, f.width, f.height, PixelFormat::Rgb8)?;
        let df = fast.track(&f.rgb, f.width, f.height, PixelFormat::Rgb8)?;
        fast_diff = fast_diff.max(difference(&d, &df));
        for m in &scene.robots {
            let Some(truth) = f.robots.iter().find(|t| t.index == m.robot) else {
                continue;
            };
            expected += 1;
            let name = ROBOT_COLOURS[m.robot].name();
            // Where the robot is when the frame arrives: latency costs the controller this.
            let now = [
                m.pose[0] + m.velocity[0] * latency,
                m.pose[1] + m.velocity[1] * latency,
                m.pose[2] + m.velocity[2] * latency,
            ];
            let find = |d: &'_ Detections| {
                d.robots
                    .iter()
                    .find(|r| r.colour == name && (r.x - m.pose[0]).hypot(r.y - m.pose[1]) <= MATCH_DISTANCE)
                    .cloned()
            };
            // Heading error (deg) and position error (m) of a detection.
            let miss = |r: &omni_vision::RobotDetection| {
                (
                    wrap_angle(r.psi - now[2]).abs().to_degrees(),
                    (r.x - now[0]).hypot(r.y - now[1]),
                )
            };
            if let Some(r) = find(&df) {
                let (h, e) = miss(&r);
                fast_found += 1;
                fast_head.push(h);
                fast_pos.push(e * 1e3);
            }
            let error = find(&d).map(|r| {
                let (h, e) = miss(&r);
                found += 1;
                head.push(h);
                pos.push(e * 1e3);
                if let Ok(v) = tracker_calib.pixels_to_plane(&[[r.u, r.v]], 0.0)
                    && let Some(w) = v[0]
                {
                    floor.push((w[0] - now[0]).hypot(w[1] - now[1]) * 1e3);
                }
                e
            });
            samples.push(RobotSample {
                u: truth.pixel[0],
                v: truth.pixel[1],
                error,
            });
        }
        ghosts += d
            .robots
            .iter()
            .filter(|r| {
                !scene.robots.iter().any(|m| {
                    ROBOT_COLOURS[m.robot].name() == r.colour
                        && (r.x - m.pose[0]).hypot(r.y - m.pose[1]) <= MATCH_DISTANCE
                })
            })
            .count();
        discs += scene.discs.len();
        for o in d
            .objects
            .iter()
            .filter(|o| o.kind == omni_vision::detections::object_kind::OBJECT)
        {
            if scene
                .discs
                .iter()
                .any(|c| o.colour == "red" && (o.x - c.centre[0]).hypot(o.y - c.centre[1]) <= MATCH_DISTANCE)
            {
                discs_found += 1;
            } else {
                ghosts += 1;
            }
        }
    }
    let rate = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok(VisionReport {
        preset: preset.into(),
        frames,
        delivered,
        position_mm: percentiles(pos),
        heading_deg: percentiles(head),
        floor_plane_median_mm: percentiles(floor)[0],
        detection_rate: rate(found, expected),
        fast_position_mm: percentiles(fast_pos),
        fast_heading_deg: percentiles(fast_head),
        fast_detection_rate: rate(fast_found, expected),
        obstacle_rate: rate(discs_found, discs),
        false_positives: ghosts,
        fast_vs_reference_px: fast_diff,
        samples,
    })
}

/// The largest centroid difference between two trackers' detections of one frame (px);
/// infinite when they disagree on what is there.
pub fn difference(a: &Detections, b: &Detections) -> f64 {
    if a.robots.len() != b.robots.len() || a.objects.len() != b.objects.len() {
        return f64::INFINITY;
    }
    let robots = a.robots.iter().zip(&b.robots).map(|(p, q)| {
        if p.colour == q.colour {
            (p.u - q.u).hypot(p.v - q.v)
        } else {
            f64::INFINITY
        }
    });
    let objects = a.objects.iter().zip(&b.objects).map(|(p, q)| {
        if p.colour == q.colour && p.kind == q.kind {
            (p.u - q.u).hypot(p.v - q.v)
        } else {
            f64::INFINITY
        }
    });
    robots.chain(objects).fold(0.0, f64::max)
}
