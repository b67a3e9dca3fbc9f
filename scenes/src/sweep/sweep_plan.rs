//! The runs of a sweep: every combination of the axes' values, each repeated with derived
//! seeds, and the slice of them one shard runs.

use super::SweepAxis;
use omni_scene::SceneOverride;
use omni_twin::seed::SplitMix64;
use serde::Serialize;
use std::path::PathBuf;

/// What a sweep runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepPlan {
    /// The scene file.
    pub scene: PathBuf,
    /// Swept fields; the first varies slowest.
    #[serde(serialize_with = "axes_as_text")]
    pub axes: Vec<SweepAxis>,
    /// Runs per combination of values (>= 1), each with its own derived seed.
    pub runs: usize,
    /// Fidelity name, if not the scene's.
    pub fidelity: Option<String>,
    /// Simulated seconds, if not the scene's.
    pub duration: Option<f64>,
    /// Robots outside and their program, if any (each run then in lockstep).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outside: Option<crate::lab::outside_controllers::OutsidePlan>,
}

fn axes_as_text<S: serde::Serializer>(axes: &[SweepAxis], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(axes.len()))?;
    for a in axes {
        let values: Vec<String> = a.values.iter().map(omni_scene::scene_override::inline).collect();
        seq.serialize_element(&(&a.field, values))?;
    }
    seq.end()
}

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedRun {
    /// Position in the whole sweep, from 0.
    pub index: usize,
    /// Folder name under `runs/`: `p<point>-r<repeat>`.
    pub id: String,
    /// Which combination of values, from 0.
    pub point: usize,
    /// Which repeat of it, from 0.
    pub repeat: usize,
    /// `--set` changes of this run, one per axis.
    pub overrides: Vec<SceneOverride>,
}

/// The slice `index` of `count` (from 1) of a sweep: every `count`-th run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1..=count.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `i/N` with 1 <= i <= N.
    pub fn parse(s: &str) -> Result<Self, String> {
        let parsed = s
            .split_once('/')
            .and_then(|(i, n)| Some((i.trim().parse::<usize>().ok()?, n.trim().parse::<usize>().ok()?)));
        match parsed {
            Some((index, count)) if index >= 1 && index <= count => Ok(Self { index, count }),
            _ => Err(format!(
                "--shard `{s}`: expected i/N with 1 <= i <= N, e.g. 1/4 (a cluster array job passes its task id as i)"
            )),
        }
    }

    /// Whether run `index` (from 0) is this shard's.
    pub fn owns(&self, index: usize) -> bool {
        index % self.count == self.index - 1
    }
}

/// Seed of repeat `repeat` of a scene seeded `base`: the same at every combination of
/// values (common random numbers, so that points differ by their values, not their luck).
pub fn derived_seed(base: u64, repeat: usize) -> u64 {
    SplitMix64::new(base ^ (repeat as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03)).next_u64()
}

impl SweepPlan {
    /// Number of combinations of values (1 without axes).
    pub fn points(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Every run, in order: points (first axis slowest), each repeated `runs` times.
    pub fn all_runs(&self) -> Vec<PlannedRun> {
        let (points, runs) = (self.points(), self.runs.max(1));
        let (pw, rw) = (digits(points), digits(runs));
        let mut out = Vec::with_capacity(points * runs);
        for point in 0..points {
            let mut rest = point;
            let mut overrides = vec![None; self.axes.len()];
            for (k, a) in self.axes.iter().enumerate().rev() {
                let n = a.values.len();
                // `field+=values` appends each value (one more fault, say) instead.
                let (field, append) = match a.field.strip_suffix('+') {
                    Some(f) => (f.to_string(), true),
                    None => (a.field.clone(), false),
                };
                overrides[k] = Some(SceneOverride {
                    field,
                    value: a.values[rest % n].clone(),
                    append,
                    given_as_fault: false,
                });
                rest /= n;
            }
            let overrides: Vec<SceneOverride> = overrides.into_iter().flatten().collect();
            for repeat in 0..runs {
                out.push(PlannedRun {
                    index: out.len(),
                    id: format!("p{point:0pw$}-r{repeat:0rw$}"),
                    point,
                    repeat,
                    overrides: overrides.clone(),
                });
            }
        }
        out
    }
}

fn digits(n: usize) -> usize {
    n.saturating_sub(1).max(1).to_string().len()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(axes: &[&str], runs: usize) -> SweepPlan {
        SweepPlan {
            scene: "s.toml".into(),
            axes: axes.iter().map(|a| SweepAxis::parse(a).unwrap()).collect(),
            runs,
            fidelity: None,
            duration: None,
            outside: None,
        }
    }

    #[test]
    fn grid_order_ids_and_shards_cover_every_run_once() {
        let p = plan(&["a=1,2,3", "b.c=10,20"], 2);
        let runs = p.all_runs();
        assert_eq!(runs.len(), 12);
        assert_eq!(runs[0].id, "p0-r0");
        assert_eq!(runs[3].overrides[0].to_string(), "--set a=1");
        assert_eq!(runs[3].overrides[1].to_string(), "--set b.c=20");
        assert_eq!(runs[11].overrides[0].to_string(), "--set a=3");
        let shards: Vec<Shard> = (1..=5).map(|i| Shard::parse(&format!("{i}/5")).unwrap()).collect();
        for r in &runs {
            assert_eq!(shards.iter().filter(|s| s.owns(r.index)).count(), 1);
        }
        assert!(Shard::parse("0/3").is_err() && Shard::parse("4/3").is_err() && Shard::parse("x").is_err());
    }

    #[test]
    fn repeats_get_distinct_seeds_that_do_not_depend_on_the_point() {
        let s: Vec<u64> = (0..100).map(|r| derived_seed(7, r)).collect();
        let mut d = s.clone();
        d.sort_unstable();
        d.dedup();
        assert_eq!(d.len(), 100);
        assert_ne!(derived_seed(8, 0), s[0]);
    }
}
