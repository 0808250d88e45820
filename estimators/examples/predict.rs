//! Scores every row of a dataset with a models directory and writes the five models'
//! probabilities as `probs.npy` (rows x 5, `EstimatorModel::ALL` order) beside nothing else:
//! for offline study of thresholds and of the voting rule on counterfactual rows.
//!
//! `cargo run --release -p mogt-estimators --example predict -- DATA_DIR MODELS_DIR OUT.npy`

use std::path::PathBuf;

use mogt_envs::grasp::estimator::{NUM_ESTIMATORS, QuantityEstimator};
use mogt_envs::world::FEATURE_LEN;
use mogt_estimators::{Dataset, Estimators};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let [data, models, out] = args.as_slice() else {
        return Err("usage: predict DATA_DIR MODELS_DIR OUT.npy".into());
    };
    let (ds, _) = Dataset::load(data)?;
    let mut est = Estimators::load(models)?;
    let n = ds.features.len() / FEATURE_LEN;
    let mut probs = vec![0.0f32; n * NUM_ESTIMATORS];
    for (f, o) in ds
        .features
        .chunks(FEATURE_LEN * 4096)
        .zip(probs.chunks_mut(NUM_ESTIMATORS * 4096))
    {
        est.predict_batch(f, o)?;
    }
    mogt_estimators::npy::write(out, &probs, &[n, NUM_ESTIMATORS])?;
    println!("{n} rows -> {}", out.display());
    Ok(())
}
