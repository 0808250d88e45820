//! The voting lift rule end to end: models trained here, loaded through the installed loader
//! by an env config given as JSON (as `gymnasium.make` gives it).

mod common;

use std::path::Path;

use mogt_envs::api::Env;
use mogt_envs::envs::{RegisteredEnv, TransferConfig, TransferEnv};
use mogt_envs::registry::parse_config;
use mogt_estimators::dataset::{DatasetConfig, from_sweep};
use mogt_estimators::{TrainConfig, install_loader, train_models};

fn trained(dir: &Path) -> std::path::PathBuf {
    let sweep = dir.join("sweep");
    common::write_sweep(&sweep, 4);
    let cfg = DatasetConfig::default();
    let (d, domain) = from_sweep(&sweep, &cfg, None).unwrap();
    let m = d.save(&dir.join("data"), &cfg, "sweep", domain).unwrap();
    let out = dir.join("models");
    let tc = TrainConfig::with_epochs(2);
    train_models(&d, &m, &dir.join("data"), &tc, &out, None, &mut ()).unwrap();
    out
}

fn env(lift: serde_json::Value) -> mogt_envs::Result<TransferEnv> {
    let mut cfg = serde_json::to_value(TransferEnv::test_config()).unwrap();
    cfg["lift"] = lift;
    cfg.as_object_mut().unwrap().remove("lift_rule");
    let c: TransferConfig = parse_config(TransferEnv::ID, &cfg)?;
    TransferEnv::new(c)
}

#[test]
fn voting_env_from_json_regrasps_and_lifts_by_the_rule() {
    let tmp = tempfile::tempdir().unwrap();
    let models = trained(tmp.path());
    install_loader();
    let m = models.display().to_string();
    // A vote that can never hold (more consecutive steps than a synergy has): every action
    // re-grasps the maximum number of times, then lifts.
    let mut never = env(serde_json::json!({
        "kind": "voting", "models": m, "target": 2, "consecutive": 100000, "max_regrasps": 2
    }))
    .unwrap();
    never.reset(Some(1), None).unwrap();
    let s = never.step(&1).unwrap();
    assert_eq!(s.info.get("regrasps"), Some(2.0), "{:?}", s.info);
    let never_ticks = s.info.get("ticks").unwrap();
    // The paper's rule with the same models: at most the same re-grasps, and no more ticks
    // than never voting (a vote only cuts a run short).
    let mut voting = env(serde_json::json!({
        "kind": "voting", "models": m, "target": "at_least_2", "max_regrasps": 2
    }))
    .unwrap();
    voting.reset(Some(1), None).unwrap();
    let v = voting.step(&1).unwrap();
    assert!(v.info.get("regrasps").unwrap() <= 2.0);
    assert!(v.info.get("ticks").unwrap() <= never_ticks, "{:?}", v.info);
    // A models directory without models: the loader's error names the file.
    let e =
        env(serde_json::json!({"kind": "voting", "models": tmp.path().join("none"), "target": 1}))
            .unwrap_err()
            .to_string();
    assert!(e.contains("models.json"), "{e}");
}
