//! Transport: lifting the hand out of the pile, carrying it to the destination bin,
//! releasing (or dropping back), and counting where every object is.

use rapier3d::prelude::*;

use super::super::hand::HandConfig;
use super::drive::Drive;
use super::{GraspWorld, LiftReport, ObjectCounts, Phase, ReleaseReport};
use crate::error::Result;

impl GraspWorld {
    /// Moves the palm in a straight line to `goal` at `speed` (joints held), then holds still
    /// for up to `hold` s, ending early once every object above the rim moves slower than
    /// `motion.held_speed`. Returns physics steps taken.
    pub(super) fn move_palm(&mut self, goal: Vector, speed: f32, hold: f32, squeeze: bool) -> u32 {
        let start = self.trial.hand_pose.translation;
        let dist = (goal - start).length();
        let n = (dist / (speed * self.dt)).ceil().max(1.0) as u32;
        for i in 1..=n {
            let mut pose = self.trial.hand_pose;
            pose.translation = start + (goal - start) * (i as f32 / n as f32);
            let q = if squeeze {
                self.squeeze_q()
            } else {
                self.trial.q
            };
            self.step_to(q, pose);
        }
        let hold_steps = (hold / self.dt).ceil() as u32;
        let min_hold = (0.05 / self.dt).ceil() as u32;
        let mut steps = n;
        for i in 0..hold_steps {
            let pose = self.trial.hand_pose;
            let q = if squeeze {
                self.squeeze_q()
            } else {
                self.trial.q
            };
            self.step_to(q, pose);
            steps += 1;
            if i + 1 >= min_hold && i % 3 == 2 && self.airborne_settled() {
                break;
            }
        }
        steps
    }

    /// True when every object above the rim moves slower than `held_speed`.
    pub(super) fn airborne_settled(&self) -> bool {
        let rim = self.source.height;
        let v = self.cfg.motion.held_speed;
        self.objects.iter().all(|(b, _)| {
            let body = &self.pw.bodies[*b];
            body.translation().z <= rim || body.linvel().length() < v
        })
    }

    /// Raises the hand `motion.lift_height` straight up at `motion.lift_speed`, holding up to
    /// `hold` s at the top, into phase `Lifted`; returns the physics steps taken.
    pub(super) fn raise(&mut self, hold: f32, squeeze: bool) -> u32 {
        let up = Vector::new(0.0, 0.0, self.cfg.motion.lift_height);
        let goal = self.trial.hand_pose.translation + up;
        let steps = self.move_palm(goal, self.cfg.motion.lift_speed, hold, squeeze);
        self.trial.phase = Phase::Lifted;
        steps
    }

    /// Lifts the hand `motion.lift_height` straight up, holds, and counts the objects held.
    pub fn lift(&mut self) -> Result<LiftReport> {
        self.require(Phase::InPile, "lift")?;
        let m = &self.cfg.motion;
        let (hold, squeeze) = (m.hold_time, m.squeeze_while_lifting);
        let steps = self.raise(hold, squeeze);
        self.update_sensors();
        let counts = self.counts();
        self.note_lift(counts.hand);
        Ok(LiftReport {
            in_hand: counts.hand,
            counts,
            steps,
        })
    }

    pub(super) fn open_and_wait(&mut self) -> u32 {
        let target = HandConfig {
            spread: self.trial.q.spread,
            ..HandConfig::default()
        };
        let n = self.cfg.physics.steps_per_tick;
        let mut steps = 0;
        self.trial.broke = [false; 3];
        for _ in 0..100 {
            let before = self.trial.q;
            self.tick(Drive::Targets(target));
            steps += n;
            if before == self.trial.q {
                break;
            }
        }
        let hold = self.cfg.motion.release_time;
        let speed = self.cfg.motion.lift_speed;
        let here = self.trial.hand_pose.translation;
        steps += self.move_palm(here, speed, hold, false);
        steps
    }

    /// Carries the lifted hand over the destination bin, opens it, waits for the objects to
    /// land, and parks the hand there (phase `Parked`). Objects that fell out of the hand
    /// outside both bins during the carry are returned to the source bin (the spill tray of
    /// docs/algorithm1.md); those that fell over the source bin are back in it already.
    pub fn carry_and_release(&mut self) -> Result<ReleaseReport> {
        self.require(Phase::Lifted, "carry_and_release")?;
        let before = self.counts().destination;
        let rim = self.source.height;
        let mut goal = self.trial.hand_pose.translation;
        goal.z = goal.z.max(rim + 0.2);
        let m = &self.cfg.motion;
        // Fingers that keep closing on a counted grasp squeeze spheres out of it.
        let squeeze = m.squeeze_while_lifting && !m.hold_while_carrying;
        let up = self.move_palm(goal, self.cfg.motion.lift_speed, 0.0, squeeze);
        let d = self.destination.centre;
        let goal = Vector::new(d[0], d[1], goal.z);
        let carry = self.move_palm(goal, self.cfg.motion.lift_speed, 0.0, squeeze);
        let open = self.open_and_wait();
        Ok(self.park_released(before, up + carry + open))
    }

    /// Opens the lifted hand over the source bin (objects drop back), waits, parks the hand;
    /// objects that bounced out of both bins are returned to the source bin.
    pub fn drop_back(&mut self) -> Result<ReleaseReport> {
        self.require(Phase::Lifted, "drop_back")?;
        let before = self.counts().destination;
        let steps = self.open_and_wait();
        Ok(self.park_released(before, steps))
    }

    /// Parks the opened hand above the source bin and reports the release: `before` is the
    /// destination count before it, `steps` the physics steps it took.
    fn park_released(&mut self, before: usize, steps: u32) -> ReleaseReport {
        self.trial.phase = Phase::Parked;
        self.trial.hand_pose = self.park_pose(self.source.centre);
        self.trial.q = HandConfig::default();
        self.teleport_hand();
        let (returned, back) = self.return_strays();
        self.update_sensors();
        let counts = self.counts();
        ReleaseReport {
            counts,
            transferred: counts.destination.saturating_sub(before),
            returned,
            steps: steps + back,
        }
    }

    /// Where every object is now; the four counts always sum to N.
    pub fn counts(&self) -> ObjectCounts {
        let mut c = ObjectCounts::default();
        let rim = self.source.height;
        let palm = self.trial.hand_pose.translation;
        let reach = self.cfg.hand.a1 + self.cfg.hand.a2 + self.cfg.hand.a3 + self.cfg.pile.size;
        for (b, _) in &self.objects {
            let t = self.pw.bodies[*b].translation();
            let near = (t - palm).length() <= reach;
            if self.trial.phase == Phase::Lifted && near && t.z > rim {
                c.hand += 1;
            } else if self.source.contains_xy(t.x, t.y, 0.005) {
                c.source += 1;
            } else if self.destination.contains_xy(t.x, t.y, 0.005) {
                c.destination += 1;
            } else if near && t.z > rim {
                c.hand += 1;
            } else {
                c.spilled += 1;
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_world;
    use crate::error::Error;
    use crate::grasp::PreGrasp;
    use crate::world::Phase;

    #[test]
    fn lift_then_release_cycles_the_phases_and_keeps_every_object_counted() {
        let mut w = test_world(4);
        assert!(matches!(w.carry_and_release(), Err(Error::InvalidPhase(_))));
        w.approach(&PreGrasp::from_degrees(0.0, 55.0, 75.0), None)
            .unwrap();
        w.close_to_stop(40).unwrap();
        let lift = w.lift().unwrap();
        assert_eq!(w.phase(), Phase::Lifted);
        assert_eq!(lift.counts.total(), 4);
        assert_eq!(lift.in_hand, lift.counts.hand);
        assert!(lift.steps > 0);
        assert!(matches!(w.lift(), Err(Error::InvalidPhase(_))));
        let rel = w.carry_and_release().unwrap();
        assert_eq!(w.phase(), Phase::Parked);
        assert_eq!(rel.counts.total(), 4);
        assert_eq!(rel.counts.hand, 0, "an open parked hand holds nothing");
        assert!(rel.transferred <= lift.in_hand);
    }

    #[test]
    fn drop_back_keeps_the_objects_out_of_the_destination() {
        let mut w = test_world(3);
        w.approach(&PreGrasp::from_degrees(0.0, 55.0, 75.0), None)
            .unwrap();
        w.close_to_stop(40).unwrap();
        w.lift().unwrap();
        let rel = w.drop_back().unwrap();
        assert_eq!(rel.transferred, 0);
        assert_eq!(rel.counts.destination, 0);
        assert_eq!(w.phase(), Phase::Parked);
    }
}
