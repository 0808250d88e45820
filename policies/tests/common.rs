//! Shared helpers of the policies integration tests.
#![allow(dead_code, clippy::unwrap_used)]

/// The 3-state model (t = 0, 1 and the goal 2) of the Q-learning test: "one" always lifts 1,
/// "two" lifts 0 or 2 with probability 1/2 each.
pub fn three_state_config() -> serde_json::Value {
    serde_json::json!({"model": {"n": 2, "actions": [
        {"name": "one", "probs": [0.0, 1.0]},
        {"name": "two", "probs": [0.5, 0.0, 0.5]}
    ]}})
}

/// The env's config as a model, solved exactly: (policy for s = 0..n-1, V(0)).
pub fn optimum(config: &serde_json::Value) -> (Vec<usize>, f64) {
    let m = mogt_policies::compare::plain_model(mogt_policies::MODEL_ENV, config)
        .unwrap()
        .unwrap();
    let sol = mogt_mdp::solve::exact(&m).unwrap();
    (sol.policy[..m.n() as usize].to_vec(), sol.values[0])
}
