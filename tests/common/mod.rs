//! Shared helpers of the facade's integration tests (`mod common;` in each test file).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A tiny sweep config: 2 spreads x 2 x 2 = 8 pre-grasps, 10 objects, 2 cached piles.
pub fn tiny_config(dir: &Path, trials: u32) -> PathBuf {
    let cfg = serde_json::json!({
        "grid": {
            "spread": {"start_deg": 0.0, "stop_deg": 60.0, "step_deg": 60.0},
            "f12": {"start_deg": 45.0, "stop_deg": 60.0, "step_deg": 15.0},
            "f3": {"start_deg": 30.0, "stop_deg": 60.0, "step_deg": 30.0}
        },
        "trials": trials,
        "seed": 3,
        "scene": {"pile": {"count": 10, "cache_size": 2}}
    });
    let p = dir.join("tiny.json");
    std::fs::write(&p, cfg.to_string()).expect("write config");
    p
}

/// The `mogt` binary.
pub fn mogt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mogt"))
}

/// Runs `mogt` with `args`, asserting success; returns stdout.
pub fn run_ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "mogt {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The bytes of a whole sweep's three files.
pub fn sweep_files(dir: &Path) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
    let r = |n: &str| std::fs::read(dir.join(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
    (r("sweep.json"), r("trials.csv"), r("traces.bin"))
}

/// A path as &str.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Runs `mogt` with `args` and returns its output, whatever the exit status.
pub fn run(args: &[&str]) -> Output {
    mogt().args(args).output().expect("spawn mogt")
}

/// The arguments of `mogt sweep --config CFG --out OUT EXTRA...`.
pub fn sweep_args<'a>(cfg: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["sweep", "--config", s(cfg), "--out", s(out)];
    args.extend_from_slice(extra);
    args
}

/// The stderr of `o`, asserting the command failed cleanly (exit status 1, no panic).
pub fn fails(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "expected a clean failure: {err}");
    err
}

/// `examples/paper.json`, the paper's Table III model.
pub fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/paper.json")
}

/// A temp dir holding a [`tiny_config`] of `trials` trials per pre-grasp: (dir, config path).
pub fn tiny_setup(trials: u32) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = tiny_config(tmp.path(), trials);
    (tmp, cfg)
}
