//! `mogt grasp --lift routine_end|voting [--models DIR] [--grasps grasps.json] [--type NAME]
//! [--target 1|2|3|at_least_2] [--consecutive N] [--max-regrasps R]`: trials of one grasp
//! type's synergy under a lift rule (`mogt_envs::envs::Lifter`, the code `mogt/Transfer-v0`
//! runs), with the share of lifts that hold the target count and its 95 % interval, mean
//! re-grasps and ticks, and the wall time per trial (docs/estimators.md, "Voting lift rule").

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use mogt_envs::envs::{LiftRule, Lifter};
use mogt_envs::grasp::GraspTypes;
use mogt_envs::grasp::voting::{TargetName, VoteTarget};
use serde::Serialize;

use super::grasp::{GraspArgs, TrialSetup, histogram, world_of};

/// The lift-rule flags of `mogt grasp`.
#[derive(Debug, clap::Args)]
pub struct RuleArgs {
    /// Lift decision: `close` (close to stop, then lift: the pre-grasp flags' trials),
    /// `routine_end` (the grasp type's synergy, lift when it ends) or `voting` (the synergy,
    /// lift when the estimators vote; needs --models).
    #[arg(long, default_value = "close")]
    pub lift: String,
    /// Models directory of `mogt train` (for `--lift voting`).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// grasps.json of `mogt select` [default: the built-in grasp types].
    #[arg(long)]
    pub grasps: Option<PathBuf>,
    /// The grasp type whose pre-grasp and synergy run (with --lift routine_end|voting).
    #[arg(long = "type", default_value = "cppg1")]
    pub grasp_type: String,
    /// Vote target: 1, 2, 3 or at_least_2 [default: k for a CPPG-k type, else at_least_2].
    #[arg(long)]
    pub target: Option<String>,
    /// Consecutive non-zero steps the vote needs.
    #[arg(long, default_value_t = 3)]
    pub consecutive: u32,
    /// Re-grasps before lifting regardless.
    #[arg(long, default_value_t = 2)]
    pub max_regrasps: u32,
    /// Where a voting re-grasp happens: relocate (withdraw and aim elsewhere) or in_place.
    #[arg(long, default_value = "relocate")]
    pub regrasp: String,
    /// When a vote that holds lifts: start (as soon as it holds) or routine_end (judged at the
    /// routine's end; no vote there re-grasps).
    #[arg(long, default_value = "start")]
    pub vote_from: String,
}

impl RuleArgs {
    /// Whether the trials run under a lift rule (not close-to-stop).
    pub fn is_rule(&self) -> bool {
        self.lift != "close"
    }
}

/// One trial in the JSON output.
#[derive(Debug, Serialize)]
pub struct RuleTrialJson {
    /// Trial index (its pile seed is `substream(seed, trial)`, as in close mode).
    pub trial: u64,
    /// Objects held after the lift.
    pub lifted: usize,
    /// Objects outside both bins after the lift.
    pub spilled: usize,
    /// Control ticks of the synergy runs and re-openings.
    pub ticks: u32,
    /// Re-grasps taken.
    pub regrasps: u32,
    /// Whether the rule decided the lift (`false`: routine ended, re-grasps ran out).
    pub decided: bool,
}

/// The JSON printed by `mogt grasp --lift routine_end|voting`.
#[derive(Debug, Serialize)]
pub struct RuleReport {
    /// The grasp type run.
    pub grasp_type: String,
    /// The lift rule, as an env config takes it.
    pub lift: LiftRule,
    /// The count the share is measured for (the vote target; `null` for at_least_2).
    pub target_count: Option<u32>,
    /// Pile, trials, seed and domain.
    #[serde(flatten)]
    pub setup: TrialSetup,
    /// Share of lifts holding exactly `target_count` (or >= 2 for at_least_2).
    pub target_share: f64,
    /// Wilson 95 % interval of `target_share`.
    pub target_share_ci95: [f64; 2],
    /// Mean re-grasps per lift.
    pub mean_regrasps: f64,
    /// Mean control ticks per lift.
    pub mean_ticks: f64,
    /// Share of lifts the rule decided.
    pub decided_share: f64,
    /// histogram[i] = number of trials that lifted i objects.
    pub histogram: Vec<u64>,
    /// Mean count lifted.
    pub mean_lifted: f64,
    /// Wall time of all trials, s (not deterministic).
    pub wall_seconds: f64,
    /// Wall time per trial, ms.
    pub ms_per_trial: f64,
    /// Per-trial outcomes.
    pub results: Vec<RuleTrialJson>,
}

pub(crate) fn parse_target(s: &str) -> anyhow::Result<VoteTarget> {
    match s {
        "1" | "2" | "3" => Ok(VoteTarget::Exactly(s.parse()?)),
        "at_least_2" => Ok(VoteTarget::Named(TargetName::AtLeastTwo)),
        "by_role" => Ok(VoteTarget::Named(TargetName::ByRole)),
        other => anyhow::bail!("--target must be 1, 2, 3, at_least_2 or by_role, got `{other}`"),
    }
}

/// Runs the trials and builds the report (no printing).
///
/// # Errors
/// Bad flags (naming them), a missing grasp type or models, world errors.
pub fn report(args: &GraspArgs) -> anyhow::Result<RuleReport> {
    let r = &args.rule;
    let types = match &r.grasps {
        Some(p) => GraspTypes::load(p)?,
        None => GraspTypes::default(),
    };
    let g = types.get(&r.grasp_type).with_context(|| {
        let names: Vec<&str> = types.grasps.iter().map(|g| g.name.as_str()).collect();
        format!(
            "--type `{}` is not one of {}",
            r.grasp_type,
            names.join(", ")
        )
    })?;
    let target = match &r.target {
        Some(t) => parse_target(t)?,
        None => VoteTarget::Named(TargetName::ByRole),
    };
    let lift = match r.lift.as_str() {
        "routine_end" => LiftRule::RoutineEnd,
        "voting" => {
            let models = r
                .models
                .as_ref()
                .context("--lift voting needs --models DIR (a `mogt train` output)")?;
            LiftRule::Voting {
                models: models.display().to_string(),
                target,
                consecutive: r.consecutive,
                max_regrasps: r.max_regrasps,
                regrasp: parse_named("regrasp", &r.regrasp)?,
                vote_from: parse_named("vote-from", &r.vote_from)?,
            }
        }
        other => anyhow::bail!("--lift must be close, routine_end or voting, got `{other}`"),
    };
    let mut world = world_of(args)?;
    let mut lifter = Lifter::new(&lift).context("--lift / --models")?;
    let synergy = g.synergy(&world.config().hand)?;
    let pre = g.pre_grasp();
    let bar = indicatif::ProgressBar::new(args.trials);
    let start = Instant::now();
    let mut results = Vec::with_capacity(args.trials as usize);
    for t in 0..args.trials {
        let pile_seed = mogt_mdp::seed::substream(args.root.seed, t);
        let o = lifter.run_trial(&mut world, &pre, &synergy, Some(g.role), pile_seed)?;
        results.push(RuleTrialJson {
            trial: t,
            lifted: o.held,
            spilled: o.spilled,
            ticks: o.grasp.ticks,
            regrasps: o.grasp.regrasps,
            decided: o.grasp.decided,
        });
        bar.inc(1);
    }
    let wall = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Some(path) = &args.render {
        world.write_png(path, 640, 480)?;
    }
    // The share is of the count this type votes for (`by_role`: k for CPPG-k).
    let target_count = match target.for_role(Some(g.role)) {
        VoteTarget::Exactly(k) => Some(k),
        VoteTarget::Named(_) => None,
    };
    let hit = |l: usize| target_count.map_or(l >= 2, |k| l == k as usize);
    let n = results.len();
    let hits = results.iter().filter(|x| hit(x.lifted)).count();
    let mean = |f: &dyn Fn(&RuleTrialJson) -> f64| results.iter().map(f).sum::<f64>() / n as f64;
    let (histogram, mean_lifted) = histogram(results.iter().map(|x| x.lifted));
    Ok(RuleReport {
        grasp_type: g.name.clone(),
        lift,
        target_count,
        setup: TrialSetup::of(args),
        target_share: hits as f64 / n as f64,
        target_share_ci95: mogt_estimators::metrics::wilson(hits, n),
        mean_regrasps: mean(&|x| f64::from(x.regrasps)),
        mean_ticks: mean(&|x| f64::from(x.ticks)),
        decided_share: mean(&|x| f64::from(u8::from(x.decided))),
        histogram,
        mean_lifted,
        wall_seconds: wall,
        ms_per_trial: wall * 1e3 / n as f64,
        results,
    })
}

/// A `--flag` value as the lift rule's JSON names it (`relocate`, `routine_end`, ...): serde's
/// own names, so the CLI and env configs accept the same words.
fn parse_named<T: serde::de::DeserializeOwned>(flag: &str, value: &str) -> anyhow::Result<T> {
    serde_json::from_value(serde_json::Value::String(value.to_string()))
        .with_context(|| format!("--{flag} `{value}`"))
}
