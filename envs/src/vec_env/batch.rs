//! Struct-of-arrays batch buffers (`[N x D]` observations, rewards, flags, info) and batch inputs
//! (actions, seeds) of a vector env.

use crate::api::{ActionRef, EnvError, EnvResult, Info};

/// Info values of a batch: `[N x K]` values and presence flags (K = number of info keys).
#[derive(Debug)]
pub struct InfoMut<'a> {
    /// `[N x K]` values (0 where absent).
    pub values: &'a mut [f64],
    /// `[N x K]` presence flags (Gymnasium's `_key` masks).
    pub present: &'a mut [bool],
}

/// The final step of episodes that ended in a `SameStep` autoreset.
#[derive(Debug)]
pub struct FinalMut<'a> {
    /// `[N x D]` final observations (valid where `has_final`).
    pub obs: &'a mut [f32],
    /// `[N]` whether env i ended this step (Gymnasium's `_final_obs`).
    pub has_final: &'a mut [bool],
    /// The info of the final step (`final_info`), if wanted.
    pub info: Option<InfoMut<'a>>,
}

/// Mutable views of caller-visible output buffers, filled by `reset_into` / `step_into`.
#[derive(Debug)]
pub struct BatchMut<'a> {
    /// `[N x D]` observations, row-major.
    pub obs: &'a mut [f32],
    /// `[N]` rewards.
    pub rewards: &'a mut [f64],
    /// `[N]` terminated flags.
    pub terminated: &'a mut [bool],
    /// `[N]` truncated flags.
    pub truncated: &'a mut [bool],
    /// Per-step info, if wanted.
    pub info: Option<InfoMut<'a>>,
    /// Final observations / infos (`SameStep` autoreset), if wanted.
    pub final_obs: Option<FinalMut<'a>>,
}

/// Copies `src` into the start of `dst`. Sized by the source, whose length is a constant once
/// the env's step is inlined, so no memcpy call is made per row.
#[inline(always)]
fn copy_short(dst: &mut [f32], src: &[f32]) {
    // Buffer lengths are checked before any row is written, so `get_mut` always succeeds.
    if let Some(d) = dst.get_mut(..src.len()) {
        d.copy_from_slice(src);
    }
}

/// One row of info buffers: `[K]` values and presence flags.
type InfoRowMut<'a> = (&'a mut [f64], &'a mut [bool]);

/// The outputs of one env inside a batch.
pub(crate) struct RowMut<'a> {
    pub obs: &'a mut [f32],
    pub reward: &'a mut f64,
    pub terminated: &'a mut bool,
    pub truncated: &'a mut bool,
    pub info: Option<InfoRowMut<'a>>,
    pub final_obs: Option<(&'a mut [f32], &'a mut bool, Option<InfoRowMut<'a>>)>,
}

impl RowMut<'_> {
    /// Writes a full step (or reset, with reward 0 and flags false).
    #[inline(always)]
    pub fn write(
        &mut self,
        obs: &[f32],
        reward: f64,
        terminated: bool,
        truncated: bool,
        info: &Info,
    ) {
        copy_short(self.obs, obs);
        *self.reward = reward;
        *self.terminated = terminated;
        *self.truncated = truncated;
        if let Some((v, p)) = self.info.as_mut() {
            info.write_into(v, p);
        }
    }

    /// Marks "no final observation" for this row.
    #[inline(always)]
    pub fn clear_final(&mut self) {
        if let Some((_, has, _)) = self.final_obs.as_mut() {
            **has = false;
        }
    }

    /// Records the final observation and info of an episode that just ended.
    #[inline(always)]
    pub fn write_final(&mut self, obs: &[f32], info: &Info) {
        if let Some((o, has, inf)) = self.final_obs.as_mut() {
            copy_short(o, obs);
            **has = true;
            if let Some((v, p)) = inf.as_mut() {
                info.write_into(v, p);
            }
        }
    }
}

impl InfoMut<'_> {
    fn split_at(self, at: usize) -> (Self, Self) {
        let (v1, v2) = self.values.split_at_mut(at);
        let (p1, p2) = self.present.split_at_mut(at);
        (
            InfoMut {
                values: v1,
                present: p1,
            },
            InfoMut {
                values: v2,
                present: p2,
            },
        )
    }

    fn check(&self, n: usize, k: usize, name: &'static str) -> EnvResult<()> {
        EnvError::check_len(name, n * k, self.values.len())?;
        EnvError::check_len(name, n * k, self.present.len())
    }

    fn reborrow(&mut self) -> InfoMut<'_> {
        InfoMut {
            values: self.values,
            present: self.present,
        }
    }

    #[inline(always)]
    fn row(&mut self, i: usize, k: usize) -> (&mut [f64], &mut [bool]) {
        (
            &mut self.values[i * k..(i + 1) * k],
            &mut self.present[i * k..(i + 1) * k],
        )
    }
}

/// Splits optional info buffers at value `at` (`None` gives two `None`s).
#[inline]
fn split_info(info: Option<InfoMut<'_>>, at: usize) -> (Option<InfoMut<'_>>, Option<InfoMut<'_>>) {
    info.map_or((None, None), |i| {
        let (a, b) = i.split_at(at);
        (Some(a), Some(b))
    })
}

impl<'a> BatchMut<'a> {
    /// Checks every buffer length for `n` envs, observation length `d` and `k` info keys.
    pub fn check(&self, n: usize, d: usize, k: usize) -> EnvResult<()> {
        EnvError::check_len("obs", n * d, self.obs.len())?;
        EnvError::check_len("rewards", n, self.rewards.len())?;
        EnvError::check_len("terminated", n, self.terminated.len())?;
        EnvError::check_len("truncated", n, self.truncated.len())?;
        if let Some(i) = &self.info {
            i.check(n, k, "info")?;
        }
        if let Some(f) = &self.final_obs {
            EnvError::check_len("final_obs", n * d, f.obs.len())?;
            EnvError::check_len("has_final", n, f.has_final.len())?;
            if let Some(i) = &f.info {
                i.check(n, k, "final_info")?;
            }
        }
        Ok(())
    }

    /// A shorter-lived view of the same buffers.
    pub fn reborrow(&mut self) -> BatchMut<'_> {
        BatchMut {
            obs: self.obs,
            rewards: self.rewards,
            terminated: self.terminated,
            truncated: self.truncated,
            info: self.info.as_mut().map(InfoMut::reborrow),
            final_obs: self.final_obs.as_mut().map(|f| FinalMut {
                obs: f.obs,
                has_final: f.has_final,
                info: f.info.as_mut().map(InfoMut::reborrow),
            }),
        }
    }

    /// Splits into envs `..mid` and `mid..`.
    pub(crate) fn split_at(self, mid: usize, d: usize, k: usize) -> (Self, Self) {
        let (o1, o2) = self.obs.split_at_mut(mid * d);
        let (r1, r2) = self.rewards.split_at_mut(mid);
        let (t1, t2) = self.terminated.split_at_mut(mid);
        let (u1, u2) = self.truncated.split_at_mut(mid);
        let (i1, i2) = split_info(self.info, mid * k);
        let (f1, f2) = match self.final_obs {
            Some(f) => {
                let (a, b) = f.obs.split_at_mut(mid * d);
                let (h1, h2) = f.has_final.split_at_mut(mid);
                let (fi1, fi2) = split_info(f.info, mid * k);
                (
                    Some(FinalMut {
                        obs: a,
                        has_final: h1,
                        info: fi1,
                    }),
                    Some(FinalMut {
                        obs: b,
                        has_final: h2,
                        info: fi2,
                    }),
                )
            }
            None => (None, None),
        };
        (
            BatchMut {
                obs: o1,
                rewards: r1,
                terminated: t1,
                truncated: u1,
                info: i1,
                final_obs: f1,
            },
            BatchMut {
                obs: o2,
                rewards: r2,
                terminated: t2,
                truncated: u2,
                info: i2,
                final_obs: f2,
            },
        )
    }

    /// The outputs of env `i` (local index).
    #[inline(always)]
    pub(crate) fn row(&mut self, i: usize, d: usize, k: usize) -> RowMut<'_> {
        RowMut {
            obs: &mut self.obs[i * d..(i + 1) * d],
            reward: &mut self.rewards[i],
            terminated: &mut self.terminated[i],
            truncated: &mut self.truncated[i],
            info: self.info.as_mut().map(|x| x.row(i, k)),
            final_obs: self.final_obs.as_mut().map(|f| {
                (
                    &mut f.obs[i * d..(i + 1) * d],
                    &mut f.has_final[i],
                    f.info.as_mut().map(|x| x.row(i, k)),
                )
            }),
        }
    }
}

/// Output buffers owned by a vector env, reused across steps (allocated once).
#[derive(Clone, Debug, Default)]
pub struct VecBuffers {
    /// `[N x D]` observations.
    pub obs: Vec<f32>,
    /// `[N]` rewards.
    pub rewards: Vec<f64>,
    /// `[N]` terminated flags.
    pub terminated: Vec<bool>,
    /// `[N]` truncated flags.
    pub truncated: Vec<bool>,
    /// `[N x K]` info values.
    pub info_values: Vec<f64>,
    /// `[N x K]` info presence flags.
    pub info_present: Vec<bool>,
    /// `[N x D]` final observations (`SameStep`).
    pub final_obs: Vec<f32>,
    /// `[N]` whether env i has a final observation this step.
    pub has_final: Vec<bool>,
    /// `[N x K]` final-step info values (`SameStep`).
    pub final_info_values: Vec<f64>,
    /// `[N x K]` final-step info presence flags.
    pub final_info_present: Vec<bool>,
}

impl VecBuffers {
    /// Zeroed buffers for `n` envs, observation length `d`, `k` info keys.
    #[must_use]
    pub fn new(n: usize, d: usize, k: usize) -> Self {
        Self {
            obs: vec![0.0; n * d],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            info_values: vec![0.0; n * k],
            info_present: vec![false; n * k],
            final_obs: vec![0.0; n * d],
            has_final: vec![false; n],
            final_info_values: vec![0.0; n * k],
            final_info_present: vec![false; n * k],
        }
    }

    /// A view of all buffers.
    pub fn as_batch_mut(&mut self) -> BatchMut<'_> {
        BatchMut {
            obs: &mut self.obs,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            info: Some(InfoMut {
                values: &mut self.info_values,
                present: &mut self.info_present,
            }),
            final_obs: Some(FinalMut {
                obs: &mut self.final_obs,
                has_final: &mut self.has_final,
                info: Some(InfoMut {
                    values: &mut self.final_info_values,
                    present: &mut self.final_info_present,
                }),
            }),
        }
    }
}

/// A batch of type-erased actions, one per env.
#[derive(Clone, Copy, Debug)]
#[non_exhaustive]
pub enum ActionBatch<'a> {
    /// `[N]` discrete actions.
    Discrete(&'a [i64]),
    /// `[N x width]` multi-discrete actions.
    MultiDiscrete {
        /// Row-major values.
        data: &'a [i64],
        /// Components per env.
        width: usize,
    },
    /// `[N x width]` continuous actions.
    Continuous {
        /// Row-major values.
        data: &'a [f32],
        /// Elements per env.
        width: usize,
    },
}

impl<'a> ActionBatch<'a> {
    /// Number of actions in the batch (`None` when the data is not a whole number of rows).
    #[must_use]
    pub fn len(&self) -> Option<usize> {
        match *self {
            ActionBatch::Discrete(a) => Some(a.len()),
            ActionBatch::MultiDiscrete { data, width } => {
                (width > 0 && data.len() % width == 0).then(|| data.len() / width)
            }
            ActionBatch::Continuous { data, width } => {
                (width > 0 && data.len() % width == 0).then(|| data.len() / width)
            }
        }
    }

    /// Whether the batch holds no action.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == Some(0)
    }

    /// The action of env `i` (`i` < `len()`).
    #[inline]
    #[must_use]
    pub fn get(&self, i: usize) -> ActionRef<'a> {
        match *self {
            ActionBatch::Discrete(a) => ActionRef::Discrete(a[i]),
            ActionBatch::MultiDiscrete { data, width } => {
                ActionRef::MultiDiscrete(&data[i * width..(i + 1) * width])
            }
            ActionBatch::Continuous { data, width } => {
                ActionRef::Continuous(&data[i * width..(i + 1) * width])
            }
        }
    }
}

/// How `reset` seeds the envs it resets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeedSpec<'a> {
    /// Keep each env's RNG (the first reset of a never-seeded vector env uses `Hash(0)`).
    Continue,
    /// Env i gets `mogt_mdp::seed::substream(root, i)` (the documented hash).
    Hash(u64),
    /// Env i gets `base + i` (wrapping), Gymnasium / EnvPool style `reset(seed=s)`.
    Offset(u64),
    /// Env i gets `seeds[i]` (`None`: keep its RNG); length must be N.
    PerEnv(&'a [Option<u64>]),
}

impl SeedSpec<'_> {
    /// The seed of env `i`.
    #[inline]
    #[must_use]
    pub fn seed_of(&self, i: usize) -> Option<u64> {
        match *self {
            SeedSpec::Continue => None,
            SeedSpec::Hash(root) => Some(mogt_mdp::seed::substream(root, i as u64)),
            SeedSpec::Offset(base) => Some(base.wrapping_add(i as u64)),
            SeedSpec::PerEnv(s) => s.get(i).copied().flatten(),
        }
    }
}
