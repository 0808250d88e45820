//! The fan-out stages of `mogt reproduce` split into independent units of work: the transition
//! trials of one domain (`transitions/<domain>.json`) and one Table III physics cell
//! (`evaluate/<domain>_<routine>_<approach>.json`). Each unit writes one file, seeded by the
//! run's seed and its domain's position alone, so units can run in any order, in any process
//! (`mogt.ray` runs them as Ray tasks), and a stage keeps the units whose files exist.

use super::cache::{Stage, read_json, write_json};
use super::scale::{ReproduceConfig, domain_name};
use super::solve::SolvedCell;
use super::{ROUTINES, env_scene, evaluate, in_episode, transitions, voting};
use crate::error::{Error, Result};
use mogt_envs::envs::{LiftRule, PhysicsEnvConfig, TransferConfig};
use mogt_envs::grasp::GraspTypes;
use mogt_envs::world::{AimMode, Domain};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A stage whose units [`super::prepare`] hands out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FanOut {
    /// The transition trials, one unit per domain.
    Transitions,
    /// The physics evaluation, one unit per Table III cell.
    Evaluate,
}

mogt_mdp::spelled_enum!(FanOut, Error, Error::invalid, "stage", {
    Transitions => "transitions",
    Evaluate => "evaluate",
});

/// One unit of a fan-out stage; its output is [`WorkUnit::output`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "stage", rename_all = "lowercase", deny_unknown_fields)]
pub enum WorkUnit {
    /// Every transition trial of one domain.
    Transitions {
        /// `sim` or `real`.
        domain: String,
    },
    /// One Table III cell in physics.
    Evaluate {
        /// `sim` or `real`.
        domain: String,
        /// `sfr` or `models`.
        routine: String,
        /// `mdp`, `naive` or `single_measured`.
        approach: String,
    },
}

impl WorkUnit {
    /// The stage the unit belongs to.
    #[must_use]
    pub fn stage(&self) -> FanOut {
        match self {
            Self::Transitions { .. } => FanOut::Transitions,
            Self::Evaluate { .. } => FanOut::Evaluate,
        }
    }

    /// The file the unit writes under the stage directory `dir`.
    #[must_use]
    pub fn output(&self, dir: &Path) -> PathBuf {
        match self {
            Self::Transitions { domain } => dir.join(format!("{domain}.json")),
            Self::Evaluate {
                domain,
                routine,
                approach,
            } => dir.join(format!("{domain}_{routine}_{approach}.json")),
        }
    }
}

/// The position of the domain named `name` in the run (it picks the domain's seed stream).
fn domain_index(cfg: &ReproduceConfig, name: &str) -> Result<(usize, Domain)> {
    cfg.domains
        .iter()
        .enumerate()
        .find(|(_, d)| domain_name(**d) == name)
        .map(|(i, d)| (i, *d))
        .ok_or_else(|| Error::Invalid {
            field: "domain".into(),
            reason: format!("`{name}` is not a domain of this run"),
        })
}

/// Every transitions unit of the run, in domain order.
pub(super) fn transitions_units(cfg: &ReproduceConfig) -> Vec<WorkUnit> {
    cfg.domains
        .iter()
        .map(|&d| WorkUnit::Transitions {
            domain: domain_name(d).into(),
        })
        .collect()
}

/// Every evaluation cell of the run, from the solve stage's policies in `solve_dir`.
///
/// # Errors
/// A missing or malformed solve output.
pub(super) fn evaluate_units(cfg: &ReproduceConfig, solve_dir: &Path) -> Result<Vec<WorkUnit>> {
    let mut units = Vec::new();
    for &dom in &cfg.domains {
        let domain = domain_name(dom);
        for routine in ROUTINES {
            let cell: SolvedCell = read_json(&solve_dir.join(format!("{domain}_{routine}.json")))?;
            units.extend(cell.policies.iter().map(|p| WorkUnit::Evaluate {
                domain: domain.into(),
                routine: routine.into(),
                approach: p.approach.clone(),
            }));
        }
    }
    Ok(units)
}

/// The units of `units` whose output under `stage` is not written yet.
pub(super) fn pending(stage: &Stage, units: Vec<WorkUnit>) -> Vec<WorkUnit> {
    units
        .into_iter()
        .filter(|u| !u.output(&stage.dir).exists())
        .collect()
}

/// The `mogt/Transfer-v0` config of routine `routine` in domain `dom`: the run's scene and
/// seed, the transitions stage's MDP grasp types, the routine's lift rule.
fn transfer_config(
    cfg: &ReproduceConfig,
    out: &Path,
    dom: Domain,
    routine: &str,
    max_steps: u32,
) -> TransferConfig {
    let lift_rule = match routine {
        "models" => voting(cfg, out, dom),
        _ => LiftRule::RoutineEnd,
    };
    let grasps = out.join("transitions").join("mdp_grasps.json");
    TransferConfig {
        physics: PhysicsEnvConfig {
            scene: env_scene(cfg, dom),
            world_seed: cfg.seed,
            grasps_path: Some(grasps.display().to_string()),
            ..PhysicsEnvConfig::default()
        },
        target: cfg.target,
        lift_rule,
        max_steps,
        ..TransferConfig::default()
    }
}

/// Runs `unit` of the run `cfg` in `out` into its file under the stage directory `dir` (kept
/// if it exists), reading the earlier stages' outputs under `out`.
///
/// # Errors
/// A unit of another run, missing inputs, a failed trial or episode, I/O errors.
pub(super) fn run_in(
    cfg: &ReproduceConfig,
    out: &Path,
    dir: &Path,
    unit: &WorkUnit,
) -> Result<PathBuf> {
    let path = unit.output(dir);
    if path.exists() {
        return Ok(path);
    }
    match unit {
        WorkUnit::Transitions { domain } => {
            let (i, dom) = domain_index(cfg, domain)?;
            let types = GraspTypes::load(&out.join("select").join("grasps.json"))?;
            let scene = env_scene(cfg, dom);
            let plan = transitions::DomainPlan {
                trials: cfg.transitions.trials,
                table1_trials: cfg.transitions.table1_trials,
                pile_sizes: transitions::pile_sizes(
                    u32::try_from(scene.pile.count).unwrap_or(u32::MAX),
                    cfg.target,
                    cfg.transitions.pile_steps,
                ),
                carry: cfg.transitions.carry,
            };
            let types = (
                &transitions::mdp_types(&types),
                &transitions::table1_types(&types),
            );
            let seed = mogt_mdp::seed::substream(cfg.seed, 200 + i as u64);
            let mut m = transitions::measure_domain(
                domain,
                &scene,
                types,
                &voting(cfg, out, dom),
                &plan,
                seed,
            )?;
            let checks = cfg.transitions.vote_check_trials;
            if checks > 0 {
                let seed = mogt_mdp::seed::substream(cfg.seed, 270 + i as u64);
                let scene = transitions::trial_scene(&scene, AimMode::Depth, checks);
                m.vote_check = super::vote_check::measure(
                    &scene,
                    types.0,
                    &voting(cfg, out, dom),
                    checks,
                    seed,
                )?;
            }
            let episodes = cfg.transitions.episodes;
            if episodes > 0 {
                let lifts = |routine: &str, k: u64| {
                    let env = transfer_config(cfg, out, dom, routine, cfg.evaluation.max_steps);
                    let seed = mogt_mdp::seed::substream(cfg.seed, 250 + 2 * i as u64 + k);
                    in_episode::sample_lifts(&env, episodes, seed)
                };
                m.in_episodes.sfr = lifts("sfr", 0)?;
                m.in_episodes.models = lifts("models", 1)?;
            }
            write_json(&path, &m)?;
        }
        WorkUnit::Evaluate {
            domain,
            routine,
            approach,
        } => {
            let (i, dom) = domain_index(cfg, domain)?;
            let cell: SolvedCell =
                read_json(&out.join("solve").join(format!("{domain}_{routine}.json")))?;
            let policy = cell.policy(approach).ok_or_else(|| Error::Invalid {
                field: "approach".into(),
                reason: format!("`{approach}` is not solved for {domain} {routine}"),
            })?;
            let single = approach == "single_measured";
            let max_steps = if single {
                cfg.evaluation.single_max_steps
            } else {
                cfg.evaluation.max_steps
            };
            let env = transfer_config(cfg, out, dom, routine, max_steps);
            let episodes = if single {
                cfg.evaluation.single_episodes
            } else {
                cfg.evaluation.episodes
            };
            let seed = mogt_mdp::seed::substream(cfg.seed, 300 + i as u64);
            let c = evaluate::run_cell(&env, policy, (domain, routine), episodes, seed)?;
            write_json(&path, &c)?;
        }
    }
    Ok(path)
}
