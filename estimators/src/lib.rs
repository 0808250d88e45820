//! mogt-estimators: the paper's tactile quantity estimators (section III-B, Fig. 3). Per-tick
//! datasets from sweep traces, the five binary classifiers in burn (`flex` CPU backend), their
//! training, metrics and batched inference behind `mogt_envs::grasp::estimator`. A crate of
//! its own so that burn's build cost stays out of the physics, MDP and selection crates
//! (docs/estimators.md).

pub mod dataset;
pub mod dense;
pub mod error;
pub mod infer;
pub mod kernel;
pub mod metrics;
pub mod model;
pub mod models;
pub mod normalise;
pub mod npy;
pub mod smote;
pub mod table;
pub mod train;
pub mod transfer;

pub use dataset::{Dataset, DatasetConfig, DatasetManifest, LabelKind, Split};
pub use error::{Error, Result};
pub use infer::{Estimators, install_loader};
pub use models::ModelsFile;
pub use train::{TrainConfig, train_models};
