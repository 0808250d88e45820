//! The transfer model compiled into flat lookup tables for the model-backed env: one alias
//! table per (action, pile-size bucket), one binomial "kept after drops" table per
//! (action, lifted), and the reward constants of eq. 1 and the overshoot rule.

use mogt_mdp::{MogtMdp, OvershootReward, PileMdp, Semantics};

use super::alias::{self, AliasRef, AliasSlot};
use crate::api::{EnvError, EnvResult};

/// A model ready for sampling. Both the plain `MogtMdp` and the pile-aware `PileMdp` compile to
/// this form; the state is (transferred t, left in source m).
#[derive(Clone, Debug)]
pub(crate) struct CompiledModel {
    /// Target n.
    pub n: u32,
    /// Objects in the source bin at reset.
    pub source: u32,
    /// Action names.
    pub names: Vec<String>,
    /// Per-action cost subtracted from every step's reward.
    pub cost: Vec<f64>,
    /// Reward of reaching n.
    pub goal_reward: f64,
    /// Reward of a step that leaves too few objects to reach n (pile models).
    pub exhausted_penalty: f64,
    /// Overshoot reward = `over_base + over_slope * (n - t)`.
    pub over_base: f64,
    /// See `over_base`.
    pub over_slope: f64,
    /// Whether an overshoot ends the episode (`terminal` semantics).
    pub over_terminal: bool,
    /// All alias slots.
    pub slots: Vec<AliasSlot>,
    /// Lift tables, index `a * a_stride + m * m_stride`.
    pub lift: Vec<AliasRef>,
    /// See `lift`.
    pub a_stride: usize,
    /// See `lift` (0 when no pmf depends on the pile).
    pub m_stride: usize,
    /// Kept-after-drop tables, index `a * keep_stride + k` (empty without drops).
    pub keep: Vec<AliasRef>,
    /// See `keep`.
    pub keep_stride: usize,
    /// Whether any action drops objects.
    pub has_drops: bool,
}

fn over_consts(r: OvershootReward, penalty: f64) -> (f64, f64) {
    match r {
        OvershootReward::Penalty => (penalty, 0.0),
        OvershootReward::State => (0.0, -1.0),
        OvershootReward::StatePenalty => (penalty, -1.0),
        // A future rule this env does not know: refuse at compile time of the table.
        #[allow(unreachable_patterns)]
        _ => (f64::NAN, f64::NAN),
    }
}

/// Binomial(k, keep) pmf.
fn binomial_pmf(k: usize, keep: f64) -> Vec<f64> {
    let mut p = vec![0.0; k + 1];
    let mut c = 1.0f64;
    for (j, pj) in p.iter_mut().enumerate() {
        if j > 0 {
            c = c * (k - j + 1) as f64 / j as f64;
        }
        *pj = c * keep.powi(j as i32) * (1.0 - keep).powi((k - j) as i32);
    }
    p
}

impl CompiledModel {
    /// Compiles a plain model with `pile` objects in the source bin (`pile >= n`; use
    /// `n + k_max` so that the pile never limits a lift and the env is exactly the MDP).
    pub fn from_mogt(model: &MogtMdp, pile: u32) -> EnvResult<Self> {
        let n = model.n();
        if pile < n {
            return Err(EnvError::config(
                "pile_size",
                format!("{pile} objects cannot reach the target n = {n}"),
            ));
        }
        let mut slots = Vec::new();
        let lift: Vec<AliasRef> = model
            .actions()
            .iter()
            .map(|a| alias::build(&a.probs, &mut slots))
            .collect();
        let (over_base, over_slope) =
            over_consts(model.overshoot_reward(), model.overshoot_penalty());
        Ok(Self {
            n,
            source: pile,
            names: model.actions().iter().map(|a| a.name.clone()).collect(),
            cost: model.actions().iter().map(|a| a.cost).collect(),
            goal_reward: model.goal_reward(),
            exhausted_penalty: model.overshoot_penalty(),
            over_base,
            over_slope,
            over_terminal: model.semantics() == Semantics::Terminal,
            slots,
            lift,
            a_stride: 1,
            m_stride: 0,
            keep: Vec::new(),
            keep_stride: 0,
            has_drops: false,
        })
    }

    /// Compiles a pile-aware model.
    pub fn from_pile(model: &PileMdp) -> EnvResult<Self> {
        let spec = model.spec();
        let source = model.source();
        let na = spec.actions.len();
        let depends = spec.actions.iter().any(|a| !a.by_source.is_empty());
        let mut slots = Vec::new();
        let mut lift = Vec::new();
        let (a_stride, m_stride) = if depends {
            (source as usize + 1, 1)
        } else {
            (1, 0)
        };
        for (ai, act) in spec.actions.iter().enumerate() {
            // One table per distinct pmf of this action (default + each by_source entry).
            let mut built: Vec<(*const f64, AliasRef)> = Vec::new();
            let mut get = |p: &[f64], slots: &mut Vec<AliasSlot>| -> AliasRef {
                if let Some((_, r)) = built.iter().find(|(ptr, _)| std::ptr::eq(*ptr, p.as_ptr())) {
                    return *r;
                }
                let r = alias::build(p, slots);
                built.push((p.as_ptr(), r));
                r
            };
            if depends {
                for m in 0..=source {
                    let p = model.pmf(ai, m);
                    lift.push(get(p, &mut slots));
                }
            } else {
                lift.push(get(&act.probs, &mut slots));
            }
        }
        let k_max = spec
            .actions
            .iter()
            .flat_map(|a| std::iter::once(&a.probs).chain(a.by_source.iter().map(|t| &t.probs)))
            .map(|p| p.len().saturating_sub(1))
            .max()
            .unwrap_or(0) as u32;
        let has_drops = spec.actions.iter().any(|a| a.drop_probability > 0.0);
        let keep_stride = k_max as usize + 1;
        let mut keep = Vec::new();
        if has_drops {
            for act in &spec.actions {
                for k in 0..keep_stride {
                    keep.push(alias::build(
                        &binomial_pmf(k, 1.0 - act.drop_probability),
                        &mut slots,
                    ));
                }
            }
        }
        let (over_base, over_slope) = over_consts(spec.overshoot_reward, spec.overshoot_penalty);
        debug_assert_eq!(
            lift.len(),
            na * if depends { source as usize + 1 } else { 1 }
        );
        Ok(Self {
            n: model.n(),
            source,
            names: spec.actions.iter().map(|a| a.name.clone()).collect(),
            cost: spec.actions.iter().map(|a| a.cost).collect(),
            goal_reward: spec.goal_reward,
            exhausted_penalty: spec.exhausted_penalty,
            over_base,
            over_slope,
            over_terminal: spec.semantics == Semantics::Terminal,
            slots,
            lift,
            a_stride,
            m_stride,
            keep,
            keep_stride,
            has_drops,
        })
    }

    /// Number of actions.
    #[inline]
    pub fn num_actions(&self) -> usize {
        self.cost.len()
    }

    /// Checks the reward constants are usable.
    pub fn validate(&self) -> EnvResult<()> {
        if !(self.over_base.is_finite() && self.over_slope.is_finite()) {
            return Err(EnvError::config(
                "model.overshoot_reward",
                "unsupported overshoot reward rule",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomial_sums_to_one() {
        for k in 0..6 {
            let p = binomial_pmf(k, 0.7);
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!((p[k] - 0.7f64.powi(k as i32)).abs() < 1e-12);
        }
    }

    #[test]
    fn pile_tables_follow_by_source() {
        let m = PileMdp::from_json_str(
            r#"{"n": 3, "source": 5, "actions": [{"name": "A", "probs": [0.5, 0.5],
                "by_source": [{"max_left": 2, "probs": [1.0]}]}]}"#,
        )
        .unwrap();
        let c = CompiledModel::from_pile(&m).unwrap();
        assert_eq!(c.m_stride, 1);
        assert_eq!(c.lift.len(), 6);
        // m <= 2 uses the override (one outcome), m > 2 the default (two outcomes).
        assert_eq!(c.lift[2], c.lift[0]);
        assert_ne!(c.lift[3], c.lift[2]);
        assert_eq!(c.lift[3], c.lift[5]);
    }
}
