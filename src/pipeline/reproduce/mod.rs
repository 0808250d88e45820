//! `mogt reproduce`: the paper's experiment end to end (docs/reproduce.md). Stages, each cached
//! under `DIR/<stage>/` by its configuration and its inputs' keys ([`cache`]): sweep -> select
//! -> dataset -> train -> finetune (Real) -> transitions -> solve -> evaluate, then the report
//! (`report.md`, `report.json`, `figures/`), which is rebuilt from the stage outputs every run.

pub mod cache;
pub mod estimators;
pub mod evaluate;
pub mod figures;
pub mod grasps;
pub mod paper;
pub mod progress;
pub mod report;
pub mod scale;
pub mod solve;
pub mod tables;
pub mod transitions;

pub use cache::{Stage, StageRecord, StageStatus};
pub use report::ReproduceReport;
pub use scale::{ReproduceConfig, Scale, domain_name};

use crate::error::Result;
use cache::{read_json, write_json};
use mogt_envs::envs::{LiftRule, PhysicsEnvConfig, TransferConfig};
use mogt_envs::grasp::{GraspRole, GraspTypes};
use mogt_envs::world::{AimMode, Domain};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The routines of Table III, in order.
pub const ROUTINES: [&str; 2] = ["sfr", "models"];

/// What a run did per stage, and the report.
#[derive(Debug, Clone)]
pub struct ReproduceOutcome {
    /// (stage, computed or cached, seconds it took now or when computed).
    pub stages: Vec<(String, StageStatus, f64)>,
    /// The report as written to `report.json`.
    pub report: ReproduceReport,
}

struct Runner<'a> {
    out: &'a Path,
    log: Vec<(String, StageStatus, f64)>,
}

impl Runner<'_> {
    fn stage<C: serde::Serialize>(&self, name: &str, cfg: &C, inputs: &[&Stage]) -> Result<Stage> {
        Stage::new(self.out, name, cfg, inputs)
    }

    /// Runs `f` for `stage` unless its outputs are complete with the same key.
    fn run(&mut self, stage: &Stage, f: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
        if let Some(rec) = stage.done() {
            self.log
                .push((stage.name.clone(), StageStatus::Cached, rec.seconds));
            return Ok(());
        }
        stage.begin()?;
        let t0 = Instant::now();
        f(&stage.dir)?;
        let secs = t0.elapsed().as_secs_f64();
        stage.finish(secs)?;
        self.log
            .push((stage.name.clone(), StageStatus::Computed, secs));
        Ok(())
    }
}

/// The scene the transitions and the env run in: the sweep's, aiming by depth, in `domain`.
fn env_scene(cfg: &ReproduceConfig, domain: Domain) -> mogt_envs::world::SceneConfig {
    let mut s = cfg.sweep.scene.clone();
    s.motion.aim = AimMode::Depth;
    s.domain = domain;
    s
}

/// The voting rule on `models`.
fn voting(cfg: &ReproduceConfig, models: &Path) -> LiftRule {
    LiftRule::Voting {
        models: models.display().to_string(),
        target: cfg.transitions.vote_target,
        consecutive: cfg.transitions.consecutive,
        max_regrasps: cfg.transitions.max_regrasps,
    }
}

/// The models directory of `domain` (sim: trained; real: fine-tuned).
fn models_dir(out: &Path, domain: Domain) -> PathBuf {
    match domain {
        Domain::Sim => out.join("train").join("models"),
        Domain::Real => out.join("finetune").join("models"),
    }
}

/// Runs (or resumes) every stage of `cfg` into `out` and writes the report.
///
/// # Errors
/// An invalid configuration, any stage's failure, or I/O errors.
pub fn reproduce(cfg: &ReproduceConfig, out: &Path) -> Result<ReproduceOutcome> {
    cfg.validate()?;
    mogt_estimators::install_loader();
    std::fs::create_dir_all(out).map_err(crate::Error::io(out))?;
    let _lock = mogt_mdp::io::DirLock::acquire(out)?;
    write_json(&out.join("config.json"), cfg)?;
    let mut r = Runner {
        out,
        log: Vec::new(),
    };
    let n = cfg.target;
    let real = cfg.has(Domain::Real);

    let sweep = r.stage("sweep", &cfg.sweep, &[])?;
    r.run(&sweep, |d| {
        grasps::sweep(&cfg.sweep, &d.join("data"), "sweep")
    })?;
    let sweep_data = sweep.dir.join("data");

    let select = r.stage("select", &(&cfg.select, n), &[&sweep])?;
    r.run(&select, |d| {
        grasps::select(&sweep_data, &cfg.select, d, n).map(|_| ())
    })?;
    let types = GraspTypes::load(&select.dir.join("grasps.json"))?;

    let dataset = r.stage(
        "dataset",
        &(&cfg.dataset, cfg.seed, real),
        &[&sweep, &select],
    )?;
    r.run(&dataset, |d| {
        estimators::datasets(cfg, &sweep_data, &types, d)
    })?;

    let train = r.stage("train", &cfg.train, &[&dataset])?;
    r.run(&train, |d| {
        let data = dataset.dir.join("sim");
        estimators::train(&data, &cfg.train, &d.join("models"), None, "train (sim)").map(|_| ())
    })?;
    let mut model_stages = vec![&train];
    let finetune = r.stage("finetune", &cfg.finetune, &[&dataset, &train])?;
    if real {
        r.run(&finetune, |d| {
            let data = dataset.dir.join("real");
            let base = models_dir(out, Domain::Sim);
            let dir = d.join("models");
            estimators::train(&data, &cfg.finetune, &dir, Some(&base), "finetune (real)")
                .map(|_| ())
        })?;
        model_stages.push(&finetune);
    }

    let mut inputs = vec![&select];
    inputs.extend(model_stages.iter().copied());
    let tr_cfg = (&cfg.transitions, &cfg.domains, cfg.seed, &cfg.sweep.scene);
    let trans = r.stage("transitions", &tr_cfg, &inputs)?;
    let mdp_types = transitions::mdp_types(&types);
    r.run(&trans, |d| {
        mdp_types.save(&d.join("mdp_grasps.json"))?;
        let t1 = transitions::table1_types(&types);
        for (i, &dom) in cfg.domains.iter().enumerate() {
            let name = domain_name(dom);
            let m = transitions::measure_domain(
                name,
                &env_scene(cfg, dom),
                &mdp_types,
                &t1,
                &voting(cfg, &models_dir(out, dom)),
                cfg.transitions.trials,
                cfg.transitions.table1_trials,
                mogt_mdp::seed::substream(cfg.seed, 200 + i as u64),
            )?;
            write_json(&d.join(format!("{name}.json")), &m)?;
        }
        Ok(())
    })?;

    let single = mdp_types
        .grasps
        .iter()
        .position(|g| g.role == GraspRole::Cppg { target: 1 })
        .unwrap_or(usize::MAX);
    let solve = r.stage("solve", &n, &[&trans])?;
    r.run(&solve, |d| {
        for &dom in &cfg.domains {
            let name = domain_name(dom);
            let t: transitions::DomainTransitions =
                read_json(&trans.dir.join(format!("{name}.json")))?;
            for (routine, outcomes) in [("sfr", &t.sfr), ("models", &t.models)] {
                let c = solve::solve_cell(name, routine, outcomes, n, single)?;
                write_json(&d.join(format!("{name}_{routine}.json")), &c)?;
            }
        }
        Ok(())
    })?;

    let ev_cfg = (&cfg.evaluation, &cfg.domains, cfg.seed, n);
    let eval = r.stage("evaluate", &ev_cfg, &[&solve, &trans])?;
    r.run(&eval, |d| evaluate_all(cfg, out, &solve.dir, &trans.dir, d))?;

    let report = report::build(cfg, out)?;
    report::write(&report, out)?;
    Ok(ReproduceOutcome {
        stages: r.log,
        report,
    })
}

/// The file of one physics cell.
fn cell_path(dir: &Path, domain: &str, routine: &str, approach: &str) -> PathBuf {
    dir.join(format!("{domain}_{routine}_{approach}.json"))
}

/// Every physics cell; a cell whose file exists (an interrupted stage) is kept.
fn evaluate_all(
    cfg: &ReproduceConfig,
    out: &Path,
    solve_dir: &Path,
    trans_dir: &Path,
    dir: &Path,
) -> Result<()> {
    for (i, &dom) in cfg.domains.iter().enumerate() {
        let name = domain_name(dom);
        let seed = mogt_mdp::seed::substream(cfg.seed, 300 + i as u64);
        for routine in ROUTINES {
            let cell: solve::SolvedCell =
                read_json(&solve_dir.join(format!("{name}_{routine}.json")))?;
            let lift_rule = match routine {
                "models" => voting(cfg, &models_dir(out, dom)),
                _ => LiftRule::RoutineEnd,
            };
            for p in &cell.policies {
                let path = cell_path(dir, name, routine, &p.approach);
                if path.exists() {
                    continue;
                }
                let single = p.approach == "single_measured";
                let env = TransferConfig {
                    physics: PhysicsEnvConfig {
                        scene: env_scene(cfg, dom),
                        world_seed: cfg.seed,
                        grasps_path: Some(trans_dir.join("mdp_grasps.json").display().to_string()),
                        ..PhysicsEnvConfig::default()
                    },
                    target: cfg.target,
                    lift_rule: lift_rule.clone(),
                    max_steps: if single {
                        cfg.evaluation.single_max_steps
                    } else {
                        cfg.evaluation.max_steps
                    },
                    ..TransferConfig::default()
                };
                let episodes = if single {
                    cfg.evaluation.single_episodes
                } else {
                    cfg.evaluation.episodes
                };
                let c = evaluate::run_cell(&env, p, (name, routine), episodes, seed)?;
                write_json(&path, &c)?;
            }
        }
    }
    Ok(())
}
