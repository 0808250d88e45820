//! Killing `mogt sweep` midway and rerunning it gives exactly the records of an uninterrupted run.

mod common;
use common::*;

use std::time::{Duration, Instant};

#[test]
fn killed_sweep_resumes_to_identical_records() {
    let (tmp, cfg) = tiny_setup(4);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_ok(&sweep_args(&cfg, &a, &["--threads", "2"]));
    let (_, csv_a, _) = sweep_files(&a);
    assert_eq!(String::from_utf8_lossy(&csv_a).lines().count(), 1 + 32);

    // Kill a run once it has committed some rows (chunks of 2 trials), on one thread.
    let mut child = mogt()
        .args(sweep_args(&cfg, &b, &["--threads", "1", "--chunk", "2"]))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    let rows = || {
        std::fs::read_to_string(b.join("trials.csv"))
            .map_or(0, |t| t.lines().count().saturating_sub(1))
    };
    while rows() < 6 && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().expect("kill");
    child.wait().expect("wait");
    let at_kill = rows();
    assert!(at_kill >= 6, "the run wrote {at_kill} rows in 60 s");
    // Also tear the last row and leave stray trace bytes, as a kill during a write would.
    let mut csv = std::fs::read(b.join("trials.csv")).expect("csv");
    csv.extend_from_slice(b"7,1,60.000,60.0");
    std::fs::write(b.join("trials.csv"), csv).expect("csv");
    let mut bin = std::fs::read(b.join("traces.bin")).expect("bin");
    bin.extend_from_slice(&[1, 2, 3]);
    std::fs::write(b.join("traces.bin"), bin).expect("bin");

    let out = run_ok(&sweep_args(&cfg, &b, &["--threads", "2"]));
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    assert_eq!(v["complete"], true);
    assert!(v["trials_resumed"].as_u64().expect("resumed") >= 6);
    assert_eq!(sweep_files(&a), sweep_files(&b));
}

#[test]
fn rerunning_with_another_config_in_the_same_directory_fails() {
    let (tmp, cfg) = tiny_setup(1);
    let a = tmp.path().join("a");
    run_ok(&sweep_args(&cfg, &a, &["--max-trials", "2"]));
    let out = run(&sweep_args(&cfg, &a, &["--seed", "9"]));
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("seed"));
}
