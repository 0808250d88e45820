//! New synergy trials for a dataset (`mogt dataset --grasps grasps.json --synergy-trials N`):
//! each selected grasp type's pre-grasp and synergy on fresh piles of the sweep's scene, one row
//! per routine step, labelled with the trial's final count and, at sampled steps, the
//! counterfactual count: the world is forked, lifted, counted and put back
//! ([`GraspWorld::lift_if_now`]), which leaves the trial bit-identical (tested in mogt-envs).

use mogt_envs::envs::physics_common::drive_with;
use mogt_envs::grasp::{GraspType, GraspTypes, Synergy};
use mogt_envs::world::{FEATURE_LEN, GraspWorld, SceneConfig};
use mogt_mdp::seed::substream;
use rayon::prelude::*;

use super::{Dataset, LabelKind, Routine, split_trials};
use crate::error::{Result, invalid};

/// Pre-grasp id of the rows of grasp type i's synergy trials: `SYNERGY_ID_BASE + i` (sweep
/// pre-grasp ids are grid indices, far below).
pub const SYNERGY_ID_BASE: u32 = 1_000_000;

/// Counterfactual label of a step that was not measured.
pub const NOT_MEASURED: u8 = u8::MAX;

/// Trials run between two progress reports.
const CHUNK: u32 = 32;

/// One trial's rows.
struct TrialRows {
    features: Vec<f32>,
    counterfactual: Vec<u8>,
    held: u8,
}

fn count(n: usize) -> u8 {
    u8::try_from(n).unwrap_or(NOT_MEASURED - 1)
}

/// Runs grasp type `g`'s synergy on pile `pile` of `w`, recording every step's features and,
/// when `every > 0`, the counterfactual count at steps 1, 1 + every, ... and the last step.
fn run_trial(
    w: &mut GraspWorld,
    g: &GraspType,
    synergy: &Synergy,
    pile: u64,
    every: u32,
) -> Result<TrialRows> {
    w.reset(pile)?;
    w.approach(&g.pre_grasp(), None)?;
    let mut syn = synergy.clone();
    let mut rows = TrialRows {
        features: Vec::new(),
        counterfactual: Vec::new(),
        held: 0,
    };
    let mut last_measured = true;
    drive_with(w, &mut syn, |step, w| {
        rows.features.extend_from_slice(&w.sensors().features());
        last_measured = every > 0 && (step - 1) % every == 0;
        rows.counterfactual.push(if last_measured {
            count(w.lift_if_now()?)
        } else {
            NOT_MEASURED
        });
        Ok(false)
    })?;
    let held = w.lift()?.in_hand;
    // The last step's counterfactual lift is the trial's own lift (same state, same count).
    if every > 0 && !last_measured {
        if let Some(c) = rows.counterfactual.last_mut() {
            *c = count(held);
        }
    }
    rows.held = count(held);
    Ok(rows)
}

/// Appends `trials` synergy trials of every type of `types` on worlds of `scene` to `d` (trial
/// ids after its last), split by trial with `split` / `seed` like the sweep's trials. With
/// counterfactual `labels`, every `every`-th step (and the last) is measured. `progress` gets
/// (trials done, trials in all).
///
/// # Errors
/// Zero trials, a grasp file that does not fit the scene's hand, failed trials.
#[allow(clippy::too_many_arguments)]
pub fn append_synergy_trials(
    d: &mut Dataset,
    types: &GraspTypes,
    scene: &SceneConfig,
    trials: u32,
    labels: LabelKind,
    every: u32,
    split: [f64; 3],
    seed: u64,
    progress: &dyn Fn(usize, usize),
) -> Result<()> {
    if trials == 0 {
        return Err(invalid("synergy_trials", "must be >= 1"));
    }
    types.validate()?;
    let every = if labels == LabelKind::Final {
        0
    } else {
        every.max(1)
    };
    let mut scene = scene.clone();
    scene.pile.cache_size = scene.pile.cache_size.max(trials as usize);
    let world_seed = substream(seed, 0x5E7);
    let first_trial = d.trial.last().map_or(0, |&t| t + 1);
    let total = types.grasps.len() * trials as usize;
    let splits = split_trials(total, split, substream(seed, 0x5B1));
    let domain = u8::from(scene.domain == mogt_envs::world::Domain::Real);
    let mut done = 0usize;
    for (ti, g) in types.grasps.iter().enumerate() {
        let synergy = g.synergy(&scene.hand)?;
        let mut start = 0u32;
        while start < trials {
            let end = (start + CHUNK).min(trials);
            let chunk: Vec<TrialRows> = (start..end)
                .into_par_iter()
                .map_init(
                    || GraspWorld::new(scene.clone(), world_seed),
                    |w, t| -> Result<TrialRows> {
                        let w = w.as_mut().map_err(|e| invalid("scene", e.to_string()))?;
                        run_trial(w, g, &synergy, u64::from(t), every)
                    },
                )
                .collect::<Result<_>>()?;
            for (k, rows) in chunk.into_iter().enumerate() {
                let index = ti * trials as usize + start as usize + k;
                let trial = first_trial + index as u32;
                let n = rows.counterfactual.len();
                debug_assert_eq!(rows.features.len(), n * FEATURE_LEN);
                d.features.extend_from_slice(&rows.features);
                d.trial.extend(std::iter::repeat_n(trial, n));
                d.tick.extend(0..n as u32);
                d.pregrasp_id
                    .extend(std::iter::repeat_n(SYNERGY_ID_BASE + ti as u32, n));
                d.routine
                    .extend(std::iter::repeat_n(Routine::Synergy as u8, n));
                d.domain.extend(std::iter::repeat_n(domain, n));
                d.label_final.extend(std::iter::repeat_n(rows.held, n));
                d.label_counterfactual
                    .extend_from_slice(&rows.counterfactual);
                d.split.extend(std::iter::repeat_n(splits[index] as u8, n));
            }
            done += (end - start) as usize;
            progress(done, total);
            start = end;
        }
    }
    Ok(())
}
