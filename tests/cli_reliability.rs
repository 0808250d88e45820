//! Reliability of the single-file commands (docs/reliability.md): outputs never replace a
//! symlink, FIFO or device; inputs are bounded and strict; validation comes before the work.

mod common;
use common::*;

use std::os::unix::fs::FileTypeExt as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Special files in `dir`: a symlink to a file, a FIFO, and (as root) a character device.
fn specials(dir: &Path) -> Vec<(PathBuf, &'static str)> {
    let target = dir.join("target.txt");
    std::fs::write(&target, "keep").expect("write");
    let link = dir.join("link.png");
    std::os::unix::fs::symlink(&target, &link).expect("symlink");
    let mut out = vec![(link, "symlink")];
    let fifo = dir.join("fifo.png");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        out.push((fifo, "fifo"));
    } else {
        println!("skipping the FIFO case: mkfifo failed");
    }
    let dev = dir.join("null.png");
    // 1:3 is /dev/null's device number: harmless if it were written through.
    if Command::new("mknod")
        .args([s(&dev), "c", "1", "3"])
        .status()
        .is_ok_and(|s| s.success())
    {
        out.push((dev, "char device"));
    } else {
        println!("skipping the character-device case: mknod failed (not root?)");
    }
    out
}

fn kind(p: &Path) -> &'static str {
    let t = std::fs::symlink_metadata(p)
        .expect("still there")
        .file_type();
    if t.is_symlink() {
        "symlink"
    } else if t.is_fifo() {
        "fifo"
    } else if t.is_char_device() {
        "char device"
    } else {
        "other"
    }
}

#[test]
fn outputs_never_replace_symlinks_fifos_or_devices() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let model = paper();
    for (p, what) in specials(tmp.path()) {
        let runs = [
            vec!["solve", s(&model), "--out", s(&p)],
            vec![
                "grasp",
                "--trials",
                "1",
                "--objects",
                "3",
                "--render",
                s(&p),
            ],
        ];
        for args in runs {
            let err = fails(&run(&args));
            assert!(err.contains(s(&p)), "{what}: {err}");
            assert_eq!(kind(&p), what, "{args:?} changed the {what}");
        }
    }
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("target.txt")).expect("read"),
        "keep"
    );
    // A regular file is replaced as before.
    let out = tmp.path().join("sol.json");
    std::fs::write(&out, "old").expect("write");
    assert!(
        run(&["solve", s(&paper()), "--out", s(&out)])
            .status
            .success()
    );
    assert!(
        std::fs::read_to_string(&out)
            .expect("read")
            .contains("\"policy\"")
    );
}

#[test]
fn render_must_be_png_and_writable_before_trials_run() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let jpg = tmp.path().join("x.jpg");
    let err = fails(&run(&["grasp", "--trials", "1", "--render", s(&jpg)]));
    assert!(err.contains(".png"), "{err}");
    assert!(!jpg.exists());
}

fn model_file(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("MODEL.json");
    std::fs::write(&p, text).expect("write");
    p
}

#[test]
fn duplicate_keys_and_oversized_models_are_rejected_naming_the_limit() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let acts = r#""actions": [{"name": "A", "probs": [0.5, 0.5]}]"#;
    let p = model_file(tmp.path(), &format!(r#"{{"n": 10, "n": 20, {acts}}}"#));
    let err = fails(&run(&["solve", s(&p)]));
    assert!(err.contains("`n`") && err.contains("duplicate"), "{err}");
    let p = model_file(tmp.path(), &format!(r#"{{"n": 5000000000, {acts}}}"#));
    let err = fails(&run(&["solve", s(&p)]));
    assert!(
        err.contains("at most 10000000") && !err.contains("4294967295"),
        "{err}"
    );
    let long = "x".repeat(100_000);
    let p = model_file(
        tmp.path(),
        &format!(r#"{{"n": 3, "actions": [{{"name": "{long}", "probs": [0.5, 0.5]}}]}}"#),
    );
    let err = fails(&run(&["solve", s(&p)]));
    assert!(err.contains("at most 256") && err.len() < 2000, "{err}");
    let many: Vec<String> = (0..100_001)
        .map(|i| format!(r#"{{"name": "a{i}", "probs": [1.0]}}"#))
        .collect();
    let p = model_file(
        tmp.path(),
        &format!(r#"{{"n": 3, "actions": [{}]}}"#, many.join(",")),
    );
    let err = fails(&run(&["solve", s(&p)]));
    assert!(err.contains("at most 100000"), "{err}");
}

#[test]
fn many_actions_with_a_duplicate_at_the_end_are_checked_quickly() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let mut many: Vec<String> = (0..90_000)
        .map(|i| format!(r#"{{"name": "a{i}", "probs": [1.0]}}"#))
        .collect();
    many.push(r#"{"name": "a0", "probs": [1.0]}"#.into());
    let p = model_file(
        tmp.path(),
        &format!(r#"{{"n": 3, "actions": [{}]}}"#, many.join(",")),
    );
    let err = fails(&run(&["solve", s(&p)]));
    assert!(
        err.contains("actions[90000].name") && err.contains("actions[0]"),
        "{err}"
    );
}

#[test]
fn a_bom_is_accepted_and_gives_the_same_solution() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(paper()).expect("paper");
    let p = model_file(tmp.path(), &format!("\u{feff}{text}"));
    let a = run(&["solve", s(&p)]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    assert_eq!(a.stdout, run(&["solve", s(&paper())]).stdout);
}

#[test]
fn a_policy_file_longer_than_n_is_rejected() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let p = model_file(
        tmp.path(),
        r#"{"n": 2, "actions": [{"name": "A", "probs": [0.5, 0.5]}]}"#,
    );
    let pol = tmp.path().join("policy.json");
    std::fs::write(&pol, r#"{"policy": ["A", "A", "A"]}"#).expect("write");
    let err = fails(&run(&["evaluate", s(&p), "--policy", s(&pol)]));
    assert!(err.contains("3 entries") && err.contains("n = 2"), "{err}");
    std::fs::write(&pol, r#"{"policy": ["A", "A"]}"#).expect("write");
    assert!(
        run(&["evaluate", s(&p), "--policy", s(&pol)])
            .status
            .success()
    );
}

#[test]
fn run_validates_the_grasp_stage_and_outputs_before_the_sweep() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("out");
    let cfg = tmp.path().join("run.json");
    std::fs::write(&cfg, r#"{"grasps": {"select": {"eval_trials": 0}}}"#).expect("write");
    let err = fails(&run(&["run", "--config", s(&cfg), "--out", s(&out)]));
    assert!(err.contains("eval_trials"), "{err}");
    assert!(
        !out.join("sweep").exists(),
        "the sweep ran before validation"
    );
    // report.json taken by a directory: refused before anything runs.
    std::fs::create_dir_all(out.join("report.json")).expect("mkdir");
    std::fs::write(&cfg, r#"{"mdp": {"episodes": 10}}"#).expect("write");
    let err = fails(&run(&["run", "--config", s(&cfg), "--out", s(&out)]));
    assert!(err.contains("report.json"), "{err}");
    // A second run into a directory in use is refused.
    std::fs::remove_dir(out.join("report.json")).expect("rmdir");
    let lock = mogt_mdp::io::DirLock::acquire(&out).expect("lock");
    let err = fails(&run(&["run", "--config", s(&cfg), "--out", s(&out)]));
    assert!(err.contains("in use by process"), "{err}");
    drop(lock);
    assert!(
        run(&["run", "--config", s(&cfg), "--out", s(&out)])
            .status
            .success()
    );
}
