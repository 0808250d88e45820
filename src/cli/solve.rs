//! `mogt solve MODEL.json [--solver vi|pi|exact] [--out SOLUTION.json]`.

use anyhow::Context as _;
use mogt_mdp::{MogtMdp, PileMdp, PileSolutionReport, SolutionReport, SolveOptions, SolverKind};
use std::path::PathBuf;

/// Arguments of `mogt solve`.
#[derive(Debug, clap::Args)]
pub struct SolveArgs {
    /// MODEL.json (a MOGT model; a pile-aware model when it has a `source` field).
    pub model: PathBuf,
    /// Solver: vi (Gauss-Seidel value iteration), pi (policy iteration), exact (one pass).
    #[arg(long, default_value = "exact", value_parser = parse_solver)]
    pub solver: SolverKind,
    /// Write SOLUTION.json here instead of printing it.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// clap parser for `--solver`.
pub fn parse_solver(s: &str) -> Result<SolverKind, String> {
    s.parse().map_err(|e: mogt_mdp::MdpError| e.to_string())
}

/// Reads a model file.
pub fn read_model_text(path: &std::path::Path) -> anyhow::Result<String> {
    Ok(mogt_mdp::io::read_input(
        path,
        "model",
        mogt_mdp::io::MAX_INPUT_BYTES,
    )?)
}

/// Whether MODEL.json text is the pile-aware form (has a top-level `source`).
#[must_use]
pub fn is_pile_model(text: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(text)
        .ok()
        .and_then(|v| v.as_object().map(|o| o.contains_key("source")))
        .unwrap_or(false)
}

/// Runs `mogt solve`.
pub fn run(args: &SolveArgs) -> anyhow::Result<()> {
    let text = read_model_text(&args.model)?;
    if let Some(path) = &args.out {
        mogt_mdp::io::check_output(path)?;
    }
    let opts = SolveOptions::default();
    let json = if is_pile_model(&text) {
        let model = PileMdp::from_json_str(&text)
            .with_context(|| format!("invalid pile model {}", args.model.display()))?;
        let sol = mogt_mdp::solve(&model, args.solver, &opts)?;
        serde_json::to_string_pretty(&PileSolutionReport::new(&model, &sol)?)?
    } else {
        let model = MogtMdp::from_json_str(&text)
            .with_context(|| format!("invalid model {}", args.model.display()))?;
        let sol = mogt_mdp::solve(&model, args.solver, &opts)?;
        serde_json::to_string_pretty(&SolutionReport::new(&model, &sol)?)?
    };
    match &args.out {
        Some(path) => crate::report::write_atomic(path, format!("{json}\n").as_bytes())?,
        None => emitln!("{json}"),
    }
    Ok(())
}
