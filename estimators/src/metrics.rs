//! Binary-classifier metrics on a split (precision, recall, accuracy, F1, the paper's RMSE),
//! threshold choice on validation, 95 % confidence intervals and precision-recall curves.

use serde::{Deserialize, Serialize};

/// z for a two-sided 95 % interval.
const Z95: f64 = 1.959_963_984_540_054;

/// Metrics of one model on one split at one threshold (fractions in [0, 1]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metrics {
    /// TP / (TP + FP); 0 when nothing is called positive.
    pub precision: f64,
    /// TP / (TP + FN); 0 when there are no positives.
    pub recall: f64,
    /// (TP + TN) / samples.
    pub accuracy: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
    /// Root mean square of (true count - k) over the rows called positive (1/2/3 models only).
    pub rmse: Option<f64>,
    /// Rows evaluated.
    pub samples: usize,
    /// Rows called positive (TP + FP).
    pub predicted_positive: usize,
    /// Rows whose label is positive (TP + FN).
    pub positives: usize,
    /// 95 % Wilson interval of the precision.
    pub precision_ci95: [f64; 2],
    /// 95 % interval of the RMSE (normal interval of the mean square, square-rooted).
    pub rmse_ci95: Option<[f64; 2]>,
}

/// Wilson score interval of `k` successes in `n` trials at 95 %.
#[must_use]
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / (1.0 + z2 / n);
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// Metrics of probabilities `p` against labels `y` at `threshold` (positive: `p >= threshold`);
/// `counts` are the true object counts and `k` the model's exact count, for the RMSE.
#[must_use]
pub fn evaluate(p: &[f32], y: &[bool], counts: &[u8], k: Option<u32>, threshold: f32) -> Metrics {
    let (mut tp, mut fp, mut tn, mut fnn) = (0usize, 0usize, 0usize, 0usize);
    let (mut sq, mut sq2) = (0.0f64, 0.0f64);
    for i in 0..p.len() {
        let called = p[i] >= threshold;
        match (called, y[i]) {
            (true, true) => tp += 1,
            (true, false) => fp += 1,
            (false, false) => tn += 1,
            (false, true) => fnn += 1,
        }
        if called && let Some(k) = k {
            let e = f64::from(counts[i]) - f64::from(k);
            sq += e * e;
            sq2 += e * e * e * e;
        }
    }
    let div = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let precision = div(tp, tp + fp);
    let recall = div(tp, tp + fnn);
    let called = tp + fp;
    let (rmse, rmse_ci95) = match k {
        Some(_) if called > 0 => {
            let n = called as f64;
            let ms = sq / n;
            let var = (sq2 / n - ms * ms).max(0.0);
            let half = Z95 * (var / n).sqrt();
            (
                Some(ms.sqrt()),
                Some([(ms - half).max(0.0).sqrt(), (ms + half).sqrt()]),
            )
        }
        _ => (None, None),
    };
    Metrics {
        precision,
        recall,
        accuracy: div(tp + tn, p.len()),
        f1: if precision + recall > 0.0 {
            2.0 * precision * recall / (precision + recall)
        } else {
            0.0
        },
        rmse,
        samples: p.len(),
        predicted_positive: called,
        positives: tp + fnn,
        precision_ci95: wilson(tp, called),
        rmse_ci95,
    }
}

/// The threshold of highest precision whose recall is at least `min_recall` (ties: the higher
/// recall), over every distinct probability of `p`. 0.5 when no threshold reaches the recall
/// (e.g. no positives).
#[must_use]
pub fn choose_threshold(p: &[f32], y: &[bool], min_recall: f64) -> f32 {
    let positives = y.iter().filter(|&&l| l).count();
    if positives == 0 {
        return 0.5;
    }
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| p[b].total_cmp(&p[a]));
    let (mut tp, mut fp) = (0usize, 0usize);
    let mut best: Option<(f64, f64, f32)> = None;
    for (rank, &i) in order.iter().enumerate() {
        if y[i] {
            tp += 1;
        } else {
            fp += 1;
        }
        // Only at the end of a run of equal probabilities is "p >= this" a real threshold.
        if order.get(rank + 1).is_some_and(|&j| p[j] == p[i]) {
            continue;
        }
        let recall = tp as f64 / positives as f64;
        let precision = tp as f64 / (tp + fp) as f64;
        if recall >= min_recall
            && best.is_none_or(|(bp, br, _)| precision > bp || (precision == bp && recall > br))
        {
            best = Some((precision, recall, p[i]));
        }
    }
    best.map_or(0.5, |b| b.2)
}

/// Precision-recall points at `steps + 1` thresholds evenly spaced over [0, 1]:
/// `(threshold, precision, recall)`.
#[must_use]
pub fn pr_curve(p: &[f32], y: &[bool], steps: usize) -> Vec<(f32, f64, f64)> {
    (0..=steps)
        .map(|s| {
            let t = s as f32 / steps as f32;
            let m = evaluate(p, y, &[], None, t);
            (t, m.precision, m.recall)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_metrics() {
        let p = [0.9, 0.8, 0.7, 0.2, 0.6, 0.1];
        let y = [true, true, false, true, false, false];
        let counts = [1, 1, 3, 1, 0, 0];
        let m = evaluate(&p, &y, &counts, Some(1), 0.5);
        // Called: rows 0, 1, 2, 4 -> TP 2, FP 2; FN 1 (row 3); TN 1 (row 5).
        assert_eq!((m.predicted_positive, m.positives, m.samples), (4, 3, 6));
        assert_eq!(m.precision, 0.5);
        assert!((m.recall - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(m.accuracy, 0.5);
        assert!((m.f1 - 4.0 / 7.0).abs() < 1e-12);
        // Errors of the called rows: 0, 0, 2, -1 -> mean square 5 / 4.
        assert!((m.rmse.unwrap() - (1.25f64).sqrt()).abs() < 1e-12);
        assert!(evaluate(&p, &y, &counts, None, 0.5).rmse.is_none());
        let ci = m.precision_ci95;
        assert!(ci[0] < 0.5 && ci[1] > 0.5 && ci[0] > 0.0);
    }

    #[test]
    fn threshold_maximises_precision_at_the_recall_floor() {
        let p = [0.9, 0.8, 0.7, 0.6, 0.5, 0.4];
        let y = [true, false, true, true, false, true];
        // recall >= 0.5 needs the top 3 (2 of 4) at precision 2/3, or top 4 at 3/4: 0.6 wins.
        assert_eq!(choose_threshold(&p, &y, 0.5), 0.6);
        assert_eq!(choose_threshold(&p, &y, 0.25), 0.9);
        assert_eq!(choose_threshold(&p, &[false; 6], 0.5), 0.5);
        // Tied probabilities are one threshold.
        assert_eq!(
            choose_threshold(&[0.5, 0.5, 0.1], &[true, false, false], 0.5),
            0.5
        );
        let c = pr_curve(&p, &y, 10);
        assert_eq!(c.len(), 11);
        assert_eq!(c[0], (0.0, 4.0 / 6.0, 1.0));
        assert_eq!(wilson(0, 0), [0.0, 1.0]);
    }
}
