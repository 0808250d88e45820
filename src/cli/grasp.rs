//! `mogt grasp [--spread DEG --f12 DEG --f3 DEG] [--objects N] [--trials K] [--seed S]
//! [--domain sim|real] [--render PNG]`: K close-to-stop-and-lift trials from one pre-grasp,
//! printed as JSON (per trial: count lifted, spilled, final joints, peak taxel force; and the
//! outcome histogram). With `--lift routine_end|voting` the trials run a grasp type's synergy
//! under that lift rule instead (`grasp_rule.rs`).

use super::common_args::SeedArg;
use anyhow::Context as _;
use mogt_envs::grasp::{PreGrasp, run_close_lift_trial};
use mogt_envs::world::{Domain, GraspWorld, SceneConfig};
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `mogt grasp`.
#[derive(Debug, clap::Args)]
pub struct GraspArgs {
    /// Spread of F1/F2, degrees (0-180).
    #[arg(long, default_value_t = 0.0)]
    pub spread: f32,
    /// Proximal angle of F1 and F2, degrees (0-140).
    #[arg(long, default_value_t = 55.0)]
    pub f12: f32,
    /// Proximal angle of F3, degrees (0-140).
    #[arg(long, default_value_t = 75.0)]
    pub f3: f32,
    /// Number of objects in the pile.
    #[arg(long, default_value_t = 30)]
    pub objects: usize,
    /// Number of trials.
    #[arg(long, default_value_t = 10)]
    pub trials: u64,
    /// The root seed.
    #[command(flatten)]
    pub root: SeedArg,
    /// Domain: sim or real (the perturbed stand-in for the real system).
    #[arg(long, default_value = "sim")]
    pub domain: String,
    /// Write a PNG of the scene after the last trial's lift.
    #[arg(long)]
    pub render: Option<PathBuf>,
    /// Where the hand aims: depth (the overhead depth image, default), oracle or footprint
    /// (the footprint planner on the exact positions) or densest.
    #[arg(long, default_value = "depth")]
    pub aim: String,
    /// The lift rule and its grasp type (`--lift routine_end|voting`).
    #[command(flatten)]
    pub rule: super::grasp_rule::RuleArgs,
}

/// One trial in the JSON output.
#[derive(Debug, Serialize)]
pub struct TrialJson {
    /// Trial index.
    pub trial: u64,
    /// Objects held after the lift.
    pub lifted: usize,
    /// Objects outside both bins after the lift.
    pub spilled: usize,
    /// Final joints [spread, proximal F1..F3, distal F1..F3], degrees.
    pub final_joints_deg: [f32; 7],
    /// Largest taxel force at the end of the close, N.
    pub peak_taxel_force: f32,
}

/// The trial set-up both reports of `mogt grasp` start with (its flags, as given).
#[derive(Debug, Serialize)]
pub struct TrialSetup {
    /// Objects in the pile.
    pub objects: usize,
    /// Number of trials.
    pub trials: u64,
    /// Root seed.
    pub seed: u64,
    /// Domain name.
    pub domain: String,
}

impl TrialSetup {
    /// The set-up `args` asks for.
    #[must_use]
    pub fn of(args: &GraspArgs) -> Self {
        Self {
            objects: args.objects,
            trials: args.trials,
            seed: args.root.seed,
            domain: args.domain.clone(),
        }
    }
}

/// The JSON printed by `mogt grasp`.
#[derive(Debug, Serialize)]
pub struct GraspReport {
    /// Pre-grasp used [spread, f12, f3], degrees.
    pub pregrasp_deg: [f32; 3],
    /// Pile, trials, seed and domain.
    #[serde(flatten)]
    pub setup: TrialSetup,
    /// Per-trial outcomes.
    pub results: Vec<TrialJson>,
    /// histogram[i] = number of trials that lifted i objects (i = 0..=max lifted).
    pub histogram: Vec<u64>,
    /// Mean count lifted.
    pub mean_lifted: f64,
}

/// Most trials one `mogt grasp` runs (each is a physics simulation of about a second).
pub const MAX_TRIALS: u64 = 1_000_000;

fn check_deg(name: &str, v: f32, max: f32) -> anyhow::Result<()> {
    if !(v.is_finite() && (0.0..=max).contains(&v)) {
        anyhow::bail!("--{name} must be a number of degrees in [0, {max}], got {v}");
    }
    Ok(())
}

/// Runs the trials and builds the report (no printing).
pub fn report(args: &GraspArgs) -> anyhow::Result<GraspReport> {
    check_deg("spread", args.spread, 180.0)?;
    check_deg("f12", args.f12, 140.0)?;
    check_deg("f3", args.f3, 140.0)?;
    let mut world = world_of(args)?;
    let pg = PreGrasp::from_degrees(
        f64::from(args.spread),
        f64::from(args.f12),
        f64::from(args.f3),
    );
    let mut results = Vec::with_capacity(args.trials as usize);
    for t in 0..args.trials {
        let pile_seed = mogt_mdp::seed::substream(args.root.seed, t);
        let o = run_close_lift_trial(&mut world, &pg, pile_seed, 60)?;
        results.push(TrialJson {
            trial: t,
            lifted: o.lifted,
            spilled: o.spilled,
            final_joints_deg: o.final_joints.map(f32::to_degrees),
            peak_taxel_force: o.peak_taxel,
        });
    }
    if let Some(path) = &args.render {
        world.write_png(path, 640, 480)?;
    }
    let (histogram, mean_lifted) = histogram(results.iter().map(|r| r.lifted));
    Ok(GraspReport {
        pregrasp_deg: [args.spread, args.f12, args.f3],
        setup: TrialSetup::of(args),
        results,
        histogram,
        mean_lifted,
    })
}

/// The outcome histogram (`h[i]` = trials that lifted `i`) and the mean count lifted.
pub(crate) fn histogram(lifted: impl Iterator<Item = usize> + Clone) -> (Vec<u64>, f64) {
    let max = lifted.clone().max().unwrap_or(0);
    let mut h = vec![0u64; max + 1];
    let (mut sum, mut n) = (0usize, 0usize);
    for l in lifted {
        h[l] += 1;
        sum += l;
        n += 1;
    }
    (h, sum as f64 / n.max(1) as f64)
}

/// Checks the flags shared by both modes and builds the world.
pub(crate) fn world_of(args: &GraspArgs) -> anyhow::Result<GraspWorld> {
    if args.trials == 0 || args.trials > MAX_TRIALS {
        anyhow::bail!("--trials must be in 1..={MAX_TRIALS}, got {}", args.trials);
    }
    if let Some(path) = &args.render {
        crate::output::check_png_output(path)?;
    }
    let domain: Domain = args
        .domain
        .parse()
        .with_context(|| "--domain must be sim or real".to_string())?;
    let mut cfg = SceneConfig::default();
    cfg.pile.count = args.objects;
    cfg.domain = domain;
    cfg.motion.aim = serde_json::from_value(serde_json::Value::String(args.aim.clone()))
        .with_context(|| "--aim must be depth, oracle, footprint or densest".to_string())?;
    GraspWorld::new(cfg, args.root.seed).context("building the grasp world (--objects?)")
}

/// Runs `mogt grasp`.
pub fn run(args: &GraspArgs) -> anyhow::Result<()> {
    if args.rule.is_rule() {
        let r = super::grasp_rule::report(args)?;
        emitln!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    let r = report(args)?;
    emitln!("{}", serde_json::to_string_pretty(&r)?);
    Ok(())
}
