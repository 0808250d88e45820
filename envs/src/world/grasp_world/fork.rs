//! Forking a grasp: a copy of everything a trial's future depends on (the rapier sets, the hand
//! and controller state, the sensors, the world's random stream), so a caller can try a lift at
//! one tick, count what it holds and go back as if it never happened: the ground-truth
//! "counterfactual" label of the estimator datasets (docs/estimators.md).

use super::pile::Snapshot;
use super::{GraspWorld, TrialState};
use crate::error::Result;

/// The state of a [`GraspWorld`] at one instant (see [`GraspWorld::fork`]).
#[derive(Clone)]
pub struct WorldFork {
    sets: Snapshot,
    trial: TrialState,
}

impl std::fmt::Debug for WorldFork {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WorldFork")
            .field("phase", &self.trial.phase)
            .field("steps", &self.trial.steps)
            .finish_non_exhaustive()
    }
}

impl GraspWorld {
    /// A copy of the world's state now; [`Self::rejoin`] returns to it. The depth image is not
    /// copied: it is only read by the next approach, which captures a new one.
    #[must_use]
    pub fn fork(&self) -> WorldFork {
        WorldFork {
            sets: Snapshot::of(&self.pw, self.trial.pile_top),
            trial: self.trial.clone(),
        }
    }

    /// Puts the world back in the state of `fork` (taken from this world): what follows is
    /// bit-identical to what would have followed the fork.
    pub fn rejoin(&mut self, fork: &WorldFork) {
        fork.sets.restore_into(&mut self.pw);
        self.trial.clone_from(&fork.trial);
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
