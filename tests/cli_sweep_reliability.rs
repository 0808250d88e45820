//! Reliability of sweep directories (docs/reliability.md): one writer at a time, no adoption of
//! data without a manifest, merge refusal, validation before anything is written, and the
//! checks `select` and resume make of the rows, trace offsets and trace checksums.

mod common;
use common::*;

use std::path::Path;
use std::process::{Child, Output, Stdio};

fn sweep(cfg: &Path, out: &Path, extra: &[&str]) -> Output {
    run(&[sweep_args(cfg, out, &["--threads", "1"]), extra.to_vec()].concat())
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A complete reference sweep of the tiny config, files read back.
fn reference(tmp: &Path, cfg: &Path) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
    let r = tmp.join("reference");
    assert!(sweep(cfg, &r, &[]).status.success());
    sweep_files(&r)
}

#[test]
fn a_locked_directory_is_refused_at_once_naming_the_holder() {
    let (tmp, cfg) = tiny_setup(2);
    let d = tmp.path().join("d");
    let lock = mogt_mdp::io::DirLock::acquire(&d).expect("lock");
    let err = fails(&sweep(&cfg, &d, &[]));
    assert!(
        err.contains(&format!("process {}", std::process::id())),
        "{err}"
    );
    assert!(err.contains(".mogt.lock"), "{err}");
    assert!(!d.join("sweep.json").exists() && !d.join("trials.csv").exists());
    drop(lock);
    assert!(sweep(&cfg, &d, &[]).status.success());
    assert_eq!(sweep_files(&d), reference(tmp.path(), &cfg));
}

#[test]
fn two_concurrent_sweeps_leave_the_files_of_one_uninterrupted_run() {
    let (tmp, cfg) = tiny_setup(6);
    let d = tmp.path().join("d");
    let spawn = || -> Child {
        mogt()
            .args(sweep_args(&cfg, &d, &["--threads", "1"]))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn")
    };
    let mut first = spawn();
    // Start the second once the first holds the lock (its pid is in the lock file).
    let pid = first.id().to_string();
    while std::fs::read_to_string(d.join(".mogt.lock")).map_or(true, |t| t.trim() != pid) {
        assert!(
            first.try_wait().expect("wait").is_none(),
            "first sweep ended early"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let second = spawn().wait_with_output().expect("second");
    let first = first.wait_with_output().expect("first");
    assert!(first.status.success(), "{}", stderr(&first));
    if !second.status.success() {
        let err = fails(&second);
        assert!(err.contains(&format!("in use by process {pid}")), "{err}");
    }
    assert_eq!(sweep_files(&d), reference(tmp.path(), &cfg));
}

#[test]
fn data_without_a_manifest_is_refused_unless_forced() {
    let (tmp, cfg) = tiny_setup(2);
    let d = tmp.path().join("d");
    assert!(sweep(&cfg, &d, &["--max-trials", "5"]).status.success());
    std::fs::remove_file(d.join("sweep.json")).expect("rm");
    let err = fails(&sweep(&cfg, &d, &["--seed", "7"]));
    assert!(
        err.contains("--force") && err.contains("sweep.json"),
        "{err}"
    );
    assert!(!d.join("sweep.json").exists());
    assert!(sweep(&cfg, &d, &["--force"]).status.success());
    assert_eq!(sweep_files(&d), reference(tmp.path(), &cfg));
}

#[test]
fn a_rejected_scene_writes_nothing_and_the_valid_rerun_runs() {
    let (tmp, cfg) = tiny_setup(2);
    let d = tmp.path().join("d");
    let err = fails(&sweep(&cfg, &d, &["--objects", "0"]));
    assert!(err.contains("pile.count"), "{err}");
    assert!(!d.join("sweep.json").exists());
    assert!(sweep(&cfg, &d, &[]).status.success());
    let err = fails(&sweep(&cfg, &d, &["--chunk", "0"]));
    assert!(err.contains("chunk"), "{err}");
}

#[test]
fn merge_refuses_a_directory_holding_another_sweep() {
    let (tmp, cfg) = tiny_setup(2);
    let shards = tmp.path().join("shards");
    for i in ["0/2", "1/2"] {
        assert!(sweep(&cfg, &shards, &["--shard", i]).status.success());
    }
    let other = tmp.path().join("other");
    assert!(sweep(&cfg, &other, &["--seed", "9"]).status.success());
    let before = sweep_files(&other);
    let merge = |out: &Path| run(&["sweep", "merge", s(&shards), "--out", s(out)]);
    let err = fails(&merge(&other));
    assert!(err.contains("different sweep configuration"), "{err}");
    assert_eq!(sweep_files(&other), before);
    let stray = tmp.path().join("stray");
    std::fs::create_dir_all(&stray).expect("mkdir");
    std::fs::write(stray.join("notes.txt"), "mine").expect("write");
    let err = fails(&merge(&stray));
    assert!(err.contains("not empty"), "{err}");
    let fresh = tmp.path().join("fresh");
    assert!(merge(&fresh).status.success());
    assert_eq!(sweep_files(&fresh), reference(tmp.path(), &cfg));
    // The same sweep again is fine (idempotent).
    assert!(merge(&fresh).status.success());
}

#[test]
fn oversized_sweeps_and_grasp_runs_fail_before_allocating() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = tmp.path().join("d");
    let o = run(&[
        "sweep",
        "--grid",
        "paper",
        "--trials",
        "1000000",
        "--out",
        s(&d),
    ]);
    let err = fails(&o);
    assert!(err.contains("at most 10000000"), "{err}");
    assert!(!d.exists());
    let o = run(&["grasp", "--trials", "1000000000"]);
    assert!(fails(&o).contains("1..=1000000"));
}

/// A complete tiny sweep in `tmp/d`.
fn complete(tmp: &Path) -> std::path::PathBuf {
    let cfg = tiny_config(tmp, 2);
    let d = tmp.join("d");
    assert!(sweep(&cfg, &d, &[]).status.success());
    d
}

fn select(d: &Path, extra: &[&str]) -> Output {
    let out = d.parent().expect("parent").join("sel").join("grasps.json");
    let mut args = vec!["select", s(d), "--out", s(&out), "--eval-trials", "1"];
    args.extend_from_slice(extra);
    mogt().args(&args).output().expect("spawn")
}

#[test]
fn select_refuses_duplicated_rows_like_resume() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = complete(tmp.path());
    let csv = std::fs::read_to_string(d.join("trials.csv")).expect("csv");
    let last = csv.lines().last().expect("row");
    std::fs::write(d.join("trials.csv"), format!("{csv}{last}\n")).expect("write");
    let err = fails(&select(&d, &[]));
    assert!(err.contains("17 rows but the sweep has 16 trials"), "{err}");
}

#[test]
fn a_flipped_trace_byte_is_caught_by_select_and_resume() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = complete(tmp.path());
    let mut bin = std::fs::read(d.join("traces.bin")).expect("bin");
    let at = bin.len() / 2;
    bin[at] ^= 0x40;
    std::fs::write(d.join("traces.bin"), &bin).expect("write");
    assert!(fails(&select(&d, &[])).contains("checksum"));
    let cfg = tmp.path().join("tiny.json");
    assert!(fails(&sweep(&cfg, &d, &[])).contains("checksum"));
    // A traces file cut short is named too.
    std::fs::write(d.join("traces.bin"), &bin[..at]).expect("write");
    assert!(fails(&select(&d, &[])).contains("the records need"));
}

#[test]
fn select_validates_its_config_and_outputs_before_any_trial() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = complete(tmp.path());
    let cfg = tmp.path().join("select.json");
    std::fs::write(&cfg, r#"{"targets": [1, 100]}"#).expect("write");
    let err = fails(&select(&d, &["--config", s(&cfg)]));
    assert!(
        err.contains("select.targets") && err.contains("10 objects"),
        "{err}"
    );
    std::fs::write(&cfg, r#"{"k_max": 3, "k_max": 4}"#).expect("write");
    let err = fails(&select(&d, &["--config", s(&cfg)]));
    assert!(err.contains("k_max"), "{err}");
    // An output path under a regular file cannot be written: refused before the trials.
    let blocker = tmp.path().join("file");
    std::fs::write(&blocker, "x").expect("write");
    let out = blocker.join("grasps.json");
    let o = run(&["select", s(&d), "--out", s(&out), "--eval-trials", "1"]);
    let err = fails(&o);
    assert!(err.contains(s(&blocker)), "{err}");
    // An error about a missing sweep names the OS error once.
    let o = run(&["select", s(&tmp.path().join("none"))]);
    let err = fails(&o);
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
}
