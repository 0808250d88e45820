//! `VecEnv<E>`: N independent envs stepped in one call into contiguous struct-of-arrays buffers,
//! serially or on rayon, with Gymnasium's autoreset modes.
//!
//! Determinism: every env owns its RNG and is stepped exactly as it would be alone, so results
//! are bit-identical for any rayon pool size and equal N sequential envs with the same seeds.
//! Serial or parallel stepping is chosen per call from the env's measured step cost
//! (`EnvMetadata::step_cost_ns`): rayon costs ~9 us per call on this machine, so only batches
//! worth more than `VecEnvConfig::parallel_threshold_ns` of work are split.

mod batch;
mod dyn_vec;
mod rows;

use std::sync::Arc;

use serde::{Deserialize, Serialize};

pub use batch::{ActionBatch, BatchMut, FinalMut, InfoMut, SeedSpec, VecBuffers};
pub use dyn_vec::{DynVecEnv, make_vec_from_envs};

use crate::api::{Env, EnvError, EnvResult};
use batch::RowMut;

/// What happens to a sub-env whose episode ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AutoresetMode {
    /// Gymnasium's default: the step after the end resets the env (its action is ignored,
    /// reward 0, flags false) and returns the reset observation.
    #[default]
    NextStep,
    /// The env is reset in the same step; the returned observation is the reset one and the
    /// final observation / info go to the `final_obs` buffers.
    SameStep,
    /// No autoreset: stepping an ended env is `NeedsReset`; reset it with a mask.
    Disabled,
}

/// Serial or parallel stepping.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parallelism {
    /// Parallel when the estimated work of a call exceeds `parallel_threshold_ns` and the
    /// current rayon pool has more than one thread.
    #[default]
    Auto,
    /// Always one thread (the calling one).
    Serial,
    /// Always split over the rayon pool (chunks of at least `grain_ns` work).
    Parallel,
}

/// Vector-env settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VecEnvConfig {
    /// Autoreset mode. Default: `next_step`.
    pub autoreset: AutoresetMode,
    /// Serial / parallel choice. Default: `auto`.
    pub parallelism: Parallelism,
    /// Estimated work per call (ns) above which `auto` goes parallel. Default: 40000 (rayon costs
    /// ~9 us per call here; break-even measured near 4,096 envs of ~10 ns).
    pub parallel_threshold_ns: u64,
    /// Smallest estimated work (ns) of one parallel chunk. Default: 20000.
    pub grain_ns: u64,
    /// Threads of a private rayon pool; 0 uses the caller's current pool. Default: 0.
    pub num_threads: usize,
}

impl Default for VecEnvConfig {
    fn default() -> Self {
        Self {
            autoreset: AutoresetMode::NextStep,
            parallelism: Parallelism::Auto,
            parallel_threshold_ns: 40_000,
            grain_ns: 20_000,
            num_threads: 0,
        }
    }
}

/// One sub-env and its autoreset flag.
#[derive(Debug)]
struct Slot<E> {
    env: E,
    /// The last step ended the episode (NextStep mode resets on the next call).
    pending_reset: bool,
}

/// N envs of one type stepped together into struct-of-arrays buffers.
pub struct VecEnv<E: Env> {
    slots: Vec<Slot<E>>,
    cfg: VecEnvConfig,
    obs_dim: usize,
    info_keys: &'static [&'static str],
    step_cost_ns: u64,
    bufs: VecBuffers,
    scratch: Vec<E::Action>,
    seeded: bool,
    pool: Option<Arc<rayon::ThreadPool>>,
}

impl<E: Env> std::fmt::Debug for VecEnv<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("num_envs", &self.slots.len())
            .field("obs_dim", &self.obs_dim)
            .field("cfg", &self.cfg)
            .finish_non_exhaustive()
    }
}

/// Runs `leaf(base, slots, out)` on the whole batch, or split over rayon into chunks of at
/// least `grain` envs (`base` = the global index of `slots[0]`).
fn run_rows<E, F>(
    slots: &mut [Slot<E>],
    base: usize,
    out: BatchMut<'_>,
    d: usize,
    k: usize,
    grain: Option<usize>,
    leaf: &F,
) -> EnvResult<()>
where
    E: Env,
    F: Fn(usize, &mut [Slot<E>], BatchMut<'_>) -> EnvResult<()> + Sync,
{
    match grain {
        Some(g) if slots.len() > g.max(1) => {
            let mid = slots.len() / 2;
            let (s1, s2) = slots.split_at_mut(mid);
            let (o1, o2) = out.split_at(mid, d, k);
            let (r1, r2) = rayon::join(
                || run_rows(s1, base, o1, d, k, grain, leaf),
                || run_rows(s2, base + mid, o2, d, k, grain, leaf),
            );
            // The leftmost error wins, whatever the scheduling.
            r1.and(r2)
        }
        _ => leaf(base, slots, out),
    }
}

/// Runs `f(global_index, slot, row)` for every env of a leaf, one row at a time.
#[inline(always)]
fn each_row<E, F>(
    base: usize,
    slots: &mut [Slot<E>],
    mut out: BatchMut<'_>,
    d: usize,
    k: usize,
    f: &F,
) -> EnvResult<()>
where
    E: Env,
    F: Fn(usize, &mut Slot<E>, RowMut<'_>) -> EnvResult<()>,
{
    for (i, slot) in slots.iter_mut().enumerate() {
        f(base + i, slot, out.row(i, d, k)).map_err(|e| e.in_env(base + i))?;
    }
    Ok(())
}

impl<E: Env> VecEnv<E> {
    /// A vector env over `envs` (at least one; all with the same observation size and info keys).
    pub fn new(envs: Vec<E>, cfg: VecEnvConfig) -> EnvResult<Self> {
        let first = envs
            .first()
            .ok_or_else(|| EnvError::config("num_envs", "a vector env needs at least one env"))?;
        let obs_dim = first.observation_space().flat_dim();
        let info_keys = first.info_keys();
        let step_cost_ns = first.metadata().step_cost_ns.max(1);
        for (i, e) in envs.iter().enumerate() {
            if e.observation_space().flat_dim() != obs_dim || e.info_keys() != info_keys {
                return Err(EnvError::config(
                    "envs",
                    format!("env {i} has a different observation size or info keys than env 0"),
                ));
            }
        }
        let pool = if cfg.num_threads > 0 {
            Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(cfg.num_threads)
                    .build()
                    .map_err(|e| EnvError::config("num_threads", e.to_string()))?,
            ))
        } else {
            None
        };
        let n = envs.len();
        Ok(Self {
            slots: envs
                .into_iter()
                .map(|env| Slot {
                    env,
                    pending_reset: false,
                })
                .collect(),
            bufs: VecBuffers::new(n, obs_dim, info_keys.len()),
            scratch: Vec::with_capacity(n),
            cfg,
            obs_dim,
            info_keys,
            step_cost_ns,
            seeded: false,
            pool,
        })
    }

    /// A vector env of `n` envs built by `make(i)`.
    pub fn from_fn(
        n: usize,
        cfg: VecEnvConfig,
        mut make: impl FnMut(usize) -> EnvResult<E>,
    ) -> EnvResult<Self> {
        let envs = (0..n).map(&mut make).collect::<EnvResult<Vec<_>>>()?;
        Self::new(envs, cfg)
    }

    /// Number of envs N.
    #[must_use]
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Flat observation length D.
    #[must_use]
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// The info schema (K keys).
    #[must_use]
    pub fn info_keys(&self) -> &'static [&'static str] {
        self.info_keys
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &VecEnvConfig {
        &self.cfg
    }

    /// Sub-env `i`.
    #[must_use]
    pub fn env(&self, i: usize) -> Option<&E> {
        self.slots.get(i).map(|s| &s.env)
    }

    /// Sub-env `i`, mutably (e.g. to render it).
    pub fn env_mut(&mut self, i: usize) -> Option<&mut E> {
        self.slots.get_mut(i).map(|s| &mut s.env)
    }

    /// The owned output buffers (filled by `reset` / `step`).
    #[must_use]
    pub fn buffers(&self) -> &VecBuffers {
        &self.bufs
    }

    /// Switches serial / parallel stepping.
    pub fn set_parallelism(&mut self, parallelism: Parallelism) {
        self.cfg.parallelism = parallelism;
    }

    /// Uses `pool` for parallel steps (`None`: the caller's current pool).
    pub fn set_thread_pool(&mut self, pool: Option<Arc<rayon::ThreadPool>>) {
        self.pool = pool;
    }

    /// `Some(chunk)` when this call should run in parallel.
    fn grain(&self) -> Option<usize> {
        grain_of(
            self.slots.len(),
            &self.cfg,
            self.step_cost_ns,
            self.pool.as_ref(),
        )
    }

    /// Runs `f` in the private pool when stepping in parallel; a serial call never touches
    /// rayon (so it also works in a forked child, where pool threads are gone).
    fn in_pool<R: Send>(
        pool: Option<&Arc<rayon::ThreadPool>>,
        parallel: bool,
        f: impl FnOnce() -> R + Send,
    ) -> R {
        match pool {
            Some(p) if parallel => p.install(f),
            _ => f(),
        }
    }

    /// Resets the envs selected by `mask` (all if `None`) into the owned buffers.
    pub fn reset(
        &mut self,
        seeds: SeedSpec<'_>,
        mask: Option<&[bool]>,
        options: Option<&serde_json::Value>,
    ) -> EnvResult<()> {
        let mut bufs = std::mem::take(&mut self.bufs);
        let r = self.reset_into(seeds, mask, options, bufs.as_batch_mut());
        self.bufs = bufs;
        r
    }

    /// Resets the envs selected by `mask` (all if `None`), writing their rows of `out`;
    /// other rows are left untouched.
    pub fn reset_into(
        &mut self,
        seeds: SeedSpec<'_>,
        mask: Option<&[bool]>,
        options: Option<&serde_json::Value>,
        out: BatchMut<'_>,
    ) -> EnvResult<()> {
        let n = self.slots.len();
        out.check(n, self.obs_dim, self.info_keys.len())?;
        if let Some(m) = mask {
            if m.len() != n {
                return Err(EnvError::BufferSize {
                    name: "reset_mask",
                    expected: n,
                    got: m.len(),
                });
            }
        }
        if let SeedSpec::PerEnv(s) = seeds {
            if s.len() != n {
                return Err(EnvError::BufferSize {
                    name: "seeds",
                    expected: n,
                    got: s.len(),
                });
            }
        }
        let seeds = if seeds == SeedSpec::Continue && !self.seeded {
            SeedSpec::Hash(0)
        } else {
            seeds
        };
        self.seeded = true;
        let (d, k) = (self.obs_dim, self.info_keys.len());
        let grain = self.grain();
        let f = |i: usize, slot: &mut Slot<E>, mut row: RowMut<'_>| -> EnvResult<()> {
            if mask.is_some_and(|m| !m[i]) {
                return Ok(());
            }
            let (obs, info) = slot.env.reset(seeds.seed_of(i), options)?;
            slot.pending_reset = false;
            row.write(obs.as_ref(), 0.0, false, false, &info);
            row.clear_final();
            Ok(())
        };
        let leaf = |base: usize, s: &mut [Slot<E>], o: BatchMut<'_>| each_row(base, s, o, d, k, &f);
        let slots = &mut self.slots;
        Self::in_pool(self.pool.as_ref(), grain.is_some(), || {
            run_rows(slots, 0, out, d, k, grain, &leaf)
        })
    }

    /// Steps every env with `actions[i]` into the owned buffers.
    pub fn step(&mut self, actions: &[E::Action]) -> EnvResult<()> {
        let (ctx, bufs) = self.split();
        ctx.step(actions, bufs.as_batch_mut(), true)
    }

    /// Steps every env with `actions[i]`, writing all rows of `out`. All actions are checked
    /// first: on an invalid action (or, with autoreset disabled, an ended env) no env moves.
    pub fn step_into(&mut self, actions: &[E::Action], out: BatchMut<'_>) -> EnvResult<()> {
        self.split().0.step(actions, out, true)
    }

    /// `step_into` (`out` = `None`: the owned buffers) for actions that `Env::decode_action`
    /// produced, so each is known to be valid: only the reset state is checked first.
    pub(super) fn step_decoded(
        &mut self,
        actions: &[E::Action],
        out: Option<BatchMut<'_>>,
    ) -> EnvResult<()> {
        let (ctx, bufs) = self.split();
        match out {
            Some(out) => ctx.step(actions, out, false),
            None => ctx.step(actions, bufs.as_batch_mut(), false),
        }
    }

    /// The step context and the owned buffers, borrowed field by field (so `step` writes the
    /// buffers in place instead of moving them out and back).
    fn split(&mut self) -> (StepCtx<'_, E>, &mut VecBuffers) {
        let ctx = StepCtx {
            slots: &mut self.slots,
            cfg: &self.cfg,
            obs_dim: self.obs_dim,
            k: self.info_keys.len(),
            step_cost_ns: self.step_cost_ns,
            pool: self.pool.as_ref(),
        };
        (ctx, &mut self.bufs)
    }
}

/// `Some(chunk)` when a call over `n` envs of `step_cost_ns` should run in parallel.
fn grain_of(
    n: usize,
    cfg: &VecEnvConfig,
    step_cost_ns: u64,
    pool: Option<&Arc<rayon::ThreadPool>>,
) -> Option<usize> {
    let parallel = match cfg.parallelism {
        Parallelism::Serial => false,
        Parallelism::Parallel => true,
        Parallelism::Auto => {
            (n as u64).saturating_mul(step_cost_ns) >= cfg.parallel_threshold_ns
                && match pool {
                    Some(p) => p.current_num_threads(),
                    None => rayon::current_num_threads(),
                } > 1
        }
    };
    parallel.then(|| (cfg.grain_ns.div_ceil(step_cost_ns)).max(1) as usize)
}

/// What a step needs of a vector env, borrowed field by field.
struct StepCtx<'a, E: Env> {
    slots: &'a mut [Slot<E>],
    cfg: &'a VecEnvConfig,
    obs_dim: usize,
    k: usize,
    step_cost_ns: u64,
    pool: Option<&'a Arc<rayon::ThreadPool>>,
}

impl<E: Env> StepCtx<'_, E> {
    /// See [`VecEnv::step_into`]; `check_actions` false skips `Env::check_action` (the actions
    /// were decoded, and so checked, by `Env::decode_action`).
    fn step(self, actions: &[E::Action], out: BatchMut<'_>, check_actions: bool) -> EnvResult<()> {
        let n = self.slots.len();
        if actions.len() != n {
            return Err(EnvError::BufferSize {
                name: "actions",
                expected: n,
                got: actions.len(),
            });
        }
        out.check(n, self.obs_dim, self.k)?;
        let mode = self.cfg.autoreset;
        let next = mode == AutoresetMode::NextStep;
        // One pass without early exit or branches on the (random) autoreset flags: a branch per
        // env on them mispredicts about one env in five. A bad batch is then located, and its
        // error built, by `first_bad`. (An out-of-range action of an env that autoresets this
        // step is ignored, as before; only then does `check_action` build an error here.)
        let mut bad = false;
        for (slot, a) in self.slots.iter().zip(actions) {
            let resets = next & slot.pending_reset;
            let invalid = check_actions && slot.env.check_action(a).is_err();
            bad |= !resets & (slot.env.needs_reset() | invalid);
        }
        if bad {
            return Err(first_bad(self.slots, mode, actions));
        }
        let (d, k) = (self.obs_dim, self.k);
        let grain = grain_of(n, self.cfg, self.step_cost_ns, self.pool);
        let leaf = |base: usize, s: &mut [Slot<E>], o: BatchMut<'_>| -> EnvResult<()> {
            let acts = &actions[base..base + s.len()];
            if d == 0 {
                // Rows of nothing: the row-at-a-time path (the chunked one needs d >= 1).
                let f = |i: usize, slot: &mut Slot<E>, mut row: RowMut<'_>| {
                    step_slot(mode, slot, &acts[i - base], &mut row)
                };
                each_row(base, s, o, d, k, &f)
            } else {
                rows::step_rows(mode, s, acts, o, d, k, base)
            }
        };
        let slots = self.slots;
        VecEnv::<E>::in_pool(self.pool, grain.is_some(), || {
            run_rows(slots, 0, out, d, k, grain, &leaf)
        })
    }
}

/// The error of the first env whose action is invalid or that needs a reset it will not get
/// this step (called only when there is one).
#[cold]
#[inline(never)]
fn first_bad<E: Env>(slots: &[Slot<E>], mode: AutoresetMode, actions: &[E::Action]) -> EnvError {
    let next = mode == AutoresetMode::NextStep;
    for (i, (slot, a)) in slots.iter().zip(actions).enumerate() {
        if next && slot.pending_reset {
            continue;
        }
        if slot.env.needs_reset() {
            return EnvError::NeedsReset.in_env(i);
        }
        if let Err(e) = slot.env.check_action(a) {
            return e.in_env(i);
        }
    }
    EnvError::invalid_action("an action changed while the batch was checked")
}

/// One env's part of a vector step.
#[inline(always)]
fn step_slot<E: Env>(
    mode: AutoresetMode,
    slot: &mut Slot<E>,
    action: &E::Action,
    row: &mut RowMut<'_>,
) -> EnvResult<()> {
    match mode {
        AutoresetMode::NextStep => {
            if slot.pending_reset {
                let (obs, info) = slot.env.reset(None, None)?;
                slot.pending_reset = false;
                row.write(obs.as_ref(), 0.0, false, false, &info);
            } else {
                let s = slot.env.step(action)?;
                slot.pending_reset = s.terminated || s.truncated;
                row.write(s.obs.as_ref(), s.reward, s.terminated, s.truncated, &s.info);
            }
            row.clear_final();
        }
        AutoresetMode::SameStep => {
            let s = slot.env.step(action)?;
            if s.terminated || s.truncated {
                row.write_final(s.obs.as_ref(), &s.info);
                let (obs, info) = slot.env.reset(None, None)?;
                row.write(obs.as_ref(), s.reward, s.terminated, s.truncated, &info);
            } else {
                row.clear_final();
                row.write(s.obs.as_ref(), s.reward, s.terminated, s.truncated, &s.info);
            }
        }
        AutoresetMode::Disabled => {
            let s = slot.env.step(action)?;
            row.write(s.obs.as_ref(), s.reward, s.terminated, s.truncated, &s.info);
            row.clear_final();
        }
    }
    Ok(())
}
