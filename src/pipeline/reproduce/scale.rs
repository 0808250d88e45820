//! The configuration of `mogt reproduce`: one section per stage, and the scales (`quick`,
//! `paper`, and `test`, a tiny one for the tests) that fill it. docs/reproduce.md lists what each
//! scale runs and why.

use crate::error::{Error, Result};
use mogt_agents::select::SelectConfig;
use mogt_agents::sweep::SweepConfig;
use mogt_envs::envs::{Regrasp, VoteFrom};
use mogt_envs::grasp::PreGraspGrid;
use mogt_envs::grasp::voting::VoteTarget;
use mogt_envs::world::Domain;
use mogt_estimators::{LabelKind, TrainConfig};
use serde::{Deserialize, Serialize};

/// How much of the paper's experiment a run reproduces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// At most 10 minutes on 2 cores: fewer trials and episodes than the paper (stated in the
    /// report).
    Quick,
    /// The paper's counts (and the issue's: >= 1,000 episodes per Table III cell).
    Paper,
    /// A tiny run for the tests (seconds): not a measurement.
    Test,
}

mogt_mdp::spelled_enum!(Scale, Error, Error::invalid, "scale", {
    Quick => "quick",
    Paper => "paper",
    Test => "test",
});

/// The estimator dataset stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DatasetStage {
    /// Sim rows come from the sweep's trials of this many pre-grasps with the highest mean
    /// count (most of the grid holds nothing; the docs' runs filtered the same way).
    pub top_pregrasps: usize,
    /// SFR trials per pre-grasp of the Real sweep (three pre-grasps around the BEPG's, the
    /// paper's way: three good pre-grasps x 50 trials).
    pub real_trials: u32,
    /// F3 step between the Real sweep's three pre-grasps, degrees.
    pub real_f3_step_deg: f64,
    /// New synergy trials per selected grasp type in the sim dataset, with final and
    /// counterfactual labels (docs/estimators.md).
    pub synergy_trials: u32,
    /// The same in the Real dataset (kept small, like the paper's Real data).
    pub real_synergy_trials: u32,
}

impl Default for DatasetStage {
    fn default() -> Self {
        Self {
            top_pregrasps: 60,
            real_trials: 50,
            real_f3_step_deg: 18.0,
            synergy_trials: 400,
            real_synergy_trials: 50,
        }
    }
}

/// The transition-measurement stage (paper section IV, "Data collection for MDP-MOGT").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TransitionsStage {
    /// Trials per grasp type and routine for the MDP's models (paper: 50).
    pub trials: u32,
    /// Trials of BEPG and MCPG per aim for Table I (issue: 200 fresh piles).
    pub table1_trials: u32,
    /// The voting rule's target: `by_role` (default) gives each grasp type its own (exactly k
    /// for CPPG-k, at least 2 for BEPG), as the paper pairs grasps with estimators.
    pub vote_target: VoteTarget,
    /// Consecutive non-zero votes before a lift (paper: 3).
    pub consecutive: u32,
    /// Re-grasps before lifting anyway.
    pub max_regrasps: u32,
    /// Where the voting rule re-grasps: `relocate` (default: a new aim) or `in_place`.
    pub regrasp: Regrasp,
    /// When a vote that holds lifts: `routine_end` (default here: the grasp is judged once
    /// complete, measured better for every type; docs/estimators.md) or `start`.
    pub vote_from: VoteFrom,
    /// Which models the voting rule loads: `counterfactual` (default) or `final` labels
    /// (docs/reproduce.md, "Which labels the voting rule uses").
    pub vote_labels: LabelKind,
    /// Smaller piles the MDP types are measured on as well, evenly spaced from the full pile
    /// down to what is left at the target (default 2: 25 and 20 of 30 at target 10); the solve
    /// stage's model takes each lift's pmf from the pile size nearest the objects left.
    pub pile_steps: u32,
    /// Whether the MDP types' trials carry what they lift to the receiving bin and count what
    /// arrives (default true): the solve stage's model then drops each carried object with the
    /// measured probability, back into the source bin as in `mogt/Transfer-v0`.
    pub carry: bool,
    /// Algorithm 1 episodes per routine with random grasp types whose lifts the solve stage's
    /// model uses where a type has `min_samples` of them in a pile-size bin (0: fresh-pile
    /// trials only). Default 150.
    pub episodes: u32,
    /// Fewest in-episode lifts of a type in a bin for them to replace the fresh trials there.
    /// Default 30.
    pub min_samples: u32,
    /// Trials per CPPG-k and rule of the voting-vs-`routine_end` check (0: none). Default 400
    /// (the issue asks >= 200; 400 narrows the intervals to about +-5 points).
    pub vote_check_trials: u32,
}

impl Default for TransitionsStage {
    fn default() -> Self {
        Self {
            trials: 50,
            table1_trials: 200,
            vote_target: VoteTarget::Named(mogt_envs::grasp::voting::TargetName::ByRole),
            consecutive: 3,
            max_regrasps: 2,
            regrasp: Regrasp::Relocate,
            vote_from: VoteFrom::RoutineEnd,
            vote_labels: LabelKind::Counterfactual,
            pile_steps: 2,
            carry: true,
            episodes: 150,
            min_samples: 30,
            vote_check_trials: 400,
        }
    }
}

/// The physics evaluation stage (Table III).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvaluationStage {
    /// Algorithm 1 episodes per (approach, routine, domain) for MDP-MOGT and naive.
    pub episodes: u32,
    /// Episodes of the measured single-object (CPPG-1 only) row.
    pub single_episodes: u32,
    /// Action budget of an MDP-MOGT / naive episode (acceptance: 30).
    pub max_steps: u32,
    /// Action budget of a single-object episode (CPPG-1 holds one object about half the time).
    pub single_max_steps: u32,
}

impl Default for EvaluationStage {
    fn default() -> Self {
        Self {
            episodes: 1000,
            single_episodes: 200,
            max_steps: 30,
            single_max_steps: 80,
        }
    }
}

/// Everything `mogt reproduce` runs; written to `DIR/config.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReproduceConfig {
    /// The scale the defaults came from.
    pub scale: Scale,
    /// Root seed: every stage's seed derives from it.
    pub seed: u64,
    /// The domains whose Tables II-III rows are produced (the grasp types are selected in sim).
    pub domains: Vec<Domain>,
    /// Target quantity of Table III (paper: 10).
    pub target: u32,
    /// The sim sweep.
    pub sweep: SweepConfig,
    /// The selection of CPPG 1-3, BEPG, MCPG.
    pub select: SelectConfig,
    /// The estimator datasets.
    pub dataset: DatasetStage,
    /// Training of the sim models.
    pub train: TrainConfig,
    /// Fine-tuning of the Real models from the sim ones.
    pub finetune: TrainConfig,
    /// Transition measurement.
    pub transitions: TransitionsStage,
    /// Physics evaluation.
    pub evaluation: EvaluationStage,
}

impl ReproduceConfig {
    /// The configuration of `scale` with root seed `seed` and `domains`.
    #[must_use]
    pub fn of(scale: Scale, seed: u64, domains: Vec<Domain>) -> Self {
        let mut sweep = SweepConfig {
            grid: PreGraspGrid::small(),
            trials: 2,
            seed,
            ..SweepConfig::default()
        };
        // BEPG by its synergy, the routine Algorithm 1 executes: by SFR the quick run's BEPG
        // held 2.54 spheres under its synergy, the paper run's 3.4 (docs/reproduce.md).
        let mut select = SelectConfig {
            eval_trials: 20,
            seed: seed.wrapping_add(1),
            bepg_by: mogt_agents::select::BepgBy::Synergy,
            ..SelectConfig::default()
        };
        let mut train = TrainConfig {
            seed,
            ..TrainConfig::default()
        };
        let mut dataset = DatasetStage::default();
        let mut transitions = TransitionsStage::default();
        let mut evaluation = EvaluationStage::default();
        let mut target = 10;
        match scale {
            Scale::Paper => {
                sweep.grid = PreGraspGrid::paper();
                sweep.trials = 10;
                select.eval_trials = 100;
                dataset.top_pregrasps = 200;
                transitions.trials = 100;
                transitions.episodes = 500;
                // Intervals of +-3 points instead of +-4.5: at 400 trials the paper run's
                // voting gains of 6-8 points (sim) overlapped by a fraction of a point.
                transitions.vote_check_trials = 1000;
            }
            Scale::Quick => {
                // As the paper scale: CPPG-3's voting gain (29 -> 36 % exactly 3 on this
                // scale's selection) needs about 1,000 trials for its intervals to part.
                transitions.vote_check_trials = 1000;
                // The paper's 20-degree spread steps on the small grid's finger angles: the
                // small grid's 60-degree steps miss the 80-degree spread of the best CPPG-1
                // (P(1) under its synergy 0.48 at spread 0 vs 0.68 at 80; docs/reproduce.md).
                sweep.grid.spread = mogt_envs::grasp::AngleRange::new(0.0, 180.0, 20.0);
                sweep.trials = 6;
                select.eval_trials = 50;
                dataset.top_pregrasps = 100;
                train.fit.epochs = 6;
                // The 200 episodes per cell: 192 s for all twelve cells of both domains
                // with the pile-aware policies (benchmarks/RESULTS.md), inside the 10 minutes.
                evaluation.episodes = 200;
                evaluation.single_episodes = 10;
            }
            Scale::Test => {
                sweep.grid = PreGraspGrid {
                    spread: mogt_envs::grasp::AngleRange::new(0.0, 0.0, 20.0),
                    f12: mogt_envs::grasp::AngleRange::new(60.0, 81.0, 3.0),
                    f3: mogt_envs::grasp::AngleRange::new(90.0, 132.0, 6.0),
                };
                sweep.trials = 2;
                sweep.scene.pile.count = 12;
                select.eval_trials = 4;
                select.k_max = 3;
                select.end_k_max = 2;
                train.fit.epochs = 1;
                dataset.top_pregrasps = 30;
                dataset.real_trials = 6;
                dataset.synergy_trials = 2;
                dataset.real_synergy_trials = 1;
                transitions.trials = 4;
                transitions.table1_trials = 4;
                transitions.pile_steps = 1;
                transitions.episodes = 2;
                transitions.min_samples = 1;
                transitions.vote_check_trials = 2;
                evaluation.episodes = 2;
                evaluation.single_episodes = 1;
                evaluation.single_max_steps = 12;
                target = 3;
            }
        }
        select.model_n = target;
        let finetune = TrainConfig {
            seed: seed.wrapping_add(7),
            ..train.clone()
        };
        Self {
            scale,
            seed,
            domains,
            target,
            sweep,
            select,
            dataset,
            train,
            finetune,
            transitions,
            evaluation,
        }
    }

    /// The configuration `mogt reproduce --scale S --seed N --domain D [--config FILE]
    /// [--episodes E]` runs: the scale's, `config` laid over it, then `episodes` per cell.
    ///
    /// # Errors
    /// An unreadable or invalid override file.
    pub fn resolve(
        scale: Scale,
        seed: u64,
        domains: Vec<Domain>,
        config: Option<&std::path::Path>,
        episodes: Option<u32>,
    ) -> Result<Self> {
        let mut cfg = Self::of(scale, seed, domains);
        if let Some(p) = config {
            let patch: serde_json::Value = crate::output::read_json_config(p, "reproduce config")?;
            cfg = cfg.with_override(patch)?;
        }
        if let Some(e) = episodes {
            cfg.evaluation.episodes = e;
        }
        Ok(cfg)
    }

    /// Lays a JSON override (`--config FILE`) over this configuration: objects merge key by
    /// key, other values replace; unknown fields are errors.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the override.
    pub fn with_override(&self, patch: serde_json::Value) -> Result<Self> {
        let invalid = |e: serde_json::Error| Error::Invalid {
            field: "reproduce config".into(),
            reason: e.to_string(),
        };
        let mut base = serde_json::to_value(self).map_err(invalid)?;
        crate::pipeline::config::overlay(&mut base, patch);
        serde_json::from_value(base).map_err(invalid)
    }

    /// Checks what no stage checks before spending time.
    ///
    /// # Errors
    /// An empty domain list, a zero count, or a target the pile cannot hold.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, reason: &str| {
            Err(Error::Invalid {
                field: field.into(),
                reason: reason.into(),
            })
        };
        if self.domains.is_empty() {
            return bad("domains", "name at least one of sim, real");
        }
        if self.target == 0 || self.target as usize > self.sweep.scene.pile.count {
            return bad("target", "must be in 1 ..= the pile's object count");
        }
        if self.transitions.vote_labels == LabelKind::Both {
            return bad("transitions.vote_labels", "must be final or counterfactual");
        }
        if self.transitions.trials == 0 || self.transitions.table1_trials == 0 {
            return bad("transitions.trials", "must be >= 1");
        }
        if self.transitions.pile_steps > 64 {
            return bad("transitions.pile_steps", "must be <= 64");
        }
        if self.evaluation.episodes == 0 || self.evaluation.single_episodes == 0 {
            return bad("evaluation.episodes", "must be >= 1");
        }
        if self.dataset.top_pregrasps == 0 || self.dataset.real_trials == 0 {
            return bad("dataset", "top_pregrasps and real_trials must be >= 1");
        }
        self.sweep.validate()?;
        self.select.validate_for_pile(self.sweep.scene.pile.count)?;
        Ok(())
    }

    /// Whether `domain` is reproduced.
    #[must_use]
    pub fn has(&self, domain: Domain) -> bool {
        self.domains.contains(&domain)
    }
}

/// The domains of a `--domain` value: `sim`, `real` or `both` (sim, then real).
///
/// # Errors
/// Any other name.
pub fn parse_domains(name: &str) -> Result<Vec<Domain>> {
    match name {
        "sim" => Ok(vec![Domain::Sim]),
        "real" => Ok(vec![Domain::Real]),
        "both" => Ok(vec![Domain::Sim, Domain::Real]),
        o => Err(Error::Invalid {
            field: "domain".into(),
            reason: format!("expected sim, real or both, got `{o}`"),
        }),
    }
}

/// The domain's name in files and in `report.json`.
#[must_use]
pub fn domain_name(d: Domain) -> &'static str {
    match d {
        Domain::Sim => "sim",
        Domain::Real => "real",
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn scales_validate_and_differ_where_documented() {
        for s in [Scale::Quick, Scale::Paper, Scale::Test] {
            ReproduceConfig::of(s, 0, vec![Domain::Sim, Domain::Real])
                .validate()
                .unwrap();
        }
        let q = ReproduceConfig::of(Scale::Quick, 0, vec![Domain::Sim]);
        let p = ReproduceConfig::of(Scale::Paper, 0, vec![Domain::Sim]);
        assert!(p.evaluation.episodes >= 1000, "the issue's paper scale");
        assert!(p.transitions.trials >= 50 && q.transitions.trials < p.transitions.trials);
        assert_eq!(p.sweep.grid, PreGraspGrid::paper());
        assert!(
            ReproduceConfig::of(Scale::Quick, 0, vec![])
                .validate()
                .is_err()
        );
    }

    #[test]
    fn an_override_merges_and_rejects_unknown_fields() {
        let q = ReproduceConfig::of(Scale::Quick, 3, vec![Domain::Sim]);
        let o = q
            .with_override(serde_json::json!({"evaluation": {"episodes": 7}}))
            .unwrap();
        assert_eq!(o.evaluation.episodes, 7);
        assert_eq!(o.evaluation.max_steps, q.evaluation.max_steps);
        assert_eq!(o.sweep, q.sweep);
        assert!(
            q.with_override(serde_json::json!({"evaluation": {"episode": 7}}))
                .is_err()
        );
        assert!("fast".parse::<Scale>().is_err());
    }
}
