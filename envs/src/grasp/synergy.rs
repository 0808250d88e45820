//! The finger flexion synergy: the joint path from a pre-grasp to its selected end-grasp,
//! executed tick by tick.
//!
//! The path is the straight line in joint space, walked at most `max_step_deg` per tick on the
//! joint that moves most (so all joints arrive together); after the last waypoint the target is
//! held for `hold_steps` ticks so blocked fingers can finish their breakaway. The routine also
//! ends early after `stall_steps` consecutive ticks with no finger progressing.

use serde::{Deserialize, Serialize};

use super::{GraspRoutine, JointVector, Result, RoutineStep, clamp_to_limits, invalid};

/// Parameters of the synergy routine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SynergyConfig {
    /// Largest joint change per tick, degrees. Default 3.5 (the SFR's mean step).
    pub max_step_deg: f64,
    /// Ticks the end-grasp target is held after reaching it. Default 3.
    pub hold_steps: usize,
    /// Consecutive ticks with no finger progressing that end the routine early. Default 3.
    pub stall_steps: usize,
}

impl Default for SynergyConfig {
    fn default() -> Self {
        Self {
            max_step_deg: 3.5,
            hold_steps: 3,
            stall_steps: 3,
        }
    }
}

impl SynergyConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// A field outside its range, named as `synergy.<field>`.
    pub fn validate(&self) -> Result<()> {
        if !(self.max_step_deg.is_finite() && self.max_step_deg > 0.0) {
            return Err(invalid("synergy.max_step_deg", "must be > 0"));
        }
        if self.stall_steps == 0 {
            return Err(invalid("synergy.stall_steps", "must be >= 1"));
        }
        Ok(())
    }
}

/// A synergy run from `pre` to `end`, driven through [`GraspRoutine`].
#[derive(Debug, Clone)]
pub struct Synergy {
    config: SynergyConfig,
    pre: JointVector,
    end: JointVector,
    waypoints: usize,
    steps: usize,
    stalled: usize,
}

impl Synergy {
    /// A synergy from `pre` to `end` (radians; both are clamped to the joint limits).
    ///
    /// # Errors
    /// An invalid config or a non-finite joint value.
    pub fn new(config: SynergyConfig, pre: &JointVector, end: &JointVector) -> Result<Self> {
        config.validate()?;
        if pre.iter().chain(end.iter()).any(|v| !v.is_finite()) {
            return Err(invalid("synergy.joints", "joint values must be finite"));
        }
        let (pre, end) = (clamp_to_limits(*pre), clamp_to_limits(*end));
        let span = pre
            .iter()
            .zip(&end)
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        let waypoints = ((span / config.max_step_deg.to_radians()).ceil() as usize).max(1);
        Ok(Self {
            config,
            pre,
            end,
            waypoints,
            steps: 0,
            stalled: 0,
        })
    }

    /// The joint target of waypoint `k` (1-based; `k >= waypoints` gives the end-grasp).
    #[must_use]
    pub fn waypoint(&self, k: usize) -> JointVector {
        let t = (k as f64 / self.waypoints as f64).min(1.0);
        let mut q = self.pre;
        for (qi, (a, b)) in q.iter_mut().zip(self.pre.iter().zip(&self.end)) {
            *qi = a + (b - a) * t;
        }
        q
    }

    /// Number of ticks to reach the end-grasp (before the hold).
    #[must_use]
    pub fn waypoints(&self) -> usize {
        self.waypoints
    }

    /// The end-grasp, radians.
    #[must_use]
    pub fn end(&self) -> &JointVector {
        &self.end
    }
}

impl GraspRoutine for Synergy {
    fn next_step(&mut self, _measured: &JointVector, progressed: [bool; 3]) -> RoutineStep {
        if self.steps > 0 {
            if progressed.iter().any(|&p| p) {
                self.stalled = 0;
            } else {
                self.stalled += 1;
            }
        }
        if self.stalled >= self.config.stall_steps
            || self.steps >= self.waypoints + self.config.hold_steps
        {
            return RoutineStep::Done;
        }
        self.steps += 1;
        RoutineStep::Command(self.waypoint(self.steps))
    }

    fn steps(&self) -> usize {
        self.steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::PreGrasp;

    #[test]
    fn walks_the_straight_path_and_arrives() {
        let pre = PreGrasp::from_degrees(20.0, 40.0, 30.0).joints();
        let mut end = pre;
        end[1] += 35f64.to_radians();
        end[3] += 14f64.to_radians();
        let mut s = Synergy::new(SynergyConfig::default(), &pre, &end).unwrap();
        assert_eq!(s.waypoints(), 10);
        let mut cmds = Vec::new();
        while let RoutineStep::Command(t) = s.next_step(&pre, [true; 3]) {
            cmds.push(t);
        }
        assert_eq!(cmds.len(), 13);
        let first = cmds[0];
        assert!(((first[1] - pre[1]).to_degrees() - 3.5).abs() < 1e-9);
        assert!(((first[3] - pre[3]).to_degrees() - 1.4).abs() < 1e-9);
        for c in &cmds[9..] {
            assert!(c.iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-12));
        }
    }

    #[test]
    fn ends_early_when_all_fingers_are_blocked() {
        let pre = PreGrasp::from_degrees(0.0, 30.0, 30.0).joints();
        let end = PreGrasp::from_degrees(0.0, 120.0, 120.0).joints();
        let mut s = Synergy::new(SynergyConfig::default(), &pre, &end).unwrap();
        let mut n = 0;
        while let RoutineStep::Command(_) = s.next_step(&pre, [n <= 2; 3]) {
            n += 1;
        }
        // Progress reported after commands 1 and 2 only; ticks 3, 4, 5 stall.
        assert_eq!(n, 5);
        assert!(n < s.waypoints());
    }

    #[test]
    fn rejects_bad_input() {
        let pre = [0.0; 7];
        let mut end = [0.0; 7];
        end[2] = f64::NAN;
        assert!(Synergy::new(SynergyConfig::default(), &pre, &end).is_err());
        let cfg = SynergyConfig {
            max_step_deg: 0.0,
            ..SynergyConfig::default()
        };
        assert!(
            Synergy::new(cfg, &pre, &pre)
                .unwrap_err()
                .to_string()
                .contains("synergy.max_step_deg")
        );
    }
}
