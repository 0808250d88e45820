//! `mogt/TransferModel-v0` samples exactly the MDP that value iteration solves: Monte Carlo
//! means of lifts, transfers and success under the optimal policy match the solver's exact
//! policy statistics, for a plain and a pile-aware model.

use mogt_envs::api::Env;
use mogt_envs::envs::transfer_model::DEFAULT_MODEL_JSON;
use mogt_envs::envs::{TransferModelConfig, TransferModelEnv};
use mogt_mdp::{MogtMdp, PileMdp, SolveOptions, SolverKind, policy_stats, solve};

/// Mean and standard error of (lifts, transfers, success) over `episodes` episodes.
fn monte_carlo(
    env: &mut TransferModelEnv,
    act: &dyn Fn(&[f32; 3]) -> usize,
    episodes: u64,
) -> [(f64, f64); 3] {
    let mut sums = [[0.0f64; 2]; 3];
    for ep in 0..episodes {
        let (mut obs, _) = env.reset(Some(1000 + ep), None).unwrap();
        loop {
            let s = env.step(&act(&obs)).unwrap();
            obs = s.obs;
            if s.done() {
                assert!(s.terminated, "an episode was truncated");
                for (j, key) in ["lifts", "transfers", "success"].iter().enumerate() {
                    let x = s.info.get(key).unwrap();
                    sums[j][0] += x;
                    sums[j][1] += x * x;
                }
                break;
            }
        }
    }
    let n = episodes as f64;
    sums.map(|[s, s2]| {
        let mean = s / n;
        (mean, ((s2 / n - mean * mean).max(0.0) / n).sqrt())
    })
}

fn check(name: &str, got: (f64, f64), want: f64) {
    let tol = 5.0 * got.1 + 1e-9;
    assert!(
        (got.0 - want).abs() <= tol,
        "{name}: Monte Carlo {} +- {} vs exact {want}",
        got.0,
        got.1
    );
}

#[test]
fn plain_model_env_matches_exact_policy_statistics() {
    let model = MogtMdp::from_json_str(DEFAULT_MODEL_JSON).unwrap();
    let sol = solve(&model, SolverKind::Vi, &SolveOptions::default()).unwrap();
    let stats = policy_stats(&model, &sol.policy).unwrap();
    let mut env = TransferModelEnv::new(TransferModelConfig {
        max_steps: 100_000,
        ..TransferModelConfig::default()
    })
    .unwrap();
    let policy = sol.policy.clone();
    let mc = monte_carlo(&mut env, &|o| policy[o[0] as usize], 20_000);
    check("lifts", mc[0], stats.expected_lifts[0]);
    check("transfers", mc[1], stats.expected_transfers[0]);
    check("success", mc[2], stats.success_probability[0]);
    // A wrong model would be caught: the random policy needs clearly more lifts.
    assert!(stats.expected_lifts[0] < 6.0, "{}", stats.expected_lifts[0]);
}

#[test]
fn pile_model_env_matches_exact_policy_statistics() {
    let text = r#"{"n": 4, "source": 6,
        "actions": [{"name": "big", "probs": [0.1, 0.2, 0.3, 0.4], "drop_probability": 0.1},
                    {"name": "one", "probs": [0.2, 0.8],
                     "by_source": [{"max_left": 3, "probs": [0.5, 0.5]}]}]}"#;
    let model = PileMdp::from_json_str(text).unwrap();
    let sol = solve(&model, SolverKind::Vi, &SolveOptions::default()).unwrap();
    let stats = policy_stats(&model, &sol.policy).unwrap();
    let mut env = TransferModelEnv::new(TransferModelConfig {
        model: Some(serde_json::from_str(text).unwrap()),
        max_steps: 100_000,
        ..TransferModelConfig::default()
    })
    .unwrap();
    let policy = sol.policy.clone();
    let act = |o: &[f32; 3]| policy[model.index(o[0] as u32, o[2] as u32)];
    let mc = monte_carlo(&mut env, &act, 20_000);
    let start = model.index(0, 6);
    check("lifts", mc[0], stats.expected_lifts[start]);
    check("transfers", mc[1], stats.expected_transfers[start]);
    check("success", mc[2], stats.success_probability[start]);
}
