//! Algorithm 1 in physics (`mogt/Transfer-v0`), many seeded episodes in parallel, and its
//! summary as JSON: the acceptance measurement of docs/algorithm1.md.
//!
//! `cargo run --release -p mogt-envs --example algorithm1 -- [--grasps FILE]
//!  [--policy naive|roles|optimal] [--domain sim|real] [--aim depth|oracle] [--episodes N]
//!  [--target N] [--max-steps N] [--seed S] [--threads T] [--records] [--no-retry]
//!  [--squeeze-carry]`

use std::time::Instant;

use anyhow::{Context, bail};
use mogt_envs::envs::{
    Algorithm1Summary, TransferConfig, algorithm1::EpisodeRecord, role_policy, run_algorithm1,
    synergy_model,
};
use mogt_envs::grasp::GraspTypes;
use mogt_envs::world::{AimMode, Domain};
use mogt_mdp::{NaivePolicy, Policy, TablePolicy};

fn main() -> anyhow::Result<()> {
    let mut cfg = TransferConfig {
        max_steps: 30,
        ..TransferConfig::default()
    };
    let (mut policy_name, mut episodes, mut seed, mut threads) = ("naive".to_string(), 20, 0, 0);
    let mut records = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().with_context(|| format!("{a} needs a value"));
        match a.as_str() {
            "--grasps" => cfg.physics.grasps_path = Some(val()?),
            "--policy" => policy_name = val()?,
            "--domain" => cfg.physics.scene.domain = val()?.parse()?,
            "--aim" => {
                cfg.physics.scene.motion.aim = match val()?.as_str() {
                    "depth" => AimMode::Depth,
                    "oracle" => AimMode::Oracle,
                    "densest" => AimMode::Densest,
                    o => bail!("--aim: unknown `{o}`"),
                }
            }
            "--episodes" => episodes = val()?.parse()?,
            "--target" => cfg.target = val()?.parse()?,
            "--max-steps" => cfg.max_steps = val()?.parse()?,
            "--seed" => seed = val()?.parse()?,
            "--threads" => threads = val()?.parse()?,
            "--records" => records = true,
            "--squeeze-carry" => cfg.physics.scene.motion.hold_while_carrying = false,
            "--no-retry" => {
                cfg.physics.scene.motion.retry.memory = 0;
                cfg.physics.scene.motion.retry.shake_after = 0;
            }
            o => bail!("unknown argument `{o}`"),
        }
    }
    let types = match &cfg.physics.grasps_path {
        Some(p) => GraspTypes::load(std::path::Path::new(p))?,
        None => GraspTypes::default(),
    };
    let model = synergy_model(&types, cfg.target)?;
    let policy: Box<dyn Policy> = match policy_name.as_str() {
        "naive" => Box::new(NaivePolicy::new(model.actions())?),
        "roles" => Box::new(role_policy(&types, cfg.target)?),
        "optimal" => {
            let sol = mogt_mdp::solve::exact(&model)?;
            Box::new(TablePolicy::optimal(&model, &sol))
        }
        o => bail!("--policy: unknown `{o}`"),
    };
    if let Ok(ep) = std::env::var("MOGT_TRACE") {
        return trace(&cfg, policy.as_ref(), ep.parse()?, seed);
    }
    let t0 = Instant::now();
    let (recs, workers) = mogt_envs::threads::with_threads(Some(threads), || {
        (
            run_algorithm1(&cfg, policy.as_ref(), episodes, seed),
            rayon::current_num_threads(),
        )
    })?;
    let recs: Vec<EpisodeRecord> = recs?;
    let wall = t0.elapsed().as_secs_f64();
    if records {
        for r in &recs {
            println!("{}", serde_json::to_string(r)?);
        }
    }
    let s = Algorithm1Summary::of(&recs);
    let actions: u32 = recs.iter().map(|r| r.lifts).sum();
    let out = serde_json::json!({
        "policy": policy_name,
        "domain": if cfg.physics.scene.domain == Domain::Real { "real" } else { "sim" },
        "aim": cfg.physics.scene.motion.aim,
        "target": cfg.target,
        "objects": cfg.physics.scene.pile.count,
        "seed": seed,
        "threads": workers,
        "summary": s,
        "wall_s": wall,
        "episodes_per_s": f64::from(episodes) / wall,
        "actions_per_s": f64::from(actions) / wall,
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// Prints every step of episode `ep` (`MOGT_TRACE=EP`): action, info, observation.
fn trace(cfg: &TransferConfig, policy: &dyn Policy, ep: u64, seed: u64) -> anyhow::Result<()> {
    use mogt_envs::api::Env;
    let mut env = mogt_envs::envs::TransferEnv::new(cfg.clone())?;
    let (mut obs, _) = env.reset(Some(mogt_mdp::seed::substream(seed, ep)), None)?;
    loop {
        let state = mogt_mdp::TransferState {
            transferred: obs[0] as u32,
            target: cfg.target,
            source_left: obs[2] as u32,
        };
        let a = policy.act(&state)?;
        let st = env.step(&a)?;
        let info: Vec<String> = st.info.iter().map(|(k, v)| format!("{k}={v}")).collect();
        println!("a={a} obs={:?} {}", st.obs, info.join(" "));
        obs = st.obs;
        if st.done() {
            return Ok(());
        }
    }
}
