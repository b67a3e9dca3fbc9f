//! Faults a scene injects: what fails, from when to when, and how badly.
//!
//! A new fault is one variant of [`FaultKind`] (its serde name is the `kind` a scene
//! writes, its fields the entry's fields) and its arms in `check`, `detail` and `acts_from`.

use super::fault_table::{FaultTable, TableError};
use serde::de::{self, Deserialize, Deserializer};

/// What fails: one `[[faults]]` entry's `kind` (the variant's name in kebab case) and its
/// fields. Robots and wheels are written from 1 and held from 0.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum FaultKind {
    /// Camera frames lost at random, in bursts of `burst` frames on average.
    FrameDrops {
        /// Share of frames lost, in [0, 1].
        probability: f64,
        /// Mean burst length (frames, >= 1; default 1 = independent drops).
        #[serde(default = "one")]
        burst: f64,
    },
    /// Every camera frame lost.
    CameraBlackout,
    /// The room's light drifts linearly from the scene's level to `gain` times it.
    LightingDrift {
        /// Light level at the end (relative, in [0.01, 10]).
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
        /// Largest distance of the ghost from the robot (m, default 0.3).
        #[serde(default = "ghost_offset")]
        offset: f64,
    },
    /// The tracker takes two robots' colours for each other.
    ColourSwap {
        /// The two robots (from 0).
        #[serde(deserialize_with = "robot_pair")]
        robots: [usize; 2],
    },
    /// Gaussian noise on every tracked pose.
    PositionNoise {
        /// Position standard deviation (m).
        sigma: f64,
        /// Heading standard deviation (rad, default 0).
        #[serde(default)]
        heading_sigma: f64,
    },
    /// Extra delay and jitter on every packet.
    NetworkDelay {
        /// Extra delay (s).
        delay: f64,
        /// Extra uniform delay in `[0, jitter]` (s, default 0).
        #[serde(default)]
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
        #[serde(deserialize_with = "robot_list")]
        robots: Vec<usize>,
    },
    /// One wheel's drive (or all of a robot's) holds the command it had when it stuck.
    ServoStuck {
        /// The robot (from 0).
        #[serde(deserialize_with = "from_one")]
        robot: usize,
        /// The wheel (from 0), or all (the default).
        #[serde(default, deserialize_with = "some_from_one")]
        wheel: Option<usize>,
    },
    /// A robot's drives stop: every wheel is commanded to stand still whatever its
    /// controller asks (it still senses and broadcasts).
    ServoDead {
        /// The robot (from 0).
        #[serde(deserialize_with = "from_one")]
        robot: usize,
    },
    /// A floor patch with less friction.
    LowFriction {
        /// `[x_min, y_min, x_max, y_max]` (m).
        area: [f64; 4],
        /// Friction coefficient inside, in [0, 2].
        mu: f64,
    },
    /// A robot taken off the floor for good: its controller stops (no more broadcasts), its
    /// body leaves the physics and the camera's view.
    RobotRemoved {
        /// The robot (from 0).
        #[serde(deserialize_with = "from_one")]
        robot: usize,
    },
}

fn one() -> f64 {
    1.0
}

fn ghost_offset() -> f64 {
    0.3
}

/// Number `n` of `what` as written (from 1), held from 0.
fn from_one_index<E: de::Error>(n: usize, what: &str) -> Result<usize, E> {
    n.checked_sub(1)
        .ok_or_else(|| E::custom(format!("{what} are numbered from 1, found 0")))
}

/// A robot or wheel number as written (from 1), held from 0.
fn from_one<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    from_one_index(usize::deserialize(d)?, "robots and wheels")
}

fn some_from_one<'de, D: Deserializer<'de>>(d: D) -> Result<Option<usize>, D::Error> {
    from_one(d).map(Some)
}

/// Robots as written (from 1), held from 0.
fn robot_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<usize>, D::Error> {
    Vec::<usize>::deserialize(d)?
        .into_iter()
        .map(|n| from_one_index(n, "robots"))
        .collect()
}

fn robot_pair<'de, D: Deserializer<'de>>(d: D) -> Result<[usize; 2], D::Error> {
    match robot_list(d)?[..] {
        [a, b] => Ok([a, b]),
        ref other => Err(de::Error::custom(format!("takes 2 robots, found {}", other.len()))),
    }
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

impl Fault {
    /// Whether it acts at time `t` (s): from `start` (included) to `end` (excluded).
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.end
    }

    /// The lowest fidelity at which the fault acts: the camera, tracker and network are
    /// only simulated at full fidelity, floor friction from dynamic up; drives and removal
    /// act at every level.
    pub fn acts_from(&self) -> crate::fidelity::Fidelity {
        use crate::fidelity::Fidelity;
        match self.kind {
            FaultKind::ServoStuck { .. } | FaultKind::ServoDead { .. } | FaultKind::RobotRemoved { .. } => {
                Fidelity::Kinematic
            }
            FaultKind::LowFriction { .. } => Fidelity::Dynamic,
            _ => Fidelity::Full,
        }
    }

    /// The `kind` name, as a scene writes it (serde's name of the variant).
    pub fn name(&self) -> String {
        match serde_json::to_value(&self.kind) {
            Ok(serde_json::Value::String(unit)) => unit,
            Ok(serde_json::Value::Object(fields)) => fields.keys().next().cloned().unwrap_or_default(),
            _ => String::new(),
        }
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

/// A bad field of a fault: its name and what is wrong.
type FieldError = (String, String);

impl FaultKind {
    /// The kinds' names, as scenes write them (serde's list of variants).
    pub fn names() -> &'static [&'static str] {
        let nothing = FaultTable {
            kind: "",
            fields: Vec::new(),
        };
        match FaultKind::deserialize(nothing) {
            Err(TableError::UnknownKind { known }) => known,
            _ => &[],
        }
    }

    /// Reads one `[[faults]]` table (without `start` and `end`): the kind it names, with
    /// the fields that kind takes.
    fn read(kind: &str, fields: Vec<(&str, &toml::Value)>) -> Result<Self, FieldError> {
        FaultKind::deserialize(FaultTable { kind, fields }).map_err(|e| match e {
            TableError::UnknownKind { known } => (
                "kind".into(),
                format!("unknown fault `{kind}`: use one of {}", known.join(", ")),
            ),
            TableError::NotTaken { field, takes } => {
                let message = format!("`{kind}` takes no `{field}`; it takes: {}", or_none(takes));
                (field, message)
            }
            TableError::Missing { field } => (field.into(), format!("`{kind}` needs `{field}`")),
            TableError::Value { field, message } => (field, message),
            TableError::Other(message) => ("kind".into(), message),
        })
    }

    /// Its numbers in range and its robots and wheels on a scene of `robots` robots.
    fn check(&self, robots: usize) -> Result<(), FieldError> {
        let within = |f: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err((f.to_string(), format!("must be in [{lo}, {hi}], found {v}")))
            }
        };
        let robot = |f: &str, r: usize| {
            if r < robots {
                Ok(())
            } else {
                let message = format!("robot {} does not exist: the scene has {robots} (from 1)", r + 1);
                Err((f.to_string(), message))
            }
        };
        let group = |list: &[usize]| {
            if list.is_empty() {
                return Err(("robots".into(), "takes some robots, found 0".into()));
            }
            for (k, &r) in list.iter().enumerate() {
                robot("robots", r)?;
                if list[..k].contains(&r) {
                    return Err(("robots".into(), format!("robot {} is listed twice", r + 1)));
                }
            }
            Ok(())
        };
        match self {
            FaultKind::FrameDrops { probability, burst } => {
                within("probability", *probability, 0.0, 1.0)?;
                within("burst", *burst, 1.0, 1e4)
            }
            FaultKind::CameraBlackout => Ok(()),
            FaultKind::LightingDrift { gain } => within("gain", *gain, 0.01, 10.0),
            FaultKind::MissedDetections { probability } | FaultKind::NetworkLoss { probability } => {
                within("probability", *probability, 0.0, 1.0)
            }
            FaultKind::TrackerGhosts { probability, offset } => {
                within("probability", *probability, 0.0, 1.0)?;
                within("offset", *offset, 0.0, 100.0)
            }
            FaultKind::ColourSwap { robots } => group(robots),
            FaultKind::PositionNoise { sigma, heading_sigma } => {
                within("sigma", *sigma, 0.0, 10.0)?;
                within("heading_sigma", *heading_sigma, 0.0, 3.2)
            }
            FaultKind::NetworkDelay { delay, jitter } => {
                within("delay", *delay, 0.0, 2.0)?;
                within("jitter", *jitter, 0.0, 1.0)
            }
            FaultKind::NetworkPartition { robots } => group(robots),
            FaultKind::ServoStuck { robot: r, wheel } => {
                robot("robot", *r)?;
                match wheel {
                    Some(w) if *w >= 3 => Err((
                        "wheel".into(),
                        format!("wheel {} does not exist: wheels are 1, 2, 3", w + 1),
                    )),
                    _ => Ok(()),
                }
            }
            FaultKind::ServoDead { robot: r } | FaultKind::RobotRemoved { robot: r } => robot("robot", *r),
            FaultKind::LowFriction { area: a, mu } => {
                if !(a.iter().all(|v| v.is_finite()) && a[0] < a[2] && a[1] < a[3]) {
                    let message = format!("must be [x_min, y_min, x_max, y_max] with min < max, found {a:?}");
                    return Err(("area".into(), message));
                }
                within("mu", *mu, 0.0, 2.0)
            }
        }
    }
}

/// Validates `[[faults]]` of a scene with `robots` robots; `err(field, message)` makes the
/// located error (fields as `faults[2].probability`, counted from 1).
pub(super) fn validate<E>(
    tables: &[toml::Table],
    robots: usize,
    err: impl Fn(&str, String) -> E,
) -> Result<Vec<Fault>, E> {
    let mut out = Vec::with_capacity(tables.len());
    for (k, table) in tables.iter().enumerate() {
        let at = |(f, message): FieldError| err(&format!("faults[{}].{f}", k + 1), message);
        let kind = match table.get("kind") {
            Some(toml::Value::String(kind)) => kind.as_str(),
            _ => {
                let message = format!("say which fault: `kind` is one of {}", FaultKind::names().join(", "));
                return Err(at(("kind".into(), message)));
            }
        };
        let time = |f: &str| match table.get(f) {
            None => Ok(None),
            Some(toml::Value::Float(v)) => Ok(Some(*v)),
            Some(toml::Value::Integer(v)) => Ok(Some(*v as f64)),
            Some(_) => Err(at((f.into(), "must be a number of seconds".into()))),
        };
        let (start, end) = (time("start")?.unwrap_or(0.0), time("end")?);
        let fields = table
            .iter()
            .filter(|(f, _)| !matches!(f.as_str(), "kind" | "start" | "end"))
            .map(|(f, v)| (f.as_str(), v))
            .collect();
        let fault = FaultKind::read(kind, fields).and_then(|f| f.check(robots).map(|()| f));
        let fault = fault.map_err(at)?;
        if !(start.is_finite() && (0.0..=f64::MAX).contains(&start)) {
            return Err(at((
                "start".into(),
                format!("must be in [0, {}], found {start}", f64::MAX),
            )));
        }
        let end = match end {
            None => f64::INFINITY,
            Some(_) if matches!(fault, FaultKind::RobotRemoved { .. }) => {
                let message = "a removed robot does not come back: drop `end`";
                return Err(at(("end".into(), message.into())));
            }
            Some(e) if e.is_finite() && e > start => e,
            Some(e) => {
                return Err(at((
                    "end".into(),
                    format!("must be after start ({start} s), found {e}"),
                )));
            }
        };
        out.push(Fault {
            kind: fault,
            start,
            end,
        });
    }
    Ok(out)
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
                "faults[1].robots`: takes 2 robots, found 1",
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
                "faults[1].probabilty`: `network-loss` takes no `probabilty`; it takes: probability",
            ),
            (
                "kind = \"servo-dead\"\nrobot = 0",
                "faults[1].robot`: robots and wheels are numbered from 1",
            ),
            (
                "kind = \"servo-dead\"\nrobot = \"one\"",
                "faults[1].robot`: invalid type: string",
            ),
            (
                "kind = 3",
                "faults[1].kind`: say which fault: `kind` is one of frame-drops",
            ),
            (
                "kind = \"servo-dead\"\nrobot = 1\nstart = \"now\"",
                "faults[1].start`: must be a number",
            ),
            (
                "kind = \"network-partition\"\nrobots = [1, 1]",
                "faults[1].robots`: robot 1 is listed twice",
            ),
            (
                "kind = \"network-partition\"\nrobots = []",
                "takes some robots, found 0",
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

    /// Every kind has a name serde reads back to it, and the scene chapter's table lists it.
    #[test]
    fn every_kind_is_named_once_and_documented() {
        let names = super::FaultKind::names();
        assert_eq!(names.len(), 14);
        let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenes.md")).unwrap();
        for name in names {
            assert!(docs.contains(&format!("| `{name}` |")), "docs/scenes.md lacks `{name}`");
        }
        let s = parse(
            "[[faults]]\nkind = \"camera-blackout\"\n\
             [[faults]]\nkind = \"colour-swap\"\nrobots = [2, 1]\n\
             [[faults]]\nkind = \"low-friction\"\narea = [0, 0, 1, 1]\nmu = 0.2\n",
        )
        .unwrap();
        let read: Vec<String> = s.faults.iter().map(|f| f.name()).collect();
        assert_eq!(read, ["camera-blackout", "colour-swap", "low-friction"]);
        assert_eq!(s.faults[1].kind, super::FaultKind::ColourSwap { robots: [1, 0] });
        assert_eq!(s.faults[1].detail(), "robots 2 1");
    }
}
