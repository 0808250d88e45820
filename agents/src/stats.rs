//! Grasp statistics of section III-B: PPG (eq. 2), AGP (eq. 4), their per-spread averages, and
//! SRG (eq. 5) per end-grasp type.
//!
//! A PPG and an SRG are both outcome distributions over the object count held after the lift, so
//! both are [`GraspOutcome`]s (`probs` = PPG / SRG, `mean` = AGP).

pub use mogt_envs::grasp::GraspOutcome;

/// Histogram of counts (index = objects held) over `counts`, padded to at least `min_len` bins.
#[must_use]
pub fn outcome(counts: impl IntoIterator<Item = u32>, min_len: usize) -> GraspOutcome {
    let mut hist = vec![0u32; min_len];
    for c in counts {
        let c = c as usize;
        if c >= hist.len() {
            hist.resize(c + 1, 0);
        }
        hist[c] += 1;
    }
    GraspOutcome::from_counts(hist)
}

/// `P(i objects)` of an outcome (0 beyond its histogram).
#[must_use]
pub fn prob(o: &GraspOutcome, i: usize) -> f64 {
    o.probs.get(i).copied().unwrap_or(0.0)
}

/// PPG (eq. 2) of every pre-grasp: `pairs` are `(pre-grasp id, count held)` per trial; the result
/// has `n_pregrasps` entries with a common histogram length (the largest count + 1).
#[must_use]
pub fn ppg_by_pregrasp(pairs: &[(u32, u32)], n_pregrasps: usize) -> Vec<GraspOutcome> {
    let max = pairs.iter().map(|p| p.1 as usize).max().unwrap_or(0);
    let mut hist = vec![vec![0u32; max + 1]; n_pregrasps];
    for &(id, c) in pairs {
        if let Some(h) = hist.get_mut(id as usize) {
            h[c as usize] += 1;
        }
    }
    hist.into_iter().map(GraspOutcome::from_counts).collect()
}

/// AGP (eq. 4): `sum_i i * p_i`.
#[must_use]
pub fn agp(o: &GraspOutcome) -> f64 {
    o.probs.iter().enumerate().map(|(i, p)| i as f64 * p).sum()
}

/// Per-group mean of `value(outcome)` over the pre-grasps with at least one trial; `group[j]` is
/// pre-grasp `j`'s group (e.g. its spread index). Groups without data get `NaN`.
#[must_use]
pub fn group_means(
    ppg: &[GraspOutcome],
    group: &[usize],
    n_groups: usize,
    value: impl Fn(&GraspOutcome) -> f64,
) -> Vec<f64> {
    let mut sum = vec![0.0; n_groups];
    let mut n = vec![0usize; n_groups];
    for (o, &g) in ppg.iter().zip(group) {
        if o.trials > 0 && g < n_groups {
            sum[g] += value(o);
            n[g] += 1;
        }
    }
    sum.iter()
        .zip(&n)
        .map(|(s, &k)| if k == 0 { f64::NAN } else { s / k as f64 })
        .collect()
}

/// SRG (eq. 5) per end-grasp type: `labels[t]` is trial `t`'s cluster, `counts[t]` its count.
#[must_use]
pub fn srg(labels: &[usize], counts: &[u32], n_types: usize) -> Vec<GraspOutcome> {
    let max = counts.iter().copied().max().unwrap_or(0) as usize;
    let mut hist = vec![vec![0u32; max + 1]; n_types];
    for (&l, &c) in labels.iter().zip(counts) {
        if let Some(h) = hist.get_mut(l) {
            h[c as usize] += 1;
        }
    }
    hist.into_iter().map(GraspOutcome::from_counts).collect()
}

/// Index of the largest finite value (first on ties); `None` if there is none.
#[must_use]
pub fn argmax(v: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &x) in v.iter().enumerate() {
        if x.is_finite() && best.is_none_or(|b| x > v[b]) {
            best = Some(i);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ppg_and_agp_match_hand_computation() {
        // Pre-grasp 0: counts 0, 2, 2, 3 -> P = [.25, 0, .5, .25], AGP = 1.75.
        let pairs = [(0, 0), (0, 2), (0, 2), (0, 3), (1, 1)];
        let ppg = ppg_by_pregrasp(&pairs, 3);
        assert_eq!(ppg[0].probs, vec![0.25, 0.0, 0.5, 0.25]);
        assert!((agp(&ppg[0]) - 1.75).abs() < 1e-12);
        assert!((ppg[0].mean - 1.75).abs() < 1e-12);
        assert_eq!(ppg[1].trials, 1);
        assert_eq!(ppg[2].trials, 0);
        assert_eq!(prob(&ppg[1], 1), 1.0);
        assert_eq!(prob(&ppg[1], 9), 0.0);
    }

    #[test]
    fn group_means_skip_empty_pregrasps() {
        let pairs = [(0, 2), (1, 0), (2, 4)];
        let ppg = ppg_by_pregrasp(&pairs, 4);
        let m = group_means(&ppg, &[0, 0, 1, 1], 3, agp);
        assert_eq!(m[0], 1.0);
        assert_eq!(m[1], 4.0);
        assert!(m[2].is_nan());
        assert_eq!(argmax(&m), Some(1));
    }

    #[test]
    fn srg_per_cluster() {
        let s = srg(&[0, 1, 1, 0], &[1, 3, 3, 0], 2);
        assert_eq!(s[0].probs, vec![0.5, 0.5, 0.0, 0.0]);
        assert_eq!(s[1].probs[3], 1.0);
    }

    #[test]
    fn outcome_pads_and_grows() {
        let o = outcome([0, 5], 3);
        assert_eq!(o.counts, vec![1, 0, 0, 0, 0, 1]);
        assert!((o.mean - 2.5).abs() < 1e-12);
        assert_eq!(argmax(&[f64::NAN, 1.0, 1.0]), Some(1));
    }
}
