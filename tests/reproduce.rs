//! `mogt reproduce` (docs/reproduce.md): the CLI contract, the report.json schema the issue
//! names, and stage caching (an unchanged config reuses every stage, a changed one recomputes
//! that stage and those after it), on the hidden `test` scale.

mod common;
use common::*;

use mogt::pipeline::reproduce::{ReproduceConfig, Scale, StageStatus, reproduce};
use mogt_envs::world::Domain;

#[test]
fn cli_lists_the_contract_flags_and_rejects_bad_values() {
    let help = run_ok(&["reproduce", "--help"]);
    for flag in [
        "--scale", "--domain", "--out", "--seed", "quick", "paper", "both",
    ] {
        assert!(help.contains(flag), "{flag} missing from:\n{help}");
    }
    assert!(!run(&["reproduce", "--scale", "fast"]).status.success());
    assert!(!run(&["reproduce", "--domain", "moon"]).status.success());
}

fn statuses(o: &mogt::pipeline::reproduce::ReproduceOutcome) -> Vec<(String, StageStatus)> {
    o.stages.iter().map(|(n, s, _)| (n.clone(), *s)).collect()
}

fn computed(o: &mogt::pipeline::reproduce::ReproduceOutcome) -> Vec<String> {
    statuses(o)
        .into_iter()
        .filter(|(_, s)| *s == StageStatus::Computed)
        .map(|(n, _)| n)
        .collect()
}

#[test]
fn test_scale_writes_the_schema_and_caches_stages_by_config() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("run");
    let out_s = s(&out);
    // The CLI run: the report's tables on stdout, report.json with the issue's field names.
    let stdout = run_ok(&[
        "reproduce",
        "--scale",
        "test",
        "--domain",
        "sim",
        "--out",
        out_s,
        "--seed",
        "3",
    ]);
    for t in ["Table I", "Table II", "Table III"] {
        assert!(stdout.contains(t), "{t} missing from:\n{stdout}");
    }
    let text = std::fs::read_to_string(out.join("report.json")).expect("report.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let bepg = &v["table1"]["BEPG"];
    assert!(bepg["probs"].as_array().is_some_and(|p| !p.is_empty()));
    assert!(bepg["mean"].as_f64().is_some() && bepg["trials"].as_u64() == Some(4));
    assert!(v["table1"]["MCPG"]["probs"].is_array());
    for m in ["non_zero", "one", "two", "three", "at_least_two"] {
        let e = &v["table2"]["sim"][m];
        assert!(
            e["precision"].is_number() && e["recall"].is_number(),
            "{m}: {e}"
        );
        assert!(e["rmse"].is_number() || e["rmse"].is_null(), "{m}: {e}");
        // The second label kind, from the synergy trials' counterfactual labels.
        let c = &v["table2"]["sim_counterfactual"][m];
        assert!(c["precision"].is_number(), "{m}: {c}");
    }
    // The voting rule loads the counterfactual models, and says so.
    assert_eq!(v["vote_labels"], "counterfactual");
    assert!(
        stdout.contains("loads the counterfactual models"),
        "{stdout}"
    );
    let ds = mogt_estimators::Dataset::load(&out.join("dataset").join("sim")).expect("dataset");
    assert!(ds.0.routine.contains(&1), "synergy rows in the sim dataset");
    assert!(
        ds.0.label_counterfactual
            .iter()
            .any(|&c| c != mogt_estimators::dataset::NOT_MEASURED)
    );
    let rows = v["table3"].as_array().expect("table3");
    let approaches: std::collections::BTreeSet<&str> =
        rows.iter().filter_map(|r| r["approach"].as_str()).collect();
    assert_eq!(
        approaches,
        ["mdp", "naive", "single_ideal", "single_measured"].into()
    );
    for r in rows {
        assert!(
            matches!(r["routine"].as_str(), Some("sfr" | "models")),
            "{r}"
        );
        assert_eq!(r["domain"], "sim");
        assert!(r["episodes"].is_u64());
        for k in ["lifts", "transfers", "success"] {
            for f in ["mean", "ci_low", "ci_high"] {
                assert!(r[k][f].is_number(), "{k}.{f} in {r}");
            }
        }
        assert!(r["model_expected_lifts"].is_number() && r["model_expected_transfers"].is_number());
    }
    let ideal = rows
        .iter()
        .find(|r| r["approach"] == "single_ideal")
        .expect("ideal");
    assert_eq!(ideal["lifts"]["mean"], 3.0, "the test scale's target");
    for f in [
        "table1_sim.png",
        "table1_sim.svg",
        "table3_sim.png",
        "learning_curves_sim.png",
    ] {
        assert!(
            out.join("figures")
                .join(f)
                .metadata()
                .is_ok_and(|m| m.len() > 500),
            "{f}"
        );
    }

    // `mogt train --compare` scores the compared models against the `--label` column: on the
    // counterfactual label its figures for the sim models are their own test metrics.
    let cf_models = out.join("train").join("models_counterfactual");
    let scored = dir.path().join("scored");
    run_ok(&[
        "train",
        s(&out.join("dataset").join("sim")),
        "--out",
        s(&scored),
        "--label",
        "counterfactual",
        "--epochs",
        "1",
        "--learning-rate",
        "3e-4",
        "--compare",
        s(&cf_models),
    ]);
    let md = std::fs::read_to_string(scored.join("transfer.md")).expect("transfer.md");
    let own: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(cf_models.join("models.json")).expect("models.json"),
    )
    .expect("json");
    for m in ["non_zero", "one", "two", "three", "at_least_two"] {
        let t = &own["models"][m]["test"];
        let cell = format!(
            "{:.1} % [",
            100.0 * t["precision"].as_f64().expect("precision")
        );
        let line = md
            .lines()
            .find(|l| l.starts_with(&format!("| {m} |")))
            .expect("row");
        assert!(line.contains(&cell), "{m}: {cell} not in {line}");
    }
    let scored_json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(scored.join("models.json")).expect("models.json"),
    )
    .expect("json");
    assert_eq!(scored_json["config"]["fit"]["learning_rate"], 3e-4);
    assert!(
        !run(&[
            "train",
            s(&out.join("dataset").join("sim")),
            "--out",
            s(&dir.path().join("bad")),
            "--learning-rate=0"
        ])
        .status
        .success()
    );

    // Unchanged config: nothing recomputed, the same report.
    let cfg = ReproduceConfig::of(Scale::Test, 3, vec![Domain::Sim]);
    let again = reproduce(&cfg, &out).expect("rerun");
    assert!(computed(&again).is_empty(), "{:?}", statuses(&again));
    assert_eq!(
        std::fs::read_to_string(out.join("report.json")).expect("r"),
        text
    );

    // A changed evaluation: only that stage recomputes.
    let mut more = cfg.clone();
    more.evaluation.episodes = 3;
    let o = reproduce(&more, &out).expect("changed evaluation");
    assert_eq!(computed(&o), ["evaluate"]);
    let v2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).expect("r"))
            .expect("json");
    let mdp = v2["table3"]
        .as_array()
        .and_then(|a| a.iter().find(|r| r["approach"] == "mdp"))
        .expect("mdp row");
    assert_eq!(mdp["episodes"], 3);

    // A changed training: train and every stage after it, not the sweep, selection or dataset.
    let mut tr = more.clone();
    tr.train.fit.epochs = 2;
    let o = reproduce(&tr, &out).expect("changed training");
    assert_eq!(computed(&o), ["train", "transitions", "solve", "evaluate"]);

    // An interrupted stage (no stage.json) is recomputed; its key is unchanged, so the stages
    // after it are reused.
    std::fs::remove_file(out.join("solve").join("stage.json")).expect("rm");
    let before = std::fs::read_to_string(out.join("report.json")).expect("r");
    let o = reproduce(&tr, &out).expect("resume");
    assert_eq!(computed(&o), ["solve"]);
    assert_eq!(
        std::fs::read_to_string(out.join("report.json")).expect("r"),
        before
    );
}

#[test]
fn the_report_is_the_same_on_one_and_two_threads() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = ReproduceConfig::of(Scale::Test, 11, vec![Domain::Sim, Domain::Real]);
    let run = |threads: usize| {
        let out = dir.path().join(format!("t{threads}"));
        mogt_envs::threads::with_threads(Some(threads), || reproduce(&cfg, &out))
            .expect("pool")
            .expect("reproduce");
        std::fs::read_to_string(out.join("report.json")).expect("report.json")
    };
    let one = run(1);
    assert!(one.contains("\"real\""), "both domains reported");
    assert_eq!(one, run(2));
}

#[test]
fn units_run_apart_and_out_of_order_give_the_serial_report() {
    use mogt::pipeline::reproduce::{FanOut, WorkUnit, prepare, run_unit};
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = ReproduceConfig::of(Scale::Test, 5, vec![Domain::Sim, Domain::Real]);
    let serial = reproduce(&cfg, &dir.path().join("serial")).expect("serial");
    let out = dir.path().join("units");
    let sim = WorkUnit::Transitions {
        domain: "sim".into(),
    };
    let err = run_unit(&cfg, &out, &sim).expect_err("stage not open yet");
    assert!(err.to_string().contains("prepare"), "{err}");
    let mut counts = Vec::new();
    for stage in [FanOut::Transitions, FanOut::Evaluate] {
        let units = prepare(&cfg, &out, stage).expect("prepare");
        counts.push(units.len());
        for u in units.iter().rev() {
            let file = run_unit(&cfg, &out, u).expect("unit");
            assert!(file.exists(), "{}", file.display());
        }
        assert!(prepare(&cfg, &out, stage).expect("again").is_empty());
    }
    // Two domains; per domain and routine the mdp, naive and single-measured cells.
    assert_eq!(counts, [2, 12]);
    let moon = WorkUnit::Transitions {
        domain: "moon".into(),
    };
    assert!(run_unit(&cfg, &out, &moon).is_err());
    let o = reproduce(&cfg, &out).expect("finish");
    assert_eq!(computed(&o), ["evaluate"]);
    assert_eq!(o.report, serial.report);
    // The finished stages hand out nothing.
    assert!(
        prepare(&cfg, &out, FanOut::Evaluate)
            .expect("done")
            .is_empty()
    );
}
