//! Faults a scene injects: what fails, from when to when, and how badly.

use super::schema::FaultSpec;

/// What fails.
#[derive(Clone, Debug, PartialEq)]
pub enum FaultKind {
    /// Camera frames lost at random, in bursts of `burst` frames on average.
    FrameDrops {
        /// Share of frames lost, in [0, 1].
        probability: f64,
        /// Mean burst length (frames, >= 1).
        burst: f64,
    },
    /// Every camera frame lost.
    CameraBlackout,
    /// The room's light drifts linearly from the scene's level to `gain` times it.
    LightingDrift {
        /// Light level at the end (relative, > 0).
        gain: f64,
    },
    /// The tracker misses a robot it should see.
    MissedDetections {
        /// Chance per robot and frame, in [0, 1].
        probability: f64,
    },
    /// The tracker reports a robot at a ghost blob of its colour somewhere near it.
    TrackerGhosts {
        /// Chance per robot and frame, in [0, 1].
        probability: f64,
        /// Largest distance of the ghost from the robot (m).
        offset: f64,
    },
    /// The tracker takes two robots' colours for each other.
    ColourSwap {
        /// The two robots (from 0).
        robots: [usize; 2],
    },
    /// Gaussian noise on every tracked pose.
    PositionNoise {
        /// Position standard deviation (m).
        sigma: f64,
        /// Heading standard deviation (rad).
        heading_sigma: f64,
    },
    /// Extra delay and jitter on every packet.
    NetworkDelay {
        /// Extra delay (s).
        delay: f64,
        /// Extra uniform delay in `[0, jitter]` (s).
        jitter: f64,
    },
    /// Extra packet loss.
    NetworkLoss {
        /// Chance per packet and receiver, in [0, 1].
        probability: f64,
    },
    /// `robots` cannot exchange broadcasts with the others (the lab PC still reaches all).
    NetworkPartition {
        /// The cut-off group (from 0).
        robots: Vec<usize>,
    },
    /// One wheel's drive (or all of a robot's) holds the command it had when it stuck.
    ServoStuck {
        /// The robot (from 0).
        robot: usize,
        /// The wheel (from 0), or all.
        wheel: Option<usize>,
    },
    /// A robot's drives stop: every wheel is commanded to stand still whatever its
    /// controller asks (it still senses and broadcasts).
    ServoDead {
        /// The robot (from 0).
        robot: usize,
    },
    /// A robot taken off the floor for good: its controller stops (no more broadcasts), its
    /// body leaves the physics and the camera's view.
    RobotRemoved {
        /// The robot (from 0).
        robot: usize,
    },
    /// A floor patch with less friction.
    LowFriction {
        /// `[x_min, y_min, x_max, y_max]` (m).
        area: [f64; 4],
        /// Friction coefficient inside.
        mu: f64,
    },
}

/// One fault of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// What fails.
    pub kind: FaultKind,
    /// Start (s).
    pub start: f64,
    /// End (s); `f64::INFINITY` for the rest of the run.
    pub end: f64,
}

/// The `kind` names, for the error that lists them.
pub const KINDS: [&str; 14] = [
    "frame-drops",
    "camera-blackout",
    "lighting-drift",
    "missed-detections",
    "tracker-ghosts",
    "colour-swap",
    "position-noise",
    "network-delay",
    "network-loss",
    "network-partition",
    "servo-stuck",
    "servo-dead",
    "low-friction",
    "robot-removed",
];

impl Fault {
    /// Whether it acts at time `t` (s): from `start` (included) to `end` (excluded).
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.end
    }

    /// The lowest fidelity at which the fault acts: the camera, tracker and network are
    /// only simulated at full fidelity, floor friction from dynamic up; drives and removal
    /// act at every level.
    pub fn acts_from(&self) -> crate::Fidelity {
        use crate::Fidelity;
        match self.kind {
            FaultKind::ServoStuck { .. } | FaultKind::ServoDead { .. } | FaultKind::RobotRemoved { .. } => {
                Fidelity::Kinematic
            }
            FaultKind::LowFriction { .. } => Fidelity::Dynamic,
            _ => Fidelity::Full,
        }
    }

    /// The `kind` name.
    pub fn name(&self) -> &'static str {
        KINDS[match self.kind {
            FaultKind::FrameDrops { .. } => 0,
            FaultKind::CameraBlackout => 1,
            FaultKind::LightingDrift { .. } => 2,
            FaultKind::MissedDetections { .. } => 3,
            FaultKind::TrackerGhosts { .. } => 4,
            FaultKind::ColourSwap { .. } => 5,
            FaultKind::PositionNoise { .. } => 6,
            FaultKind::NetworkDelay { .. } => 7,
            FaultKind::NetworkLoss { .. } => 8,
            FaultKind::NetworkPartition { .. } => 9,
            FaultKind::ServoStuck { .. } => 10,
            FaultKind::ServoDead { .. } => 11,
            FaultKind::LowFriction { .. } => 12,
            FaultKind::RobotRemoved { .. } => 13,
        }]
    }

    /// Its parameters in words, for `faults.csv` (robots and wheels from 1).
    pub fn detail(&self) -> String {
        let list = |r: &[usize]| r.iter().map(|i| (i + 1).to_string()).collect::<Vec<_>>().join(" ");
        match &self.kind {
            FaultKind::FrameDrops { probability, burst } => format!("probability {probability} burst {burst}"),
            FaultKind::CameraBlackout => String::new(),
            FaultKind::LightingDrift { gain } => format!("gain {gain}"),
            FaultKind::MissedDetections { probability } => format!("probability {probability}"),
            FaultKind::TrackerGhosts { probability, offset } => format!("probability {probability} offset {offset}"),
            FaultKind::ColourSwap { robots } => format!("robots {}", list(robots)),
            FaultKind::PositionNoise { sigma, heading_sigma } => format!("sigma {sigma} heading_sigma {heading_sigma}"),
            FaultKind::NetworkDelay { delay, jitter } => format!("delay {delay} jitter {jitter}"),
            FaultKind::NetworkLoss { probability } => format!("probability {probability}"),
            FaultKind::NetworkPartition { robots } => format!("robots {}", list(robots)),
            FaultKind::ServoStuck { robot, wheel } => match wheel {
                Some(w) => format!("robot {} wheel {}", robot + 1, w + 1),
                None => format!("robot {} all wheels", robot + 1),
            },
            FaultKind::ServoDead { robot } | FaultKind::RobotRemoved { robot } => format!("robot {}", robot + 1),
            FaultKind::LowFriction { area, mu } => format!("area {area:?} mu {mu}"),
        }
    }
}

/// Validates `[[faults]]` of a scene with `robots` robots; `err(field, message)` makes the
/// located error (fields as `faults[2].probability`, counted from 1).
pub(super) fn validate<E>(
    specs: &[FaultSpec],
    robots: usize,
    err: impl Fn(&str, String) -> E,
) -> Result<Vec<Fault>, E> {
    let mut out = Vec::with_capacity(specs.len());
    for (k, spec) in specs.iter().enumerate() {
        let entry = Entry {
            spec,
            index: k,
            robots,
            err: &err,
        };
        entry.only_its_fields()?;
        let kind = entry.kind()?;
        let start = entry.number("start", spec.start, Some(0.0), 0.0, f64::MAX)?;
        let end = match spec.end {
            None => f64::INFINITY,
            Some(e) if e.is_finite() && e > start => e,
            Some(e) => return Err(entry.error("end", format!("must be after start ({start} s), found {e}"))),
        };
        out.push(Fault { kind, start, end });
    }
    Ok(out)
}

/// The fields each kind takes (besides `kind`, `start` and `end`), or `None` for an
/// unknown kind.
fn fields_of(kind: &str) -> Option<&'static [&'static str]> {
    Some(match kind {
        "frame-drops" => &["probability", "burst"],
        "camera-blackout" => &[],
        "lighting-drift" => &["gain"],
        "missed-detections" | "network-loss" => &["probability"],
        "tracker-ghosts" => &["probability", "offset"],
        "colour-swap" | "network-partition" => &["robots"],
        "position-noise" => &["sigma", "heading_sigma"],
        "network-delay" => &["delay", "jitter"],
        "servo-stuck" => &["robot", "wheel"],
        "servo-dead" | "robot-removed" => &["robot"],
        "low-friction" => &["area", "mu"],
        _ => return None,
    })
}

/// One `[[faults]]` entry being validated, with what its errors need.
struct Entry<'a, E, F: Fn(&str, String) -> E> {
    spec: &'a FaultSpec,
    /// Its index (0-based; errors count from 1).
    index: usize,
    /// Robots of the scene.
    robots: usize,
    err: &'a F,
}

impl<E, F: Fn(&str, String) -> E> Entry<'_, E, F> {
    /// The error at field `f` of this entry.
    fn error(&self, f: &str, message: String) -> E {
        (self.err)(&format!("faults[{}].{f}", self.index + 1), message)
    }

    /// A known kind, and no field that kind does not take.
    fn only_its_fields(&self) -> Result<(), E> {
        let s = self.spec;
        let takes = fields_of(&s.kind).ok_or_else(|| {
            self.error(
                "kind",
                format!("unknown fault `{}`: use one of {}", s.kind, KINDS.join(", ")),
            )
        })?;
        let set = [
            ("probability", s.probability.is_some()),
            ("burst", s.burst.is_some()),
            ("robot", s.robot.is_some()),
            ("robots", s.robots.is_some()),
            ("wheel", s.wheel.is_some()),
            ("gain", s.gain.is_some()),
            ("offset", s.offset.is_some()),
            ("sigma", s.sigma.is_some()),
            ("heading_sigma", s.heading_sigma.is_some()),
            ("delay", s.delay.is_some()),
            ("jitter", s.jitter.is_some()),
            ("area", s.area.is_some()),
            ("mu", s.mu.is_some()),
        ];
        match set.iter().find(|(f, set)| *set && !takes.contains(f)) {
            Some((f, _)) => Err(self.error(f, format!("`{}` takes no `{f}`; it takes: {}", s.kind, or_none(takes)))),
            None => Ok(()),
        }
    }

    /// Number field `f` (or its `default`), finite and in `[lo, hi]`.
    fn number(&self, f: &str, v: Option<f64>, default: Option<f64>, lo: f64, hi: f64) -> Result<f64, E> {
        let v = v
            .or(default)
            .ok_or_else(|| self.error(f, format!("`{}` needs `{f}`", self.spec.kind)))?;
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.error(f, format!("must be in [{lo}, {hi}], found {v}")))
        }
    }

    /// Robot `i` (from 1) of field `f`, as an index from 0.
    fn robot(&self, i: usize, f: &str) -> Result<usize, E> {
        if (1..=self.robots).contains(&i) {
            Ok(i - 1)
        } else {
            let n = self.robots;
            Err(self.error(f, format!("robot {i} does not exist: the scene has {n} (from 1)")))
        }
    }

    /// The `robot` field.
    fn one_robot(&self) -> Result<usize, E> {
        let kind = &self.spec.kind;
        let i = self
            .spec
            .robot
            .ok_or_else(|| self.error("robot", format!("`{kind}` needs `robot`")))?;
        self.robot(i, "robot")
    }

    /// The `robots` field: `n` distinct robots (any number but none when `n` is `None`).
    fn group(&self, n: Option<usize>) -> Result<Vec<usize>, E> {
        let kind = &self.spec.kind;
        let r = self
            .spec
            .robots
            .as_ref()
            .ok_or_else(|| self.error("robots", format!("`{kind}` needs `robots`")))?;
        if n.is_some_and(|n| r.len() != n) || r.is_empty() {
            let wanted = n.map_or("some".into(), |n| n.to_string());
            return Err(self.error("robots", format!("`{kind}` takes {wanted} robots, found {}", r.len())));
        }
        let mut out = Vec::new();
        for &i in r {
            let i = self.robot(i, "robots")?;
            if out.contains(&i) {
                return Err(self.error("robots", format!("robot {} is listed twice", i + 1)));
            }
            out.push(i);
        }
        Ok(out)
    }

    /// The `wheel` field (from 1), if given, as an index from 0.
    fn wheel(&self) -> Result<Option<usize>, E> {
        match self.spec.wheel {
            Some(w) if (1..=3).contains(&w) => Ok(Some(w - 1)),
            Some(w) => Err(self.error("wheel", format!("wheel {w} does not exist: wheels are 1, 2, 3"))),
            None => Ok(None),
        }
    }

    /// The `area` field: `[x_min, y_min, x_max, y_max]` (m), finite, min below max.
    fn area(&self) -> Result<[f64; 4], E> {
        let a = self
            .spec
            .area
            .ok_or_else(|| self.error("area", "`low-friction` needs `area`".into()))?;
        if a.iter().all(|v| v.is_finite()) && a[0] < a[2] && a[1] < a[3] {
            Ok(a)
        } else {
            let message = format!("must be [x_min, y_min, x_max, y_max] with min < max, found {a:?}");
            Err(self.error("area", message))
        }
    }

    /// The fault with its parameters checked (the kind is known: [`Self::only_its_fields`]).
    fn kind(&self) -> Result<FaultKind, E> {
        let s = self.spec;
        let probability = || self.number("probability", s.probability, None, 0.0, 1.0);
        Ok(match s.kind.as_str() {
            "frame-drops" => FaultKind::FrameDrops {
                probability: probability()?,
                burst: self.number("burst", s.burst, Some(1.0), 1.0, 1e4)?,
            },
            "camera-blackout" => FaultKind::CameraBlackout,
            "lighting-drift" => FaultKind::LightingDrift {
                gain: self.number("gain", s.gain, None, 0.01, 10.0)?,
            },
            "missed-detections" => FaultKind::MissedDetections {
                probability: probability()?,
            },
            "tracker-ghosts" => FaultKind::TrackerGhosts {
                probability: probability()?,
                offset: self.number("offset", s.offset, Some(0.3), 0.0, 100.0)?,
            },
            "colour-swap" => {
                let g = self.group(Some(2))?;
                FaultKind::ColourSwap { robots: [g[0], g[1]] }
            }
            "position-noise" => FaultKind::PositionNoise {
                sigma: self.number("sigma", s.sigma, None, 0.0, 10.0)?,
                heading_sigma: self.number("heading_sigma", s.heading_sigma, Some(0.0), 0.0, 3.2)?,
            },
            "network-delay" => FaultKind::NetworkDelay {
                delay: self.number("delay", s.delay, None, 0.0, 2.0)?,
                jitter: self.number("jitter", s.jitter, Some(0.0), 0.0, 1.0)?,
            },
            "network-loss" => FaultKind::NetworkLoss {
                probability: probability()?,
            },
            "network-partition" => FaultKind::NetworkPartition {
                robots: self.group(None)?,
            },
            "servo-stuck" => FaultKind::ServoStuck {
                robot: self.one_robot()?,
                wheel: self.wheel()?,
            },
            "servo-dead" => FaultKind::ServoDead {
                robot: self.one_robot()?,
            },
            "robot-removed" => {
                if s.end.is_some() {
                    return Err(self.error("end", "a removed robot does not come back: drop `end`".into()));
                }
                FaultKind::RobotRemoved {
                    robot: self.one_robot()?,
                }
            }
            "low-friction" => FaultKind::LowFriction {
                area: self.area()?,
                mu: self.number("mu", s.mu, None, 0.0, 2.0)?,
            },
            other => return Err(self.error("kind", format!("unknown fault `{other}`"))),
        })
    }
}

fn or_none(f: &[&str]) -> String {
    if f.is_empty() {
        "nothing but start and end".into()
    } else {
        f.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use crate::Scene;
    use std::path::Path;

    /// The 5.3 scene (two robots) with `faults` appended.
    fn parse(faults: &str) -> Result<Scene, String> {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../thesis/5.3-two-agent-collision.toml"
        ));
        let text = std::fs::read_to_string(path).unwrap() + "\n" + faults;
        Scene::parse(&text, path).map_err(|e| e.to_string())
    }

    #[test]
    fn faults_parse_with_their_defaults() {
        let s = parse(
            "[[faults]]\nkind = \"frame-drops\"\nprobability = 0.1\n\
             [[faults]]\nkind = \"servo-stuck\"\nrobot = 2\nwheel = 3\nstart = 1.0\nend = 2.0\n",
        )
        .unwrap();
        assert_eq!(s.faults.len(), 2);
        assert_eq!(s.faults[0].detail(), "probability 0.1 burst 1");
        assert!(s.faults[0].active(0.0) && s.faults[0].end.is_infinite());
        assert_eq!(s.faults[1].detail(), "robot 2 wheel 3");
        assert!(!s.faults[1].active(2.0) && s.faults[1].active(1.0));
    }

    #[test]
    fn bad_faults_name_the_field_and_the_fix() {
        for (faults, says) in [
            (
                "kind = \"meteor\"",
                "faults[1].kind`: unknown fault `meteor`: use one of frame-drops",
            ),
            (
                "kind = \"camera-blackout\"\nmu = 0.1",
                "faults[1].mu`: `camera-blackout` takes no `mu`",
            ),
            (
                "kind = \"network-loss\"",
                "faults[1].probability`: `network-loss` needs `probability`",
            ),
            (
                "kind = \"network-loss\"\nprobability = 1.5",
                "must be in [0, 1], found 1.5",
            ),
            (
                "kind = \"servo-dead\"\nrobot = 3",
                "robot 3 does not exist: the scene has 2",
            ),
            (
                "kind = \"colour-swap\"\nrobots = [1]",
                "`colour-swap` takes 2 robots, found 1",
            ),
            ("kind = \"servo-stuck\"\nrobot = 1\nwheel = 4", "wheel 4 does not exist"),
            (
                "kind = \"camera-blackout\"\nstart = 5.0\nend = 4.0",
                "faults[1].end`: must be after start (5 s)",
            ),
            (
                "kind = \"low-friction\"\narea = [1.0, 0.0, 0.0, 1.0]\nmu = 0.1",
                "min < max",
            ),
            (
                "kind = \"network-loss\"\nprobabilty = 0.1",
                "unknown field `probabilty`",
            ),
            (
                "kind = \"robot-removed\"\nrobot = 1\nend = 3.0",
                "a removed robot does not come back: drop `end`",
            ),
        ] {
            let e = parse(&format!("[[faults]]\n{faults}\n")).unwrap_err();
            assert!(e.contains(says), "{faults}: {e}");
        }
    }
}
