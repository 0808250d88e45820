//! Forking a grasp: a copy of everything a trial's future depends on (the rapier sets, the hand
//! and controller state, the sensors, the world's random stream), so a caller can try a lift at
//! one tick, count what it holds and go back as if it never happened: the ground-truth
//! "counterfactual" label of the estimator datasets (docs/estimators.md).

use rapier3d::prelude::Pose;

use super::pile::Snapshot;
use super::{GraspWorld, LinkForces, MAX_RETRY_MEMORY, Phase};
use crate::error::Result;
use crate::world::hand::HandConfig;
use crate::world::sensors::SensorFrame;
use mogt_mdp::seed::Rng;

/// The state of a [`GraspWorld`] at one instant (see [`GraspWorld::fork`]).
#[derive(Clone)]
pub struct WorldFork {
    sets: Snapshot,
    phase: Phase,
    q: HandConfig,
    qm: HandConfig,
    pregrasp: HandConfig,
    broke: [bool; 3],
    hand_pose: Pose,
    forces: LinkForces,
    sensors: SensorFrame,
    rng: Rng,
    pile_top: f32,
    steps: u64,
    last_plan: Option<[f32; 2]>,
    failed: [[f32; 2]; MAX_RETRY_MEMORY],
    failed_len: usize,
    fail_streak: u32,
}

impl std::fmt::Debug for WorldFork {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WorldFork")
            .field("phase", &self.phase)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl GraspWorld {
    /// A copy of the world's state now; [`Self::rejoin`] returns to it. The depth image is not
    /// copied: it is only read by the next approach, which captures a new one.
    #[must_use]
    pub fn fork(&self) -> WorldFork {
        WorldFork {
            sets: Snapshot::of(&self.pw, self.pile_top),
            phase: self.phase,
            q: self.q,
            qm: self.qm,
            pregrasp: self.pregrasp,
            broke: self.broke,
            hand_pose: self.hand_pose,
            forces: self.forces,
            sensors: self.sensors,
            rng: self.rng.clone(),
            pile_top: self.pile_top,
            steps: self.steps,
            last_plan: self.last_plan,
            failed: self.failed,
            failed_len: self.failed_len,
            fail_streak: self.fail_streak,
        }
    }

    /// Puts the world back in the state of `fork` (taken from this world): what follows is
    /// bit-identical to what would have followed the fork.
    pub fn rejoin(&mut self, fork: &WorldFork) {
        fork.sets.restore_into(&mut self.pw);
        self.phase = fork.phase;
        self.q = fork.q;
        self.qm = fork.qm;
        self.pregrasp = fork.pregrasp;
        self.broke = fork.broke;
        self.hand_pose = fork.hand_pose;
        self.forces = fork.forces;
        self.sensors = fork.sensors;
        self.rng.clone_from(&fork.rng);
        self.pile_top = fork.pile_top;
        self.steps = fork.steps;
        self.last_plan = fork.last_plan;
        self.failed = fork.failed;
        self.failed_len = fork.failed_len;
        self.fail_streak = fork.fail_streak;
    }

    /// The number of objects a lift now would hold (lift, count, go back): the counterfactual
    /// label of this instant. The world is left as it was.
    ///
    /// # Errors
    /// A world that is not in the pile.
    pub fn lift_if_now(&mut self) -> Result<usize> {
        let fork = self.fork();
        let held = self.lift().map(|r| r.in_hand);
        self.rejoin(&fork);
        held
    }
}
