//! Estimator inference: microseconds per sample for all five models at batch 1 and 64 on one
//! core (the voting rule's per-tick call). Figures and commands: benchmarks/RESULTS.md,
//! "Estimators".
//!
//! Run: `cargo bench -p mogt-estimators --bench estimators` with `MOGT_MODELS=runs/models`
//! (a `mogt train` output); without it, models trained for one epoch on random rows are used
//! (the cost does not depend on the weights).

#![allow(missing_docs)] // criterion_group! generates an undocumented fn

mod common;

use std::hint::black_box;
use std::path::PathBuf;

use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Tensor, TensorData};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use mogt_envs::grasp::estimator::{NUM_ESTIMATORS, QuantityEstimator};
use mogt_envs::world::{Domain, FEATURE_LEN};
use mogt_estimators::dataset::LabelKind;
use mogt_estimators::model::{Classifier, MODEL_INPUT};
use mogt_estimators::models::load_model;
use mogt_estimators::{
    Dataset, DatasetConfig, Estimators, ModelsFile, Split, TrainConfig, train_models,
};
use rand::{Rng as _, SeedableRng as _};

use common::{group, pool};

/// Random rows: 60 trials of 20 rows, labels 0..=4 per trial.
fn random_dataset() -> Dataset {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let mut d = Dataset::default();
    for t in 0..60u32 {
        let label = (t % 5) as u8;
        for k in 0..20u32 {
            for _ in 0..FEATURE_LEN {
                d.features.push(rng.random::<f32>());
            }
            d.trial.push(t);
            d.tick.push(k);
            d.pregrasp_id.push(0);
            d.routine.push(0);
            d.domain.push(0);
            d.label_final.push(label);
            d.split.push((t % 3) as u8);
        }
    }
    d
}

fn models_dir(tmp: &std::path::Path) -> PathBuf {
    if let Some(dir) = std::env::var_os("MOGT_MODELS") {
        return PathBuf::from(dir);
    }
    let d = random_dataset();
    let data = tmp.join("data");
    let m = d
        .save(&data, &DatasetConfig::default(), "random", Domain::Sim)
        .expect("dataset");
    let out = tmp.join("models");
    let cfg = TrainConfig::with_epochs(1);
    train_models(&d, &m, &data, &cfg, &out, None, &mut ()).expect("train");
    out
}

/// What the voting rule scores: `batch` synergy-trial rows (counterfactual-labelled ticks) spread
/// over the test split of the models' own dataset when it is on disk; else a dense synthetic
/// pattern (every taxel non-zero, unlike a real grasp).
fn bench_rows(file: &ModelsFile, batch: usize) -> Vec<f32> {
    let real = Dataset::load(std::path::Path::new(&file.dataset))
        .ok()
        .and_then(|(d, _)| {
            let rows = d
                .labelled_rows(Split::Test, LabelKind::Counterfactual)
                .ok()?;
            let step = (rows.len() / batch).max(1);
            let picked: Vec<usize> = rows.iter().step_by(step).take(batch).copied().collect();
            (picked.len() == batch).then(|| {
                picked
                    .iter()
                    .flat_map(|&r| d.row(r).iter().copied())
                    .collect()
            })
        });
    if real.is_some() {
        eprintln!("estimators bench: rows of {}", file.dataset);
    }
    real.unwrap_or_else(|| {
        (0..batch * FEATURE_LEN)
            .map(|i| (i % 7) as f32 * 0.1)
            .collect()
    })
}

fn inference(c: &mut Criterion) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = models_dir(tmp.path());
    let mut est = Estimators::load(&dir).expect("models");
    // One core: the voting rule's per-tick call runs on one.
    let pool = pool(1);
    let mut g = group(c, "estimators", 30, 500, 2000);
    for batch in [1usize, 64] {
        let feats = bench_rows(&est.file, batch);
        let mut out = vec![0.0f32; batch * NUM_ESTIMATORS];
        g.throughput(Throughput::Elements(batch as u64));
        g.bench_with_input(BenchmarkId::new("five_models", batch), &batch, |b, _| {
            pool.install(|| {
                b.iter(|| {
                    est.predict_batch(black_box(&feats), &mut out)
                        .expect("predict");
                    black_box(&out);
                });
            });
        });
        // The training graph (burn's Conv2d) on the same model rows: what the inference form
        // (mogt_estimators::dense) replaces.
        let conv = conv_models(&dir, &est.file);
        let device = Device::flex();
        let rows: Vec<f32> = {
            let plan = est.file.normalisation.plan();
            let mut r = Vec::new();
            plan.extend(&feats, &(0..batch).collect::<Vec<_>>(), &mut r);
            r
        };
        let conv_id = BenchmarkId::new("five_models_conv", batch);
        g.bench_with_input(conv_id, &batch, |b, _| {
            pool.install(|| b.iter(|| conv_forward(&conv, &rows, batch, &device)));
        });
    }
    g.finish();
}

/// The five training-graph classifiers' probabilities for `batch` model rows.
fn conv_forward(conv: &[Classifier], rows: &[f32], batch: usize, device: &Device) {
    // One input tensor shared by the five, as inference built it before the dense form.
    let x = Tensor::<2>::from_data(TensorData::new(rows.to_vec(), [batch, MODEL_INPUT]), device);
    for m in conv {
        black_box(sigmoid(m.forward(x.clone())).into_data());
    }
}

/// The five models of `dir` as burn's training-graph classifiers.
fn conv_models(dir: &std::path::Path, file: &ModelsFile) -> Vec<Classifier> {
    let device = Device::flex();
    mogt_envs::grasp::estimator::EstimatorModel::ALL
        .iter()
        .map(|&m| {
            let e = file.entry(m).expect("entry");
            load_model(&dir.join(&e.file), &file.arch, &device).expect("model")
        })
        .collect()
}

/// One grasp trial (30 spheres, built-in cppg2, the same pile seeds) under `routine_end`, under
/// the voting rule judged at the routine's end with no re-grasp (`voting_scored`: the same
/// physics, every step scored by the five models: the vote's inference against the physics),
/// and under the default voting rule (`voting`: its re-grasps' physics too).
fn voting_trial(c: &mut Criterion) {
    use mogt_envs::envs::{LiftRule, Lifter, VoteFrom};
    use mogt_envs::grasp::GraspTypes;
    use mogt_envs::grasp::voting::VoteTarget;
    use mogt_envs::world::{GraspWorld, SceneConfig};
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = models_dir(tmp.path());
    let scene = SceneConfig::default();
    let g = GraspTypes::default().get("cppg2").cloned().expect("cppg2");
    let syn = g.synergy(&scene.hand).expect("synergy");
    let pre = g.pre_grasp();
    let mut world = GraspWorld::new(scene, 0).expect("world");
    let rule = |max_regrasps, vote_from| LiftRule::Voting {
        models: dir.display().to_string(),
        target: VoteTarget::Exactly(2),
        consecutive: 3,
        max_regrasps,
        regrasp: Default::default(),
        vote_from,
    };
    let voting = rule(2, VoteFrom::Start);
    let scored = rule(0, VoteFrom::RoutineEnd);
    let est = Box::new(Estimators::load(&dir).expect("models"));
    let est2 = Box::new(Estimators::load(&dir).expect("models"));
    let mut rules = [
        (
            "routine_end",
            Lifter::new(&LiftRule::RoutineEnd).expect("rule"),
        ),
        (
            "voting_scored",
            Lifter::with_estimator(&scored, est2).expect("rule"),
        ),
        (
            "voting",
            Lifter::with_estimator(&voting, est).expect("rule"),
        ),
    ];
    let pool = pool(1);
    let mut g = group(c, "grasp_trial", 20, 1000, 6000);
    for (name, lifter) in &mut rules {
        let mut seed = 0u64;
        g.bench_function(*name, |b| {
            pool.install(|| {
                b.iter(|| {
                    seed = (seed + 1) % 16;
                    let t = lifter
                        .run_trial(&mut world, &pre, &syn, None, seed)
                        .expect("trial");
                    black_box(t.held);
                });
            });
        });
    }
    g.finish();
}

criterion_group!(benches, inference, voting_trial);
criterion_main!(benches);
