//! The transfer model compiled into flat lookup tables for the model-backed env: one alias
//! table per (action, pile-size bucket), one binomial "kept after drops" table per
//! (action, lifted), the reward constants of eq. 1 and the overshoot rule, and the outcome
//! tables a step reads instead of comparing (see [`OutcomeTables`]).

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
    /// Whether dropped objects fall back into the source bin (pile models' `drops_return`).
    pub drops_return: bool,
    /// Per-state outcome tables.
    pub out: OutcomeTables,
}

/// Outcome flag: the step ends the episode (goal, exhausted pile, or `terminal` overshoot).
pub(crate) const TERMINATED: u32 = 1;
/// Bit of the outcome flags: the lift overshot.
pub(crate) const OVERSHOOT_SHIFT: u32 = 1;
/// Bit of the outcome flags: the target was reached.
pub(crate) const GOAL_SHIFT: u32 = 2;
/// Bit of the outcome flags: at least one object reached the receiving bin.
pub(crate) const TRANSFER_SHIFT: u32 = 3;

/// The outcome of lifting k objects from t transferred (models without drops).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct StepOutcome {
    /// Reward of eq. 1 / the overshoot rule, before the action's cost.
    pub reward: f64,
    /// Objects moved from the source to the receiving bin (k, or 0 on an overshoot).
    pub moved: u32,
    /// `TERMINATED` and the `*_SHIFT` bits.
    pub flags: u32,
}

/// What a step's outcome implies, tabulated by the state so that a step loads it instead of
/// comparing: a comparison on a random outcome becomes, in LLVM's hands, a select and then a
/// branch that mispredicts; a value or mask loaded from memory stays data (`pick_*` in
/// `alias`), and one load is a shorter dependency chain than the compare-and-select it
/// replaces. Built from the same formulas the env documents, so rewards are bit-identical to
/// computing them.
#[derive(Clone, Debug, Default)]
pub(crate) struct OutcomeTables {
    /// Without drops: index `t * k_len + k` (t < n, k < `k_len`), the whole outcome (t + m
    /// never changes then, so t and k determine it). Empty with drops.
    pub step: Vec<StepOutcome>,
    /// Row length of `step`: the size of the largest alias table (every lift is below it).
    pub k_len: usize,
    /// With drops, index t + k: all ones when the lift overshoots (t + k > n).
    over: Vec<u64>,
    /// With drops, index t2 (objects transferred after the step, <= n): the reward of eq. 1
    /// (the goal reward at n, -(n - t2) below it) and all ones when t2 = n.
    at: Vec<(f64, u64)>,
    /// With drops, index t (< n): the overshoot reward from t.
    over_reward: Vec<f64>,
    /// With drops, index t2 + m2: all ones when fewer than n objects are left in all (the pile
    /// is exhausted); past the end: 0.
    short: Vec<u64>,
    /// The exhausted-pile penalty.
    exhausted_penalty: f64,
    /// All ones when an overshoot ends the episode.
    over_ends: u64,
    /// All ones when dropped objects fall back into the source bin (`drops_return`).
    drops_return: u64,
}

impl OutcomeTables {
    /// The tables of a compiled model (`c.out` itself is not read).
    fn new(c: &CompiledModel) -> Self {
        let n = c.n;
        let k_len = max_table_len(&c.lift);
        let mask = |x: bool| if x { u64::MAX } else { 0 };
        let over_reward = |t: u32| c.over_base + c.over_slope * f64::from(n - t);
        let plain = |t2: u32| {
            if t2 == n {
                c.goal_reward
            } else {
                -f64::from(n - t2)
            }
        };
        let mut tables = Self {
            step: Vec::new(),
            k_len: k_len as usize,
            over: (0..n.saturating_add(k_len)).map(|s| mask(s > n)).collect(),
            at: (0..=n).map(|t2| (plain(t2), mask(t2 == n))).collect(),
            over_reward: (0..n).map(over_reward).collect(),
            short: vec![u64::MAX; n as usize],
            exhausted_penalty: c.exhausted_penalty,
            over_ends: mask(c.over_terminal),
            drops_return: mask(c.drops_return),
        };
        if !c.has_drops {
            // The documented transition with t + m = source (reset starts there, and without
            // drops a step moves objects between the bins or puts them back).
            for t in 0..n {
                for k in 0..k_len {
                    let over = t + k > n;
                    let t2 = if over { t } else { t + k };
                    let goal = t2 == n;
                    let exhausted = !goal && c.source < n;
                    let r = if goal {
                        c.goal_reward
                    } else if exhausted {
                        c.exhausted_penalty
                    } else {
                        plain(t2)
                    };
                    let ends = goal || exhausted || (over && c.over_terminal);
                    tables.step.push(StepOutcome {
                        reward: if over { over_reward(t) } else { r },
                        moved: t2 - t,
                        flags: u32::from(ends)
                            | u32::from(over) << OVERSHOOT_SHIFT
                            | u32::from(goal) << GOAL_SHIFT
                            | u32::from(t2 > t) << TRANSFER_SHIFT,
                    });
                }
            }
        }
        tables
    }

    /// The outcome of lifting `k` of the `m` objects left from `t` transferred, `kept` of them
    /// surviving the drops: (t2, m2, reward before cost, flags), branch-free.
    #[inline(always)]
    pub fn with_drops(&self, t: u32, m: u32, k: u32, kept: u32) -> (u32, u32, f64, u32) {
        let over = self.over[(t + k) as usize];
        let t2 = alias::pick_u32(over, t, t + kept);
        let gone = alias::pick_u32(self.drops_return, kept, k);
        let m2 = alias::pick_u32(over, m, m - gone);
        let (plain, goal) = self.at[t2 as usize];
        let short = self.short.get((t2 + m2) as usize).copied().unwrap_or(0);
        let exhausted = !goal & short;
        let r = alias::pick_f64(exhausted, self.exhausted_penalty, plain);
        let reward = alias::pick_f64(over, self.over_reward[t as usize], r);
        let ends = goal | exhausted | (over & self.over_ends);
        let flags = (ends & 1) as u32
            | ((over & 1) as u32) << OVERSHOOT_SHIFT
            | ((goal & 1) as u32) << GOAL_SHIFT
            | u32::from(t2 > t) << TRANSFER_SHIFT;
        (t2, m2, reward, flags)
    }
}

/// The size of the largest alias table (every outcome drawn from one is below it).
fn max_table_len(tables: &[AliasRef]) -> u32 {
    tables
        .iter()
        .map(|t| 1u32 << (32 - t.shift))
        .max()
        .unwrap_or(1)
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
        let mut c = Self {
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
            drops_return: false,
            out: OutcomeTables::default(),
        };
        c.out = OutcomeTables::new(&c);
        Ok(c)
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
        let mut c = Self {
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
            drops_return: spec.drops_return,
            out: OutcomeTables::default(),
        };
        c.out = OutcomeTables::new(&c);
        Ok(c)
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

    /// The documented transition computed directly (the formulas the tables replace):
    /// (t2, m2, reward before cost, flags).
    fn reference(c: &CompiledModel, t: u32, m: u32, k: u32, kept: u32) -> (u32, u32, f64, u32) {
        let n = c.n;
        let over = t + k > n;
        let (t2, m2) = if over { (t, m) } else { (t + kept, m - k) };
        let goal = t2 == n;
        let exhausted = !goal && t2 + m2 < n;
        let r = if goal {
            c.goal_reward
        } else if exhausted {
            c.exhausted_penalty
        } else {
            -f64::from(n - t2)
        };
        let reward = if over {
            c.over_base + c.over_slope * f64::from(n - t)
        } else {
            r
        };
        let ends = goal || exhausted || (over && c.over_terminal);
        let flags = u32::from(ends)
            | u32::from(over) << OVERSHOOT_SHIFT
            | u32::from(goal) << GOAL_SHIFT
            | u32::from(!over && kept > 0) << TRANSFER_SHIFT;
        (t2, m2, reward, flags)
    }

    fn bits(o: (u32, u32, f64, u32)) -> (u32, u32, u64, u32) {
        (o.0, o.1, o.2.to_bits(), o.3)
    }

    #[test]
    fn outcome_tables_equal_the_documented_transition_bit_for_bit() {
        let plain = [
            r#"{"n": 10, "actions": [{"name": "a", "probs": [0.06, 0.16, 0.16, 0.42, 0.2]},
                {"name": "b", "probs": [0.2, 0.7, 0.1], "cost": 0.25}]}"#,
            r#"{"n": 5, "semantics": "terminal", "overshoot_reward": "state+penalty",
                "goal_reward": 7.5, "overshoot_penalty": -3,
                "actions": [{"name": "a", "probs": [0.1, 0.2, 0.3, 0.2, 0.1, 0.05, 0.05]}]}"#,
            r#"{"n": 4, "overshoot_reward": "state",
                "actions": [{"name": "a", "probs": [0.5, 0.0, 0.5]}]}"#,
        ];
        let mut models = Vec::new();
        for text in plain {
            let m = MogtMdp::from_json_str(text).unwrap();
            models.push(CompiledModel::from_mogt(&m, m.n() + 6).unwrap());
            models.push(CompiledModel::from_mogt(&m, m.n()).unwrap());
        }
        for text in [
            r#"{"n": 4, "source": 6, "exhausted_penalty": -50, "goal_reward": 9,
                "actions": [{"name": "big", "probs": [0.1, 0.2, 0.3, 0.4], "drop_probability": 0.1},
                {"name": "small", "probs": [0.5, 0.5],
                 "by_source": [{"max_left": 3, "probs": [0.5, 0.5]}]}]}"#,
            r#"{"n": 3, "source": 5, "semantics": "terminal",
                "actions": [{"name": "a", "probs": [0.3, 0.3, 0.4]}]}"#,
        ] {
            models.push(CompiledModel::from_pile(&PileMdp::from_json_str(text).unwrap()).unwrap());
        }
        let mut checked = 0;
        for c in &models {
            let o = &c.out;
            assert_eq!(o.step.is_empty(), c.has_drops);
            for t in 0..c.n {
                for m in 0..=c.source - t {
                    for k in 0..(o.k_len as u32).min(m + 1) {
                        for kept in 0..=k {
                            let want = bits(reference(c, t, m, k, kept));
                            assert_eq!(
                                bits(o.with_drops(t, m, k, kept)),
                                want,
                                "{t} {m} {k} {kept}"
                            );
                            checked += 1;
                        }
                        // Without drops every state has t + m = source and kept = k.
                        if !c.has_drops && m == c.source - t {
                            let e = o.step[t as usize * o.k_len + k as usize];
                            let got = (t + e.moved, m - e.moved, e.reward, e.flags);
                            assert_eq!(bits(got), bits(reference(c, t, m, k, k)), "{t} {k}");
                        }
                    }
                }
            }
        }
        assert!(checked > 500, "{checked}");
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
