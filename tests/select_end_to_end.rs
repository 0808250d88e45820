//! `mogt sweep` then `mogt select` on a tiny grid: every output is written and consistent.

mod common;
use common::*;

#[test]
fn sweep_then_select_writes_grasps_model_table_and_plots() {
    let (tmp, cfg) = tiny_setup(2);
    let sweep = tmp.path().join("sweep");
    run_ok(&["sweep", "--config", s(&cfg), "--out", s(&sweep)]);
    let out = tmp.path().join("sel").join("grasps.json");
    run_ok(&["select", s(&sweep), "--out", s(&out), "--eval-trials", "6"]);
    let types = mogt::envs::grasp::GraspTypes::load(&out).expect("grasps.json");
    for name in ["cppg1", "cppg2", "cppg3", "bepg", "mcpg"] {
        let g = types.get(name).unwrap_or_else(|| panic!("{name} missing"));
        assert_eq!(g.sfr_outcome.trials, 6, "{name}");
        assert_eq!(
            g.synergy_outcome.trials, 6,
            "{name}: the synergy is replayed on the world"
        );
        assert!(g.synergy(&mogt::envs::world::HandSpec::default()).is_ok());
    }
    let dir = out.parent().expect("dir");
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("selection.json")).expect("selection"),
    )
    .expect("json");
    for c in report["cppg"].as_array().expect("cppg") {
        let cands = c["candidates"].as_array().expect("candidates");
        let best = cands[c["chosen"].as_u64().expect("chosen") as usize]["score"]
            .as_f64()
            .expect("score");
        assert!(
            cands
                .iter()
                .all(|x| x["score"].as_f64().expect("score") <= best)
        );
    }
    let model = std::fs::read_to_string(dir.join("model.json")).expect("model");
    let mdp = mogt::mdp::MogtMdp::from_json_str(&model).expect("model.json is a valid MODEL.json");
    assert_eq!(mdp.actions().len(), 4);
    let solved = run_ok(&["solve", s(&dir.join("model.json"))]);
    assert!(solved.contains("policy"), "{solved}");
    assert!(
        std::fs::read_to_string(dir.join("table1.md"))
            .expect("table")
            .contains("| mean |")
    );
    for png in [
        "plots/agp_spread_000.png",
        "plots/agp_spread_060.png",
        "plots/elbow_bepg.png",
        "plots/table1.png",
    ] {
        let svg = std::fs::read_to_string(dir.join(png).with_extension("svg"))
            .unwrap_or_else(|e| panic!("{png} has no SVG beside it: {e}"));
        assert!(svg.starts_with("<svg"), "{png}");
        let bytes = std::fs::read(dir.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert_eq!(&bytes[1..4], b"PNG");
    }
}

#[test]
fn run_with_a_grasp_stage_builds_the_mdp_from_measured_outcomes() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = serde_json::json!({
        "grasps": {
            "sweep": {
                "grid": {
                    "spread": {"start_deg": 0.0, "stop_deg": 60.0, "step_deg": 60.0},
                    "f12": {"start_deg": 45.0, "stop_deg": 60.0, "step_deg": 15.0},
                    "f3": {"start_deg": 30.0, "stop_deg": 60.0, "step_deg": 30.0}
                },
                "trials": 1,
                "scene": {"pile": {"count": 10, "cache_size": 2}}
            },
            "select": {"eval_trials": 5}
        },
        "mdp": {"episodes": 200}
    });
    let path = tmp.path().join("run.json");
    std::fs::write(&path, cfg.to_string()).expect("write");
    let out = tmp.path().join("out");
    run_ok(&["run", "--config", s(&path), "--out", s(&out)]);
    let model: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("grasps/model.json")).expect("model"),
    )
    .expect("json");
    let used: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("config.json")).expect("config"))
            .expect("json");
    assert_eq!(
        used["mdp"]["model"]["actions"][0]["name"],
        model["actions"][0]["name"]
    );
    assert_eq!(
        used["mdp"]["model"]["actions"].as_array().map(Vec::len),
        Some(4)
    );
    assert!(out.join("report.json").exists() && out.join("sweep/trials.csv").exists());
}
