//! The inference form's dense layers on the host: `y = act(x W + b)` over rows of f32, with the
//! widest vector instructions the CPU has (AVX-512, AVX2 + FMA, or scalar), chosen at run time.
//!
//! Why not burn: through burn's `flex` backend the five models cost 10.8 us per row at batch
//! 64 and 71 us for one row, with tensors built per layer and call; the matrices are small (at
//! most 640 x 64), and this blocked loop runs them in about half the time at batch 64 and 40 %
//! for one row, allocating nothing (benchmarks/RESULTS.md, "Host inference kernel").
//!
//! Every output is its bias plus the products over the inputs *in input order*, each a fused
//! multiply-add, whatever the row block or vector width (a row scored alone leaves out its
//! inputs that are exactly 0, which add exactly nothing): a row's logits are the same bit for
//! bit alone or in any batch, at any thread count, and under every instruction set pulp
//! dispatches to (the scalar path fuses too).

use pulp::{Arch, Simd, WithSimd};

/// Output columns per block (one 512-bit vector of f32).
pub const LANES: usize = 16;
/// Rows per block in the batched loop: eight independent accumulators hide the multiply-add
/// latency.
const ROWS: usize = 8;
/// Most inputs a layer may have for zero inputs to be skipped (the list lives on the stack).
const MAX_LIVE: usize = 1024;

/// A dense layer with its outputs padded to whole blocks of [`LANES`] columns (zero weights
/// and bias, so padded outputs are 0 after ReLU and contribute nothing downstream).
#[derive(Debug, Clone, PartialEq)]
pub struct HostLayer {
    /// Row-major `[inputs, cols]`.
    weight: Vec<f32>,
    /// `[cols]`.
    bias: Vec<f32>,
    inputs: usize,
    outputs: usize,
    cols: usize,
}

impl HostLayer {
    /// A layer from a row-major `[inputs, outputs]` weight and its `[outputs]` bias (values
    /// past those lengths are ignored, missing ones are 0: the inference form builds these
    /// from burn's own shapes).
    #[must_use]
    pub fn new(weight: &[f32], bias: &[f32], inputs: usize, outputs: usize) -> Self {
        let cols = outputs.div_ceil(LANES) * LANES;
        let mut w = vec![0.0f32; inputs * cols];
        for (i, row) in weight.chunks(outputs.max(1)).take(inputs).enumerate() {
            w[i * cols..i * cols + row.len()].copy_from_slice(row);
        }
        let mut b = vec![0.0f32; cols];
        let n = bias.len().min(outputs);
        b[..n].copy_from_slice(&bias[..n]);
        Self {
            weight: w,
            bias: b,
            inputs,
            outputs,
            cols,
        }
    }

    /// Inputs per row.
    #[must_use]
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Real (unpadded) outputs per row.
    #[must_use]
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Outputs per row with the padding: what [`affine`] writes.
    #[must_use]
    pub fn cols(&self) -> usize {
        self.cols
    }
}

/// Where a layer reads its rows and writes its outputs: row `r`'s inputs are
/// `x[r * x_stride + x_off..][..inputs]`, its outputs `y[r * y_stride + y_off..][..cols]`.
#[derive(Debug, Clone, Copy)]
pub struct Strides {
    /// Row stride of `x`.
    pub x_stride: usize,
    /// Offset of the layer's inputs in an `x` row.
    pub x_off: usize,
    /// Row stride of `y`.
    pub y_stride: usize,
    /// Offset of the layer's outputs in a `y` row.
    pub y_off: usize,
}

struct Affine<'a> {
    layer: &'a HostLayer,
    x: &'a [f32],
    y: &'a mut [f32],
    s: Strides,
    rows: usize,
    relu: bool,
}

impl WithSimd for Affine<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(mut self, simd: S) {
        // Rows outside, columns inside: the block's eight input rows stay in the first-level
        // cache while every column strip passes (columns outside measured no faster).
        let mut r = 0;
        while r + ROWS <= self.rows {
            self.block::<S, ROWS>(simd, r);
            r += ROWS;
        }
        while r < self.rows {
            self.block::<S, 1>(simd, r);
            r += 1;
        }
    }
}

impl Affine<'_> {
    /// Rows `r..r + R`, one vector of `S`'s lanes (16, 8 or 1 columns) at a time.
    #[inline(always)]
    fn block<S: Simd, const R: usize>(&mut self, simd: S, r: usize) {
        let (layer, s) = (self.layer, self.s);
        let n = layer.inputs;
        let xs: [&[f32]; R] = std::array::from_fn(|i| {
            let at = (r + i) * s.x_stride + s.x_off;
            &self.x[at..at + n]
        });
        // One row: an input that is 0 adds exactly nothing (0 * w + acc = acc for finite w), so
        // it is skipped. After ReLU many of the head's inputs are 0 where the pads touch
        // nothing: on real synergy rows one row takes 22 us instead of 29 for the five models.
        // In blocks of eight rows an input is rarely 0 in all eight, and the list's indirection
        // cost more than it saved (334 vs 278 us at batch 64), so blocks multiply everything.
        // The sum over the other inputs keeps their order.
        if R == 1 && n <= MAX_LIVE {
            let mut live = [0u16; MAX_LIVE];
            let mut len = 0;
            for k in 0..n {
                if xs.iter().any(|x| x[k] != 0.0) {
                    live[len] = k as u16;
                    len += 1;
                }
            }
            self.columns(simd, r, &xs, live[..len].iter().map(|&k| usize::from(k)));
        } else {
            self.columns(simd, r, &xs, 0..n);
        }
    }

    /// Every column block of rows `r..r + R` over the inputs `ks` (in input order).
    #[inline(always)]
    fn columns<S: Simd, const R: usize>(
        &mut self,
        simd: S,
        r: usize,
        xs: &[&[f32]; R],
        ks: impl Iterator<Item = usize> + Clone,
    ) {
        let lanes = std::mem::size_of::<S::f32s>() / std::mem::size_of::<f32>();
        let (layer, s) = (self.layer, self.s);
        let cols = layer.cols;
        // `cols` is a whole number of 16-column blocks, so of every vector width.
        for jb in (0..cols).step_by(lanes) {
            let mut acc = [simd.partial_load_f32s(&layer.bias[jb..jb + lanes]); R];
            for k in ks.clone() {
                let at = k * cols + jb;
                let w = simd.partial_load_f32s(&layer.weight[at..at + lanes]);
                for (a, xr) in acc.iter_mut().zip(xs) {
                    *a = simd.mul_add_f32s(simd.splat_f32s(xr[k]), w, *a);
                }
            }
            for (i, &a) in acc.iter().enumerate() {
                let at = (r + i) * s.y_stride + s.y_off + jb;
                let out = &mut self.y[at..at + lanes];
                simd.partial_store_f32s(out, a);
                if self.relu {
                    for o in out {
                        // +0 for every non-positive value, so a skipped input and a multiplied
                        // one give the same bits downstream.
                        *o = if *o > 0.0 { *o } else { 0.0 };
                    }
                }
            }
        }
    }
}

/// `y = act(x W + b)` for `rows` rows laid out as `s` says (`act`: ReLU when `relu`).
///
/// # Panics
/// When `x` or `y` is too short for `rows` rows at those strides (the inference form sizes its
/// buffers from the same layers).
pub fn affine(
    arch: Arch,
    layer: &HostLayer,
    x: &[f32],
    y: &mut [f32],
    s: Strides,
    rows: usize,
    relu: bool,
) {
    arch.dispatch(Affine {
        layer,
        x,
        y,
        s,
        rows,
        relu,
    });
}

/// The logistic function `1 / (1 + e^-z)`: the one formula for every probability the project
/// decides or reports with (thresholds chosen in training, the voting rule's scores).
#[must_use]
pub fn sigmoid(z: f32) -> f32 {
    1.0 / (1.0 + (-z).exp())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn naive(w: &[f32], b: &[f32], x: &[f32], inputs: usize, outputs: usize) -> Vec<f32> {
        let rows = x.len() / inputs;
        let mut y = vec![0.0; rows * outputs];
        for r in 0..rows {
            for j in 0..outputs {
                let mut acc = b[j];
                for k in 0..inputs {
                    acc = x[r * inputs + k].mul_add(w[k * outputs + j], acc);
                }
                y[r * outputs + j] = acc;
            }
        }
        y
    }

    fn values(n: usize, seed: usize) -> Vec<f32> {
        (0..n)
            .map(|i| (((i * 7919 + seed * 104_729) % 2003) as f32 / 1001.0) - 1.0)
            .collect()
    }

    #[test]
    fn the_blocked_layer_is_the_plain_sum_in_input_order_bit_for_bit() {
        // 21 rows (two blocks of eight and five single rows), 37 outputs (padded to 48).
        let (inputs, outputs, rows) = (29, 37, 21);
        let (w, b, x) = (
            values(inputs * outputs, 1),
            values(outputs, 2),
            values(rows * inputs, 3),
        );
        let layer = HostLayer::new(&w, &b, inputs, outputs);
        assert_eq!(layer.cols(), 48);
        let s = Strides {
            x_stride: inputs,
            x_off: 0,
            y_stride: layer.cols(),
            y_off: 0,
        };
        let mut y = vec![f32::NAN; rows * layer.cols()];
        affine(Arch::new(), &layer, &x, &mut y, s, rows, false);
        let want = naive(&w, &b, &x, inputs, outputs);
        for r in 0..rows {
            for j in 0..outputs {
                assert_eq!(y[r * 48 + j].to_bits(), want[r * outputs + j].to_bits());
            }
            assert!(y[r * 48 + outputs..(r + 1) * 48].iter().all(|&v| v == 0.0));
        }
        // A row alone gives the same bits as inside the batch.
        let mut one = vec![0.0; layer.cols()];
        affine(
            Arch::new(),
            &layer,
            &x[5 * inputs..6 * inputs],
            &mut one,
            s,
            1,
            false,
        );
        assert_eq!(one, y[5 * 48..6 * 48]);
    }

    #[test]
    fn relu_strides_and_offsets_place_the_outputs() {
        let (inputs, outputs) = (3, 2);
        let w = [1.0, -1.0, 2.0, -2.0, 3.0, -3.0];
        let layer = HostLayer::new(&w, &[0.5, -0.5], inputs, outputs);
        // Rows of 5 values, the layer's inputs at offset 2; outputs at offset 16 of 40.
        let x = [9.0, 9.0, 1.0, 1.0, 1.0, 9.0, 9.0, -1.0, 0.0, 0.0];
        let s = Strides {
            x_stride: 5,
            x_off: 2,
            y_stride: 40,
            y_off: 16,
        };
        let mut y = vec![7.0; 80];
        affine(Arch::new(), &layer, &x, &mut y, s, 2, true);
        assert_eq!(&y[16..18], &[6.5, 0.0]);
        assert_eq!(&y[56..58], &[0.0, 0.5]);
        assert_eq!(y[15], 7.0, "values before the offset are untouched");
        assert_eq!(y[55], 7.0);
    }
}
