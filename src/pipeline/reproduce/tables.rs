//! `report.md` of `mogt reproduce`: Tables I, II and III, each cell ours [95 % CI] beside the
//! paper's value, the reductions against single-object picking, and the acceptance checks.

use super::estimators::{TRANSFER_SETS, TransferComparison};
use super::report::{ReproduceReport, Table1Entry, Table3Row};
use super::scale::Scale;
use mogt_envs::grasp::estimator::EstimatorModel;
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
        "| approach | routine | domain | episodes | lifts ours [95 % CI] (model) | lifts paper | transfers ours [95 % CI] (model) | transfers paper | success [95 % CI] (model) | robot time / episode, s |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for row in &r.table3 {
        table3_row(&mut s, row);
    }
    super::paired::markdown(&mut s, &r.paired);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::reproduce::test_fixtures::report;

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
