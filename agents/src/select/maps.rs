//! What the selection draws and exports: AGP maps per spread and the MDP model of the selected
//! grasp types.

use super::*;

/// AGP over (F1=F2, F3) for one spread: `values[i][j]` for `f12_deg[i]`, `f3_deg[j]` (NaN where
/// a pre-grasp has no trials).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgpMap {
    /// The spread, degrees.
    pub spread_deg: f64,
    /// F1=F2 angles (rows), degrees.
    pub f12_deg: Vec<f64>,
    /// F3 angles (columns), degrees.
    pub f3_deg: Vec<f64>,
    /// AGP per cell.
    pub values: Vec<Vec<f64>>,
}

/// The AGP heat map of every spread.
///
/// # Errors
/// A malformed grid.
pub fn agp_maps(data: &SweepData) -> Result<Vec<AgpMap>> {
    let g = data.set.grid();
    let f12 = g.f12.values("grid.f12")?;
    let f3 = g.f3.values("grid.f3")?;
    let pairs: Vec<(u32, u32)> = data
        .records
        .iter()
        .map(|r| (r.pregrasp_id, r.held))
        .collect();
    let ppg = ppg_by_pregrasp(&pairs, data.set.len());
    let per_spread = f12.len() * f3.len();
    Ok(data
        .set
        .spreads_deg()
        .iter()
        .enumerate()
        .map(|(s, &sd)| {
            let values = (0..f12.len())
                .map(|i| {
                    (0..f3.len())
                        .map(|j| {
                            let o = &ppg[s * per_spread + i * f3.len() + j];
                            if o.trials == 0 { f64::NAN } else { agp(o) }
                        })
                        .collect()
                })
                .collect();
            AgpMap {
                spread_deg: sd,
                f12_deg: f12.clone(),
                f3_deg: f3.clone(),
                values,
            }
        })
        .collect())
}

/// The MDP model (`mogt solve`'s MODEL.json form) of the measured grasp types: `n` and one
/// action per BEPG and CPPG with its evaluation outcome distribution.
#[must_use]
pub fn model_json(types: &GraspTypes, n: u32) -> serde_json::Value {
    let actions: Vec<serde_json::Value> = types
        .grasps
        .iter()
        .filter(|g| !matches!(g.role, GraspRole::Mcpg))
        .map(|g| serde_json::json!({"name": g.name.to_uppercase(), "probs": g.sfr_outcome.probs}))
        .collect();
    serde_json::json!({"n": n, "actions": actions})
}
