//! The paper's Fig. 3 classifier: hand configuration (14) and strain (3) through dense layers,
//! the palm taxels as a 4 x 7 grid and each finger's as a 3 x 8 grid through small convolution
//! branches, concatenated, dense, one logit (the sigmoid is applied outside, so training can use
//! the numerically stable BCE with logits).
//!
//! The model reads rows already laid out by [`crate::normalise::Normaliser::write_model_row`]:
//! `[dense 17 | palm grid 28 | finger grids 3 x 24]` = [`MODEL_INPUT`] values. The three
//! fingers share one convolution branch (the same sensor pads); each finger's feature map keeps
//! its own place in the concatenation, so the dense head still knows which finger saw what.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Linear, LinearConfig, PaddingConfig2d};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};
use mogt_envs::world::{FINGER_GRID, PALM_GRID};
use serde::{Deserialize, Serialize};

/// Dense inputs: pre-grasp 7, joints 7, strain 3.
pub const DENSE_IN: usize = 17;
/// Palm grid cells (4 x 7, corners zero).
pub const PALM_CELLS: usize = PALM_GRID.0 * PALM_GRID.1;
/// Cells of one finger grid (3 x 8).
pub const FINGER_CELLS: usize = FINGER_GRID.0 * FINGER_GRID.1;
/// Length of one model input row.
pub const MODEL_INPUT: usize = DENSE_IN + PALM_CELLS + 3 * FINGER_CELLS;

/// Layer sizes of the classifier (stored in `models.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClassifierConfig {
    /// Width of the two dense layers of the hand-configuration + strain branch. Default 32.
    pub dense: usize,
    /// Convolution channels of the palm and finger branches (3 x 3 kernels, same padding).
    /// Default 6.
    pub channels: usize,
    /// Width of the dense layer after the concatenation. Default 64.
    pub head: usize,
}

impl Default for ClassifierConfig {
    fn default() -> Self {
        Self {
            dense: 32,
            channels: 6,
            head: 64,
        }
    }
}

/// The classifier (one logit per row).
#[derive(Module, Debug)]
pub struct Classifier {
    dense1: Linear,
    dense2: Linear,
    palm: Conv2d,
    finger: Conv2d,
    head: Linear,
    out: Linear,
}

impl ClassifierConfig {
    /// A freshly initialised classifier on `device` (seed the device first for reproducible
    /// weights).
    #[must_use]
    pub fn init(&self, device: &Device) -> Classifier {
        let conv = || {
            Conv2dConfig::new([1, self.channels], [3, 3])
                .with_padding(PaddingConfig2d::Same)
                .init(device)
        };
        let concat = self.dense + self.channels * (PALM_CELLS + 3 * FINGER_CELLS);
        Classifier {
            dense1: LinearConfig::new(DENSE_IN, self.dense).init(device),
            dense2: LinearConfig::new(self.dense, self.dense).init(device),
            palm: conv(),
            finger: conv(),
            head: LinearConfig::new(concat, self.head).init(device),
            out: LinearConfig::new(self.head, 1).init(device),
        }
    }
}

impl Classifier {
    /// The layers in forward order: dense1, dense2, palm, finger, head, out (for the
    /// inference form, [`crate::dense::DenseClassifier`]).
    pub(crate) fn layers(&self) -> (&Linear, &Linear, &Conv2d, &Conv2d, &Linear, &Linear) {
        (
            &self.dense1,
            &self.dense2,
            &self.palm,
            &self.finger,
            &self.head,
            &self.out,
        )
    }

    /// Logits `[batch, 1]` of model rows `[batch, MODEL_INPUT]`.
    #[must_use]
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let [b, _] = x.dims();
        let dense = x.clone().narrow(1, 0, DENSE_IN);
        let dense = relu(self.dense2.forward(relu(self.dense1.forward(dense))));
        let palm =
            x.clone()
                .narrow(1, DENSE_IN, PALM_CELLS)
                .reshape([b, 1, PALM_GRID.0, PALM_GRID.1]);
        let palm = relu(self.palm.forward(palm)).reshape([b as i32, -1]);
        let fingers = x
            .narrow(1, DENSE_IN + PALM_CELLS, 3 * FINGER_CELLS)
            .reshape([b * 3, 1, FINGER_GRID.0, FINGER_GRID.1]);
        let fingers = relu(self.finger.forward(fingers)).reshape([b as i32, -1]);
        let h = relu(
            self.head
                .forward(Tensor::cat(vec![dense, palm, fingers], 1)),
        );
        self.out.forward(h)
    }
}
