//! Checking a MOGT model: the validation every model passes before it is solved (the document
//! itself is read by serde, `crate::json::from_json`).

use super::{
    MAX_ACTIONS, MAX_N, MAX_NAME_LEN, MAX_OUTCOMES, MogtModelSpec, PMF_TOLERANCE, Semantics,
};
use crate::error::{MdpError, Result};

/// Fails when a model has more than [`MAX_ACTIONS`] actions (checked before they are read).
pub(crate) fn check_action_count(len: usize) -> Result<()> {
    if len > MAX_ACTIONS {
        return Err(MdpError::invalid(
            "actions",
            format!("{len} actions; at most {MAX_ACTIONS}"),
        ));
    }
    Ok(())
}

/// Checks action names: non-empty, at most [`MAX_NAME_LEN`] bytes, unique (hashed, so linear in
/// the number of actions).
pub(crate) fn validate_names<'a>(names: impl Iterator<Item = &'a str>) -> Result<()> {
    let mut seen = std::collections::HashMap::new();
    for (i, name) in names.enumerate() {
        let field = || format!("actions[{i}].name");
        if name.is_empty() {
            return Err(MdpError::invalid(field(), "empty name"));
        }
        if name.len() > MAX_NAME_LEN {
            return Err(MdpError::invalid(
                field(),
                format!("{} bytes long; at most {MAX_NAME_LEN}", name.len()),
            ));
        }
        if let Some(j) = seen.insert(name, i) {
            return Err(MdpError::invalid(
                field(),
                format!("duplicate name `{name}` (also actions[{j}])"),
            ));
        }
    }
    Ok(())
}

/// Checks one pmf: non-empty, finite, non-negative, summing to 1 within [`PMF_TOLERANCE`].
pub(crate) fn validate_pmf(probs: &[f64], field: &str) -> Result<()> {
    if probs.is_empty() {
        return Err(MdpError::invalid(
            field,
            "empty pmf (need P(0 objects) at least)",
        ));
    }
    if probs.len() > MAX_OUTCOMES {
        return Err(MdpError::invalid(
            field,
            format!("{} outcomes; at most {MAX_OUTCOMES}", probs.len()),
        ));
    }
    for (k, &p) in probs.iter().enumerate() {
        if !p.is_finite() {
            return Err(MdpError::invalid(
                format!("{field}[{k}]"),
                format!("{p} is not finite"),
            ));
        }
        if p < 0.0 {
            return Err(MdpError::invalid(
                format!("{field}[{k}]"),
                format!("{p} is negative"),
            ));
        }
    }
    let sum: f64 = probs.iter().sum();
    if (sum - 1.0).abs() > PMF_TOLERANCE {
        return Err(MdpError::invalid(
            field,
            format!("probabilities sum to {sum}, not 1 (tolerance {PMF_TOLERANCE})"),
        ));
    }
    Ok(())
}

/// Checks a discount in (0, 1] and finite reward constants (`rewards`: field name and value).
pub(crate) fn validate_rewards(discount: f64, rewards: &[(&str, f64)]) -> Result<()> {
    let d = discount;
    if !(d.is_finite() && d > 0.0 && d <= 1.0) {
        return Err(MdpError::invalid(
            "discount",
            format!("{d} is not in (0, 1]"),
        ));
    }
    match crate::validate::first_non_finite(rewards) {
        Some(k) => Err(MdpError::invalid(k, "must be finite")),
        None => Ok(()),
    }
}

pub(super) fn validate(spec: &MogtModelSpec) -> Result<()> {
    if spec.n == 0 {
        return Err(MdpError::invalid("n", "must be at least 1"));
    }
    if spec.n > MAX_N {
        return Err(MdpError::invalid(
            "n",
            format!("{} exceeds {MAX_N}", spec.n),
        ));
    }
    if spec.actions.is_empty() {
        return Err(MdpError::invalid(
            "actions",
            "at least one action is needed",
        ));
    }
    check_action_count(spec.actions.len())?;
    validate_names(spec.actions.iter().map(|a| a.name.as_str()))?;
    for (i, a) in spec.actions.iter().enumerate() {
        validate_pmf(&a.probs, &format!("actions[{i}].probs"))?;
        if !a.cost.is_finite() || a.cost < 0.0 {
            return Err(MdpError::invalid(
                format!("actions[{i}].cost"),
                format!("{} must be finite and >= 0", a.cost),
            ));
        }
    }
    validate_rewards(
        spec.discount,
        &[
            ("goal_reward", spec.goal_reward),
            ("overshoot_penalty", spec.overshoot_penalty),
        ],
    )?;
    let d = spec.discount;
    if d == 1.0 {
        if spec.semantics == Semantics::Return && spec.overshoot_reward.has_penalty() {
            return Err(MdpError::invalid(
                "discount",
                format!(
                    "discount 1 with semantics `return` and overshoot_reward `{}` is rejected: an \
                     overshoot returns the objects and costs the penalty again and again without \
                     ending the episode, so values diverge (no contraction); use a discount < 1, \
                     overshoot_reward `state`, or semantics `terminal`",
                    spec.overshoot_reward.as_str()
                ),
            ));
        }
        // Undiscounted values are finite only if every state has an action that leaves it.
        let leaves = |s: u32| {
            spec.actions.iter().any(|a| {
                a.probs.iter().enumerate().any(|(k, &p)| {
                    p > 0.0
                        && k > 0
                        && (spec.semantics == Semantics::Terminal
                            || u64::from(s) + k as u64 <= u64::from(spec.n))
                })
            })
        };
        // With `return`, s = n - 1 is the hardest state (only k = 1 leaves it).
        if !leaves(spec.n - 1) {
            return Err(MdpError::invalid(
                "actions",
                "with discount 1 every state needs an action that can leave it (for `return`, some \
                 action must lift exactly 1 object with non-zero probability); otherwise values \
                 are -infinity",
            ));
        }
    }
    Ok(())
}
