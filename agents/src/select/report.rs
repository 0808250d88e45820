//! What `mogt select` decided and the numbers behind it (`selection.json`): the candidates of
//! each pre-grasp selection, the end-grasp clusters, the MCPG search and the CPPG cross-check.

use serde::{Deserialize, Serialize};

use super::SelectConfig;
use crate::kmeans::ElbowCurves;
use crate::stats::prob;
use mogt_envs::grasp::GraspOutcome;
use mogt_envs::grasp::grasp_types::PreGraspDeg;

/// One re-evaluated candidate pre-grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The pre-grasp.
    pub pre_grasp: PreGraspDeg,
    /// Size of its k-means cluster.
    pub cluster_size: usize,
    /// Outcome of its `eval_trials` SFR trials.
    pub outcome: GraspOutcome,
    /// The criterion value (P(k) or AGP) of that outcome.
    pub score: f64,
    /// Only for candidates tied for the best score: the outcome of their first `eval_trials`
    /// plus the extra tie-break rounds (same trial stream, continued), which decide the choice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tie_break: Option<GraspOutcome>,
    /// With `bepg_by: synergy`: the outcome of the synergy this centroid would get, on the
    /// same evaluation piles; its criterion value decides the choice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub synergy: Option<GraspOutcome>,
    /// For a candidate pooled from another selection (BEPG under `bepg_by: synergy`): where
    /// it was evaluated, `<selection>:<candidate index>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<String>,
}

/// How one pre-grasp was selected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreGraspChoice {
    /// Grasp type name (`cppg1`, `bepg`, ...).
    pub name: String,
    /// Criterion: `p(k)` or `agp`.
    pub criterion: String,
    /// Mean criterion per spread of the grid.
    pub spread_means: Vec<f64>,
    /// The chosen spread, degrees.
    pub spread_deg: f64,
    /// Pre-grasps kept by the filter.
    pub filtered: usize,
    /// Inertia and distortion curves of the k-means over them.
    pub curves: ElbowCurves,
    /// The re-evaluated centroids.
    pub candidates: Vec<Candidate>,
    /// Index of the winner in `candidates`.
    pub chosen: usize,
}

/// One end-grasp cluster.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EndGraspCluster {
    /// Centroid, degrees (7 joints).
    pub centroid_deg: [f64; 7],
    /// Trials in the cluster.
    pub size: usize,
    /// SRG (eq. 5) of the cluster.
    pub srg: GraspOutcome,
}

/// How one end-grasp was selected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EndGraspChoice {
    /// Grasp type name.
    pub name: String,
    /// Inertia and distortion curves.
    pub curves: ElbowCurves,
    /// The clusters.
    pub clusters: Vec<EndGraspCluster>,
    /// Index of the chosen cluster.
    pub chosen: usize,
}

/// The MCPG search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McpgChoice {
    /// The pre-grasp with the largest in-grasp volume.
    pub pre_grasp: PreGraspDeg,
    /// Its volume, m^3.
    pub volume_m3: f64,
    /// Smallest and median volume over the grid, m^3 (for context).
    pub volume_min_median_m3: [f64; 2],
    /// Outcome of its evaluation trials.
    pub outcome: GraspOutcome,
}

/// Everything `mogt select` decided, with the numbers behind it (written as `selection.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionReport {
    /// The selection config.
    pub config: SelectConfig,
    /// Spread values of the grid, degrees.
    pub spreads_deg: Vec<f64>,
    /// Mean AGP per spread.
    pub spread_mean_agp: Vec<f64>,
    /// CPPG selections, one per target.
    pub cppg: Vec<PreGraspChoice>,
    /// The BEPG selection.
    pub bepg: PreGraspChoice,
    /// The MCPG search.
    pub mcpg: McpgChoice,
    /// End-grasp selections, one per grasp type.
    pub end_grasps: Vec<EndGraspChoice>,
    /// Each CPPG(k) against every pre-grasp evaluated anywhere in the selection (all targets'
    /// centroids, BEPG's, MCPG): its P(k) and the best P(k) seen.
    pub cppg_cross_check: Vec<CrossCheck>,
}

/// A CPPG's P(k) next to the best P(k) of every evaluated pre-grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrossCheck {
    /// The target k.
    pub target: u32,
    /// The CPPG's P(k).
    pub cppg_p: f64,
    /// The best P(k) over all evaluated pre-grasps.
    pub best_p: f64,
    /// Where the best was measured (`<selection>:<candidate index>` or `mcpg`).
    pub best_at: String,
}

/// Each CPPG(k)'s P(k) against the best P(k) of every candidate any selection evaluated.
pub(super) fn cross_check(
    cppg: &[PreGraspChoice],
    bepg: &PreGraspChoice,
    mcpg: &McpgChoice,
    targets: &[u32],
) -> Vec<CrossCheck> {
    targets
        .iter()
        .zip(cppg)
        .map(|(&k, c)| {
            let mut best = (prob(&mcpg.outcome, k as usize), "mcpg".to_string());
            for sel in cppg.iter().chain(std::iter::once(bepg)) {
                for (i, cand) in sel.candidates.iter().enumerate() {
                    let p = prob(&cand.outcome, k as usize);
                    if p > best.0 {
                        best = (p, format!("{}:{i}", sel.name));
                    }
                }
            }
            let cppg_p = prob(&c.candidates[c.chosen].outcome, k as usize);
            CrossCheck {
                target: k,
                cppg_p,
                best_p: best.0,
                best_at: best.1,
            }
        })
        .collect()
}
