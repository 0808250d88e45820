//! The stochastic flexing routine (SFR): a biased random walk of the three fingers from a
//! pre-grasp, as defined in issue 4 (the original routine of Chen et al. 2021 is not public).
//!
//! Each control step, with the spread held at the pre-grasp value, every finger independently
//! flexes with probability `flex_probability` or extends, by a uniform random
//! `min_step_deg..max_step_deg` on its proximal joint (clamped to the joint limits); its distal
//! target moves by `distal_ratio` of that (the world's breakaway rule then stops the proximal on
//! contact while the distal keeps closing). The routine ends after `stall_steps` consecutive
//! steps in which no finger progressed, or after `max_steps` steps; the caller then lifts.
//!
//! Random draws per step are in a fixed order (for F1, F2, F3: one flex draw then one step
//! draw), so a trial is a pure function of its seed and the world's responses.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use super::{
    DISTAL, DISTAL_LIMIT_DEG, GraspRoutine, JointVector, PROXIMAL, PROXIMAL_LIMIT_DEG, Result,
    RoutineStep, SPREAD, invalid,
};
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
    /// Distal target step as a fraction of the proximal step. Default 1/3.
    pub distal_ratio: f64,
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
            distal_ratio: super::DISTAL_RATIO,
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
        if !(self.distal_ratio.is_finite() && self.distal_ratio >= 0.0) {
            return Err(invalid("sfr.distal_ratio", "must be >= 0"));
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
    limits: [(f64, f64); 2],
}

impl Sfr {
    /// An SFR run from `pregrasp` (its spread is held) with its own random stream `seed`.
    ///
    /// # Errors
    /// An invalid `config`.
    pub fn new(config: SfrConfig, pregrasp: &JointVector, seed: u64) -> Result<Self> {
        config.validate()?;
        let r = |(lo, hi): (f64, f64)| (f64::to_radians(lo), f64::to_radians(hi));
        Ok(Self {
            config,
            spread: pregrasp[SPREAD],
            rng: rng_from_seed(seed),
            steps: 0,
            stalled: 0,
            limits: [r(PROXIMAL_LIMIT_DEG), r(DISTAL_LIMIT_DEG)],
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SfrConfig {
        &self.config
    }
}

impl GraspRoutine for Sfr {
    fn next_step(&mut self, measured: &JointVector, progressed: [bool; 3]) -> RoutineStep {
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
        let mut target = *measured;
        target[SPREAD] = self.spread;
        let (lo, hi) = (self.config.min_step_deg.to_radians(), self.config.max_step_deg.to_radians());
        for f in 0..3 {
            let flex = self.rng.random::<f64>() < self.config.flex_probability;
            let u = self.rng.random::<f64>();
            let step = (lo + u * (hi - lo)) * if flex { 1.0 } else { -1.0 };
            let (plo, phi) = self.limits[0];
            let (dlo, dhi) = self.limits[1];
            target[PROXIMAL + f] = (measured[PROXIMAL + f] + step).clamp(plo, phi);
            target[DISTAL + f] = (measured[DISTAL + f] + step * self.config.distal_ratio).clamp(dlo, dhi);
        }
        self.steps += 1;
        RoutineStep::Command(target)
    }

    fn steps(&self) -> usize {
        self.steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::PreGrasp;

    fn drive(sfr: &mut Sfr, start: JointVector, progress: impl Fn(usize) -> [bool; 3]) -> Vec<JointVector> {
        let mut q = start;
        let mut out = Vec::new();
        let mut p = [true; 3];
        while let RoutineStep::Command(t) = sfr.next_step(&q, p) {
            out.push(t);
            p = progress(out.len());
            if p.iter().any(|&x| x) {
                q = t;
            }
        }
        out
    }

    #[test]
    fn free_fingers_run_max_steps_and_hold_the_spread() {
        let pre = PreGrasp::from_degrees(40.0, 45.0, 30.0).joints();
        let mut sfr = Sfr::new(SfrConfig::default(), &pre, 1).unwrap();
        let cmds = drive(&mut sfr, pre, |_| [true; 3]);
        assert_eq!(cmds.len(), 60);
        assert!(cmds.iter().all(|c| c[SPREAD] == pre[SPREAD]));
    }

    #[test]
    fn steps_are_in_range_and_biased_to_flex() {
        let pre = PreGrasp::from_degrees(0.0, 60.0, 60.0).joints();
        let mut sfr = Sfr::new(SfrConfig { max_steps: 20_000, ..SfrConfig::default() }, &pre, 2).unwrap();
        let mut flex = 0usize;
        let mut n = 0usize;
        // Hold the measured joints at the pre-grasp so every command is one step from it.
        for _ in 0..20_000 {
            let RoutineStep::Command(t) = sfr.next_step(&pre, [true; 3]) else { panic!("ended") };
            for f in 0..3 {
                let d = (t[PROXIMAL + f] - pre[PROXIMAL + f]).to_degrees();
                assert!((1.0 - 1e-9..=6.0 + 1e-9).contains(&d.abs()), "{d}");
                let dd = (t[DISTAL + f] - pre[DISTAL + f]).to_degrees();
                assert!((dd - d / 3.0).abs() < 1e-9);
                flex += usize::from(d > 0.0);
                n += 1;
            }
        }
        let p = flex as f64 / n as f64;
        assert!((p - 0.7).abs() < 0.015, "flex fraction {p}");
    }

    #[test]
    fn stops_after_three_stalled_steps() {
        let pre = PreGrasp::from_degrees(0.0, 60.0, 60.0).joints();
        let mut sfr = Sfr::new(SfrConfig::default(), &pre, 3).unwrap();
        let cmds = drive(&mut sfr, pre, |k| [k < 5; 3]);
        // Steps 1-4 progressed; steps 5, 6, 7 stalled -> done before an 8th command.
        assert_eq!(cmds.len(), 7);
    }

    #[test]
    fn commands_stay_within_limits() {
        let pre = PreGrasp::from_degrees(0.0, 87.0, 132.0).joints();
        let cfg = SfrConfig { flex_probability: 1.0, max_steps: 60, ..SfrConfig::default() };
        let mut sfr = Sfr::new(cfg, &pre, 4).unwrap();
        let cmds = drive(&mut sfr, pre, |_| [true; 3]);
        let last = cmds.last().unwrap();
        assert!((last[PROXIMAL + 2].to_degrees() - 140.0).abs() < 1e-9);
        assert!((last[DISTAL + 2].to_degrees() - 48.0).abs() < 1e-9);
    }

    #[test]
    fn same_seed_same_commands_other_seed_differs() {
        let pre = PreGrasp::from_degrees(0.0, 40.0, 40.0).joints();
        let run = |s| drive(&mut Sfr::new(SfrConfig::default(), &pre, s).unwrap(), pre, |_| [true; 3]);
        assert_eq!(run(9), run(9));
        assert_ne!(run(9), run(10));
    }

    #[test]
    fn invalid_config_names_the_field() {
        let pre = [0.0; 7];
        let e = Sfr::new(SfrConfig { flex_probability: 1.5, ..SfrConfig::default() }, &pre, 0).unwrap_err();
        assert!(e.to_string().contains("sfr.flex_probability"));
        let e = Sfr::new(SfrConfig { max_step_deg: 0.5, ..SfrConfig::default() }, &pre, 0).unwrap_err();
        assert!(e.to_string().contains("sfr.max_step_deg"));
    }
}
