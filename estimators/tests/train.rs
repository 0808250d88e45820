//! Training the five models on a tiny separable dataset: precision, determinism, the save /
//! load round trip and clear errors for bad inputs.

mod common;

use std::path::Path;

use mogt_envs::grasp::estimator::{EstimatorModel, NUM_ESTIMATORS, QuantityEstimator};
use mogt_envs::world::FEATURE_LEN;
use mogt_estimators::dataset::{DatasetConfig, from_sweep};
use mogt_estimators::train::{Curve, FitConfig, TrainProgress};
use mogt_estimators::{Dataset, DatasetManifest, Estimators, Split, TrainConfig, train_models};
use tempfile::TempDir;

struct Quiet(usize);

impl TrainProgress for Quiet {
    fn model(&mut self, _: EstimatorModel, resumed: bool) {
        self.0 += usize::from(resumed);
    }
    fn epoch(&mut self, _: EstimatorModel, _: usize, _: &Curve) {}
}

fn config() -> TrainConfig {
    TrainConfig {
        seed: 9,
        fit: FitConfig {
            epochs: 25,
            patience: 6,
            batch: 32,
            ..FitConfig::default()
        },
        ..TrainConfig::default()
    }
}

/// What each test here starts from: a temp dir and a dataset saved in it.
fn setup() -> (TempDir, Dataset, DatasetManifest) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let sweep = tmp.path().join("sweep");
    common::write_sweep(&sweep, 8);
    let cfg = DatasetConfig::default();
    let (d, domain) = from_sweep(&sweep, &cfg, None).expect("dataset");
    let m = d
        .save(&tmp.path().join("data"), &cfg, "sweep", domain)
        .expect("save");
    (tmp, d, m)
}

#[test]
fn separable_set_round_trip_and_determinism() {
    let (tmp, d, m) = setup();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let fa = train_models(
        &d,
        &m,
        Path::new("data"),
        &config(),
        &a,
        None,
        &mut Quiet(0),
    )
    .unwrap();
    for model in EstimatorModel::ALL {
        let t = &fa.entry(model).unwrap().test;
        if t.positives > 0 {
            assert_eq!(t.precision, 1.0, "{}: {t:?}", model.name());
            assert!(t.recall >= 0.5, "{}: {t:?}", model.name());
        }
        if let Some(rmse) = t.rmse {
            assert_eq!(rmse, 0.0, "{}", model.name());
        }
    }
    assert!(fa.entry(EstimatorModel::NonZero).unwrap().test.positives > 0);
    // Same data and seed: the same model files, byte for byte.
    train_models(
        &d,
        &m,
        Path::new("data"),
        &config(),
        &b,
        None,
        &mut Quiet(0),
    )
    .unwrap();
    for model in EstimatorModel::ALL {
        let f = format!("{}.bpk", model.name());
        assert_eq!(
            std::fs::read(a.join(&f)).unwrap(),
            std::fs::read(b.join(&f)).unwrap(),
            "{f}"
        );
    }
    // A rerun with the same inputs resumes every finished model.
    let mut q = Quiet(0);
    train_models(&d, &m, Path::new("data"), &config(), &a, None, &mut q).unwrap();
    assert_eq!(q.0, 5);
    // Loaded models reproduce the recorded test metrics, bit for bit across two loads.
    let rows = d.rows_of(Split::Test);
    let mut feats = Vec::new();
    for &r in &rows {
        feats.extend_from_slice(d.row(r));
    }
    let mut ea = Estimators::load(&a).unwrap();
    let mut eb = Estimators::load(&b).unwrap();
    let mut pa = vec![0.0; rows.len() * NUM_ESTIMATORS];
    let mut pb = pa.clone();
    ea.predict_batch(&feats, &mut pa).unwrap();
    eb.predict_batch(&feats, &mut pb).unwrap();
    assert_eq!(
        pa.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        pb.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    let nz = EstimatorModel::NonZero;
    let called = (0..rows.len())
        .filter(|&i| pa[i * NUM_ESTIMATORS + nz.column()] >= ea.threshold(nz))
        .count();
    assert_eq!(called, fa.entry(nz).unwrap().test.predicted_positive);
    let one = ea
        .predict_one(feats[..FEATURE_LEN].try_into().unwrap())
        .unwrap();
    // A row alone scores the same bits as inside the batch.
    for (a, b) in one.iter().zip(&pa[..NUM_ESTIMATORS]) {
        assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
    }
    // Fine-tuning starts from the base models and records it.
    let c = tmp.path().join("c");
    let ft = train_models(
        &d,
        &m,
        Path::new("data"),
        &TrainConfig {
            fit: FitConfig {
                epochs: 2,
                ..config().fit
            },
            ..config()
        },
        &c,
        Some(&a),
        &mut Quiet(0),
    )
    .unwrap();
    assert_eq!(ft.normalisation, fa.normalisation);
    assert!(ft.finetuned_from.is_some());
}

/// The model files of `dir`, in [`EstimatorModel::ALL`] order.
fn model_bytes(dir: &Path) -> Vec<Vec<u8>> {
    EstimatorModel::ALL
        .iter()
        .map(|m| std::fs::read(dir.join(format!("{}.bpk", m.name()))).expect("model file"))
        .collect()
}

#[test]
fn trainings_running_at_once_give_the_files_of_trainings_alone() {
    // burn's random state is process-wide and its weights are drawn lazily: two trainings at
    // once (each training its five models in parallel) must still draw only their own.
    let (tmp, d, m) = setup();
    let cfg = |seed| TrainConfig {
        seed,
        ..TrainConfig::with_epochs(2)
    };
    let run = |seed: u64, dir: &str| {
        let out = tmp.path().join(dir);
        train_models(&d, &m, Path::new("data"), &cfg(seed), &out, None, &mut ()).unwrap();
        model_bytes(&out)
    };
    let alone = [run(1, "alone1"), run(2, "alone2")];
    let together = std::thread::scope(|s| {
        let a = s.spawn(|| run(1, "together1"));
        let b = s.spawn(|| run(2, "together2"));
        [a.join().unwrap(), b.join().unwrap()]
    });
    assert_eq!(alone, together);
    assert_ne!(
        alone[0], alone[1],
        "the seeds must matter for the test to mean anything"
    );
}

#[test]
fn bad_inputs_give_clear_errors() {
    let (tmp, d, m) = setup();
    let dir = tmp.path().join("models");
    let quick = TrainConfig::with_epochs(1);
    train_models(&d, &m, Path::new("data"), &quick, &dir, None, &mut Quiet(0)).unwrap();
    let mut e = Estimators::load(&dir).unwrap();
    let mut out = [0.0; NUM_ESTIMATORS];
    let err = e
        .predict_batch(&[0.0; FEATURE_LEN - 1], &mut out)
        .unwrap_err()
        .to_string();
    assert!(err.contains("features"), "{err}");
    let mut nan = [0.0f32; FEATURE_LEN];
    nan[5] = f32::NAN;
    let err = e.predict_batch(&nan, &mut out).unwrap_err().to_string();
    assert!(err.contains("features[0][5]"), "{err}");
    let err = e
        .predict_batch(&[0.0; FEATURE_LEN], &mut [0.0; 3])
        .unwrap_err()
        .to_string();
    assert!(err.contains("out"), "{err}");
    std::fs::write(dir.join("two.bpk"), b"not a model").unwrap();
    let err = Estimators::load(&dir).unwrap_err().to_string();
    assert!(err.contains("two.bpk"), "{err}");
    std::fs::remove_file(dir.join("two.bpk")).unwrap();
    let err = Estimators::load(&dir).unwrap_err().to_string();
    assert!(err.contains("two.bpk"), "{err}");
    let err = Estimators::load(tmp.path()).unwrap_err().to_string();
    assert!(err.contains("models.json"), "{err}");
    let err = train_models(
        &Dataset::default(),
        &m,
        Path::new("data"),
        &quick,
        &dir,
        None,
        &mut Quiet(0),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("empty"), "{err}");
    for lr in [0.0, -1e-3, f64::NAN] {
        let bad = TrainConfig {
            fit: FitConfig {
                learning_rate: lr,
                ..quick.fit
            },
            ..quick.clone()
        };
        let err = train_models(
            &d,
            &m,
            Path::new("data"),
            &bad,
            &tmp.path().join("bad-lr"),
            None,
            &mut Quiet(0),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("learning_rate"), "{lr}: {err}");
    }
    let err = train_models(
        &d,
        &m,
        Path::new("data"),
        &TrainConfig {
            label: mogt_estimators::LabelKind::Counterfactual,
            ..quick.clone()
        },
        &dir,
        None,
        &mut Quiet(0),
    )
    .unwrap_err()
    .to_string();
    // The synthetic sweep's rows carry no counterfactual label (only synergy trials do).
    assert!(err.contains("no rows with a counterfactual label"), "{err}");
    // With one on every row, the same options train on it and say so.
    let mut cf = d.clone();
    cf.label_counterfactual = cf.label_final.clone();
    let file = train_models(
        &cf,
        &m,
        Path::new("data"),
        &TrainConfig {
            label: mogt_estimators::LabelKind::Counterfactual,
            ..quick
        },
        &tmp.path().join("cf-models"),
        None,
        &mut Quiet(0),
    )
    .unwrap();
    assert_eq!(file.label, mogt_estimators::LabelKind::Counterfactual);
}
