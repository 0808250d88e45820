//! Acceptance check of the solver contract (docs/mdp.md): on 100 random valid models (n <= 30, up
//! to 6 actions, q <= 6, both semantics, discount 0.5-0.999) `mogt solve` (every solver) returns an
//! optimal policy, values within 1e-6 relative of the optimum and expected lifts, transfers and
//! success probability within 1e-6 of exact. The reference is independent of mogt-mdp: the model is
//! expanded into dense matrices straight from the rules in docs/mdp.md and solved by Howard's policy
//! iteration with Gaussian elimination.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]
use mogt_mdp::seed::{rng_from_seed, substream};
use rand::Rng as _;
use serde_json::{Value, json};
use std::process::Command;

/// Dense model: p[a][s][s'], r[a][s] (expected reward), tp[a][s] (transfer probability).
struct Dense {
    states: usize,
    transient: usize,
    goal: usize,
    actions: usize,
    discount: f64,
    p: Vec<Vec<Vec<f64>>>,
    r: Vec<Vec<f64>>,
    tp: Vec<Vec<f64>>,
}

fn dense(model: &Value) -> Dense {
    let n = model["n"].as_u64().unwrap() as usize;
    let terminal = model["semantics"] == "terminal";
    let goal_r = model["goal_reward"].as_f64().unwrap();
    let pen = model["overshoot_penalty"].as_f64().unwrap();
    let rule = model["overshoot_reward"].as_str().unwrap().to_string();
    let acts = model["actions"].as_array().unwrap();
    let states = n + 2;
    let mut d = Dense {
        states,
        transient: n,
        goal: n,
        actions: acts.len(),
        discount: model["discount"].as_f64().unwrap(),
        p: vec![vec![vec![0.0; states]; states]; acts.len()],
        r: vec![vec![0.0; states]; acts.len()],
        tp: vec![vec![0.0; states]; acts.len()],
    };
    for (a, act) in acts.iter().enumerate() {
        for s in 0..n {
            for (k, pk) in act["probs"].as_array().unwrap().iter().enumerate() {
                let pk = pk.as_f64().unwrap();
                let t = s + k;
                let (next, reward) = if t < n {
                    (t, -((n - t) as f64))
                } else if t == n {
                    (n, goal_r)
                } else {
                    let dist = (n - s) as f64;
                    let rew = match rule.as_str() {
                        "penalty" => pen,
                        "state" => -dist,
                        _ => -dist + pen,
                    };
                    (if terminal { n + 1 } else { s }, rew)
                };
                d.p[a][s][next] += pk;
                d.r[a][s] += pk * reward;
                if k >= 1 && t <= n {
                    d.tp[a][s] += pk;
                }
            }
        }
    }
    d
}

/// Solves A x = b (dense, partial pivoting); None if singular.
fn gauss(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let k = b.len();
    for c in 0..k {
        let piv = (c..k).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[piv][c].abs() < 1e-12 {
            return None;
        }
        a.swap(c, piv);
        b.swap(c, piv);
        for r in c + 1..k {
            let f = a[r][c] / a[c][c];
            for j in c..k {
                a[r][j] -= f * a[c][j];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; k];
    for r in (0..k).rev() {
        x[r] = (b[r] - (r + 1..k).map(|j| a[r][j] * x[j]).sum::<f64>()) / a[r][r];
    }
    Some(x)
}

/// x = b + c P_pi x on the given transient subset (others fixed to `fixed`).
fn chain(
    d: &Dense,
    pi: &[usize],
    c: f64,
    b: &[f64],
    set: &[usize],
    fixed: &[f64],
) -> Option<Vec<f64>> {
    let k = set.len();
    let mut a = vec![vec![0.0; k]; k];
    let mut rhs = vec![0.0; k];
    for (i, &s) in set.iter().enumerate() {
        a[i][i] += 1.0;
        rhs[i] = b[s];
        for t in 0..d.states {
            let p = d.p[pi[s]][s][t];
            match set.iter().position(|&u| u == t) {
                Some(j) => a[i][j] -= c * p,
                None => rhs[i] += c * p * fixed[t],
            }
        }
    }
    let sol = gauss(a, rhs)?;
    let mut x = fixed.to_vec();
    for (i, &s) in set.iter().enumerate() {
        x[s] = sol[i];
    }
    Some(x)
}

fn policy_value(d: &Dense, pi: &[usize]) -> Vec<f64> {
    let b: Vec<f64> = (0..d.states)
        .map(|s| if s < d.transient { d.r[pi[s]][s] } else { 0.0 })
        .collect();
    let all: Vec<usize> = (0..d.transient).collect();
    chain(d, pi, d.discount, &b, &all, &vec![0.0; d.states]).expect("discount < 1: nonsingular")
}

/// Howard policy iteration: the reference optimum.
fn reference_optimum(d: &Dense) -> Vec<f64> {
    let mut pi = vec![0usize; d.states];
    loop {
        let v = policy_value(d, &pi);
        let mut changed = false;
        for s in 0..d.transient {
            let q = |a: usize| {
                d.r[a][s] + d.discount * (0..d.states).map(|t| d.p[a][s][t] * v[t]).sum::<f64>()
            };
            let cur = q(pi[s]);
            for a in 0..d.actions {
                if q(a) > cur + 1e-9 * (1.0 + cur.abs()) {
                    pi[s] = a;
                    changed = true;
                }
            }
        }
        if !changed {
            return v;
        }
    }
}

/// (lifts, transfers, success) from state 0; lifts/transfers None when not absorbed surely.
fn reference_stats(d: &Dense, pi: &[usize]) -> (Option<f64>, Option<f64>, f64) {
    // States that can reach the goal or failure, and those that are absorbed with probability 1.
    let edge = |s: usize, t: usize| s < d.transient && t != s && d.p[pi[s]][s][t] > 0.0;
    // Grows `set` to every transient state with an edge into it (a fixed point).
    let close_backwards = |mut set: Vec<bool>| {
        loop {
            let before = set.clone();
            for s in 0..d.transient {
                if (0..d.states).any(|t| edge(s, t) && set[t]) {
                    set[s] = true;
                }
            }
            if set == before {
                return set;
            }
        }
    };
    let reach = close_backwards((0..d.states).map(|s| s >= d.transient).collect());
    let bad = close_backwards(reach.iter().map(|r| !r).collect());
    let mut fixed = vec![0.0; d.states];
    fixed[d.goal] = 1.0;
    let zero = vec![0.0; d.states];
    let can: Vec<usize> = (0..d.transient).filter(|&s| reach[s]).collect();
    let success = if reach[0] {
        chain(d, pi, 1.0, &zero, &can, &fixed).unwrap()[0]
    } else {
        0.0
    };
    if bad[0] {
        return (None, None, success);
    }
    let sure: Vec<usize> = (0..d.transient).filter(|&s| !bad[s]).collect();
    let ones: Vec<f64> = (0..d.states)
        .map(|s| if s < d.transient { 1.0 } else { 0.0 })
        .collect();
    let tp: Vec<f64> = (0..d.states)
        .map(|s| if s < d.transient { d.tp[pi[s]][s] } else { 0.0 })
        .collect();
    let lifts = chain(d, pi, 1.0, &ones, &sure, &zero).unwrap()[0];
    let transfers = chain(d, pi, 1.0, &tp, &sure, &zero).unwrap()[0];
    (Some(lifts), Some(transfers), success)
}

fn random_model(i: u64) -> Value {
    let mut rng = rng_from_seed(substream(2026, i));
    let n = rng.random_range(1..=30u64);
    let na = rng.random_range(1..=6usize);
    let actions: Vec<Value> = (0..na)
        .map(|a| {
            let q = rng.random_range(0..=6usize);
            let mut w: Vec<f64> = (0..=q)
                .map(|_| {
                    if rng.random::<f64>() < 0.2 {
                        0.0
                    } else {
                        rng.random::<f64>()
                    }
                })
                .collect();
            if w.iter().sum::<f64>() == 0.0 {
                w[q] = 1.0;
            }
            let sum: f64 = w.iter().sum();
            json!({"name": format!("A{a}"), "probs": w.iter().map(|x| x / sum).collect::<Vec<_>>()})
        })
        .collect();
    let semantics = if rng.random::<bool>() {
        "return"
    } else {
        "terminal"
    };
    let rule = ["penalty", "state", "state+penalty"][rng.random_range(0..3)];
    json!({
        "n": n, "actions": actions, "semantics": semantics, "overshoot_reward": rule,
        "discount": rng.random_range(0.5..0.999),
        "goal_reward": if rng.random::<bool>() { 100000.0 } else { rng.random_range(10.0..1000.0) },
        "overshoot_penalty": if rng.random::<bool>() { -1000.0 } else { -rng.random_range(0.0..50.0) },
    })
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1.0)
}

#[test]
fn hundred_random_models_match_an_independent_solver() {
    let dir = tempfile::tempdir().unwrap();
    let mut improper = 0;
    for i in 0..100 {
        let model = random_model(i);
        let path = dir.path().join(format!("m{i}.json"));
        std::fs::write(&path, model.to_string()).unwrap();
        let d = dense(&model);
        let v_star = reference_optimum(&d);
        for solver in ["exact", "vi", "pi"] {
            let out = Command::new(env!("CARGO_BIN_EXE_mogt"))
                .args(["solve", path.to_str().unwrap(), "--solver", solver])
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "model {i}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let sol: Value = serde_json::from_slice(&out.stdout).unwrap();
            let names: Vec<String> = serde_json::from_value(sol["policy"].clone()).unwrap();
            let mut pi: Vec<usize> = names.iter().map(|s| s[1..].parse().unwrap()).collect();
            pi.extend([0, 0]);
            let values: Vec<f64> = serde_json::from_value(sol["values"].clone()).unwrap();
            let v_pi = policy_value(&d, &pi);
            for s in 0..d.transient {
                assert!(
                    close(values[s], v_star[s], 1e-6),
                    "model {i} {solver} V({s}) {} vs {}",
                    values[s],
                    v_star[s]
                );
                assert!(
                    close(v_pi[s], v_star[s], 1e-6),
                    "model {i} {solver}: policy not optimal at {s}"
                );
            }
            let (lifts, transfers, success) = reference_stats(&d, &pi);
            assert!(
                (sol["success_probability"].as_f64().unwrap() - success).abs() <= 1e-6,
                "model {i} {solver} success"
            );
            match (lifts, transfers) {
                (Some(l), Some(t)) => {
                    assert!(
                        close(sol["expected_lifts"].as_f64().unwrap(), l, 1e-6),
                        "model {i} {solver} lifts"
                    );
                    assert!(
                        close(sol["expected_transfers"].as_f64().unwrap(), t, 1e-6),
                        "model {i} {solver} transfers"
                    );
                }
                _ => {
                    improper += 1;
                    assert!(
                        sol["expected_lifts"].is_null(),
                        "model {i} {solver}: infinite lifts as null"
                    );
                }
            }
        }
    }
    // Most random models have a proper optimal policy; the check above must mostly be exercised.
    assert!(improper < 60, "{improper}");
}
