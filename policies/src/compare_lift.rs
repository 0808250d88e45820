//! `mogt compare` on `mogt/Lift-v0`: a learned lift decision beside the voting rule and the
//! fixed `routine_end` rule, on the same seeded episodes (episode `i` of every decider starts
//! from `substream(seed, i)`): the share of lifts holding exactly the target count, lifts per
//! episode, ticks per lift and episode success, each with its 95 % interval (docs/policies.md).

use std::path::{Path, PathBuf};

use mogt_envs::api::Env;
use mogt_envs::envs::{LiftConfig, LiftEnv};
use mogt_envs::grasp::estimator::load_estimator;
use mogt_envs::grasp::voting::{Vote, VoteAction, VoteTarget, Voter};
use mogt_envs::registry;
use mogt_mdp::montecarlo::Estimate;
use mogt_mdp::seed::substream;
use serde::{Deserialize, Serialize};

use crate::compare::PolicySpec;
use crate::error::{Result, invalid};
use crate::learned::LearnedPolicy;

/// The env id this harness runs.
pub const LIFT_ENV: &str = "mogt/Lift-v0";

/// Lift-v0's decisions.
const CONTINUE: i64 = 0;
const LIFT: i64 = 1;
const REGRASP: i64 = 2;

/// What to compare on `mogt/Lift-v0`.
#[derive(Debug, Clone)]
pub struct LiftCompareOptions {
    /// The env config (`null`: the first POLICY_DIR's, else the default).
    pub config: serde_json::Value,
    /// The deciders, in report order.
    pub policies: Vec<PolicySpec>,
    /// The voting rule's models directory (`mogt train`).
    pub models: Option<PathBuf>,
    /// The voting rule's target [default: exactly the env's target count].
    pub vote_target: Option<VoteTarget>,
    /// Consecutive non-zero ticks the vote needs (paper: 3).
    pub consecutive: u32,
    /// Re-grasps the vote may take before lifting anyway.
    pub max_regrasps: u32,
    /// Episodes per decider.
    pub episodes: u64,
    /// Root seed.
    pub seed: u64,
}

/// One decider's measured statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LiftResult {
    /// `routine_end`, `voting` or the POLICY_DIR's name.
    pub name: String,
    /// Episodes run.
    pub episodes: u64,
    /// Lifts over all episodes.
    pub lifts_total: u64,
    /// Share of lifts holding exactly the target count (Wilson 95 %).
    pub p_exact: Estimate,
    /// Lifts per episode.
    pub lifts: Estimate,
    /// Control ticks per lift (continue and re-open steps before it).
    pub ticks_per_lift: Estimate,
    /// Re-grasps per episode.
    pub regrasps: Estimate,
    /// Share of episodes ending in a successful lift before truncation (Wilson 95 %).
    pub success: Estimate,
    /// `histogram[k]` = lifts that held k objects.
    pub histogram: Vec<u64>,
}

/// The whole comparison (`compare.json` on `mogt/Lift-v0`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LiftCompareReport {
    /// Always [`LIFT_ENV`].
    pub env: String,
    /// The env config used (defaults filled in).
    pub config: serde_json::Value,
    /// The target count of a successful lift.
    pub target_count: u32,
    /// Episodes per decider.
    pub episodes: u64,
    /// Root seed.
    pub seed: u64,
    /// One entry per decider, in the order given.
    pub policies: Vec<LiftResult>,
}

/// A decider at run time.
enum Decider {
    RoutineEnd,
    Voting(Voter, Vote),
    Learned(LearnedPolicy),
}

impl Decider {
    /// The decision for `obs` on `env` (whose routine state the rules read).
    fn decide(&mut self, env: &LiftEnv, obs: &[f32]) -> Result<i64> {
        Ok(match self {
            Self::RoutineEnd => {
                if env.routine_done() {
                    LIFT
                } else {
                    CONTINUE
                }
            }
            Self::Voting(voter, vote) => {
                if env.routine_done() {
                    match vote.routine_ended() {
                        VoteAction::Regrasp => REGRASP,
                        _ => LIFT,
                    }
                } else {
                    match voter.tick_features(vote, obs)? {
                        VoteAction::Continue => CONTINUE,
                        VoteAction::Lift => LIFT,
                        VoteAction::Regrasp => REGRASP,
                    }
                }
            }
            Self::Learned(p) => {
                let mut a = [0i64];
                p.greedy(obs, &mut a)?;
                a[0]
            }
        })
    }

    /// A new attempt began (episode start, or after a lift that missed the target).
    fn new_attempt(&mut self) {
        if let Self::Voting(voter, vote) = self {
            *vote = voter.start();
        }
    }
}

/// Running sums of one decider.
#[derive(Default)]
struct Tally {
    lifts: u64,
    exact: u64,
    successes: u64,
    lift_counts: (f64, f64),
    /// Ticks before each lift (one sample per lift: `lifts` of them).
    tick_counts: (f64, f64),
    regrasps: (f64, f64),
    histogram: Vec<u64>,
}

fn add(acc: &mut (f64, f64), x: f64) {
    acc.0 += x;
    acc.1 += x * x;
}

/// Runs the comparison.
///
/// # Errors
/// Unknown or mismatched policies, `voting` without models, env or estimator failures.
pub fn compare_lift(opts: &LiftCompareOptions) -> Result<LiftCompareReport> {
    if opts.policies.is_empty() {
        return Err(invalid("policies", "name at least one policy"));
    }
    // POLICY_DIRs are loaded once, first: the first one's config is the default.
    let mut learned = Vec::with_capacity(opts.policies.len());
    let mut config = opts.config.clone();
    for spec in &opts.policies {
        let PolicySpec::Dir(p) = spec else {
            learned.push(None);
            continue;
        };
        let l = LearnedPolicy::load(p)?;
        if l.file().env != LIFT_ENV {
            return Err(invalid(
                "policies",
                format!(
                    "{} was trained on {}, not {LIFT_ENV}",
                    p.display(),
                    l.file().env
                ),
            ));
        }
        if config.is_null() {
            config = l.file().env_config.clone();
        }
        learned.push(Some(l));
    }
    let cfg: LiftConfig = registry::parse_config(LIFT_ENV, &config)?;
    let mut deciders = Vec::with_capacity(opts.policies.len());
    for (spec, loaded) in opts.policies.iter().zip(learned) {
        deciders.push(match (spec, loaded) {
            (PolicySpec::RoutineEnd, _) => ("routine_end".to_string(), Decider::RoutineEnd),
            (PolicySpec::Voting, _) => {
                let dir = opts.models.as_deref().ok_or_else(|| {
                    invalid(
                        "models",
                        "`voting` needs the models directory (--models DIR)",
                    )
                })?;
                let voter = voter(dir, opts, cfg.target_count)?;
                let vote = voter.start();
                ("voting".to_string(), Decider::Voting(voter, vote))
            }
            (PolicySpec::Dir(_), Some(l)) => {
                (mogt_mdp::Policy::name(&l).to_string(), Decider::Learned(l))
            }
            (other, _) => {
                return Err(invalid(
                    "policies",
                    format!("`{other}` runs on the transfer envs, not {LIFT_ENV}"),
                ));
            }
        });
    }
    let mut env = LiftEnv::new(cfg.clone())?;
    let mut policies = Vec::with_capacity(deciders.len());
    for (name, mut d) in deciders {
        let t = run_decider(&mut env, &mut d, opts, cfg.target_count as usize)?;
        policies.push(result(name, opts.episodes, t));
    }
    Ok(LiftCompareReport {
        env: LIFT_ENV.into(),
        config: serde_json::to_value(&cfg).map_err(|e| invalid("config", e.to_string()))?,
        target_count: cfg.target_count,
        episodes: opts.episodes,
        seed: opts.seed,
        policies,
    })
}

fn voter(dir: &Path, opts: &LiftCompareOptions, target_count: u32) -> Result<Voter> {
    let target = opts
        .vote_target
        .unwrap_or(VoteTarget::Exactly(target_count));
    Ok(Voter::new(
        load_estimator(dir)?,
        target,
        opts.consecutive,
        opts.max_regrasps,
    )?)
}

/// Runs `opts.episodes` episodes of one decider.
fn run_decider(
    env: &mut LiftEnv,
    d: &mut Decider,
    opts: &LiftCompareOptions,
    target: usize,
) -> Result<Tally> {
    let mut t = Tally::default();
    for i in 0..opts.episodes {
        let (mut obs, _) = env.reset(Some(substream(opts.seed, i)), None)?;
        d.new_attempt();
        let (mut lifts, mut regrasps, mut ticks) = (0u64, 0u64, 0u64);
        loop {
            let a = d.decide(env, obs.as_ref())?;
            let a = usize::try_from(a)
                .ok()
                .filter(|&x| x < 3)
                .ok_or_else(|| invalid("policy", format!("decision {a} is not 0, 1 or 2")))?;
            let step = env.step(&a)?;
            obs = step.obs;
            if a == LIFT as usize {
                lifts += 1;
                let held = step.info.get("lifted").unwrap_or(0.0) as usize;
                if t.histogram.len() <= held {
                    t.histogram.resize(held + 1, 0);
                }
                t.histogram[held] += 1;
                if held == target {
                    t.exact += 1;
                }
                add(&mut t.tick_counts, ticks as f64);
                ticks = 0;
                if !step.done() {
                    d.new_attempt();
                }
            } else {
                ticks += 1;
                if a == REGRASP as usize {
                    regrasps += 1;
                }
            }
            if step.done() {
                if step.terminated {
                    t.successes += 1;
                }
                break;
            }
        }
        t.lifts += lifts;
        add(&mut t.lift_counts, lifts as f64);
        add(&mut t.regrasps, regrasps as f64);
    }
    Ok(t)
}

fn result(name: String, episodes: u64, t: Tally) -> LiftResult {
    LiftResult {
        name,
        episodes,
        lifts_total: t.lifts,
        p_exact: Estimate::wilson(t.exact, t.lifts),
        lifts: Estimate::from_moments(t.lift_counts.0, t.lift_counts.1, episodes),
        ticks_per_lift: Estimate::from_moments(t.tick_counts.0, t.tick_counts.1, t.lifts),
        regrasps: Estimate::from_moments(t.regrasps.0, t.regrasps.1, episodes),
        success: Estimate::wilson(t.successes, episodes),
        histogram: t.histogram,
    }
}

/// The report as a markdown table.
#[must_use]
pub fn markdown(r: &LiftCompareReport) -> String {
    use std::fmt::Write as _;
    let ci =
        |e: &Estimate, d: usize| format!("{:.d$} [{:.d$}, {:.d$}]", e.mean, e.ci_low, e.ci_high);
    let pct = Estimate::percent;
    let mut s = format!(
        "{} episodes per decider on {LIFT_ENV} (target {} objects), seed {}\n\n\
         | decider | P(exactly {}) per lift | lifts / episode | ticks / lift | re-grasps / episode | success | lifts |\n\
         |---|---|---|---|---|---|---|\n",
        r.episodes, r.target_count, r.seed, r.target_count
    );
    for p in &r.policies {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            p.name,
            pct(&p.p_exact),
            ci(&p.lifts, 2),
            ci(&p.ticks_per_lift, 1),
            ci(&p.regrasps, 2),
            pct(&p.success),
            p.lifts_total
        );
    }
    s
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use mogt_envs::envs::PhysicsEnvConfig;

    fn opts(policies: Vec<PolicySpec>, episodes: u64) -> LiftCompareOptions {
        let cfg = LiftConfig {
            physics: PhysicsEnvConfig::small(),
            max_steps: 80,
            target_count: 1,
            ..LiftConfig::default()
        };
        LiftCompareOptions {
            config: serde_json::to_value(cfg).unwrap(),
            policies,
            models: None,
            vote_target: None,
            consecutive: 3,
            max_regrasps: 2,
            episodes,
            seed: 5,
        }
    }

    #[test]
    fn routine_end_tallies_are_consistent_and_seeded() {
        let o = opts(vec![PolicySpec::RoutineEnd, PolicySpec::RoutineEnd], 3);
        let r = compare_lift(&o).unwrap();
        assert_eq!(r.policies.len(), 2);
        let p = &r.policies[0];
        // The same episodes for both entries: the same decider gives the same numbers.
        assert_eq!(p, &r.policies[1]);
        assert_eq!(p.histogram.iter().sum::<u64>(), p.lifts_total);
        assert!(
            p.lifts_total >= 1,
            "routine_end lifts at the end of every synergy"
        );
        let exact = p.histogram.get(1).copied().unwrap_or(0);
        assert!((p.p_exact.mean - exact as f64 / p.lifts_total as f64).abs() < 1e-12);
        assert!((p.lifts.mean - p.lifts_total as f64 / 3.0).abs() < 1e-12);
        // A lift with exactly the target ends the episode: one such lift per success.
        assert!((p.success.mean * 3.0 - exact as f64).abs() < 1e-9);
        assert!(p.ticks_per_lift.mean > 0.0);
        assert_eq!(compare_lift(&o).unwrap(), r);
        assert!(markdown(&r).contains("| routine_end |"));
    }

    #[test]
    fn voting_needs_models_and_specs_parse() {
        let e = compare_lift(&opts(vec![PolicySpec::Voting], 1)).unwrap_err();
        assert!(e.to_string().contains("models"), "{e}");
        assert_eq!("voting".parse::<PolicySpec>().unwrap(), PolicySpec::Voting);
        assert_eq!(
            " routine_end".parse::<PolicySpec>().unwrap(),
            PolicySpec::RoutineEnd
        );
        assert!("".parse::<PolicySpec>().is_err());
        let e = compare_lift(&opts(vec![PolicySpec::Optimal], 1)).unwrap_err();
        assert!(e.to_string().contains("transfer envs"), "{e}");
        assert!(compare_lift(&opts(vec![], 1)).is_err());
    }
}
