//! `mogt compare --env mogt/Lift-v0 --policies routine_end,voting,POLICY_DIR [--models DIR]`:
//! a learned lift decision beside the voting rule and the fixed rule on the same seeded
//! episodes ([`mogt_policies::compare_lift`]); `compare.json`, `compare.md` and bar charts.

use std::path::PathBuf;

use mogt_policies::compare::PolicySpec;
use mogt_policies::compare_lift::{
    LiftCompareOptions, LiftCompareReport, LiftResult, compare_lift, markdown,
};

use mogt_mdp::montecarlo::Estimate;

use super::compare::CompareArgs;
use crate::chart::{BarChart, BarSeries, Chart as _, Labels};

/// The voting rule's flags of `mogt compare` on `mogt/Lift-v0`.
#[derive(Debug, Clone, clap::Args)]
pub struct VotingArgs {
    /// Models directory of `mogt train` (for the `voting` policy on mogt/Lift-v0).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Vote target: 1, 2, 3 or at_least_2 [default: exactly the env's target_count].
    #[arg(long)]
    pub vote_target: Option<String>,
    /// Consecutive non-zero ticks the vote needs.
    #[arg(long, default_value_t = 3)]
    pub consecutive: u32,
    /// Re-grasps the vote may take before lifting anyway.
    #[arg(long, default_value_t = 2)]
    pub max_regrasps: u32,
}

/// One quantity's bars with their 95 % intervals.
fn chart(r: &LiftCompareReport, what: &str, pick: fn(&LiftResult) -> &Estimate) -> BarChart {
    BarChart {
        labels: Labels::new(
            format!("{what} on {} (target {})", r.env, r.target_count),
            "Decider",
            what,
        ),
        categories: r.policies.iter().map(|p| p.name.clone()).collect(),
        series: vec![BarSeries {
            name: format!("{} episodes, 95 % CI", r.episodes),
            values: r.policies.iter().map(|p| pick(p).mean).collect(),
            errors: Some(
                r.policies
                    .iter()
                    .map(|p| (pick(p).ci_low, pick(p).ci_high))
                    .collect(),
            ),
        }],
    }
}

/// Runs `mogt compare` on `mogt/Lift-v0`.
///
/// # Errors
/// Bad flags or policies, env or estimator failures, I/O errors.
pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let policies = args
        .policies
        .iter()
        .map(|s| s.parse::<PolicySpec>())
        .collect::<Result<Vec<_>, _>>()?;
    let v = &args.voting;
    let report = compare_lift(&LiftCompareOptions {
        config: args.env.config_json()?,
        policies,
        models: v.models.clone(),
        vote_target: v
            .vote_target
            .as_deref()
            .map(super::grasp_rule::parse_target)
            .transpose()?,
        consecutive: v.consecutive,
        max_regrasps: v.max_regrasps,
        episodes: args.episodes,
        seed: args.root.seed,
    })?;
    let md = markdown(&report);
    if let Some(dir) = &args.out {
        let json = serde_json::to_string_pretty(&report)?;
        mogt_mdp::io::write_atomic(&dir.join("compare.json"), json.as_bytes())?;
        mogt_mdp::io::write_atomic(&dir.join("compare.md"), md.as_bytes())?;
        let charts: [(&str, &str, fn(&LiftResult) -> &Estimate); 3] = [
            (
                "Share of lifts holding the target",
                "compare_p_exact",
                |p| &p.p_exact,
            ),
            ("Lifts per episode", "compare_lifts", |p| &p.lifts),
            ("Ticks per lift", "compare_ticks", |p| &p.ticks_per_lift),
        ];
        for (what, file, pick) in charts {
            chart(&report, what, pick).write(&dir.join(file))?;
        }
        emitln!("{md}");
        emitln!("wrote {}", dir.display());
    } else {
        emitln!("{md}");
    }
    Ok(())
}
