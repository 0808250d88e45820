//! A random agent and the value-iteration policy driving `mogt/TransferModel-v0` and
//! `mogt/Transfer-v0` through the same `mogt_mdp::Policy` trait; prints mean lifts and
//! transfers per episode.
//!
//! Run: `cargo run --release --example transfer_policies [model_episodes] [physics_episodes]`
//! (defaults 2000 and 3).

use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result};
use mogt_envs::api::Env;
use mogt_envs::envs::transfer_model::DEFAULT_MODEL_JSON;
use mogt_envs::envs::{
    PhysicsEnvConfig, TransferConfig, TransferEnv, TransferModelConfig, TransferModelEnv,
    transfer_state_of,
};
use mogt_mdp::seed::splitmix64;
use mogt_mdp::{MogtMdp, Policy, SolveOptions, SolverKind, TablePolicy, TransferState, solve};

/// Uniformly random grasp types (a counter hashed by splitmix64, so `act` can take `&self`).
struct RandomPolicy {
    actions: usize,
    counter: AtomicU64,
}

impl Policy for RandomPolicy {
    fn name(&self) -> &str {
        "random"
    }
    fn act(&self, _state: &TransferState) -> mogt_mdp::Result<usize> {
        let c = self.counter.fetch_add(1, Ordering::Relaxed);
        Ok((splitmix64(c) % self.actions as u64) as usize)
    }
}

/// Mean (lifts, transfers, success rate) of `episodes` episodes of `env` under `policy`;
/// `map` turns the policy's action (a model action) into the env's action.
fn evaluate<E: Env<Obs = [f32; 3], Action = usize>>(
    env: &mut E,
    policy: &dyn Policy,
    map: &dyn Fn(usize) -> usize,
    episodes: u64,
    seed: u64,
) -> Result<(f64, f64, f64)> {
    let (mut lifts, mut transfers, mut wins) = (0.0, 0.0, 0.0);
    for ep in 0..episodes {
        let (mut obs, _) = env.reset(Some(seed + ep), None)?;
        loop {
            let a = map(policy.act(&transfer_state_of(&obs))?);
            let s = env.step(&a)?;
            obs = s.obs;
            if s.done() {
                lifts += s.info.get("lifts").unwrap_or(0.0);
                transfers += s.info.get("transfers").unwrap_or(0.0);
                wins += s.info.get("success").unwrap_or(0.0);
                break;
            }
        }
    }
    let n = episodes as f64;
    Ok((lifts / n, transfers / n, wins / n))
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let model_episodes: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(2000);
    let physics_episodes: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(3);

    let model = MogtMdp::from_json_str(DEFAULT_MODEL_JSON)?;
    let solution = solve(&model, SolverKind::Vi, &SolveOptions::default())?;
    let optimal = TablePolicy::optimal(&model, &solution);
    let random = RandomPolicy {
        actions: model.actions().len(),
        counter: AtomicU64::new(0),
    };

    println!(
        "mogt/TransferModel-v0 (built-in model, n = {}), {model_episodes} episodes",
        model.n()
    );
    let mut env = TransferModelEnv::new(TransferModelConfig::default())?;
    for p in [&random as &dyn Policy, &optimal] {
        let (l, t, s) = evaluate(&mut env, p, &|a| a, model_episodes, 1)?;
        println!(
            "  {:8} mean lifts {l:6.2}  mean transfers {t:6.2}  success {s:5.3}",
            p.name()
        );
    }

    // The physics env's actions are the grasp types of grasps.json (built-in default here);
    // the policy's model actions map onto them by name.
    let cfg = TransferConfig {
        physics: PhysicsEnvConfig::small(),
        target: 4,
        max_steps: 12,
        ..TransferConfig::default()
    };
    let mut env = TransferEnv::new(cfg)?;
    let names: Vec<String> = env.action_names().map(str::to_lowercase).collect();
    let to_env: Vec<usize> = model
        .actions()
        .iter()
        .map(|a| {
            names
                .iter()
                .position(|n| *n == a.name.to_lowercase())
                .with_context(|| format!("grasp type {} not in the env", a.name))
        })
        .collect::<Result<_>>()?;
    println!("mogt/Transfer-v0 (10 balls, n = 4), {physics_episodes} episodes");
    for p in [&random as &dyn Policy, &optimal] {
        let (l, t, s) = evaluate(&mut env, p, &|a| to_env[a], physics_episodes, 1)?;
        println!(
            "  {:8} mean lifts {l:6.2}  mean transfers {t:6.2}  success {s:5.3}",
            p.name()
        );
    }
    Ok(())
}
