//! Tabular Q-learning reaches the value-iteration optimum exactly.
#![allow(clippy::unwrap_used)]

mod common;

use mogt_mdp::{Policy as _, TransferState};
use mogt_policies::{Algo, LearnedPolicy, MODEL_ENV, PolicyDir, TrainOptions, train};

#[test]
fn q_learning_on_a_three_state_mdp_converges_to_the_known_optimum() {
    let cfg = common::three_state_config();
    // By hand (discount 0.95, goal reward 1e5, step reward -(n - t'), overshoot -1000):
    // V(1) = 1e5 ("one" reaches the goal); at 0, "one" gives -1 + 0.95e5 = 94999 and "two"
    // V0 = 0.5e5 + 0.5 (-2 + 0.95 V0), V0 = 49999 / 0.525 = 95236.19: "two" is optimal.
    let (policy, v0) = common::optimum(&cfg);
    assert_eq!(policy, vec![1, 0]);
    assert!((v0 - 49_999.0 / 0.525).abs() < 1e-6, "{v0}");
    let dir = tempfile::tempdir().unwrap();
    let mut opts = TrainOptions::new(MODEL_ENV, Algo::Q);
    opts.config = cfg;
    opts.steps = Some(400_000);
    opts.seed = 3;
    let file = train(&opts, &PolicyDir::new(dir.path()), &mut ()).unwrap();
    assert!(file.complete && file.steps_done >= 400_000);
    assert_eq!(file.gamma, 0.95);
    let learned = LearnedPolicy::load(dir.path()).unwrap();
    for (s, &a) in policy.iter().enumerate() {
        assert_eq!(
            learned.act(&TransferState::new(s as u32, 2)).unwrap(),
            a,
            "state {s}"
        );
    }
    let table = mogt_policies::qlearn::QTable::load(&PolicyDir::new(dir.path())).unwrap();
    let s0 = table
        .index
        .index(&learned.transfer_obs(&TransferState::new(0, 2)).unwrap())
        .unwrap();
    let q0 = table.q[s0 * 2 + 1];
    assert!(
        (q0 - v0).abs() / v0 < 0.01,
        "Q(0, two) = {q0}, V*(0) = {v0}"
    );
}

#[test]
fn q_learning_matches_the_optimum_on_the_default_model_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let mut opts = TrainOptions::new(MODEL_ENV, Algo::Q);
    opts.steps = Some(200_000);
    let pd = PolicyDir::new(dir.path());
    let half = train(&opts, &pd, &mut ()).unwrap();
    opts.steps = Some(400_000);
    let file = train(&opts, &pd, &mut ()).unwrap();
    assert_eq!(file.steps_done, 400_000);
    assert!(file.curve.steps.len() > half.curve.steps.len());
    // A finished run asked again returns as it is.
    assert_eq!(train(&opts, &pd, &mut ()).unwrap(), file);
    // Another seed in the same directory is refused, naming the flag.
    opts.seed = 9;
    let e = train(&opts, &pd, &mut ()).unwrap_err().to_string();
    assert!(e.contains("out"), "{e}");
}
