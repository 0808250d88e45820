//! The finger flexion synergy: the joint path from a pre-grasp to its selected end-grasp,
//! executed tick by tick.
//!
//! The path is the straight line in joint space from the pre-grasp to the goal, walked at most
//! `max_step_deg` per tick on the joint that moves most (so all joints arrive together). The
//! goal is the end-grasp (with `closing_only`, no finger joint aims below its pre-grasp value).
//! After the last waypoint the routine holds: it keeps commanding the goal, or `squeeze_deg`
//! past it on every finger joint (closing), for at least `hold_steps` ticks and then until no
//! finger has progressed (closed) for `stall_steps` ticks, at most `max_hold_steps` ticks. The
//! world keeps the palm pressing and stops blocked links (proximal breakaway, distal stop force)
//! meanwhile, so the hand ends, like the SFR, in a stalled grasp that has had time to settle.
//! Stalls do not end the path itself: an end-grasp often has less proximal flexion than its
//! pre-grasp, and opening towards it is not "progress" (closing) but is the synergy's motion.
//! Measured choices (docs/selection.md, "Synergy replay"): lifting 1-3 ticks after arriving
//! held far less than the SFR; the 10-tick hold brings it to the SFR's level; `closing_only`
//! did not help. The 10-degree squeeze leaves what the hand holds as it was (within noise) but
//! lets the hand *feel* it: the fingers reach the end-grasp whatever lies inside, and holding it
//! they barely press what they caged, so the `two` estimator could not tell 2 from 1 or 3;
//! pressing past it pushes the spheres onto the palm and finger pads (docs/estimators.md,
//! "The squeeze").

use crate::world::HandConfig;
use serde::{Deserialize, Serialize};

use super::{DISTAL, GraspRoutine, PROXIMAL, Result, RoutineStep, clamp_to_limits, invalid};
use crate::world::HandSpec;

/// Parameters of the synergy routine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SynergyConfig {
    /// Largest joint change per tick along the path, degrees. Default 3.5 (the SFR's mean step).
    pub max_step_deg: f64,
    /// Fewest ticks the hold target is kept after the path (motors on, palm pressing: the SFR's
    /// trials last 12-45 steps, and lifting 3 ticks after arriving holds far less). Default 10.
    pub hold_steps: usize,
    /// After `hold_steps`, the hold ends once no finger has progressed (closed) for this many
    /// consecutive ticks. Default 3.
    pub stall_steps: usize,
    /// Most hold ticks in all (a finger still closing keeps the hold going until then).
    /// Default 60.
    pub max_hold_steps: usize,
    /// How far past the goal every finger joint is commanded in the hold (closing), degrees; 0
    /// holds the goal itself. Default 10 (the fingers press what they hold onto the taxels, so
    /// touch tells the count; the count held is unchanged within noise, docs/estimators.md).
    pub squeeze_deg: f64,
    /// Whether finger joints never aim below their pre-grasp value (goal = max(pre, end) per
    /// finger joint). Default false (measured far worse: the end-grasp's opened proximal links
    /// are part of what holds).
    pub closing_only: bool,
}

impl Default for SynergyConfig {
    fn default() -> Self {
        Self {
            max_step_deg: 3.5,
            hold_steps: 10,
            stall_steps: 3,
            max_hold_steps: 60,
            squeeze_deg: 10.0,
            closing_only: false,
        }
    }
}

impl SynergyConfig {
    /// The first version's timing: the end-grasp held at most 3 ticks after the path (it holds
    /// far fewer objects than the SFR, docs/selection.md).
    #[must_use]
    pub fn short_hold() -> Self {
        Self {
            hold_steps: 0,
            max_hold_steps: 3,
            squeeze_deg: 0.0,
            ..Self::default()
        }
    }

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
        if self.max_hold_steps > 100_000 {
            return Err(invalid("synergy.max_hold_steps", "must be <= 100000"));
        }
        if self.hold_steps > self.max_hold_steps {
            return Err(invalid("synergy.hold_steps", "must be <= max_hold_steps"));
        }
        if !(self.squeeze_deg.is_finite() && (0.0..=180.0).contains(&self.squeeze_deg)) {
            return Err(invalid("synergy.squeeze_deg", "must be in [0, 180]"));
        }
        Ok(())
    }
}

/// A synergy run from `pre` to `end`, driven through [`GraspRoutine`].
#[derive(Debug, Clone)]
pub struct Synergy {
    config: SynergyConfig,
    pre: HandConfig<f64>,
    end: HandConfig<f64>,
    goal: HandConfig<f64>,
    squeeze: HandConfig<f64>,
    waypoints: usize,
    steps: usize,
    stalled: usize,
}

impl Synergy {
    /// A synergy from `pre` to `end` (radians; both are clamped to `hand`'s joint limits).
    ///
    /// # Errors
    /// An invalid config or a non-finite joint value.
    pub fn new(
        config: SynergyConfig,
        pre: &HandConfig<f64>,
        end: &HandConfig<f64>,
        hand: &HandSpec,
    ) -> Result<Self> {
        config.validate()?;
        if pre.iter().chain(end.iter()).any(|v| !v.is_finite()) {
            return Err(invalid("synergy.joints", "joint values must be finite"));
        }
        let (pre, end) = (clamp_to_limits(*pre, hand), clamp_to_limits(*end, hand));
        let mut goal = end;
        if config.closing_only {
            for j in PROXIMAL..DISTAL + 3 {
                goal[j] = goal[j].max(pre[j]);
            }
        }
        let mut squeeze = goal;
        for j in PROXIMAL..DISTAL + 3 {
            squeeze[j] += config.squeeze_deg.to_radians();
        }
        let squeeze = clamp_to_limits(squeeze, hand);
        let span = pre
            .zip_map(&goal, |a, b| (b - a).abs())
            .iter()
            .fold(0.0, f64::max);
        let waypoints = ((span / config.max_step_deg.to_radians()).ceil() as usize).max(1);
        Ok(Self {
            config,
            pre,
            end,
            goal,
            squeeze,
            waypoints,
            steps: 0,
            stalled: 0,
        })
    }

    /// The joint target of waypoint `k` (1-based; `k >= waypoints` gives the goal).
    #[must_use]
    pub fn waypoint(&self, k: usize) -> HandConfig<f64> {
        let t = (k as f64 / self.waypoints as f64).min(1.0);
        self.pre.zip_map(&self.goal, |a, b| a + (b - a) * t)
    }

    /// Number of ticks to reach the goal (before the squeeze).
    #[must_use]
    pub fn waypoints(&self) -> usize {
        self.waypoints
    }

    /// The end-grasp, radians.
    #[must_use]
    pub fn end(&self) -> &HandConfig<f64> {
        &self.end
    }

    /// The end of the path: the end-grasp, raised to the pre-grasp per finger joint under
    /// `closing_only`, radians.
    #[must_use]
    pub fn goal(&self) -> &HandConfig<f64> {
        &self.goal
    }

    /// The target held after the path: the goal plus `squeeze_deg` on every finger joint,
    /// clamped to the limits, radians.
    #[must_use]
    pub fn squeeze_target(&self) -> &HandConfig<f64> {
        &self.squeeze
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SynergyConfig {
        &self.config
    }
}

impl GraspRoutine for Synergy {
    fn next_step(&mut self, _measured: &HandConfig<f64>, progressed: [bool; 3]) -> RoutineStep {
        // Stalls count only in the hold (module doc).
        if self.steps > self.waypoints {
            if progressed.iter().any(|&p| p) {
                self.stalled = 0;
            } else {
                self.stalled += 1;
            }
        }
        let held = self.steps.saturating_sub(self.waypoints);
        if (held >= self.config.hold_steps && self.stalled >= self.config.stall_steps)
            || held >= self.config.max_hold_steps
        {
            return RoutineStep::Done;
        }
        self.steps += 1;
        if self.steps <= self.waypoints {
            RoutineStep::Command(self.waypoint(self.steps))
        } else {
            RoutineStep::Command(self.squeeze)
        }
    }

    fn steps(&self) -> usize {
        self.steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::PreGrasp;

    /// The joint targets the synergy commands against a world stand-in.
    fn drive(s: &mut Synergy, progress: impl Fn(usize) -> [bool; 3]) -> Vec<HandConfig<f64>> {
        crate::grasp::drive_stub(s, progress, RoutineStep::command)
    }

    fn close(a: &HandConfig<f64>, b: &HandConfig<f64>) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    /// The joints of pre-grasp (0, f12, f3) degrees.
    fn joints(f12: f64, f3: f64) -> HandConfig<f64> {
        PreGrasp::from_degrees(0.0, f12, f3).joints()
    }

    /// The default hand with its proximal joints limited to `deg`.
    fn hand_with_proximal_max(deg: f32) -> HandSpec {
        HandSpec {
            proximal_max_deg: deg,
            ..HandSpec::default()
        }
    }

    /// The synergy from `pre` to `end` on the default hand.
    fn synergy(cfg: SynergyConfig, pre: &HandConfig<f64>, end: &HandConfig<f64>) -> Synergy {
        Synergy::new(cfg, pre, end, &HandSpec::default()).unwrap()
    }

    #[test]
    fn walks_the_straight_path_then_holds_the_end_grasp() {
        let pre = PreGrasp::from_degrees(20.0, 40.0, 30.0).joints();
        let mut end = pre;
        end[1] += 35f64.to_radians();
        end[3] += 14f64.to_radians();
        end[5] -= 7f64.to_radians();
        let cfg = SynergyConfig::default();
        let mut s = synergy(cfg, &pre, &end);
        assert_eq!(s.waypoints(), 10);
        // Fingers stop closing at once: the path still runs whole, then the minimum hold.
        let cmds = drive(&mut s, |_| [false; 3]);
        assert_eq!(cmds.len(), 10 + cfg.hold_steps);
        assert!(((cmds[0][1] - pre[1]).to_degrees() - 3.5).abs() < 1e-9);
        assert!(((cmds[0][3] - pre[3]).to_degrees() - 1.4).abs() < 1e-9);
        assert!(
            ((cmds[0][5] - pre[5]).to_degrees() + 0.7).abs() < 1e-9,
            "opens too"
        );
        assert!(close(&cmds[9], &end), "the path ends at the end-grasp");
        // The hold presses the default 10 degrees past it on every finger joint.
        let squeeze = *s.squeeze_target();
        for j in PROXIMAL..DISTAL + 3 {
            assert!(
                ((squeeze[j] - end[j]).to_degrees() - 10.0).abs() < 1e-9,
                "joint {j}"
            );
        }
        assert_eq!(squeeze[0], end[0], "the spread is not squeezed");
        for c in &cmds[10..] {
            assert!(close(c, &squeeze), "{c:?}");
        }
    }

    #[test]
    fn keeps_pushing_while_a_finger_still_closes() {
        let pre = joints(40.0, 40.0);
        let end = joints(60.0, 60.0);
        let cfg = SynergyConfig {
            squeeze_deg: 20.0,
            ..SynergyConfig::default()
        };
        let mut s = synergy(cfg, &pre, &end);
        let w = s.waypoints();
        // F3 keeps closing until command w + 25, then nothing moves.
        let cmds = drive(&mut s, |k| [false, false, k <= w + 25]);
        assert_eq!(cmds.len(), w + 25 + cfg.stall_steps);
        let target = s.squeeze_target();
        for j in PROXIMAL..DISTAL + 3 {
            assert!(target[j] > end[j], "joint {j} pushed past the end-grasp");
        }
        assert!((target[1] - end[1] - 20f64.to_radians()).abs() < 1e-12);
        assert!(target[DISTAL] <= 48f64.to_radians() + 1e-12);
        assert!(cmds[w..].iter().all(|c| close(c, target)));
        // A finger that never stops: the hold is capped.
        let mut s = synergy(cfg, &pre, &end);
        assert_eq!(drive(&mut s, |_| [true; 3]).len(), w + cfg.max_hold_steps);
    }

    #[test]
    fn closing_only_never_aims_below_the_pre_grasp() {
        let pre = joints(70.0, 60.0);
        let end = joints(60.0, 80.0);
        let cfg = SynergyConfig {
            closing_only: true,
            ..SynergyConfig::default()
        };
        let s = synergy(cfg, &pre, &end);
        assert!((s.goal()[1] - pre[1]).abs() < 1e-12);
        assert!((s.goal()[3] - end[3]).abs() < 1e-12);
        for k in 1..=s.waypoints() {
            let q = s.waypoint(k);
            assert!(q[1] >= pre[1] - 1e-12 && q[4] >= pre[4] - 1e-12);
        }
        let plain = synergy(SynergyConfig::default(), &pre, &end);
        assert!(close(plain.goal(), plain.end()));
    }

    #[test]
    fn rejects_bad_input() {
        let pre = HandConfig::<f64>::default();
        let mut end = HandConfig::<f64>::default();
        end[2] = f64::NAN;
        assert!(Synergy::new(SynergyConfig::default(), &pre, &end, &HandSpec::default()).is_err());
        // (how the config is broken, the field the error must name)
        let bad: [(fn(&mut SynergyConfig), &str); 4] = [
            (|c| c.max_step_deg = 0.0, "synergy.max_step_deg"),
            (|c| c.squeeze_deg = -1.0, "synergy.squeeze_deg"),
            (|c| c.hold_steps = 61, "synergy.hold_steps"),
            (|c| c.stall_steps = 0, "synergy.stall_steps"),
        ];
        for (break_it, field) in bad {
            let mut cfg = SynergyConfig::default();
            break_it(&mut cfg);
            let e = Synergy::new(cfg, &pre, &pre, &HandSpec::default())
                .unwrap_err()
                .to_string();
            assert!(e.contains(field), "{e}");
        }
    }

    #[test]
    fn old_grasp_files_parse_with_the_new_defaults() {
        let c: SynergyConfig =
            serde_json::from_str(r#"{"max_step_deg": 3.5, "hold_steps": 3, "stall_steps": 3}"#)
                .unwrap();
        assert_eq!(c.hold_steps, 3);
        assert_eq!(c.max_hold_steps, SynergyConfig::default().max_hold_steps);
        assert!(serde_json::from_str::<SynergyConfig>(r#"{"hold": 3}"#).is_err());
    }

    #[test]
    fn clamps_to_the_hand_spec_limits_not_the_barrett_defaults() {
        let pre = joints(40.0, 40.0);
        let end = joints(120.0, 120.0);
        let narrow = hand_with_proximal_max(90.0);
        let cfg = SynergyConfig::default();
        let s = Synergy::new(cfg, &pre, &end, &narrow).unwrap();
        assert_eq!(s.end()[PROXIMAL], 90f64.to_radians());
        let wide = synergy(cfg, &pre, &end);
        assert_eq!(wide.end()[PROXIMAL], 120f64.to_radians());
        // The default spec clamps at exactly the f64 radians of its degrees.
        let past = joints(150.0, 150.0);
        let c = clamp_to_limits(past, &HandSpec::default());
        assert_eq!(c[PROXIMAL], 140f64.to_radians());
    }
}
