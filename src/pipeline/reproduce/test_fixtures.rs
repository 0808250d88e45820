//! Report fixtures shared by the unit tests of the report's tables and checks.

use super::evaluate::CellOutcome;
use super::report::{ReproduceReport, Table3Row};
use super::scale::Scale;
use mogt_mdp::Estimate;

/// A sim SFR Table III row with `lifts` measured (CI +-0.5) and `model` expected.
pub fn row(approach: &str, lifts: f64, model: f64) -> Table3Row {
    let e = |m: f64| Estimate {
        mean: m,
        ci_low: m - 0.5,
        ci_high: m + 0.5,
    };
    Table3Row {
        outcome: CellOutcome {
            approach: approach.into(),
            routine: "sfr".into(),
            domain: "sim".into(),
            episodes: 10,
            lifts: e(lifts),
            transfers: e(lifts - 1.0),
            success: e(1.0),
        },
        model_expected_lifts: model,
        model_expected_transfers: model - 1.0,
        model_expected_success: 1.0,
        robot_time_s: Some(e(20.0)),
        paper_lifts: Some(7.6),
        paper_transfers: Some(6.0),
        dropped_per_episode: Some(1.5),
        shakes_per_episode: Some(0.25),
    }
}

/// A quick sim report whose MDP-MOGT row measures `mdp_lifts` (naive: 7, expected 9).
pub fn report(mdp_lifts: f64) -> ReproduceReport {
    ReproduceReport {
        scale: Scale::Quick,
        seed: 0,
        target: 10,
        domains: vec!["sim".into()],
        table1: Default::default(),
        table1_by_domain: Default::default(),
        table2: Default::default(),
        transfer: Default::default(),
        transfer_counterfactual: Default::default(),
        vote_labels: "counterfactual".into(),
        table3: vec![row("mdp", mdp_lifts, 6.0), row("naive", 7.0, 9.0)],
        reductions: Vec::new(),
        transitions: Default::default(),
        model_piles: vec![30, 25, 20],
        episode_pmfs: [46, 48],
        vote_check: Default::default(),
        paired: Vec::new(),
        checks: Vec::new(),
    }
}
