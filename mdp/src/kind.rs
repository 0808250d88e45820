//! Which of the two MODEL.json forms a document is, and solving either one: the single entry
//! point that `mogt solve` and Python's `mogt.mdp.solve` share, so both accept the same models
//! and default to the same solver (docs/mdp.md).

use crate::error::Result;
use crate::model::MogtMdp;
use crate::pile::{PileMdp, PileSolutionReport};
use crate::report::SolutionReport;
use crate::solve::{SolveOptions, SolverKind, solve};
use serde::Serialize;

/// The solver used when none is named: one backward pass, exact on the monotone models that
/// every MODEL.json describes.
pub const DEFAULT_SOLVER: SolverKind = SolverKind::Exact;

/// The two forms of MODEL.json.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// The paper's model: the state is the count transferred ([`MogtMdp`]).
    Mogt,
    /// The pile-aware model, told apart by a top-level `source` field ([`PileMdp`]).
    Pile,
}

impl ModelKind {
    /// The form of `text`. Text that is not a JSON object counts as [`ModelKind::Mogt`], whose
    /// parser then reports what is wrong with it.
    #[must_use]
    pub fn detect(text: &str) -> Self {
        // parse_object also reads documents with NaN tokens, so their errors come from the
        // parser of their own form.
        let has_source =
            crate::json::parse_object(text, "model").is_ok_and(|m| m.contains_key("source"));
        if has_source { Self::Pile } else { Self::Mogt }
    }
}

/// SOLUTION.json of either model form; serialises as the inner report, unchanged.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum AnySolutionReport {
    /// The solution of a [`MogtMdp`].
    Mogt(SolutionReport),
    /// The solution of a [`PileMdp`].
    Pile(PileSolutionReport),
}

/// Parses MODEL.json of either form, solves it with `solver` and returns its SOLUTION.json
/// content (what `mogt solve` prints).
///
/// # Errors
/// A malformed or inconsistent model, or a solver failure.
pub fn solve_model_json(model_json: &str, solver: SolverKind) -> Result<AnySolutionReport> {
    let opts = SolveOptions::default();
    match ModelKind::detect(model_json) {
        ModelKind::Mogt => {
            let model = MogtMdp::from_json_str(model_json)?;
            let sol = solve(&model, solver, &opts)?;
            SolutionReport::new(&model, &sol).map(AnySolutionReport::Mogt)
        }
        ModelKind::Pile => {
            let model = PileMdp::from_json_str(model_json)?;
            let sol = solve(&model, solver, &opts)?;
            PileSolutionReport::new(&model, &sol).map(AnySolutionReport::Pile)
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const MOGT: &str = r#"{"n": 3, "actions": [{"name": "a", "probs": [0.2, 0.5, 0.3]}]}"#;
    const PILE: &str =
        r#"{"n": 3, "source": 5, "actions": [{"name": "a", "probs": [0.2, 0.5, 0.3]}]}"#;

    #[test]
    fn detect_tells_the_forms_apart_by_source() {
        assert_eq!(ModelKind::detect(MOGT), ModelKind::Mogt);
        assert_eq!(ModelKind::detect(PILE), ModelKind::Pile);
        assert_eq!(ModelKind::detect("not json"), ModelKind::Mogt);
        assert_eq!(ModelKind::detect("[1, 2]"), ModelKind::Mogt);
    }

    #[test]
    fn the_default_solver_is_the_one_solver_kind_defaults_to() {
        assert_eq!(DEFAULT_SOLVER, SolverKind::default());
    }

    #[test]
    fn solve_model_json_returns_the_report_of_each_form() {
        let mogt = solve_model_json(MOGT, DEFAULT_SOLVER).unwrap();
        assert!(matches!(&mogt, AnySolutionReport::Mogt(r) if r.policy.len() == 3));
        let pile = solve_model_json(PILE, DEFAULT_SOLVER).unwrap();
        let AnySolutionReport::Pile(p) = &pile else {
            panic!("not a pile report: {pile:?}")
        };
        assert_eq!(p.policy.len(), 3);
        // Untagged: the JSON is the inner report's, with no variant wrapper.
        let v = serde_json::to_value(&pile).unwrap();
        assert_eq!(v, serde_json::to_value(p).unwrap());
    }

    #[test]
    fn a_bad_pile_model_is_reported_as_one() {
        let e = solve_model_json(r#"{"n": 4, "source": 2, "actions": []}"#, DEFAULT_SOLVER)
            .unwrap_err()
            .to_string();
        assert!(e.contains("source") || e.contains("actions"), "{e}");
    }
}
