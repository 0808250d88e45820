//! The split by trial: every row of a trial lands in the same split (rows of one trial are
//! strongly correlated, so a split by row would leak the test set into training).

use rand::SeedableRng as _;
use rand::seq::SliceRandom as _;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// A dataset split.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum Split {
    /// Training rows.
    Train = 0,
    /// Validation rows (early stopping, thresholds).
    Val = 1,
    /// Held-out test rows (the reported metrics).
    Test = 2,
}

impl Split {
    /// All three, in code order.
    pub const ALL: [Self; 3] = [Self::Train, Self::Val, Self::Test];

    /// The name used in manifests.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Train => "train",
            Self::Val => "val",
            Self::Test => "test",
        }
    }
}

/// The split of each of `trials` trials: a seeded shuffle, then the first `fractions[0]` of
/// them train, the next `fractions[1]` validation, the rest test. With at least 3 trials and
/// non-zero fractions every split gets at least one trial.
#[must_use]
pub fn split_trials(trials: usize, fractions: [f64; 3], seed: u64) -> Vec<Split> {
    let mut order: Vec<usize> = (0..trials).collect();
    order.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(seed));
    let n = trials as f64;
    let mut n_val = (fractions[1] * n).round() as usize;
    let mut n_test = (fractions[2] * n).round() as usize;
    if trials >= 3 {
        n_val = n_val.max(usize::from(fractions[1] > 0.0));
        n_test = n_test.max(usize::from(fractions[2] > 0.0));
    }
    let n_train = trials.saturating_sub(n_val + n_test);
    let mut out = vec![Split::Train; trials];
    for (rank, &t) in order.iter().enumerate() {
        out[t] = if rank < n_train {
            Split::Train
        } else if rank < n_train + n_val {
            Split::Val
        } else {
            Split::Test
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_seed_and_coverage() {
        let s = split_trials(100, [0.7, 0.15, 0.15], 3);
        let count = |k: Split| s.iter().filter(|&&x| x == k).count();
        assert_eq!(
            (count(Split::Train), count(Split::Val), count(Split::Test)),
            (70, 15, 15)
        );
        assert_eq!(s, split_trials(100, [0.7, 0.15, 0.15], 3));
        assert_ne!(s, split_trials(100, [0.7, 0.15, 0.15], 4));
        let small = split_trials(3, [0.8, 0.1, 0.1], 0);
        for k in Split::ALL {
            assert!(small.contains(&k), "{k:?} missing in {small:?}");
        }
    }
}
