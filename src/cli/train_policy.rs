//! `mogt train-policy --env ID [--config JSON] --algo q|dqn|ppo [--steps N] [--envs K]
//! [--seed S] --out POLICY_DIR`: trains a learned policy (docs/policies.md), resumable, with
//! training curves as PNG and, on the model-backed env, the greedy policy's exact statistics
//! against the value-iteration optimum.

use std::path::{Path, PathBuf};

use mogt_policies::compare::{PolicySpec, plain_model};
use mogt_policies::{Algo, Curve, PolicyDir, TrainOptions, TrainProgress};

use super::common_args::{EnvArgs, SeedArg, inline_json};
use crate::chart::{Chart as _, Labels, LineChart, LineSeries};

/// Arguments of `mogt train-policy`.
#[derive(Debug, clap::Args)]
pub struct TrainPolicyArgs {
    /// The env and its config.
    #[command(flatten)]
    pub env: EnvArgs,
    /// Algorithm: q (tabular), dqn or ppo.
    #[arg(long)]
    pub algo: String,
    /// Env steps [default: q 2000000, dqn 300000, ppo 500000].
    #[arg(long)]
    pub steps: Option<u64>,
    /// Envs stepped together [default: 16].
    #[arg(long)]
    pub envs: Option<usize>,
    /// The root seed.
    #[command(flatten)]
    pub root: SeedArg,
    /// Hyper-parameter overrides as inline JSON (the algorithm's config fields).
    #[arg(long)]
    pub hyper: Option<String>,
    /// Output POLICY_DIR (an existing one of the same run resumes).
    #[arg(long)]
    pub out: PathBuf,
}

struct Bar(indicatif::ProgressBar);

impl TrainProgress for Bar {
    fn update(&mut self, done: u64, total: u64, means: Option<[f64; 4]>, loss: Option<f64>) {
        self.0.set_length(total);
        self.0.set_position(done);
        let mut msg = String::new();
        if let Some(m) = means {
            msg = format!("return {:.0} lifts {:.2} success {:.2}", m[0], m[1], m[3]);
        }
        if let Some(l) = loss {
            msg.push_str(&format!(" loss {l:.3e}"));
        }
        self.0.set_message(msg);
    }
}

/// Writes `curve_return`, `curve_lifts`, `curve_transfers` and `curve_loss` (PNG + SVG).
pub(crate) fn write_curves(dir: &Path, title: &str, curve: &Curve) -> anyhow::Result<()> {
    let series = |name: &str, ys: &[Option<f64>]| LineSeries {
        name: name.into(),
        points: curve
            .steps
            .iter()
            .zip(ys)
            .map(|(&x, y)| (x as f64, y.unwrap_or(f64::NAN)))
            .collect(),
        band: None,
        dots: false,
        highlight: None,
    };
    for (stem, label, ys) in [
        ("curve_return", "mean episode return", &curve.ret),
        ("curve_lifts", "mean lifts per episode", &curve.lifts),
        (
            "curve_transfers",
            "mean transfers per episode",
            &curve.transfers,
        ),
        ("curve_loss", "mean training loss", &curve.loss),
    ] {
        let chart = LineChart {
            labels: Labels::new(format!("{title}: {label}"), "env steps", label),
            series: vec![series(label, ys)],
            markers: Vec::new(),
            y_range: None,
        };
        chart.write(&dir.join(stem))?;
    }
    Ok(())
}

/// Runs `mogt train-policy`.
///
/// # Errors
/// Bad flags, env failures, I/O errors.
pub fn run(args: &TrainPolicyArgs) -> anyhow::Result<()> {
    let algo: Algo = args.algo.parse()?;
    let mut opts = TrainOptions::new(&args.env.env, algo);
    opts.config = args.env.config_json()?;
    opts.hyper = inline_json("hyper", args.hyper.as_deref())?;
    opts.steps = args.steps;
    opts.envs = args.envs;
    opts.seed = args.root.seed;
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(indicatif::ProgressStyle::with_template(
        "[{elapsed_precise}] {wide_bar} {human_pos}/{human_len} steps ({per_sec}) {msg}",
    )?);
    let dir = PolicyDir::new(&args.out);
    let result = mogt_policies::train(&opts, &dir, &mut Bar(bar.clone()));
    bar.finish_and_clear();
    let file = result?;
    let title = format!("{} on {}", algo.as_str(), args.env.env);
    write_curves(&args.out, &title, &file.curve)?;
    let mut summary = serde_json::json!({
        "out": args.out.display().to_string(),
        "algo": algo.as_str(),
        "env": file.env,
        "steps_done": file.steps_done,
        "train_seconds": file.train_seconds,
        "steps_per_second": file.steps_per_second,
    });
    if plain_model(&file.env, &file.env_config)?.is_some() {
        let report = mogt_policies::compare::compare(&mogt_policies::compare::CompareOptions {
            env: file.env.clone(),
            config: file.env_config.clone(),
            policies: vec![PolicySpec::Dir(args.out.clone())],
            episodes: 1,
            seed: 0,
        })?;
        if let Some(p) = report.policies.first() {
            summary["exact"] = serde_json::to_value(p.exact)?;
            summary["regret"] = serde_json::to_value(p.regret)?;
            summary["actions"] = serde_json::to_value(&p.actions)?;
        }
        summary["optimal"] = serde_json::to_value(report.optimal)?;
    }
    emitln!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}
