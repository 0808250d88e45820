//! The report's checks: the issues' acceptance items evaluated on one run (`report.json`
//! `checks`, the report's last section).

use super::estimators::{TRANSFER_SETS, TransferComparison};
use super::paired::{self, CellKey};
use super::report::{Check, ReproduceReport, Table2Entry, Table3Row};
use mogt_envs::grasp::estimator::EstimatorModel;
use mogt_envs::grasp::{GraspRole, GraspTypes};
use mogt_mdp::Estimate;

fn row<'a>(r: &'a ReproduceReport, a: &str, routine: &str, d: &str) -> Option<&'a Table3Row> {
    r.table3
        .iter()
        .find(|x| x.outcome.approach == a && x.outcome.routine == routine && x.outcome.domain == d)
}

/// The models (by name) whose fine-tuned precision beats both the sim-only and the Real-only
/// sets' in `set`; none when a set is missing.
fn fine_tuned_wins(set: &TransferComparison) -> Option<Vec<&'static str>> {
    let [Some(sim), Some(real), Some(tuned)] = TRANSFER_SETS.map(|k| set.get(k)) else {
        return None;
    };
    let p = |x: &std::collections::BTreeMap<String, mogt_estimators::metrics::Metrics>,
             m: EstimatorModel| x.get(m.name()).map_or(f64::NAN, |t| t.precision);
    Some(
        EstimatorModel::ALL
            .into_iter()
            .filter(|&m| p(tuned, m) > p(sim, m) && p(tuned, m) > p(real, m))
            .map(EstimatorModel::name)
            .collect(),
    )
}

/// The acceptance checks that this run's figures can decide.
pub fn checks(r: &ReproduceReport, types: &GraspTypes) -> Vec<Check> {
    let mut out = Vec::new();
    let mut push = |name: String, passed: bool, detail: String| {
        out.push(Check {
            name,
            passed,
            detail,
        });
    };
    for (set, label) in [
        (&r.transfer, "final"),
        (&r.transfer_counterfactual, "counterfactual"),
    ] {
        if let Some(wins) = fine_tuned_wins(set) {
            push(
                format!(
                    "fine-tuned models beat sim-only and Real-only in precision for >= 4 of 5 \
                     (Real test split, {label} labels)"
                ),
                wins.len() >= 4,
                format!("{} of 5: {}", wins.len(), wins.join(", ")),
            );
        }
    }
    for (key, label) in [("sim", "final"), ("sim_counterfactual", "counterfactual")] {
        if let Some(models) = r.table2.get(key) {
            let (passed, detail) = table2_floor(models);
            push(
                format!(
                    "each sim estimator's test precision >= the paper's simulation column with \
                     recall >= 0.5 ({label} labels)"
                ),
                passed,
                detail,
            );
        }
    }
    if let Some((name, passed, detail)) = super::vote_check::acceptance(&r.vote_check) {
        push(name, passed, detail);
    }
    let bepg = types.grasps.iter().find(|g| g.role == GraspRole::Bepg);
    if let Some(b) = bepg {
        // Under its synergy: the routine both Table III routines run from each pre-grasp.
        let best = types
            .grasps
            .iter()
            .all(|g| g.synergy_outcome.mean <= b.synergy_outcome.mean + 1e-12);
        let others: Vec<String> = types
            .grasps
            .iter()
            .filter(|g| g.role != GraspRole::Bepg)
            .map(|g| format!("{} {:.2}", g.name, g.synergy_outcome.mean))
            .collect();
        push(
            "BEPG is the selected grasp with the highest mean count (selection's synergy trials)"
                .into(),
            best,
            format!("BEPG {:.2}; {}", b.synergy_outcome.mean, others.join(", ")),
        );
    }
    for (key, outcomes) in &r.transitions {
        for o in outcomes {
            let Some(k) = o
                .name
                .strip_prefix("cppg")
                .and_then(|k| k.parse::<usize>().ok())
            else {
                continue;
            };
            let mode = (0..o.counts.len()).max_by_key(|&i| (o.counts[i], std::cmp::Reverse(i)));
            push(
                format!("{}'s most likely outcome is {k} ({key})", o.name),
                mode == Some(k),
                format!("counts {:?}", o.counts),
            );
        }
    }
    for d in &r.domains {
        for routine in super::ROUTINES {
            if let (Some(m), Some(n)) = (row(r, "mdp", routine, d), row(r, "naive", routine, d)) {
                let (ok, detail) = at_or_below(r, m, n);
                push(
                    format!("MDP-MOGT lifts and transfers <= naive ({routine}, {d})"),
                    ok,
                    detail,
                );
            }
        }
        for a in ["mdp", "naive"] {
            if let (Some(m), Some(s)) = (row(r, a, "models", d), row(r, a, "sfr", d)) {
                let (ok, detail) = at_or_below(r, m, s);
                // The issue asks this of MDP-MOGT, as the paper compares its two routines; the
                // naive rule's tables differ per routine (they follow each routine's pmfs), so
                // its row is shown for information.
                let name = if a == "mdp" {
                    format!("MDP-MOGT: estimator routine's lifts and transfers <= SFR's ({d})")
                } else {
                    format!(
                        "naive (beyond the acceptance, which asks it of MDP-MOGT): estimator \
                         routine's lifts and transfers <= SFR's ({d})"
                    )
                };
                push(name, ok, detail);
            }
        }
    }
    let [from_episodes, pmfs] = r.episode_pmfs;
    let pmf_source = if from_episodes > 0 {
        format!(
            "{from_episodes} of the model's {pmfs} pmfs come from lifts inside episodes of \
             random grasp types, whose piles are not the ones this policy leaves behind (each \
             type's lifts, and a CPPG's re-grasps, disturb the pile differently), the rest \
             from fresh piles"
        )
    } else {
        "the model's pmfs come from isolated trials on fresh piles, not from the pile an \
         episode leaves behind"
            .to_string()
    };
    for x in r.table3.iter().filter(|x| x.outcome.episodes > 0) {
        let inside = |e: &Estimate, v: f64| e.ci_low <= v && v <= e.ci_high;
        let ok = inside(&x.outcome.lifts, x.model_expected_lifts)
            && inside(&x.outcome.transfers, x.model_expected_transfers);
        push(
            format!(
                "model expectation inside the physics CIs ({} {} {})",
                x.outcome.approach, x.outcome.routine, x.outcome.domain
            ),
            ok,
            format!(
                "gap lifts {:+.2}, transfers {:+.2} (physics - model); in physics {:.2} objects \
                 per episode fell out in the carry (the model has each type's measured drop \
                 share) and the bin was shaken {:.2} times (the model has no shakes); {}",
                x.outcome.lifts.mean - x.model_expected_lifts,
                x.outcome.transfers.mean - x.model_expected_transfers,
                x.dropped_per_episode.unwrap_or(0.0),
                x.shakes_per_episode.unwrap_or(0.0),
                pmf_source
            ),
        );
        if x.outcome.approach != "single_measured" {
            push(
                format!(
                    "exactly the target in >= 99 % ({} {} {})",
                    x.outcome.approach, x.outcome.routine, x.outcome.domain
                ),
                x.outcome.success.mean >= 0.99,
                format!(
                    "{:.1} % of {}",
                    100.0 * x.outcome.success.mean,
                    x.outcome.episodes
                ),
            );
        }
    }
    if let Some(b) = r.table1.get("BEPG") {
        push(
            "BEPG with the depth aim averages >= 2.0 spheres (paper 2.54)".into(),
            b.mean >= 2.0,
            format!(
                "{:.2} over {} trials; oracle {}",
                b.mean,
                b.trials,
                b.oracle
                    .as_ref()
                    .map_or("-".into(), |o| format!("{:.2}", o.mean))
            ),
        );
    }
    out
}

/// Table II's floor on one label kind: every model at or above the paper's precision with a
/// test recall of at least 0.5 (three decimals shown: the table rounds 0.498 to 0.50).
fn table2_floor(models: &std::collections::BTreeMap<String, Table2Entry>) -> (bool, String) {
    let short: Vec<String> = models
        .iter()
        .filter(|(_, e)| e.precision < e.paper_precision || e.recall < 0.5)
        .map(|(m, e)| {
            format!(
                "{m} {:.1} % at recall {:.3} (paper {:.2} %)",
                100.0 * e.precision,
                e.recall,
                100.0 * e.paper_precision
            )
        })
        .collect();
    if short.is_empty() {
        (true, format!("all {} models", models.len()))
    } else {
        (false, format!("short: {}", short.join(", ")))
    }
}

/// Whether row `a` needs at most `b`'s mean lifts and transfers, and the figures compared
/// (with their paired difference on the same piles, where the report has it).
fn at_or_below(r: &ReproduceReport, a: &Table3Row, b: &Table3Row) -> (bool, String) {
    let key =
        |x: &Table3Row| CellKey::new(&x.outcome.approach, &x.outcome.routine, &x.outcome.domain);
    let paired = paired::find(&r.paired, &key(a), &key(b)).map_or(String::new(), |p| {
        format!("; paired on the same piles {}", p.summary())
    });
    (
        a.outcome.lifts.mean <= b.outcome.lifts.mean
            && a.outcome.transfers.mean <= b.outcome.transfers.mean,
        format!(
            "lifts {:.2} vs {:.2}, transfers {:.2} vs {:.2}{paired}; the model expects lifts \
             {:.2} vs {:.2}, transfers {:.2} vs {:.2}",
            a.outcome.lifts.mean,
            b.outcome.lifts.mean,
            a.outcome.transfers.mean,
            b.outcome.transfers.mean,
            a.model_expected_lifts,
            b.model_expected_lifts,
            a.model_expected_transfers,
            b.model_expected_transfers
        ),
    )
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::pipeline::reproduce::test_fixtures::report;

    fn check<'a>(c: &'a [Check], prefix: &str) -> &'a Check {
        c.iter().find(|c| c.name.starts_with(prefix)).unwrap()
    }

    #[test]
    fn the_table2_floor_needs_the_paper_precision_and_half_the_positives() {
        let e = |precision: f64, recall: f64| Table2Entry {
            precision,
            recall,
            rmse: None,
            precision_ci: [0.0, 1.0],
            samples: 100,
            paper_precision: 0.6718,
            paper_rmse: None,
        };
        let mut m = std::collections::BTreeMap::new();
        m.insert("two".to_string(), e(0.70, 0.54));
        assert!(table2_floor(&m).0);
        // 0.498 rounds to 0.50 in the table but is short of the floor.
        m.insert("three".to_string(), e(0.70, 0.498));
        let (passed, detail) = table2_floor(&m);
        assert!(
            !passed && detail.contains("three") && detail.contains("0.498"),
            "{detail}"
        );
        m.insert("three".to_string(), e(0.67, 0.9));
        assert!(!table2_floor(&m).0, "precision under the paper's");
    }

    #[test]
    fn checks_compare_mdp_with_naive_and_the_model_with_the_intervals() {
        let types = GraspTypes::default();
        let good = checks(&report(6.0), &types);
        assert!(check(&good, "MDP-MOGT lifts and transfers <= naive").passed);
        let m = check(&good, "model expectation inside the physics CIs (mdp");
        assert!(m.passed, "{m:?}");
        let n = check(&good, "model expectation inside the physics CIs (naive");
        assert!(!n.passed && n.detail.contains("-2.00"), "{n:?}");
        let bad = checks(&report(8.0), &types);
        assert!(!check(&bad, "MDP-MOGT lifts and transfers <= naive").passed);
    }
}
