//! The read-only interface every solver and evaluator works on.
//!
//! Both the structured MOGT model (whose transitions are computed on the fly from the pmfs, so
//! n = 1e6 needs no transition storage) and the stored [`crate::TabularMdp`] implement it; the
//! solvers are generic over it and monomorphised, so the hot loops inline the model's row walk.

/// What kind of state a state index is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StateKind {
    /// A state where an action is chosen.
    Transient,
    /// The absorbing goal state (value 0, success).
    Goal,
    /// An absorbing failure state (value 0, no success).
    Failure,
}

impl StateKind {
    /// Whether the state is absorbing (goal or failure).
    #[must_use]
    pub fn is_absorbing(self) -> bool {
        !matches!(self, Self::Transient)
    }
}

/// Aggregates of one (state, action) row, returned by [`MdpView::row`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RowSummary {
    /// Probability of staying in the same state.
    pub p_self: f64,
    /// Expected immediate reward sum_{s'} p(s'|s,a) r(s,a,s'), self-loop included.
    pub reward: f64,
    /// Probability that the lift puts at least one object into the receiving bin.
    pub transfer_prob: f64,
    /// Total probability mass of the row (1 within 1e-6 for validated models).
    pub mass: f64,
}

/// A finite MDP with the same action set in every transient state.
pub trait MdpView {
    /// Number of states (transient and absorbing).
    fn num_states(&self) -> usize;
    /// Number of actions available in every transient state.
    fn num_actions(&self) -> usize;
    /// Discount factor in (0, 1].
    fn discount(&self) -> f64;
    /// The kind of state `s`.
    fn kind(&self, s: usize) -> StateKind;
    /// The start state of an episode.
    fn start(&self) -> usize;
    /// Whether every transition goes to a state index >= its source (the state never decreases).
    fn is_monotone(&self) -> bool;
    /// Name of action `a`.
    fn action_name(&self, a: usize) -> &str;
    /// Calls `f(next, prob, transfers)` for every transition of (s, a) except the self-loop
    /// (`transfers`: the lift put >= 1 object into the receiving bin) and returns the row's
    /// aggregates. Must only be called for transient `s` and `a < num_actions()`.
    fn row<F: FnMut(usize, f64, bool)>(&self, s: usize, a: usize, f: F) -> RowSummary;

    /// The row's aggregates and sum_{s' != s} p(s'|s,a) x(s'): the inner product every solver
    /// and evaluator needs. Models override it with a tighter loop than [`MdpView::row`].
    #[inline]
    fn expect(&self, s: usize, a: usize, x: &[f64]) -> (RowSummary, f64) {
        let mut acc = 0.0;
        let sum = self.row(s, a, |t, p, _| acc += p * x[t]);
        (sum, acc)
    }
}
