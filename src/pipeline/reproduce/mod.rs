//! `mogt reproduce`: the paper's experiment end to end (docs/reproduce.md). Stages, each cached
//! under `DIR/<stage>/` by its configuration and its inputs' keys ([`cache`]): sweep -> select
//! -> dataset -> train -> finetune (Real) -> transitions -> solve -> evaluate, then the report
//! (`report.md`, `report.json`, `figures/`), which is rebuilt from the stage outputs every run.
//! The transitions and evaluate stages are made of independent [`units`]: [`prepare`] runs the
//! stages before one of them and hands out its units, [`run_unit`] runs one anywhere (`mogt.ray`
//! runs them as Ray tasks), and [`reproduce`] then finishes the run as if it had run them.

pub mod cache;
pub mod checks;
pub mod estimators;
pub mod evaluate;
pub mod figures;
pub mod grasps;
pub mod in_episode;
pub mod paired;
pub mod paper;
pub mod progress;
pub mod report;
pub mod scale;
pub mod solve;
pub mod tables;
#[cfg(test)]
mod test_fixtures;
pub mod transitions;
pub mod units;
pub mod vote_check;

pub use cache::{Stage, StageRecord, StageStatus};
pub use report::ReproduceReport;
pub use scale::{ReproduceConfig, Scale, domain_name, parse_domains};
pub use units::{FanOut, WorkUnit};

use crate::error::{Error, Result};
use cache::{read_json, write_json};
use mogt_envs::envs::LiftRule;
use mogt_envs::grasp::{GraspRole, GraspTypes};
use mogt_envs::world::{AimMode, Domain};
use mogt_estimators::{LabelKind, ModelsFile, TrainConfig};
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

/// Every stage of a run with its key, from the configuration alone (nothing runs).
struct Plan {
    sweep: Stage,
    select: Stage,
    dataset: Stage,
    train: Stage,
    finetune: Stage,
    trans: Stage,
    solve: Stage,
    eval: Stage,
}

impl Plan {
    fn new(cfg: &ReproduceConfig, out: &Path) -> Result<Self> {
        let n = cfg.target;
        let real = cfg.has(Domain::Real);
        let sweep = Stage::new(out, "sweep", &cfg.sweep, &[])?;
        let select = Stage::new(out, "select", &(&cfg.select, n), &[&sweep])?;
        let dataset_cfg = (&cfg.dataset, cfg.seed, real);
        let dataset = Stage::new(out, "dataset", &dataset_cfg, &[&sweep, &select])?;
        let train = Stage::new(out, "train", &cfg.train, &[&dataset])?;
        let finetune = Stage::new(out, "finetune", &cfg.finetune, &[&dataset, &train])?;
        // The transitions read the selection and the models of every reproduced domain.
        let mut inputs = vec![&select, &train];
        if real {
            inputs.push(&finetune);
        }
        let tr_cfg = (&cfg.transitions, &cfg.domains, cfg.seed, &cfg.sweep.scene);
        let trans = Stage::new(out, "transitions", &tr_cfg, &inputs)?;
        let solve = Stage::new(out, "solve", &n, &[&trans])?;
        let ev_cfg = (&cfg.evaluation, &cfg.domains, cfg.seed, n);
        let eval = Stage::new(out, "evaluate", &ev_cfg, &[&solve, &trans])?;
        Ok(Self {
            sweep,
            select,
            dataset,
            train,
            finetune,
            trans,
            solve,
            eval,
        })
    }

    fn fan_out(&self, stage: FanOut) -> &Stage {
        match stage {
            FanOut::Transitions => &self.trans,
            FanOut::Evaluate => &self.eval,
        }
    }
}

struct Runner {
    log: Vec<(String, StageStatus, f64)>,
}

impl Runner {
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

/// How far [`run_stages`] went.
struct Reached {
    /// What each stage run did.
    log: Vec<(String, StageStatus, f64)>,
    /// Stopped at a fan-out stage: its units still to run (empty if it is complete).
    units: Option<Vec<WorkUnit>>,
}

/// The scene the transitions and the env run in: the sweep's, aiming by depth, in `domain`.
fn env_scene(cfg: &ReproduceConfig, domain: Domain) -> mogt_envs::world::SceneConfig {
    let mut s = cfg.sweep.scene.clone();
    s.motion.aim = AimMode::Depth;
    s.domain = domain;
    s
}

/// The voting rule on `models`.
fn voting(cfg: &ReproduceConfig, out: &Path, domain: Domain) -> LiftRule {
    let mut models = models_dir(out, domain);
    if cfg.transitions.vote_labels == LabelKind::Counterfactual {
        models.set_file_name(COUNTERFACTUAL_MODELS);
    }
    LiftRule::Voting {
        models: models.display().to_string(),
        target: cfg.transitions.vote_target,
        consecutive: cfg.transitions.consecutive,
        max_regrasps: cfg.transitions.max_regrasps,
        regrasp: cfg.transitions.regrasp,
        vote_from: cfg.transitions.vote_from,
    }
}

/// The models directory beside `models` trained on counterfactual labels (train, finetune).
pub const COUNTERFACTUAL_MODELS: &str = "models_counterfactual";

/// The finetune stage's models trained from scratch on the Real set alone (final labels).
pub const REAL_ONLY_MODELS: &str = "models_real_only";

/// The same on counterfactual labels.
pub const REAL_ONLY_COUNTERFACTUAL_MODELS: &str = "models_real_only_counterfactual";

/// The models directory of `domain` (sim: trained; real: fine-tuned), final labels.
fn models_dir(out: &Path, domain: Domain) -> PathBuf {
    match domain {
        Domain::Sim => out.join("train").join("models"),
        Domain::Real => out.join("finetune").join("models"),
    }
}

/// The domain's trained models as the report reads them: the final-label set, and the
/// counterfactual-label set (the voting rule's) where the run trained one.
fn domain_models(out: &Path, domain: Domain) -> Result<(ModelsFile, Option<ModelsFile>)> {
    let models = models_dir(out, domain);
    let load = |dir: &Path| ModelsFile::load(dir).map_err(estimators::est);
    let cf = models.with_file_name(COUNTERFACTUAL_MODELS);
    let counterfactual = if cf.join("models.json").exists() {
        Some(load(&cf)?)
    } else {
        None
    };
    Ok((load(&models)?, counterfactual))
}

/// Runs (or resumes) every stage of `cfg` into `out` and writes the report.
///
/// # Errors
/// An invalid configuration, any stage's failure, or I/O errors.
pub fn reproduce(cfg: &ReproduceConfig, out: &Path) -> Result<ReproduceOutcome> {
    let _lock = open_run(cfg, out)?;
    let stages = run_stages(cfg, out, None)?.log;
    let report = report::build(cfg, out)?;
    report::write(&report, out)?;
    Ok(ReproduceOutcome { stages, report })
}

/// Runs (or resumes) every stage of `cfg` before `stage`, then opens `stage` for its units and
/// returns those whose outputs are missing (none when it is complete). Run them with
/// [`run_unit`], in any order and any process, then [`reproduce`] (or `prepare` of the next
/// fan-out stage) finishes the stage; what it finds already written it keeps.
///
/// # Errors
/// As [`reproduce`].
pub fn prepare(cfg: &ReproduceConfig, out: &Path, stage: FanOut) -> Result<Vec<WorkUnit>> {
    let _lock = open_run(cfg, out)?;
    Ok(run_stages(cfg, out, Some(stage))?.units.unwrap_or_default())
}

/// Runs one unit that [`prepare`] handed out for `cfg` in `out`, into its file (kept if it
/// exists); returns the file. Takes no lock on `out`: units of one stage run side by side.
///
/// # Errors
/// A stage `prepare` did not open with this configuration, a failed trial or episode, I/O.
pub fn run_unit(cfg: &ReproduceConfig, out: &Path, unit: &WorkUnit) -> Result<PathBuf> {
    cfg.validate()?;
    mogt_estimators::install_loader();
    let plan = Plan::new(cfg, out)?;
    let stage = plan.fan_out(unit.stage());
    if !stage.is_pending() && stage.done().is_none() {
        return Err(Error::Invalid {
            field: stage.name.clone(),
            reason: format!(
                "{} is not open for this configuration (prepare it first)",
                stage.dir.display()
            ),
        });
    }
    units::run_in(cfg, out, &stage.dir, unit)
}

/// Validates `cfg`, creates `out` with its `config.json`, and locks it for one process.
fn open_run(cfg: &ReproduceConfig, out: &Path) -> Result<mogt_mdp::io::DirLock> {
    cfg.validate()?;
    mogt_estimators::install_loader();
    std::fs::create_dir_all(out).map_err(crate::Error::io(out))?;
    let lock = mogt_mdp::io::DirLock::acquire(out)?;
    write_json(&out.join("config.json"), cfg)?;
    Ok(lock)
}

/// Runs the stages in order, stopping at `stop` (opened, with its pending units).
fn run_stages(cfg: &ReproduceConfig, out: &Path, stop: Option<FanOut>) -> Result<Reached> {
    let plan = Plan::new(cfg, out)?;
    let mut r = Runner { log: Vec::new() };
    let n = cfg.target;

    r.run(&plan.sweep, |d| {
        grasps::sweep(&cfg.sweep, &d.join("data"), "sweep")
    })?;
    let sweep_data = plan.sweep.dir.join("data");

    r.run(&plan.select, |d| {
        grasps::select(&sweep_data, &cfg.select, d, n).map(|_| ())
    })?;
    let types = GraspTypes::load(&plan.select.dir.join("grasps.json"))?;

    r.run(&plan.dataset, |d| {
        estimators::datasets(cfg, &sweep_data, &types, d)
    })?;

    // `models` (final labels: what the voting rule of the `models` routine loads) and
    // `models_counterfactual` (Table II's second label kind; docs/reproduce.md says why).
    let cf = |t: &TrainConfig| TrainConfig {
        label: LabelKind::Counterfactual,
        ..t.clone()
    };
    r.run(&plan.train, |d| {
        let data = plan.dataset.dir.join("sim");
        estimators::train(&data, &cfg.train, &d.join("models"), None, "train (sim)")?;
        let cf_dir = d.join(COUNTERFACTUAL_MODELS);
        estimators::train(&data, &cf(&cfg.train), &cf_dir, None, "train (sim, cf)").map(|_| ())
    })?;
    if cfg.has(Domain::Real) {
        r.run(&plan.finetune, |d| {
            let data = plan.dataset.dir.join("real");
            // Per label kind: the sim models, the Real models fine-tuned from them, the paper's
            // comparison (the same small Real set trained from scratch), and the three scored
            // on the Real test split. Each training is seeded by its config alone.
            let kinds = [
                (
                    LabelKind::Final,
                    cfg.finetune.clone(),
                    models_dir(out, Domain::Sim),
                    ("models", REAL_ONLY_MODELS, ""),
                ),
                (
                    LabelKind::Counterfactual,
                    cf(&cfg.finetune),
                    plan.train.dir.join(COUNTERFACTUAL_MODELS),
                    (
                        COUNTERFACTUAL_MODELS,
                        REAL_ONLY_COUNTERFACTUAL_MODELS,
                        ", cf",
                    ),
                ),
            ];
            for (label, tcfg, base, (tuned, scratch, tag)) in kinds {
                let tuned = d.join(tuned);
                let bar = format!("finetune (real{tag})");
                estimators::train(&data, &tcfg, &tuned, Some(&base), &bar)?;
                let scratch = d.join(scratch);
                let bar = format!("train (real only{tag})");
                estimators::train(&data, &tcfg, &scratch, None, &bar)?;
                let sets = [
                    (estimators::TRANSFER_SETS[0], base.as_path()),
                    (estimators::TRANSFER_SETS[1], scratch.as_path()),
                    (estimators::TRANSFER_SETS[2], tuned.as_path()),
                ];
                estimators::transfer(&data, &sets, d, label)?;
            }
            Ok(())
        })?;
    }

    let mdp_types = transitions::mdp_types(&types);
    // The evaluation's envs read the MDP grasp types; written when the stage opens, so it is
    // there before any unit runs.
    let open_trans = |d: &Path| -> Result<()> { Ok(mdp_types.save(&d.join("mdp_grasps.json"))?) };
    let all = units::transitions_units(cfg);
    if stop == Some(FanOut::Transitions) {
        return open_units(r, &plan.trans, open_trans, all);
    }
    r.run(&plan.trans, |d| {
        open_trans(d)?;
        run_all(cfg, out, d, all)
    })?;

    let single = mdp_types
        .grasps
        .iter()
        .position(|g| g.role == GraspRole::Cppg { target: 1 })
        .unwrap_or(usize::MAX);
    r.run(&plan.solve, |d| {
        for &dom in &cfg.domains {
            let name = domain_name(dom);
            let t: transitions::DomainTransitions =
                read_json(&plan.trans.dir.join(format!("{name}.json")))?;
            let source = u32::try_from(cfg.sweep.scene.pile.count).unwrap_or(u32::MAX);
            for routine in ROUTINES {
                let (full, by_pile) = t.routine(routine);
                let inputs = solve::CellInputs {
                    full,
                    by_pile: &by_pile,
                    samples: t.samples(routine),
                    min_samples: cfg.transitions.min_samples,
                };
                let c = solve::solve_cell((name, routine), inputs, (n, source), single)?;
                write_json(&d.join(format!("{name}_{routine}.json")), &c)?;
            }
        }
        Ok(())
    })?;

    let all = units::evaluate_units(cfg, &plan.solve.dir)?;
    if stop == Some(FanOut::Evaluate) {
        return open_units(r, &plan.eval, |_| Ok(()), all);
    }
    r.run(&plan.eval, |d| run_all(cfg, out, d, all))?;
    Ok(Reached {
        log: r.log,
        units: None,
    })
}

/// Opens `stage` for its units (`open` writes what they share) unless it is complete; returns
/// the units whose outputs are missing.
fn open_units(
    r: Runner,
    stage: &Stage,
    open: impl FnOnce(&Path) -> Result<()>,
    all: Vec<WorkUnit>,
) -> Result<Reached> {
    let units = if stage.done().is_some() {
        Vec::new()
    } else {
        stage.begin()?;
        open(&stage.dir)?;
        units::pending(stage, all)
    };
    Ok(Reached {
        log: r.log,
        units: Some(units),
    })
}

/// Runs every unit of a stage in turn (a unit whose file exists, from an interrupted run or
/// from [`run_unit`], is kept).
fn run_all(cfg: &ReproduceConfig, out: &Path, dir: &Path, all: Vec<WorkUnit>) -> Result<()> {
    for unit in &all {
        units::run_in(cfg, out, dir, unit)?;
    }
    Ok(())
}
