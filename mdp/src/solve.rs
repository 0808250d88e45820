//! Solvers: Gauss-Seidel value iteration, policy iteration and the exact one-pass solver.
//!
//! All three use the Bellman equation V(s) = max_a sum_{s'} p(s,a,s') [r + discount V(s')]
//! (the paper's eq. 3 with its typo fixed) and treat the self-loop of a row in closed form:
//! Q(s,a) = (R(s,a) + discount * sum_{s' != s} p V(s')) / (1 - discount * p(s,a,s)).
//! This is what Gauss-Seidel does for a linear system (divide by the diagonal) and has the same
//! fixed point as the plain Bellman operator.

use crate::error::{MdpError, Result};
use crate::view::{MdpView, RowSummary, StateKind};
use serde::{Deserialize, Serialize};

/// Which solver to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverKind {
    /// Gauss-Seidel value iteration (states swept from last to first).
    Vi,
    /// Policy iteration (exact evaluation, greedy improvement).
    Pi,
    /// One backward pass for monotone models (the state never decreases).
    #[default]
    Exact,
}

crate::spelled_enum!(SolverKind, MdpError, MdpError::invalid, "solver", {
    Vi => "vi",
    Pi => "pi",
    Exact => "exact",
});

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolveOptions {
    /// Value iteration stops once its bound guarantees max_s |V(s) - V*(s)| <= this (reward
    /// units; default 1e-6). Raised to 8 machine epsilons of max |V| so it can always be met.
    pub tolerance: f64,
    /// Iteration cap (sweeps for VI, improvement rounds for PI; default 100000).
    pub max_iterations: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            max_iterations: 100_000,
        }
    }
}

/// A solved model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// V(s) for every state (0 for absorbing states).
    pub values: Vec<f64>,
    /// Greedy action per state (0 for absorbing states).
    pub policy: Vec<usize>,
    /// Sweeps (VI), improvement rounds (PI) or 1 (exact).
    pub iterations: usize,
    /// Bellman residual max_s |(T V)(s) - V(s)| of the returned values (plain operator T).
    pub residual: f64,
    /// The solver that produced it.
    pub solver: SolverKind,
}

/// Q(s, a) with the self-loop in closed form, plus the plain Bellman backup
/// R + discount (p_self V(s) + sum others) for the residual.
#[inline(always)]
fn q_values<M: MdpView>(m: &M, v: &[f64], s: usize, a: usize) -> (f64, f64) {
    let g = m.discount();
    let (sum, acc) = m.expect(s, a, v);
    let closed = self_loop_value(sum.reward, sum.p_self, acc, g);
    let plain = sum.reward + g * (sum.p_self * v[s] + acc);
    (closed, plain)
}

/// The fixed point of V = R + g (p_self V + acc): the self-loop solved in closed form.
#[inline(always)]
fn self_loop_value(reward: f64, p_self: f64, acc: f64, g: f64) -> f64 {
    let denom = 1.0 - g * p_self;
    if denom > 0.0 {
        (reward + g * acc) / denom
    } else if reward < 0.0 {
        f64::NEG_INFINITY
    } else {
        // A reward-free certain self-loop at discount 1: any value is a fixed point; take 0.
        0.0
    }
}

/// The largest plain Bellman backup R + g (p_self V(s) + acc) over the actions' `rows`, with
/// V(s) = `v`: compared with `v` it gives the Bellman residual of the state.
#[inline(always)]
fn max_plain_backup(rows: &[(f64, f64, f64)], g: f64, v: f64) -> f64 {
    let mut plain = f64::NEG_INFINITY;
    for &(r, p_self, acc) in rows {
        let x = r + g * (p_self * v + acc);
        if x > plain {
            plain = x;
        }
    }
    plain
}

/// The best action of state s under values v: (closed-form Q, action, plain backup of it).
#[inline]
fn greedy<M: MdpView>(m: &M, v: &[f64], s: usize) -> (f64, usize, f64) {
    let mut best = (f64::NEG_INFINITY, 0, f64::NEG_INFINITY);
    for a in 0..m.num_actions() {
        let (q, plain) = q_values(m, v, s, a);
        if a == 0 || q > best.0 {
            best = (q, a, plain);
        }
    }
    best
}

/// |x - y| treating equal infinities as 0.
#[inline]
fn gap(x: f64, y: f64) -> f64 {
    if x == y { 0.0 } else { (x - y).abs() }
}

/// The Bellman residual max_s |max_a (T_a V)(s) - V(s)| with the plain operator.
pub fn bellman_residual<M: MdpView>(m: &M, v: &[f64]) -> f64 {
    let mut r: f64 = 0.0;
    for s in 0..m.num_states() {
        if m.kind(s) != StateKind::Transient {
            continue;
        }
        let mut best = f64::NEG_INFINITY;
        for a in 0..m.num_actions() {
            best = best.max(q_values(m, v, s, a).1);
        }
        r = r.max(gap(best, v[s]));
    }
    r
}

/// Solves `m` with the chosen solver.
pub fn solve<M: MdpView>(m: &M, kind: SolverKind, opts: &SolveOptions) -> Result<Solution> {
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
        return Err(MdpError::invalid("tolerance", "must be finite and > 0"));
    }
    match kind {
        SolverKind::Exact => exact(m),
        SolverKind::Vi => value_iteration(m, opts),
        SolverKind::Pi => policy_iteration(m, opts),
    }
}

/// Exact one-pass solver for monotone models: states from last to first, each needing only
/// values already final. Its cost is one touch of every transition.
pub fn exact<M: MdpView>(m: &M) -> Result<Solution> {
    if !m.is_monotone() {
        return Err(MdpError::NotMonotone(
            "some transition goes to a lower state index; use vi or pi".into(),
        ));
    }
    let n = m.num_states();
    let g = m.discount();
    let mut values = vec![0.0; n];
    let mut policy = vec![0usize; n];
    let mut residual: f64 = 0.0;
    // (R, p_self, sum_{s' != s} p V(s')) per action, reused for every state (no allocation in
    // the loop): the plain backup for the residual needs V(s), known only after the max.
    let mut rows = vec![(0.0, 0.0, 0.0); m.num_actions()];
    for s in (0..n).rev() {
        if m.kind(s) != StateKind::Transient {
            continue;
        }
        let (best, best_a) = best_backup(m, s, &values, &mut rows, |_| {});
        values[s] = best;
        policy[s] = best_a;
        residual = residual.max(gap(max_plain_backup(&rows, g, best), best));
    }
    Ok(Solution {
        values,
        policy,
        iterations: 1,
        residual,
        solver: SolverKind::Exact,
    })
}

/// The closed-form (self-loop) backup of state `s`: the best value and action, first action
/// on ties. Fills `rows` with (R, p_self, sum_{s' != s} p V(s')) per action and shows each
/// action's row summary to `on_row`.
#[inline]
fn best_backup<M: MdpView>(
    m: &M,
    s: usize,
    values: &[f64],
    rows: &mut [(f64, f64, f64)],
    mut on_row: impl FnMut(&RowSummary),
) -> (f64, usize) {
    let g = m.discount();
    let (mut best, mut best_a) = (f64::NEG_INFINITY, 0);
    for (a, row) in rows.iter_mut().enumerate() {
        let (sum, acc) = m.expect(s, a, values);
        on_row(&sum);
        *row = (sum.reward, sum.p_self, acc);
        let q = self_loop_value(sum.reward, sum.p_self, acc, g);
        if a == 0 || q > best {
            best = q;
            best_a = a;
        }
    }
    (best, best_a)
}

/// The contraction modulus of the closed-form Gauss-Seidel operator:
/// beta = max_{s,a} discount (mass - p_self) / (1 - discount p_self) <= discount.
pub fn contraction_modulus<M: MdpView>(m: &M) -> f64 {
    let g = m.discount();
    let mut beta: f64 = 0.0;
    for s in 0..m.num_states() {
        if m.kind(s) != StateKind::Transient {
            continue;
        }
        for a in 0..m.num_actions() {
            let sum = m.row(s, a, |_, _, _| {});
            let denom = 1.0 - g * sum.p_self;
            if denom > 0.0 {
                beta = beta.max(g * (sum.mass - sum.p_self) / denom);
            }
        }
    }
    beta
}

/// Gauss-Seidel value iteration, sweeping states from the last to the first (on a monotone
/// model one sweep is already exact; the next one confirms it).
///
/// Stopping bound: the sweep is a beta-contraction in the max norm
/// (beta = [`contraction_modulus`]), so after a sweep that changed no value by more than delta,
/// max_s |V(s) - V*(s)| <= beta / (1 - beta) * delta. It stops once that bound is <= the
/// tolerance. When beta = 1 (discount 1) no such bound exists; it then stops when delta itself is
/// <= the tolerance. beta is gathered during the first sweep, and the plain Bellman residual
/// during every sweep: when the last sweep changed nothing it is the result's exact residual,
/// so no extra pass is needed.
pub fn value_iteration<M: MdpView>(m: &M, opts: &SolveOptions) -> Result<Solution> {
    let n = m.num_states();
    let g = m.discount();
    let mut values = vec![0.0; n];
    let mut policy = vec![0usize; n];
    let mut rows = vec![(0.0, 0.0, 0.0); m.num_actions()];
    let mut beta: f64 = 0.0;
    let mut iterations = 0;
    let residual = loop {
        iterations += 1;
        let first = iterations == 1;
        let (mut delta, mut vmax, mut sweep_residual): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for s in (0..n).rev() {
            if m.kind(s) != StateKind::Transient {
                continue;
            }
            let (best, best_a) = best_backup(m, s, &values, &mut rows, |sum| {
                let denom = 1.0 - g * sum.p_self;
                if first && denom > 0.0 {
                    // The contraction modulus is gathered during the first sweep.
                    beta = beta.max(g * (sum.mass - sum.p_self) / denom);
                }
            });
            delta = delta.max(gap(best, values[s]));
            if best.is_finite() {
                vmax = vmax.max(best.abs());
            }
            values[s] = best;
            policy[s] = best_a;
            sweep_residual = sweep_residual.max(gap(max_plain_backup(&rows, g, best), best));
        }
        let factor = if beta < 1.0 { beta / (1.0 - beta) } else { 1.0 };
        let tol = opts.tolerance.max(8.0 * f64::EPSILON * vmax);
        let done = factor * delta <= tol || delta == 0.0 || iterations >= opts.max_iterations;
        if done {
            // A sweep that changed nothing saw the final values everywhere: its in-sweep
            // residual is the residual of the result. Otherwise recompute it.
            break if delta == 0.0 {
                sweep_residual
            } else {
                bellman_residual(m, &values)
            };
        }
    };
    Ok(Solution {
        values,
        policy,
        iterations,
        residual,
        solver: SolverKind::Vi,
    })
}

/// Policy iteration: exact evaluation of the current policy ([`crate::stats::policy_values`]),
/// then greedy improvement; an action is only replaced by a strictly better one (by more than
/// 1e-12 relative) so it cannot cycle between ties.
pub fn policy_iteration<M: MdpView>(m: &M, opts: &SolveOptions) -> Result<Solution> {
    let n = m.num_states();
    // Start greedy with respect to V = 0 (closed-form self-loops avoid certain non-leaving
    // actions at discount 1).
    let zero = vec![0.0; n];
    let mut policy: Vec<usize> = (0..n)
        .map(|s| {
            if m.kind(s) == StateKind::Transient {
                greedy(m, &zero, s).1
            } else {
                0
            }
        })
        .collect();
    let mut iterations = 0;
    let values = loop {
        iterations += 1;
        let values = crate::stats::policy_values(m, &policy)?;
        let mut changed = false;
        for s in 0..n {
            if m.kind(s) != StateKind::Transient {
                continue;
            }
            let (q_cur, _) = q_values(m, &values, s, policy[s]);
            let (q, a, _) = greedy(m, &values, s);
            let margin = 1e-12 * (1.0 + q_cur.abs());
            if a != policy[s] && (q > q_cur + margin || !q_cur.is_finite() && q.is_finite()) {
                policy[s] = a;
                changed = true;
            }
        }
        if !changed || iterations >= opts.max_iterations {
            break values;
        }
    };
    let residual = bellman_residual(m, &values);
    Ok(Solution {
        values,
        policy,
        iterations,
        residual,
        solver: SolverKind::Pi,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::model::MogtMdp;

    fn model(sem: &str, discount: f64) -> MogtMdp {
        MogtMdp::from_json_str(&format!(
            r#"{{"n": 10, "actions": [{{"name": "BEPG", "probs": [0.06, 0.16, 0.16, 0.42, 0.20]}},
            {{"name": "CPPG1", "probs": [0.1, 0.8, 0.1]}}], "semantics": "{sem}",
            "overshoot_reward": "state", "discount": {discount}}}"#
        ))
        .unwrap()
    }

    #[test]
    fn solvers_agree_and_have_small_residual() {
        for sem in ["return", "terminal"] {
            for d in [0.5, 0.95, 1.0] {
                let m = model(sem, d);
                let opts = SolveOptions::default();
                let e = solve(&m, SolverKind::Exact, &opts).unwrap();
                let v = solve(&m, SolverKind::Vi, &opts).unwrap();
                let p = solve(&m, SolverKind::Pi, &opts).unwrap();
                let t = m.to_tabular().unwrap();
                let te = solve(&t, SolverKind::Exact, &opts).unwrap();
                for s in 0..10 {
                    let scale = 1.0 + e.values[s].abs();
                    assert!(
                        (e.values[s] - v.values[s]).abs() <= 1e-9 * scale,
                        "{sem} {d} {s}"
                    );
                    assert!((e.values[s] - p.values[s]).abs() <= 1e-9 * scale);
                    assert!((e.values[s] - te.values[s]).abs() <= 1e-9 * scale);
                }
                assert_eq!(e.policy, p.policy);
                for sol in [&e, &v, &p] {
                    assert!(sol.residual <= 1e-6, "{:?} {}", sol.solver, sol.residual);
                }
                // Gauss-Seidel from the last state: exact after one sweep, confirmed by the next.
                assert!(v.iterations <= 3, "{}", v.iterations);
            }
        }
    }

    #[test]
    fn goal_is_worth_the_discounted_goal_reward_from_n_minus_1() {
        // With CPPG1 at s = 9: V = (0.8 * 1e5 + 0.1*(-1) ... ) closed form check by hand.
        let m = model("return", 0.95);
        let e = exact(&m).unwrap();
        let g: f64 = 0.95;
        // BEPG at 9: self = 0.06 + 0.16 + 0.42 + 0.20 (k=0,2,3,4), reward self -1, goal 0.16.
        let bepg: f64 = (0.16 * 1e5 - 0.84) / (1.0 - g * 0.84);
        let cppg1 = (0.8 * 1e5 - 0.2) / (1.0 - g * 0.2);
        assert!((e.values[9] - bepg.max(cppg1)).abs() < 1e-9);
        assert_eq!(e.policy[9], 1);
    }

    #[test]
    fn exact_rejects_non_monotone() {
        use crate::tabular::{TabularMdp, Transition};
        use crate::view::StateKind::{Goal, Transient};
        let tr = |from, to, prob| Transition {
            from,
            action: 0,
            to,
            prob,
            reward: -1.0,
            transfers: false,
        };
        let t = TabularMdp::new(
            vec![Transient, Transient, Goal],
            vec!["a".into()],
            0.9,
            0,
            &[tr(0, 1, 1.0), tr(1, 0, 0.5), tr(1, 2, 0.5)],
        )
        .unwrap();
        assert!(matches!(exact(&t), Err(MdpError::NotMonotone(_))));
        let v = value_iteration(&t, &SolveOptions::default()).unwrap();
        let p = policy_iteration(&t, &SolveOptions::default()).unwrap();
        // V1 = -1 + 0.9 (0.5 V0), V0 = -1 + 0.9 V1  =>  V1 = -1.45 / 0.595
        let v1 = -1.45 / (1.0 - 0.405);
        assert!((v.values[1] - v1).abs() < 1e-6 && (p.values[1] - v1).abs() < 1e-9);
    }
}
