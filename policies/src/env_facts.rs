//! What a learner needs to know about an env before training: its spaces, its discount (for
//! the model-backed env, the model's own, so the learned optimum is value iteration's), and,
//! for tabular learning, an index of its discrete observations.

use mogt_envs::api::Space;
use mogt_envs::envs::transfer_model::{LoadedModel, TransferModelConfig};
use mogt_envs::registry;
use mogt_mdp::MdpView as _;

use crate::error::{Result, invalid};

/// Id of the model-backed transfer env.
pub const MODEL_ENV: &str = "mogt/TransferModel-v0";

/// Largest table a tabular learner builds (states x actions).
pub const MAX_TABLE: usize = 1 << 24;

/// The spaces and discount of one env id + config.
#[derive(Debug, Clone)]
pub struct EnvFacts {
    /// The env id.
    pub id: String,
    /// The env config (JSON, as `registry::make` takes it).
    pub config: serde_json::Value,
    /// Flat observation length.
    pub obs_dim: usize,
    /// Observation space.
    pub obs_space: Space,
    /// Action space.
    pub action_space: Space,
    /// Number of discrete actions (None for Box actions).
    pub num_actions: Option<usize>,
    /// The model's discount on the model-backed env.
    pub model_discount: Option<f64>,
    /// The largest reward magnitude of the model (goal reward, penalties, n) on the
    /// model-backed env: what the network learners divide rewards by.
    pub reward_bound: Option<f64>,
}

impl EnvFacts {
    /// Builds one env of `id` with `config` and reads its spaces.
    ///
    /// # Errors
    /// An unknown id or a bad config (the error names the field).
    pub fn probe(id: &str, config: &serde_json::Value) -> Result<Self> {
        let env = registry::make(id, config)?;
        let obs_space = env.dyn_observation_space().clone();
        let action_space = env.dyn_action_space().clone();
        let num_actions = action_space
            .as_discrete()
            .map(|d| usize::try_from(d.n()).unwrap_or(usize::MAX));
        let (model_discount, reward_bound) = if id == MODEL_ENV {
            let cfg: TransferModelConfig = registry::parse_config(id, config)?;
            let (g, bound, n) = match LoadedModel::from_config(&cfg)? {
                LoadedModel::Plain(m) => (
                    m.discount(),
                    m.goal_reward().abs().max(m.overshoot_penalty().abs()),
                    m.n(),
                ),
                LoadedModel::Pile(m) => {
                    let s = m.spec();
                    (
                        m.discount(),
                        s.goal_reward
                            .abs()
                            .max(s.overshoot_penalty.abs())
                            .max(s.exhausted_penalty.abs()),
                        m.n(),
                    )
                }
            };
            (Some(g), Some(bound.max(f64::from(n)).max(1.0)))
        } else {
            (None, None)
        };
        Ok(Self {
            id: id.to_string(),
            config: config.clone(),
            obs_dim: env.obs_dim(),
            obs_space,
            action_space,
            num_actions,
            model_discount,
            reward_bound,
        })
    }

    /// The number of discrete actions, or an error naming `algo`.
    ///
    /// # Errors
    /// A Box action space.
    pub fn discrete_actions(&self, algo: &str) -> Result<usize> {
        self.num_actions
            .ok_or_else(|| crate::error::PolicyError::Unsupported {
                algo: algo.into(),
                env: self.id.clone(),
                reason: "its action space is not Discrete (use --algo ppo)".into(),
            })
    }
}

/// Maps an integer-valued observation inside finite Box bounds to a dense state index
/// (mixed radix over the bounds), for tabular learners.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct StateIndex {
    /// Lower bound of each component.
    pub low: Vec<i64>,
    /// Number of values of each component (high - low + 1).
    pub sizes: Vec<usize>,
}

impl StateIndex {
    /// The index of an observation space, if its values are integers in finite bounds.
    ///
    /// # Errors
    /// A non-Box space, infinite or fractional bounds, or a table over [`MAX_TABLE`] entries.
    pub fn of_space(space: &Space, num_actions: usize) -> Result<Self> {
        let b = space.as_box().ok_or_else(|| {
            invalid(
                "observation_space",
                "tabular learning needs a Box of integers",
            )
        })?;
        let mut low = Vec::with_capacity(b.size());
        let mut sizes = Vec::with_capacity(b.size());
        let mut total = num_actions.max(1);
        for (i, (&l, &h)) in b.low().iter().zip(b.high()).enumerate() {
            if !l.is_finite() || !h.is_finite() || l.fract() != 0.0 || h.fract() != 0.0 {
                return Err(invalid(
                    format!("observation_space.low/high[{i}]"),
                    "tabular learning needs finite integer bounds (a discrete-observation env)",
                ));
            }
            let size = (h - l) as usize + 1;
            total = total.saturating_mul(size);
            low.push(l as i64);
            sizes.push(size);
        }
        if total > MAX_TABLE {
            return Err(invalid(
                "observation_space",
                format!("a Q table of {total} entries is over the {MAX_TABLE} limit"),
            ));
        }
        Ok(Self { low, sizes })
    }

    /// Number of states.
    #[must_use]
    pub fn num_states(&self) -> usize {
        self.sizes.iter().product()
    }

    /// The state index of `obs`.
    ///
    /// # Errors
    /// A value outside the bounds or not an integer.
    pub fn index(&self, obs: &[f32]) -> Result<usize> {
        if obs.len() != self.sizes.len() {
            return Err(invalid(
                "obs",
                format!("{} values, the index has {}", obs.len(), self.sizes.len()),
            ));
        }
        let mut idx = 0usize;
        for (i, ((&x, &l), &size)) in obs.iter().zip(&self.low).zip(&self.sizes).enumerate() {
            let v = x as i64 - l;
            if x.fract() != 0.0 || v < 0 || v as usize >= size {
                return Err(invalid(
                    format!("obs[{i}]"),
                    format!("{x} is not an integer in the bounds"),
                ));
            }
            idx = idx * size + v as usize;
        }
        Ok(idx)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use mogt_envs::api::BoxSpace;

    #[test]
    fn index_is_dense_and_checked() {
        let s = Space::Box(BoxSpace::new(vec![0.0, 2.0], vec![3.0, 4.0], vec![2]).unwrap());
        let ix = StateIndex::of_space(&s, 2).unwrap();
        assert_eq!(ix.num_states(), 12);
        assert_eq!(ix.index(&[0.0, 2.0]).unwrap(), 0);
        assert_eq!(ix.index(&[3.0, 4.0]).unwrap(), 11);
        assert_eq!(ix.index(&[1.0, 3.0]).unwrap(), 4);
        assert!(ix.index(&[1.5, 3.0]).is_err());
        assert!(ix.index(&[4.0, 3.0]).is_err());
        let frac = Space::Box(BoxSpace::new(vec![0.0], vec![0.5], vec![1]).unwrap());
        assert!(StateIndex::of_space(&frac, 2).is_err());
    }

    #[test]
    fn model_env_facts_carry_the_model_discount() {
        let f = EnvFacts::probe(MODEL_ENV, &serde_json::Value::Null).unwrap();
        assert_eq!((f.obs_dim, f.num_actions), (3, Some(4)));
        assert!(f.model_discount.is_some_and(|g| g > 0.0 && g <= 1.0));
    }
}
