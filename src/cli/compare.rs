//! `mogt compare --env ID --policies optimal,naive,single,POLICY_DIR,... [--episodes N]
//! [--seed S] [--out DIR]`: every policy on the same seeded episodes; `compare.json`,
//! `compare.md` and bar charts with 95 % intervals (docs/policies.md).

use std::path::PathBuf;

use mogt_policies::compare::{CompareOptions, CompareReport, PolicySpec, compare, markdown};

use super::common_args::{EnvArgs, SeedArg};
use crate::chart::{BarChart, BarSeries, Chart as _, Labels};

/// Arguments of `mogt compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// The env and its config [default config: the first POLICY_DIR's, else the env's].
    #[command(flatten)]
    pub env: EnvArgs,
    /// Comma-separated policies: optimal, naive, single or POLICY_DIRs (on mogt/Lift-v0:
    /// routine_end, voting or POLICY_DIRs).
    #[arg(long, value_delimiter = ',', required = true)]
    pub policies: Vec<String>,
    /// Episodes per policy.
    #[arg(long, default_value_t = 10_000)]
    pub episodes: u64,
    /// The root seed.
    #[command(flatten)]
    pub root: SeedArg,
    /// The voting rule (mogt/Lift-v0 only).
    #[command(flatten)]
    pub voting: super::compare_lift::VotingArgs,
    /// Output directory (compare.json, compare.md, charts); without it the table is printed.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The bar chart of one quantity: sampled means with 95 % intervals, and exact values.
fn chart(r: &CompareReport, what: &str) -> BarChart {
    let pick = |p: &mogt_policies::compare::PolicyResult| match what {
        "lifts" => (p.lifts, p.exact.map(|e| e.expected_lifts)),
        "transfers" => (p.transfers, p.exact.map(|e| e.expected_transfers)),
        _ => (p.success, p.exact.map(|e| e.success_probability)),
    };
    let mut series = vec![BarSeries {
        name: format!("sampled ({} episodes, 95 % CI)", r.episodes),
        values: r.policies.iter().map(|p| pick(p).0.mean).collect(),
        errors: Some(
            r.policies
                .iter()
                .map(|p| (pick(p).0.ci_low, pick(p).0.ci_high))
                .collect(),
        ),
    }];
    if r.optimal.is_some() {
        series.push(BarSeries {
            name: "exact".into(),
            values: r
                .policies
                .iter()
                .map(|p| pick(p).1.unwrap_or(f64::NAN))
                .collect(),
            errors: None,
        });
    }
    BarChart {
        labels: Labels::new(format!("{what} per episode on {}", r.env), "policy", what),
        categories: r.policies.iter().map(|p| p.name.clone()).collect(),
        series,
    }
}

/// Runs `mogt compare`.
///
/// # Errors
/// Bad flags or policies, env failures, I/O errors.
pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    if args.env.env == mogt_policies::compare_lift::LIFT_ENV {
        return super::compare_lift::run(args);
    }
    let policies = args
        .policies
        .iter()
        .map(|s| s.parse::<PolicySpec>())
        .collect::<Result<Vec<_>, _>>()?;
    let report = compare(&CompareOptions {
        env: args.env.env.clone(),
        config: args.env.config_json()?,
        policies,
        episodes: args.episodes,
        seed: args.root.seed,
    })?;
    let md = markdown(&report);
    match &args.out {
        Some(dir) => {
            let json = serde_json::to_string_pretty(&report)?;
            mogt_mdp::io::write_atomic(&dir.join("compare.json"), json.as_bytes())?;
            mogt_mdp::io::write_atomic(&dir.join("compare.md"), md.as_bytes())?;
            for what in ["lifts", "transfers", "success"] {
                chart(&report, what).write(&dir.join(format!("compare_{what}")))?;
            }
            emitln!("{md}");
            emitln!("wrote {}", dir.display());
        }
        None => emitln!("{md}"),
    }
    Ok(())
}
