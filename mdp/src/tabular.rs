//! A general finite MDP stored as flat CSR-like arrays.

use crate::error::{MdpError, Result};
use crate::view::{MdpView, RowSummary, StateKind};

/// One transition given to [`TabularMdp::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Source state.
    pub from: usize,
    /// Action index.
    pub action: usize,
    /// Next state.
    pub to: usize,
    /// Probability.
    pub prob: f64,
    /// Reward of this transition.
    pub reward: f64,
    /// Whether the transition puts >= 1 object into the receiving bin.
    pub transfers: bool,
}

/// A sparse finite MDP: row `s * A + a` holds the transitions of (s, a) except the self-loop,
/// whose probability is kept per row (the solvers treat it in closed form).
#[derive(Debug, Clone, PartialEq)]
pub struct TabularMdp {
    kinds: Vec<StateKind>,
    action_names: Vec<String>,
    discount: f64,
    start: usize,
    row_ptr: Vec<usize>,
    next: Vec<u32>,
    prob: Vec<f64>,
    transfers: Vec<bool>,
    summary: Vec<RowSummary>,
    monotone: bool,
}

impl TabularMdp {
    /// Builds a model from its transitions. Every transient state needs every action with a
    /// pmf summing to 1 within 1e-6; absorbing states must have no transitions.
    pub fn new(
        kinds: Vec<StateKind>,
        action_names: Vec<String>,
        discount: f64,
        start: usize,
        transitions: &[Transition],
    ) -> Result<Self> {
        let s_count = kinds.len();
        let a_count = action_names.len();
        if s_count == 0 || u32::try_from(s_count).is_err() {
            return Err(MdpError::invalid("states", "need 1 ..= u32::MAX states"));
        }
        if a_count == 0 {
            return Err(MdpError::invalid("actions", "need at least one action"));
        }
        if !(discount.is_finite() && discount > 0.0 && discount <= 1.0) {
            return Err(MdpError::invalid(
                "discount",
                format!("{discount} is not in (0, 1]"),
            ));
        }
        if start >= s_count {
            return Err(MdpError::invalid("start", "outside the state range"));
        }
        let rows = s_count * a_count;
        let mut count = vec![0usize; rows + 1];
        for (i, t) in transitions.iter().enumerate() {
            let field = format!("transitions[{i}]");
            if t.from >= s_count || t.to >= s_count || t.action >= a_count {
                return Err(MdpError::invalid(field, "state or action out of range"));
            }
            if kinds[t.from].is_absorbing() {
                return Err(MdpError::invalid(
                    field,
                    "absorbing states have no transitions",
                ));
            }
            if !(t.prob.is_finite() && t.prob >= 0.0 && t.reward.is_finite()) {
                return Err(MdpError::invalid(
                    field,
                    "probability and reward must be finite, p >= 0",
                ));
            }
            if t.to == t.from && t.transfers {
                return Err(MdpError::invalid(
                    field,
                    "a self-loop cannot transfer objects",
                ));
            }
            if t.to != t.from {
                count[t.from * a_count + t.action + 1] += 1;
            }
        }
        for r in 0..rows {
            count[r + 1] += count[r];
        }
        let nnz = count[rows];
        let mut fill = count.clone();
        let mut next = vec![0u32; nnz];
        let mut prob = vec![0.0; nnz];
        let mut transfers = vec![false; nnz];
        let mut summary = vec![RowSummary::default(); rows];
        let mut monotone = true;
        for t in transitions {
            let r = t.from * a_count + t.action;
            let sum = &mut summary[r];
            sum.mass += t.prob;
            sum.reward += t.prob * t.reward;
            if t.to == t.from {
                sum.p_self += t.prob;
            } else {
                if t.transfers {
                    sum.transfer_prob += t.prob;
                }
                monotone &= t.to > t.from;
                let at = fill[r];
                fill[r] += 1;
                next[at] = t.to as u32;
                prob[at] = t.prob;
                transfers[at] = t.transfers;
            }
        }
        for s in 0..s_count {
            if kinds[s].is_absorbing() {
                continue;
            }
            for a in 0..a_count {
                let m = summary[s * a_count + a].mass;
                if (m - 1.0).abs() > crate::model::PMF_TOLERANCE {
                    return Err(MdpError::invalid(
                        format!("transitions of state {s}, action {a}"),
                        format!("probabilities sum to {m}, not 1"),
                    ));
                }
            }
        }
        Ok(Self {
            kinds,
            action_names,
            discount,
            start,
            row_ptr: count,
            next,
            prob,
            transfers,
            summary,
            monotone,
        })
    }

    /// Stores any model (e.g. a [`crate::MogtMdp`]) in tabular form.
    pub fn from_view<M: MdpView>(m: &M) -> Result<Self> {
        let s_count = m.num_states();
        let a_count = m.num_actions();
        let kinds: Vec<StateKind> = (0..s_count).map(|s| m.kind(s)).collect();
        let names = (0..a_count).map(|a| m.action_name(a).to_string()).collect();
        let mut transitions = Vec::new();
        for s in 0..s_count {
            if kinds[s].is_absorbing() {
                continue;
            }
            for a in 0..a_count {
                let first = transitions.len();
                let sum = m.row(s, a, |to, prob, transfers| {
                    transitions.push(Transition {
                        from: s,
                        action: a,
                        to,
                        prob,
                        reward: 0.0,
                        transfers,
                    });
                });
                // Rows only expose the expected reward: put it on every transition of the row
                // (r(s,a,s') = R(s,a) leaves every solver's result unchanged).
                let r = if sum.mass > 0.0 {
                    sum.reward / sum.mass
                } else {
                    0.0
                };
                for t in &mut transitions[first..] {
                    t.reward = r;
                }
                if sum.p_self > 0.0 || transitions.len() == first {
                    transitions.push(Transition {
                        from: s,
                        action: a,
                        to: s,
                        prob: sum.p_self,
                        reward: r,
                        transfers: false,
                    });
                }
            }
        }
        Self::new(kinds, names, m.discount(), m.start(), &transitions)
    }

    /// Number of stored (non-self-loop) transitions.
    #[must_use]
    pub fn nnz(&self) -> usize {
        self.next.len()
    }
    /// The aggregates of row (s, a).
    #[must_use]
    pub fn summary(&self, s: usize, a: usize) -> RowSummary {
        self.summary[s * self.action_names.len() + a]
    }
}

impl MdpView for TabularMdp {
    fn num_states(&self) -> usize {
        self.kinds.len()
    }
    fn num_actions(&self) -> usize {
        self.action_names.len()
    }
    fn discount(&self) -> f64 {
        self.discount
    }
    fn kind(&self, s: usize) -> StateKind {
        self.kinds[s]
    }
    fn start(&self) -> usize {
        self.start
    }
    fn is_monotone(&self) -> bool {
        self.monotone
    }
    fn action_name(&self, a: usize) -> &str {
        self.action_names.get(a).map_or("", String::as_str)
    }
    #[inline(always)]
    fn expect(&self, s: usize, a: usize, x: &[f64]) -> (RowSummary, f64) {
        let r = s * self.action_names.len() + a;
        let (lo, hi) = (self.row_ptr[r], self.row_ptr[r + 1]);
        let acc = self.next[lo..hi]
            .iter()
            .zip(&self.prob[lo..hi])
            .map(|(&t, p)| p * x[t as usize])
            .sum();
        (self.summary[r], acc)
    }

    #[inline]
    fn row<F: FnMut(usize, f64, bool)>(&self, s: usize, a: usize, mut f: F) -> RowSummary {
        let r = s * self.action_names.len() + a;
        for i in self.row_ptr[r]..self.row_ptr[r + 1] {
            f(self.next[i] as usize, self.prob[i], self.transfers[i]);
        }
        self.summary[r]
    }
}
