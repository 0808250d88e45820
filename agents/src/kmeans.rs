//! k-means over hand configurations (linfa-clustering's k-means++ with a seeded generator),
//! the inertia and distortion curves, and the rule that picks the cluster count from them.
//!
//! Definitions (paper IV-B-1): inertia = sum over samples of the squared distance to the closest
//! centroid; distortion = mean over samples of the (unsquared) distance to the closest centroid.
//! The paper words distortion as the mean *squared* distance, which is inertia / n and so has
//! exactly inertia's shape; the unsquared mean (the usual elbow-plot definition) adds information.
//!
//! Cluster-count rule ("where the inertia and distortion are decreasing linearly"): for each
//! curve over k = 1..=k_max, normalise k and the value to [0, 1] and take the elbow, the k whose
//! point lies farthest below the chord from the first to the last point (the "kneedle" rule);
//! past the elbow the curve is close to its chord, i.e. decreases about linearly. The chosen k is
//! the larger of the two elbows (so both curves are past their bend), at least 1.

use linfa::DatasetBase;
use linfa::prelude::{Fit, Predict};
use linfa_clustering::KMeans;
use ndarray16::Array2;
use rand_xoshiro06::Xoshiro256Plus;
use rand_xoshiro06::rand_core::SeedableRng;

use crate::error::{Error, Result, invalid};

/// A fitted clustering.
#[derive(Debug, Clone, PartialEq)]
pub struct Clustering {
    /// Centroids, one row per cluster.
    pub centroids: Vec<Vec<f64>>,
    /// Cluster of each sample.
    pub labels: Vec<usize>,
    /// Sum of squared distances to the closest centroid.
    pub inertia: f64,
    /// Mean distance to the closest centroid.
    pub distortion: f64,
}

impl Clustering {
    /// Number of samples in each cluster.
    #[must_use]
    pub fn sizes(&self) -> Vec<usize> {
        let mut n = vec![0; self.centroids.len()];
        for &l in &self.labels {
            n[l] += 1;
        }
        n
    }
}

fn to_array(points: &[Vec<f64>]) -> Result<Array2<f64>> {
    let dim = points.first().map_or(0, Vec::len);
    if points.is_empty() || dim == 0 {
        return Err(invalid(
            "kmeans.points",
            "need at least one point of dimension >= 1",
        ));
    }
    if points
        .iter()
        .any(|p| p.len() != dim || p.iter().any(|v| !v.is_finite()))
    {
        return Err(invalid(
            "kmeans.points",
            "points must share one dimension and be finite",
        ));
    }
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    Array2::from_shape_vec((points.len(), dim), flat).map_err(|e| Error::KMeans(e.to_string()))
}

/// k-means with `k` clusters (k-means++ init, best of 10 runs, seeded); `k` is capped at the
/// number of distinct points.
///
/// # Errors
/// Empty or ragged input, `k == 0`, or a linfa failure.
pub fn kmeans(points: &[Vec<f64>], k: usize, seed: u64) -> Result<Clustering> {
    if k == 0 {
        return Err(invalid("kmeans.k", "must be >= 1"));
    }
    let data = to_array(points)?;
    let k = k.min(distinct(points));
    let ds = DatasetBase::from(data.clone());
    let model = KMeans::params_with_rng(k, Xoshiro256Plus::seed_from_u64(seed))
        .n_runs(10)
        .max_n_iterations(300)
        .tolerance(1e-9)
        .fit(&ds)
        .map_err(|e| Error::KMeans(e.to_string()))?;
    let labels: Vec<usize> = model.predict(&data).to_vec();
    let centroids: Vec<Vec<f64>> = model
        .centroids()
        .rows()
        .into_iter()
        .map(|r| r.to_vec())
        .collect();
    let (mut inertia, mut dist) = (0.0, 0.0);
    for (p, &l) in points.iter().zip(&labels) {
        let d2: f64 = p
            .iter()
            .zip(&centroids[l])
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        inertia += d2;
        dist += d2.sqrt();
    }
    Ok(Clustering {
        centroids,
        labels,
        inertia,
        distortion: dist / points.len() as f64,
    })
}

fn distinct(points: &[Vec<f64>]) -> usize {
    let mut keys: Vec<Vec<u64>> = points
        .iter()
        .map(|p| p.iter().map(|v| v.to_bits()).collect())
        .collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}

/// The inertia and distortion curves for k = 1..=k_max and the cluster count the rule picks.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ElbowCurves {
    /// The k values (1..=k_max, capped at the distinct points).
    pub ks: Vec<usize>,
    /// Inertia per k.
    pub inertia: Vec<f64>,
    /// Distortion per k.
    pub distortion: Vec<f64>,
    /// The cluster count chosen by the rule in the module docs.
    pub chosen_k: usize,
}

/// Fits k = 1..=k_max and applies the cluster-count rule; returns the curves and the clustering
/// at the chosen k.
///
/// # Errors
/// As [`kmeans`].
pub fn choose_k(points: &[Vec<f64>], k_max: usize, seed: u64) -> Result<(ElbowCurves, Clustering)> {
    let k_max = k_max.max(1).min(distinct(&{
        if points.is_empty() {
            return Err(invalid("kmeans.points", "need at least one point"));
        }
        points.to_vec()
    }));
    let mut fits = Vec::with_capacity(k_max);
    for k in 1..=k_max {
        fits.push(kmeans(points, k, seed)?);
    }
    let ks: Vec<usize> = (1..=k_max).collect();
    let inertia: Vec<f64> = fits.iter().map(|c| c.inertia).collect();
    let distortion: Vec<f64> = fits.iter().map(|c| c.distortion).collect();
    let chosen_k = elbow(&inertia).max(elbow(&distortion));
    let best = fits.swap_remove(chosen_k - 1);
    Ok((
        ElbowCurves {
            ks,
            inertia,
            distortion,
            chosen_k,
        },
        best,
    ))
}

/// The elbow (1-based k) of a decreasing curve: the point farthest below the chord from the first
/// to the last point after normalising both axes to [0, 1]; 1 for curves of fewer than 3 points
/// or a flat curve.
#[must_use]
pub fn elbow(values: &[f64]) -> usize {
    let n = values.len();
    if n < 3 {
        return 1;
    }
    let (first, last) = (values[0], values[n - 1]);
    let span = first - last;
    if !(span.is_finite() && span > 0.0) {
        return 1;
    }
    let mut best = (0usize, 0.0f64);
    for (i, &v) in values.iter().enumerate() {
        let x = i as f64 / (n - 1) as f64;
        let y = (v - last) / span;
        // The chord runs from (0, 1) to (1, 0): y = 1 - x; distance below it is (1 - x) - y.
        let below = (1.0 - x) - y;
        if below > best.1 + 1e-12 {
            best = (i, below);
        }
    }
    best.0 + 1
}

/// Index of the point in `points` closest to `c` (first on ties).
#[must_use]
pub fn nearest(points: &[Vec<f64>], c: &[f64]) -> Option<usize> {
    points
        .iter()
        .map(|p| p.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum::<f64>())
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blobs(centres: &[(f64, f64)], per: usize) -> Vec<Vec<f64>> {
        let mut s: u64 = 99;
        let mut noise = || {
            s = mogt_mdp::seed::splitmix64(s);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        centres
            .iter()
            .flat_map(|&(x, y)| {
                (0..per)
                    .map(|_| vec![x + noise(), y + noise()])
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    #[test]
    fn finds_three_separated_blobs() {
        let pts = blobs(&[(0.0, 0.0), (20.0, 0.0), (0.0, 20.0)], 30);
        let (curves, c) = choose_k(&pts, 8, 1).unwrap();
        assert_eq!(curves.chosen_k, 3, "{curves:?}");
        assert_eq!(c.sizes(), vec![30, 30, 30]);
        for w in curves.inertia.windows(2) {
            assert!(w[1] <= w[0] + 1e-9);
        }
        // Hand check of the definitions on the fitted clustering.
        let d: f64 = pts
            .iter()
            .zip(&c.labels)
            .map(|(p, &l)| {
                p.iter()
                    .zip(&c.centroids[l])
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
            })
            .sum();
        assert!((d - c.inertia).abs() < 1e-9);
    }

    #[test]
    fn same_seed_same_result_on_any_pool_size() {
        let pts = blobs(&[(0.0, 0.0), (5.0, 1.0), (1.0, 6.0), (7.0, 7.0)], 40);
        let run =
            |t| mogt_envs::threads::with_threads(Some(t), || kmeans(&pts, 4, 7).unwrap()).unwrap();
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn elbow_rule() {
        assert_eq!(elbow(&[100.0, 20.0, 15.0, 10.0, 5.0]), 2);
        assert_eq!(elbow(&[10.0, 8.0, 6.0, 4.0]), 1);
        assert_eq!(elbow(&[5.0]), 1);
    }

    #[test]
    fn k_is_capped_and_bad_input_rejected() {
        let pts = vec![vec![1.0, 1.0], vec![1.0, 1.0], vec![2.0, 2.0]];
        assert_eq!(kmeans(&pts, 5, 0).unwrap().centroids.len(), 2);
        assert!(kmeans(&[], 2, 0).is_err());
        assert!(kmeans(&[vec![1.0], vec![1.0, 2.0]], 1, 0).is_err());
        assert!(kmeans(&pts, 0, 0).is_err());
        assert_eq!(nearest(&pts, &[1.9, 2.0]), Some(2));
    }
}
