//! The shard of a Slurm job-array task, from the `SLURM_ARRAY_TASK_*` variables.
//!
//! Slurm gives every task of `sbatch --array=...` its `SLURM_ARRAY_TASK_ID` and the array's
//! `SLURM_ARRAY_TASK_MIN`, `_MAX`, `_STEP` and `_COUNT`. When the task ids are the arithmetic
//! progression MIN, MIN + STEP, …, MAX (`--array=A-B` or `--array=A-B:S`, with or without a `%`
//! throttle), task ID runs shard K = (ID − MIN) / STEP of N = COUNT. Anything else (a list such as
//! `--array=1,3,7`, whose ids have no common step) is refused: the ids would not say which shard
//! is which, and guessing could leave cases unrun. A one-task array whose id is not 0 is refused
//! too: it is almost always the rerun of one shard (`--array=7`), which needs `--shard 7/N`.

use anyhow::{bail, Context, Result};

use super::Shard;

/// The shard of this array task, reading the variables through `var` (`None`: not in an array).
pub fn shard_from_env(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>> {
    let num = |k: &str| -> Result<Option<usize>> {
        var(k)
            .map(|v| {
                v.trim()
                    .parse::<usize>()
                    .with_context(|| format!("{k}={v:?} is not a non-negative integer"))
            })
            .transpose()
    };
    let Some(id) = num("SLURM_ARRAY_TASK_ID")? else {
        return Ok(None);
    };
    let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
    let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
    let max = num("SLURM_ARRAY_TASK_MAX")?;
    if step == 0 {
        bail!("SLURM_ARRAY_TASK_STEP is 0; pass --shard K/N");
    }
    let count = match (num("SLURM_ARRAY_TASK_COUNT")?, max) {
        (Some(c), _) => c,
        (None, Some(max)) => max.saturating_sub(min) / step + 1,
        (None, None) => bail!(
            "SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor \
             SLURM_ARRAY_TASK_MAX is; pass --shard K/N"
        ),
    };
    let array = format!(
        "task {id} of an array of {count} task(s) with ids {min}..={}, step {step}",
        max.map_or_else(|| "?".to_owned(), |m| m.to_string())
    );
    // The last id of the progression MIN, MIN + STEP, ... with COUNT terms.
    let last = count
        .checked_sub(1)
        .and_then(|c| c.checked_mul(step))
        .and_then(|d| d.checked_add(min));
    let progression = last.is_some() && max.is_none_or(|m| last == Some(m));
    let offset = id.checked_sub(min).filter(|o| o % step == 0);
    let Some(offset) = offset.filter(|_| progression) else {
        bail!(
            "{array}: the ids are not the progression MIN, MIN + STEP, ..., MAX (a list such as \
             --array=1,3,7?), so they do not number the shards; use --array=A-B or A-B:S, or \
             pass --shard K/N"
        );
    };
    if count == 1 && id != 0 {
        bail!(
            "{array}: a one-task array would run the whole sweep; to rerun one shard pass \
             --shard {id}/N (N = the number of tasks of the original array)"
        );
    }
    let shard = Shard {
        index: offset / step,
        count,
    };
    shard
        .check()
        .with_context(|| format!("from the SLURM_ARRAY_TASK_* variables ({array})"))?;
    Ok(Some(shard))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shard for the variables `(name suffix, value)`.
    fn shard(vars: &[(&str, &str)]) -> Result<Option<Shard>> {
        shard_from_env(|k| {
            vars.iter()
                .find(|(s, _)| k == format!("SLURM_ARRAY_TASK_{s}"))
                .map(|(_, v)| (*v).to_owned())
        })
    }

    /// The variables Slurm sets for task `id` of `--array=min-max:step` (`count` tasks).
    fn task(id: usize, min: usize, max: usize, step: usize, count: usize) -> Result<Option<Shard>> {
        let (id, min, max) = (id.to_string(), min.to_string(), max.to_string());
        let (step, count) = (step.to_string(), count.to_string());
        shard(&[
            ("ID", &id),
            ("MIN", &min),
            ("MAX", &max),
            ("STEP", &step),
            ("COUNT", &count),
        ])
    }

    fn sh(index: usize, count: usize) -> Option<Shard> {
        Some(Shard { index, count })
    }

    #[test]
    fn outside_an_array_there_is_no_shard() {
        assert_eq!(shard(&[]).unwrap(), None);
        assert_eq!(shard(&[("COUNT", "4")]).unwrap(), None);
    }

    #[test]
    fn contiguous_arrays_number_the_shards_from_min() {
        // --array=0-3
        for id in 0..4 {
            assert_eq!(task(id, 0, 3, 1, 4).unwrap(), sh(id, 4));
        }
        // --array=1-3 (and without STEP, as older Slurm versions set it)
        assert_eq!(task(3, 1, 3, 1, 3).unwrap(), sh(2, 3));
        let v = [("ID", "3"), ("MIN", "1"), ("COUNT", "3")];
        assert_eq!(shard(&v).unwrap(), sh(2, 3));
        let v = [("ID", "3"), ("MIN", "1"), ("MAX", "3")];
        assert_eq!(shard(&v).unwrap(), sh(2, 3));
    }

    #[test]
    fn stepped_arrays_number_the_shards_by_step() {
        // --array=0-15:2 has the 8 ids 0, 2, ..., 14 (Slurm sets MAX = 14).
        let got: Vec<Option<Shard>> = (0..16)
            .step_by(2)
            .map(|id| task(id, 0, 14, 2, 8).unwrap())
            .collect();
        let want: Vec<Option<Shard>> = (0..8).map(|k| sh(k, 8)).collect();
        assert_eq!(got, want);
        // --array=10-16:3 has 10, 13, 16; without COUNT, N follows from MAX.
        assert_eq!(task(16, 10, 16, 3, 3).unwrap(), sh(2, 3));
        let v = [("ID", "13"), ("MIN", "10"), ("MAX", "16"), ("STEP", "3")];
        assert_eq!(shard(&v).unwrap(), sh(1, 3));
    }

    #[test]
    fn lists_that_are_not_progressions_are_refused() {
        // --array=1,3,7: 3 tasks, ids 1..=7. Slurm 22.05 reports STEP 1 for a list; no step but
        // 3 (the array 1-7:3 = 1,4,7) makes 1 + 2 STEP = 7.
        for step in [1, 2, 4] {
            for id in [1, 3, 7] {
                let e = task(id, 1, 7, step, 3).unwrap_err();
                assert!(format!("{e:#}").contains("--array=1,3,7"), "{e:#}");
            }
        }
        // An id off the step, or below MIN.
        assert!(task(3, 0, 14, 2, 8).is_err());
        assert!(task(0, 1, 3, 1, 3).is_err());
        // STEP 0 and a non-number.
        assert!(task(0, 0, 3, 0, 4).is_err());
        let e = shard(&[("ID", "x"), ("COUNT", "2")]).unwrap_err();
        assert!(
            format!("{e:#}").contains("SLURM_ARRAY_TASK_ID=\"x\""),
            "{e:#}"
        );
        // No COUNT and no MAX.
        assert!(shard(&[("ID", "0")]).is_err());
    }

    #[test]
    fn a_one_task_array_is_shard_0_of_1_only_for_id_0() {
        assert_eq!(task(0, 0, 0, 1, 1).unwrap(), sh(0, 1));
        // --array=7: the rerun of one shard needs --shard 7/N.
        let e = task(7, 7, 7, 1, 1).unwrap_err();
        assert!(format!("{e:#}").contains("--shard 7/N"), "{e:#}");
    }
}
