//! `bearing sweep` under the variables of Slurm job arrays (`.ci/slurm-test` runs the same on a
//! real one-node cluster): a stepped array shards like `--shard`, a list that is not an arithmetic
//! progression and a one-task rerun without `--shard` are refused before anything runs.

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::read;

fn example() -> PathBuf {
    data("sweep_example.ron")
}

/// `bearing sweep` of the example into `out` as task `id` of an array with the given variables.
fn task(out: &Path, id: usize, min: usize, max: usize, step: usize, count: usize) -> Command {
    let mut c = bearing();
    c.args(["sweep", s(&example()), "-o", s(out), "-q"])
        .env("SLURM_ARRAY_TASK_ID", id.to_string())
        .env("SLURM_ARRAY_TASK_MIN", min.to_string())
        .env("SLURM_ARRAY_TASK_MAX", max.to_string())
        .env("SLURM_ARRAY_TASK_STEP", step.to_string())
        .env("SLURM_ARRAY_TASK_COUNT", count.to_string());
    c
}

#[test]
fn a_stepped_array_shards_and_merges_to_the_unsharded_table() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    ok(&["sweep", s(&example()), "-o", s(&whole), "-q"]);
    let reference = read(&whole.join("results.csv"));
    // --array=10-16:2: ids 10, 12, 14, 16 are shards 0..3 of 4.
    let shared = dir.path().join("stepped");
    for (k, id) in (10..=16).step_by(2).enumerate() {
        let (code, _, err) = run_cmd(&mut task(&shared, id, 10, 16, 2, 4));
        assert_eq!(code, 0, "{err}");
        let t = read(&shared.join(format!("results.shard-{k}-of-4.csv")));
        let ids: Vec<String> = read_csv(&t).1.iter().map(|r| r[0].clone()).collect();
        let want: Vec<String> = (k..8).step_by(4).map(|i| i.to_string()).collect();
        assert_eq!(ids, want, "task {id} is shard {k}/4");
    }
    ok(&["sweep", "merge", s(&shared), "-q"]);
    assert_eq!(read(&shared.join("results.csv")), reference);
}

#[test]
fn a_list_array_and_a_bare_one_task_rerun_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    // --array=1,3,7 (Slurm reports MIN 1, MAX 7, COUNT 3).
    let out = dir.path().join("list");
    for id in [1, 3, 7] {
        let (code, _, err) = run_cmd(&mut task(&out, id, 1, 7, 1, 3));
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("not the progression"), "{err}");
        assert!(err.contains("--shard K/N"), "{err}");
    }
    assert!(!out.exists(), "nothing written for a refused array");
    // --array=2 alone: shard 0 of 1 would be the whole sweep; --shard makes it the rerun.
    let out = dir.path().join("rerun");
    let (code, _, err) = run_cmd(&mut task(&out, 2, 2, 2, 1, 1));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--shard 2/N"), "{err}");
    assert!(!out.exists());
    let (code, _, err) = run_cmd(task(&out, 2, 2, 2, 1, 1).args(["--shard", "2/4"]));
    assert_eq!(code, 0, "{err}");
    assert!(out.join("results.shard-2-of-4.csv").exists());
}
