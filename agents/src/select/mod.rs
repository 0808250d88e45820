//! Pre-grasp and end-grasp selection (paper section III-B): CPPG for target counts, BEPG, MCPG
//! and the end-grasp (synergy target) of each, from a sweep's records plus fresh SFR trials.
//!
//! - CPPG(k): the spread with the best mean P(k) over its pre-grasps; its pre-grasps with P(k) at
//!   or above the `filter_quantile` of that spread (and > 0); k-means on their (F1=F2, F3) angles
//!   with the cluster count from the inertia/distortion rule ([`crate::kmeans`]); every centroid
//!   re-evaluated with `eval_trials` SFR trials; the highest P(k) wins (a tie for it is broken
//!   by more trials of the tied candidates, [`TIE_BREAK_ROUNDS`] rounds at most).
//! - BEPG: the same with AGP (the expected count) in place of P(k).
//! - MCPG: the pre-grasp of the grid with the largest convex-hull volume of points on the palm
//!   and the inner faces of the proximal and distal links (`grasp_surface_points`), evaluated
//!   with `eval_trials` trials for Table I.
//! - End-grasp: k-means over the end-grasps of a selected pre-grasp's evaluation trials, SRG per
//!   cluster; for CPPG(k) the cluster with the most trials that held exactly k ("the most
//!   neighbours"), for BEPG and MCPG the one with the most objects held in total; its centroid
//!   is the end-grasp and the synergy is the joint path to it.
//! - `bepg_by: synergy` (what `mogt reproduce` uses): BEPG's own centroids and every CPPG
//!   candidate get a most-objects end-grasp and its synergy as above, run on the same
//!   evaluation piles, and the highest mean count under the synergy wins, so no selected type
//!   holds more on average than BEPG under the routine the robot executes.

use serde::{Deserialize, Serialize};

use crate::error::{Result, invalid};
use crate::evaluate::{evaluate, evaluate_from, evaluate_synergy};
use crate::hull::hull_volume;
use crate::kmeans::choose_k;
use crate::stats::{agp, group_means, outcome, ppg_by_pregrasp, prob};
use crate::sweep::{SweepData, TrialRunner};
use mogt_envs::grasp::grasp_types::{PreGraspDeg, SCHEMA_VERSION};
use mogt_envs::grasp::{
    GraspOutcome, GraspRole, GraspType, GraspTypes, PreGrasp, SfrTrial, SynergyConfig,
};
use mogt_envs::world::{HandConfig, HandSpec, grasp_surface_points};
use mogt_mdp::seed::substream;

/// Extra evaluation rounds that may break a tie for the best candidate (see `break_ties`).
pub const TIE_BREAK_ROUNDS: u32 = 3;

/// Selection parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SelectConfig {
    /// Target counts that get a CPPG. Default [1, 2, 3].
    pub targets: Vec<u32>,
    /// Quantile of the criterion within the best spread that a pre-grasp must reach to be
    /// clustered. Default 0.75 (the top quarter).
    pub filter_quantile: f64,
    /// Largest cluster count tried for pre-grasps. Default 8.
    pub k_max: usize,
    /// Largest cluster count tried for end-grasps. Default 6.
    pub end_k_max: usize,
    /// SFR trials per re-evaluated pre-grasp. Default 100.
    pub eval_trials: u32,
    /// Seed of k-means and of the evaluation trials (combined with the sweep's seed). Default 1.
    pub seed: u64,
    /// Surface sample points per edge of each palm / link face for the hull volume. Default 4.
    pub hull_points: usize,
    /// Target `n` written to the MDP model file. Default 10 (the paper's).
    pub model_n: u32,
    /// How BEPG is chosen. Default `sfr` (the paper's).
    pub bepg_by: BepgBy,
}

/// How the BEPG selection picks its winner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BepgBy {
    /// The highest AGP of its own centroids' SFR trials (paper section III-B), ties broken by
    /// more SFR trials.
    #[default]
    Sfr,
    /// The highest mean count under the synergy each candidate would get (a most-objects
    /// end-grasp from its own SFR trials, run on the same evaluation piles), over its own
    /// centroids and every CPPG candidate: the routine the robot executes, and no selected
    /// type out-holds BEPG under it. Ties go to the higher SFR AGP, then the first candidate.
    Synergy,
}

impl Default for SelectConfig {
    fn default() -> Self {
        Self {
            targets: vec![1, 2, 3],
            filter_quantile: 0.75,
            k_max: 8,
            end_k_max: 6,
            eval_trials: 100,
            seed: 1,
            hull_points: 4,
            model_n: 10,
            bepg_by: BepgBy::Sfr,
        }
    }
}

impl SelectConfig {
    /// Checks the fields.
    ///
    /// # Errors
    /// The first invalid field.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..1.0).contains(&self.filter_quantile) {
            return Err(invalid("select.filter_quantile", "must be in [0, 1)"));
        }
        if self.k_max == 0 || self.end_k_max == 0 {
            return Err(invalid("select.k_max", "k_max and end_k_max must be >= 1"));
        }
        if self.eval_trials == 0 {
            return Err(invalid("select.eval_trials", "must be >= 1"));
        }
        if self.targets.is_empty() || self.targets.contains(&0) {
            return Err(invalid(
                "select.targets",
                "need at least one target, each >= 1",
            ));
        }
        if self.hull_points < 2 {
            return Err(invalid("select.hull_points", "must be >= 2"));
        }
        Ok(())
    }

    /// [`Self::validate`], and every target at most the pile's `objects` (a larger one could
    /// never be lifted: its CPPG would be chosen on P = 0).
    ///
    /// # Errors
    /// The first invalid field.
    pub fn validate_for_pile(&self, objects: usize) -> Result<()> {
        self.validate()?;
        if let Some(t) = self.targets.iter().find(|&&t| t as usize > objects) {
            return Err(invalid(
                "select.targets",
                format!("target {t} is more than the {objects} objects in the pile"),
            ));
        }
        Ok(())
    }
}

/// A pre-grasp re-evaluated by some selection, with its SFR trials.
struct Evaluated {
    from: String,
    pre_grasp: PreGrasp,
    trials: Vec<SfrTrial>,
}

fn deg(p: &PreGrasp) -> PreGraspDeg {
    let (s, a, b) = p.degrees();
    let r = |x: f64| (x * 1000.0).round() / 1000.0;
    PreGraspDeg {
        spread_deg: r(s),
        f12_deg: r(a),
        f3_deg: r(b),
    }
}

fn outcome_of(trials: &[SfrTrial]) -> GraspOutcome {
    outcome(trials.iter().map(|t| t.held as u32), 1)
}

/// The `q`-quantile (nearest rank) of `v`.
fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return 0.0;
    }
    s[((q * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)]
}

struct Ctx<'a, R: TrialRunner> {
    data: &'a SweepData,
    runner: &'a R,
    cfg: &'a SelectConfig,
    ppg: Vec<GraspOutcome>,
    spread_of: Vec<usize>,
    eval_seed: u64,
}

impl<R: TrialRunner> Ctx<'_, R> {
    /// The pre-grasp selection with criterion `score` (CPPG and BEPG); returns the choice and
    /// the winner's evaluation trials. With a `pool`, the winner is the best synergy over the
    /// own centroids and the pooled candidates (`bepg_by: synergy`), else the best SFR score;
    /// `seen` collects the own centroids for a later pool.
    fn choose(
        &self,
        (name, role, target): (&str, GraspRole, Option<u32>),
        criterion: &str,
        score: &dyn Fn(&GraspOutcome) -> f64,
        (pool, seen): (Option<&[Evaluated]>, Option<&mut Vec<Evaluated>>),
    ) -> Result<(PreGraspChoice, PreGrasp, Vec<SfrTrial>)> {
        let spreads = self.data.set.spreads_deg();
        let means = group_means(&self.ppg, &self.spread_of, spreads.len(), score);
        let best = crate::stats::argmax(&means)
            .ok_or_else(|| invalid("sweep", "no trials in the sweep"))?;
        let members: Vec<&PreGrasp> = self
            .data
            .set
            .items()
            .iter()
            .filter(|p| self.spread_of[p.id as usize] == best)
            .collect();
        let values: Vec<f64> = members
            .iter()
            .map(|p| score(&self.ppg[p.id as usize]))
            .collect();
        let thr = quantile(&values, self.cfg.filter_quantile);
        let mut kept: Vec<&PreGrasp> = members
            .iter()
            .zip(&values)
            .filter(|(_, v)| **v >= thr && **v > 0.0)
            .map(|(p, _)| *p)
            .collect();
        if kept.is_empty() {
            kept = members.clone();
        }
        let points: Vec<Vec<f64>> = kept
            .iter()
            .map(|p| vec![p.f12.to_degrees(), p.f3.to_degrees()])
            .collect();
        let (curves, clusters) = choose_k(&points, self.cfg.k_max, substream(self.cfg.seed, 11))?;
        let sizes = clusters.sizes();
        let mut candidates = Vec::new();
        let mut evals = Vec::new();
        for (c, &size) in clusters.centroids.iter().zip(&sizes) {
            let p = PreGrasp::from_degrees(spreads[best], c[0], c[1]);
            let d = deg(&p);
            let p = PreGrasp::from_degrees(d.spread_deg, d.f12_deg, d.f3_deg);
            let trials = evaluate(self.runner, &p, self.cfg.eval_trials, self.eval_seed)?;
            let o = outcome_of(&trials);
            candidates.push(Candidate {
                pre_grasp: d,
                cluster_size: size,
                score: score(&o),
                outcome: o,
                tie_break: None,
                synergy: None,
                from: None,
            });
            evals.push((p, trials));
        }
        if let Some(seen) = seen {
            for (i, (p, trials)) in evals.iter().enumerate() {
                seen.push(Evaluated {
                    from: format!("{name}:{i}"),
                    pre_grasp: *p,
                    trials: trials.clone(),
                });
            }
        }
        let chosen = if let Some(pool) = pool {
            for e in pool {
                let o = outcome_of(&e.trials);
                candidates.push(Candidate {
                    pre_grasp: deg(&e.pre_grasp),
                    cluster_size: 0,
                    score: score(&o),
                    outcome: o,
                    tie_break: None,
                    synergy: None,
                    from: Some(e.from.clone()),
                });
                evals.push((e.pre_grasp, e.trials.clone()));
            }
            for (c, (p, trials)) in candidates.iter_mut().zip(&evals) {
                let (g, _) = self.grasp_type((name, role, target), p, trials, 0.0)?;
                c.synergy = Some(g.synergy_outcome);
            }
            best_by_synergy(&candidates, score)
        } else {
            break_ties(
                self.runner,
                self.cfg.eval_trials,
                self.eval_seed,
                &mut candidates,
                &evals,
                score,
            )?
        };
        let (p, trials) = evals.swap_remove(chosen);
        let choice = PreGraspChoice {
            name: name.to_string(),
            criterion: criterion.to_string(),
            spread_means: means,
            spread_deg: spreads[best],
            filtered: kept.len(),
            curves,
            candidates,
            chosen,
        };
        Ok((choice, p, trials))
    }

    /// The grasp type of pre-grasp `p` from its evaluation `trials`: the end-grasp cluster
    /// (most trials holding `target`, or most objects), the synergy to it and that synergy's
    /// outcome on the evaluation piles (as stored: rounded pre-grasp and end-grasp).
    fn grasp_type(
        &self,
        (name, role, target): (&str, GraspRole, Option<u32>),
        p: &PreGrasp,
        trials: &[SfrTrial],
        volume: f64,
    ) -> Result<(GraspType, EndGraspChoice)> {
        let end = choose_end_grasp(name, trials, target, self.cfg)?;
        let mut g = GraspType {
            name: name.to_string(),
            role,
            pre_grasp: deg(p),
            end_grasp_deg: end.clusters[end.chosen].centroid_deg,
            synergy: SynergyConfig::default(),
            sfr_outcome: outcome_of(trials),
            synergy_outcome: GraspOutcome::default(),
            volume_m3: volume,
        };
        let syn = g.synergy(&self.data.manifest.config.scene.hand)?;
        if let Some(t) = evaluate_synergy(
            self.runner,
            &g.pre_grasp(),
            &syn,
            self.cfg.eval_trials,
            self.eval_seed,
        )? {
            g.synergy_outcome = outcome_of(&t);
        }
        Ok((g, end))
    }
}

/// The candidate whose synergy scores best; ties go to the higher SFR score, then the first.
fn best_by_synergy(candidates: &[Candidate], score: &dyn Fn(&GraspOutcome) -> f64) -> usize {
    let key = |c: &Candidate| (c.synergy.as_ref().map_or(f64::MIN, score), c.score);
    let mut best = 0;
    for (i, c) in candidates.iter().enumerate().skip(1) {
        let (a, b) = (key(c), key(&candidates[best]));
        if a.0 > b.0 || (a.0 == b.0 && a.1 > b.1) {
            best = i;
        }
    }
    best
}

/// The index of the best candidate. With 100 trials scores are multiples of 0.01, so the
/// best is often tied; tied candidates then get up to [`TIE_BREAK_ROUNDS`] more rounds of
/// `eval_trials` trials each (the same trial stream, continued) and the best pooled score
/// wins; a tie that survives them goes to the first candidate.
fn break_ties<R: TrialRunner>(
    runner: &R,
    eval_trials: u32,
    eval_seed: u64,
    candidates: &mut [Candidate],
    evals: &[(PreGrasp, Vec<SfrTrial>)],
    score: &dyn Fn(&GraspOutcome) -> f64,
) -> Result<usize> {
    let best = |ix: &[usize], s: &dyn Fn(usize) -> f64| -> Vec<usize> {
        let top = ix.iter().map(|&i| s(i)).fold(f64::MIN, f64::max);
        ix.iter().copied().filter(|&i| s(i) >= top).collect()
    };
    let all: Vec<usize> = (0..candidates.len()).collect();
    let mut tied = best(&all, &|i| candidates[i].score);
    if tied.len() < 2 {
        return Ok(tied.first().copied().unwrap_or(0));
    }
    let mut pooled: Vec<Vec<SfrTrial>> = vec![Vec::new(); candidates.len()];
    for &i in &tied {
        pooled[i].clone_from(&evals[i].1);
    }
    let n = eval_trials;
    for round in 1..=TIE_BREAK_ROUNDS {
        for &i in &tied {
            let more = evaluate_from(runner, &evals[i].0, round * n, n, eval_seed)?;
            pooled[i].extend(more);
            candidates[i].tie_break = Some(outcome_of(&pooled[i]));
        }
        let pooled_score = |i: usize| candidates[i].tie_break.as_ref().map_or(f64::MIN, score);
        tied = best(&tied, &pooled_score);
        if tied.len() < 2 {
            break;
        }
    }
    Ok(tied.first().copied().unwrap_or(0))
}

/// End-grasp selection over `trials` (see the module docs); `target = None` means "most objects".
///
/// # Errors
/// k-means failures.
pub fn choose_end_grasp(
    name: &str,
    trials: &[SfrTrial],
    target: Option<u32>,
    cfg: &SelectConfig,
) -> Result<EndGraspChoice> {
    let points: Vec<Vec<f64>> = trials
        .iter()
        .map(|t| t.end_grasp.iter().map(|v| v.to_degrees()).collect())
        .collect();
    let (curves, c) = choose_k(&points, cfg.end_k_max, substream(cfg.seed, 12))?;
    let held: Vec<u32> = trials.iter().map(|t| t.held as u32).collect();
    let srg = crate::stats::srg(&c.labels, &held, c.centroids.len());
    let sizes = c.sizes();
    let merit: Vec<f64> = srg
        .iter()
        .zip(&sizes)
        .map(|(s, &n)| match target {
            Some(k) => prob(s, k as usize) * n as f64 + n as f64 * 1e-6,
            None => s.mean * n as f64 + n as f64 * 1e-6,
        })
        .collect();
    let chosen = crate::stats::argmax(&merit).unwrap_or(0);
    let clusters = c
        .centroids
        .iter()
        .zip(srg)
        .zip(&sizes)
        .map(|((cen, s), &size)| {
            let mut d = [0.0; 7];
            for (o, v) in d.iter_mut().zip(cen) {
                *o = (v * 1e6).round() / 1e6;
            }
            EndGraspCluster {
                centroid_deg: d,
                size,
                srg: s,
            }
        })
        .collect();
    Ok(EndGraspChoice {
        name: name.to_string(),
        curves,
        clusters,
        chosen,
    })
}

/// The in-grasp volume of every pre-grasp of the set, m^3.
///
/// # Errors
/// Non-finite geometry.
pub fn volumes(data: &SweepData, hand: &HandSpec, points_per_edge: usize) -> Result<Vec<f64>> {
    data.set
        .items()
        .iter()
        .map(|p| {
            let q = HandConfig::from_pregrasp(p);
            let pts: Vec<[f64; 3]> = grasp_surface_points(hand, &q, points_per_edge)
                .into_iter()
                .map(|a| a.map(f64::from))
                .collect();
            hull_volume(&pts)
        })
        .collect()
}

/// Runs the whole selection.
///
/// # Errors
/// An invalid config, an empty sweep, failed trials.
pub fn select<R: TrialRunner>(
    data: &SweepData,
    runner: &R,
    cfg: &SelectConfig,
) -> Result<(GraspTypes, SelectionReport)> {
    cfg.validate_for_pile(data.manifest.config.scene.pile.count)?;
    let pairs: Vec<(u32, u32)> = data
        .records
        .iter()
        .map(|r| (r.pregrasp_id, r.held))
        .collect();
    if pairs.is_empty() {
        return Err(invalid("sweep", "the sweep has no records"));
    }
    let ppg = ppg_by_pregrasp(&pairs, data.set.len());
    let spread_of: Vec<usize> = data
        .set
        .items()
        .iter()
        .map(|p| data.set.spread_index(p))
        .collect();
    let eval_seed = substream(data.manifest.config.seed, substream(cfg.seed, 13));
    let ctx = Ctx {
        data,
        runner,
        cfg,
        ppg,
        spread_of,
        eval_seed,
    };
    // By the synergy, BEPG weighs every CPPG candidate too (with a most-objects end-grasp):
    // "the pre-grasp that, on average, yields the highest quantity" among all the pre-grasps
    // the selection evaluated.
    let by_synergy = cfg.bepg_by == BepgBy::Synergy;
    let mut grasps = Vec::new();
    let mut seen = Vec::new();
    let mut cppg = Vec::new();
    let mut end_grasps = Vec::new();
    let mut push =
        |name: &str, role, p: &PreGrasp, trials: &[SfrTrial], target, volume| -> Result<()> {
            let (g, end) = ctx.grasp_type((name, role, target), p, trials, volume)?;
            grasps.push(g);
            end_grasps.push(end);
            Ok(())
        };
    for &k in &cfg.targets {
        let name = format!("cppg{k}");
        let role = GraspRole::Cppg { target: k };
        let (choice, p, trials) = ctx.choose(
            (&name, role, Some(k)),
            &format!("p({k})"),
            &|o| prob(o, k as usize),
            (None, by_synergy.then_some(&mut seen)),
        )?;
        push(&name, role, &p, &trials, Some(k), 0.0)?;
        cppg.push(choice);
    }
    let (bepg, p, trials) = ctx.choose(
        ("bepg", GraspRole::Bepg, None),
        "agp",
        &agp,
        (by_synergy.then_some(seen.as_slice()), None),
    )?;
    push("bepg", GraspRole::Bepg, &p, &trials, None, 0.0)?;
    let vols = volumes(data, &data.manifest.config.scene.hand, cfg.hull_points)?;
    let best = crate::stats::argmax(&vols).ok_or_else(|| invalid("sweep", "empty grid"))?;
    let mp = data.set.items()[best];
    let mtrials = evaluate(runner, &mp, cfg.eval_trials, eval_seed)?;
    push("mcpg", GraspRole::Mcpg, &mp, &mtrials, None, vols[best])?;
    let mut sorted = vols.clone();
    sorted.sort_by(f64::total_cmp);
    let mcpg = McpgChoice {
        pre_grasp: deg(&mp),
        volume_m3: vols[best],
        volume_min_median_m3: [sorted[0], sorted[sorted.len() / 2]],
        outcome: outcome_of(&mtrials),
    };
    let spread_mean_agp = group_means(&ctx.ppg, &ctx.spread_of, data.set.spreads_deg().len(), agp);
    let types = GraspTypes {
        version: SCHEMA_VERSION,
        source: data.dir.display().to_string(),
        objects: data.manifest.config.scene.pile.count as u32,
        grasps,
    };
    types.validate()?;
    let cppg_cross_check = cross_check(&cppg, &bepg, &mcpg, &cfg.targets);
    let report = SelectionReport {
        cppg_cross_check,
        config: cfg.clone(),
        spreads_deg: data.set.spreads_deg().to_vec(),
        spread_mean_agp,
        cppg,
        bepg,
        mcpg,
        end_grasps,
    };
    Ok((types, report))
}

mod maps;
mod report;
pub use maps::{AgpMap, agp_maps, model_json};
use report::cross_check;
pub use report::{
    Candidate, CrossCheck, EndGraspChoice, EndGraspCluster, McpgChoice, PreGraspChoice,
    SelectionReport,
};

#[cfg(test)]
mod tests;
