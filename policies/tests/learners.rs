//! DQN's replay and target update on scripted transitions; checkpoints give identical actions;
//! the same seed gives byte-identical network files.
#![allow(clippy::unwrap_used)]

mod common;

use mogt_mdp::seed::rng_from_seed;
use mogt_policies::dqn::DqnLearner;
use mogt_policies::rollout::Transitions;
use mogt_policies::train::Learner as _;
use mogt_policies::{Algo, EnvFacts, LearnedPolicy, MODEL_ENV, PolicyDir, TrainOptions, train};

/// Trainings take turns: a precaution from when concurrent burn trainings in one process were
/// not reproducible (lazily drawn weights, fixed for the estimators: docs/estimators.md); these
/// learners draw their weights from their own streams (docs/policies.md).
static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn turn() -> std::sync::MutexGuard<'static, ()> {
    TURN.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

#[test]
fn dqn_learns_scripted_terminal_rewards_and_copies_its_target() {
    let _t = turn();
    let facts = EnvFacts::probe(MODEL_ENV, &common::three_state_config()).unwrap();
    let hyper = serde_json::json!({"learning_starts": 0, "batch": 16, "target_every": 50,
        "reward_scale": 1.0, "hidden": [16], "lr": 1e-2, "lr_end": 1e-2});
    let mut l = DqnLearner::new(&facts, &hyper, 0.95, 2, None).unwrap();
    // Two envs in state [0, 2, 3]: action 0 ends with reward 1, action 1 with reward 0.
    let obs = [0.0, 2.0, 3.0, 0.0, 2.0, 3.0];
    let t = Transitions {
        obs: &obs,
        actions: &[0, 1],
        continuous: &[],
        rewards: &[1.0, 0.0],
        next_obs: &obs,
        terminated: &[true, true],
        truncated: &[false, false],
    };
    let mut rng = rng_from_seed(5);
    let before_target = l.q(&obs[..3], true).unwrap();
    for k in 0..49 {
        l.learn(&t, 0.0, &mut rng).unwrap();
        assert_eq!(l.replay_len(), 2 * (k + 1));
    }
    // 49 updates: the target is still the initial network; the online one has moved.
    assert_eq!(l.q(&obs[..3], true).unwrap(), before_target);
    assert_ne!(l.q(&obs[..3], false).unwrap(), before_target);
    l.learn(&t, 0.0, &mut rng).unwrap();
    assert_eq!(l.updates(), 50);
    assert_eq!(
        l.q(&obs[..3], true).unwrap(),
        l.q(&obs[..3], false).unwrap()
    );
    for _ in 0..250 {
        l.learn(&t, 0.0, &mut rng).unwrap();
    }
    // Terminal transitions: the targets are the rewards themselves.
    let q = l.q(&obs[..3], false).unwrap();
    assert!((q[0] - 1.0).abs() < 0.05 && q[1].abs() < 0.05, "{q:?}");
}

fn tiny(algo: Algo, steps: u64) -> TrainOptions {
    let mut o = TrainOptions::new(MODEL_ENV, algo);
    o.config = common::three_state_config();
    o.steps = Some(steps);
    o.envs = Some(4);
    o.seed = 11;
    o.hyper = match algo {
        Algo::Dqn => serde_json::json!({"hidden": [16], "learning_starts": 64, "batch": 32}),
        _ => serde_json::json!({"hidden": [16], "n_steps": 16, "minibatch": 32}),
    };
    o
}

#[test]
fn checkpoints_reload_to_identical_actions_and_bytes() {
    let _t = turn();
    for algo in [Algo::Dqn, Algo::Ppo] {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        train(&tiny(algo, 2_000), &PolicyDir::new(a.path()), &mut ()).unwrap();
        train(&tiny(algo, 2_000), &PolicyDir::new(b.path()), &mut ()).unwrap();
        let file = if algo == Algo::Dqn {
            "online.bpk"
        } else {
            "actor_critic.bpk"
        };
        let bytes = |d: &tempfile::TempDir| std::fs::read(d.path().join(file)).unwrap();
        assert_eq!(bytes(&a), bytes(&b), "{algo:?}: same seed, same weights");
        let (pa, pb) = (
            LearnedPolicy::load(a.path()).unwrap(),
            LearnedPolicy::load(b.path()).unwrap(),
        );
        let obs: Vec<f32> = (0..2)
            .flat_map(|t| [t as f32, 2.0, 3.0 - t as f32])
            .collect();
        let (mut x, mut y) = ([0i64; 2], [0i64; 2]);
        pa.greedy(&obs, &mut x).unwrap();
        pb.greedy(&obs, &mut y).unwrap();
        assert_eq!(x, y);
        // Resuming from the checkpoint continues the run.
        let more = train(&tiny(algo, 4_000), &PolicyDir::new(a.path()), &mut ()).unwrap();
        assert_eq!(more.steps_done, 4_000);
        assert!(more.complete);
    }
}

/// A one-step bandit with one Box action in [-1, 1] and reward -(a - 0.5)^2: Gaussian PPO must
/// move its mean to 0.5 and shrink its spread.
#[test]
fn gaussian_ppo_moves_its_mean_to_the_rewarded_action() {
    use mogt_envs::api::{BoxSpace, Space};
    use mogt_policies::ppo::PpoLearner;
    use mogt_policies::train::ActionsOut;
    let _t = turn();
    let unit = || Space::Box(BoxSpace::uniform(1, -1.0, 1.0).unwrap());
    let facts = EnvFacts {
        id: "scripted-bandit".into(),
        config: serde_json::Value::Null,
        obs_dim: 1,
        obs_space: unit(),
        action_space: unit(),
        num_actions: None,
        model_discount: None,
        reward_bound: None,
    };
    let hyper = serde_json::json!({"hidden": [16], "n_steps": 8, "minibatch": 64,
        "lr": 3e-3, "normalise_reward": false, "normalise_obs": false});
    let n = 16;
    let mut l = PpoLearner::new(&facts, &hyper, 0.99, n, None).unwrap();
    assert_eq!(l.action_width(), 1);
    let obs = vec![0.0f32; n];
    let (mut disc, mut cont) = (vec![0i64; n], vec![0f32; n]);
    let (done, live) = (vec![true; n], vec![false; n]);
    let steps = 1_200u64;
    let mut first = Vec::new();
    let mut last = Vec::new();
    for j in 0..steps {
        let mut rng = rng_from_seed(j);
        let out = ActionsOut {
            discrete: &mut disc,
            continuous: &mut cont,
        };
        l.act(&obs, &mut rng, out).unwrap();
        assert!(cont.iter().all(|a| (-1.0..=1.0).contains(a)), "clipped");
        if j < 4 {
            first.extend_from_slice(&cont);
        }
        if j >= steps - 40 {
            last.extend_from_slice(&cont);
        }
        let rewards: Vec<f64> = cont.iter().map(|&a| -f64::from(a - 0.5).powi(2)).collect();
        let t = Transitions {
            obs: &obs,
            actions: &disc,
            continuous: &cont,
            rewards: &rewards,
            next_obs: &obs,
            terminated: &done,
            truncated: &live,
        };
        l.learn(&t, j as f64 / steps as f64, &mut rng).unwrap();
    }
    let stats = |v: &[f32]| {
        let m = v.iter().map(|&a| f64::from(a)).sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|&a| (f64::from(a) - m).powi(2)).sum::<f64>() / v.len() as f64;
        (m, var.sqrt())
    };
    let ((m0, s0), (m1, s1)) = (stats(&first), stats(&last));
    assert!(m0.abs() < 0.3, "starts near 0: {m0}");
    assert!((m1 - 0.5).abs() < 0.08, "ends near 0.5: {m1} (sd {s1})");
    assert!(s1 < 0.6 * s0, "spread shrinks: {s0} -> {s1}");
}

/// `--algo ppo` on the Box env `mogt/Grasp-v0` trains, checkpoints and reloads to identical
/// continuous actions inside the bounds.
#[test]
fn ppo_on_a_box_env_reloads_to_identical_continuous_actions() {
    let _t = turn();
    let id = "mogt/Grasp-v0";
    let spec = mogt_envs::registry::spec(id).unwrap();
    let mut o = TrainOptions::new(id, Algo::Ppo);
    o.config = (spec.test_config)();
    o.steps = Some(64);
    o.envs = Some(2);
    o.seed = 3;
    o.hyper = serde_json::json!({"hidden": [8], "n_steps": 8, "minibatch": 8, "epochs": 2});
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    train(&o, &PolicyDir::new(a.path()), &mut ()).unwrap();
    train(&o, &PolicyDir::new(b.path()), &mut ()).unwrap();
    let bytes = |d: &tempfile::TempDir| std::fs::read(d.path().join("actor_critic.bpk")).unwrap();
    assert_eq!(bytes(&a), bytes(&b), "same seed, same weights");
    let (pa, pb) = (
        LearnedPolicy::load(a.path()).unwrap(),
        LearnedPolicy::load(b.path()).unwrap(),
    );
    assert_eq!(pa.action_width(), 4);
    let d = pa.facts().obs_dim;
    let obs: Vec<f32> = (0..2 * d).map(|i| (i % 7) as f32 * 0.1).collect();
    let (mut x, mut y) = (vec![0f32; 8], vec![0f32; 8]);
    pa.greedy_box(&obs, &mut x).unwrap();
    pb.greedy_box(&obs, &mut y).unwrap();
    assert_eq!(x, y);
    assert!(x.iter().all(|v| (-1.0..=1.0).contains(v)));
    // Discrete actions are refused with a message, as are mismatched lengths.
    let err = pa.greedy(&obs, &mut [0i64; 2]).unwrap_err().to_string();
    assert!(err.contains("continuous"), "{err}");
    assert!(pa.greedy_box(&obs, &mut [0f32; 3]).is_err());
}
