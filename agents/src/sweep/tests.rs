//! Sweep tests with a stand-in runner (tests only): resumption, thread count, sharding.

use std::path::Path;

use super::*;
use crate::error::Result;
use mogt_envs::grasp::{AngleRange, PreGraspGrid, SfrTrial, StopReason};
use mogt_envs::world::SensorFrame;
use mogt_mdp::seed::splitmix64;

/// A stand-in whose outcome and trace are a pure function of the pre-grasp and the seeds.
fn fake_runner() -> FnRunner<impl TrialFn> {
    FnRunner::new(|p, s, on_step| {
        let h = splitmix64(s.pile ^ s.routine);
        let steps = 3 + (h % 7) as u32;
        for k in 0..steps {
            let mut f = SensorFrame::default();
            f.joints[1] = p.f12 as f32 + 0.01 * k as f32;
            f.taxels[(h % 96) as usize] = (k as f32) * 0.5;
            f.strain[0] = -0.1 * k as f32;
            on_step(&f);
        }
        let mut end = p.joints();
        end[1] += (h % 100) as f64 * 1e-3;
        Ok(SfrTrial {
            held: (h >> 8) as usize % 5,
            spilled: 0,
            steps,
            ticks: steps + 1,
            stop: if h % 2 == 0 {
                StopReason::Stalled
            } else {
                StopReason::Completed
            },
            end_grasp: end,
            physics_steps: 0,
        })
    })
}

/// Default options with chunks of `chunk` trials.
fn chunked(chunk: usize) -> RunOptions<'static> {
    RunOptions {
        chunk,
        ..RunOptions::default()
    }
}

fn tiny() -> SweepConfig {
    SweepConfig {
        grid: PreGraspGrid {
            spread: AngleRange::new(0.0, 60.0, 60.0),
            f12: AngleRange::new(30.0, 36.0, 6.0),
            f3: AngleRange::new(0.0, 24.0, 12.0),
        },
        trials: 4,
        seed: 5,
        ..SweepConfig::default()
    }
}

fn files(dir: &Path, shard: Shard) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
    let f = SweepFiles::new(dir, shard);
    (
        std::fs::read(f.manifest).unwrap(),
        std::fs::read(f.trials).unwrap(),
        std::fs::read(f.traces).unwrap(),
    )
}

fn run_in(threads: usize, dir: &Path, shard: Shard, opts: &RunOptions<'_>) -> Result<RunSummary> {
    mogt_envs::threads::with_threads(Some(threads), || {
        run_sweep(dir, &tiny(), shard, &fake_runner(), opts)
    })
    .unwrap()
}

#[test]
fn interrupted_and_resumed_equals_uninterrupted() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let s = run_in(2, &a, Shard::WHOLE, &chunked(5)).unwrap();
    assert_eq!(
        s,
        RunSummary {
            total: 48,
            resumed: 0,
            done: 48
        }
    );
    // Stop after 7 trials, then simulate a kill in the middle of writing the next chunk.
    let opts = RunOptions {
        chunk: 5,
        max_new_trials: Some(7),
        ..RunOptions::default()
    };
    let s = run_in(2, &b, Shard::WHOLE, &opts).unwrap();
    assert_eq!((s.done, s.total, s.is_complete()), (7, 48, false));
    let f = SweepFiles::new(&b, Shard::WHOLE);
    let mut csv = std::fs::read(&f.trials).unwrap();
    csv.extend_from_slice(b"2,3,0.000,30.0");
    std::fs::write(&f.trials, csv).unwrap();
    let mut bin = std::fs::read(&f.traces).unwrap();
    bin.extend_from_slice(&[9; 37]);
    std::fs::write(&f.traces, bin).unwrap();
    let s = run_in(1, &b, Shard::WHOLE, &chunked(3)).unwrap();
    assert_eq!(s.resumed, 7);
    assert_eq!(files(&a, Shard::WHOLE), files(&b, Shard::WHOLE));
    // A finished sweep reruns as a no-op.
    assert_eq!(
        run_in(1, &b, Shard::WHOLE, &RunOptions::default())
            .unwrap()
            .resumed,
        48
    );
    assert_eq!(files(&a, Shard::WHOLE), files(&b, Shard::WHOLE));
}

#[test]
fn one_and_two_threads_write_identical_files() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_in(1, &a, Shard::WHOLE, &RunOptions::default()).unwrap();
    run_in(2, &b, Shard::WHOLE, &chunked(7)).unwrap();
    assert_eq!(files(&a, Shard::WHOLE), files(&b, Shard::WHOLE));
    let data = SweepData::load(&a).unwrap();
    assert!(data.is_complete());
    let r = &data.records[5];
    let tr = data.trace(r).unwrap();
    assert_eq!(tr.len(), r.steps as usize);
    assert!(
        (tr[1].joints[1] - (data.set.get(r.pregrasp_id).unwrap().f12 as f32 + 0.01)).abs() < 1e-4
    );
}

#[test]
fn three_shards_merged_equal_the_whole_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    run_in(2, &whole, Shard::WHOLE, &RunOptions::default()).unwrap();
    let mut dirs = Vec::new();
    for i in 0..3 {
        let d = tmp.path().join(format!("m{i}"));
        let s = run_in(
            1 + i as usize % 2,
            &d,
            Shard { index: i, count: 3 },
            &RunOptions::default(),
        )
        .unwrap();
        assert_eq!(s.total, 16);
        dirs.push(d);
    }
    let merged = tmp.path().join("merged");
    // An incomplete set of shards is refused.
    assert!(merge_shards(&dirs[..2], &merged).is_err());
    assert_eq!(merge_shards(&dirs, &merged).unwrap(), 48);
    assert_eq!(files(&whole, Shard::WHOLE), files(&merged, Shard::WHOLE));
}

#[test]
fn a_different_config_in_the_same_directory_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    run_in(1, tmp.path(), Shard::WHOLE, &RunOptions::default()).unwrap();
    let other = SweepConfig { seed: 6, ..tiny() };
    let e = run_sweep(
        tmp.path(),
        &other,
        Shard::WHOLE,
        &fake_runner(),
        &RunOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("seed"), "{e}");
}
