//! One grasp type's synergy (as `mogt/Transfer-v0` runs it) on fresh piles under each aim
//! mode: the count held after the lift, as a pmf and mean, per aim (docs/algorithm1.md).
//!
//! `cargo run --release -p mogt-envs --example aim_compare -- [--grasps FILE] [--grasp bepg]
//!  [--trials 200] [--objects 30] [--domain sim|real] [--seed S]`

use anyhow::{Context, bail};
use mogt_envs::grasp::{GraspTypes, run_synergy_trial};
use mogt_envs::world::{AimMode, Domain, GraspWorld, SceneConfig};
use rayon::prelude::*;

fn main() -> anyhow::Result<()> {
    let (mut grasps, mut name, mut trials, mut objects, mut seed) =
        (None, "bepg".to_string(), 200u32, 30usize, 0u64);
    let mut domain = Domain::Sim;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().with_context(|| format!("{a} needs a value"));
        match a.as_str() {
            "--grasps" => grasps = Some(val()?),
            "--grasp" => name = val()?,
            "--trials" => trials = val()?.parse()?,
            "--objects" => objects = val()?.parse()?,
            "--domain" => domain = val()?.parse()?,
            "--seed" => seed = val()?.parse()?,
            o => bail!("unknown argument `{o}`"),
        }
    }
    let types = match &grasps {
        Some(p) => GraspTypes::load(std::path::Path::new(p))?,
        None => GraspTypes::default(),
    };
    let g = types
        .get(&name)
        .with_context(|| format!("no grasp type `{name}`"))?;
    let mut out = serde_json::Map::new();
    for aim in [AimMode::Depth, AimMode::Oracle] {
        let mut cfg = SceneConfig::default();
        cfg.pile.count = objects;
        // Every trial on its own freshly dropped pile.
        cfg.pile.cache_size = trials as usize;
        cfg.domain = domain;
        cfg.motion.aim = aim;
        let synergy = g.synergy(&cfg.hand)?;
        let pre = g.pre_grasp();
        let held: Vec<usize> = (0..trials)
            .into_par_iter()
            .map_init(
                || GraspWorld::new(cfg.clone(), seed),
                |w, t| -> anyhow::Result<usize> {
                    let w = w.as_mut().map_err(|e| anyhow::anyhow!("{e}"))?;
                    Ok(run_synergy_trial(w, &pre, &synergy, u64::from(t), &mut |_| {})?.held)
                },
            )
            .collect::<anyhow::Result<_>>()?;
        let max = held.iter().copied().max().unwrap_or(0);
        let mut counts = vec![0u32; max + 1];
        for &h in &held {
            counts[h] += 1;
        }
        let mean = held.iter().sum::<usize>() as f64 / f64::from(trials.max(1));
        out.insert(
            serde_json::to_value(aim)?
                .as_str()
                .unwrap_or("?")
                .to_string(),
            serde_json::json!({"mean": mean, "counts": counts, "trials": trials}),
        );
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&serde_json::json!({
            "grasp": name, "objects": objects, "seed": seed,
            "domain": if domain == Domain::Real { "real" } else { "sim" }, "aims": out,
        }))?
    );
    Ok(())
}
