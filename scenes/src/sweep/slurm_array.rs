//! A sweep shard and its thread count from a Slurm array job's environment:
//! `SLURM_ARRAY_TASK_ID` within `SLURM_ARRAY_TASK_MIN..=MAX` (by `SLURM_ARRAY_TASK_STEP`)
//! is the shard, `SLURM_ARRAY_TASK_COUNT` the number of shards, `SLURM_CPUS_PER_TASK`
//! the jobs. Only a range array (`--array=MIN-MAX[:STEP]`) maps onto shards.

use super::Shard;

/// The shard of the array task the environment `var` describes; `Ok(None)` outside an
/// array job, an error naming the variables when they do not make one shard of a range.
pub fn shard_from(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>, String> {
    let Some(id) = var("SLURM_ARRAY_TASK_ID") else {
        return Ok(None);
    };
    let number = |name: &str| -> Result<Option<usize>, String> {
        var(name)
            .map(|v| {
                v.trim()
                    .parse::<usize>()
                    .map_err(|_| format!("{name}=`{v}` is not a whole number: is this a Slurm array job?"))
            })
            .transpose()
    };
    let id = id
        .trim()
        .parse::<usize>()
        .map_err(|_| format!("SLURM_ARRAY_TASK_ID=`{id}` is not a whole number: is this a Slurm array job?"))?;
    let (min, max) = match (number("SLURM_ARRAY_TASK_MIN")?, number("SLURM_ARRAY_TASK_MAX")?) {
        (Some(min), Some(max)) => (min, max),
        _ => {
            return Err(
                "SLURM_ARRAY_TASK_ID is set without SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_MAX: \
                 run the sweep as an array job (sbatch --array=MIN-MAX), or give --shard i/N"
                    .into(),
            );
        }
    };
    let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
    if step == 0 || min > max || id < min || id > max || (id - min) % step != 0 {
        return Err(format!(
            "SLURM_ARRAY_TASK_ID={id} is not a task of the array {min}-{max}:{step} \
             (SLURM_ARRAY_TASK_MIN, _MAX, _STEP): the variables disagree"
        ));
    }
    let span = (max - min) / step + 1;
    if let Some(count) = number("SLURM_ARRAY_TASK_COUNT")?
        && count != span
    {
        return Err(format!(
            "SLURM_ARRAY_TASK_COUNT={count} but {min}-{max}:{step} holds {span} tasks: the array is a list, not \
             a range; submit it as --array={min}-{max} (or give --shard i/N yourself)"
        ));
    }
    Ok(Some(Shard {
        index: (id - min) / step + 1,
        count: span,
    }))
}

/// The threads a task was given, `SLURM_CPUS_PER_TASK`; `Ok(None)` when unset.
pub fn jobs_from(var: impl Fn(&str) -> Option<String>) -> Result<Option<usize>, String> {
    var("SLURM_CPUS_PER_TASK")
        .map(|v| match v.trim().parse::<usize>() {
            Ok(n) if n >= 1 => Ok(n),
            _ => Err(format!(
                "SLURM_CPUS_PER_TASK=`{v}` is not a number of CPUs (1 or more): give --jobs N"
            )),
        })
        .transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| vars.iter().find(|(k, _)| *k == name).map(|(_, v)| v.to_string())
    }

    #[test]
    fn array_tasks_of_a_range_are_shards_from_one() {
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "15"),
            ("SLURM_ARRAY_TASK_COUNT", "16"),
        ];
        assert_eq!(shard_from(env(&vars)), Ok(Some(Shard { index: 1, count: 16 })));
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "9"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "5"),
        ];
        assert_eq!(shard_from(env(&vars)), Ok(Some(Shard { index: 4, count: 5 })));
        assert_eq!(shard_from(env(&[])), Ok(None), "not an array job");
    }

    #[test]
    fn inconsistent_variables_say_which_disagree() {
        let cases: [(&[(&str, &str)], &str); 5] = [
            (&[("SLURM_ARRAY_TASK_ID", "3")], "without SLURM_ARRAY_TASK_MIN"),
            (
                &[
                    ("SLURM_ARRAY_TASK_ID", "x"),
                    ("SLURM_ARRAY_TASK_MIN", "0"),
                    ("SLURM_ARRAY_TASK_MAX", "3"),
                ],
                "`x` is not a whole number",
            ),
            (
                &[
                    ("SLURM_ARRAY_TASK_ID", "4"),
                    ("SLURM_ARRAY_TASK_MIN", "0"),
                    ("SLURM_ARRAY_TASK_MAX", "3"),
                ],
                "is not a task of the array 0-3:1",
            ),
            (
                &[
                    ("SLURM_ARRAY_TASK_ID", "2"),
                    ("SLURM_ARRAY_TASK_MIN", "1"),
                    ("SLURM_ARRAY_TASK_MAX", "5"),
                    ("SLURM_ARRAY_TASK_STEP", "2"),
                ],
                "is not a task of the array 1-5:2",
            ),
            (
                &[
                    ("SLURM_ARRAY_TASK_ID", "3"),
                    ("SLURM_ARRAY_TASK_MIN", "1"),
                    ("SLURM_ARRAY_TASK_MAX", "5"),
                    ("SLURM_ARRAY_TASK_COUNT", "3"),
                ],
                "the array is a list, not a range",
            ),
        ];
        for (vars, says) in cases {
            let err = shard_from(env(vars)).unwrap_err();
            assert!(err.contains(says), "{vars:?}: {err}");
        }
    }

    #[test]
    fn cpus_per_task_are_the_jobs() {
        assert_eq!(jobs_from(env(&[("SLURM_CPUS_PER_TASK", "4")])), Ok(Some(4)));
        assert_eq!(jobs_from(env(&[])), Ok(None));
        for bad in ["0", "two", "-1"] {
            let err = jobs_from(env(&[("SLURM_CPUS_PER_TASK", bad)])).unwrap_err();
            assert!(err.contains("give --jobs"), "{err}");
        }
    }
}
