//! Flags that several subcommands take with the same meaning, defined once so that their
//! names, defaults and help stay the same everywhere (`#[command(flatten)]`).

use anyhow::Context as _;

/// `--threads`: the size of the rayon pool a command runs in.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct ThreadsArg {
    /// Worker threads (default: all cores). Does not change the results.
    #[arg(long)]
    pub threads: Option<usize>,
}

impl ThreadsArg {
    /// Runs `f` in a pool of `--threads` workers, or in rayon's global pool without the flag.
    ///
    /// # Errors
    /// The pool cannot be built.
    pub fn install<T: Send>(self, f: impl FnOnce() -> T + Send) -> anyhow::Result<T> {
        mogt_envs::threads::with_threads(self.threads, f).context("--threads")
    }

    /// The number of workers [`Self::install`] runs on.
    #[must_use]
    pub fn count(self) -> usize {
        self.threads.unwrap_or_else(rayon::current_num_threads)
    }
}

/// `--seed`: the root seed every random stream of a command derives from.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct SeedArg {
    /// Root seed: every random stream of the command derives from it (same seed, same output).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// `--env ID [--config JSON]`: a registered env and its config as inline JSON.
#[derive(Debug, Clone, clap::Args)]
pub struct EnvArgs {
    /// Env id (e.g. mogt/TransferModel-v0).
    #[arg(long)]
    pub env: String,
    /// The env's config as inline JSON (the fields `registry::make` takes), e.g.
    /// '{"model_path": "examples/paper.json"}'.
    #[arg(long)]
    pub config: Option<String>,
}

impl EnvArgs {
    /// `--config` parsed (`null` without the flag).
    ///
    /// # Errors
    /// The flag is not valid JSON.
    pub fn config_json(&self) -> anyhow::Result<serde_json::Value> {
        inline_json("config", self.config.as_deref())
    }
}

/// Parses an inline JSON flag (`null` when it is absent).
///
/// # Errors
/// The text is not valid JSON; the message names `--flag`.
pub fn inline_json(flag: &str, text: Option<&str>) -> anyhow::Result<serde_json::Value> {
    match text {
        None => Ok(serde_json::Value::Null),
        Some(t) => serde_json::from_str(t).with_context(|| format!("--{flag}: not valid JSON")),
    }
}
