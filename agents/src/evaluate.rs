//! Re-evaluating a pre-grasp with many SFR trials (the 100-trial centroid evaluations and
//! Table I), in parallel, with results independent of the thread count.

use std::sync::Mutex;

use rayon::prelude::*;

use crate::error::Result;
use crate::sweep::TrialRunner;
use mogt_envs::grasp::{PreGrasp, SfrTrial, TrialSeeds};

/// Runs `trials` SFR trials from `pregrasp`, trial `i` seeded by
/// `TrialSeeds::derive(seed, pregrasp.key(), i)`; results in trial order.
///
/// # Errors
/// A failed trial.
pub fn evaluate<R: TrialRunner>(
    runner: &R,
    pregrasp: &PreGrasp,
    trials: u32,
    seed: u64,
) -> Result<Vec<SfrTrial>> {
    evaluate_from(runner, pregrasp, 0, trials, seed)
}

/// Like [`evaluate`] for trials `start .. start + trials`: more trials of the same stream, so
/// `evaluate(.., n, ..)` followed by `evaluate_from(.., n, m, ..)` equals `evaluate(.., n + m, ..)`.
///
/// # Errors
/// A failed trial.
pub fn evaluate_from<R: TrialRunner>(
    runner: &R,
    pregrasp: &PreGrasp,
    start: u32,
    trials: u32,
    seed: u64,
) -> Result<Vec<SfrTrial>> {
    with_workers(runner, start..start.saturating_add(trials), |w, i| {
        runner.run(
            w,
            pregrasp,
            TrialSeeds::derive(seed, pregrasp.key(), u64::from(i)),
            &mut |_| {},
        )
    })
}

/// Runs `f(worker, i)` for every `i` of `range` in parallel (rayon), reusing the runner's
/// workers (each holds a physics world: building one costs more than a trial).
fn with_workers<R: TrialRunner, T: Send>(
    runner: &R,
    range: std::ops::Range<u32>,
    f: impl Fn(&mut R::Worker, u32) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    let pool: Mutex<Vec<R::Worker>> = Mutex::new(Vec::new());
    range
        .into_par_iter()
        .map(|i| {
            let got = pool.lock().map_or(None, |mut v| v.pop());
            let mut w = match got {
                Some(w) => w,
                None => runner.worker()?,
            };
            let r = f(&mut w, i);
            if let Ok(mut v) = pool.lock() {
                v.push(w);
            }
            r
        })
        .collect()
}

/// Runs `trials` synergy trials from `pregrasp`, trial `i` on the pile of
/// `TrialSeeds::derive(seed, pregrasp.key(), i).pile`; `None` if the runner has no synergy
/// support.
///
/// # Errors
/// A failed trial.
pub fn evaluate_synergy<R: TrialRunner>(
    runner: &R,
    pregrasp: &PreGrasp,
    synergy: &mogt_envs::grasp::Synergy,
    trials: u32,
    seed: u64,
) -> Result<Option<Vec<SfrTrial>>> {
    let out = with_workers(runner, 0..trials, |w, i| {
        let pile = TrialSeeds::derive(seed, pregrasp.key(), u64::from(i)).pile;
        runner.run_synergy(w, pregrasp, synergy, pile)
    });
    Ok(out?.into_iter().collect())
}
