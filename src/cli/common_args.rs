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
        Ok(match self.threads {
            Some(t) => rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .context("thread pool")?
                .install(f),
            None => f(),
        })
    }

    /// The number of workers [`Self::install`] runs on.
    #[must_use]
    pub fn count(self) -> usize {
        self.threads.unwrap_or_else(rayon::current_num_threads)
    }
}
