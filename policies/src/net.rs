//! The multi-layer perceptron every learner uses (Q-network, actor, critic), with weights drawn
//! from the learner's own seeded stream instead of burn's process-wide seed, and fixed
//! parameter ids, so the same seed gives the same weights and byte-identical files.

use burn::module::{Module, Param, ParamId};
use burn::nn::Linear;
use burn::store::ModuleRecord;
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::{Bytes, Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::error::{Result, invalid, model_err};
use crate::policy_dir::PolicyDir;
use burn::optim::ModuleOptimizer;

/// Hidden-layer non-linearity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// max(0, x) (DQN's default).
    Relu,
    /// tanh(x) (PPO's default, as in SB3 and CleanRL).
    Tanh,
}

/// A dense network `inputs -> hidden... -> outputs`, linear output.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

/// Shape of an [`Mlp`] (stored in `policy.json`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MlpShape {
    /// Input width.
    pub inputs: usize,
    /// Hidden layer widths.
    pub hidden: Vec<usize>,
    /// Output width.
    pub outputs: usize,
    /// Hidden non-linearity.
    pub activation: Activation,
}

impl MlpShape {
    /// A network with weights and biases U(-k, k), k = 1 / sqrt(fan_in) (burn's and PyTorch's
    /// default), the last layer's scaled by `out_scale` (small for policy heads), drawn from `rng`.
    /// Parameter ids are `first_id`, `first_id + 1`, ...: networks trained by one optimiser
    /// (PPO's actor and critic) need disjoint ids, or their gradients and Adam states mix.
    ///
    /// # Errors
    /// A zero width.
    pub fn init(
        &self,
        out_scale: f32,
        first_id: u64,
        rng: &mut impl rand::Rng,
        device: &Device,
    ) -> Result<Mlp> {
        let mut widths = vec![self.inputs];
        widths.extend_from_slice(&self.hidden);
        widths.push(self.outputs);
        if widths.contains(&0) {
            return Err(invalid(
                "hidden",
                format!("layer widths {widths:?} must be >= 1"),
            ));
        }
        let last = widths.len() - 2;
        fn param<const D: usize>(
            id: &mut u64,
            values: Vec<f32>,
            shape: [usize; D],
            device: &Device,
        ) -> Param<Tensor<D>> {
            *id += 1;
            let t = Tensor::from_data(TensorData::new(values, shape), device);
            Param::initialized(ParamId::from(*id - 1), t).set_require_grad(true)
        }
        let mut id = first_id;
        let layers = widths
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let k = 1.0 / (w[0] as f32).sqrt() * if i == last { out_scale } else { 1.0 };
                let mut draw = |n: usize| (0..n).map(|_| rng.random_range(-k..=k)).collect();
                let weight = draw(w[0] * w[1]);
                let bias = draw(w[1]);
                Linear {
                    weight: param(&mut id, weight, [w[0], w[1]], device),
                    bias: Some(param(&mut id, bias, [w[1]], device)),
                }
            })
            .collect();
        Ok(Mlp { layers })
    }
}

/// tanh(x) as 2 sigmoid(2x) - 1. burn's `flex` backend computes `tanh` element by element with
/// libm's `tanhf`, which took 60 % of PPO's training time (perf, benchmarks/RESULTS.md); its
/// `sigmoid` goes through `expf`, several times faster, and the four element-wise passes cost
/// less than that. The two agree to ~1e-7 absolutely (tested).
#[must_use]
pub fn fast_tanh(x: Tensor<2>) -> Tensor<2> {
    sigmoid(x.mul_scalar(2.0)).mul_scalar(2.0).sub_scalar(1.0)
}

impl Mlp {
    /// Outputs `[batch, outputs]` of inputs `[batch, inputs]`.
    #[must_use]
    pub fn forward(&self, x: Tensor<2>, activation: Activation) -> Tensor<2> {
        let last = self.layers.len().saturating_sub(1);
        let mut h = x;
        for (i, layer) in self.layers.iter().enumerate() {
            h = layer.forward(h);
            if i < last {
                h = match activation {
                    Activation::Relu => relu(h),
                    Activation::Tanh => fast_tanh(h),
                };
            }
        }
        h
    }

    /// The network as burnpack bytes (burn's format).
    ///
    /// # Errors
    /// burn's serialisation error.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let bytes = self
            .clone()
            .into_record()
            .into_bytes()
            .map_err(|e| model_err("<memory>", e))?;
        Ok(bytes.to_vec())
    }

    /// Loads the network file `name` of `dir` into a network of `shape` on `device`.
    ///
    /// # Errors
    /// A missing or corrupt file, or a file of another shape.
    pub fn load(shape: &MlpShape, dir: &PolicyDir, name: &str, device: &Device) -> Result<Self> {
        Self::from_bytes(shape, dir.read_bytes(name)?, device, name)
    }

    /// Loads burnpack bytes into a network of `shape` on `device` (`what` names the file in
    /// errors).
    ///
    /// # Errors
    /// Corrupt bytes or a file of another shape.
    pub fn from_bytes(
        shape: &MlpShape,
        bytes: Vec<u8>,
        device: &Device,
        what: &str,
    ) -> Result<Self> {
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
            .map_err(|e| model_err(what, e))?;
        let mut rng = mogt_mdp::seed::rng_from_seed(0);
        shape
            .init(1.0, 0, &mut rng, device)?
            .try_load_record(record)
            .map_err(|e| model_err(what, e))
    }
}

/// A `[rows, cols]` tensor of host values.
#[must_use]
pub fn tensor2(values: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}

/// The values of a tensor on the host, row-major.
///
/// # Errors
/// A tensor that is not f32.
pub fn host<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>> {
    t.into_data()
        .try_into_vec::<f32>()
        .map_err(|e| invalid("tensor", format!("{e:?}")))
}

/// Index of the largest of `row` (first on ties; NaN never wins).
#[must_use]
pub fn argmax(row: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in row.iter().enumerate() {
        if v > row[best] || row[best].is_nan() {
            best = i;
        }
    }
    best
}

/// The [`argmax`] of each `width`-wide row of `values` into `out` (one action per row).
pub fn argmax_rows(values: &[f32], width: usize, out: &mut [i64]) {
    for (a, row) in out.iter_mut().zip(values.chunks_exact(width)) {
        *a = argmax(row) as i64;
    }
}

/// The argmax action of each row of `net` (of `shape`) on the `[rows x inputs]` input `x`,
/// into `out` (one entry per row): the greedy actions of a Q-network or an actor.
///
/// # Errors
/// burn failures.
pub fn greedy_rows(
    net: &Mlp,
    shape: &MlpShape,
    x: Vec<f32>,
    device: &Device,
    out: &mut [i64],
) -> Result<()> {
    let y = host(net.forward(
        tensor2(x, out.len(), shape.inputs, device),
        shape.activation,
    ))?;
    argmax_rows(&y, shape.outputs, out);
    Ok(())
}

/// Writes Adam's state `optim` to the file `name` of `dir`.
///
/// # Errors
/// burn's serialisation or I/O failures.
pub fn save_optim(dir: &PolicyDir, name: &str, optim: &ModuleOptimizer) -> Result<()> {
    let bytes = optim.into_bytes().map_err(|e| model_err(name, e))?;
    dir.write_bytes(name, &bytes)
}

/// `fresh` (a new optimiser of the run's config) with the state saved in the file `name`.
///
/// # Errors
/// A missing or corrupt file.
pub fn load_optim(dir: &PolicyDir, name: &str, fresh: ModuleOptimizer) -> Result<ModuleOptimizer> {
    fresh
        .from_bytes(Bytes::from_bytes_vec(dir.read_bytes(name)?))
        .map_err(|e| model_err(name, e))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use mogt_mdp::seed::rng_from_seed;

    fn shape() -> MlpShape {
        MlpShape {
            inputs: 3,
            hidden: vec![8, 8],
            outputs: 4,
            activation: Activation::Tanh,
        }
    }

    #[test]
    fn saved_bytes_reload_to_identical_outputs_and_seeds_fix_the_weights() {
        let dev = Device::flex();
        let net = shape().init(1.0, 0, &mut rng_from_seed(3), &dev).unwrap();
        let bytes = net.to_bytes().unwrap();
        let back = Mlp::from_bytes(&shape(), bytes.clone(), &dev, "test").unwrap();
        let x: Vec<f32> = (0..15).map(|i| i as f32 * 0.3 - 2.0).collect();
        let out =
            |m: &Mlp| host(m.forward(tensor2(x.clone(), 5, 3, &dev), Activation::Tanh)).unwrap();
        assert_eq!(out(&net), out(&back));
        // Same seed, same bytes; another seed, other weights.
        let again = shape().init(1.0, 0, &mut rng_from_seed(3), &dev).unwrap();
        assert_eq!(again.to_bytes().unwrap(), bytes);
        let other = shape().init(1.0, 0, &mut rng_from_seed(4), &dev).unwrap();
        assert_ne!(out(&other), out(&net));
        let wrong = MlpShape {
            outputs: 5,
            ..shape()
        };
        assert!(Mlp::from_bytes(&wrong, bytes, &dev, "test").is_err());
    }

    #[test]
    fn fast_tanh_agrees_with_tanh() {
        let dev = Device::flex();
        let xs: Vec<f32> = (-400..=400).map(|i| i as f32 * 0.05).collect();
        let n = xs.len();
        let got = host(fast_tanh(tensor2(xs.clone(), 1, n, &dev))).unwrap();
        for (x, y) in xs.iter().zip(&got) {
            assert!(
                (x.tanh() - y).abs() < 5e-7,
                "tanh({x}) = {} vs {y}",
                x.tanh()
            );
        }
        assert_eq!(got[0], -1.0);
        assert_eq!(got[n - 1], 1.0);
    }

    #[test]
    fn argmax_takes_the_first_of_ties() {
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 0.0]), 1);
        assert_eq!(argmax(&[f32::NAN, 0.0]), 1);
        let mut out = [0i64; 2];
        argmax_rows(&[0.0, 2.0, 1.0, 5.0, 4.0, 3.0], 3, &mut out);
        assert_eq!(out, [1, 0]);
    }
}
