//! The voting rule against `routine_end` on the CPPG grasps (the report's check that with
//! voting CPPG-k holds exactly k in a larger share of lifts, docs/reproduce.md): each CPPG-k runs `trials` times under
//! both rules on the same settled piles, without carrying, and the shares of lifts holding
//! exactly k are compared with their Wilson 95 % intervals, beside the mean re-grasps and
//! ticks per lift (docs/estimators.md, "Voting lift rule").

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::atomic::{AtomicU64, Ordering};

use super::transitions::measure_rule_then;
use crate::error::Result;
use mogt_envs::envs::LiftRule;
use mogt_envs::grasp::{GraspRole, GraspTypes};
use mogt_envs::world::SceneConfig;
use mogt_mdp::Estimate;
use serde::{Deserialize, Serialize};

/// One rule's trials of one grasp type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RuleSummary {
    /// Trials run.
    pub trials: u32,
    /// Share of lifts holding exactly the type's k, with its Wilson 95 % interval.
    pub share: Estimate,
    /// Mean count held.
    pub mean_held: f64,
    /// Mean re-grasps per lift.
    pub mean_regrasps: f64,
    /// Mean control ticks per lift (synergy runs and re-openings).
    pub mean_ticks: f64,
    /// Share of lifts the rule decided (0 for `routine_end`).
    pub decided_share: f64,
}

/// CPPG-k under `routine_end` and under the voting rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VoteCheck {
    /// The grasp type's name.
    pub name: String,
    /// Its k.
    pub target: u32,
    /// Under `routine_end`.
    pub routine_end: RuleSummary,
    /// Under the voting rule.
    pub voting: RuleSummary,
}

impl VoteCheck {
    /// Whether voting holds exactly k more often, with the intervals apart.
    #[must_use]
    pub fn voting_better(&self) -> bool {
        self.voting.share.ci_low > self.routine_end.share.ci_high
    }
}

/// Runs every CPPG of `types` `trials` times under `routine_end` and under `voting`, trial `t`
/// on settled pile `t` of worlds of `scene` (world seed `seed`); independent of the thread
/// count.
///
/// # Errors
/// A bad rule or models directory, or a failed trial.
pub fn measure(
    scene: &SceneConfig,
    types: &GraspTypes,
    voting: &LiftRule,
    trials: u32,
    seed: u64,
) -> Result<Vec<VoteCheck>> {
    let mut out = Vec::new();
    for g in &types.grasps {
        let GraspRole::Cppg { target } = g.role else {
            continue;
        };
        let mut one = types.clone();
        one.grasps.retain(|x| x.name == g.name);
        let run = |rule: &LiftRule| summarise(scene, &one, rule, target, trials, seed);
        out.push(VoteCheck {
            name: g.name.clone(),
            target,
            routine_end: run(&LiftRule::RoutineEnd)?,
            voting: run(voting)?,
        });
    }
    Ok(out)
}

fn summarise(
    scene: &SceneConfig,
    one: &GraspTypes,
    rule: &LiftRule,
    k: u32,
    trials: u32,
    seed: u64,
) -> Result<RuleSummary> {
    // Integer sums: the same whatever order the workers add them in.
    let (regrasps, ticks, decided) = (AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0));
    let outcomes = measure_rule_then(scene, one, rule, trials, seed, |_, t| {
        regrasps.fetch_add(u64::from(t.grasp.regrasps), Ordering::Relaxed);
        ticks.fetch_add(u64::from(t.grasp.ticks), Ordering::Relaxed);
        decided.fetch_add(u64::from(t.grasp.decided), Ordering::Relaxed);
        Ok(None)
    })?;
    let o = &outcomes[0];
    let n = f64::from(o.trials.max(1));
    let hits = o.counts.get(k as usize).copied().unwrap_or(0);
    let per = |a: &AtomicU64| a.load(Ordering::Relaxed) as f64 / n;
    Ok(RuleSummary {
        trials: o.trials,
        share: Estimate::wilson(u64::from(hits), u64::from(o.trials)),
        mean_held: o.mean.mean,
        mean_regrasps: per(&regrasps),
        mean_ticks: per(&ticks),
        decided_share: per(&decided),
    })
}

/// The report's table: per domain and CPPG-k, both rules' share of exact-k lifts.
pub fn markdown(s: &mut String, by_domain: &BTreeMap<String, Vec<VoteCheck>>) {
    if by_domain.values().all(Vec::is_empty) {
        return;
    }
    let _ = writeln!(
        s,
        "\n### Voting vs routine_end: share of lifts holding exactly k (same piles, no carry)\n"
    );
    let _ = writeln!(
        s,
        "| domain | grasp | trials | routine_end [95 % CI] | voting [95 % CI] | intervals apart | \
         mean held (routine_end / voting) | re-grasps per lift | ticks per lift (routine_end / voting) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    let pct = Estimate::percent;
    for (d, checks) in by_domain {
        for c in checks {
            let (a, b) = (&c.routine_end, &c.voting);
            let _ = writeln!(
                s,
                "| {d} | {} | {} | {} | {} | {} | {:.2} / {:.2} | {:.2} | {:.1} / {:.1} |",
                c.name,
                b.trials,
                pct(&a.share),
                pct(&b.share),
                if c.voting_better() { "yes" } else { "no" },
                a.mean_held,
                b.mean_held,
                b.mean_regrasps,
                a.mean_ticks,
                b.mean_ticks
            );
        }
    }
}

/// The acceptance check on the sim domain's checks: (name, passed, detail); none without
/// them.
#[must_use]
pub fn acceptance(by_domain: &BTreeMap<String, Vec<VoteCheck>>) -> Option<(String, bool, String)> {
    let checks = by_domain.get("sim").filter(|c| !c.is_empty())?;
    let better: Vec<&str> = checks
        .iter()
        .filter(|c| c.voting_better())
        .map(|c| c.name.as_str())
        .collect();
    let trials = checks.iter().map(|c| c.voting.trials).min().unwrap_or(0);
    let detail = checks
        .iter()
        .map(|c| {
            format!(
                "{} {:.1} vs {:.1} %",
                c.name,
                100.0 * c.voting.share.mean,
                100.0 * c.routine_end.share.mean
            )
        })
        .collect::<Vec<_>>()
        .join(", ");
    Some((
        format!(
            "voting holds exactly k more often than routine_end, 95 % CIs apart, for >= 2 of the \
             CPPGs (sim, {trials} trials each)"
        ),
        better.len() >= 2 && trials >= 200,
        format!("{} of {}: {detail}", better.len(), checks.len()),
    ))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn summary(low: f64, high: f64) -> RuleSummary {
        RuleSummary {
            trials: 10,
            share: Estimate {
                mean: 0.5 * (low + high),
                ci_low: low,
                ci_high: high,
            },
            mean_held: 1.0,
            mean_regrasps: 0.0,
            mean_ticks: 10.0,
            decided_share: 0.0,
        }
    }

    #[test]
    fn voting_is_better_only_with_the_intervals_apart() {
        let c = |v: (f64, f64)| VoteCheck {
            name: "cppg1".into(),
            target: 1,
            routine_end: summary(0.6, 0.74),
            voting: summary(v.0, v.1),
        };
        assert!(c((0.75, 0.9)).voting_better());
        assert!(!c((0.7, 0.9)).voting_better(), "overlapping");
        assert!(!c((0.4, 0.5)).voting_better(), "worse");
        let mut by = BTreeMap::new();
        by.insert("sim".to_string(), vec![c((0.75, 0.9)), c((0.7, 0.9))]);
        let (_, passed, detail) = acceptance(&by).unwrap();
        assert!(!passed, "1 of 2, and 10 trials: {detail}");
        assert!(detail.starts_with("1 of 2"), "{detail}");
        let mut md = String::new();
        markdown(&mut md, &by);
        assert!(
            md.contains("| sim | cppg1 | 10 |") && md.contains("| yes |"),
            "{md}"
        );
        assert!(acceptance(&BTreeMap::new()).is_none());
    }

    #[test]
    fn routine_end_trials_are_counted_per_cppg_and_thread_independent() {
        let mut scene = SceneConfig::default();
        scene.pile.count = 8;
        scene.pile.cache_size = 2;
        let types = GraspTypes::default();
        let run = || measure(&scene, &types, &LiftRule::RoutineEnd, 2, 3).unwrap();
        let a = mogt_envs::threads::with_threads(Some(1), run).unwrap();
        let b = mogt_envs::threads::with_threads(Some(2), run).unwrap();
        assert_eq!(a, b);
        let names: Vec<&str> = a.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["cppg1", "cppg2", "cppg3"]);
        for c in &a {
            assert_eq!(c.routine_end, c.voting, "same rule, same piles");
            assert_eq!(c.routine_end.trials, 2);
            assert_eq!(c.routine_end.decided_share, 0.0);
            assert!(c.routine_end.mean_ticks > 0.0);
        }
    }
}
