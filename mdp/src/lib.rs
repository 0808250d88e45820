//! MDP-MOGT: the multi-object grasp-and-transfer Markov decision process (paper section III),
//! general sparse tabular MDPs, solvers, exact policy statistics and baseline policies.
//!
//! Start with [`MogtMdp::from_json_str`], then [`solve`] / [`solve_json`], [`policy_stats`],
//! [`simulate`], and the [`Policy`] implementations. See docs/mdp.md.

// Loops over state indices address several per-state arrays at once; index loops read clearer.
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod estimate;
pub mod io;
pub mod json;
pub mod kind;
pub mod model;
pub mod montecarlo;
pub mod pile;
pub mod policy;
pub mod report;
pub mod seed;
pub mod solve;
mod spelling;
pub mod stats;
pub mod tabular;
pub mod validate;
pub mod view;

pub use error::{MdpError, Result};
pub use estimate::EstimatedPmf;
pub use kind::{AnySolutionReport, DEFAULT_SOLVER, ModelKind, solve_model_json};
pub use model::{GraspAction, MogtMdp, MogtModelSpec, Outcome, OvershootReward, Semantics};
pub use montecarlo::{Estimate, MonteCarloStats, simulate};
pub use pile::{PileAction, PileMdp, PileModelSpec, PileSolutionReport, PileTable};
pub use policy::{
    NaivePolicy, Policy, PolicyChoice, SinglePolicy, TablePolicy, TransferState, make_policy,
    tabulate,
};
pub use report::{
    EvaluateOptions, EvaluationReport, SolutionReport, evaluate, evaluate_json, evaluate_policy,
    solve_json,
};
pub use solve::{Solution, SolveOptions, SolverKind, solve};
pub use stats::{PolicyStats, policy_stats, policy_values};
pub use tabular::{TabularMdp, Transition};
pub use view::{MdpView, RowSummary, StateKind};
