//! The physics evaluation stage of `mogt reproduce` (Table III): Algorithm 1 on
//! `mogt/Transfer-v0` to the end, per (domain, routine) and approach, with the solved policies'
//! tables. Episode `i` of every cell of a domain has the same seed (`substream(seed, i)`), so
//! the approaches meet the same piles; records do not depend on the thread count.

use super::progress::bar;
use super::solve::SolvedPolicy;
use crate::error::Result;
use mogt_envs::envs::algorithm1::{EpisodeRecord, run_episode};
use mogt_envs::envs::{Algorithm1Summary, TransferConfig, TransferEnv};
use mogt_mdp::seed::substream;
use mogt_mdp::{Estimate, TablePolicy};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;
use std::time::Instant;

/// Which Table III cell a result is and what its episodes measured: the fields a physics
/// cell and a Table III row share (flattened into both, so their JSON is flat).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellOutcome {
    /// `mdp`, `naive`, `single_ideal` or `single_measured`.
    pub approach: String,
    /// `sfr` or `models`.
    pub routine: String,
    /// `sim` or `real`.
    pub domain: String,
    /// Physics episodes (0 for the ideal row, which is assumed, not run).
    pub episodes: u32,
    /// Lifts per episode, mean with its 95 % interval.
    pub lifts: Estimate,
    /// Transfers per episode.
    pub transfers: Estimate,
    /// Share of episodes that reached exactly the target (Wilson 95 %).
    pub success: Estimate,
}

/// One Table III cell measured in physics (`DIR/evaluate/<domain>_<routine>_<approach>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicsCell {
    /// The cell and its lifts, transfers and success.
    #[serde(flatten)]
    pub outcome: CellOutcome,
    /// Robot time per episode (physics steps x step length), s.
    pub robot_time_s: Estimate,
    /// Wall time per episode of this run on this machine, s (all workers together).
    pub wall_s_per_episode: f64,
    /// The aggregate of the records (end reasons, drops, shakes, repeated failures).
    pub summary: Algorithm1Summary,
    /// One record per episode.
    pub records: Vec<EpisodeRecord>,
}

/// The mean of `xs` with its 95 % normal interval.
#[must_use]
pub fn estimate(xs: impl Iterator<Item = f64>) -> Estimate {
    let (mut s, mut s2, mut n) = (0.0, 0.0, 0u64);
    for x in xs {
        s += x;
        s2 += x * x;
        n += 1;
    }
    Estimate::from_moments(s, s2, n)
}

/// Runs `episodes` episodes of `policy`'s table on envs of `cfg`, episode `i` seeded by
/// `substream(seed, i)`, with a progress bar labelled `label`.
///
/// # Errors
/// An invalid env config or a physics / policy error.
pub fn run_cell(
    cfg: &TransferConfig,
    policy: &SolvedPolicy,
    ids: (&str, &str),
    episodes: u32,
    seed: u64,
) -> Result<PhysicsCell> {
    let (domain, routine) = ids;
    let table = TablePolicy::linear(policy.approach.clone(), policy.table.clone());
    let label = format!("{domain} {routine} {}", policy.approach);
    let pb = bar(&label, u64::from(episodes), "episodes");
    let first = TransferEnv::new(cfg.clone())?;
    let pool = Mutex::new(vec![first]);
    let t0 = Instant::now();
    let records: Vec<EpisodeRecord> = (0..episodes)
        .into_par_iter()
        .map(|i| -> Result<EpisodeRecord> {
            let got = pool.lock().map_or(None, |mut v| v.pop());
            let mut env = match got {
                Some(e) => e,
                None => TransferEnv::new(cfg.clone())?,
            };
            let r = run_episode(&mut env, &table, i, substream(seed, u64::from(i)));
            if let Ok(mut v) = pool.lock() {
                v.push(env);
            }
            pb.inc(1);
            Ok(r?)
        })
        .collect::<Result<_>>()?;
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let n = records.len() as u64;
    let successes = records.iter().filter(|r| r.success).count() as u64;
    Ok(PhysicsCell {
        outcome: CellOutcome {
            approach: policy.approach.clone(),
            routine: routine.into(),
            domain: domain.into(),
            episodes,
            lifts: estimate(records.iter().map(|r| f64::from(r.lifts))),
            transfers: estimate(records.iter().map(|r| f64::from(r.transfers))),
            success: Estimate::wilson(successes, n),
        },
        robot_time_s: estimate(records.iter().map(|r| r.robot_time_s)),
        wall_s_per_episode: wall / f64::from(episodes.max(1)),
        summary: Algorithm1Summary::of(&records),
        records,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn estimate_is_the_sample_mean_inside_its_interval() {
        let e = estimate([1.0, 2.0, 3.0, 6.0].into_iter());
        assert!((e.mean - 3.0).abs() < 1e-12);
        assert!(e.ci_low < 3.0 && 3.0 < e.ci_high);
        let one = estimate([4.0].into_iter());
        assert!((one.mean - 4.0).abs() < 1e-12);
    }
}
