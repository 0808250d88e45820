//! `report.md` of `mogt reproduce`: Tables I, II and III, each cell ours [95 % CI] beside the
//! paper's value, the reductions against single-object picking, and the acceptance checks.

use super::estimators::{TRANSFER_SETS, TransferComparison};
use super::report::{Check, ReproduceReport, Table1Entry, Table2Entry, Table3Row};
use super::scale::Scale;
use mogt_envs::grasp::estimator::EstimatorModel;
use mogt_envs::grasp::{GraspRole, GraspTypes};
use mogt_mdp::Estimate;
use std::fmt::Write as _;

fn ci(e: &Estimate, digits: usize) -> String {
    format!(
        "{:.d$} [{:.d$}, {:.d$}]",
        e.mean,
        e.ci_low,
        e.ci_high,
        d = digits
    )
}

fn pct_ci(p: f64, c: [f64; 2]) -> String {
    format!(
        "{:.0} % [{:.0}, {:.0}]",
        100.0 * p,
        100.0 * c[0],
        100.0 * c[1]
    )
}

fn table1(s: &mut String, name: &str, t: &std::collections::BTreeMap<String, Table1Entry>) {
    let _ = writeln!(
        s,
        "\n### Table I ({name}): BEPG vs MCPG, SFR, depth aim (oracle aim beside)\n"
    );
    let _ = writeln!(
        s,
        "| spheres | BEPG ours [95 % CI] | BEPG oracle | BEPG paper | MCPG ours [95 % CI] | MCPG oracle | MCPG paper |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    let (b, m) = (t.get("BEPG"), t.get("MCPG"));
    let len = [b, m]
        .iter()
        .flatten()
        .map(|e| e.probs.len().max(e.paper_probs.len()))
        .max()
        .unwrap_or(0);
    let cell = |e: Option<&Table1Entry>, k: usize| match e {
        Some(e) => {
            let ours = e.probs.get(k).map_or("0 %".into(), |&p| {
                pct_ci(p, e.probs_ci.get(k).copied().unwrap_or([p, p]))
            });
            let oracle = e.oracle.as_ref().map_or("-".into(), |o| {
                format!("{:.0} %", 100.0 * o.probs.get(k).copied().unwrap_or(0.0))
            });
            let paper = format!(
                "{:.0} %",
                100.0 * e.paper_probs.get(k).copied().unwrap_or(0.0)
            );
            format!("{ours} | {oracle} | {paper}")
        }
        None => "- | - | -".into(),
    };
    for k in 0..len {
        let _ = writeln!(s, "| {k} | {} | {} |", cell(b, k), cell(m, k));
    }
    let mean = |e: Option<&Table1Entry>, paper: f64| match e {
        Some(e) => format!(
            "{:.2} [{:.2}, {:.2}] | {} | {paper:.2}",
            e.mean,
            e.mean_ci[0],
            e.mean_ci[1],
            e.oracle
                .as_ref()
                .map_or("-".into(), |o| format!("{:.2}", o.mean))
        ),
        None => "- | - | -".into(),
    };
    let _ = writeln!(s, "| mean | {} | {} |", mean(b, 2.54), mean(m, 0.30));
    let trials = |e: Option<&Table1Entry>| e.map_or(0, |e| e.trials);
    let _ = writeln!(
        s,
        "| trials | {} | | 10 | {} | | 10 |",
        trials(b),
        trials(m)
    );
}

fn table3_row(s: &mut String, r: &Table3Row) {
    let paper = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.1}"));
    let time = r
        .robot_time_s
        .as_ref()
        .map_or("-".into(), |t| format!("{:.1}", t.mean));
    let _ = writeln!(
        s,
        "| {} | {} | {} | {} | {} ({:.2}) | {} | {} ({:.2}) | {} | {} ({:.1} %) | {} |",
        r.outcome.approach,
        r.outcome.routine,
        r.outcome.domain,
        r.outcome.episodes,
        ci(&r.outcome.lifts, 2),
        r.model_expected_lifts,
        paper(r.paper_lifts),
        ci(&r.outcome.transfers, 2),
        r.model_expected_transfers,
        paper(r.paper_transfers),
        pct_ci(
            r.outcome.success.mean,
            [r.outcome.success.ci_low, r.outcome.success.ci_high]
        ),
        100.0 * r.model_expected_success,
        time
    );
}

/// The whole Markdown report.
#[must_use]
pub fn markdown(r: &ReproduceReport) -> String {
    let mut s = String::from("# mogt reproduce: Tables I-III beside the paper\n\n");
    let _ = writeln!(
        s,
        "Scale `{:?}`, seed {}, target {}, domains {}. Every figure is measured by this run \
         (stage outputs under this directory; docs/reproduce.md).",
        r.scale,
        r.seed,
        r.target,
        r.domains.join(", ")
    );
    if r.scale != Scale::Paper {
        let eps = r
            .table3
            .iter()
            .map(|x| x.outcome.episodes)
            .max()
            .unwrap_or(0);
        let asks = if eps >= 200 {
            "the issue's >= 200"
        } else {
            "the issue asks >= 200"
        };
        let _ = writeln!(
            s,
            "\n**Not the paper scale**: at most {eps} physics episodes per Table III cell ({asks}, \
             `--scale paper` runs 1,000), fewer trials per grasp type and a smaller sweep. \
             Intervals are correspondingly wide."
        );
    }
    for (d, t) in &r.table1_by_domain {
        table1(&mut s, d, t);
    }
    let _ = writeln!(
        s,
        "\n### Table II: estimator precision / recall / RMSE on the test split (paper beside)\n"
    );
    let _ = writeln!(
        s,
        "| domain | model | precision ours [95 % CI] | paper | recall | RMSE ours | RMSE paper | test rows |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for (d, models) in &r.table2 {
        let label = match d.as_str() {
            "real" => "real (fine-tuned)",
            "sim_counterfactual" => "sim, counterfactual labels",
            "real_counterfactual" => "real (fine-tuned), counterfactual labels",
            other => other,
        };
        for (m, e) in models {
            let rmse = |x: Option<f64>| x.map_or("NA".into(), |v| format!("{v:.2}"));
            let _ = writeln!(
                s,
                "| {label} | {m} | {} | {:.2} % | {:.2} | {} | {} | {} |",
                pct_ci(e.precision, e.precision_ci),
                100.0 * e.paper_precision,
                e.recall,
                rmse(e.rmse),
                rmse(e.paper_rmse),
                e.samples
            );
        }
    }
    let _ = writeln!(
        s,
        "\nFinal labels: the count held after each trial's own lift, on every row of the trial \
         (the paper's labelling). Counterfactual labels: the count a lift at that step would \
         hold, measured in the synergy trials by forking the world, lifting and going back; \
         test rows are the labelled ones only. The voting rule of Table III's `models` routine \
         loads the {} models (`transitions.vote_labels`): the vote asks whether a lift now \
         would hold the target, which is what a counterfactual label says and a final label \
         (the same count on every step of a trial) does not; measured in the quick run, the \
         final-label models made the `models` routine need more lifts than SFR \
         (docs/reproduce.md).",
        r.vote_labels
    );
    transfer_table(&mut s, r);
    super::vote_check::markdown(&mut s, &r.vote_check);
    let _ = writeln!(
        s,
        "\n### Table III: Algorithm 1 in physics, target {} (model expectation in parentheses)\n",
        r.target
    );
    let piles: Vec<String> = r.model_piles.iter().map(u32::to_string).collect();
    let [from_episodes, pmfs] = r.episode_pmfs;
    let _ = writeln!(
        s,
        "The model: MOGT over (transferred, objects left), each lift's pmf and carry drops those \
         of the nearest pile-size bin ({} objects); {from_episodes} of its {pmfs} bin x grasp \
         type pmfs come from lifts inside random-type episodes, the others from fresh piles \
         (docs/reproduce.md).\n",
        piles.join(", ")
    );
    let _ = writeln!(
        s,
        "The model: MOGT over (transferred, objects left), each lift's pmf the one measured on \
         the nearest of the fresh piles of {} objects (docs/reproduce.md).\n",
        piles.join(", ")
    );
    let _ = writeln!(
        s,
        "| approach | routine | domain | episodes | lifts ours [95 % CI] (model) | lifts paper | transfers ours [95 % CI] (model) | transfers paper | success [95 % CI] (model) | robot time / episode, s |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for row in &r.table3 {
        table3_row(&mut s, row);
    }
    let _ = writeln!(
        s,
        "\n### MDP-MOGT against single-object picking (ideal: n lifts, n transfers)\n"
    );
    let _ = writeln!(
        s,
        "| routine | domain | lifts reduction | transfers reduction | paper (models, real) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for x in &r.reductions {
        let _ = writeln!(
            s,
            "| {} | {} | {:.0} % | {:.0} % | {:.0} % / {:.0} % |",
            x.routine,
            x.domain,
            x.lifts_pct,
            x.transfers_pct,
            x.paper_lifts_pct,
            x.paper_transfers_pct
        );
    }
    let _ = writeln!(
        s,
        "\n### Checks (the issue's acceptance list, on this run)\n"
    );
    for c in &r.checks {
        let mark = if c.passed { "yes" } else { "**no**" };
        let _ = writeln!(s, "- {mark}: {} ({})", c.name, c.detail);
    }
    s
}

fn row<'a>(r: &'a ReproduceReport, a: &str, routine: &str, d: &str) -> Option<&'a Table3Row> {
    r.table3
        .iter()
        .find(|x| x.outcome.approach == a && x.outcome.routine == routine && x.outcome.domain == d)
}

/// The sim -> real transfer comparisons (final labels, then counterfactual), when the run has
/// them.
fn transfer_table(s: &mut String, r: &ReproduceReport) {
    for (set, label) in [
        (&r.transfer, "final labels"),
        (&r.transfer_counterfactual, "counterfactual labels"),
    ] {
        transfer_table_of(s, set, label);
    }
}

fn transfer_table_of(s: &mut String, set: &TransferComparison, label: &str) {
    if set.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\n### Sim -> real transfer: the three model sets on the Real test split ({label})\n"
    );
    let _ = writeln!(
        s,
        "| model | sim-only [95 % CI] | Real-only | fine-tuned | paper real |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for m in EstimatorModel::ALL {
        let cell = |name: &str| {
            set.get(name)
                .and_then(|x| x.get(m.name()))
                .map_or("-".to_string(), |t| {
                    format!(
                        "{} (recall {:.2})",
                        pct_ci(t.precision, t.precision_ci95),
                        t.recall
                    )
                })
        };
        let (_, paper, _, _) = mogt_estimators::table::paper(m);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {paper:.2} % |",
            m.name(),
            cell(TRANSFER_SETS[0]),
            cell(TRANSFER_SETS[1]),
            cell(TRANSFER_SETS[2])
        );
    }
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
                let (ok, detail) = at_or_below(m, n);
                push(
                    format!("MDP-MOGT lifts and transfers <= naive ({routine}, {d})"),
                    ok,
                    detail,
                );
            }
        }
        for a in ["mdp", "naive"] {
            if let (Some(m), Some(s)) = (row(r, a, "models", d), row(r, a, "sfr", d)) {
                let (ok, detail) = at_or_below(m, s);
                push(
                    format!("{a}: estimator routine's lifts and transfers <= SFR's ({d})"),
                    ok,
                    detail,
                );
            }
        }
    }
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
                 share) and the bin was shaken {:.2} times; the model's pmfs come from isolated \
                 trials on fresh piles, not from the pile an episode leaves behind",
                x.outcome.lifts.mean - x.model_expected_lifts,
                x.outcome.transfers.mean - x.model_expected_transfers,
                x.dropped_per_episode.unwrap_or(0.0),
                x.shakes_per_episode.unwrap_or(0.0)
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

/// Whether row `a` needs at most `b`'s mean lifts and transfers, and the figures compared.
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

fn at_or_below(a: &Table3Row, b: &Table3Row) -> (bool, String) {
    (
        a.outcome.lifts.mean <= b.outcome.lifts.mean
            && a.outcome.transfers.mean <= b.outcome.transfers.mean,
        format!(
            "lifts {:.2} vs {:.2}, transfers {:.2} vs {:.2}; the model expects lifts {:.2} vs \
             {:.2}, transfers {:.2} vs {:.2}",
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
    use crate::pipeline::reproduce::evaluate::CellOutcome;

    fn row(approach: &str, lifts: f64, model: f64) -> Table3Row {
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

    fn report(mdp_lifts: f64) -> ReproduceReport {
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
            checks: Vec::new(),
        }
    }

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

    #[test]
    fn markdown_shows_ours_with_the_interval_beside_the_papers_value() {
        let md = markdown(&report(6.0));
        assert!(md.contains("### Table III"), "{md}");
        assert!(
            md.contains("| mdp | sfr | sim | 10 | 6.00 [5.50, 6.50] (6.00) | 7.6 |"),
            "{md}"
        );
        assert!(md.contains("Not the paper scale"), "{md}");
        assert!(
            md.contains("nearest pile-size bin (30, 25, 20 objects)"),
            "{md}"
        );
        assert!(md.contains("46 of its 48 bin x grasp type pmfs"), "{md}");
    }
}
