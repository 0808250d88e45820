//! Property tests of the solvers, the policy statistics and the model parser (docs/mdp.md).
#![allow(clippy::unwrap_used)]

use mogt_mdp::view::StateKind;
use mogt_mdp::*;
use proptest::prelude::*;

/// A random valid MOGT model as JSON text.
fn model_text() -> impl Strategy<Value = String> {
    let pmf = prop::collection::vec(prop_oneof![1 => Just(0.0), 4 => 0.01f64..1.0], 1..=7)
        .prop_map(|mut w| {
            if w.iter().sum::<f64>() == 0.0 {
                w[0] = 1.0;
            }
            let s: f64 = w.iter().sum();
            w.iter().map(|x| x / s).collect::<Vec<f64>>()
        });
    (
        1u32..=30,
        prop::collection::vec(pmf, 1..=6),
        prop::bool::ANY,
        0usize..3,
        0.5f64..0.999,
    )
        .prop_map(|(n, pmfs, terminal, rule, discount)| {
            let rule = ["penalty", "state", "state+penalty"][rule];
            let actions: Vec<_> = pmfs
                .iter()
                .enumerate()
                .map(|(i, p)| serde_json::json!({"name": format!("a{i}"), "probs": p}))
                .collect();
            serde_json::json!({
                "n": n, "actions": actions,
                "semantics": if terminal { "terminal" } else { "return" },
                "overshoot_reward": rule,
                "discount": discount,
            })
            .to_string()
        })
}

/// A random monotone tabular MDP (transitions only to higher states, self-loops allowed).
fn monotone_tabular() -> impl Strategy<Value = TabularMdp> {
    (2usize..12, 1usize..4, 0.5f64..0.99, any::<u64>()).prop_map(|(n, a, g, seed)| {
        use rand::Rng as _;
        let mut rng = seed::rng_from_seed(seed);
        let mut kinds = vec![StateKind::Transient; n];
        kinds.push(StateKind::Goal);
        kinds.push(StateKind::Failure);
        let mut tr = Vec::new();
        for s in 0..n {
            for act in 0..a {
                let targets: Vec<usize> = std::iter::once(s)
                    .chain((s + 1..n + 2).filter(|_| rng.random::<f64>() < 0.5))
                    .collect();
                let w: Vec<f64> = targets.iter().map(|_| rng.random::<f64>() + 0.01).collect();
                let sum: f64 = w.iter().sum();
                for (t, x) in targets.iter().zip(&w) {
                    tr.push(Transition {
                        from: s,
                        action: act,
                        to: *t,
                        prob: x / sum,
                        reward: rng.random_range(-10.0..10.0),
                        transfers: *t != s && rng.random::<bool>(),
                    });
                }
            }
        }
        TabularMdp::new(kinds, (0..a).map(|i| format!("a{i}")).collect(), g, 0, &tr).unwrap()
    })
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    a == b || (a - b).abs() <= tol * (1.0 + b.abs())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn bellman_residual_is_within_tolerance(text in model_text()) {
        let m = MogtMdp::from_json_str(&text).unwrap();
        for kind in [SolverKind::Exact, SolverKind::Vi, SolverKind::Pi] {
            let sol = solve(&m, kind, &SolveOptions::default()).unwrap();
            let r = solve::bellman_residual(&m, &sol.values);
            prop_assert_eq!(r, sol.residual);
            let scale = sol.values.iter().fold(1.0f64, |x, v| x.max(v.abs()));
            prop_assert!(r <= 1e-6 + 1e-12 * scale, "{:?}: residual {}", kind, r);
        }
    }

    #[test]
    fn exact_equals_value_iteration_on_monotone_models(text in model_text(), t in monotone_tabular()) {
        let m = MogtMdp::from_json_str(&text).unwrap();
        let tight = SolveOptions { tolerance: 1e-11, ..SolveOptions::default() };
        let e = solve(&m, SolverKind::Exact, &tight).unwrap();
        let v = solve(&m, SolverKind::Vi, &tight).unwrap();
        for (x, y) in e.values.iter().zip(&v.values) {
            prop_assert!(close(*x, *y, 1e-9), "{} vs {}", x, y);
        }
        let e = solve(&t, SolverKind::Exact, &tight).unwrap();
        let v = solve(&t, SolverKind::Vi, &tight).unwrap();
        let p = solve(&t, SolverKind::Pi, &tight).unwrap();
        for s in 0..e.values.len() {
            prop_assert!(close(e.values[s], v.values[s], 1e-9));
            prop_assert!(close(e.values[s], p.values[s], 1e-9));
        }
    }

    #[test]
    fn stored_and_structured_models_agree(text in model_text()) {
        let m = MogtMdp::from_json_str(&text).unwrap();
        let t = m.to_tabular().unwrap();
        let a = solve(&m, SolverKind::Exact, &SolveOptions::default()).unwrap();
        let b = solve(&t, SolverKind::Exact, &SolveOptions::default()).unwrap();
        for (x, y) in a.values.iter().zip(&b.values) {
            prop_assert!(close(*x, *y, 1e-12));
        }
        let sa = policy_stats(&m, &a.policy).unwrap();
        let sb = policy_stats(&t, &a.policy).unwrap();
        prop_assert!(close(sa.success_probability[0], sb.success_probability[0], 1e-12));
    }

}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn invalid_pmfs_are_rejected_naming_the_field(
        mut probs in prop::collection::vec(0.0f64..1.0, 1..6),
        which in 0usize..3,
        at in 0usize..6,
        idx in 0usize..3,
    ) {
        let at = at % probs.len();
        let s: f64 = probs.iter().sum();
        if s > 0.0 { for p in &mut probs { *p /= s; } } else { probs[0] = 1.0; }
        let token = match which {
            0 => { probs[at] += 0.01; None }               // sums to 1.01
            1 => { probs[at] = -probs[at] - 0.001; None }  // negative entry
            _ => Some(at),                                  // NaN entry
        };
        let mut list: Vec<String> = probs.iter().map(|p| format!("{p:?}")).collect();
        if let Some(i) = token { list[i] = "NaN".into(); }
        let mut acts = vec![r#"{"name": "ok0", "probs": [0.5, 0.5]}"#.to_string(); 3];
        for (i, a) in acts.iter_mut().enumerate() { *a = a.replace("ok0", &format!("ok{i}")); }
        acts[idx] = format!(r#"{{"name": "bad", "probs": [{}]}}"#, list.join(", "));
        let text = format!(r#"{{"n": 4, "actions": [{}]}}"#, acts.join(", "));
        let err = MogtMdp::from_json_str(&text).unwrap_err().to_string();
        let field = format!("actions[{idx}].probs");
        prop_assert!(err.contains(&field), "{}", err);
    }

    #[test]
    fn the_parser_never_panics(text in ".{0,200}") {
        let _ = MogtMdp::from_json_str(&text);
        let _ = PileMdp::from_json_str(&text);
    }

    #[test]
    fn mutated_models_never_panic(text in model_text(), cut in 0usize..400, junk in "[\\[\\]{}\",:a-z0-9.-]{0,5}") {
        let cut = cut.min(text.len());
        let mutated = format!("{}{}{}", &text[..cut], junk, &text[cut..]);
        if let Ok(m) = MogtMdp::from_json_str(&mutated) {
            let _ = solve(&m, SolverKind::Exact, &SolveOptions::default()).unwrap();
        }
    }
}

#[test]
fn monte_carlo_is_bitwise_deterministic() {
    let m = MogtMdp::from_json_str(include_str!("../../examples/paper.json")).unwrap();
    let sol = solve(&m, SolverKind::Exact, &SolveOptions::default()).unwrap();
    let a = simulate(&m, &sol.policy, 500, 11, 10_000).unwrap();
    let b = simulate(&m, &sol.policy, 500, 11, 10_000).unwrap();
    let c = simulate(&m, &sol.policy, 500, 12, 10_000).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.lifts.mean.to_bits(), c.lifts.mean.to_bits());
}

/// The draw that once failed CI: 0.675 in 2000 episodes against p = 0.7068 is 3.1 sigma, and
/// 10^6 episodes give 0.7068, so the model is right and the old bound was too tight.
#[test]
fn the_ci_flake_case_is_within_the_bound_and_unbiased() {
    let text = r#"{"actions":[{"name":"a0","probs":[0.16546935834337578,0.0,0.5055509306299687,0.10071702345441645,0.22826268757223908]},{"name":"a1","probs":[0.0,0.4907368226456715,0.0,0.46816861519442016,0.04109456215990842]}],"discount":0.9407688856922686,"n":15,"overshoot_reward":"penalty","semantics":"terminal"}"#;
    let m = MogtMdp::from_json_str(text).unwrap();
    let sol = solve(&m, SolverKind::Exact, &SolveOptions::default()).unwrap();
    let p = policy_stats(&m, &sol.policy).unwrap().success_probability[0];
    let small = simulate(&m, &sol.policy, 2000, 3803804037822588145, 1_000_000).unwrap();
    assert!(
        (small.success.mean - p).abs()
            <= 2.5 * (small.success.ci_high - small.success.ci_low) / 2.0
    );
    let big = simulate(&m, &sol.policy, 200_000, 1, 1_000_000).unwrap();
    assert!(
        big.success.ci_low - 1e-3 <= p && p <= big.success.ci_high + 1e-3,
        "{:?} vs {p}",
        big.success
    );
}

proptest! {
    // A fixed seed: this test is statistical, and CI must not turn red on a new draw.
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6d6f_6774),
        ..ProptestConfig::default()
    })]

    #[test]
    fn exact_statistics_agree_with_monte_carlo(text in model_text(), seed in any::<u64>()) {
        let m = MogtMdp::from_json_str(&text).unwrap();
        let sol = solve(&m, SolverKind::Exact, &SolveOptions::default()).unwrap();
        let st = policy_stats(&m, &sol.policy).unwrap();
        prop_assume!(st.expected_lifts[0].is_finite() && st.expected_lifts[0] < 200.0);
        let mc = simulate(&m, &sol.policy, 2000, seed, 1_000_000).unwrap();
        prop_assert_eq!(mc.truncated, 0);
        // A 95 % interval misses 1 time in 20 by design; 2.5 half-widths (about 4.9 sigma)
        // makes a false alarm over all cases negligible while a real bias still shows.
        let within = |e: &Estimate, x: f64| {
            let h = (e.ci_high - e.ci_low) / 2.0;
            (e.mean - x).abs() <= 2.5 * h + 1e-12
        };
        prop_assert!(within(&mc.lifts, st.expected_lifts[0]), "lifts {:?} vs {}", mc.lifts, st.expected_lifts[0]);
        prop_assert!(within(&mc.transfers, st.expected_transfers[0]), "transfers {:?} vs {}", mc.transfers, st.expected_transfers[0]);
        // The success check once used the bare interval widened by 0.01 (about 4 sigma in all,
        // but only 1 sigma beyond the interval at p near 0.5); a 3.1 sigma fluke failed CI.
        prop_assert!(within(&mc.success, st.success_probability[0]), "success {:?} vs {}", mc.success, st.success_probability[0]);
    }
}
