//! The JSON documents of `mogt solve` (SOLUTION.json) and `mogt evaluate`, and the functions the
//! CLI and the Python binding call to produce them.

use crate::error::Result;
use crate::model::MogtMdp;
use crate::montecarlo::{MonteCarloStats, simulate};
use crate::policy::{PolicyChoice, make_policy, tabulate};
use crate::solve::{Solution, SolveOptions, SolverKind, solve};
use crate::stats::policy_stats;
use serde::{Deserialize, Serialize};

/// SOLUTION.json (the CLI contract). Lifts, transfers and success are from state 0 under the
/// returned policy; an infinite expectation (policy may never finish) is written as `null`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolutionReport {
    /// Action name for s = 0..n-1.
    pub policy: Vec<String>,
    /// V(0) .. V(n-1).
    pub values: Vec<f64>,
    /// Expected lifts from state 0.
    pub expected_lifts: f64,
    /// Expected transfers from state 0.
    pub expected_transfers: f64,
    /// Probability of reaching the goal from state 0.
    pub success_probability: f64,
    /// `vi`, `pi` or `exact`.
    pub solver: String,
    /// Iterations of the solver.
    pub iterations: usize,
    /// Bellman residual of `values`.
    pub residual: f64,
}

impl SolutionReport {
    /// Builds the report of a solved MOGT model.
    pub fn new(model: &MogtMdp, solution: &Solution) -> Result<Self> {
        let n = model.n() as usize;
        if solution.values.len() != n + 2 || solution.policy.len() != n + 2 {
            return Err(crate::MdpError::invalid(
                "solution",
                format!(
                    "has {} states; the model has {}",
                    solution.values.len(),
                    n + 2
                ),
            ));
        }
        let stats = policy_stats(model, &solution.policy)?;
        Ok(Self {
            policy: solution.policy[..n]
                .iter()
                .map(|&a| model.action_name_or_err(a))
                .collect::<Result<_>>()?,
            values: solution.values[..n].to_vec(),
            expected_lifts: stats.expected_lifts[0],
            expected_transfers: stats.expected_transfers[0],
            success_probability: stats.success_probability[0],
            solver: solution.solver.as_str().to_string(),
            iterations: solution.iterations,
            residual: solution.residual,
        })
    }
}

/// Parses MODEL.json, solves it and returns SOLUTION.json's content (what `mogt solve` prints).
pub fn solve_json(model_json: &str, solver: SolverKind) -> Result<SolutionReport> {
    let model = MogtMdp::from_json_str(model_json)?;
    let solution = solve(&model, solver, &SolveOptions::default())?;
    SolutionReport::new(&model, &solution)
}

/// Settings of an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvaluateOptions {
    /// Monte Carlo episodes (default 10000; 0 skips the simulation).
    pub episodes: u64,
    /// Root seed of the simulation (default 0).
    pub seed: u64,
    /// Lifts after which an episode is cut (default 100000).
    pub max_steps: u64,
}

impl Default for EvaluateOptions {
    fn default() -> Self {
        Self {
            episodes: 10_000,
            seed: 0,
            max_steps: 100_000,
        }
    }
}

/// What `mogt evaluate` prints: exact statistics from state 0 and the Monte Carlo cross-check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvaluationReport {
    /// The policy's name.
    pub policy: String,
    /// Action name per state s = 0..n-1.
    pub actions: Vec<String>,
    /// Exact expected lifts from state 0.
    pub expected_lifts: f64,
    /// Exact expected transfers from state 0.
    pub expected_transfers: f64,
    /// Exact success probability from state 0.
    pub success_probability: f64,
    /// Exact discounted value V(0) of the policy.
    pub value: f64,
    /// Monte Carlo means with 95 % intervals (absent with 0 episodes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub monte_carlo: Option<MonteCarloStats>,
}

/// Evaluates a policy on a model exactly and by Monte Carlo.
pub fn evaluate(
    model: &MogtMdp,
    choice: &PolicyChoice,
    opts: &EvaluateOptions,
) -> Result<EvaluationReport> {
    let policy = make_policy(model, choice)?;
    evaluate_policy(model, policy.as_ref(), opts)
}

/// Evaluates any [`Policy`] (e.g. a learned one) on a model exactly and by Monte Carlo.
pub fn evaluate_policy(
    model: &MogtMdp,
    policy: &dyn crate::policy::Policy,
    opts: &EvaluateOptions,
) -> Result<EvaluationReport> {
    let table = tabulate(model, policy)?;
    let stats = policy_stats(model, &table)?;
    let values = crate::stats::policy_values(model, &table)?;
    let monte_carlo = if opts.episodes == 0 {
        None
    } else {
        Some(simulate(
            model,
            &table,
            opts.episodes,
            opts.seed,
            opts.max_steps,
        )?)
    };
    let n = model.n() as usize;
    Ok(EvaluationReport {
        policy: policy.name().to_string(),
        actions: table[..n]
            .iter()
            .map(|&a| model.actions()[a].name.clone())
            .collect(),
        expected_lifts: stats.expected_lifts[0],
        expected_transfers: stats.expected_transfers[0],
        success_probability: stats.success_probability[0],
        value: values[0],
        monte_carlo,
    })
}

/// [`evaluate`] on MODEL.json text.
pub fn evaluate_json(
    model_json: &str,
    choice: &PolicyChoice,
    opts: &EvaluateOptions,
) -> Result<EvaluationReport> {
    evaluate(&MogtMdp::from_json_str(model_json)?, choice, opts)
}
