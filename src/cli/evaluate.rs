//! `mogt evaluate MODEL.json --policy optimal|naive|single|PATH|POLICY_DIR [--episodes N] [--seed S]`.

use super::common_args::SeedArg;
use anyhow::Context as _;
use mogt_mdp::{EvaluateOptions, MogtMdp, PolicyChoice};
use std::path::PathBuf;

/// Arguments of `mogt evaluate`.
#[derive(Debug, clap::Args)]
pub struct EvaluateArgs {
    /// MODEL.json.
    pub model: PathBuf,
    /// optimal, naive, single, the path of a policy file (e.g. a SOLUTION.json), or a
    /// POLICY_DIR of `mogt train-policy` (its greedy policy).
    #[arg(long)]
    pub policy: String,
    /// Monte Carlo episodes (0 skips the simulation).
    #[arg(long, default_value_t = 10_000)]
    pub episodes: u64,
    /// The root seed.
    #[command(flatten)]
    pub root: SeedArg,
}

/// Runs `mogt evaluate`: prints the exact statistics and the Monte Carlo check as JSON.
pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let text = super::solve::read_model_text(&args.model)?;
    let model = MogtMdp::from_json_str(&text)
        .with_context(|| format!("invalid model {}", args.model.display()))?;
    let opts = EvaluateOptions {
        episodes: args.episodes,
        seed: args.root.seed,
        ..EvaluateOptions::default()
    };
    let path = std::path::Path::new(&args.policy);
    let report = if mogt_policies::PolicyDir::is_policy_dir(path) {
        let learned = mogt_policies::LearnedPolicy::load(path)?;
        mogt_mdp::evaluate_policy(&model, &learned, &opts)
    } else {
        let choice: PolicyChoice = args.policy.parse()?;
        mogt_mdp::evaluate(&model, &choice, &opts)
    }
    .with_context(|| format!("evaluating policy `{}`", args.policy))?;
    emitln!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
