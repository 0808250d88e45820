//! The drive: control ticks of free joint targets or the Barrett coupled flex, with the
//! TorqueSwitch breakaway, distal stop and floor rules; close-to-stop and re-open.

use super::super::config::Domain;
use super::super::hand::{HandConfig, NUM_FINGERS};
use super::{CloseReport, GraspWorld, Phase, TickReport, gauss};
use crate::error::{Error, Result};

/// What a control tick drives towards.
#[derive(Debug, Clone, Copy)]
pub(super) enum Drive {
    /// Free joint targets, rad.
    Targets(HandConfig),
    /// Per-finger coupled-motor increments, rad.
    Flex([f32; 3]),
}

impl GraspWorld {
    pub(super) fn require(&self, phase: Phase, what: &str) -> Result<()> {
        if self.trial.phase == phase {
            Ok(())
        } else {
            Err(Error::InvalidPhase(format!(
                "{what} needs phase {phase:?}, phase is {:?}",
                self.trial.phase
            )))
        }
    }

    pub(super) fn actuation_scale(&mut self) -> f32 {
        if self.cfg.domain == Domain::Real {
            (1.0 + self.cfg.real.actuation_noise * gauss(&mut self.trial.rng)).max(0.0)
        } else {
            1.0
        }
    }

    /// One control tick towards a free 7-joint target (clamped to the limits): every joint
    /// moves towards its target at its maximum speed for `steps_per_tick` physics steps. A
    /// proximal link whose contact force exceeds `breakaway_force` breaks away and no longer
    /// closes (until it is commanded to open); a distal link stops closing above
    /// `distal_stop_force`; no link closes into the bin floor.
    pub fn command_joints(&mut self, target: &HandConfig) -> Result<TickReport> {
        self.require(Phase::InPile, "command_joints")?;
        if !target.to_array().iter().all(|v| v.is_finite()) {
            return Err(Error::config("target", "joint targets must be finite"));
        }
        let target = target.clamped(&self.limits);
        Ok(self.tick(Drive::Targets(target)))
    }

    /// One control tick of the Barrett coupled drive: each finger's motor is commanded by
    /// `proximal_delta[k]` rad (positive closes). Before breakaway the proximal moves by it and
    /// the distal by a third of it; after breakaway a closing command moves the distal alone
    /// (at most `distal_speed`); an opening command opens both (coupled) and clears the
    /// breakaway. Increments beyond `proximal_speed * tick` are cut. Spread is held.
    pub fn command_flex(&mut self, proximal_delta: [f32; 3]) -> Result<TickReport> {
        self.require(Phase::InPile, "command_flex")?;
        if !proximal_delta.iter().all(|v| v.is_finite()) {
            return Err(Error::config("proximal_delta", "must be finite"));
        }
        Ok(self.tick(Drive::Flex(proximal_delta)))
    }

    /// Closes all fingers at full speed until no joint moves for `motion.stall_ticks` ticks or
    /// `max_ticks` ticks pass.
    pub fn close_to_stop(&mut self, max_ticks: u32) -> Result<CloseReport> {
        self.require(Phase::InPile, "close_to_stop")?;
        let full = self.cfg.hand.proximal_speed * self.dt * self.cfg.physics.steps_per_tick as f32;
        let mut stall = 0;
        let mut ticks = 0;
        while ticks < max_ticks {
            let r = self.tick(Drive::Flex([full; 3]));
            ticks += 1;
            if r.stalled {
                stall += 1;
                if stall >= self.cfg.motion.stall_ticks {
                    break;
                }
            } else {
                stall = 0;
            }
        }
        Ok(CloseReport {
            ticks,
            final_config: self.trial.qm,
        })
    }

    pub(super) fn tick(&mut self, drive: Drive) -> TickReport {
        // Scalars copied out of the config: the loop below calls `&mut self` methods.
        let spec = &self.cfg.hand;
        let (breakaway, distal_stop) = (spec.breakaway_force, spec.distal_stop_force);
        let vp = spec.proximal_speed * self.dt;
        let vd = spec.distal_speed * self.dt;
        let vs = spec.spread_speed * self.dt;
        let n = self.cfg.physics.steps_per_tick;
        let start = self.trial.q;
        let mut remaining = match drive {
            Drive::Flex(d) => d.map(|v| v.clamp(-vp * n as f32, vp * n as f32)),
            Drive::Targets(_) => [0.0; 3],
        };
        let scale = [
            self.actuation_scale(),
            self.actuation_scale(),
            self.actuation_scale(),
        ];
        let floor = self.cfg.motion.floor_clearance;
        let m = &self.cfg.motion;
        let (press, press_force, descend, min_palm) = (
            m.press_while_closing && self.trial.phase == Phase::InPile,
            m.press_force,
            m.descend_speed,
            m.min_palm_height,
        );
        for _ in 0..n {
            let mut q = self.trial.q;
            let f = self.trial.forces;
            if let Drive::Targets(t) = drive {
                q.spread += (t.spread - q.spread).clamp(-vs, vs);
            }
            for k in 0..NUM_FINGERS {
                let (mut dp, mut dd);
                match drive {
                    Drive::Targets(t) => {
                        dp = (t.proximal[k] - q.proximal[k]).clamp(-vp, vp);
                        dd = (t.distal[k] - q.distal[k]).clamp(-vd, vd);
                        if dp > 0.0 && (self.trial.broke[k] || f.proximal[k] > breakaway) {
                            self.trial.broke[k] = true;
                            dp = 0.0;
                        }
                        if dp < 0.0 {
                            self.trial.broke[k] = false;
                        }
                        if dd > 0.0 && f.distal[k] > distal_stop {
                            dd = 0.0;
                        }
                    }
                    Drive::Flex(_) => {
                        let s = remaining[k].clamp(-vp, vp);
                        remaining[k] -= s;
                        if s > 0.0 {
                            if !self.trial.broke[k] && f.proximal[k] > breakaway {
                                self.trial.broke[k] = true;
                            }
                            let distal_free = f.distal[k] <= distal_stop;
                            if self.trial.broke[k] {
                                dp = 0.0;
                                dd = if distal_free { s.min(vd) } else { 0.0 };
                            } else {
                                dp = s;
                                dd = if distal_free { s / 3.0 } else { 0.0 };
                            }
                        } else if s < 0.0 {
                            self.trial.broke[k] = false;
                            dp = s;
                            dd = s / 3.0;
                        } else {
                            dp = 0.0;
                            dd = 0.0;
                        }
                    }
                }
                dp *= scale[k];
                dd *= scale[k];
                let mut cand = q;
                cand.proximal[k] = (q.proximal[k] + dp).clamp(0.0, self.limits.proximal_max);
                cand.distal[k] = (q.distal[k] + dd).clamp(0.0, self.limits.distal_max);
                let closing = dp > 0.0 || dd > 0.0;
                if closing && self.finger_lowest_z(&cand, k) < floor {
                    // Closing would drive the link into the bin floor: hold this finger.
                    if self.finger_lowest_z(&q, k) >= floor || dp <= 0.0 {
                        continue;
                    }
                }
                q = cand;
            }
            let mut pose = self.trial.hand_pose;
            if press && f.palm < press_force {
                let low = self.lowest_hand_z(&q);
                let dz = (descend * self.dt)
                    .min(low - floor)
                    .min(pose.translation.z - min_palm)
                    .max(0.0);
                pose.translation.z -= dz;
            }
            let q = self.lead_clamped(q);
            self.step_to(q, pose);
        }
        self.update_sensors();
        let progress: [f32; 3] = std::array::from_fn(|k| {
            (self.trial.q.proximal[k] - start.proximal[k]).abs()
                + (self.trial.q.distal[k] - start.distal[k]).abs()
        });
        let stalled =
            progress.iter().all(|p| *p < 1e-6) && (self.trial.q.spread - start.spread).abs() < 1e-6;
        TickReport {
            progress,
            broke_away: self.trial.broke,
            proximal_force: self.trial.forces.proximal,
            distal_force: self.trial.forces.distal,
            palm_force: self.trial.forces.palm,
            stalled,
        }
    }

    /// Re-grasp: opens the fingers back to the trial's pre-grasp in place (no lift), clearing
    /// the breakaway; returns the ticks taken.
    pub fn reopen(&mut self) -> Result<u32> {
        self.require(Phase::InPile, "reopen")?;
        let target = self.trial.pregrasp;
        let mut ticks = 0;
        self.trial.broke = [false; 3];
        while ticks < 200 {
            let r = self.tick(Drive::Targets(target));
            ticks += 1;
            let diff = self
                .trial
                .q
                .to_array()
                .iter()
                .zip(target.to_array())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
            if diff < 1e-5 || r.stalled {
                break;
            }
        }
        self.trial.broke = [false; 3];
        Ok(ticks)
    }

    /// The motors stay on while the hand moves: one physics step of the coupled closing drive
    /// at full speed under the breakaway and distal stop rules (no floor check: the hand is
    /// leaving the bin).
    pub(super) fn squeeze_q(&mut self) -> HandConfig {
        let spec = &self.cfg.hand;
        let vp = spec.proximal_speed * self.dt;
        let vd = spec.distal_speed * self.dt;
        let f = self.trial.forces;
        let mut q = self.trial.q;
        for k in 0..NUM_FINGERS {
            if !self.trial.broke[k] && f.proximal[k] > spec.breakaway_force {
                self.trial.broke[k] = true;
            }
            let distal_free = f.distal[k] <= spec.distal_stop_force;
            let (dp, dd) = if self.trial.broke[k] {
                (0.0, if distal_free { vd.min(vp) } else { 0.0 })
            } else {
                (vp, if distal_free { vp / 3.0 } else { 0.0 })
            };
            q.proximal[k] = (q.proximal[k] + dp).min(self.limits.proximal_max);
            q.distal[k] = (q.distal[k] + dd).min(self.limits.distal_max);
        }
        self.lead_clamped(q)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_world;
    use crate::error::Error;
    use crate::grasp::PreGrasp;
    use crate::world::HandConfig;

    fn in_empty_corner() -> super::GraspWorld {
        let mut w = test_world(1);
        let b = w.object_positions()[0];
        let xy = [-b[0].signum() * 0.1, -b[1].signum() * 0.1];
        w.approach_pose(&PreGrasp::from_degrees(0.0, 20.0, 20.0), xy, 0.0)
            .unwrap();
        w
    }

    #[test]
    fn the_coupled_drive_moves_the_distal_by_a_third() {
        let mut w = in_empty_corner();
        let q0 = w.hand_config();
        let r = w.command_flex([0.03, 0.0, -0.03]).unwrap();
        let q1 = w.hand_config();
        assert!(
            (q1.proximal[0] - q0.proximal[0] - 0.03).abs() < 1e-5,
            "{q1:?}"
        );
        assert!((q1.distal[0] - q0.distal[0] - 0.01).abs() < 1e-5, "{q1:?}");
        assert_eq!(q1.proximal[1], q0.proximal[1]);
        assert!(q1.proximal[2] < q0.proximal[2]);
        assert!(!r.stalled && r.progress[0] > 0.0 && r.progress[1] == 0.0);
        assert_eq!(r.broke_away, [false; 3]);
    }

    #[test]
    fn joint_targets_are_clamped_to_the_limits() {
        let mut w = in_empty_corner();
        let far = HandConfig {
            spread: 10.0,
            proximal: [10.0; 3],
            distal: [10.0; 3],
        };
        for _ in 0..200 {
            w.command_joints(&far).unwrap();
        }
        assert!(w.hand_config().within(w.limits()), "{:?}", w.hand_config());
        let e = w.command_flex([f32::NAN, 0.0, 0.0]).unwrap_err();
        assert!(matches!(e, Error::InvalidConfig { .. }), "{e}");
    }

    #[test]
    fn reopen_returns_to_the_pregrasp() {
        let mut w = in_empty_corner();
        let pre = w.hand_config();
        w.close_to_stop(5).unwrap();
        assert_ne!(w.hand_config(), pre);
        w.reopen().unwrap();
        let back = w.hand_config().to_array();
        for (a, b) in back.iter().zip(pre.to_array()) {
            assert!((a - b).abs() < 1e-4, "{back:?} vs {pre:?}");
        }
        assert_eq!(w.broke_away(), [false; 3]);
    }
}
