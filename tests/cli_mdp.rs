//! `mogt solve` / `mogt evaluate` through the built binary: the CLI contract of docs/mdp.md.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;

use std::process::{Command, Output};

/// `mogt evaluate examples/paper.json --policy POLICY --episodes 0`, parsed.
fn exact_eval(policy: &str) -> serde_json::Value {
    let model = paper();
    json(&run(&[
        "evaluate",
        s(&model),
        "--policy",
        policy,
        "--episodes",
        "0",
    ]))
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

#[test]
fn solve_prints_the_solution_schema_for_every_solver() {
    let mut values = Vec::new();
    for solver in ["vi", "pi", "exact"] {
        let v = json(&run(&[
            "solve",
            paper().to_str().unwrap(),
            "--solver",
            solver,
        ]));
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let schema = "policy values expected_lifts expected_transfers success_probability solver";
        for k in schema.split(' ').chain(["iterations", "residual"]) {
            assert!(keys.contains(&k), "{solver}: missing {k}");
        }
        assert_eq!(keys.len(), 8, "{keys:?}");
        assert_eq!(v["solver"], solver);
        assert_eq!(v["policy"].as_array().unwrap().len(), 10);
        assert!(v["residual"].as_f64().unwrap() <= 1e-6);
        assert!((v["success_probability"].as_f64().unwrap() - 1.0).abs() < 1e-9);
        values.push(v["values"].clone());
    }
    let a: Vec<f64> = serde_json::from_value(values[0].clone()).unwrap();
    let c: Vec<f64> = serde_json::from_value(values[2].clone()).unwrap();
    for (x, y) in a.iter().zip(&c) {
        assert!((x - y).abs() <= 1e-6 * (1.0 + y.abs()));
    }
}

#[test]
fn solve_out_writes_a_file_that_evaluate_reads_as_a_policy() {
    let dir = tempfile::tempdir().unwrap();
    let sol = dir.path().join("SOLUTION.json");
    let out = run(&[
        "solve",
        paper().to_str().unwrap(),
        "--out",
        sol.to_str().unwrap(),
    ]);
    assert!(out.status.success() && out.stdout.is_empty());
    let from_file = exact_eval(sol.to_str().unwrap());
    let optimal = exact_eval("optimal");
    assert_eq!(from_file["actions"], optimal["actions"]);
    assert_eq!(from_file["expected_lifts"], optimal["expected_lifts"]);
    assert!(from_file.get("monte_carlo").is_none());
}

#[test]
fn evaluate_reports_exact_and_monte_carlo_with_cis_deterministically() {
    let model = paper();
    for policy in ["optimal", "naive", "single"] {
        let args = [
            "evaluate",
            model.to_str().unwrap(),
            "--policy",
            policy,
            "--episodes",
            "4000",
            "--seed",
            "7",
        ];
        let v = json(&run(&args));
        let exact = v["expected_lifts"].as_f64().unwrap();
        let mc = &v["monte_carlo"];
        let (lo, hi) = (
            mc["lifts"]["ci_low"].as_f64().unwrap(),
            mc["lifts"]["ci_high"].as_f64().unwrap(),
        );
        assert!(lo < hi && lo > 0.0);
        // A 95 % interval misses now and then; 4 widths apart would be a real disagreement.
        let w = hi - lo;
        assert!(
            exact > lo - 2.0 * w && exact < hi + 2.0 * w,
            "{policy}: {exact} vs [{lo}, {hi}]"
        );
        assert_eq!(mc["episodes"], 4000);
        assert_eq!(json(&run(&args)), v, "same seed, same output");
    }
    let single = exact_eval("single");
    assert!(
        single["actions"]
            .as_array()
            .unwrap()
            .iter()
            .all(|a| a == "CPPG1")
    );
}

fn bad(model: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("MODEL.json");
    std::fs::write(&p, model).unwrap();
    for cmd in [
        vec!["solve", p.to_str().unwrap()],
        vec!["evaluate", p.to_str().unwrap(), "--policy", "naive"],
    ] {
        let out = run(&cmd);
        assert!(!out.status.success(), "{model} was accepted");
        assert_eq!(out.status.code(), Some(1), "no panic (panics exit 101)");
    }
    String::from_utf8(run(&["solve", p.to_str().unwrap()]).stderr).unwrap()
}

#[test]
fn bad_models_exit_non_zero_naming_the_field() {
    let a = r#"[{"name": "A", "probs": [0.5, 0.5]}]"#;
    let cases: [(String, &str); 9] = [
        (
            r#"{"n": 5, "actions": [{"name": "A", "probs": [0.5, 0.4]}]}"#.into(),
            "actions[0].probs",
        ),
        (
            r#"{"n": 5, "actions": [{"name": "A", "probs": [1.2, -0.2]}]}"#.into(),
            "actions[0].probs[1]",
        ),
        (
            r#"{"n": 5, "actions": [{"name": "A", "probs": [NaN, 1.0]}]}"#.into(),
            "actions[0].probs[0]",
        ),
        (format!(r#"{{"n": 0, "actions": {a}}}"#), "`n`"),
        (
            format!(r#"{{"n": 5, "actions": {a}, "colour": "red"}}"#),
            "colour",
        ),
        (
            format!(r#"{{"n": 5, "actions": {a}, "discount": 1}}"#),
            "discount",
        ),
        (
            format!(
                r#"{{"n": 5, "actions": {a}, "discount": 1, "overshoot_reward": "state+penalty"}}"#
            ),
            "discount",
        ),
        (
            format!(r#"{{"n": 5, "actions": {a}, "discount": 0.9.}}"#),
            "discount",
        ),
        (
            format!(r#"{{"n": 5, "actions": {a}, "semantics": "bounce"}}"#),
            "semantics",
        ),
    ];
    for (model, field) in &cases {
        let err = bad(model);
        assert!(err.contains(field), "{model}\n  -> {err}");
    }
    assert!(bad("not json").contains("malformed"));
    assert!(bad(r#"{"n": 5}"#).contains("actions"));
}

#[test]
fn missing_file_and_bad_flags_fail_cleanly() {
    let out = run(&["solve", "/nonexistent/model.json"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/model.json"));
    let out = run(&["solve", paper().to_str().unwrap(), "--solver", "magic"]);
    assert!(!out.status.success());
    let out = run(&[
        "evaluate",
        paper().to_str().unwrap(),
        "--policy",
        "/nonexistent.json",
    ]);
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn pile_models_are_solved_too() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("pile.json");
    std::fs::write(
        &p,
        r#"{"n": 4, "source": 6, "actions": [{"name": "B", "probs": [0.06, 0.16, 0.16, 0.42, 0.20], "drop_probability": 0.1}, {"name": "C", "probs": [0.2, 0.8]}]}"#,
    )
    .unwrap();
    let v = json(&run(&["solve", p.to_str().unwrap()]));
    assert_eq!(v["policy"].as_array().unwrap().len(), 4);
    assert_eq!(v["policy"][0].as_array().unwrap().len(), 7);
    let s = v["success_probability"].as_f64().unwrap();
    assert!(s > 0.5 && s < 1.0, "{s}");
}

#[test]
fn run_writes_the_report_and_rejects_bad_configs() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("run.json");
    std::fs::write(&cfg, r#"{"mdp": {"episodes": 300, "seed": 3}}"#).unwrap();
    let out = dir.path().join("out");
    let o = run(&["run", "--config", s(&cfg), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8(o.stdout).unwrap();
    for p in ["optimal", "naive", "single"] {
        assert!(table.contains(p), "{table}");
    }
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("config.json")).unwrap()).unwrap();
    assert_eq!(written["mdp"]["episodes"], 300);
    assert_eq!(
        written["mdp"]["model"]["n"], 10,
        "defaults are written out in full"
    );
    let png = std::fs::read(out.join("policies.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    std::fs::write(&cfg, r#"{"mdp": {"episodez": 3}}"#).unwrap();
    let o = run(&["run", "--config", s(&cfg), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("episodez"));
}

#[test]
fn a_reader_that_closes_the_pipe_ends_the_output_without_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_mogt"))
        .args(["evaluate", paper().to_str().unwrap(), "--policy", "optimal"])
        .args(["--episodes", "200000"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Closed before the report is printed (the simulation takes far longer than this).
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "exit {:?}: {err}", out.status);
}

#[cfg(target_os = "linux")]
#[test]
fn the_binary_is_a_position_independent_executable() {
    // The platform's default hardening (ASLR of the whole image) is kept: ELF type ET_DYN.
    let bytes = std::fs::read(env!("CARGO_BIN_EXE_mogt")).unwrap();
    assert_eq!(&bytes[..4], b"\x7fELF");
    let e_type = u16::from_le_bytes([bytes[16], bytes[17]]);
    assert_eq!(e_type, 3, "ET_DYN (PIE) expected, got e_type {e_type}");
}
