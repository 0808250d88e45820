//! The `Policy` trait and the baseline policies (single-object, naive, optimal, from a file).

use crate::error::{MdpError, Result};
use crate::json;
use crate::model::{GraspAction, MogtMdp};
use crate::solve::Solution;
use std::path::Path;

/// What a transfer policy observes: the receiving bin's count, the target and the source bin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct TransferState {
    /// Objects already in the receiving bin.
    pub transferred: u32,
    /// The requested quantity n.
    pub target: u32,
    /// Objects left in the source bin ([`UNKNOWN_SOURCE`] when the model does not track it).
    pub source_left: u32,
}

/// `source_left` of states of models that do not track the source bin.
pub const UNKNOWN_SOURCE: u32 = u32::MAX;

impl TransferState {
    /// A state of the plain MOGT model (source bin not tracked).
    #[must_use]
    pub fn new(transferred: u32, target: u32) -> Self {
        Self {
            transferred,
            target,
            source_left: UNKNOWN_SOURCE,
        }
    }
    /// Objects still to transfer.
    #[must_use]
    pub fn remaining(&self) -> u32 {
        self.target.saturating_sub(self.transferred)
    }
}

/// A stationary transfer policy: picks an action (index into the model's actions) per state.
pub trait Policy: Send + Sync {
    /// A short name (`optimal`, `naive`, `single`, a file name, ...).
    fn name(&self) -> &str;
    /// The action to take in `state`.
    fn act(&self, state: &TransferState) -> Result<usize>;
}

/// The action most likely to lift exactly `k` objects (first on ties), if any can.
#[must_use]
pub fn k_object_grasp(actions: &[GraspAction], k: u32) -> Option<usize> {
    k_object_grasp_except(actions, k, None)
}

/// [`k_object_grasp`] ignoring action `except` (unless it is the only one that can).
fn k_object_grasp_except(actions: &[GraspAction], k: u32, except: Option<usize>) -> Option<usize> {
    let pick = |skip: Option<usize>| {
        let mut best: Option<(usize, f64)> = None;
        for (i, a) in actions.iter().enumerate() {
            if Some(i) == skip {
                continue;
            }
            let p = a.prob(k);
            if p > 0.0 && best.is_none_or(|(_, b)| p > b) {
                best = Some((i, p));
            }
        }
        best.map(|(i, _)| i)
    };
    pick(except).or_else(|| pick(None))
}

/// Single-object transfer: always the 1-object grasp.
#[derive(Debug, Clone)]
pub struct SinglePolicy {
    action: usize,
}

impl SinglePolicy {
    /// The 1-object grasp of `actions`: the one most likely to lift exactly one object.
    pub fn new(actions: &[GraspAction]) -> Result<Self> {
        k_object_grasp(actions, 1)
            .map(|action| Self { action })
            .ok_or_else(|| {
                MdpError::invalid(
                    "actions",
                    "no action lifts exactly 1 object (single policy)",
                )
            })
    }
    /// The action it always takes.
    #[must_use]
    pub fn action(&self) -> usize {
        self.action
    }
}

impl Policy for SinglePolicy {
    fn name(&self) -> &str {
        "single"
    }
    fn act(&self, _state: &TransferState) -> Result<usize> {
        Ok(self.action)
    }
}

/// The naive multi-object approach of the paper's section II: the max-quantity grasp while the
/// remainder is at least its capacity q, then the k-object grasp for the remaining k < q.
///
/// The max-quantity grasp is the action with the highest expected quantity (the BEPG; ties: the
/// larger capacity, then the first); its capacity is the largest quantity it lifts with non-zero
/// probability. The k-object grasp is, among the other actions, the one most likely to lift
/// exactly k (the paper's CPPG-k); the max-quantity grasp is used only if no other action can
/// lift k, and for a k no action can lift, the grasp of the largest k' < k some action can.
#[derive(Debug, Clone)]
pub struct NaivePolicy {
    max_action: usize,
    capacity: u32,
    /// `below[r]` = action for a remainder r < capacity.
    below: Vec<usize>,
}

impl NaivePolicy {
    /// Builds the naive policy for `actions`.
    pub fn new(actions: &[GraspAction]) -> Result<Self> {
        let mut max_action = 0;
        for (i, a) in actions.iter().enumerate().skip(1) {
            let b = &actions[max_action];
            if a.expectation() > b.expectation()
                || (a.expectation() == b.expectation() && a.capacity() > b.capacity())
            {
                max_action = i;
            }
        }
        let capacity = actions
            .get(max_action)
            .map(GraspAction::capacity)
            .ok_or_else(|| MdpError::invalid("actions", "no actions"))?;
        if capacity == 0 {
            return Err(MdpError::invalid(
                "actions",
                "the max-quantity grasp never lifts anything (naive policy)",
            ));
        }
        let mut below = Vec::with_capacity(capacity as usize);
        let mut last = max_action;
        for r in 0..capacity {
            if r > 0 {
                if let Some(a) = k_object_grasp_except(actions, r, Some(max_action)) {
                    last = a;
                }
            }
            below.push(last);
        }
        Ok(Self {
            max_action,
            capacity,
            below,
        })
    }
    /// The max-quantity grasp and its capacity q.
    #[must_use]
    pub fn max_grasp(&self) -> (usize, u32) {
        (self.max_action, self.capacity)
    }
}

impl Policy for NaivePolicy {
    fn name(&self) -> &str {
        "naive"
    }
    fn act(&self, state: &TransferState) -> Result<usize> {
        let r = state.remaining();
        if r == 0 {
            return Err(MdpError::StateOutOfRange("the goal is reached".into()));
        }
        Ok(if r >= self.capacity {
            self.max_action
        } else {
            self.below[r as usize]
        })
    }
}

/// A policy given as a table, either by transferred count (`by_transferred[s]`) or, for
/// pile-aware models, by (transferred, source left) (`by_pile[s][m]`).
#[derive(Debug, Clone, PartialEq)]
pub struct TablePolicy {
    name: String,
    table: Table,
}

#[derive(Debug, Clone, PartialEq)]
enum Table {
    Linear(Vec<usize>),
    Pile(Vec<Vec<usize>>),
}

impl TablePolicy {
    /// A table indexed by the transferred count s = 0..n-1.
    #[must_use]
    pub fn linear(name: impl Into<String>, actions: Vec<usize>) -> Self {
        Self {
            name: name.into(),
            table: Table::Linear(actions),
        }
    }
    /// A table indexed by [transferred][source left].
    #[must_use]
    pub fn pile(name: impl Into<String>, actions: Vec<Vec<usize>>) -> Self {
        Self {
            name: name.into(),
            table: Table::Pile(actions),
        }
    }
    /// The optimal policy of a solved MOGT model (states 0..n-1 of the solution).
    #[must_use]
    pub fn optimal(model: &MogtMdp, solution: &Solution) -> Self {
        let n = model.n() as usize;
        Self::linear("optimal", solution.policy.iter().take(n).copied().collect())
    }
    /// The linear table (None for a pile table).
    #[must_use]
    pub fn as_linear(&self) -> Option<&[usize]> {
        match &self.table {
            Table::Linear(v) => Some(v),
            Table::Pile(_) => None,
        }
    }

    /// Reads a policy file (format in docs/mdp.md): a JSON object with a `policy` array of
    /// action names for s = 0..n-1, or an array of such arrays indexed [s][source left]. Other
    /// keys are ignored, so a SOLUTION.json is a policy file.
    pub fn from_json_str(text: &str, name: &str, actions: &[GraspAction]) -> Result<Self> {
        let map = json::parse_object(text, "policy file")?;
        let arr = json::as_array(
            map.get("policy")
                .ok_or_else(|| MdpError::invalid("policy", "missing field"))?,
            "policy",
        )?;
        let lookup = |v: &serde_json::Value, field: &str| -> Result<usize> {
            let s = json::as_str(v, field)?;
            actions.iter().position(|a| a.name == s).ok_or_else(|| {
                MdpError::invalid(
                    field,
                    format!(
                        "`{}` is not an action of the model (have: {})",
                        json::excerpt(s),
                        actions
                            .iter()
                            .map(|a| a.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
        };
        if arr.first().is_some_and(serde_json::Value::is_array) {
            let mut rows = Vec::with_capacity(arr.len());
            for (s, row) in arr.iter().enumerate() {
                let field = format!("policy[{s}]");
                let row = json::as_array(row, &field)?;
                rows.push(
                    row.iter()
                        .enumerate()
                        .map(|(m, v)| lookup(v, &format!("policy[{s}][{m}]")))
                        .collect::<Result<Vec<_>>>()?,
                );
            }
            Ok(Self::pile(name, rows))
        } else {
            let table = arr
                .iter()
                .enumerate()
                .map(|(s, v)| lookup(v, &format!("policy[{s}]")))
                .collect::<Result<Vec<_>>>()?;
            Ok(Self::linear(name, table))
        }
    }

    /// Reads a policy file from disk.
    pub fn from_file(path: &Path, actions: &[GraspAction]) -> Result<Self> {
        let text = crate::io::read_input(path, "policy", crate::io::MAX_INPUT_BYTES)?;
        let name = path
            .file_name()
            .map_or_else(|| "file".to_string(), |f| f.to_string_lossy().into_owned());
        Self::from_json_str(&text, &name, actions)
    }

    /// The policy file text of this table (action names), readable by [`Self::from_json_str`].
    #[must_use]
    pub fn to_json_string(&self, actions: &[GraspAction]) -> String {
        let name = |a: &usize| actions.get(*a).map_or("?", |x| x.name.as_str()).to_string();
        let v = match &self.table {
            Table::Linear(t) => {
                serde_json::json!({ "policy": t.iter().map(name).collect::<Vec<_>>() })
            }
            Table::Pile(t) => serde_json::json!({
                "policy": t.iter().map(|r| r.iter().map(name).collect::<Vec<_>>()).collect::<Vec<_>>()
            }),
        };
        serde_json::to_string_pretty(&v).unwrap_or_default()
    }
}

impl Policy for TablePolicy {
    fn name(&self) -> &str {
        &self.name
    }
    fn act(&self, state: &TransferState) -> Result<usize> {
        let s = state.transferred as usize;
        match &self.table {
            Table::Linear(t) => t.get(s).copied().ok_or_else(|| {
                MdpError::StateOutOfRange(format!(
                    "policy `{}` has {} states, asked for transferred = {s}",
                    self.name,
                    t.len()
                ))
            }),
            Table::Pile(t) => t
                .get(s)
                .and_then(|row| row.get(state.source_left as usize))
                .copied()
                .ok_or_else(|| {
                    MdpError::StateOutOfRange(format!(
                        "policy `{}` has no entry for (transferred {s}, source left {})",
                        self.name, state.source_left
                    ))
                }),
        }
    }
}

/// The policies `mogt evaluate --policy` accepts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PolicyChoice {
    /// The optimal policy (solved exactly).
    Optimal,
    /// The paper's naive multi-object approach.
    Naive,
    /// Single-object transfer.
    Single,
    /// A policy file.
    File(std::path::PathBuf),
}

impl std::str::FromStr for PolicyChoice {
    type Err = MdpError;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s {
            "optimal" => Self::Optimal,
            "naive" => Self::Naive,
            "single" => Self::Single,
            "" => return Err(MdpError::invalid("policy", "empty")),
            path => Self::File(path.into()),
        })
    }
}

/// Builds the chosen policy for a MOGT model (solving it exactly for `optimal`).
pub fn make_policy(model: &MogtMdp, choice: &PolicyChoice) -> Result<Box<dyn Policy>> {
    Ok(match choice {
        PolicyChoice::Optimal => {
            let sol = crate::solve::exact(model)?;
            Box::new(TablePolicy::optimal(model, &sol))
        }
        PolicyChoice::Naive => Box::new(NaivePolicy::new(model.actions())?),
        PolicyChoice::Single => Box::new(SinglePolicy::new(model.actions())?),
        PolicyChoice::File(p) => {
            let t = TablePolicy::from_file(p, model.actions())?;
            let n = model.n() as usize;
            // A longer table was made for another model; a shorter one fails in `act`.
            if let Some(len) = t.as_linear().map(<[usize]>::len).filter(|&l| l > n) {
                return Err(MdpError::invalid(
                    "policy",
                    format!(
                        "{}: {len} entries but the model has n = {n} states to act in",
                        p.display()
                    ),
                ));
            }
            Box::new(t)
        }
    })
}

/// The action table of `policy` over the solver states of a MOGT model (0 for absorbing ones).
pub fn tabulate(model: &MogtMdp, policy: &dyn Policy) -> Result<Vec<usize>> {
    let n = model.n();
    let mut table = vec![0usize; n as usize + 2];
    for s in 0..n {
        let a = policy.act(&TransferState::new(s, n))?;
        if a >= model.actions().len() {
            return Err(MdpError::UnknownAction(format!(
                "policy `{}` chose action {a} in state {s}",
                policy.name()
            )));
        }
        table[s as usize] = a;
    }
    Ok(table)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;

    fn paper_actions() -> Vec<GraspAction> {
        vec![
            GraspAction::new("BEPG", vec![0.06, 0.16, 0.16, 0.42, 0.20]),
            GraspAction::new("CPPG1", vec![0.1, 0.8, 0.1]),
            GraspAction::new("CPPG2", vec![0.1, 0.2, 0.6, 0.1]),
            GraspAction::new("CPPG3", vec![0.06, 0.14, 0.30, 0.38, 0.12]),
        ]
    }

    #[test]
    fn naive_follows_section_ii() {
        let p = NaivePolicy::new(&paper_actions()).unwrap();
        assert_eq!(p.max_grasp(), (0, 4));
        let act = |s| p.act(&TransferState::new(s, 10)).unwrap();
        // Remainders 10..4 use BEPG, then CPPG3, CPPG2, CPPG1 for 3, 2, 1.
        assert_eq!(
            (0..10).map(act).collect::<Vec<_>>(),
            [0, 0, 0, 0, 0, 0, 0, 3, 2, 1]
        );
        assert!(p.act(&TransferState::new(10, 10)).is_err());
    }

    #[test]
    fn single_picks_the_one_object_grasp() {
        assert_eq!(SinglePolicy::new(&paper_actions()).unwrap().action(), 1);
        assert!(SinglePolicy::new(&[GraspAction::new("z", vec![0.5, 0.0, 0.5])]).is_err());
    }

    #[test]
    fn policy_file_round_trips_and_names_bad_entries() {
        let acts = paper_actions();
        let t = TablePolicy::linear("x", vec![0, 1, 2, 3]);
        let back = TablePolicy::from_json_str(&t.to_json_string(&acts), "x", &acts).unwrap();
        assert_eq!(back, t);
        let e = TablePolicy::from_json_str(r#"{"policy": ["BEPG", "NOPE"]}"#, "x", &acts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("policy[1]"), "{e}");
        let pile =
            TablePolicy::from_json_str(r#"{"policy": [["BEPG", "CPPG1"]]}"#, "p", &acts).unwrap();
        let st = TransferState {
            transferred: 0,
            target: 1,
            source_left: 1,
        };
        assert_eq!(pile.act(&st).unwrap(), 1);
        assert!(t.act(&TransferState::new(4, 4)).is_err());
    }

    #[test]
    fn policy_choice_parses() {
        assert_eq!(
            "naive".parse::<PolicyChoice>().unwrap(),
            PolicyChoice::Naive
        );
        assert_eq!(
            "a/b.json".parse::<PolicyChoice>().unwrap(),
            PolicyChoice::File("a/b.json".into())
        );
    }
}
