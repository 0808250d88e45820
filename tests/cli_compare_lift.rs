//! `mogt compare --env mogt/Lift-v0` (docs/policies.md, "The lift decision on Lift-v0"): the
//! lift deciders on the same seeded episodes, compare.json / compare.md / charts.

mod common;
use common::*;

const SMALL: &str = r#"{"physics": {"scene": {"pile": {"count": 10, "cache_size": 2}}},
    "target_count": 1, "max_steps": 60}"#;

#[test]
fn lift_compare_writes_the_report_and_charts() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("cmp");
    let stdout = run_ok(&[
        "compare",
        "--env",
        "mogt/Lift-v0",
        "--config",
        SMALL,
        "--policies",
        "routine_end,routine_end",
        "--episodes",
        "3",
        "--seed",
        "4",
        "--out",
        s(&out),
    ]);
    assert!(stdout.contains("| routine_end |"), "{stdout}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).expect("json"))
            .expect("parse");
    assert_eq!(doc["env"], "mogt/Lift-v0");
    assert_eq!(doc["target_count"], 1);
    let p = &doc["policies"];
    assert_eq!(p[0]["name"], "routine_end");
    // Common random numbers: the same decider twice gives the same figures.
    assert_eq!(p[0], p[1]);
    let lifts = p[0]["lifts_total"].as_u64().expect("lifts_total");
    let hist: u64 = p[0]["histogram"]
        .as_array()
        .expect("histogram")
        .iter()
        .map(|v| v.as_u64().expect("count"))
        .sum();
    assert_eq!(hist, lifts);
    for chart in ["compare_p_exact", "compare_lifts", "compare_ticks"] {
        for ext in ["png", "svg"] {
            assert!(
                out.join(format!("{chart}.{ext}")).is_file(),
                "{chart}.{ext}"
            );
        }
    }
}

#[test]
fn lift_compare_rejects_transfer_policies_and_voting_without_models() {
    // (env, policies, what the message must name)
    let cases = [
        ("mogt/Lift-v0", "optimal", "transfer envs"),
        ("mogt/Lift-v0", "voting", "--models"),
        ("mogt/TransferModel-v0", "routine_end", "Lift-v0"),
    ];
    for (env, policies, needle) in cases {
        let mut args = vec![
            "compare",
            "--env",
            env,
            "--policies",
            policies,
            "--episodes",
            "1",
        ];
        if env == "mogt/Lift-v0" {
            args.extend(["--config", SMALL]);
        }
        let err = fails(&run(&args));
        assert!(err.contains(needle), "{policies} on {env}: {err}");
    }
}
