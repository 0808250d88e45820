//! Exact statistics of a stationary policy by solving its absorbing Markov chain.
//!
//! For a monotone model every chain is triangular up to self-loops, so each quantity is one
//! backward pass. Otherwise the transient part is solved as a linear system (dense Gaussian
//! elimination with partial pivoting up to [`DENSE_LIMIT`] transient states, Gauss-Seidel
//! iteration beyond). States from which the policy may never be absorbed get infinite expected
//! lifts and transfers (JSON `null`) and their true success probability.

use crate::error::{MdpError, Result};
use crate::view::{MdpView, RowSummary, StateKind};
use serde::{Deserialize, Serialize};

/// Largest transient state count solved by dense elimination.
pub const DENSE_LIMIT: usize = 3000;

/// Exact statistics of one policy, per state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyStats {
    /// Expected number of lifts until absorption (every action is one lift).
    pub expected_lifts: Vec<f64>,
    /// Expected number of lifts that put >= 1 object into the receiving bin.
    pub expected_transfers: Vec<f64>,
    /// Probability of reaching the goal.
    pub success_probability: Vec<f64>,
}

/// Which quantity a chain solve computes.
#[derive(Clone, Copy)]
enum Quantity {
    Value,
    Lifts,
    Transfers,
    Success,
}

impl Quantity {
    fn factor<M: MdpView>(self, m: &M) -> f64 {
        match self {
            Self::Value => m.discount(),
            _ => 1.0,
        }
    }
    fn rhs(self, sum: &RowSummary) -> f64 {
        match self {
            Self::Value => sum.reward,
            Self::Lifts => 1.0,
            Self::Transfers => sum.transfer_prob,
            Self::Success => 0.0,
        }
    }
    fn absorbing(self, kind: StateKind) -> f64 {
        match (self, kind) {
            (Self::Success, StateKind::Goal) => 1.0,
            _ => 0.0,
        }
    }
    /// Rounding can push a probability a few ulps past 1.
    fn clamp(self, x: &mut [f64]) {
        if matches!(self, Self::Success) {
            for v in x {
                *v = v.clamp(0.0, 1.0);
            }
        }
    }
    /// Value where the chain is never absorbed.
    fn unabsorbed(self, sum: &RowSummary) -> f64 {
        match self {
            Self::Value if sum.reward < 0.0 => f64::NEG_INFINITY,
            Self::Value => 0.0,
            Self::Lifts => f64::INFINITY,
            Self::Transfers if sum.transfer_prob > 0.0 => f64::INFINITY,
            Self::Transfers | Self::Success => 0.0,
        }
    }
}

fn check_policy<M: MdpView>(m: &M, policy: &[usize]) -> Result<()> {
    if policy.len() != m.num_states() {
        return Err(MdpError::invalid(
            "policy",
            format!("{} entries for {} states", policy.len(), m.num_states()),
        ));
    }
    for (s, &a) in policy.iter().enumerate() {
        if m.kind(s) == StateKind::Transient && a >= m.num_actions() {
            return Err(MdpError::UnknownAction(format!("policy[{s}] = {a}")));
        }
    }
    Ok(())
}

/// Discounted value of `policy` (one action per state; ignored in absorbing states).
pub fn policy_values<M: MdpView>(m: &M, policy: &[usize]) -> Result<Vec<f64>> {
    check_policy(m, policy)?;
    chain(m, policy, Quantity::Value)
}

/// Expected lifts, transfers and success probability of `policy` from every state.
pub fn policy_stats<M: MdpView>(m: &M, policy: &[usize]) -> Result<PolicyStats> {
    check_policy(m, policy)?;
    if m.is_monotone() {
        return Ok(backward_stats(m, policy));
    }
    Ok(PolicyStats {
        expected_lifts: chain(m, policy, Quantity::Lifts)?,
        expected_transfers: chain(m, policy, Quantity::Transfers)?,
        success_probability: chain(m, policy, Quantity::Success)?,
    })
}

fn chain<M: MdpView>(m: &M, policy: &[usize], q: Quantity) -> Result<Vec<f64>> {
    if m.is_monotone() {
        Ok(backward(m, policy, q))
    } else {
        general(m, policy, q)
    }
}

/// x(s) = (b + c sum_{s' > s} p x(s')) / (1 - c p_self), from the last state to the first.
fn backward<M: MdpView>(m: &M, policy: &[usize], q: Quantity) -> Vec<f64> {
    let n = m.num_states();
    let c = q.factor(m);
    let mut x = vec![0.0; n];
    for s in (0..n).rev() {
        let kind = m.kind(s);
        if kind.is_absorbing() {
            x[s] = q.absorbing(kind);
            continue;
        }
        let (sum, acc) = m.expect(s, policy[s], &x);
        let denom = 1.0 - c * sum.p_self;
        x[s] = if denom > 0.0 {
            (q.rhs(&sum) + c * acc) / denom
        } else {
            q.unabsorbed(&sum)
        };
    }
    q.clamp(&mut x);
    x
}

/// The three statistics in one backward pass (one row walk per state).
fn backward_stats<M: MdpView>(m: &M, policy: &[usize]) -> PolicyStats {
    let n = m.num_states();
    let mut lifts = vec![0.0; n];
    let mut transfers = vec![0.0; n];
    let mut success = vec![0.0; n];
    for s in (0..n).rev() {
        let kind = m.kind(s);
        if kind.is_absorbing() {
            success[s] = Quantity::Success.absorbing(kind);
            continue;
        }
        let (mut al, mut at, mut asu) = (0.0, 0.0, 0.0);
        let sum = m.row(s, policy[s], |t, p, _| {
            al += p * lifts[t];
            at += p * transfers[t];
            asu += p * success[t];
        });
        let denom = 1.0 - sum.p_self;
        if denom > 0.0 {
            lifts[s] = (1.0 + al) / denom;
            transfers[s] = (sum.transfer_prob + at) / denom;
            success[s] = ((asu) / denom).clamp(0.0, 1.0);
        } else {
            lifts[s] = Quantity::Lifts.unabsorbed(&sum);
            transfers[s] = Quantity::Transfers.unabsorbed(&sum);
            success[s] = 0.0;
        }
    }
    PolicyStats {
        expected_lifts: lifts,
        expected_transfers: transfers,
        success_probability: success,
    }
}

/// States from which the absorbing set is reachable with positive probability, and those from
/// which it is reached with probability 1 (no reachable state outside the first set).
fn absorption_sets<M: MdpView>(m: &M, policy: &[usize]) -> (Vec<bool>, Vec<bool>) {
    let n = m.num_states();
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); n];
    for s in 0..n {
        if m.kind(s).is_absorbing() {
            continue;
        }
        m.row(s, policy[s], |t, p, _| {
            if p > 0.0 {
                preds[t].push(s);
            }
        });
    }
    let mut reaches: Vec<bool> = (0..n).map(|s| m.kind(s).is_absorbing()).collect();
    mark_predecessors(&preds, &mut reaches);
    // Bad = can reach a state that cannot reach the absorbing set.
    let mut bad: Vec<bool> = reaches.iter().map(|r| !r).collect();
    mark_predecessors(&preds, &mut bad);
    (reaches, bad.iter().map(|b| !b).collect())
}

/// Marks every state that reaches a marked one (`preds[t]`: the states with an edge into t).
fn mark_predecessors(preds: &[Vec<usize>], marked: &mut [bool]) {
    let mut stack: Vec<usize> = (0..marked.len()).filter(|&s| marked[s]).collect();
    while let Some(t) = stack.pop() {
        for &s in &preds[t] {
            if !marked[s] {
                marked[s] = true;
                stack.push(s);
            }
        }
    }
}

fn general<M: MdpView>(m: &M, policy: &[usize], q: Quantity) -> Result<Vec<f64>> {
    let n = m.num_states();
    let c = q.factor(m);
    let (reaches, sure) = absorption_sets(m, policy);
    // Discounted values (c < 1) are finite everywhere; other quantities need the right set.
    let solvable: Vec<bool> = (0..n)
        .map(|s| {
            !m.kind(s).is_absorbing()
                && match q {
                    Quantity::Value if c < 1.0 => true,
                    Quantity::Success => reaches[s],
                    _ => sure[s],
                }
        })
        .collect();
    let mut x = vec![0.0; n];
    for s in 0..n {
        let kind = m.kind(s);
        if kind.is_absorbing() {
            x[s] = q.absorbing(kind);
        } else if !solvable[s] {
            let sum = m.row(s, policy[s], |_, _, _| {});
            x[s] = match q {
                Quantity::Success => 0.0,
                _ => q.unabsorbed(&RowSummary {
                    transfer_prob: 1.0,
                    reward: -1.0,
                    ..sum
                }),
            };
        }
    }
    let idx: Vec<usize> = (0..n).filter(|&s| solvable[s]).collect();
    if idx.is_empty() {
        return Ok(x);
    }
    let mut pos = vec![usize::MAX; n];
    for (i, &s) in idx.iter().enumerate() {
        pos[s] = i;
    }
    let k = idx.len();
    if k <= DENSE_LIMIT {
        let mut a = vec![0.0; k * k];
        let mut b = vec![0.0; k];
        for (i, &s) in idx.iter().enumerate() {
            let mut known = 0.0;
            let sum = m.row(s, policy[s], |t, p, _| {
                if pos[t] == usize::MAX {
                    known += p * x[t];
                } else {
                    a[i * k + pos[t]] -= c * p;
                }
            });
            a[i * k + i] += 1.0 - c * sum.p_self;
            b[i] = q.rhs(&sum) + c * known;
        }
        let sol = dense_solve(&mut a, &mut b, k)?;
        for (i, &s) in idx.iter().enumerate() {
            x[s] = sol[i];
        }
    } else {
        gauss_seidel_chain(m, policy, q, &idx, &mut x)?;
    }
    q.clamp(&mut x);
    Ok(x)
}

fn gauss_seidel_chain<M: MdpView>(
    m: &M,
    policy: &[usize],
    q: Quantity,
    idx: &[usize],
    x: &mut [f64],
) -> Result<()> {
    let c = q.factor(m);
    for _ in 0..1_000_000 {
        let mut delta: f64 = 0.0;
        let mut scale: f64 = 1.0;
        for &s in idx.iter().rev() {
            let mut acc = 0.0;
            let sum = m.row(s, policy[s], |t, p, _| acc += p * x[t]);
            let v = (q.rhs(&sum) + c * acc) / (1.0 - c * sum.p_self);
            delta = delta.max((v - x[s]).abs());
            scale = scale.max(v.abs());
            x[s] = v;
        }
        if delta <= 1e-13 * scale {
            return Ok(());
        }
    }
    Err(MdpError::Evaluation(
        "Gauss-Seidel chain solve did not converge in 1e6 sweeps".into(),
    ))
}

/// Solves A x = b in place (row-major k x k) by Gaussian elimination with partial pivoting.
fn dense_solve(a: &mut [f64], b: &mut [f64], k: usize) -> Result<Vec<f64>> {
    for col in 0..k {
        let mut piv = col;
        for r in col + 1..k {
            if a[r * k + col].abs() > a[piv * k + col].abs() {
                piv = r;
            }
        }
        if a[piv * k + col].abs() < 1e-300 {
            return Err(MdpError::Evaluation(
                "singular absorbing-chain system".into(),
            ));
        }
        if piv != col {
            for j in 0..k {
                a.swap(col * k + j, piv * k + j);
            }
            b.swap(col, piv);
        }
        let d = a[col * k + col];
        for r in col + 1..k {
            let f = a[r * k + col] / d;
            if f == 0.0 {
                continue;
            }
            for j in col..k {
                a[r * k + j] -= f * a[col * k + j];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = vec![0.0; k];
    for r in (0..k).rev() {
        let mut v = b[r];
        for j in r + 1..k {
            v -= a[r * k + j] * x[j];
        }
        x[r] = v / a[r * k + r];
    }
    Ok(x)
}
