//! The physics-backed [`TrialRunner`]: one `GraspWorld` per thread, the SFR trial of
//! `mogt_envs::grasp::run_sfr_trial`.

use super::runner::TrialRunner;
use super::trace::TraceScale;
use crate::error::{Error, Result};
use mogt_envs::grasp::{
    PreGrasp, SfrConfig, SfrTrial, Synergy, TrialSeeds, run_sfr_trial, run_synergy_trial,
};
use mogt_envs::world::{GraspWorld, SceneConfig, SensorFrame};

/// Runs SFR trials on `GraspWorld`s built from `scene` with world seed `seed` (so every worker
/// builds the same piles).
#[derive(Debug, Clone)]
pub struct WorldRunner {
    /// The scene.
    pub scene: SceneConfig,
    /// The SFR parameters.
    pub sfr: SfrConfig,
    /// World seed (pile drops).
    pub seed: u64,
}

impl WorldRunner {
    /// The runner of a sweep config.
    #[must_use]
    pub fn of(config: &super::SweepConfig) -> Self {
        Self {
            scene: config.scene.clone(),
            sfr: config.sfr,
            seed: config.seed,
        }
    }
}

impl TrialRunner for WorldRunner {
    type Worker = GraspWorld;

    fn worker(&self) -> Result<GraspWorld> {
        GraspWorld::new(self.scene.clone(), self.seed).map_err(|e| Error::Trial(e.to_string()))
    }

    fn run(
        &self,
        worker: &mut GraspWorld,
        pregrasp: &PreGrasp,
        seeds: TrialSeeds,
        on_step: &mut dyn FnMut(&SensorFrame),
    ) -> Result<SfrTrial> {
        Ok(run_sfr_trial(worker, pregrasp, &self.sfr, seeds, on_step)?)
    }

    fn run_synergy(
        &self,
        worker: &mut GraspWorld,
        pregrasp: &PreGrasp,
        synergy: &Synergy,
        pile_seed: u64,
    ) -> Result<Option<SfrTrial>> {
        Ok(Some(run_synergy_trial(
            worker,
            pregrasp,
            synergy,
            pile_seed,
            &mut |_| {},
        )?))
    }

    fn trace_scale(&self) -> TraceScale {
        TraceScale {
            taxel_full_scale: self.scene.hand.taxel_max_force,
            strain_full_scale: self.scene.hand.strain_max_torque,
        }
    }
}
