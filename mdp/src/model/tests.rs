//! Unit tests of the MOGT model.
#![allow(clippy::unwrap_used, clippy::panic)]

use super::*;

const GOOD: &str = r#"{"n": 10, "actions": [{"name": "BEPG", "probs": [0.06, 0.16, 0.16, 0.42, 0.20]},
    {"name": "CPPG1", "probs": [0.1, 0.8, 0.1]}], "semantics": "return",
    "overshoot_reward": "penalty", "discount": 0.95, "goal_reward": 100000,
    "overshoot_penalty": -1000}"#;

fn err(text: &str) -> String {
    MogtMdp::from_json_str(text).unwrap_err().to_string()
}

#[test]
fn parses_the_contract_example() {
    let m = MogtMdp::from_json_str(GOOD).unwrap();
    assert_eq!(m.n(), 10);
    assert_eq!(m.actions().len(), 2);
    assert_eq!(m.actions()[0].capacity(), 4);
    assert!((m.actions()[0].expectation() - 2.54).abs() < 1e-12);
    let round = MogtMdp::from_json_str(&m.to_json_string()).unwrap();
    assert_eq!(round, m);
}

#[test]
fn defaults_apply() {
    let m = MogtMdp::from_json_str(r#"{"n": 3, "actions": [{"name": "a", "probs": [0.5, 0.5]}]}"#)
        .unwrap();
    assert_eq!(m.discount(), 0.95);
    assert_eq!(m.goal_reward(), 100_000.0);
    assert_eq!(m.overshoot_penalty(), -1000.0);
    assert_eq!(m.semantics(), Semantics::Return);
    assert_eq!(m.overshoot_reward(), OvershootReward::Penalty);
}

#[test]
fn bad_models_name_the_field() {
    let a = r#""actions": [{"name": "a", "probs": [0.5, 0.5]}]"#;
    assert!(err(r#"{"n": 0, "actions": [{"name": "a", "probs": [1.0]}]}"#).contains("`n`"));
    assert!(
        err(r#"{"n": 2, "actions": [{"name": "a", "probs": [0.5, 0.4]}]}"#)
            .contains("actions[0].probs")
    );
    assert!(
        err(r#"{"n": 2, "actions": [{"name": "a", "probs": [1.5, -0.5]}]}"#)
            .contains("actions[0].probs[1]")
    );
    assert!(
        err(r#"{"n": 2, "actions": [{"name": "a", "probs": [NaN, 1.0]}]}"#)
            .contains("actions[0].probs[0]")
    );
    assert!(err(&format!(r#"{{"n": 2, {a}, "colour": 1}}"#)).contains("colour"));
    assert!(err(&format!(r#"{{"n": 2, {a}, "discount": 1.0}}"#)).contains("discount"));
    assert!(err(&format!(r#"{{"n": 2, {a}, "discount": 0}}"#)).contains("discount"));
    assert!(err(&format!(r#"{{"n": 2, {a}, "semantics": "bounce"}}"#)).contains("semantics"));
    assert!(
        err(
            r#"{"n": 2, "actions": [{"name": "a", "probs": [1.0]}, {"name": "a", "probs": [1.0]}]}"#
        )
        .contains("actions[1].name")
    );
    assert!(
        err(r#"{"n": 2, "actions": [{"name": "a", "probs": [1.0], "x": 2}]}"#)
            .contains("actions[0].x")
    );
    assert!(err(r#"{"n": -2, "actions": []}"#).contains("`n`"));
    assert!(err(r#"{"n": 2, "actions": []}"#).contains("actions"));
    assert!(err(r#"{"n": 2, "actions": [{"name": "a", "probs": [1.0]"#).contains("malformed"));
}

#[test]
fn discount_one_is_fine_with_state_reward_or_terminal() {
    let a = r#""actions": [{"name": "a", "probs": [0.5, 0.5]}]"#;
    for extra in [
        r#""overshoot_reward": "state""#,
        r#""semantics": "terminal""#,
    ] {
        MogtMdp::from_json_str(&format!(r#"{{"n": 3, {a}, "discount": 1, {extra}}}"#)).unwrap();
    }
    // No action lifts exactly one: s = n - 1 can never be left under `return`.
    let e = err(
        r#"{"n": 3, "actions": [{"name": "a", "probs": [0.5, 0, 0.5]}], "discount": 1, "overshoot_reward": "state"}"#,
    );
    assert!(e.contains("actions"), "{e}");
}

#[test]
fn apply_follows_algorithm_1() {
    let m = MogtMdp::from_json_str(GOOD).unwrap();
    let o = m.apply(8, 0, 3).unwrap();
    assert!(o.overshoot && !o.done && o.next == 8 && o.reward == -1000.0);
    let o = m.apply(8, 0, 2).unwrap();
    assert!(o.success && o.done && o.next == 10 && o.reward == 100_000.0);
    let o = m.apply(2, 0, 3).unwrap();
    assert_eq!((o.next, o.reward, o.transferred), (5, -5.0, 3));
    assert!(m.apply(10, 0, 1).is_err());
    assert!(m.apply(0, 7, 1).is_err());
}

#[test]
fn rows_match_apply() {
    for sem in ["return", "terminal"] {
        let text = GOOD.replace("\"return\"", &format!("\"{sem}\""));
        let m = MogtMdp::from_json_str(&text).unwrap();
        for s in 0..10u32 {
            for a in 0..2 {
                let mut other = 0.0;
                let sum = m.row(s as usize, a, |_, p, _| other += p);
                let mut reward = 0.0;
                for (k, p) in m.actions()[a].probs.iter().enumerate() {
                    reward += p * m.apply(s, a, k as u32).unwrap().reward;
                }
                assert!((sum.reward - reward).abs() < 1e-9, "{sem} s={s} a={a}");
                assert!((sum.p_self + other - 1.0).abs() < 1e-12);
            }
        }
    }
}
