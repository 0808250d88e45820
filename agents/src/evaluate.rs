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
    let pool: Mutex<Vec<R::Worker>> = Mutex::new(Vec::new());
    (start..start.saturating_add(trials))
        .into_par_iter()
        .map(|i| {
            let got = pool.lock().map_or(None, |mut v| v.pop());
            let mut w = match got {
                Some(w) => w,
                None => runner.worker()?,
            };
            let r = runner.run(
                &mut w,
                pregrasp,
                TrialSeeds::derive(seed, pregrasp.key(), u64::from(i)),
                &mut |_| {},
            );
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
    let pool: Mutex<Vec<R::Worker>> = Mutex::new(Vec::new());
    let out: Result<Vec<Option<SfrTrial>>> = (0..trials)
        .into_par_iter()
        .map(|i| {
            let got = pool.lock().map_or(None, |mut v| v.pop());
            let mut w = match got {
                Some(w) => w,
                None => runner.worker()?,
            };
            let pile = TrialSeeds::derive(seed, pregrasp.key(), u64::from(i)).pile;
            let r = runner.run_synergy(&mut w, pregrasp, synergy, pile);
            if let Ok(mut v) = pool.lock() {
                v.push(w);
            }
            r
        })
        .collect();
    Ok(out?.into_iter().collect())
}
