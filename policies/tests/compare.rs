//! `compare` reproduces the exact statistics of each policy on a tiny model.
#![allow(clippy::unwrap_used)]

mod common;

use mogt_policies::compare::{CompareOptions, PolicySpec, compare, markdown};
use mogt_policies::{Algo, MODEL_ENV, PolicyDir, TrainOptions, train};

#[test]
fn deterministic_model_gives_the_exact_numbers() {
    // Always lifts exactly 1 of n = 3: three lifts, three transfers, certain success.
    let config =
        serde_json::json!({"model": {"n": 3, "actions": [{"name": "one", "probs": [0, 1]}]}});
    let r = compare(&CompareOptions {
        env: MODEL_ENV.into(),
        config,
        policies: vec![PolicySpec::Optimal, PolicySpec::Single],
        episodes: 50,
        seed: 1,
    })
    .unwrap();
    for p in &r.policies {
        assert_eq!(
            (p.lifts.mean, p.lifts.ci_low, p.lifts.ci_high),
            (3.0, 3.0, 3.0)
        );
        assert_eq!(p.transfers.mean, 3.0);
        assert_eq!(p.success.mean, 1.0);
        let e = p.exact.unwrap();
        assert_eq!(
            (
                e.expected_lifts,
                e.expected_transfers,
                e.success_probability
            ),
            (3.0, 3.0, 1.0)
        );
        assert_eq!(p.regret.unwrap().lifts, 0.0);
    }
}

#[test]
fn sampled_intervals_cover_the_exact_statistics_and_learned_policies_join() {
    let config = common::three_state_config();
    let dir = tempfile::tempdir().unwrap();
    let mut opts = TrainOptions::new(MODEL_ENV, Algo::Q);
    opts.config = config.clone();
    opts.steps = Some(400_000);
    train(&opts, &PolicyDir::new(dir.path()), &mut ()).unwrap();
    let r = compare(&CompareOptions {
        env: MODEL_ENV.into(),
        config: serde_json::Value::Null,
        policies: vec![
            PolicySpec::Optimal,
            PolicySpec::Naive,
            PolicySpec::Single,
            PolicySpec::Dir(dir.path().to_path_buf()),
        ],
        episodes: 20_000,
        seed: 7,
    })
    .unwrap();
    // The config came from the POLICY_DIR.
    assert_eq!(r.config, config);
    let opt = r.optimal.unwrap();
    // Within the interval; a degenerate one (all samples equal) allows the exact's rounding.
    let covers =
        |e: &mogt_mdp::montecarlo::Estimate, x: f64| e.ci_low - 1e-9 <= x && x <= e.ci_high + 1e-9;
    for p in &r.policies {
        let e = p.exact.unwrap();
        assert!(
            covers(&p.lifts, e.expected_lifts),
            "{}: {:?} vs {}",
            p.name,
            p.lifts,
            e.expected_lifts
        );
        assert!(covers(&p.transfers, e.expected_transfers), "{}", p.name);
        assert!(
            covers(&p.success, e.success_probability),
            "{}: {:?}",
            p.name,
            p.success
        );
    }
    // The learned (last) policy is the optimum: zero regret, the same sampled episodes.
    let learned = &r.policies[3];
    assert_eq!(learned.algo.as_deref(), Some("q"));
    assert_eq!(learned.regret.unwrap().lifts, 0.0);
    assert_eq!(learned.lifts, r.policies[0].lifts);
    // The optimum lifts with "two" (0 or 2 objects) from 0 until it succeeds: 2 lifts expected.
    assert!(
        (opt.expected_lifts - 2.0).abs() < 1e-12,
        "{}",
        opt.expected_lifts
    );
    let md = markdown(&r);
    assert!(md.contains("| optimal |") && md.contains("(q)"), "{md}");
}
