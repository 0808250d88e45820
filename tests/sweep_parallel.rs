//! The sweep's records are identical for 1 and 2 threads, and for 3 shards merged.

mod common;
use common::*;

#[test]
fn one_and_two_threads_give_identical_records() {
    let (tmp, cfg) = tiny_setup(3);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_ok(&sweep_args(&cfg, &a, &["--threads", "1"]));
    run_ok(&sweep_args(&cfg, &b, &["--threads", "2", "--chunk", "5"]));
    assert_eq!(sweep_files(&a), sweep_files(&b));
    // The records are real trials: 24 rows, every trial took SFR steps and left a trace.
    let text = String::from_utf8(sweep_files(&a).1).expect("utf-8");
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 24);
    for r in rows {
        let f: Vec<&str> = r.split(',').collect();
        assert!(f[7].parse::<u32>().expect("steps") >= 1, "{r}");
        assert!(f[18].parse::<u32>().expect("trace_len") > 2, "{r}");
    }
}

#[test]
fn three_shards_merged_equal_one_whole_run() {
    let (tmp, cfg) = tiny_setup(3);
    let whole = tmp.path().join("whole");
    run_ok(&["sweep", "--config", s(&cfg), "--out", s(&whole)]);
    let shards = tmp.path().join("shards");
    for i in 0..3 {
        let shard = format!("{i}/3");
        run_ok(&sweep_args(&cfg, &shards, &["--shard", &shard]));
    }
    let merged = tmp.path().join("merged");
    run_ok(&["sweep", "merge", s(&shards), "--out", s(&merged)]);
    assert_eq!(sweep_files(&whole), sweep_files(&merged));
}
