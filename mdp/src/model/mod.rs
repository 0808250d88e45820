//! The MOGT model of the paper (section III): states 0..=n objects in the receiving bin, grasp
//! actions with outcome pmfs, eq. 1 rewards, an overshoot rule and a discount.

use crate::error::{MdpError, Result};
use crate::json;
use crate::view::{MdpView, RowSummary, StateKind};
use serde::{Deserialize, Serialize};

/// Tolerance on the sum of a pmf.
pub const PMF_TOLERANCE: f64 = 1e-6;
/// Largest accepted target quantity: values, policy and statistics are stored per state
/// (about 40 bytes each), so 1e7 states stay well inside a laptop's memory.
pub const MAX_N: u32 = 10_000_000;
/// Largest accepted number of outcomes per pmf (q + 1).
pub const MAX_OUTCOMES: usize = 1024;
/// Largest accepted number of actions (the paper has 4; the solvers scan all per state).
pub const MAX_ACTIONS: usize = 100_000;
/// Longest accepted action name, bytes.
pub const MAX_NAME_LEN: usize = 256;

/// What happens when a lift would put more than n objects in the receiving bin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Semantics {
    /// Algorithm 1: the objects go back to the source bin and the state stays s.
    #[default]
    Return,
    /// The episode ends in an absorbing failure state.
    Terminal,
}

/// The reward of an overshooting lift from state s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum OvershootReward {
    /// `overshoot_penalty` (eq. 1: -1000).
    #[default]
    #[serde(rename = "penalty")]
    Penalty,
    /// -(n - s), as if nothing had been lifted.
    #[serde(rename = "state")]
    State,
    /// -(n - s) + `overshoot_penalty`.
    #[serde(rename = "state+penalty")]
    StatePenalty,
}

impl Semantics {
    /// The JSON spelling.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Return => "return",
            Self::Terminal => "terminal",
        }
    }
}

impl OvershootReward {
    /// The JSON spelling.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Penalty => "penalty",
            Self::State => "state",
            Self::StatePenalty => "state+penalty",
        }
    }
    /// Whether the reward includes `overshoot_penalty`.
    #[must_use]
    pub fn has_penalty(self) -> bool {
        !matches!(self, Self::State)
    }
}

/// One grasp action (a pre-grasp with its routine) and its outcome pmf.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspAction {
    /// Unique name, e.g. `BEPG` or `CPPG1`.
    pub name: String,
    /// `probs[k]` = P(k objects lifted), k = 0..=q.
    pub probs: Vec<f64>,
    /// Time cost of one use, in reward units subtracted from every lift (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub cost: f64,
}

#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl GraspAction {
    /// An action without time cost.
    #[must_use]
    pub fn new(name: impl Into<String>, probs: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            probs,
            cost: 0.0,
        }
    }
    /// q: the largest quantity lifted with non-zero probability.
    #[must_use]
    pub fn capacity(&self) -> u32 {
        let q = self.probs.iter().rposition(|&p| p > 0.0).unwrap_or(0);
        u32::try_from(q).unwrap_or(u32::MAX)
    }
    /// Expected quantity lifted (the paper's AGP).
    #[must_use]
    pub fn expectation(&self) -> f64 {
        self.probs
            .iter()
            .enumerate()
            .map(|(k, p)| k as f64 * p)
            .sum()
    }
    /// P(k objects lifted).
    #[must_use]
    pub fn prob(&self, k: u32) -> f64 {
        self.probs.get(k as usize).copied().unwrap_or(0.0)
    }
}

/// The MODEL.json document (the CLI contract); see [`MogtMdp::from_json_str`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MogtModelSpec {
    /// Target quantity n >= 1 (objects).
    #[serde(deserialize_with = "de_count")]
    pub n: u32,
    /// Grasp actions (non-empty, unique names).
    pub actions: Vec<GraspAction>,
    /// Overshoot rule (default `return`).
    #[serde(default)]
    pub semantics: Semantics,
    /// Reward of an overshooting lift (default `penalty`).
    #[serde(default)]
    pub overshoot_reward: OvershootReward,
    /// Discount in (0, 1] (default 0.95).
    #[serde(default = "default_discount")]
    pub discount: f64,
    /// Reward of reaching the goal (default 100000).
    #[serde(default = "default_goal_reward")]
    pub goal_reward: f64,
    /// Overshoot penalty (default -1000).
    #[serde(default = "default_overshoot_penalty")]
    pub overshoot_penalty: f64,
}

/// Reads an object count of at most [`MAX_N`] (integral floats accepted).
pub(crate) fn de_count<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<u32, D::Error> {
    json::de_u32_max(d, MAX_N)
}

pub(crate) fn default_discount() -> f64 {
    0.95
}
pub(crate) fn default_goal_reward() -> f64 {
    100_000.0
}
pub(crate) fn default_overshoot_penalty() -> f64 {
    -1000.0
}

/// The outcome of applying a lift of k objects in state s (see [`MogtMdp::apply`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Objects in the receiving bin afterwards.
    pub next: u32,
    /// Reward of the step (eq. 1, overshoot rule, minus the action's cost).
    pub reward: f64,
    /// Objects put into the receiving bin by this lift (0 on overshoot).
    pub transferred: u32,
    /// Whether the lift overshot (s + k > n).
    pub overshoot: bool,
    /// Whether the episode ended (goal reached, or overshoot with `terminal` semantics).
    pub done: bool,
    /// Whether the goal was reached.
    pub success: bool,
}

/// A validated MOGT model. States 0..n-1 are transient, n is the goal; the solvers see one
/// extra absorbing failure state n+1 (used by `terminal` semantics only).
#[derive(Debug, Clone, PartialEq)]
pub struct MogtMdp {
    spec: MogtModelSpec,
    /// Per action: total mass and sum k p_k, for the fast path of interior states.
    mass: Vec<f64>,
    mean: Vec<f64>,
    /// The largest outcome index over all actions.
    q_max: usize,
}

impl MogtMdp {
    /// Parses and validates MODEL.json. Errors name the offending field (e.g.
    /// `actions[0].probs[2]`); unknown fields, malformed JSON and invalid values are rejected.
    pub fn from_json_str(text: &str) -> Result<Self> {
        Self::new(json::from_json(text, "model")?)
    }

    /// Validates a model document.
    pub fn new(spec: MogtModelSpec) -> Result<Self> {
        validate(&spec)?;
        let mass = spec.actions.iter().map(|a| a.probs.iter().sum()).collect();
        let mean = spec.actions.iter().map(GraspAction::expectation).collect();
        let q_max = spec
            .actions
            .iter()
            .map(|a| a.probs.len().saturating_sub(1))
            .max()
            .unwrap_or(0);
        Ok(Self {
            spec,
            mass,
            mean,
            q_max,
        })
    }

    /// The model document (serialises back to MODEL.json).
    #[must_use]
    pub fn spec(&self) -> &MogtModelSpec {
        &self.spec
    }
    /// MODEL.json text of this model.
    #[must_use]
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(&self.spec).unwrap_or_default()
    }
    /// Target quantity n.
    #[must_use]
    pub fn n(&self) -> u32 {
        self.spec.n
    }
    /// The grasp actions.
    #[must_use]
    pub fn actions(&self) -> &[GraspAction] {
        &self.spec.actions
    }
    /// Index of the action called `name`.
    #[must_use]
    pub fn action_index(&self, name: &str) -> Option<usize> {
        self.spec.actions.iter().position(|a| a.name == name)
    }
    /// The name of action `a`, or an error naming the bad index.
    pub fn action_name_or_err(&self, a: usize) -> Result<String> {
        self.spec
            .actions
            .get(a)
            .map(|x| x.name.clone())
            .ok_or_else(|| MdpError::UnknownAction(format!("index {a}")))
    }
    /// The overshoot rule.
    #[must_use]
    pub fn semantics(&self) -> Semantics {
        self.spec.semantics
    }
    /// The overshoot reward rule.
    #[must_use]
    pub fn overshoot_reward(&self) -> OvershootReward {
        self.spec.overshoot_reward
    }
    /// Discount in (0, 1].
    #[must_use]
    pub fn discount(&self) -> f64 {
        self.spec.discount
    }
    /// Goal reward.
    #[must_use]
    pub fn goal_reward(&self) -> f64 {
        self.spec.goal_reward
    }
    /// Overshoot penalty.
    #[must_use]
    pub fn overshoot_penalty(&self) -> f64 {
        self.spec.overshoot_penalty
    }
    /// Index of the absorbing goal state (= n).
    #[must_use]
    pub fn goal_state(&self) -> usize {
        self.spec.n as usize
    }
    /// Index of the absorbing failure state (= n + 1; reachable with `terminal` only).
    #[must_use]
    pub fn failure_state(&self) -> usize {
        self.spec.n as usize + 1
    }

    /// Reward of going from s to `s_next` = s + k objects (eq. 1): -(n - s') below the goal,
    /// the goal reward at n, and the overshoot reward when `s_next` > n. Action costs excluded.
    #[must_use]
    pub fn reward(&self, s: u32, s_next: u64) -> f64 {
        let n = u64::from(self.spec.n);
        if s_next < n {
            -((n - s_next) as f64)
        } else if s_next == n {
            self.spec.goal_reward
        } else {
            self.overshoot_value(s)
        }
    }

    /// Reward of an overshooting lift from state s.
    #[must_use]
    pub fn overshoot_value(&self, s: u32) -> f64 {
        let dist = f64::from(self.spec.n.saturating_sub(s));
        match self.spec.overshoot_reward {
            OvershootReward::Penalty => self.spec.overshoot_penalty,
            OvershootReward::State => -dist,
            OvershootReward::StatePenalty => -dist + self.spec.overshoot_penalty,
        }
    }

    /// Applies a lift of `k` objects with action `a` in state `s` (Algorithm 1's transfer rule).
    pub fn apply(&self, s: u32, a: usize, k: u32) -> Result<Outcome> {
        let n = self.spec.n;
        if s >= n {
            return Err(MdpError::StateOutOfRange(format!(
                "state {s} is not transient (n = {n})"
            )));
        }
        let action = self
            .spec
            .actions
            .get(a)
            .ok_or_else(|| MdpError::UnknownAction(format!("index {a}")))?;
        let target = u64::from(s) + u64::from(k);
        let reward = self.reward(s, target) - action.cost;
        Ok(if target <= u64::from(n) {
            Outcome {
                next: s + k,
                reward,
                transferred: k,
                overshoot: false,
                done: s + k == n,
                success: s + k == n,
            }
        } else {
            Outcome {
                next: s,
                reward,
                transferred: 0,
                overshoot: true,
                done: self.spec.semantics == Semantics::Terminal,
                success: false,
            }
        })
    }

    /// Samples the number of objects lifted by action `a` (inverse-CDF on one uniform draw).
    pub fn sample_lift<R: rand::Rng + ?Sized>(&self, a: usize, rng: &mut R) -> Result<u32> {
        let action = self
            .spec
            .actions
            .get(a)
            .ok_or_else(|| MdpError::UnknownAction(format!("index {a}")))?;
        let u: f64 = rng.random::<f64>() * self.mass[a];
        let mut acc = 0.0;
        for (k, &p) in action.probs.iter().enumerate() {
            acc += p;
            if u < acc {
                return Ok(u32::try_from(k).unwrap_or(u32::MAX));
            }
        }
        Ok(action.capacity())
    }

    /// The same model as a stored sparse [`crate::TabularMdp`].
    pub fn to_tabular(&self) -> Result<crate::TabularMdp> {
        crate::TabularMdp::from_view(self)
    }
}

impl MdpView for MogtMdp {
    fn num_states(&self) -> usize {
        self.spec.n as usize + 2
    }
    fn num_actions(&self) -> usize {
        self.spec.actions.len()
    }
    fn discount(&self) -> f64 {
        self.spec.discount
    }
    fn kind(&self, s: usize) -> StateKind {
        let n = self.spec.n as usize;
        if s < n {
            StateKind::Transient
        } else if s == n {
            StateKind::Goal
        } else {
            StateKind::Failure
        }
    }
    fn start(&self) -> usize {
        0
    }
    fn is_monotone(&self) -> bool {
        true
    }
    fn action_name(&self, a: usize) -> &str {
        self.spec.actions.get(a).map_or("", |x| x.name.as_str())
    }

    #[inline(always)]
    fn expect(&self, s: usize, a: usize, x: &[f64]) -> (RowSummary, f64) {
        let action = &self.spec.actions[a];
        let probs = action.probs.as_slice();
        let n = self.spec.n as usize;
        if s + self.q_max < n {
            // Interior fast path: a contiguous dot product (no per-outcome branches), summed
            // from the far end so V(s + 1), computed just before, enters the chain last.
            let acc: f64 = probs[1..]
                .iter()
                .rev()
                .zip(x[s + 1..s + probs.len()].iter().rev())
                .map(|(p, v)| p * v)
                .sum();
            let p0 = probs[0];
            let dist = (n - s) as f64;
            let sum = RowSummary {
                p_self: p0,
                reward: -dist * self.mass[a] + self.mean[a] - action.cost * self.mass[a],
                transfer_prob: self.mass[a] - p0,
                mass: self.mass[a],
            };
            return (sum, acc);
        }
        let mut acc = 0.0;
        let sum = self.row(s, a, |t, p, _| acc += p * x[t]);
        (sum, acc)
    }

    #[inline]
    fn row<F: FnMut(usize, f64, bool)>(&self, s: usize, a: usize, mut f: F) -> RowSummary {
        let action = &self.spec.actions[a];
        let probs = action.probs.as_slice();
        let n = self.spec.n as usize;
        let dist = (n - s) as f64;
        if s + self.q_max < n {
            // Interior: every outcome stays below the goal; reward = sum_k p_k (-(n - s - k)).
            let p0 = probs[0];
            for (k, &p) in probs.iter().enumerate().skip(1) {
                f(s + k, p, true);
            }
            return RowSummary {
                p_self: p0,
                reward: -dist * self.mass[a] + self.mean[a] - action.cost * self.mass[a],
                transfer_prob: self.mass[a] - p0,
                mass: self.mass[a],
            };
        }
        let mut sum = RowSummary {
            p_self: probs[0],
            reward: -dist * probs[0],
            transfer_prob: 0.0,
            mass: self.mass[a],
        };
        let over = self.overshoot_value(u32::try_from(s).unwrap_or(u32::MAX));
        for (k, &p) in probs.iter().enumerate().skip(1) {
            let t = s + k;
            if t < n {
                sum.reward += -((n - t) as f64) * p;
                sum.transfer_prob += p;
                f(t, p, true);
            } else if t == n {
                sum.reward += self.spec.goal_reward * p;
                sum.transfer_prob += p;
                f(t, p, true);
            } else {
                sum.reward += over * p;
                match self.spec.semantics {
                    Semantics::Return => sum.p_self += p,
                    Semantics::Terminal => f(n + 1, p, false),
                }
            }
        }
        sum.reward -= action.cost * self.mass[a];
        sum
    }
}

mod parse;
use parse::validate;
pub(crate) use parse::{check_action_count, validate_names, validate_pmf, validate_rewards};

#[cfg(test)]
mod tests;
