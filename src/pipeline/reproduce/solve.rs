//! The solve stage of `mogt reproduce`: per (domain, routine) the MOGT model of the measured
//! pmfs (`model_of`), its exact optimum (MDP-MOGT), the naive policy on the same pmfs and the
//! single-object policy (CPPG-1 always), each tabulated over the states and evaluated exactly on
//! the model: the expectations Table III puts beside the physics figures.

use crate::error::{Error, Result};
use mogt_envs::grasp::transitions::{MeasuredOutcome, model_of};
use mogt_mdp::policy::tabulate;
use mogt_mdp::{
    EvaluateOptions, MogtMdp, NaivePolicy, Policy, TablePolicy, evaluate_policy, solve::exact,
};
use serde::{Deserialize, Serialize};

/// One approach's policy and its exact expectation on the measured model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolvedPolicy {
    /// `mdp`, `naive` or `single_measured`.
    pub approach: String,
    /// The action (index into `actions`) in each state `transferred` = 0 .. n-1.
    pub table: Vec<usize>,
    /// Exact expected lifts on the model.
    #[serde(with = "super::cache::inf_as_null")]
    pub expected_lifts: f64,
    /// Exact expected transfers on the model.
    #[serde(with = "super::cache::inf_as_null")]
    pub expected_transfers: f64,
    /// Probability of reaching the target on the model.
    pub success_probability: f64,
    /// The policy's value (expected discounted reward) in state 0.
    pub value: f64,
}

/// The solved models of one (domain, routine) (`DIR/solve/<domain>_<routine>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolvedCell {
    /// `sim` or `real`.
    pub domain: String,
    /// `sfr` or `models`.
    pub routine: String,
    /// The grasp types (model actions) in order.
    pub actions: Vec<String>,
    /// Their pmfs as measured.
    pub probs: Vec<Vec<f64>>,
    /// MDP-MOGT, naive and single-object.
    pub policies: Vec<SolvedPolicy>,
}

impl SolvedCell {
    /// The policy of `approach`.
    #[must_use]
    pub fn policy(&self, approach: &str) -> Option<&SolvedPolicy> {
        self.policies.iter().find(|p| p.approach == approach)
    }
}

fn tabled(
    model: &MogtMdp,
    approach: &str,
    policy: &dyn Policy,
    opts: &EvaluateOptions,
) -> Result<SolvedPolicy> {
    let mut table = tabulate(model, policy)?;
    table.truncate(model.n() as usize);
    let as_table = TablePolicy::linear(approach, table.clone());
    let r = evaluate_policy(model, &as_table, opts)?;
    Ok(SolvedPolicy {
        approach: approach.into(),
        table,
        expected_lifts: r.expected_lifts,
        expected_transfers: r.expected_transfers,
        success_probability: r.success_probability,
        value: r.value,
    })
}

/// Solves the model of `outcomes` (target `n`): the three approaches' tables and exact
/// expectations. `single` is the action index of CPPG-1.
///
/// # Errors
/// No outcomes, an invalid model, or a policy that cannot be built (no 1-object action).
pub fn solve_cell(
    domain: &str,
    routine: &str,
    outcomes: &[MeasuredOutcome],
    n: u32,
    single: usize,
) -> Result<SolvedCell> {
    let model = model_of(outcomes, n)?;
    let opts = EvaluateOptions {
        episodes: 0,
        ..EvaluateOptions::default()
    };
    let sol = exact(&model)?;
    let optimal = TablePolicy::optimal(&model, &sol);
    let naive = NaivePolicy::new(model.actions())?;
    if single >= outcomes.len() {
        return Err(Error::Invalid {
            field: "solve".into(),
            reason: "the selection has no CPPG-1".into(),
        });
    }
    let single_p = TablePolicy::linear("single_measured", vec![single; n as usize]);
    Ok(SolvedCell {
        domain: domain.into(),
        routine: routine.into(),
        actions: outcomes.iter().map(|o| o.name.clone()).collect(),
        probs: outcomes
            .iter()
            .map(|o| o.probs.iter().map(|p| p.mean).collect())
            .collect(),
        policies: vec![
            tabled(&model, "mdp", &optimal, &opts)?,
            tabled(&model, "naive", &naive, &opts)?,
            tabled(&model, "single_measured", &single_p, &opts)?,
        ],
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn an_infinite_expectation_round_trips_through_json_as_null() {
        let p = SolvedPolicy {
            approach: "single_measured".into(),
            table: vec![0, 0],
            expected_lifts: f64::INFINITY,
            expected_transfers: 2.5,
            success_probability: 0.0,
            value: -3.0,
        };
        let text = serde_json::to_string(&p).unwrap();
        assert!(text.contains("\"expected_lifts\":null"), "{text}");
        let back: SolvedPolicy = serde_json::from_str(&text).unwrap();
        assert_eq!(back, p);
    }
    use mogt_envs::grasp::transitions::outcome_of;

    #[test]
    fn the_optimum_is_no_worse_than_naive_and_single_on_the_model() {
        let outcomes = vec![
            outcome_of("bepg", &[1, 2, 3, 3, 4, 2, 3, 0]),
            outcome_of("cppg1", &[1, 1, 1, 0, 2, 1, 1, 0]),
            outcome_of("cppg2", &[2, 2, 1, 3, 2, 2, 0, 2]),
        ];
        let c = solve_cell("sim", "sfr", &outcomes, 10, 1).unwrap();
        let get = |a: &str| c.policy(a).unwrap();
        assert_eq!(get("mdp").table.len(), 10);
        assert!(get("single_measured").table.iter().all(|&a| a == 1));
        assert!(get("mdp").value >= get("naive").value - 1e-6);
        assert!(get("mdp").expected_lifts < get("single_measured").expected_lifts);
        assert!(solve_cell("sim", "sfr", &outcomes, 10, 7).is_err());
    }
}
