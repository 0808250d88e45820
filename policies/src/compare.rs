//! One harness for every transfer policy: each runs the same seeded episodes of one env
//! (episode i is reset with `substream(seed, i)` for every policy: common random numbers),
//! giving mean lifts, transfers and success with 95 % intervals; on the model-backed env with
//! a plain model, also every policy's exact statistics from its greedy table and the regret
//! against the value-iteration optimum.

use std::path::PathBuf;

use mogt_envs::envs::transfer_model::{LoadedModel, TransferModelConfig, transfer_state_of};
use mogt_envs::registry;
use mogt_mdp::montecarlo::Estimate;
use mogt_mdp::seed::substream;
use mogt_mdp::{
    MogtMdp, NaivePolicy, Policy, SinglePolicy, TablePolicy, policy_stats, policy_values, tabulate,
};
use serde::{Deserialize, Serialize};

use crate::env_facts::MODEL_ENV;
use crate::error::{Result, invalid};
use crate::learned::LearnedPolicy;
use mogt_envs::api::ActionRef;

/// A policy named on the command line. The transfer envs run `optimal`, `naive`, `single`;
/// `mogt/Lift-v0` runs `routine_end` and `voting` ([`crate::compare_lift`]); both run POLICY_DIRs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PolicySpec {
    /// Value iteration's optimum (solved exactly).
    Optimal,
    /// The paper's naive multi-object approach.
    Naive,
    /// Single-object transfer.
    Single,
    /// Lift when the synergy ends (`mogt/Lift-v0`).
    RoutineEnd,
    /// The voting rule over trained estimators (`mogt/Lift-v0`).
    Voting,
    /// A POLICY_DIR.
    Dir(PathBuf),
}

impl std::fmt::Display for PolicySpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Optimal => f.write_str("optimal"),
            Self::Naive => f.write_str("naive"),
            Self::Single => f.write_str("single"),
            Self::RoutineEnd => f.write_str("routine_end"),
            Self::Voting => f.write_str("voting"),
            Self::Dir(p) => write!(f, "{}", p.display()),
        }
    }
}

impl std::str::FromStr for PolicySpec {
    type Err = crate::error::PolicyError;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s.trim() {
            "optimal" => Self::Optimal,
            "naive" => Self::Naive,
            "single" => Self::Single,
            "routine_end" => Self::RoutineEnd,
            "voting" => Self::Voting,
            "" => return Err(invalid("policies", "an empty entry")),
            p => Self::Dir(p.into()),
        })
    }
}

/// What to compare.
#[derive(Debug, Clone)]
pub struct CompareOptions {
    /// Env id.
    pub env: String,
    /// Env config (null = the first POLICY_DIR's, else the env's defaults).
    pub config: serde_json::Value,
    /// The policies.
    pub policies: Vec<PolicySpec>,
    /// Episodes per policy.
    pub episodes: u64,
    /// Root seed.
    pub seed: u64,
}

/// Exact statistics from the start state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExactStats {
    /// Expected lifts.
    pub expected_lifts: f64,
    /// Expected transfers.
    pub expected_transfers: f64,
    /// Probability of reaching the goal.
    pub success_probability: f64,
    /// Discounted value V(0).
    pub value: f64,
}

/// A policy's distance from the optimum (exact).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Regret {
    /// Expected lifts minus the optimum's.
    pub lifts: f64,
    /// `lifts` relative to the optimum's expected lifts.
    pub lifts_relative: f64,
    /// The optimum's V(0) minus the policy's.
    pub value: f64,
}

/// One policy's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyResult {
    /// Name (optimal, naive, single, or the POLICY_DIR's name).
    pub name: String,
    /// The algorithm of a learned policy.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub algo: Option<String>,
    /// Episodes run.
    pub episodes: u64,
    /// Lifts per episode.
    pub lifts: Estimate,
    /// Transfers per episode.
    pub transfers: Estimate,
    /// Success rate (Wilson interval).
    pub success: Estimate,
    /// Episodes cut by the env's step limit.
    pub truncated: u64,
    /// Exact statistics (model-backed env with a plain model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exact: Option<ExactStats>,
    /// Exact regret against the optimum.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regret: Option<Regret>,
    /// The action per transferred count s = 0..n-1 (model-backed env).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actions: Option<Vec<String>>,
}

/// The comparison (`compare.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompareReport {
    /// Env id.
    pub env: String,
    /// Env config used.
    pub config: serde_json::Value,
    /// Episodes per policy.
    pub episodes: u64,
    /// Root seed.
    pub seed: u64,
    /// The optimum's exact statistics (model-backed env with a plain model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimal: Option<ExactStats>,
    /// One entry per policy, in the order given.
    pub policies: Vec<PolicyResult>,
}

struct Entry {
    name: String,
    algo: Option<String>,
    policy: Box<dyn Policy>,
}

/// The plain MOGT model of an env config, if the env is the model-backed one with one.
///
/// # Errors
/// A bad config.
pub fn plain_model(env: &str, config: &serde_json::Value) -> Result<Option<MogtMdp>> {
    if env != MODEL_ENV {
        return Ok(None);
    }
    let cfg: TransferModelConfig = registry::parse_config(env, config)?;
    Ok(match LoadedModel::from_config(&cfg)? {
        LoadedModel::Plain(m) => Some(m),
        LoadedModel::Pile(_) => None,
    })
}

fn exact(model: &MogtMdp, policy: &dyn Policy) -> Result<(ExactStats, Vec<String>)> {
    let table = tabulate(model, policy)?;
    let s = policy_stats(model, &table)?;
    let v = policy_values(model, &table)?;
    let names = table[..model.n() as usize]
        .iter()
        .map(|&a| model.action_name_or_err(a))
        .collect::<mogt_mdp::Result<Vec<_>>>()?;
    Ok((
        ExactStats {
            expected_lifts: s.expected_lifts[0],
            expected_transfers: s.expected_transfers[0],
            success_probability: s.success_probability[0],
            value: v[0],
        },
        names,
    ))
}

/// Runs the comparison.
///
/// # Errors
/// Unknown policies, policies trained on another env, env failures.
pub fn compare(opts: &CompareOptions) -> Result<CompareReport> {
    if opts.policies.is_empty() {
        return Err(invalid("policies", "name at least one policy"));
    }
    let mut config = opts.config.clone();
    let mut entries = Vec::new();
    let mut learned_configs = Vec::new();
    for spec in &opts.policies {
        if let PolicySpec::Dir(p) = spec {
            let l = LearnedPolicy::load(p)?;
            if l.file().env != opts.env {
                return Err(invalid(
                    "policies",
                    format!(
                        "{} was trained on {}, not {}",
                        p.display(),
                        l.file().env,
                        opts.env
                    ),
                ));
            }
            learned_configs.push(l.file().env_config.clone());
            entries.push((spec.clone(), Some(l)));
        } else {
            entries.push((spec.clone(), None));
        }
    }
    if config.is_null() {
        config = learned_configs
            .first()
            .cloned()
            .unwrap_or(serde_json::Value::Null);
    }
    let model = plain_model(&opts.env, &config)?;
    let need_model = |what: &str| {
        invalid(
            "policies",
            format!("`{what}` needs {MODEL_ENV} with a plain model (MODEL.json) in the config"),
        )
    };
    let mut list: Vec<Entry> = Vec::new();
    for (spec, learned) in entries {
        let (name, algo, policy): (String, Option<String>, Box<dyn Policy>) = match spec {
            PolicySpec::Optimal => {
                let m = model.as_ref().ok_or_else(|| need_model("optimal"))?;
                let sol = mogt_mdp::solve::exact(m)?;
                (
                    "optimal".into(),
                    None,
                    Box::new(TablePolicy::optimal(m, &sol)),
                )
            }
            PolicySpec::Naive => {
                let m = model.as_ref().ok_or_else(|| need_model("naive"))?;
                (
                    "naive".into(),
                    None,
                    Box::new(NaivePolicy::new(m.actions())?),
                )
            }
            PolicySpec::Single => {
                let m = model.as_ref().ok_or_else(|| need_model("single"))?;
                (
                    "single".into(),
                    None,
                    Box::new(SinglePolicy::new(m.actions())?),
                )
            }
            PolicySpec::RoutineEnd | PolicySpec::Voting => {
                return Err(invalid(
                    "policies",
                    format!("`{spec}` is a lift rule: it runs on mogt/Lift-v0"),
                ));
            }
            PolicySpec::Dir(_) => {
                let l = learned.ok_or_else(|| invalid("policies", "a POLICY_DIR did not load"))?;
                (
                    l.name().to_string(),
                    Some(l.file().algo.as_str().to_string()),
                    Box::new(l),
                )
            }
        };
        list.push(Entry { name, algo, policy });
    }
    let optimal = match &model {
        Some(m) => {
            let sol = mogt_mdp::solve::exact(m)?;
            Some(exact(m, &TablePolicy::optimal(m, &sol))?.0)
        }
        None => None,
    };
    let mut results = Vec::with_capacity(list.len());
    for e in &list {
        let mut r = run_episodes(
            &opts.env,
            &config,
            e.policy.as_ref(),
            opts.episodes,
            opts.seed,
        )?;
        r.name.clone_from(&e.name);
        r.algo.clone_from(&e.algo);
        if let (Some(m), Some(opt)) = (&model, &optimal) {
            let (ex, names) = exact(m, e.policy.as_ref())?;
            r.regret = Some(Regret {
                lifts: ex.expected_lifts - opt.expected_lifts,
                lifts_relative: (ex.expected_lifts - opt.expected_lifts) / opt.expected_lifts,
                value: opt.value - ex.value,
            });
            r.exact = Some(ex);
            r.actions = Some(names);
        }
        results.push(r);
    }
    Ok(CompareReport {
        env: opts.env.clone(),
        config,
        episodes: opts.episodes,
        seed: opts.seed,
        optimal,
        policies: results,
    })
}

/// Runs `episodes` seeded episodes of `policy` on the env (a policy acts on the transfer state
/// read from the observation `[t, n, m]`).
///
/// # Errors
/// Env failures, or a policy that fails in a state.
pub fn run_episodes(
    env_id: &str,
    config: &serde_json::Value,
    policy: &dyn Policy,
    episodes: u64,
    seed: u64,
) -> Result<PolicyResult> {
    if episodes == 0 {
        return Err(invalid("episodes", "must be >= 1"));
    }
    let mut env = registry::make(env_id, config)?;
    let d = env.obs_dim();
    if d != 3 {
        return Err(invalid(
            "env",
            format!("{env_id} does not observe the transfer state [t, n, m]"),
        ));
    }
    let keys = env.dyn_info_keys();
    let key = |k: &str| keys.iter().position(|x| *x == k);
    let (ki, kt, ks) = (key("lifts"), key("transfers"), key("success"));
    let mut obs = [0f32; 3];
    let (mut l1, mut l2, mut t1, mut t2, mut succ, mut trunc) = (0.0, 0.0, 0.0, 0.0, 0u64, 0u64);
    for i in 0..episodes {
        env.reset_into(Some(substream(seed, i)), None, &mut obs)?;
        loop {
            let a = policy.act(&transfer_state_of(&obs))?;
            let s = env.step_into(ActionRef::Discrete(a as i64), &mut obs)?;
            if s.terminated || s.truncated {
                let v = |k: Option<usize>| k.and_then(|k| s.info.value_at(k)).unwrap_or(0.0);
                let (lifts, transfers) = (v(ki), v(kt));
                l1 += lifts;
                l2 += lifts * lifts;
                t1 += transfers;
                t2 += transfers * transfers;
                succ += u64::from(v(ks) > 0.5);
                trunc += u64::from(s.truncated);
                break;
            }
        }
    }
    Ok(PolicyResult {
        name: policy.name().to_string(),
        algo: None,
        episodes,
        lifts: Estimate::from_moments(l1, l2, episodes),
        transfers: Estimate::from_moments(t1, t2, episodes),
        success: Estimate::wilson(succ, episodes),
        truncated: trunc,
        exact: None,
        regret: None,
        actions: None,
    })
}

/// The markdown table of a comparison.
#[must_use]
pub fn markdown(r: &CompareReport) -> String {
    use std::fmt::Write as _;
    let ci =
        |e: &Estimate, p: usize| format!("{:.p$} [{:.p$}, {:.p$}]", e.mean, e.ci_low, e.ci_high);
    let mut s = format!(
        "# Policies on {} ({} episodes per policy, seed {})\n\n",
        r.env, r.episodes, r.seed
    );
    s.push_str("| policy | lifts (95 % CI) | transfers (95 % CI) | success (95 % CI) |");
    let exact = r.optimal.is_some();
    if exact {
        s.push_str(" exact lifts | exact transfers | exact success | regret (lifts) |");
    }
    s.push('\n');
    s.push_str(if exact {
        "|---|---|---|---|---|---|---|---|\n"
    } else {
        "|---|---|---|---|\n"
    });
    for p in &r.policies {
        let name = match &p.algo {
            Some(a) => format!("{} ({a})", p.name),
            None => p.name.clone(),
        };
        let _ = write!(
            s,
            "| {name} | {} | {} | {} |",
            ci(&p.lifts, 3),
            ci(&p.transfers, 3),
            ci(&p.success, 4)
        );
        if let (Some(e), Some(g)) = (&p.exact, &p.regret) {
            let _ = write!(
                s,
                " {:.4} | {:.4} | {:.4} | {:+.4} ({:+.2} %) |",
                e.expected_lifts,
                e.expected_transfers,
                e.success_probability,
                g.lifts,
                100.0 * g.lifts_relative
            );
        } else if exact {
            s.push_str(" - | - | - | - |");
        }
        s.push('\n');
    }
    s
}
