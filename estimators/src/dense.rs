//! The classifier's inference form: the same network with each 3 x 3 convolution written out
//! as the dense matrix it applies to its small grid (28 palm cells, 24 per finger), so a
//! forward pass is six matrix products and no convolution.
//!
//! Why: on burn's `flex` CPU backend a convolution over a 4 x 7 grid costs far more per call
//! than the 28 x 168 product it amounts to, and inference runs on every tick of every voting
//! env (benchmarks/RESULTS.md, "Estimators"). Training keeps burn's `Conv2d` (autodiff, the
//! paper's structure); every probability the project reports or decides with - thresholds,
//! metrics, early stopping, the voting rule - comes from this form, so they agree bit for bit.
//! The two forms agree to float rounding (tested).

use burn::module::Param;
use burn::nn::Linear;
use burn::nn::conv::Conv2d;
use burn::tensor::activation::relu;
use burn::tensor::module::linear;
use burn::tensor::{Device, Tensor, TensorData};
use mogt_envs::world::{FINGER_GRID, PALM_GRID};

use crate::error::{Result, invalid};
use crate::model::{Classifier, DENSE_IN, FINGER_CELLS, PALM_CELLS};

/// One dense layer: weight `[in, out]`, bias `[out]`.
#[derive(Debug, Clone)]
struct Layer {
    weight: Tensor<2>,
    bias: Tensor<1>,
}

impl Layer {
    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        linear(x, self.weight.clone(), Some(self.bias.clone()))
    }
}

/// A [`Classifier`] in inference form (logits of model rows, as [`Classifier::forward`]).
#[derive(Debug, Clone)]
pub struct DenseClassifier {
    dense1: Layer,
    dense2: Layer,
    palm: Layer,
    finger: Layer,
    head: Layer,
    out: Layer,
}

fn host<const D: usize>(t: Tensor<D>, what: &str) -> Result<Vec<f32>> {
    t.into_data()
        .try_to_vec::<f32>()
        .map_err(|e| invalid(what, format!("{e:?}")))
}

fn host_param<const D: usize>(p: &Param<Tensor<D>>, what: &str) -> Result<Vec<f32>> {
    host(p.val(), what)
}

fn tensor2(v: Vec<f32>, shape: [usize; 2], device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v, shape), device)
}

fn tensor1(v: Vec<f32>, device: &Device) -> Tensor<1> {
    let n = v.len();
    Tensor::from_data(TensorData::new(v, [n]), device)
}

fn dense_layer(l: &Linear, what: &str, device: &Device) -> Result<Layer> {
    let [i, o] = l.weight.val().dims();
    let bias = match &l.bias {
        Some(b) => host_param(b, what)?,
        None => vec![0.0; o],
    };
    Ok(Layer {
        weight: tensor2(host_param(&l.weight, what)?, [i, o], device),
        bias: tensor1(bias, device),
    })
}

/// The dense matrix `[cells, channels * cells]` of a one-input-channel 3 x 3 "same"
/// convolution over an `h x w` grid, with its bias repeated per output cell; the output
/// columns are in burn's `[channel, row, column]` flattening order.
fn conv_layer(c: &Conv2d, (h, w): (usize, usize), what: &str, device: &Device) -> Result<Layer> {
    let [channels, inputs, kh, kw] = c.weight.val().dims();
    if inputs != 1 || [kh, kw] != [3, 3] || c.stride != [1, 1] || c.dilation != [1, 1] {
        return Err(invalid(
            what,
            "expected a one-channel 3 x 3 convolution, stride 1",
        ));
    }
    let k = host_param(&c.weight, what)?;
    let bias = match &c.bias {
        Some(b) => host_param(b, what)?,
        None => vec![0.0; channels],
    };
    let cells = h * w;
    let cols = channels * cells;
    let mut m = vec![0.0f32; cells * cols];
    let grid = |ny: usize, nx: usize| (0..ny).flat_map(move |y| (0..nx).map(move |x| (y, x)));
    for ch in 0..channels {
        for (cell, (oy, ox)) in grid(h, w).enumerate() {
            for (tap, (dy, dx)) in grid(3, 3).enumerate() {
                // Same padding: tap (dy, dx) reads input (oy + dy - 1, ox + dx - 1), zero
                // outside the grid; (iy, ix) below are those plus one.
                let (iy, ix) = (oy + dy, ox + dx);
                if (1..=h).contains(&iy) && (1..=w).contains(&ix) {
                    m[((iy - 1) * w + ix - 1) * cols + ch * cells + cell] = k[ch * 9 + tap];
                }
            }
        }
    }
    let b: Vec<f32> = (0..cols).map(|col| bias[col / cells]).collect();
    Ok(Layer {
        weight: tensor2(m, [cells, cols], device),
        bias: tensor1(b, device),
    })
}

impl DenseClassifier {
    /// The inference form of `model`, its weights copied onto `device`.
    ///
    /// # Errors
    /// A layer whose shape is not the classifier's (a model of another architecture).
    pub fn new(model: &Classifier, device: &Device) -> Result<Self> {
        let (d1, d2, palm, finger, head, out) = model.layers();
        Ok(Self {
            dense1: dense_layer(d1, "dense1", device)?,
            dense2: dense_layer(d2, "dense2", device)?,
            palm: conv_layer(palm, PALM_GRID, "palm", device)?,
            finger: conv_layer(finger, FINGER_GRID, "finger", device)?,
            head: dense_layer(head, "head", device)?,
            out: dense_layer(out, "out", device)?,
        })
    }

    /// Logits `[batch, 1]` of model rows `[batch, MODEL_INPUT]`.
    #[must_use]
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let [b, _] = x.dims();
        let dense = x.clone().narrow(1, 0, DENSE_IN);
        let dense = relu(self.dense2.forward(relu(self.dense1.forward(dense))));
        let palm = relu(self.palm.forward(x.clone().narrow(1, DENSE_IN, PALM_CELLS)));
        let fingers = x
            .narrow(1, DENSE_IN + PALM_CELLS, 3 * FINGER_CELLS)
            .reshape([b * 3, FINGER_CELLS]);
        let fingers = relu(self.finger.forward(fingers)).reshape([b as i32, -1]);
        let h = relu(
            self.head
                .forward(Tensor::cat(vec![dense, palm, fingers], 1)),
        );
        self.out.forward(h)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::model::{ClassifierConfig, MODEL_INPUT};

    #[test]
    fn the_dense_form_gives_the_convolution_networks_logits() {
        let device = Device::flex();
        device.seed(7);
        let model = ClassifierConfig::default().init(&device);
        let dense = DenseClassifier::new(&model, &device).unwrap();
        let rows = 13;
        // Values of both signs, and every grid cell distinct, so a misplaced tap would show.
        let x: Vec<f32> = (0..rows * MODEL_INPUT)
            .map(|i| ((i * 37 % 101) as f32 / 50.0) - 1.0)
            .collect();
        let t = || tensor2(x.clone(), [rows, MODEL_INPUT], &device);
        let a = host(model.forward(t()), "a").unwrap();
        let b = host(dense.forward(t()), "b").unwrap();
        assert_eq!(a.len(), rows);
        for (p, q) in a.iter().zip(&b) {
            assert!((p - q).abs() <= 1e-5 * (1.0 + p.abs()), "{p} vs {q}");
        }
        // And not trivially: the logits differ between rows.
        assert!(a.iter().any(|&v| (v - a[0]).abs() > 1e-3));
    }
}
