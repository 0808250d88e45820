//! The pre-grasp sweep (`mogt sweep`): SFR trials from every pre-grasp of a grid, parallel,
//! reproducible, resumable and shardable, with CSV records, binary traces and the config beside.

pub mod config;
pub mod integrity;
pub mod merge;
pub mod record;
pub mod runner;
pub mod trace;
pub mod world_runner;

pub use config::{Shard, SweepConfig, SweepFiles, SweepManifest};
pub use merge::{SweepData, merge_shards};
pub use record::TrialRecord;
pub use runner::{FnRunner, RunOptions, RunSummary, TrialFn, TrialRunner, run_sweep, work_list};
pub use trace::{TraceEncoder, TraceScale};
pub use world_runner::WorldRunner;

#[cfg(test)]
mod tests;
