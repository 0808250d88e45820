//! SMOTE (Chawla et al. 2002), the paper's class balancing: synthetic minority rows on the
//! segments between a minority row and one of its `k` nearest minority neighbours, until the
//! classes are balanced. Applied to the training split only, in normalised model-row space.
//!
//! For large minority classes the neighbours of a row are searched in a seeded random pool of
//! `pool` minority rows instead of all of them (exact SMOTE when the class is no larger than
//! the pool), which keeps the cost linear in the number of synthetic rows.

use rand::{Rng as _, SeedableRng as _};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// SMOTE settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SmoteConfig {
    /// Neighbours per row. Default 5 (the original paper's).
    pub k: usize,
    /// Candidate pool for the neighbour search. Default 512.
    pub pool: usize,
    /// Target minority / majority ratio after oversampling. Default 1.0 (balanced).
    pub ratio: f64,
}

impl Default for SmoteConfig {
    fn default() -> Self {
        Self {
            k: 5,
            pool: 512,
            ratio: 1.0,
        }
    }
}

fn dist2(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Indices (into `candidates`) of the `k` rows nearest to `base`, nearest first; ties broken by
/// the lower index. `rows` holds `dim`-wide rows.
#[must_use]
pub fn nearest(
    rows: &[f32],
    dim: usize,
    base: usize,
    candidates: &[usize],
    k: usize,
) -> Vec<usize> {
    let b = &rows[base * dim..(base + 1) * dim];
    let mut d: Vec<(f32, usize)> = candidates
        .iter()
        .enumerate()
        .filter(|&(_, &c)| c != base)
        .map(|(i, &c)| (dist2(b, &rows[c * dim..(c + 1) * dim]), i))
        .collect();
    d.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    d.into_iter().take(k).map(|(_, i)| i).collect()
}

/// Appends synthetic rows of the minority class of `labels` (true / false) to `rows` and
/// `labels`; returns how many. Nothing happens when either class is empty or has one row.
pub fn oversample(
    rows: &mut Vec<f32>,
    labels: &mut Vec<bool>,
    dim: usize,
    cfg: &SmoteConfig,
    seed: u64,
) -> usize {
    let pos = labels.iter().filter(|&&l| l).count();
    let neg = labels.len() - pos;
    let minority_label = pos < neg;
    let minority: Vec<usize> = (0..labels.len())
        .filter(|&i| labels[i] == minority_label)
        .collect();
    let m = minority.len();
    let target = ((pos.max(neg) as f64) * cfg.ratio).floor() as usize;
    if m < 2 || target <= m || cfg.k == 0 {
        return 0;
    }
    let need = target - m;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    rows.reserve(need * dim);
    let exact = m <= cfg.pool;
    let mut pool = if exact {
        minority.clone()
    } else {
        Vec::with_capacity(cfg.pool)
    };
    let mut synth = vec![0.0f32; dim];
    for j in 0..need {
        let base = minority[j % m];
        if !exact {
            pool.clear();
            pool.extend((0..cfg.pool).map(|_| minority[rng.random_range(0..m)]));
        }
        let nn = nearest(rows, dim, base, &pool, cfg.k);
        let Some(&pick) = nn.get(rng.random_range(0..nn.len().max(1))) else {
            continue;
        };
        let other = pool[pick];
        let gap: f32 = rng.random();
        for d in 0..dim {
            let a = rows[base * dim + d];
            synth[d] = a + gap * (rows[other * dim + d] - a);
        }
        rows.extend_from_slice(&synth);
        labels.push(minority_label);
    }
    labels.len() - pos - neg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_neighbours_and_segments() {
        // Minority (true): A = (0, 0), B = (1, 0), C = (5, 0); majority: five rows at (9, 9).
        // k = 1: A's neighbour is B, B's is A, C's is B. Balancing needs 5 - 3 = 2 rows, drawn
        // from A and then B (bases cycle in order): both on the segment from (0, 0) to (1, 0).
        let mut rows = vec![0.0, 0.0, 1.0, 0.0, 5.0, 0.0];
        let mut labels = vec![true, true, true];
        for _ in 0..5 {
            rows.extend_from_slice(&[9.0, 9.0]);
            labels.push(false);
        }
        let all: Vec<usize> = (0..3).collect();
        assert_eq!(nearest(&rows, 2, 0, &all, 1), vec![1]);
        assert_eq!(nearest(&rows, 2, 1, &all, 1), vec![0]);
        assert_eq!(nearest(&rows, 2, 2, &all, 1), vec![1]);
        assert_eq!(nearest(&rows, 2, 2, &all, 2), vec![1, 0]);
        let cfg = SmoteConfig {
            k: 1,
            ..SmoteConfig::default()
        };
        let added = oversample(&mut rows, &mut labels, 2, &cfg, 7);
        assert_eq!(added, 2);
        assert_eq!(labels.len(), 10);
        assert_eq!(labels.iter().filter(|&&l| l).count(), 5);
        for s in rows[16..].chunks(2) {
            assert!(
                (0.0..=1.0).contains(&s[0]) && s[1] == 0.0,
                "{s:?} off segment AB"
            );
        }
        // Seeded: the same seed gives the same rows, another seed other gaps.
        let again = {
            let (mut r, mut l) = (rows[..16].to_vec(), labels[..8].to_vec());
            oversample(&mut r, &mut l, 2, &cfg, 7);
            r
        };
        assert_eq!(again, rows);
    }

    #[test]
    fn majority_positive_and_degenerate_cases() {
        // Here false is the minority: two rows at 0 and 2 on a line; 4 positives.
        let mut rows = vec![0.0, 2.0, 7.0, 7.0, 7.0, 7.0];
        let mut labels = vec![false, false, true, true, true, true];
        assert_eq!(
            oversample(&mut rows, &mut labels, 1, &SmoteConfig::default(), 1),
            2
        );
        assert!(rows[6..].iter().all(|v| (0.0..=2.0).contains(v)));
        assert!(!labels[6] && !labels[7]);
        let mut one = vec![0.0, 1.0, 1.0];
        let mut l1 = vec![true, false, false];
        assert_eq!(
            oversample(&mut one, &mut l1, 1, &SmoteConfig::default(), 1),
            0
        );
    }
}
