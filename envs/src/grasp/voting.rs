//! The paper's voting lift rule as a state machine over per-tick estimator outputs: lift when
//! the non-zero model says non-zero on `consecutive` ticks in a row and the target's model says
//! yes on at least one tick of that run; when the routine ends without a vote, re-grasp (at
//! most `max_regrasps` times), then lift anyway. The env drives it with
//! [`super::estimator::QuantityEstimator`] outputs (docs/estimators.md).

use serde::{Deserialize, Serialize};

use super::GraspRole;
use super::estimator::{EstimatorModel, NUM_ESTIMATORS, QuantityEstimator};
use crate::error::{Error, Result};
use crate::world::{FEATURE_LEN, SensorFrame};

/// The quantity the vote waits for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum VoteTarget {
    /// Exactly `k` objects (1, 2 or 3): the `k` model (the paper's CPPG-k grasps).
    Exactly(u32),
    /// `"at_least_2"`: the >= 2 model (the paper's max-quantity grasps), or `"by_role"`.
    Named(TargetName),
}

/// Named targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetName {
    /// Two or more objects.
    #[serde(rename = "at_least_2")]
    AtLeastTwo,
    /// Each grasp type's own: exactly k for a CPPG-k (k in 1..=3), at least 2 for the others
    /// (BEPG, MCPG), as the paper pairs each grasp with its estimator.
    ByRole,
}

impl VoteTarget {
    /// The target a grasp of `role` votes for: `by_role` resolved (a grasp without a role
    /// votes for at least 2), any other target unchanged.
    #[must_use]
    pub fn for_role(self, role: Option<GraspRole>) -> Self {
        match (self, role) {
            (Self::Named(TargetName::ByRole), Some(GraspRole::Cppg { target }))
                if (1..=3).contains(&target) =>
            {
                Self::Exactly(target)
            }
            (Self::Named(TargetName::ByRole), _) => Self::Named(TargetName::AtLeastTwo),
            (t, _) => t,
        }
    }

    /// The model whose yes the vote needs (`by_role` as for a grasp without a role).
    ///
    /// # Errors
    /// An exact count outside 1..=3.
    pub fn model(self) -> Result<EstimatorModel> {
        match self.for_role(None) {
            Self::Exactly(1) => Ok(EstimatorModel::One),
            Self::Exactly(2) => Ok(EstimatorModel::Two),
            Self::Exactly(3) => Ok(EstimatorModel::Three),
            Self::Exactly(k) => Err(Error::config(
                "lift.target",
                format!("expected 1, 2, 3 or \"at_least_2\", got {k}"),
            )),
            Self::Named(_) => Ok(EstimatorModel::AtLeastTwo),
        }
    }
}

/// What the env does after a tick or at the routine's end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VoteAction {
    /// Keep closing.
    Continue,
    /// Lift now.
    Lift,
    /// Re-open to the pre-grasp and run the routine again.
    Regrasp,
}

/// The voting state of one grasp (reset per trial with [`Vote::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Vote {
    target: EstimatorModel,
    consecutive: u32,
    max_regrasps: u32,
    streak: u32,
    target_in_streak: bool,
    regrasps: u32,
    ticks: u32,
}

impl Vote {
    /// A vote for `target` needing `consecutive` (>= 1) non-zero ticks.
    ///
    /// # Errors
    /// A bad target or `consecutive == 0`.
    pub fn new(target: VoteTarget, consecutive: u32, max_regrasps: u32) -> Result<Self> {
        if consecutive == 0 {
            return Err(Error::config("lift.consecutive", "must be >= 1"));
        }
        Ok(Self {
            target: target.model()?,
            consecutive,
            max_regrasps,
            streak: 0,
            target_in_streak: false,
            regrasps: 0,
            ticks: 0,
        })
    }

    /// One tick's probabilities and thresholds (columns in [`EstimatorModel::ALL`] order):
    /// [`VoteAction::Lift`] once the vote holds, else [`VoteAction::Continue`].
    pub fn tick(
        &mut self,
        probs: &[f32; NUM_ESTIMATORS],
        thresholds: &[f32; NUM_ESTIMATORS],
    ) -> VoteAction {
        self.ticks += 1;
        let yes = |m: EstimatorModel| probs[m.column()] >= thresholds[m.column()];
        if yes(EstimatorModel::NonZero) {
            self.streak += 1;
        } else {
            self.streak = 0;
            self.target_in_streak = false;
        }
        if self.streak > 0 && yes(self.target) {
            self.target_in_streak = true;
        }
        if self.streak >= self.consecutive && self.target_in_streak {
            VoteAction::Lift
        } else {
            VoteAction::Continue
        }
    }

    /// The routine ended without a vote: [`VoteAction::Regrasp`] while re-grasps remain (the
    /// count goes up and the streak restarts), else [`VoteAction::Lift`].
    pub fn routine_ended(&mut self) -> VoteAction {
        if self.regrasps < self.max_regrasps {
            self.regrasps += 1;
            self.streak = 0;
            self.target_in_streak = false;
            VoteAction::Regrasp
        } else {
            VoteAction::Lift
        }
    }

    /// Whether the vote holds now: `consecutive` non-zero steps in a row ending at the last
    /// one, with a yes of the target's model among them.
    #[must_use]
    pub fn holds(&self) -> bool {
        self.streak >= self.consecutive && self.target_in_streak
    }

    /// Re-grasps so far.
    #[must_use]
    pub fn regrasps(&self) -> u32 {
        self.regrasps
    }

    /// Ticks voted on so far (all attempts).
    #[must_use]
    pub fn ticks(&self) -> u32 {
        self.ticks
    }
}

/// The voting rule at run time: the estimators and the rule's parameters. One per env (the
/// estimator keeps reused buffers); [`Voter::start`] gives the state of one grasp.
pub struct Voter {
    estimator: Box<dyn QuantityEstimator>,
    thresholds: [f32; NUM_ESTIMATORS],
    target: VoteTarget,
    consecutive: u32,
    max_regrasps: u32,
    row: [f32; FEATURE_LEN],
}

impl std::fmt::Debug for Voter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Voter")
            .field("thresholds", &self.thresholds)
            .field("target", &self.target)
            .field("consecutive", &self.consecutive)
            .field("max_regrasps", &self.max_regrasps)
            .finish_non_exhaustive()
    }
}

impl Voter {
    /// A voter over `estimator` (its thresholds are read once, here).
    ///
    /// # Errors
    /// As [`Vote::new`].
    pub fn new(
        estimator: Box<dyn QuantityEstimator>,
        target: VoteTarget,
        consecutive: u32,
        max_regrasps: u32,
    ) -> Result<Self> {
        Vote::new(target, consecutive, max_regrasps)?;
        let thresholds = EstimatorModel::ALL.map(|m| estimator.threshold(m));
        Ok(Self {
            estimator,
            thresholds,
            target,
            consecutive,
            max_regrasps,
            row: [0.0; FEATURE_LEN],
        })
    }

    /// The voting state of a new grasp (with no role: `by_role` votes for at least 2).
    #[must_use]
    pub fn start(&self) -> Vote {
        self.start_for(None)
    }

    /// The voting state of a new grasp of `role` (the target `by_role` resolved for it).
    #[must_use]
    pub fn start_for(&self, role: Option<GraspRole>) -> Vote {
        Vote {
            // Exact counts were checked in `new`: an out-of-range one cannot reach here.
            target: self
                .target
                .for_role(role)
                .model()
                .unwrap_or(EstimatorModel::AtLeastTwo),
            consecutive: self.consecutive,
            max_regrasps: self.max_regrasps,
            streak: 0,
            target_in_streak: false,
            regrasps: 0,
            ticks: 0,
        }
    }

    /// Scores one routine step's sensors and advances `vote` (no allocation on this side).
    ///
    /// # Errors
    /// The estimator's (non-finite sensor values, a backend failure).
    pub fn tick(&mut self, vote: &mut Vote, sensors: &SensorFrame) -> Result<VoteAction> {
        sensors.write_features(&mut self.row);
        self.score_row(vote)
    }

    /// As [`Self::tick`] on a feature row already written (`mogt/Lift-v0`'s observation
    /// starts with it): the first [`FEATURE_LEN`] values of `features` are scored.
    ///
    /// # Errors
    /// Fewer than [`FEATURE_LEN`] values, or the estimator's.
    pub fn tick_features(&mut self, vote: &mut Vote, features: &[f32]) -> Result<VoteAction> {
        let row = features.get(..FEATURE_LEN).ok_or_else(|| {
            Error::config(
                "features",
                format!(
                    "a feature row has {FEATURE_LEN} values, got {}",
                    features.len()
                ),
            )
        })?;
        self.row.copy_from_slice(row);
        self.score_row(vote)
    }

    /// Scores the row in `self.row` and advances `vote`.
    fn score_row(&mut self, vote: &mut Vote) -> Result<VoteAction> {
        let probs = self.estimator.predict_one(&self.row)?;
        Ok(vote.tick(&probs, &self.thresholds))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: [f32; NUM_ESTIMATORS] = [0.5; NUM_ESTIMATORS];

    /// A tick where the non-zero model says `nz` and the `two` model says `two`.
    fn p(nz: bool, two: bool) -> [f32; NUM_ESTIMATORS] {
        let v = |b: bool| if b { 0.9 } else { 0.1 };
        [v(nz), 0.1, v(two), 0.1, 0.1]
    }

    #[test]
    fn needs_consecutive_non_zero_ticks_and_one_target_yes() {
        let mut v = Vote::new(VoteTarget::Exactly(2), 3, 1).unwrap();
        let script = [
            (p(true, true), VoteAction::Continue),  // streak 1, target seen
            (p(true, false), VoteAction::Continue), // streak 2
            (p(false, false), VoteAction::Continue), // streak broken: target forgotten
            (p(true, false), VoteAction::Continue), // 1
            (p(true, false), VoteAction::Continue), // 2
            (p(true, false), VoteAction::Continue), // 3 but no target yes in this run
            (p(true, true), VoteAction::Lift),      // 4 with the target's yes
        ];
        for (k, (probs, want)) in script.iter().enumerate() {
            assert_eq!(v.tick(probs, &T), *want, "tick {k}");
        }
        assert_eq!(v.ticks(), 7);
        // The target's yes on the first tick of a run counts once the run is long enough.
        let mut w = Vote::new(VoteTarget::Exactly(2), 3, 0).unwrap();
        assert_eq!(w.tick(&p(true, true), &T), VoteAction::Continue);
        assert_eq!(w.tick(&p(true, false), &T), VoteAction::Continue);
        assert_eq!(w.tick(&p(true, false), &T), VoteAction::Lift);
        // A target yes without non-zero does not start a run.
        let mut x = Vote::new(VoteTarget::Exactly(2), 1, 0).unwrap();
        assert_eq!(x.tick(&p(false, true), &T), VoteAction::Continue);
        assert_eq!(x.tick(&p(true, false), &T), VoteAction::Continue);
    }

    #[test]
    fn by_role_targets_follow_the_grasp_role() {
        let t = VoteTarget::Named(TargetName::ByRole);
        let two = VoteTarget::Named(TargetName::AtLeastTwo);
        assert_eq!(
            t.for_role(Some(GraspRole::Cppg { target: 2 })),
            VoteTarget::Exactly(2)
        );
        assert_eq!(t.for_role(Some(GraspRole::Cppg { target: 5 })), two);
        assert_eq!(t.for_role(Some(GraspRole::Bepg)), two);
        assert_eq!(t.for_role(None), two);
        assert_eq!(
            VoteTarget::Exactly(1).for_role(Some(GraspRole::Bepg)),
            VoteTarget::Exactly(1)
        );
        assert_eq!(
            serde_json::from_str::<VoteTarget>("\"by_role\"").unwrap(),
            t
        );
        assert_eq!(t.model().unwrap(), EstimatorModel::AtLeastTwo);
        // A CPPG-1 grasp under `by_role` waits for the `one` model's yes (column 1).
        let mut v = Vote::new(t, 1, 0).unwrap();
        v.target = t
            .for_role(Some(GraspRole::Cppg { target: 1 }))
            .model()
            .unwrap();
        let one_only = [0.9, 0.9, 0.1, 0.1, 0.1];
        assert_eq!(v.tick(&one_only, &T), VoteAction::Lift);
        let mut w = Vote::new(t, 1, 0).unwrap();
        assert_eq!(
            w.tick(&one_only, &T),
            VoteAction::Continue,
            "at least 2 says no"
        );
    }

    #[test]
    fn regrasps_up_to_the_limit_then_lift() {
        let mut v = Vote::new(VoteTarget::Named(TargetName::AtLeastTwo), 3, 2).unwrap();
        v.tick(&p(true, false), &T);
        v.tick(&p(true, false), &T);
        assert_eq!(v.routine_ended(), VoteAction::Regrasp);
        // The streak restarted: two more non-zero ticks are not three.
        let at_least_2 = [0.9, 0.1, 0.1, 0.1, 0.9];
        assert_eq!(v.tick(&at_least_2, &T), VoteAction::Continue);
        assert_eq!(v.tick(&at_least_2, &T), VoteAction::Continue);
        assert_eq!(v.routine_ended(), VoteAction::Regrasp);
        assert_eq!(v.routine_ended(), VoteAction::Lift);
        assert_eq!(v.regrasps(), 2);
    }

    #[test]
    fn config_parsing_and_errors() {
        let t: VoteTarget = serde_json::from_str("2").unwrap();
        assert_eq!(t.model().unwrap(), EstimatorModel::Two);
        let t: VoteTarget = serde_json::from_str("\"at_least_2\"").unwrap();
        assert_eq!(t.model().unwrap(), EstimatorModel::AtLeastTwo);
        assert!(serde_json::from_str::<VoteTarget>("\"three\"").is_err());
        let e = VoteTarget::Exactly(4).model().unwrap_err().to_string();
        assert!(e.contains("lift.target"), "{e}");
        let e = Vote::new(VoteTarget::Exactly(1), 0, 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("consecutive"), "{e}");
    }
}
