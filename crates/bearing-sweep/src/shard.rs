//! Which part of a sweep's grid a process runs: [`Shard`] K of N owns the cases i with
//! i % N == K, from `K/N` ([`Shard::parse`]) or from a Slurm job array's variables
//! ([`Shard::from_slurm_env`]), and names its table and records manifest.
//!
//! Slurm gives every task of `sbatch --array=...` its `SLURM_ARRAY_TASK_ID` and the array's
//! `SLURM_ARRAY_TASK_MIN`, `_MAX`, `_STEP` and `_COUNT`. When the task ids are the arithmetic
//! progression MIN, MIN + STEP, …, MAX (`--array=A-B` or `--array=A-B:S`, with or without a `%`
//! throttle), task ID runs shard K = (ID − MIN) / STEP of N = COUNT. Anything else (a list such as
//! `--array=1,3,7`, whose ids have no common step) is refused: the ids would not say which shard
//! is which, and guessing could leave cases unrun. A one-task array whose id is not 0 is refused
//! too: it is almost always the rerun of one shard (`--array=7`), which needs `--shard 7/N`.
//!
//! ```
//! use bearing_sweep::shard::Shard;
//! let s = Shard::parse("1/3")?;
//! assert!(s.owns(4) && !s.owns(5));
//! assert_eq!(s.table_stem(), "results.shard-1-of-3");
//! let env = |k: &str| match k {
//!     "SLURM_ARRAY_TASK_ID" => Some("6".to_owned()),
//!     "SLURM_ARRAY_TASK_MIN" => Some("2".to_owned()),
//!     "SLURM_ARRAY_TASK_STEP" => Some("2".to_owned()),
//!     "SLURM_ARRAY_TASK_COUNT" => Some("4".to_owned()),
//!     _ => None,
//! };
//! assert_eq!(Shard::from_slurm_env(env)?, Some(Shard { index: 2, count: 4 }));
//! # Ok::<(), bearing_sweep::shard::ShardError>(())
//! ```

use serde::{Deserialize, Serialize};

/// Which part of the grid a process runs: cases i with i % count == index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, 0-based.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

/// A shard that cannot be: a `K/N` that does not parse or is out of range, or Slurm variables
/// that do not number the shards. Each names the value or variable at fault.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not of the form `K/N`.
    #[error("expected K/N, e.g. 0/4 (K is 0-based)")]
    NotKOverN,
    /// K is not a number.
    #[error("K is not a non-negative integer")]
    Index,
    /// N is not a number.
    #[error("N is not a positive integer")]
    Count,
    /// N = 0.
    #[error("the number of shards N must be at least 1")]
    NoShards,
    /// K ≥ N.
    #[error("shard index K = {index} must be below N = {count} (K is 0-based)")]
    IndexBeyondCount {
        /// K.
        index: usize,
        /// N.
        count: usize,
    },
    /// A `SLURM_ARRAY_TASK_*` variable is not a number.
    #[error("{variable}={value:?} is not a non-negative integer")]
    SlurmNumber {
        /// The variable.
        variable: &'static str,
        /// Its value.
        value: String,
    },
    /// `SLURM_ARRAY_TASK_STEP` is 0.
    #[error("SLURM_ARRAY_TASK_STEP is 0; pass --shard K/N")]
    SlurmZeroStep,
    /// Neither the count nor the last id of the array is known.
    #[error(
        "SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX \
         is; pass --shard K/N"
    )]
    SlurmNoCount,
    /// The task ids are not an arithmetic progression (or this id is not one of its terms).
    #[error(
        "{array}: the ids are not the progression MIN, MIN + STEP, ..., MAX (a list such as \
         --array=1,3,7?), so they do not number the shards; use --array=A-B or A-B:S, or pass \
         --shard K/N"
    )]
    SlurmNotProgression {
        /// The array as the variables describe it.
        array: String,
    },
    /// A one-task array whose id is not 0.
    #[error(
        "{array}: a one-task array would run the whole sweep; to rerun one shard pass --shard \
         {id}/N (N = the number of tasks of the original array)"
    )]
    SlurmOneTask {
        /// The array as the variables describe it.
        array: String,
        /// The task id.
        id: usize,
    },
    /// The variables give a shard out of range.
    #[error("from the SLURM_ARRAY_TASK_* variables ({array}): {source}")]
    SlurmShard {
        /// The array as the variables describe it.
        array: String,
        /// What is wrong with the shard.
        source: Box<ShardError>,
    },
}

impl Shard {
    /// The whole grid: shard 0 of 1.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `K/N` (K 0-based, below N).
    pub fn parse(s: &str) -> Result<Shard, ShardError> {
        let (k, n) = s.split_once('/').ok_or(ShardError::NotKOverN)?;
        let index: usize = k.trim().parse().map_err(|_| ShardError::Index)?;
        let count: usize = n.trim().parse().map_err(|_| ShardError::Count)?;
        let shard = Shard { index, count };
        shard.check()?;
        Ok(shard)
    }

    /// Checks N ≥ 1 and K < N.
    pub fn check(&self) -> Result<(), ShardError> {
        if self.count == 0 {
            return Err(ShardError::NoShards);
        }
        if self.index >= self.count {
            return Err(ShardError::IndexBeyondCount {
                index: self.index,
                count: self.count,
            });
        }
        Ok(())
    }

    /// Does this shard run case `id`?
    pub fn owns(&self, id: usize) -> bool {
        id % self.count == self.index
    }

    /// File stem of this shard's table: `results` or `results.shard-K-of-N`.
    pub fn table_stem(&self) -> String {
        if self.count == 1 {
            "results".to_owned()
        } else {
            format!("results.shard-{}-of-{}", self.index, self.count)
        }
    }

    /// The shard of this Slurm array task, reading the variables through `var` (`None`: not in
    /// an array); the rules are the module's.
    pub fn from_slurm_env(
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<Option<Shard>, ShardError> {
        let num = |k: &'static str| -> Result<Option<usize>, ShardError> {
            var(k)
                .map(|v| {
                    v.trim()
                        .parse::<usize>()
                        .map_err(|_| ShardError::SlurmNumber {
                            variable: k,
                            value: v.clone(),
                        })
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
            return Err(ShardError::SlurmZeroStep);
        }
        let count = match (num("SLURM_ARRAY_TASK_COUNT")?, max) {
            (Some(c), _) => c,
            (None, Some(max)) => max.saturating_sub(min) / step + 1,
            (None, None) => return Err(ShardError::SlurmNoCount),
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
            return Err(ShardError::SlurmNotProgression { array });
        };
        if count == 1 && id != 0 {
            return Err(ShardError::SlurmOneTask { array, id });
        }
        let shard = Shard {
            index: offset / step,
            count,
        };
        shard.check().map_err(|e| ShardError::SlurmShard {
            array,
            source: Box::new(e),
        })?;
        Ok(Some(shard))
    }
}

/// File name of the records manifest of the table `stem`: `manifest.ron` for `results`,
/// `manifest.shard-K-of-N.ron` for `results.shard-K-of-N`.
pub fn manifest_name(stem: &str) -> String {
    match stem.strip_prefix("results") {
        Some(rest) => format!("manifest{rest}.ron"),
        None => format!("manifest.{stem}.ron"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shard for the variables `(name suffix, value)`.
    fn shard(vars: &[(&str, &str)]) -> Result<Option<Shard>, ShardError> {
        Shard::from_slurm_env(|k| {
            vars.iter()
                .find(|(s, _)| k == format!("SLURM_ARRAY_TASK_{s}"))
                .map(|(_, v)| (*v).to_owned())
        })
    }

    /// The variables Slurm sets for task `id` of `--array=min-max:step` (`count` tasks).
    fn task(
        id: usize,
        min: usize,
        max: usize,
        step: usize,
        count: usize,
    ) -> Result<Option<Shard>, ShardError> {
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
    fn manifest_names_follow_the_table_stem() {
        assert_eq!(manifest_name("results"), "manifest.ron");
        let stem = Shard { index: 2, count: 4 }.table_stem();
        assert_eq!(manifest_name(&stem), "manifest.shard-2-of-4.ron");
    }

    #[test]
    fn shard_parsing() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        assert!(Shard::parse("3/3").is_err());
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("x").is_err());
        let e = Shard::parse("3/3").unwrap_err().to_string();
        assert!(e.contains("K = 3 must be below N = 3"), "{e}");
        let s = Shard { index: 1, count: 3 };
        let owned: Vec<usize> = (0..8).filter(|&i| s.owns(i)).collect();
        assert_eq!(owned, vec![1, 4, 7]);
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
