//! Fuzzing the model and policy parsers with JSON-ish text: documents built from the schema's
//! keys and from wrong, extreme and non-finite values, and valid documents with bytes mutated.
//! No input may panic, and every accepted model must satisfy the schema.

use mogt_mdp::model::{MAX_ACTIONS, MAX_N, MAX_NAME_LEN, MAX_OUTCOMES, PMF_TOLERANCE};
use mogt_mdp::{MogtMdp, PileMdp, TablePolicy};
use proptest::prelude::*;

/// JSON scalars at and past the schema's edges (limits, non-finite numbers, wrong types).
#[rustfmt::skip]
const SCALARS: &[&str] = &[
    "0", "1", "10", "-1", "0.5", "1e308", "4294967296", "10000001", "NaN", "-Infinity", "null",
    "true", "\"return\"", "\"terminal\"", "\"state+penalty\"", "\"\"", "\"A\"",
];

/// Probability vectors: valid, empty, non-finite, negative.
#[rustfmt::skip]
const PMFS: &[&str] = &[
    "[1.0]", "[0.5, 0.5]", "[0.06, 0.16, 0.16, 0.42, 0.20]", "[]", "[0.5, NaN]", "[-0.5, 1.5]",
];

fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        17 => prop::sample::select(SCALARS).prop_map(String::from),
        1 => (-5.0f64..5.0).prop_map(|x| x.to_string()),
        1 => "\"[a-zA-Z0-9 \\\\\"]{0,6}\"".prop_map(|s| s),
    ]
}

fn pmf() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => prop::sample::select(PMFS).prop_map(String::from),
        1 => prop::collection::vec(0.0f64..1.0, 0..5).prop_map(|v| format!("{v:?}")),
        1 => prop::collection::vec(scalar(), 0..4).prop_map(|v| format!("[{}]", v.join(","))),
    ]
}

/// The keys an action object may hold, as a regex strategy (one alternative each).
const ACTION_KEYS: &str = "name|probs|cost|by_source|drop_probability|nmae";

fn action() -> impl Strategy<Value = String> {
    let value = prop_oneof![scalar(), pmf()];
    prop::collection::vec((ACTION_KEYS, value), 0..5).prop_map(|kv| {
        let body: Vec<String> = kv.iter().map(|(k, v)| format!("\"{k}\": {v}")).collect();
        format!("{{{}}}", body.join(", "))
    })
}

/// The model document's keys, and one it must reject, as a regex strategy.
const DOCUMENT_KEYS: &str = concat!(
    "n|actions|semantics|overshoot_reward|discount|goal_reward|overshoot_penalty|source|",
    "drops_return|",
    "policy|extra"
);

/// A document with the schema's keys (and some wrong ones) and values of every kind.
fn document() -> impl Strategy<Value = String> {
    let value = prop_oneof![
        3 => scalar(),
        1 => pmf(),
        3 => prop::collection::vec(action(), 0..4).prop_map(|a| format!("[{}]", a.join(", "))),
        1 => prop::collection::vec(scalar(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
    ];
    prop::collection::vec((DOCUMENT_KEYS, value), 0..8).prop_map(|kv| {
        let body: Vec<String> = kv.iter().map(|(k, v)| format!("\"{k}\": {v}")).collect();
        format!("{{{}}}", body.join(", "))
    })
}

const VALID: &str = r#"{"n": 10, "discount": 0.95, "semantics": "return",
 "actions": [{"name": "BEPG", "probs": [0.06, 0.16, 0.16, 0.42, 0.20]},
             {"name": "CPPG1", "probs": [0.1, 0.8, 0.1], "cost": 0.5}]}"#;

/// A valid model with a few bytes replaced, inserted or removed.
fn mutated() -> impl Strategy<Value = String> {
    let edit = (
        0usize..VALID.len(),
        0u8..4,
        prop::sample::select(b"{}[]\",:0-9.eE \\N".to_vec()),
    );
    prop::collection::vec(edit, 1..4).prop_map(|edits| {
        let mut b = VALID.as_bytes().to_vec();
        for (at, op, c) in edits {
            if b.is_empty() {
                break;
            }
            let at = at.min(b.len() - 1);
            match op {
                0 => b[at] = c,
                1 => b.insert(at, c),
                2 => {
                    b.remove(at);
                }
                _ => b.truncate(at),
            }
        }
        String::from_utf8_lossy(&b).into_owned()
    })
}

fn assert_schema(m: &MogtMdp) -> Result<(), TestCaseError> {
    let spec = m.spec();
    prop_assert!((1..=MAX_N).contains(&spec.n));
    prop_assert!(!spec.actions.is_empty() && spec.actions.len() <= MAX_ACTIONS);
    let mut names = std::collections::HashSet::new();
    for a in &spec.actions {
        prop_assert!(!a.name.is_empty() && a.name.len() <= MAX_NAME_LEN);
        prop_assert!(names.insert(a.name.clone()), "duplicate name {}", a.name);
        prop_assert!(!a.probs.is_empty() && a.probs.len() <= MAX_OUTCOMES);
        prop_assert!(a.probs.iter().all(|p| p.is_finite() && *p >= 0.0));
        prop_assert!((a.probs.iter().sum::<f64>() - 1.0).abs() <= PMF_TOLERANCE);
        prop_assert!(a.cost.is_finite() && a.cost >= 0.0);
    }
    prop_assert!(spec.discount > 0.0 && spec.discount <= 1.0);
    prop_assert!(spec.goal_reward.is_finite() && spec.overshoot_penalty.is_finite());
    // An accepted model writes back to text that parses to the same model.
    let again = MogtMdp::from_json_str(&m.to_json_string());
    prop_assert!(again.is_ok_and(|b| b.spec() == spec));
    Ok(())
}

fn check(text: &str) -> Result<(), TestCaseError> {
    if let Ok(m) = MogtMdp::from_json_str(text) {
        assert_schema(&m)?;
        let _ = TablePolicy::from_json_str(text, "fuzz", m.actions());
    }
    let _ = PileMdp::from_json_str(text);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn json_ish_text_never_panics_and_accepted_models_obey_the_schema(
        text in prop_oneof![3 => document(), 2 => mutated(), 1 => "\\PC{0,60}"],
    ) {
        check(&text)?;
    }
}

#[test]
fn the_valid_seed_document_is_accepted() {
    let m = MogtMdp::from_json_str(VALID).expect("valid");
    assert_eq!(m.actions().len(), 2);
}
