//! Datasets from a (synthetic) sweep: rows, labels, the split by trial, files numpy reads.

mod common;

use std::collections::HashMap;

use mogt_envs::world::{Domain, FEATURE_LEN};
use mogt_estimators::dataset::{DatasetConfig, LabelKind, Split, from_sweep};
use mogt_estimators::{Dataset, npy};

#[test]
fn rows_labels_and_split_by_trial() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("sweep");
    common::write_sweep(&sweep, 5);
    let cfg = DatasetConfig {
        seed: 3,
        ..DatasetConfig::default()
    };
    let (d, domain) = from_sweep(&sweep, &cfg, Some(Domain::Sim)).unwrap();
    assert_eq!(domain, Domain::Sim);
    let records = mogt_agents::sweep::SweepData::load(&sweep).unwrap().records;
    assert_eq!(records.len(), 40);
    let steps: u32 = records.iter().map(|r| r.steps).sum();
    assert_eq!(d.len(), steps as usize);
    // Every trial's rows share one split and the trial's final label; ticks count from 0.
    let mut split_of: HashMap<u32, u8> = HashMap::new();
    for i in 0..d.len() {
        let t = d.trial[i];
        assert_eq!(
            *split_of.entry(t).or_insert(d.split[i]),
            d.split[i],
            "trial {t}"
        );
        assert_eq!(u32::from(d.label_final[i]), records[t as usize].held);
        let held = d.label_final[i] as usize;
        let pressed = d.row(i)[14..110].iter().filter(|&&v| v > 0.0).count();
        assert_eq!(pressed, held * 4);
    }
    assert_eq!(d.tick[0], 0);
    for s in Split::ALL {
        assert!(split_of.values().any(|&v| v == s as u8), "{s:?} empty");
    }
    // A different seed moves trials between splits.
    let (d2, _) = from_sweep(&sweep, &DatasetConfig::default(), None).unwrap();
    assert_eq!(d2.features, d.features);
    assert_ne!(d2.split, d.split);

    let out = tmp.path().join("data");
    let m = d.save(&out, &cfg, "sweep", domain).unwrap();
    assert_eq!(m.samples, d.len());
    assert_eq!(m.trials, 40);
    let train = &m.counts["train"];
    assert_eq!(train.samples, d.split.iter().filter(|&&s| s == 0).count());
    assert_eq!(
        train.samples_by_count.values().sum::<usize>(),
        train.samples
    );
    let (back, m2) = Dataset::load(&out).unwrap();
    assert_eq!(back, d);
    assert_eq!(m2, m);
    let (f, shape) = npy::read::<f32>(&out.join("features.npy")).unwrap();
    assert_eq!(shape, vec![d.len(), FEATURE_LEN]);
    assert_eq!(f, d.features);
}

#[test]
fn unsupported_and_bad_inputs_fail_clearly() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("sweep");
    common::write_sweep(&sweep, 1);
    let err =
        |cfg: DatasetConfig, domain| from_sweep(&sweep, &cfg, domain).unwrap_err().to_string();
    let e = err(
        DatasetConfig {
            labels: LabelKind::Counterfactual,
            ..DatasetConfig::default()
        },
        None,
    );
    assert!(
        e.contains("labels") && e.contains("--synergy-trials"),
        "{e}"
    );
    let e = err(
        DatasetConfig {
            synergy_trials: 200,
            ..DatasetConfig::default()
        },
        None,
    );
    assert!(e.contains("grasps") && e.contains("--grasps"), "{e}");
    let e = err(
        DatasetConfig {
            synergy_trials: 2,
            grasps: Some(tmp.path().join("missing.json").display().to_string()),
            ..DatasetConfig::default()
        },
        None,
    );
    assert!(e.contains("missing.json"), "{e}");
    let e = err(DatasetConfig::default(), Some(Domain::Real));
    assert!(e.contains("domain"), "{e}");
    let e = err(
        DatasetConfig {
            pregrasps: vec![999],
            ..DatasetConfig::default()
        },
        None,
    );
    assert!(e.contains("pregrasps"), "{e}");
    let e = err(
        DatasetConfig {
            split: [0.5, 0.5, 0.5],
            ..DatasetConfig::default()
        },
        None,
    );
    assert!(e.contains("split"), "{e}");
    let e = from_sweep(&tmp.path().join("nope"), &DatasetConfig::default(), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope"), "{e}");
    // A dataset directory without a manifest, and one with a corrupt column.
    let e = Dataset::load(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("manifest.json"), "{e}");
    let (d, _) = from_sweep(&sweep, &DatasetConfig::default(), None).unwrap();
    let out = tmp.path().join("data");
    d.save(&out, &DatasetConfig::default(), "sweep", Domain::Sim)
        .unwrap();
    std::fs::write(out.join("split.npy"), b"garbage").unwrap();
    let e = Dataset::load(&out).unwrap_err().to_string();
    assert!(e.contains("split.npy"), "{e}");
    let e = Dataset::default().validate().unwrap_err().to_string();
    assert!(e.contains("empty"), "{e}");
}

/// New synergy trials of the built-in grasp types: one row per routine step, the final label on
/// every row of a trial, counterfactual labels at the sampled steps (the last step's equal to the
/// final one: the same state lifted), trials split whole, and a round trip through the files.
#[test]
fn synergy_trials_carry_final_and_counterfactual_labels() {
    use mogt_estimators::dataset::{NOT_MEASURED, SYNERGY_ID_BASE};
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("sweep");
    common::write_sweep(&sweep, 1);
    let grasps = tmp.path().join("grasps.json");
    let types = mogt_envs::grasp::GraspTypes::default();
    std::fs::write(&grasps, serde_json::to_string(&types).unwrap()).unwrap();
    let cfg = DatasetConfig {
        labels: LabelKind::Both,
        synergy_trials: 3,
        grasps: Some(grasps.display().to_string()),
        counterfactual_every: 2,
        ..DatasetConfig::default()
    };
    let (d, _) = from_sweep(&sweep, &cfg, None).unwrap();
    let syn: Vec<usize> = (0..d.len()).filter(|&i| d.routine[i] == 1).collect();
    let sweep_rows = d.len() - syn.len();
    assert!(sweep_rows > 0 && !syn.is_empty());
    assert!((0..sweep_rows).all(|i| d.label_counterfactual[i] == NOT_MEASURED));
    let trials: std::collections::BTreeSet<u32> = syn.iter().map(|&i| d.trial[i]).collect();
    assert_eq!(trials.len(), 3 * types.grasps.len());
    let mut measured = 0;
    for &t in &trials {
        let rows: Vec<usize> = syn.iter().copied().filter(|&i| d.trial[i] == t).collect();
        let first = rows[0];
        assert!(d.pregrasp_id[first] >= SYNERGY_ID_BASE);
        for (k, &i) in rows.iter().enumerate() {
            assert_eq!(d.tick[i] as usize, k);
            assert_eq!(d.label_final[i], d.label_final[first]);
            assert_eq!(d.split[i], d.split[first]);
            assert_eq!(d.pregrasp_id[i], d.pregrasp_id[first]);
            let cf = d.label_counterfactual[i];
            // Steps 1, 3, 5, ... (ticks 0, 2, 4, ...) and the last are measured.
            assert_eq!(
                cf != NOT_MEASURED,
                k % 2 == 0 || k + 1 == rows.len(),
                "tick {k}"
            );
            measured += usize::from(cf != NOT_MEASURED);
        }
        let last = rows[rows.len() - 1];
        assert_eq!(
            d.label_counterfactual[last], d.label_final[last],
            "trial {t}"
        );
    }
    assert!(measured > trials.len());
    // Same config, same rows: the trials do not depend on the thread count.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let (again, _) = one.install(|| from_sweep(&sweep, &cfg, None).unwrap());
    assert_eq!(again, d);
    let out = tmp.path().join("data");
    let m = d.save(&out, &cfg, "sweep", Domain::Sim).unwrap();
    assert!(
        m.counts
            .values()
            .any(|c| !c.counterfactual_by_count.is_empty())
    );
    let (back, _) = Dataset::load(&out).unwrap();
    assert_eq!(back, d);
}
