//! `report.json` of `mogt reproduce` (the schema, field names as written there, plus
//! intervals and the paper's values), built from the stage outputs alone so a resumed run
//! writes the same report. Wall times are not in it (they differ run to run): they are in
//! `DIR/<stage>/stage.json` and the Markdown report's "Run" section.

use super::cache::{read_json, write_json};
use super::evaluate::{CellOutcome, PhysicsCell};
use super::scale::{ReproduceConfig, Scale, domain_name};
use super::solve::SolvedCell;
use super::transitions::DomainTransitions;
use super::{ROUTINES, paper};
use crate::error::Result;
use mogt_envs::grasp::estimator::EstimatorModel;
use mogt_envs::grasp::transitions::MeasuredOutcome;
use mogt_estimators::ModelsFile;
use mogt_mdp::Estimate;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// One grasp type's Table I column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table1Entry {
    /// P(k spheres held), k = 0, 1, ...
    pub probs: Vec<f64>,
    /// Mean count held.
    pub mean: f64,
    /// Trials.
    pub trials: u32,
    /// 95 % Wilson interval of each probability.
    pub probs_ci: Vec<[f64; 2]>,
    /// 95 % interval of the mean.
    pub mean_ci: [f64; 2],
    /// The same grasp type under the oracle (ground-truth) aim.
    pub oracle: Option<Box<Table1Entry>>,
    /// The paper's pmf (real system, 10 trials).
    pub paper_probs: Vec<f64>,
}

/// One estimator's Table II figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table2Entry {
    /// Test precision at the chosen threshold.
    pub precision: f64,
    /// Test recall.
    pub recall: f64,
    /// RMSE of the count over positive calls (1, 2, 3 models), else null.
    pub rmse: Option<f64>,
    /// 95 % Wilson interval of the precision.
    pub precision_ci: [f64; 2],
    /// Test rows.
    pub samples: usize,
    /// The paper's precision (fraction).
    pub paper_precision: f64,
    /// The paper's RMSE.
    pub paper_rmse: Option<f64>,
}

/// One Table III row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table3Row {
    /// The cell and its lifts, transfers and success (physics, or assumed for the ideal row).
    #[serde(flatten)]
    pub outcome: CellOutcome,
    /// The MDP's exact expected lifts of the same policy on the measured model.
    #[serde(with = "super::cache::inf_as_null")]
    pub model_expected_lifts: f64,
    /// The same for transfers.
    #[serde(with = "super::cache::inf_as_null")]
    pub model_expected_transfers: f64,
    /// The model's probability of reaching the target.
    pub model_expected_success: f64,
    /// Robot time per episode (physics steps x step length), s; null for the ideal row.
    pub robot_time_s: Option<Estimate>,
    /// The paper's lifts, where it has the row.
    pub paper_lifts: Option<f64>,
    /// The paper's transfers, where it has the row.
    pub paper_transfers: Option<f64>,
    /// Objects per episode that fell out of the hand in a carry (physics rows): what the
    /// model does not know, one cause of the model error.
    pub dropped_per_episode: Option<f64>,
    /// Bin shakes per episode after empty lifts (physics rows).
    pub shakes_per_episode: Option<f64>,
}

/// MDP-MOGT against single-object picking (the ideal 10 / 10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reduction {
    /// `sfr` or `models`.
    pub routine: String,
    /// `sim` or `real`.
    pub domain: String,
    /// 100 (1 - MDP lifts / 10 per target 10), %.
    pub lifts_pct: f64,
    /// The same for transfers, %.
    pub transfers_pct: f64,
    /// The paper's (58 % lifts, 59 % transfers; estimation models, real).
    pub paper_lifts_pct: f64,
    /// The paper's transfers reduction.
    pub paper_transfers_pct: f64,
}

/// A check of the acceptance list against this run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// What is checked.
    pub name: String,
    /// Whether it holds.
    pub passed: bool,
    /// The figures behind it.
    pub detail: String,
}

/// Everything `report.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReproduceReport {
    /// The scale run.
    pub scale: Scale,
    /// Root seed.
    pub seed: u64,
    /// Target of Table III.
    pub target: u32,
    /// Domains reproduced.
    pub domains: Vec<String>,
    /// Table I (`BEPG`, `MCPG`) under the depth aim, in sim (in real when sim is not run).
    pub table1: BTreeMap<String, Table1Entry>,
    /// Table I per domain.
    pub table1_by_domain: BTreeMap<String, BTreeMap<String, Table1Entry>>,
    /// Table II: `sim` (trained) and `real` (fine-tuned) models by `models.json` name, on final
    /// labels; `sim_counterfactual` / `real_counterfactual`: the same on counterfactual labels.
    pub table2: BTreeMap<String, BTreeMap<String, Table2Entry>>,
    /// Sim -> "real" transfer on the Real test split: `sim_only`, `real_only`, `fine_tuned`,
    /// each by `models.json` name (final labels; empty without the Real domain).
    #[serde(default)]
    pub transfer: super::estimators::TransferComparison,
    /// The same comparison on counterfactual labels (the voting rule's models).
    #[serde(default)]
    pub transfer_counterfactual: super::estimators::TransferComparison,
    /// The label kind of the models the voting rule loaded (`final` or `counterfactual`).
    #[serde(default)]
    pub vote_labels: String,
    /// Table III rows.
    pub table3: Vec<Table3Row>,
    /// MDP-MOGT's reductions against single-object picking.
    pub reductions: Vec<Reduction>,
    /// The measured pmfs of the MDP grasp types per `domain_routine` (full pile).
    pub transitions: BTreeMap<String, Vec<MeasuredOutcome>>,
    /// The pile sizes (objects) the solved models' pmfs were measured on, full pile first.
    #[serde(default)]
    pub model_piles: Vec<u32>,
    /// Of the solved models' pmfs (pile-size bin x grasp type x cell), how many came from
    /// lifts inside episodes, and how many there are.
    #[serde(default)]
    pub episode_pmfs: [u32; 2],
    /// CPPG-k under `routine_end` and under the voting rule, per domain.
    #[serde(default)]
    pub vote_check: BTreeMap<String, Vec<super::vote_check::VoteCheck>>,
    /// Paired per-episode differences of the Table III cells compared (same piles).
    #[serde(default)]
    pub paired: Vec<super::paired::PairedDifference>,
    /// Acceptance checks.
    pub checks: Vec<Check>,
}

fn table1_entry(
    o: &MeasuredOutcome,
    oracle: Option<&MeasuredOutcome>,
    paper: &[f64],
) -> Table1Entry {
    Table1Entry {
        probs: o.probs.iter().map(|p| p.mean).collect(),
        mean: o.mean.mean,
        trials: o.trials,
        probs_ci: o.probs.iter().map(|p| [p.ci_low, p.ci_high]).collect(),
        mean_ci: [o.mean.ci_low, o.mean.ci_high],
        oracle: oracle.map(|x| Box::new(table1_entry(x, None, paper))),
        paper_probs: paper.to_vec(),
    }
}

fn table1_of(t: &DomainTransitions) -> BTreeMap<String, Table1Entry> {
    let mut m = BTreeMap::new();
    for o in &t.table1_depth {
        let oracle = t.table1_oracle.iter().find(|x| x.name == o.name);
        let (key, paper) = if o.name.contains("mcpg") {
            ("MCPG", &paper::TABLE1_MCPG[..])
        } else {
            ("BEPG", &paper::TABLE1_BEPG[..])
        };
        m.insert(key.to_string(), table1_entry(o, oracle, paper));
    }
    m
}

fn table2_of(file: &ModelsFile, real: bool) -> BTreeMap<String, Table2Entry> {
    let mut m = BTreeMap::new();
    for model in EstimatorModel::ALL {
        let Some(e) = file.models.get(model.name()) else {
            continue;
        };
        let (ps, pr, rs, rr) = mogt_estimators::table::paper(model);
        m.insert(
            model.name().to_string(),
            Table2Entry {
                precision: e.test.precision,
                recall: e.test.recall,
                rmse: e.test.rmse,
                precision_ci: e.test.precision_ci95,
                samples: e.test.samples,
                paper_precision: if real { pr } else { ps } / 100.0,
                paper_rmse: if real { rr } else { rs },
            },
        );
    }
    m
}

fn exact(v: f64) -> Estimate {
    Estimate {
        mean: v,
        ci_low: v,
        ci_high: v,
    }
}

/// Builds the report from the stage outputs under `out`.
///
/// # Errors
/// A missing or malformed stage output.
pub fn build(cfg: &ReproduceConfig, out: &Path) -> Result<ReproduceReport> {
    let mut table1_by_domain = BTreeMap::new();
    let mut table2 = BTreeMap::new();
    let mut table3 = Vec::new();
    let mut reductions = Vec::new();
    let mut transitions = BTreeMap::new();
    let mut model_piles = Vec::new();
    let mut episode_pmfs = [0u32; 2];
    let mut vote_check = BTreeMap::new();
    let mut records = BTreeMap::new();
    for &dom in &cfg.domains {
        let d = domain_name(dom);
        let t: DomainTransitions = read_json(&out.join("transitions").join(format!("{d}.json")))?;
        if model_piles.is_empty() {
            let full = u32::try_from(cfg.sweep.scene.pile.count).unwrap_or(u32::MAX);
            model_piles = std::iter::once(full)
                .chain(t.by_pile.iter().map(|p| p.objects))
                .collect();
        }
        table1_by_domain.insert(d.to_string(), table1_of(&t));
        vote_check.insert(d.to_string(), t.vote_check.clone());
        let (file, counterfactual) = super::domain_models(out, dom)?;
        table2.insert(d.to_string(), table2_of(&file, d == "real"));
        if let Some(file) = counterfactual {
            table2.insert(format!("{d}_counterfactual"), table2_of(&file, d == "real"));
        }
        for routine in ROUTINES {
            let cell: SolvedCell =
                read_json(&out.join("solve").join(format!("{d}_{routine}.json")))?;
            for used in cell.from_episodes.iter().flatten() {
                episode_pmfs[0] += u32::from(*used > 0);
                episode_pmfs[1] += 1;
            }
            let measured = if routine == "sfr" { &t.sfr } else { &t.models };
            transitions.insert(format!("{d}_{routine}"), measured.clone());
            let n = f64::from(cfg.target);
            table3.push(Table3Row {
                outcome: CellOutcome {
                    approach: "single_ideal".into(),
                    routine: routine.into(),
                    domain: d.into(),
                    episodes: 0,
                    lifts: exact(n),
                    transfers: exact(n),
                    success: exact(1.0),
                },
                model_expected_lifts: n,
                model_expected_transfers: n,
                model_expected_success: 1.0,
                robot_time_s: None,
                paper_lifts: Some(n),
                paper_transfers: Some(n),
                dropped_per_episode: None,
                shakes_per_episode: None,
            });
            for p in &cell.policies {
                let path = out
                    .join("evaluate")
                    .join(format!("{d}_{routine}_{}.json", p.approach));
                let c: PhysicsCell = read_json(&path)?;
                let paper = paper::table3(&p.approach, routine, d);
                let o = &c.outcome;
                if o.approach != p.approach || o.routine != routine || o.domain != d {
                    return Err(crate::error::Error::Invalid {
                        field: path.display().to_string(),
                        reason: format!(
                            "holds cell {}/{}/{}, expected {}/{routine}/{d}",
                            o.domain, o.routine, o.approach, p.approach
                        ),
                    });
                }
                table3.push(Table3Row {
                    outcome: o.clone(),
                    model_expected_lifts: p.expected_lifts,
                    model_expected_transfers: p.expected_transfers,
                    model_expected_success: p.success_probability,
                    robot_time_s: Some(c.robot_time_s),
                    paper_lifts: paper.map(|x| x.1),
                    paper_transfers: paper.map(|x| x.0),
                    dropped_per_episode: Some(c.summary.mean_dropped),
                    shakes_per_episode: Some(c.summary.mean_shakes),
                });
                records.insert(
                    super::paired::CellKey::new(&p.approach, routine, d),
                    c.records,
                );
                if p.approach == "mdp" {
                    reductions.push(Reduction {
                        routine: routine.into(),
                        domain: d.into(),
                        lifts_pct: 100.0 * (1.0 - c.outcome.lifts.mean / n),
                        transfers_pct: 100.0 * (1.0 - c.outcome.transfers.mean / n),
                        paper_lifts_pct: paper::REDUCTION.1,
                        paper_transfers_pct: paper::REDUCTION.0,
                    });
                }
            }
        }
    }
    let primary = if cfg.has(mogt_envs::world::Domain::Sim) {
        "sim"
    } else {
        "real"
    };
    let table1 = table1_by_domain.get(primary).cloned().unwrap_or_default();
    let types = mogt_envs::grasp::GraspTypes::load(&out.join("select").join("grasps.json"))?;
    let mut report = ReproduceReport {
        scale: cfg.scale,
        seed: cfg.seed,
        target: cfg.target,
        domains: cfg
            .domains
            .iter()
            .map(|&d| domain_name(d).to_string())
            .collect(),
        table1,
        table1_by_domain,
        table2,
        transfer: read_if_exists(&out.join("finetune").join("transfer.json"))?,
        transfer_counterfactual: read_if_exists(
            &out.join("finetune").join("transfer_counterfactual.json"),
        )?,
        vote_labels: cfg.transitions.vote_labels.as_str().to_string(),
        table3,
        reductions,
        transitions,
        model_piles,
        episode_pmfs,
        vote_check,
        paired: Vec::new(),
        checks: Vec::new(),
    };
    report.paired = super::paired::comparisons(&report.domains, &records);
    report.checks = super::checks::checks(&report, &types);
    Ok(report)
}

/// `path`'s JSON, or the default when there is no such file.
fn read_if_exists<T: serde::de::DeserializeOwned + Default>(path: &Path) -> Result<T> {
    if path.exists() {
        read_json(path)
    } else {
        Ok(T::default())
    }
}

/// Writes `report.json`, `report.md` and `figures/` under `out`.
///
/// # Errors
/// Encoding, drawing or I/O errors.
pub fn write(report: &ReproduceReport, out: &Path) -> Result<()> {
    write_json(&out.join("report.json"), report)?;
    let md = super::tables::markdown(report);
    crate::report::write_atomic(&out.join("report.md"), md.as_bytes())?;
    super::figures::write_all(report, &out.join("figures"), out)
}
