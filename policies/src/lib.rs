//! Learned transfer policies trained with burn (docs/policies.md): tabular Q-learning, double
//! DQN and PPO, each stepping a `VecEnv`; POLICY_DIRs (burnpack weights + `policy.json`) with
//! resumable checkpoints; and [`LearnedPolicy`], a trained directory as a
//! [`mogt_mdp::Policy`], so it is evaluated exactly beside value iteration.

pub mod compare;
pub mod compare_lift;
pub mod dqn;
pub mod env_facts;
pub mod error;
pub mod gae;
pub mod learned;
pub mod net;
pub mod normalise;
pub mod policy_dir;
pub mod ppo;
pub mod qlearn;
pub mod replay;
pub mod rollout;
pub mod train;

pub use env_facts::{EnvFacts, MODEL_ENV, StateIndex};
pub use error::{PolicyError, Result};
pub use learned::{Greedy, LearnedPolicy};
pub use policy_dir::{Algo, PolicyDir, PolicyFile};
pub use rollout::Curve;
pub use train::{TrainOptions, TrainProgress, train};
