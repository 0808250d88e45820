//! The progress bar of estimator training (`mogt train`, the reproduce stages): the epochs of
//! the five models, which train in parallel, and the latest validation loss of each running one.

use indicatif::ProgressBar;
use mogt_envs::grasp::estimator::{EstimatorModel, NUM_ESTIMATORS};
use mogt_estimators::train::{Curve, TrainProgress};

/// A [`TrainProgress`] on an indicatif bar of `5 x epochs` (a model stopped early counts whole).
pub struct ModelsBar {
    bar: ProgressBar,
    epochs: u64,
    done: [u64; NUM_ESTIMATORS],
    running: [Option<Option<f64>>; NUM_ESTIMATORS],
}

impl ModelsBar {
    /// Drives `bar` for a training of at most `epochs` epochs per model.
    #[must_use]
    pub fn new(bar: ProgressBar, epochs: u64) -> Self {
        bar.set_length(epochs * NUM_ESTIMATORS as u64);
        Self {
            bar,
            epochs,
            done: [0; NUM_ESTIMATORS],
            running: [None; NUM_ESTIMATORS],
        }
    }

    fn refresh(&self) {
        self.bar.set_position(self.done.iter().sum());
        let mut msg = String::new();
        for m in EstimatorModel::ALL {
            if let Some(loss) = self.running[m.column()] {
                msg.push_str(m.name());
                if let Some(l) = loss {
                    msg.push_str(&format!(" {l:.4}"));
                }
                msg.push_str("  ");
            }
        }
        self.bar.set_message(msg);
    }
}

impl TrainProgress for ModelsBar {
    fn model(&mut self, model: EstimatorModel, resumed: bool) {
        if !resumed {
            self.running[model.column()] = Some(None);
        }
        self.refresh();
    }
    fn epoch(&mut self, model: EstimatorModel, epoch: usize, curve: &Curve) {
        self.done[model.column()] = epoch as u64 + 1;
        self.running[model.column()] = Some(curve.val_loss.last().copied());
        self.refresh();
    }
    fn done(&mut self, model: EstimatorModel) {
        self.done[model.column()] = self.epochs;
        self.running[model.column()] = None;
        self.refresh();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_epochs_of_all_models_and_lists_the_running_ones() {
        let mut b = ModelsBar::new(ProgressBar::hidden(), 4);
        assert_eq!(b.bar.length(), Some(20));
        b.model(EstimatorModel::Two, false);
        b.model(EstimatorModel::NonZero, true);
        b.done(EstimatorModel::NonZero);
        let curve = Curve {
            train_loss: vec![0.5],
            val_loss: vec![0.25],
        };
        b.epoch(EstimatorModel::Two, 0, &curve);
        assert_eq!(b.bar.position(), 4 + 1);
        assert_eq!(b.bar.message().trim(), "two 0.2500");
        b.done(EstimatorModel::Two);
        assert_eq!(b.bar.position(), 8);
        assert_eq!(b.bar.message(), "");
    }
}
