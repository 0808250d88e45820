//! The paper's Algorithm 1 run to the end in physics: a policy picks a grasp type from what the
//! robot knows (receiving-bin count, target, source-bin count), `mogt/Transfer-v0` grasps,
//! lifts, counts and transfers (or drops back), until the target is reached, the pile runs out
//! or the action budget ends. Episodes run in parallel; episode `i` is seeded by
//! `substream(seed, i)`, so the records are the same whatever the thread count.

use std::sync::Mutex;

use mogt_mdp::model::{GraspAction, MogtMdp};
use mogt_mdp::seed::substream;
use mogt_mdp::{Policy, TablePolicy, TransferState};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::transfer::{TransferConfig, TransferEnv};
use crate::api::{Env, EnvError, EnvResult};
use crate::grasp::{GraspRole, GraspTypes};

/// How an Algorithm 1 episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Exactly the target lies in the receiving bin.
    Target,
    /// More than the target reached the receiving bin (stray objects).
    Overfilled,
    /// Too few objects are left to reach the target.
    Exhausted,
    /// The action budget (`max_steps`) ran out first.
    Truncated,
}

/// One Algorithm 1 episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Episode index (its seed is `substream(seed, index)`).
    pub index: u32,
    /// Grasp-and-lift actions (every action lifts).
    pub lifts: u32,
    /// Actions that carried objects to the receiving bin.
    pub transfers: u32,
    /// Objects in the receiving bin at the end.
    pub transferred: u32,
    /// Whether exactly the target was reached.
    pub success: bool,
    /// Why the episode ended.
    pub reason: EndReason,
    /// Objects that fell out of the hand during a carry (back into the source bin).
    pub dropped: u32,
    /// Longest run of the same failed grasp (empty lifts of one grasp type planned within
    /// 1 cm of each other).
    pub max_repeated_failures: u32,
    /// Longest run of empty lifts (any grasp type and point).
    pub max_failed_in_a_row: u32,
    /// Shakes of the source bin the robot made.
    pub shakes: u32,
    /// Robot time of the episode (physics steps x step length), s.
    pub robot_time_s: f64,
}

/// The MOGT model of the grasp types as the physics env runs them (`grasps.json` order): each
/// type's synergy outcome distribution, or its SFR outcome where no synergy outcome was
/// measured (the built-in set), for the MDP's optimal policy and the naive one.
///
/// # Errors
/// A grasp type with neither outcome measured, or an invalid model.
pub fn synergy_model(types: &GraspTypes, target: u32) -> EnvResult<MogtMdp> {
    let mut actions = Vec::with_capacity(types.grasps.len());
    for g in &types.grasps {
        let outcome = [&g.synergy_outcome, &g.sfr_outcome]
            .into_iter()
            .find(|o| o.trials > 0)
            .ok_or_else(|| {
                EnvError::config(
                    "grasps",
                    format!("grasp type `{}` has no measured outcome", g.name),
                )
            })?;
        actions.push(GraspAction::new(g.name.clone(), outcome.probs.clone()));
    }
    crate::grasp::transitions::mogt_model(actions, target)
}

/// The naive policy by grasp roles (the paper's naive approach named by role): BEPG while at
/// least 4 objects remain, then the CPPG-k of the remainder k (the largest CPPG below it when
/// no CPPG-k exists).
///
/// # Errors
/// No BEPG or no CPPG in `types`.
pub fn role_policy(types: &GraspTypes, target: u32) -> EnvResult<TablePolicy> {
    let bepg = types
        .grasps
        .iter()
        .position(|g| g.role == GraspRole::Bepg)
        .ok_or_else(|| EnvError::config("grasps", "no grasp type has the bepg role"))?;
    let cppg = |k: u32| {
        (1..=k).rev().find_map(|j| {
            types
                .grasps
                .iter()
                .position(|g| g.role == GraspRole::Cppg { target: j })
        })
    };
    let table = (0..target)
        .map(|s| {
            let r = target - s;
            if r >= 4 {
                Ok(bepg)
            } else {
                cppg(r).ok_or_else(|| EnvError::config("grasps", "no grasp type has a cppg role"))
            }
        })
        .collect::<EnvResult<Vec<_>>>()?;
    Ok(TablePolicy::linear("naive_roles", table))
}

/// Runs `episodes` Algorithm 1 episodes of `policy` on `mogt/Transfer-v0` with `cfg`
/// (rayon over episodes; one env per worker thread). Records in episode order.
///
/// # Errors
/// An invalid config, a policy error or a physics error.
pub fn run_algorithm1(
    cfg: &TransferConfig,
    policy: &dyn Policy,
    episodes: u32,
    seed: u64,
) -> EnvResult<Vec<EpisodeRecord>> {
    // Validates the config once before spreading the work.
    let first = TransferEnv::new(cfg.clone())?;
    let pool = Mutex::new(vec![first]);
    (0..episodes)
        .into_par_iter()
        .map(|i| {
            let got = pool.lock().map_or(None, |mut v| v.pop());
            let mut env = match got {
                Some(e) => e,
                None => TransferEnv::new(cfg.clone())?,
            };
            let r = run_episode(&mut env, policy, i, substream(seed, u64::from(i)));
            if let Ok(mut v) = pool.lock() {
                v.push(env);
            }
            r
        })
        .collect()
}

/// One episode of Algorithm 1 on `env`, seeded by `seed`.
///
/// # Errors
/// A policy error or a physics error.
pub fn run_episode(
    env: &mut TransferEnv,
    policy: &dyn Policy,
    index: u32,
    seed: u64,
) -> EnvResult<EpisodeRecord> {
    let (mut obs, _) = env.reset(Some(seed), None)?;
    let s0 = env.world().total_steps();
    let target = env.target();
    let mut rec = EpisodeRecord {
        index,
        lifts: 0,
        transfers: 0,
        transferred: 0,
        success: false,
        reason: EndReason::Truncated,
        dropped: 0,
        max_repeated_failures: 0,
        max_failed_in_a_row: 0,
        shakes: 0,
        robot_time_s: 0.0,
    };
    loop {
        let state = TransferState {
            transferred: obs[0] as u32,
            target,
            source_left: obs[2] as u32,
        };
        let a = policy.act(&state)?;
        let step = env.step(&a)?;
        obs = step.obs;
        let get = |k: &str| step.info.get(k).unwrap_or(0.0) as u32;
        rec.lifts = get("lifts");
        rec.transfers = get("transfers");
        rec.dropped += get("dropped");
        rec.shakes += get("shaken");
        rec.max_repeated_failures = rec.max_repeated_failures.max(get("repeated_failures"));
        rec.max_failed_in_a_row = rec.max_failed_in_a_row.max(get("failed_in_a_row"));
        if step.done() {
            rec.transferred = env.world().counts().destination as u32;
            rec.success = get("success") == 1;
            rec.reason = if rec.success {
                EndReason::Target
            } else if rec.transferred > target {
                EndReason::Overfilled
            } else if get("exhausted") == 1 {
                EndReason::Exhausted
            } else {
                EndReason::Truncated
            };
            break;
        }
    }
    let steps = env.world().total_steps() - s0;
    rec.robot_time_s = steps as f64 * f64::from(env.world().dt());
    Ok(rec)
}

/// Summary of a batch of episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Algorithm1Summary {
    /// Episodes run.
    pub episodes: u32,
    /// Fraction that reached exactly the target.
    pub success_rate: f64,
    /// Mean lifts per episode.
    pub mean_lifts: f64,
    /// Mean transfers per episode.
    pub mean_transfers: f64,
    /// Most actions any episode took.
    pub max_actions: u32,
    /// Longest run of identical failed grasps in any episode.
    pub max_repeated_failures: u32,
    /// Longest run of empty lifts in any episode.
    pub max_failed_in_a_row: u32,
    /// Mean shakes of the source bin per episode.
    pub mean_shakes: f64,
    /// Mean objects dropped during carries per episode.
    pub mean_dropped: f64,
    /// Mean robot time per episode, s.
    pub mean_robot_time_s: f64,
    /// Episodes per end reason: [target, overfilled, exhausted, truncated].
    pub reasons: [u32; 4],
}

impl Algorithm1Summary {
    /// Summarises `records` (all zero for none).
    #[must_use]
    pub fn of(records: &[EpisodeRecord]) -> Self {
        let n = records.len().max(1) as f64;
        let mean = |f: &dyn Fn(&EpisodeRecord) -> f64| records.iter().map(f).sum::<f64>() / n;
        let mut reasons = [0u32; 4];
        for r in records {
            reasons[r.reason as usize] += 1;
        }
        Self {
            episodes: records.len() as u32,
            success_rate: mean(&|r| f64::from(u8::from(r.success))),
            mean_lifts: mean(&|r| f64::from(r.lifts)),
            mean_transfers: mean(&|r| f64::from(r.transfers)),
            max_actions: records.iter().map(|r| r.lifts).max().unwrap_or(0),
            max_repeated_failures: records
                .iter()
                .map(|r| r.max_repeated_failures)
                .max()
                .unwrap_or(0),
            max_failed_in_a_row: records
                .iter()
                .map(|r| r.max_failed_in_a_row)
                .max()
                .unwrap_or(0),
            mean_shakes: mean(&|r| f64::from(r.shakes)),
            mean_dropped: mean(&|r| f64::from(r.dropped)),
            mean_robot_time_s: mean(&|r| r.robot_time_s),
            reasons,
        }
    }
}
