//! `mogt evaluate MODEL.json --policy optimal|naive|single|PATH [--episodes N] [--seed S]`.

use anyhow::Context as _;
use mogt_mdp::{EvaluateOptions, MogtMdp, PolicyChoice};
use std::path::PathBuf;

/// Arguments of `mogt evaluate`.
#[derive(Debug, clap::Args)]
pub struct EvaluateArgs {
    /// MODEL.json.
    pub model: PathBuf,
    /// optimal, naive, single, or the path of a policy file (e.g. a SOLUTION.json).
    #[arg(long)]
    pub policy: String,
    /// Monte Carlo episodes (0 skips the simulation).
    #[arg(long, default_value_t = 10_000)]
    pub episodes: u64,
    /// Root seed of the simulation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs `mogt evaluate`: prints the exact statistics and the Monte Carlo check as JSON.
pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let text = super::solve::read_model_text(&args.model)?;
    let model = MogtMdp::from_json_str(&text)
        .with_context(|| format!("invalid model {}", args.model.display()))?;
    let choice: PolicyChoice = args.policy.parse()?;
    let opts = EvaluateOptions {
        episodes: args.episodes,
        seed: args.seed,
        ..EvaluateOptions::default()
    };
    let report = mogt_mdp::evaluate(&model, &choice, &opts)
        .with_context(|| format!("evaluating policy `{}`", args.policy))?;
    emitln!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
