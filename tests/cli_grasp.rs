//! `mogt grasp` as docs/physics.md specifies it: JSON with per-trial outcomes and the histogram.

mod common;
use common::*;

#[test]
fn grasp_prints_trials_and_histogram_and_renders() {
    let dir = tempfile::tempdir().expect("tmp");
    let png = dir.path().join("scene.png");
    let png_arg = s(&png);
    let out = run(&[
        "grasp",
        "--spread",
        "0",
        "--f12",
        "55",
        "--f3",
        "85",
        "--objects",
        "8",
        "--trials",
        "3",
        "--seed",
        "4",
        "--domain",
        "real",
        "--render",
        png_arg,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let results = v["results"].as_array().expect("results");
    assert_eq!(results.len(), 3);
    for r in results {
        assert!(r["lifted"].as_u64().is_some());
        assert!(r["spilled"].as_u64().is_some());
        assert_eq!(r["final_joints_deg"].as_array().expect("joints").len(), 7);
        assert!(r["peak_taxel_force"].as_f64().expect("peak") >= 0.0);
    }
    let hist: u64 = v["histogram"]
        .as_array()
        .expect("histogram")
        .iter()
        .map(|c| c.as_u64().expect("count"))
        .sum();
    assert_eq!(hist, 3);
    assert_eq!(v["domain"], "real");
    let bytes = std::fs::read(&png).expect("png written");
    assert_eq!(&bytes[1..4], b"PNG");
}

#[test]
fn grasp_rejects_bad_flags() {
    let out = run(&["grasp", "--f12", "200", "--trials", "1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--f12"));
    let out = run(&["grasp", "--domain", "mars", "--trials", "1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("domain"));
}
