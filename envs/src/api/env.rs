//! The `Env` trait (Gymnasium's `reset` / `step` contract, typed) and the values it returns.

use std::fmt::Debug;

use super::error::{EnvError, EnvResult};
use super::space::Space;

/// Most info entries an env can report per step (the info is a fixed-size value, so stepping
/// never allocates).
pub const INFO_CAPACITY: usize = 16;

/// Per-step diagnostics: a fixed, env-specific list of keys (`Env::info_keys`) and, for each, an
/// optional f64. Deterministic by construction (no wall-clock values), `Copy`, allocation-free.
#[derive(Clone, Copy, Debug)]
pub struct Info {
    keys: &'static [&'static str],
    values: [f64; INFO_CAPACITY],
    present: u16,
}

impl Default for Info {
    fn default() -> Self {
        Self::new(&[])
    }
}

impl PartialEq for Info {
    /// Bitwise on present values, so NaN equals NaN (what determinism checks need).
    fn eq(&self, other: &Self) -> bool {
        self.keys == other.keys
            && self.present == other.present
            && (0..self.keys.len().min(INFO_CAPACITY)).all(|i| {
                self.present & (1 << i) == 0
                    || self.values[i].to_bits() == other.values[i].to_bits()
            })
    }
}

impl Info {
    /// An info with the schema `keys` (at most [`INFO_CAPACITY`] are used) and no value set.
    #[must_use]
    pub const fn new(keys: &'static [&'static str]) -> Self {
        Self {
            keys,
            values: [0.0; INFO_CAPACITY],
            present: 0,
        }
    }

    /// Sets the value of key number `index` of the schema (ignored when out of range).
    #[inline]
    pub fn set(&mut self, index: usize, value: f64) {
        if index < self.keys.len() && index < INFO_CAPACITY {
            self.values[index] = value;
            self.present |= 1 << index;
        }
    }

    /// Sets `key`; returns false when the key is not in the schema.
    pub fn insert(&mut self, key: &str, value: f64) -> bool {
        match self.keys.iter().position(|k| *k == key) {
            Some(i) if i < INFO_CAPACITY => {
                self.set(i, value);
                true
            }
            _ => false,
        }
    }

    /// The value of `key`, if set.
    #[must_use]
    pub fn get(&self, key: &str) -> Option<f64> {
        self.keys
            .iter()
            .position(|k| *k == key)
            .and_then(|i| self.value_at(i))
    }

    /// The value of key number `index`, if set.
    #[inline]
    #[must_use]
    pub fn value_at(&self, index: usize) -> Option<f64> {
        (index < INFO_CAPACITY && self.present & (1 << index) != 0).then(|| self.values[index])
    }

    /// The schema.
    #[must_use]
    pub fn keys(&self) -> &'static [&'static str] {
        self.keys
    }

    /// The set entries, in schema order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.keys
            .iter()
            .enumerate()
            .filter_map(|(i, k)| self.value_at(i).map(|v| (*k, v)))
    }

    /// Writes the values into `values` / `present` (length = number of keys; missing = 0 / false).
    #[inline(always)]
    pub fn write_into(&self, values: &mut [f64], present: &mut [bool]) {
        // Sized by the schema, a constant once an env's step is inlined, so this unrolls into a
        // few stores. Unset values are always 0 (`new` zeroes them, only `set` writes).
        let n = self.keys.len().min(INFO_CAPACITY);
        if let (Some(v), Some(p)) = (values.get_mut(..n), present.get_mut(..n)) {
            v.copy_from_slice(&self.values[..n]);
            for (i, p) in p.iter_mut().enumerate() {
                *p = self.present & (1 << i) != 0;
            }
        }
    }
}

/// The result of one `step` (Gymnasium's 5-tuple as a named struct).
#[derive(Clone, Debug, PartialEq)]
pub struct Step<O> {
    /// The observation after the step.
    pub obs: O,
    /// The reward of the transition.
    pub reward: f64,
    /// Whether a terminal state was reached (the MDP ended).
    pub terminated: bool,
    /// Whether the episode was cut short (step limit) without reaching a terminal state.
    pub truncated: bool,
    /// Diagnostics (deterministic).
    pub info: Info,
}

impl<O> Step<O> {
    /// Whether the episode is over (terminated or truncated).
    #[inline]
    #[must_use]
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A type-erased action: what bindings and vector envs pass in.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ActionRef<'a> {
    /// An element of a `Discrete` space.
    Discrete(i64),
    /// An element of a `MultiDiscrete` space.
    MultiDiscrete(&'a [i64]),
    /// An element of a `Box` space (flat, row-major).
    Continuous(&'a [f32]),
}

impl<'a> ActionRef<'a> {
    /// The discrete value, or an `InvalidAction` error naming the expected kind.
    #[inline]
    pub fn discrete(self) -> EnvResult<i64> {
        match self {
            ActionRef::Discrete(a) => Ok(a),
            other => Err(EnvError::invalid_action(format!(
                "expected a Discrete action (one integer), got {other:?}"
            ))),
        }
    }

    /// The continuous vector, or an `InvalidAction` error (wrong kind, wrong length, NaN/inf).
    pub fn continuous(self, len: usize) -> EnvResult<&'a [f32]> {
        match self {
            ActionRef::Continuous(x) if x.len() == len => {
                if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                    return Err(EnvError::invalid_action(format!(
                        "element {i} is {} (actions must be finite)",
                        x[i]
                    )));
                }
                Ok(x)
            }
            ActionRef::Continuous(x) => Err(EnvError::invalid_action(format!(
                "expected {len} f32 values, got {}",
                x.len()
            ))),
            other => Err(EnvError::invalid_action(format!(
                "expected a Box action of {len} f32 values, got {other:?}"
            ))),
        }
    }

    /// The multi-discrete vector, or an `InvalidAction` error (wrong kind or length).
    pub fn multi_discrete(self, len: usize) -> EnvResult<&'a [i64]> {
        match self {
            ActionRef::MultiDiscrete(x) if x.len() == len => Ok(x),
            other => Err(EnvError::invalid_action(format!(
                "expected a MultiDiscrete action of {len} integers, got {other:?}"
            ))),
        }
    }
}

/// An RGB image, row-major, 3 bytes per pixel (`rgb_array` render mode).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    /// Height in pixels.
    pub height: usize,
    /// Width in pixels.
    pub width: usize,
    /// `height * width * 3` bytes, row-major RGB.
    pub data: Vec<u8>,
}

/// Static facts about an env (Gymnasium's `metadata` / `spec`).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvMetadata {
    /// The registered id, e.g. `mogt/TransferModel-v0`.
    pub id: &'static str,
    /// Supported render modes (`"rgb_array"` or none).
    pub render_modes: &'static [&'static str],
    /// The step count at which an episode is truncated (`None`: never).
    pub max_episode_steps: Option<u64>,
    /// Measured cost of one step in nanoseconds on this project's machine, used by `VecEnv` to
    /// choose serial or parallel stepping.
    pub step_cost_ns: u64,
}

/// A reinforcement-learning environment with Gymnasium's contract:
/// `reset(seed, options) -> (obs, info)`, `step(&action) -> Step`, spaces, `NeedsReset` after
/// the end of an episode, typed errors that change no state for invalid actions.
///
/// Observations are flat f32 vectors (`Obs: AsRef<[f32]>`, length
/// `observation_space().flat_dim()`), so vector envs and bindings copy them into contiguous
/// buffers without knowing the env.
pub trait Env: Send {
    /// The observation (a fixed-size f32 array for the envs of this crate).
    type Obs: AsRef<[f32]> + Clone + Debug + Send;
    /// The action.
    type Action: Clone + Debug + Send + Sync;

    /// Starts a new episode. `Some(seed)` reseeds the env's RNG (`rng_from_seed(seed)`); `None`
    /// continues the current RNG (an env never seeded starts from seed 0). `options` is a JSON
    /// object of env-specific keys (documented per env; unknown keys are an error).
    fn reset(
        &mut self,
        seed: Option<u64>,
        options: Option<&serde_json::Value>,
    ) -> EnvResult<(Self::Obs, Info)>;

    /// Advances one step. Errors: `NeedsReset` after the episode ended (or before the first
    /// reset), `InvalidAction` for an action outside the action space; both change nothing.
    fn step(&mut self, action: &Self::Action) -> EnvResult<Step<Self::Obs>>;

    /// The observation space.
    fn observation_space(&self) -> &Space;

    /// The action space.
    fn action_space(&self) -> &Space;

    /// `Ok` iff `action` is in the action space (no state change; `step` also checks).
    fn check_action(&self, action: &Self::Action) -> EnvResult<()>;

    /// Converts a type-erased action, checking kind, length, finiteness and range.
    fn decode_action(&self, action: ActionRef<'_>) -> EnvResult<Self::Action>;

    /// Whether `step` would fail with `NeedsReset`.
    fn needs_reset(&self) -> bool;

    /// The info keys this env reports (a fixed schema; at most [`INFO_CAPACITY`]).
    fn info_keys(&self) -> &'static [&'static str];

    /// Id, render modes, step limit and cost hint.
    fn metadata(&self) -> EnvMetadata;

    /// The config that rebuilds this env with `registry::make` (used for pickling).
    fn config_json(&self) -> serde_json::Value;

    /// An RGB picture of the current state (`rgb_array` mode).
    fn render_rgb(&mut self) -> EnvResult<RgbImage> {
        Err(EnvError::RenderUnsupported {
            id: self.metadata().id.to_string(),
            mode: "rgb_array".into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KEYS: &[&str] = &["a", "b", "c"];

    #[test]
    fn info_set_get_and_write() {
        let mut info = Info::new(KEYS);
        info.set(1, 2.5);
        assert!(info.insert("c", f64::NAN));
        assert!(!info.insert("zzz", 1.0));
        info.set(7, 1.0); // outside the schema: ignored
        assert_eq!(info.get("a"), None);
        assert_eq!(info.get("b"), Some(2.5));
        assert_eq!(info.iter().count(), 2);
        let mut v = [9.0; 3];
        let mut p = [true; 3];
        info.write_into(&mut v, &mut p);
        assert_eq!(p, [false, true, true]);
        assert_eq!(v[0], 0.0);
        assert_eq!(info, info, "NaN values compare bitwise");
        let mut other = info;
        other.set(1, 2.0);
        assert_ne!(info, other);
    }

    #[test]
    fn action_ref_checks_kind_length_and_finiteness() {
        assert!(ActionRef::Discrete(3).discrete().is_ok());
        assert!(ActionRef::Continuous(&[1.0]).discrete().is_err());
        assert!(ActionRef::Continuous(&[1.0, 2.0]).continuous(2).is_ok());
        assert!(ActionRef::Continuous(&[1.0]).continuous(2).is_err());
        assert!(
            ActionRef::Continuous(&[f32::NAN, 0.0])
                .continuous(2)
                .is_err()
        );
        assert!(ActionRef::MultiDiscrete(&[1, 2]).multi_discrete(2).is_ok());
        assert!(ActionRef::Discrete(1).multi_discrete(1).is_err());
    }
}
