//! A [`LiftRule`] at run time, with what it needs loaded (the voting rule's estimators), and one
//! grasp trial under it: the code `mogt/Transfer-v0`, `mogt grasp --lift` and the selection /
//! transition code share, so a rule means the same wherever it runs (docs/estimators.md).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::physics_common::{LiftRule, Regrasp, VoteFrom, active_taxels, drive_until};
use crate::api::EnvResult;
use crate::grasp::estimator::{QuantityEstimator, load_estimator};
use crate::grasp::voting::{VoteAction, Voter};
use crate::grasp::{GraspRole, PreGrasp, Synergy};
use crate::world::GraspWorld;

/// A lift rule ready to run.
#[derive(Debug)]
pub struct Lifter {
    rule: LiftRule,
    voter: Option<Voter>,
}

/// How a grasp under a rule went, up to (not including) the lift.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Grasped {
    /// Control ticks of the synergy runs and re-openings.
    pub ticks: u32,
    /// Re-grasps taken.
    pub regrasps: u32,
    /// Whether the rule decided the lift (`false`: the routine ended, or re-grasps ran out).
    pub decided: bool,
}

/// One trial under a rule: [`Grasped`] and the lift's count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RuleTrial {
    /// The grasp before the lift.
    pub grasp: Grasped,
    /// Objects held after the lift.
    pub held: usize,
    /// Objects outside both bins after the lift.
    pub spilled: usize,
    /// Physics steps of the whole trial (reset to count).
    pub physics_steps: u64,
}

impl Lifter {
    /// Validates `rule`; a voting rule loads its models directory with the process's
    /// estimator loader ([`crate::grasp::estimator::set_estimator_loader`]).
    ///
    /// # Errors
    /// A bad rule parameter, no installed loader, or the loader's error (missing model files).
    pub fn new(rule: &LiftRule) -> EnvResult<Self> {
        rule.validate()?;
        let estimator = match rule {
            LiftRule::Voting { models, .. } => Some(load_estimator(Path::new(models))?),
            _ => None,
        };
        Self::build(rule, estimator)
    }

    /// As [`Self::new`], with the voting rule's estimator given (its `models` field is not
    /// read): for callers that already hold the estimators, and for tests.
    ///
    /// # Errors
    /// A bad rule parameter.
    pub fn with_estimator(
        rule: &LiftRule,
        estimator: Box<dyn QuantityEstimator>,
    ) -> EnvResult<Self> {
        rule.validate()?;
        Self::build(rule, Some(estimator))
    }

    fn build(rule: &LiftRule, estimator: Option<Box<dyn QuantityEstimator>>) -> EnvResult<Self> {
        let voter = match (rule, estimator) {
            (
                LiftRule::Voting {
                    target,
                    consecutive,
                    max_regrasps,
                    ..
                },
                Some(est),
            ) => Some(Voter::new(est, *target, *consecutive, *max_regrasps)?),
            (LiftRule::Voting { .. }, None) => {
                return Err(crate::Error::config(
                    "lift_rule.models",
                    "the voting rule has no estimator",
                ));
            }
            _ => None,
        };
        Ok(Self {
            rule: rule.clone(),
            voter,
        })
    }

    /// The rule.
    #[must_use]
    pub fn rule(&self) -> &LiftRule {
        &self.rule
    }

    /// Runs `synergy` on a world whose hand is in the pile at its pre-grasp, re-opening as the
    /// rule says; the hand is then ready to lift. `role` is the grasp type's (a voting target
    /// `by_role` follows it).
    ///
    /// # Errors
    /// World errors, or the estimator's.
    pub fn grasp(
        &mut self,
        world: &mut GraspWorld,
        synergy: &Synergy,
        role: Option<GraspRole>,
    ) -> EnvResult<Grasped> {
        let (max_regrasps, mut vote) = match (&self.rule, &self.voter) {
            (LiftRule::ContactCount { max_regrasps, .. }, _) => (*max_regrasps, None),
            (LiftRule::Voting { .. }, Some(v)) => (0, Some(v.start_for(role))),
            _ => (0, None),
        };
        let (at_end, relocate) = match self.rule {
            LiftRule::Voting {
                vote_from, regrasp, ..
            } => (
                vote_from == VoteFrom::RoutineEnd,
                regrasp == Regrasp::Relocate,
            ),
            _ => (false, false),
        };
        let mut g = Grasped {
            ticks: 0,
            regrasps: 0,
            decided: false,
        };
        loop {
            let mut syn = synergy.clone();
            let (_, t, early) = match (&self.rule, self.voter.as_mut(), vote.as_mut()) {
                (LiftRule::FixedTicks { ticks: n }, _, _) => {
                    drive_until(world, &mut syn, |s, _| s >= *n)?
                }
                (
                    LiftRule::ContactCount {
                        min_taxels,
                        threshold_n,
                        consecutive,
                        ..
                    },
                    _,
                    _,
                ) => {
                    let mut run = 0u32;
                    drive_until(world, &mut syn, |_, s| {
                        run = if active_taxels(s, *threshold_n) >= *min_taxels {
                            run + 1
                        } else {
                            0
                        };
                        run >= *consecutive
                    })?
                }
                (LiftRule::Voting { .. }, Some(voter), Some(vote)) => {
                    let mut failed = None;
                    // Every step is voted on; judged at the end, a vote never lifts early.
                    let r = drive_until(world, &mut syn, |_, s| match voter.tick(vote, s) {
                        Ok(a) => a == VoteAction::Lift && !at_end,
                        Err(e) => {
                            failed = Some(e);
                            true
                        }
                    })?;
                    if let Some(e) = failed {
                        return Err(e);
                    }
                    r
                }
                _ => drive_until(world, &mut syn, |_, _| false)?,
            };
            g.ticks += t;
            // A vote judged at the routine's end decides if it holds on the last steps.
            g.decided = early || (at_end && vote.as_ref().is_some_and(|v| v.holds()));
            let regrasp = match vote.as_mut() {
                Some(v) if !g.decided => v.routine_ended() == VoteAction::Regrasp,
                Some(_) => false,
                None => {
                    matches!(self.rule, LiftRule::ContactCount { .. })
                        && !early
                        && g.regrasps < max_regrasps
                }
            };
            if !regrasp {
                return Ok(g);
            }
            g.ticks += if relocate {
                world.relocate()?.0
            } else {
                world.reopen()?
            };
            g.regrasps += 1;
        }
    }

    /// One whole trial: reset to `pile_seed`, approach with `pregrasp` (the world's seeded
    /// jitter), [`Self::grasp`], lift and count.
    ///
    /// # Errors
    /// As [`Self::grasp`].
    pub fn run_trial(
        &mut self,
        world: &mut GraspWorld,
        pregrasp: &PreGrasp,
        synergy: &Synergy,
        role: Option<GraspRole>,
        pile_seed: u64,
    ) -> EnvResult<RuleTrial> {
        let s0 = world.total_steps();
        world.reset(pile_seed)?;
        world.approach(pregrasp, None)?;
        let grasp = self.grasp(world, synergy, role)?;
        let lift = world.lift()?;
        Ok(RuleTrial {
            grasp,
            held: lift.in_hand,
            spilled: lift.counts.spilled,
            physics_steps: world.total_steps() - s0,
        })
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicU32, Ordering};

    use super::*;
    use crate::grasp::GraspTypes;
    use crate::grasp::estimator::{EstimatorModel, check_batch};
    use crate::grasp::voting::VoteTarget;
    use crate::world::SceneConfig;

    /// Says the same for every row (all five models), counting its calls.
    struct Fixed {
        p: f32,
        calls: Arc<AtomicU32>,
    }

    impl QuantityEstimator for Fixed {
        fn predict_batch(&mut self, features: &[f32], out: &mut [f32]) -> crate::Result<()> {
            let n = check_batch(features, out)?;
            self.calls.fetch_add(n as u32, Ordering::Relaxed);
            out.fill(self.p);
            Ok(())
        }
        fn threshold(&self, _: EstimatorModel) -> f32 {
            0.5
        }
    }

    fn voting(max_regrasps: u32) -> LiftRule {
        LiftRule::Voting {
            models: "unused".into(),
            target: VoteTarget::Exactly(2),
            consecutive: 3,
            max_regrasps,
            regrasp: Default::default(),
            vote_from: Default::default(),
        }
    }

    fn setup() -> (GraspWorld, PreGrasp, Synergy) {
        let mut c = SceneConfig::default();
        c.pile.count = 12;
        c.pile.cache_size = 1;
        let hand = c.hand.clone();
        let g = GraspTypes::default().get("cppg2").cloned().unwrap();
        let w = GraspWorld::new(c, 3).unwrap();
        (w, g.pre_grasp(), g.synergy(&hand).unwrap())
    }

    /// A voting trial whose estimator always answers `p`; returns it, the call count, the
    /// world and the grasp for further trials.
    fn voting_trial(p: f32) -> (RuleTrial, Arc<AtomicU32>, GraspWorld, PreGrasp, Synergy) {
        let (mut w, pre, syn) = setup();
        let calls = Arc::new(AtomicU32::new(0));
        let est = Box::new(Fixed {
            p,
            calls: calls.clone(),
        });
        let mut l = Lifter::with_estimator(&voting(2), est).unwrap();
        let t = l.run_trial(&mut w, &pre, &syn, None, 5).unwrap();
        (t, calls, w, pre, syn)
    }

    #[test]
    fn lifts_after_the_consecutive_yes_votes() {
        let (t, calls, mut w, pre, syn) = voting_trial(0.9);
        assert!(t.grasp.decided, "{t:?}");
        assert_eq!(t.grasp.regrasps, 0);
        assert_eq!(
            calls.load(Ordering::Relaxed),
            3,
            "one call per step, 3 steps"
        );
        // The routine alone runs far longer than 3 steps.
        let mut plain = Lifter::new(&LiftRule::RoutineEnd).unwrap();
        let r = plain.run_trial(&mut w, &pre, &syn, None, 5).unwrap();
        assert!(r.grasp.ticks > t.grasp.ticks, "{r:?} vs {t:?}");
        assert!(!r.grasp.decided);
    }

    #[test]
    fn regrasps_when_no_vote_then_lifts() {
        let (t, calls, _, _, syn) = voting_trial(0.1);
        assert!(!t.grasp.decided);
        assert_eq!(t.grasp.regrasps, 2);
        // Every step of the three runs was scored: at least the synergy's path each time.
        assert!(calls.load(Ordering::Relaxed) as usize >= 3 * syn.waypoints());
    }

    #[test]
    fn a_relocating_regrasp_moves_the_hand_and_an_in_place_one_does_not() {
        let (t, _, _, _, _) = voting_trial(0.1);
        assert_eq!(t.grasp.regrasps, 2);
        let (mut w, pre, syn) = setup();
        let rule = |regrasp| LiftRule::Voting {
            models: "unused".into(),
            target: VoteTarget::Exactly(2),
            consecutive: 3,
            max_regrasps: 1,
            regrasp,
            vote_from: VoteFrom::Start,
        };
        let est = || {
            Box::new(Fixed {
                p: 0.1,
                calls: Arc::default(),
            })
        };
        let mut plans = Vec::new();
        for mode in [Regrasp::InPlace, Regrasp::Relocate] {
            let mut l = Lifter::with_estimator(&rule(mode), est()).unwrap();
            w.reset(5).unwrap();
            w.approach(&pre, None).unwrap();
            let first = w.last_plan().unwrap();
            let g = l.grasp(&mut w, &syn, None).unwrap();
            assert_eq!(g.regrasps, 1);
            plans.push((first, w.last_plan().unwrap()));
        }
        let (a, b) = plans[0];
        assert_eq!(a, b, "in place: same spot");
        let (a, b) = plans[1];
        assert_ne!(a, b, "relocated to a new aim");
    }

    #[test]
    fn a_vote_judged_at_the_routine_end_never_cuts_the_hold_short() {
        let rule = |p: f32| {
            let r = LiftRule::Voting {
                models: "unused".into(),
                target: VoteTarget::Exactly(2),
                consecutive: 3,
                max_regrasps: 1,
                regrasp: Regrasp::InPlace,
                vote_from: VoteFrom::RoutineEnd,
            };
            let est = Box::new(Fixed {
                p,
                calls: Arc::default(),
            });
            Lifter::with_estimator(&r, est).unwrap()
        };
        let (mut w, pre, syn) = setup();
        let plain = Lifter::new(&LiftRule::RoutineEnd)
            .unwrap()
            .run_trial(&mut w, &pre, &syn, None, 5)
            .unwrap();
        let yes = rule(0.9).run_trial(&mut w, &pre, &syn, None, 5).unwrap();
        assert!(yes.grasp.decided, "{yes:?}");
        assert_eq!(yes.grasp.regrasps, 0);
        assert_eq!(
            yes.grasp.ticks, plain.grasp.ticks,
            "lifted where routine_end lifts"
        );
        assert_eq!(yes.held, plain.held);
        let no = rule(0.1).run_trial(&mut w, &pre, &syn, None, 5).unwrap();
        assert!(!no.grasp.decided);
        assert_eq!(no.grasp.regrasps, 1);
    }

    #[test]
    fn voting_without_a_loader_or_estimator_is_a_clear_error() {
        let e = Lifter::new(&voting(1)).unwrap_err().to_string();
        assert!(e.contains("lift.models") && e.contains("loader"), "{e}");
        let bad = LiftRule::Voting {
            models: "m".into(),
            target: VoteTarget::Exactly(4),
            consecutive: 3,
            max_regrasps: 0,
            regrasp: Default::default(),
            vote_from: Default::default(),
        };
        let est = Box::new(Fixed {
            p: 0.9,
            calls: Arc::default(),
        });
        let e = Lifter::with_estimator(&bad, est).unwrap_err().to_string();
        assert!(e.contains("lift.target"), "{e}");
        // From JSON as the env reads it, defaults filled in.
        let r: LiftRule =
            serde_json::from_str(r#"{"kind": "voting", "models": "d", "target": "at_least_2"}"#)
                .unwrap();
        assert_eq!(
            r,
            LiftRule::Voting {
                models: "d".into(),
                target: VoteTarget::Named(crate::grasp::voting::TargetName::AtLeastTwo),
                consecutive: 3,
                max_regrasps: 2,
                regrasp: Regrasp::Relocate,
                vote_from: VoteFrom::Start,
            }
        );
        let cfg = serde_json::json!({"lift": {"kind": "voting", "models": "d", "target": 1}});
        let Err(e) = super::super::make("mogt/Transfer-v0", &cfg) else {
            panic!("a voting env was built without a loader");
        };
        assert!(e.to_string().contains("loader"), "{e}");
    }
}
