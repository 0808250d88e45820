//! MOGT decision makers: pre-grasp statistics and selection (PPG, AGP, CPPG, BEPG, MCPG),
//! end-grasp clustering and synergies; later the tactile estimators and learned policies.

pub mod error;
pub mod evaluate;
pub mod hull;
pub mod kmeans;
pub mod select;
pub mod stats;
pub mod sweep;

pub use error::{Error, Result};
