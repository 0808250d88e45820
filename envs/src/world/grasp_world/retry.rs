//! What the robot does when a grasp fails or objects go astray (docs/algorithm1.md): the
//! planner remembers the approach points whose lift held nothing and plans away from them;
//! after `motion.retry.shake_after` empty lifts in a row the source bin is shaken (a flexible
//! feeder's kick towards the bin centre, then the pile settles), which regathers objects from
//! the walls into reach; objects that fall outside both bins land on a tray that returns them
//! to the source bin.

use rand::Rng as _;
use rapier3d::prelude::*;

use super::{ApproachReport, GraspWorld, Phase, gauss};
use crate::error::Result;
use crate::world::scene;

impl GraspWorld {
    /// Records the outcome of a lift of the last planned approach: an empty one adds its
    /// approach point to the remembered failures (oldest dropped first), one that held
    /// something clears them.
    pub(super) fn note_lift(&mut self, held: usize) {
        if held > 0 {
            self.trial.failed_len = 0;
            self.trial.fail_streak = 0;
            return;
        }
        self.trial.fail_streak += 1;
        self.remember_last_plan();
    }

    /// Adds the last planned approach point to the remembered failures (oldest dropped first).
    fn remember_last_plan(&mut self) {
        let memory = self.cfg.motion.retry.memory;
        let Some(p) = self.trial.last_plan else {
            return;
        };
        if memory == 0 {
            return;
        }
        if self.trial.failed_len == memory {
            self.trial.failed.copy_within(1..memory, 0);
            self.trial.failed_len -= 1;
        }
        self.trial.failed[self.trial.failed_len] = p;
        self.trial.failed_len += 1;
    }

    /// Re-grasp elsewhere (the voting rule's `relocate` re-grasps, docs/estimators.md): opens
    /// the fingers to the trial's pre-grasp, withdraws the hand straight up out of the pile
    /// (what it held falls back into the source bin), remembers this approach point as
    /// rejected so the planner aims elsewhere, and approaches the next aim with the same
    /// pre-grasp. Unlike an empty lift it does not count towards a shake. Returns the control
    /// ticks of the re-opening and the new approach.
    pub fn relocate(&mut self) -> Result<(u32, ApproachReport)> {
        self.require(Phase::InPile, "relocate")?;
        let ticks = self.reopen()?;
        self.raise(0.0, false);
        self.drop_back()?;
        self.remember_last_plan();
        let approach = self.approach(&self.trial.pregrasp.pregrasp(), None)?;
        Ok((ticks, approach))
    }

    /// Whether `xy` lies within `retry.exclusion_radius` of a remembered failed approach.
    pub(super) fn near_failure(&self, xy: [f32; 2]) -> bool {
        let r = self.cfg.motion.retry.exclusion_radius;
        self.trial.failed[..self.trial.failed_len]
            .iter()
            .any(|f| (f[0] - xy[0]).powi(2) + (f[1] - xy[1]).powi(2) <= r * r)
    }

    /// The planned approach point of the last approach (none for an explicit target).
    pub fn last_plan(&self) -> Option<[f32; 2]> {
        self.trial.last_plan
    }

    /// Consecutive lifts that held nothing.
    pub fn failed_streak(&self) -> u32 {
        self.trial.fail_streak
    }

    /// Whether the empty lifts in a row call for a shake of the bin now.
    pub fn shake_due(&self) -> bool {
        let n = self.cfg.motion.retry.shake_after;
        n > 0 && self.trial.fail_streak >= n
    }

    /// Shakes the source bin with the hand parked: every object in it gets a seeded kick
    /// towards the bin centre (`retry.shake_speed`, with a random part and a hop), then the
    /// pile settles (at most `pile.max_settle_steps` steps). Clears the remembered failures.
    /// Returns the physics steps taken.
    pub fn shake(&mut self) -> Result<u32> {
        self.require(Phase::Parked, "shake")?;
        let v = self.cfg.motion.retry.shake_speed;
        let c = self.source.centre;
        let rim = self.source.height;
        for i in 0..self.objects.len() {
            let (jx, jy, hop) = (
                gauss(&mut self.trial.rng),
                gauss(&mut self.trial.rng),
                self.trial.rng.random::<f32>(),
            );
            let body = &mut self.pw.bodies[self.objects[i].0];
            let t = body.translation();
            if !self.source.contains_xy(t.x, t.y, 0.0) || t.z > rim {
                continue;
            }
            let (dx, dy) = (c[0] - t.x, c[1] - t.y);
            let d = (dx * dx + dy * dy).sqrt().max(1e-3);
            let k = v * (d / self.source.half[0].max(1e-3)).min(1.0);
            let vel = Vector::new(
                k * dx / d + 0.25 * v * jx,
                k * dy / d + 0.25 * v * jy,
                0.5 * v * (1.0 + hop),
            );
            body.set_linvel(vel, true);
        }
        let steps = self.settle(self.cfg.pile.max_settle_steps);
        self.trial.failed_len = 0;
        self.trial.fail_streak = 0;
        self.refresh_pile_top();
        self.update_sensors();
        Ok(steps)
    }

    /// Steps the parked scene until every object sleeps (checked every 10 steps after 30) or
    /// `max` steps; returns the steps taken.
    fn settle(&mut self, max: u32) -> u32 {
        for i in 0..max {
            self.pw.step();
            self.trial.steps += 1;
            if i > 30
                && i % 10 == 0
                && self
                    .objects
                    .iter()
                    .all(|(b, _)| self.pw.bodies[*b].is_sleeping())
            {
                return i + 1;
            }
        }
        max
    }

    /// The pile top (highest object centre in the source bin plus the largest bounding
    /// radius), which the next descent starts above.
    pub(super) fn refresh_pile_top(&mut self) {
        let rim = self.source.height;
        let top = self
            .objects
            .iter()
            .map(|(b, _)| self.pw.bodies[*b].translation())
            .filter(|t| self.source.contains_xy(t.x, t.y, 0.0) && t.z <= rim)
            .map(|t| t.z)
            .fold(0.0, f32::max);
        let r = (0..self.objects.len())
            .map(|i| scene::bounding_radius(&self.cfg.pile, scene::shape_of(&self.cfg.pile, i)))
            .fold(0.0, f32::max);
        self.trial.pile_top = top + r;
    }

    /// Returns every object lying outside both bins to the source bin: each is set down at a
    /// seeded point over the source bin (inside the wall margin) just under the rim, and the
    /// scene settles. Returns (objects returned, physics steps).
    pub(super) fn return_strays(&mut self) -> (usize, u32) {
        let mut n = 0;
        let (c, half, rim) = (self.source.centre, self.source.half, self.source.height);
        let margin = self.cfg.pile.size * 1.5;
        for i in 0..self.objects.len() {
            let b = self.objects[i].0;
            let t = self.pw.bodies[b].translation();
            if self.source.contains_xy(t.x, t.y, 0.005)
                || self.destination.contains_xy(t.x, t.y, 0.005)
            {
                continue;
            }
            // Drawn only for a stray, so worlds without strays keep their random stream.
            let (u, w) = (
                self.trial.rng.random::<f32>(),
                self.trial.rng.random::<f32>(),
            );
            let body = &mut self.pw.bodies[b];
            let x = c[0] + (2.0 * u - 1.0) * (half[0] - margin).max(0.0);
            let y = c[1] + (2.0 * w - 1.0) * (half[1] - margin).max(0.0);
            body.set_translation(Vector::new(x, y, rim - margin), true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(Vector::ZERO, true);
            n += 1;
        }
        let steps = if n > 0 {
            let s = self.settle((0.6 / self.dt).ceil() as u32);
            self.refresh_pile_top();
            s
        } else {
            0
        };
        (n, steps)
    }
}

#[cfg(test)]
mod tests {
    use rapier3d::prelude::*;

    use super::super::test_world;
    use crate::grasp::PreGrasp;
    use crate::world::Phase;

    /// Approaches with the planner and lifts without closing the hand: nothing is held.
    fn empty_grasp(w: &mut super::GraspWorld) -> [f32; 2] {
        w.approach(&PreGrasp::from_degrees(0.0, 10.0, 10.0), None)
            .unwrap();
        let plan = w.last_plan().unwrap();
        assert_eq!(w.lift().unwrap().in_hand, 0);
        w.drop_back().unwrap();
        plan
    }

    #[test]
    fn an_empty_lift_moves_the_next_plan_away_and_two_shake_the_bin() {
        let mut w = test_world(12);
        w.reset(0).unwrap();
        let first = empty_grasp(&mut w);
        assert_eq!(w.failed_streak(), 1);
        assert!(!w.shake_due());
        let second = empty_grasp(&mut w);
        let r = w.config().motion.retry.exclusion_radius;
        let d = ((first[0] - second[0]).powi(2) + (first[1] - second[1]).powi(2)).sqrt();
        assert!(d > r, "re-planned {d} m from the failed point");
        assert!(w.shake_due());
        let before = w.object_positions();
        let steps = w.shake().unwrap();
        assert!(steps > 0);
        assert_ne!(w.object_positions(), before, "the shake moved the pile");
        assert!(!w.shake_due());
        assert_eq!(w.failed_streak(), 0);
        assert_eq!(w.counts().source, 12, "the shake keeps the pile in its bin");
        assert_eq!(w.phase(), Phase::Parked);
    }

    #[test]
    fn a_relocation_withdraws_and_approaches_away_from_the_rejected_spot() {
        let mut w = test_world(12);
        w.reset(0).unwrap();
        let pg = PreGrasp::from_degrees(0.0, 40.0, 40.0);
        w.approach(&pg, None).unwrap();
        let first = w.last_plan().unwrap();
        w.close_to_stop(10).unwrap();
        let before = w.failed_streak();
        let (ticks, r) = w.relocate().unwrap();
        assert!(ticks > 0, "the fingers re-opened");
        assert_eq!(w.phase(), Phase::InPile, "back in the pile at the new aim");
        let second = w.last_plan().unwrap();
        let d = ((first[0] - second[0]).powi(2) + (first[1] - second[1]).powi(2)).sqrt();
        let ex = w.config().motion.retry.exclusion_radius;
        assert!(d > ex, "re-aimed {d} m from the rejected spot");
        let t = [r.target[0] - second[0], r.target[1] - second[1]];
        let jitter = w.config().motion.target_jitter * 2f32.sqrt();
        assert!(
            t[0].hypot(t[1]) <= jitter + 1e-6,
            "approached the new plan: {r:?}"
        );
        assert_eq!(
            w.failed_streak(),
            before,
            "a relocation is not an empty lift"
        );
        let c = w.counts();
        assert_eq!(
            (c.destination, c.spilled),
            (0, 0),
            "nothing left the source bin: {c:?}"
        );
        // Only a hand in the pile can relocate.
        w.lift().unwrap();
        assert!(w.relocate().is_err());
    }

    #[test]
    fn a_reset_forgets_the_failures() {
        let mut w = test_world(6);
        empty_grasp(&mut w);
        w.reset(1).unwrap();
        assert_eq!(w.failed_streak(), 0);
        assert_eq!(w.last_plan(), None);
    }

    #[test]
    fn strays_outside_both_bins_return_to_the_source_bin() {
        let mut w = test_world(4);
        let (s, d) = w.bins();
        let gap = 0.5 * (s.centre[0] + s.half[0] + d.centre[0] - d.half[0]);
        let b = w.objects[1].0;
        w.pw.bodies[b].set_translation(Vector::new(gap, 0.0, 0.02), true);
        assert_eq!(w.counts().spilled, 1);
        let (n, steps) = w.return_strays();
        assert_eq!(n, 1);
        assert!(steps > 0);
        let c = w.counts();
        assert_eq!((c.spilled, c.source), (0, 4), "{c:?}");
        assert_eq!(w.return_strays().0, 0);
    }
}
