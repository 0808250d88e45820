//! The stochastic flexing routine (SFR): a biased random walk of the three fingers from a
//! pre-grasp, as specified in docs/selection.md (the original routine of Chen et al. 2021 is not
//! public).
//!
//! Each control step, with the spread held at the pre-grasp value, every finger independently
//! flexes with probability `flex_probability` or extends, by a uniform random
//! `min_step_deg..max_step_deg` on its proximal joint. The step is emitted as
//! [`RoutineStep::Flex`], the Barrett coupled drive: the distal follows at 1/3 (a property of
//! the hand, not of the routine) until the TorqueSwitch breaks away, after which a closing command moves the distal alone; the
//! world clamps at the joint limits. The routine ends after `stall_steps` consecutive steps in
//! which no finger progressed (closed: see `trial::closing_progress`), or after `max_steps`
//! steps; the caller then lifts.
//!
//! Random draws per step are in a fixed order (for F1, F2, F3: one flex draw then one step
//! draw), so a trial is a pure function of its seed and the world's responses.

use crate::world::HandConfig;
use rand::Rng as _;
use serde::{Deserialize, Serialize};

use super::{GraspRoutine, Result, RoutineStep, SPREAD, invalid};
use mogt_mdp::seed::{Rng, rng_from_seed};

/// Parameters of the SFR.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SfrConfig {
    /// Probability that a finger flexes (closes) on a step, else it extends. Default 0.7.
    pub flex_probability: f64,
    /// Smallest proximal step, degrees. Default 1.
    pub min_step_deg: f64,
    /// Largest proximal step, degrees. Default 6.
    pub max_step_deg: f64,
    /// Consecutive steps with no finger progressing that end the routine. Default 3.
    pub stall_steps: usize,
    /// Most steps per trial. Default 60.
    pub max_steps: usize,
}

impl Default for SfrConfig {
    fn default() -> Self {
        Self {
            flex_probability: 0.7,
            min_step_deg: 1.0,
            max_step_deg: 6.0,
            stall_steps: 3,
            max_steps: 60,
        }
    }
}

impl SfrConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// A field outside its range, named as `sfr.<field>`.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.flex_probability) {
            return Err(invalid("sfr.flex_probability", "must be in [0, 1]"));
        }
        if !(self.min_step_deg.is_finite() && self.min_step_deg > 0.0) {
            return Err(invalid("sfr.min_step_deg", "must be > 0"));
        }
        if !(self.max_step_deg.is_finite() && self.max_step_deg >= self.min_step_deg) {
            return Err(invalid("sfr.max_step_deg", "must be >= min_step_deg"));
        }
        if self.stall_steps == 0 {
            return Err(invalid("sfr.stall_steps", "must be >= 1"));
        }
        if self.max_steps == 0 || self.max_steps > 100_000 {
            return Err(invalid("sfr.max_steps", "must be in 1..=100000"));
        }
        Ok(())
    }
}

/// One SFR run from a pre-grasp, driven tick by tick through [`GraspRoutine`].
#[derive(Debug, Clone)]
pub struct Sfr {
    config: SfrConfig,
    spread: f64,
    rng: Rng,
    steps: usize,
    stalled: usize,
}

impl Sfr {
    /// An SFR run from `pregrasp` (its spread is held) with its own random stream `seed`.
    ///
    /// # Errors
    /// An invalid `config`.
    pub fn new(config: SfrConfig, pregrasp: &HandConfig<f64>, seed: u64) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            spread: pregrasp[SPREAD],
            rng: rng_from_seed(seed),
            steps: 0,
            stalled: 0,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SfrConfig {
        &self.config
    }
}

impl Sfr {
    /// The signed proximal increments (radians) of the next step, drawn in the fixed order.
    fn draw(&mut self) -> [f64; 3] {
        let (lo, hi) = (
            self.config.min_step_deg.to_radians(),
            self.config.max_step_deg.to_radians(),
        );
        let mut d = [0.0; 3];
        for v in &mut d {
            let flex = self.rng.random::<f64>() < self.config.flex_probability;
            let u = self.rng.random::<f64>();
            *v = (lo + u * (hi - lo)) * if flex { 1.0 } else { -1.0 };
        }
        d
    }

    /// The spread the routine holds (the pre-grasp's), radians.
    #[must_use]
    pub fn spread(&self) -> f64 {
        self.spread
    }
}

impl GraspRoutine for Sfr {
    fn next_step(&mut self, _measured: &HandConfig<f64>, progressed: [bool; 3]) -> RoutineStep {
        if self.steps > 0 {
            if progressed.iter().any(|&p| p) {
                self.stalled = 0;
            } else {
                self.stalled += 1;
            }
        }
        if self.stalled >= self.config.stall_steps || self.steps >= self.config.max_steps {
            return RoutineStep::Done;
        }
        self.steps += 1;
        RoutineStep::Flex(self.draw())
    }

    fn steps(&self) -> usize {
        self.steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::PreGrasp;

    /// The flex increments the routine commands against a world stand-in.
    fn drive(sfr: &mut Sfr, progress: impl Fn(usize) -> [bool; 3]) -> Vec<[f64; 3]> {
        crate::grasp::drive_stub(sfr, progress, RoutineStep::flex)
    }

    #[test]
    fn free_fingers_run_max_steps() {
        let pre = PreGrasp::from_degrees(40.0, 45.0, 30.0).joints();
        let mut sfr = Sfr::new(SfrConfig::default(), &pre, 1).unwrap();
        assert_eq!(drive(&mut sfr, |_| [true; 3]).len(), 60);
        assert_eq!(sfr.steps(), 60);
        assert_eq!(sfr.spread(), pre[SPREAD]);
    }

    #[test]
    fn steps_are_in_range_and_biased_to_flex() {
        let pre = PreGrasp::from_degrees(0.0, 60.0, 60.0).joints();
        let mut sfr = Sfr::new(
            SfrConfig {
                max_steps: 20_000,
                ..SfrConfig::default()
            },
            &pre,
            2,
        )
        .unwrap();
        let steps = drive(&mut sfr, |_| [true; 3]);
        assert_eq!(steps.len(), 20_000);
        let mut flex = 0usize;
        let mut sum = 0.0;
        for d in steps.iter().flatten() {
            let deg = d.to_degrees();
            assert!((1.0 - 1e-9..=6.0 + 1e-9).contains(&deg.abs()), "{deg}");
            flex += usize::from(deg > 0.0);
            sum += deg.abs();
        }
        let n = 60_000.0;
        let p = flex as f64 / n;
        assert!((p - 0.7).abs() < 0.01, "flex fraction {p}");
        assert!((sum / n - 3.5).abs() < 0.05, "mean step {}", sum / n);
    }

    #[test]
    fn stops_after_three_stalled_steps() {
        let pre = PreGrasp::from_degrees(0.0, 60.0, 60.0).joints();
        let mut sfr = Sfr::new(SfrConfig::default(), &pre, 3).unwrap();
        // Commands 1-4 progressed; after commands 5, 6, 7 nothing moved -> done, no 8th.
        assert_eq!(drive(&mut sfr, |k| [k < 5; 3]).len(), 7);
        // One finger moving is progress.
        let mut sfr = Sfr::new(SfrConfig::default(), &pre, 3).unwrap();
        assert_eq!(drive(&mut sfr, |_| [false, false, true]).len(), 60);
    }

    #[test]
    fn same_seed_same_commands_other_seed_differs() {
        let pre = PreGrasp::from_degrees(0.0, 40.0, 40.0).joints();
        let run = |s| {
            drive(
                &mut Sfr::new(SfrConfig::default(), &pre, s).unwrap(),
                |_| [true; 3],
            )
        };
        assert_eq!(run(9), run(9));
        assert_ne!(run(9), run(10));
    }

    #[test]
    fn invalid_config_names_the_field() {
        let pre = HandConfig::<f64>::default();
        // (how the config is broken, the field the error must name)
        let bad: [(fn(&mut SfrConfig), &str); 2] = [
            (|c| c.flex_probability = 1.5, "sfr.flex_probability"),
            (|c| c.max_step_deg = 0.5, "sfr.max_step_deg"),
        ];
        for (break_it, field) in bad {
            let mut cfg = SfrConfig::default();
            break_it(&mut cfg);
            let e = Sfr::new(cfg, &pre, 0).unwrap_err();
            assert!(e.to_string().contains(field), "{e}");
        }
    }
}
