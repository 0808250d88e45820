//! mogt: multi-object grasping and transferring. Facade over the member crates, the paper
//! pipeline ([`pipeline`]), its charts ([`chart`]) and the `mogt` command-line interface.

pub use mogt_agents as agents;
pub use mogt_envs as envs;
pub use mogt_mdp as mdp;

pub mod chart;
pub mod cli;
pub mod error;
pub mod output;
pub mod pipeline;
pub mod report;

pub use error::{Error, Result};
