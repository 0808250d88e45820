//! `mogt solve MODEL.json [--solver vi|pi|exact] [--out SOLUTION.json]`.

use anyhow::Context as _;
use mogt_mdp::{DEFAULT_SOLVER, SolverKind, solve_model_json};
use std::path::PathBuf;

/// Arguments of `mogt solve`.
#[derive(Debug, clap::Args)]
pub struct SolveArgs {
    /// MODEL.json (a MOGT model; a pile-aware model when it has a `source` field).
    pub model: PathBuf,
    /// Solver: vi (Gauss-Seidel value iteration), pi (policy iteration), exact (one pass;
    /// the default, as in Python's `mogt.mdp.solve`).
    #[arg(long, value_parser = parse_solver)]
    pub solver: Option<SolverKind>,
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

/// Runs `mogt solve`.
pub fn run(args: &SolveArgs) -> anyhow::Result<()> {
    let text = read_model_text(&args.model)?;
    if let Some(path) = &args.out {
        mogt_mdp::io::check_output(path)?;
    }
    let report = solve_model_json(&text, args.solver.unwrap_or(DEFAULT_SOLVER))
        .with_context(|| format!("solving model {}", args.model.display()))?;
    let json = serde_json::to_string_pretty(&report)?;
    match &args.out {
        Some(path) => crate::report::write_atomic(path, format!("{json}\n").as_bytes())?,
        None => emitln!("{json}"),
    }
    Ok(())
}
