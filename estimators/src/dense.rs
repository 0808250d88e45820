//! The classifier's inference form: the same network with each 3 x 3 convolution written out
//! as the dense matrix it applies to its small grid (28 palm cells, 24 per finger), so a
//! forward pass is six matrix products and no convolution.
//!
//! Why: on burn's `flex` CPU backend a convolution over a 4 x 7 grid costs far more per call
//! than the 28 x 168 product it amounts to, and inference runs on every tick of every voting
//! env (benchmarks/RESULTS.md, "Estimators"). Training keeps burn's `Conv2d` (autodiff, the
//! paper's structure); every probability the project reports or decides with - thresholds,
//! metrics, early stopping, the voting rule - comes from this form, so they agree bit for bit.
//! The two forms agree to float rounding (tested). The products run on the host
//! ([`crate::kernel`]), not through burn: no tensor is built per call and a row's logit does not
//! depend on the batch it is scored in.

use burn::module::Param;
use burn::nn::Linear;
use burn::nn::conv::Conv2d;
use burn::tensor::Tensor;
use mogt_envs::world::{FINGER_GRID, PALM_GRID};
use pulp::Arch;

use crate::error::{Result, invalid};
use crate::kernel::{HostLayer, Strides, affine};
use crate::model::{Classifier, DENSE_IN, FINGER_CELLS, MODEL_INPUT, PALM_CELLS};

/// A [`Classifier`] in inference form (logits of model rows, as [`Classifier::forward`]).
#[derive(Debug, Clone)]
pub struct DenseClassifier {
    dense1: HostLayer,
    dense2: HostLayer,
    palm: HostLayer,
    finger: HostLayer,
    head: HostLayer,
    out: HostLayer,
    arch: Arch,
}

/// Reusable activations of [`DenseClassifier::logits`]: sized on first use, then kept.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    dense: Vec<f32>,
    concat: Vec<f32>,
    hidden: Vec<f32>,
    out: Vec<f32>,
}

fn host<const D: usize>(t: Tensor<D>, what: &str) -> Result<Vec<f32>> {
    t.into_data()
        .try_to_vec::<f32>()
        .map_err(|e| invalid(what, format!("{e:?}")))
}

fn host_param<const D: usize>(p: &Param<Tensor<D>>, what: &str) -> Result<Vec<f32>> {
    host(p.val(), what)
}

/// A layer's row-major `[inputs, outputs]` weight, its bias and its shape.
struct Dense {
    weight: Vec<f32>,
    bias: Vec<f32>,
    inputs: usize,
    outputs: usize,
}

impl Dense {
    fn host(&self) -> HostLayer {
        HostLayer::new(&self.weight, &self.bias, self.inputs, self.outputs)
    }
}

fn dense_layer(l: &Linear, what: &str) -> Result<Dense> {
    let [i, o] = l.weight.val().dims();
    let bias = match &l.bias {
        Some(b) => host_param(b, what)?,
        None => vec![0.0; o],
    };
    Ok(Dense {
        weight: host_param(&l.weight, what)?,
        bias,
        inputs: i,
        outputs: o,
    })
}

/// The dense matrix `[cells, channels * cells]` of a one-input-channel 3 x 3 "same"
/// convolution over an `h x w` grid, with its bias repeated per output cell; the output
/// columns are in burn's `[channel, row, column]` flattening order.
fn conv_layer(c: &Conv2d, (h, w): (usize, usize), what: &str) -> Result<Dense> {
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
    Ok(Dense {
        weight: m,
        bias: (0..cols).map(|col| bias[col / cells]).collect(),
        inputs: cells,
        outputs: cols,
    })
}

/// The head's weight with its input rows moved to where the padded branch outputs lie in the
/// concatenation (`[dense | palm | finger 0 | finger 1 | finger 2]`, each padded to whole
/// blocks): zero rows for the padding.
fn head_layer(head: &Dense, parts: &[(usize, usize)]) -> Result<HostLayer> {
    let real: usize = parts.iter().map(|p| p.0).sum();
    if real != head.inputs {
        return Err(invalid(
            "head",
            format!("{} inputs, the branches give {real}", head.inputs),
        ));
    }
    let o = head.outputs;
    let padded: usize = parts.iter().map(|p| p.1).sum();
    let mut w = vec![0.0f32; padded * o];
    let (mut src, mut dst) = (0, 0);
    for &(n, cols) in parts {
        w[dst * o..(dst + n) * o].copy_from_slice(&head.weight[src * o..(src + n) * o]);
        src += n;
        dst += cols;
    }
    Ok(HostLayer::new(&w, &head.bias, padded, o))
}

impl DenseClassifier {
    /// The inference form of `model`, its weights copied to the host.
    ///
    /// # Errors
    /// A layer whose shape is not the classifier's (a model of another architecture).
    pub fn new(model: &Classifier) -> Result<Self> {
        let (d1, d2, palm, finger, head, out) = model.layers();
        let (dense1, dense2) = (dense_layer(d1, "dense1")?, dense_layer(d2, "dense2")?);
        let palm = conv_layer(palm, PALM_GRID, "palm")?;
        let finger = conv_layer(finger, FINGER_GRID, "finger")?;
        let (dense2, palm, finger) = (dense2.host(), palm.host(), finger.host());
        if dense1.inputs != DENSE_IN
            || palm.inputs() != PALM_CELLS
            || finger.inputs() != FINGER_CELLS
        {
            return Err(invalid(
                "model",
                "branch inputs are not the model row's blocks",
            ));
        }
        let parts = [
            (dense2.outputs(), dense2.cols()),
            (palm.outputs(), palm.cols()),
            (finger.outputs(), finger.cols()),
            (finger.outputs(), finger.cols()),
            (finger.outputs(), finger.cols()),
        ];
        let head = head_layer(&dense_layer(head, "head")?, &parts)?;
        let out = dense_layer(out, "out")?.host();
        if dense2.inputs() != dense1.outputs || out.inputs() != head.outputs() || out.outputs() != 1
        {
            return Err(invalid("model", "layer sizes do not chain"));
        }
        Ok(Self {
            dense1: dense1.host(),
            dense2,
            palm,
            finger,
            head,
            out,
            arch: Arch::new(),
        })
    }

    /// Logits of the model rows `x` (`n * MODEL_INPUT` values) into `logits` (`n` values).
    ///
    /// # Errors
    /// `x` not whole rows, or `logits` not one per row.
    pub fn logits(&self, x: &[f32], logits: &mut [f32], scratch: &mut Scratch) -> Result<()> {
        let n = logits.len();
        if x.len() != n * MODEL_INPUT {
            return Err(invalid(
                "rows",
                format!("{} values for {n} rows of {MODEL_INPUT}", x.len()),
            ));
        }
        let a = self.arch;
        let d1 = self.dense1.cols();
        let cat = self.head.inputs();
        let hid = self.head.cols();
        let oc = self.out.cols();
        scratch.dense.resize(n * d1, 0.0);
        scratch.concat.resize(n * cat, 0.0);
        scratch.hidden.resize(n * hid, 0.0);
        scratch.out.resize(n * oc, 0.0);
        let st = |x_stride, x_off, y_stride, y_off| Strides {
            x_stride,
            x_off,
            y_stride,
            y_off,
        };
        affine(
            a,
            &self.dense1,
            x,
            &mut scratch.dense,
            st(MODEL_INPUT, 0, d1, 0),
            n,
            true,
        );
        let c = &mut scratch.concat;
        affine(
            a,
            &self.dense2,
            &scratch.dense,
            c,
            st(d1, 0, cat, 0),
            n,
            true,
        );
        let mut at = self.dense2.cols();
        affine(
            a,
            &self.palm,
            x,
            c,
            st(MODEL_INPUT, DENSE_IN, cat, at),
            n,
            true,
        );
        at += self.palm.cols();
        for f in 0..3 {
            let off = DENSE_IN + PALM_CELLS + f * FINGER_CELLS;
            affine(
                a,
                &self.finger,
                x,
                c,
                st(MODEL_INPUT, off, cat, at),
                n,
                true,
            );
            at += self.finger.cols();
        }
        affine(
            a,
            &self.head,
            c,
            &mut scratch.hidden,
            st(cat, 0, hid, 0),
            n,
            true,
        );
        affine(
            a,
            &self.out,
            &scratch.hidden,
            &mut scratch.out,
            st(hid, 0, oc, 0),
            n,
            false,
        );
        for (l, o) in logits.iter_mut().zip(scratch.out.chunks_exact(oc)) {
            *l = o[0];
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::model::ClassifierConfig;
    use burn::tensor::{Device, TensorData};

    #[test]
    fn the_dense_form_gives_the_convolution_networks_logits() {
        let device = Device::flex();
        device.seed(7);
        let model = ClassifierConfig::default().init(&device);
        let dense = DenseClassifier::new(&model).unwrap();
        let rows = 13;
        // Values of both signs, and every grid cell distinct, so a misplaced tap would show.
        let x: Vec<f32> = (0..rows * MODEL_INPUT)
            .map(|i| ((i * 37 % 101) as f32 / 50.0) - 1.0)
            .collect();
        let t = Tensor::from_data(TensorData::new(x.clone(), [rows, MODEL_INPUT]), &device);
        let a = host(model.forward(t), "a").unwrap();
        let mut b = vec![0.0; rows];
        let mut scratch = Scratch::default();
        dense.logits(&x, &mut b, &mut scratch).unwrap();
        assert_eq!(a.len(), rows);
        for (p, q) in a.iter().zip(&b) {
            assert!((p - q).abs() <= 1e-5 * (1.0 + p.abs()), "{p} vs {q}");
        }
        // And not trivially: the logits differ between rows.
        assert!(a.iter().any(|&v| (v - a[0]).abs() > 1e-3));
        // A row alone has the bits it has in the batch (the vote cannot flip with batching).
        let mut one = [0.0];
        dense
            .logits(&x[4 * MODEL_INPUT..5 * MODEL_INPUT], &mut one, &mut scratch)
            .unwrap();
        assert_eq!(one[0].to_bits(), b[4].to_bits());
        // Rows like a grasp's: untouched pads read 0, so a row alone skips those inputs (and
        // the zeros ReLU leaves downstream) while the 8-row block multiplies them: still the
        // same bits, row by row.
        let mut sparse = x.clone();
        for (r, row) in sparse.chunks_mut(MODEL_INPUT).enumerate() {
            let untouched = if r % 3 == 0 {
                DENSE_IN
            } else {
                DENSE_IN + PALM_CELLS
            };
            row[untouched..].fill(0.0);
        }
        let mut batch = vec![0.0; rows];
        dense.logits(&sparse, &mut batch, &mut scratch).unwrap();
        for (r, row) in sparse.chunks(MODEL_INPUT).enumerate() {
            dense.logits(row, &mut one, &mut scratch).unwrap();
            assert_eq!(one[0].to_bits(), batch[r].to_bits(), "row {r}");
        }
        // Rows of the wrong length are an error, not a panic.
        assert!(
            dense
                .logits(&x[..MODEL_INPUT + 1], &mut one, &mut scratch)
                .is_err()
        );
    }
}
