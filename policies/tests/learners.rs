//! DQN's replay and target update on scripted transitions; checkpoints give identical actions;
//! the same seed gives byte-identical network files.
#![allow(clippy::unwrap_used)]

mod common;

use mogt_mdp::seed::rng_from_seed;
use mogt_policies::dqn::DqnLearner;
use mogt_policies::rollout::Transitions;
use mogt_policies::train::Learner as _;
use mogt_policies::{Algo, EnvFacts, LearnedPolicy, MODEL_ENV, PolicyDir, TrainOptions, train};

/// burn's CPU kernels share process-wide state: trainings take turns (docs/estimators.md).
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
