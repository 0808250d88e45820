//! The MDP stage: solve the model, compare the policies exactly and by Monte Carlo, and the
//! table and chart of the comparison.

use super::config::MdpStage;
use crate::chart::{BarChart, BarSeries, Labels};
use crate::error::{Error, Result};
use mogt_mdp::{
    Estimate, EvaluateOptions, EvaluationReport, MogtMdp, MonteCarloStats, PolicyChoice,
    SolutionReport, SolveOptions,
};
use serde::{Deserialize, Serialize};

/// What `report.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MdpRunReport {
    /// The optimal solution (SOLUTION.json).
    pub solution: SolutionReport,
    /// One evaluation per compared policy.
    pub policies: Vec<EvaluationReport>,
}

/// Runs the MDP stage and returns its report.
///
/// # Errors
/// An invalid model or policy name ([`Error::Invalid`] naming `mdp.model` /
/// `mdp.policies[i]`), or a solver failure.
pub fn run_mdp(stage: &MdpStage) -> Result<MdpRunReport> {
    let invalid = |field: String| {
        move |e: mogt_mdp::MdpError| Error::Invalid {
            field,
            reason: e.to_string(),
        }
    };
    let model = MogtMdp::new(stage.model.clone()).map_err(invalid("mdp.model".into()))?;
    let sol = mogt_mdp::solve(&model, stage.solver, &SolveOptions::default())?;
    let solution = SolutionReport::new(&model, &sol)?;
    let opts = EvaluateOptions {
        episodes: stage.episodes,
        seed: stage.seed,
        ..EvaluateOptions::default()
    };
    let mut policies = Vec::with_capacity(stage.policies.len());
    for (i, p) in stage.policies.iter().enumerate() {
        let field = format!("mdp.policies[{i}]");
        let choice: PolicyChoice = p.parse().map_err(invalid(field.clone()))?;
        let report = mogt_mdp::evaluate(&model, &choice, &opts).map_err(invalid(field))?;
        policies.push(report);
    }
    Ok(MdpRunReport { solution, policies })
}

/// The policy comparison as a text table.
#[must_use]
pub fn table(report: &MdpRunReport) -> String {
    let mut s = format!(
        "{:<10} {:>9} {:>10} {:>8}   {:<24} {:<24}\n",
        "policy", "lifts", "transfers", "success", "MC lifts (95% CI)", "MC transfers (95% CI)"
    );
    let ci = |e: &Estimate| format!("{:.3} [{:.3}, {:.3}]", e.mean, e.ci_low, e.ci_high);
    for p in &report.policies {
        let (ml, mt) = p
            .monte_carlo
            .as_ref()
            .map_or((String::new(), String::new()), |m| {
                (ci(&m.lifts), ci(&m.transfers))
            });
        s += &format!(
            "{:<10} {:>9.4} {:>10.4} {:>8.4}   {:<24} {:<24}\n",
            p.policy, p.expected_lifts, p.expected_transfers, p.success_probability, ml, mt
        );
    }
    s
}

/// The lifts/transfers chart of a report: exact values as bars, Monte Carlo 95 % intervals
/// as error bars.
#[must_use]
pub fn chart(report: &MdpRunReport, n: u32) -> BarChart {
    let ci = |f: fn(&MonteCarloStats) -> Estimate| -> Option<Vec<(f64, f64)>> {
        report
            .policies
            .iter()
            .map(|p| p.monte_carlo.as_ref().map(|m| (f(m).ci_low, f(m).ci_high)))
            .collect()
    };
    let exact =
        |f: fn(&EvaluationReport) -> f64| -> Vec<f64> { report.policies.iter().map(f).collect() };
    BarChart {
        labels: Labels::new(
            format!("MOGT policies, n = {n}: expected lifts and transfers"),
            "policy",
            "per episode (exact; whiskers: Monte Carlo 95% CI)",
        ),
        categories: report.policies.iter().map(|p| p.policy.clone()).collect(),
        series: vec![
            BarSeries {
                name: "lifts".into(),
                values: exact(|p| p.expected_lifts),
                errors: ci(|m| m.lifts),
            },
            BarSeries {
                name: "transfers".into(),
                values: exact(|p| p.expected_transfers),
                errors: ci(|m| m.transfers),
            },
        ],
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn small() -> MdpStage {
        MdpStage {
            episodes: 200,
            ..MdpStage::default()
        }
    }

    #[test]
    fn the_optimal_policy_needs_fewest_lifts_on_the_paper_model() {
        let rep = run_mdp(&small()).unwrap();
        assert_eq!(rep.policies.len(), 3);
        let lifts: Vec<f64> = rep.policies.iter().map(|p| p.expected_lifts).collect();
        assert!(lifts[0] <= lifts[1] && lifts[1] < lifts[2], "{lifts:?}");
        let t = table(&rep);
        assert_eq!(t.lines().count(), 4, "{t}");
        let c = chart(&rep, 10);
        assert_eq!(c.categories, ["optimal", "naive", "single"]);
        let e = c.series[0].errors.as_ref().unwrap();
        assert!(
            e.iter()
                .zip(&c.series[0].values)
                .all(|(e, v)| e.0 <= *v + 0.5 && *v - 0.5 <= e.1)
        );
    }

    #[test]
    fn a_bad_policy_names_its_index() {
        let mut s = small();
        s.policies.push("nonsense-policy".into());
        let e = run_mdp(&s).unwrap_err().to_string();
        assert!(e.contains("mdp.policies[3]"), "{e}");
    }
}
