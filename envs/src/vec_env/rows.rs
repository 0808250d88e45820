//! The inner loop of a vector step: one pass over the envs that writes each row straight into
//! the struct-of-arrays buffers through zipped chunk iterators, with the autoreset mode and the
//! set of wanted buffers resolved once per call (each combination is its own monomorphised
//! loop). Per-row slicing with a runtime row length, a bounds check per buffer, `Option` tests
//! for the info / final buffers and a mode match per row together cost about as much as the
//! `TransferModel-v0` step itself; here a row costs its stores. rayon's leaves run the same loop
//! on their share of the rows.

use super::batch::{BatchMut, FinalMut, InfoMut};
use super::{AutoresetMode, Slot};
use crate::api::{Env, EnvResult, Info};

/// One row of info buffers: `[K]` values and presence flags (empty when not wanted).
type InfoRow<'a> = (&'a mut [f64], &'a mut [bool]);

/// One row of final-step buffers: obs `[D]`, has-final `[1]`, info values and flags `[K]`
/// (each empty when not wanted).
type FinalRow<'a> = (&'a mut [f32], &'a mut [bool], &'a mut [f64], &'a mut [bool]);

/// The rows of a batch the per-mode loops share.
struct Core<'s, 'o, E: Env> {
    slots: &'s mut [Slot<E>],
    actions: &'s [E::Action],
    obs: &'o mut [f32],
    rewards: &'o mut [f64],
    terminated: &'o mut [bool],
    truncated: &'o mut [bool],
    d: usize,
    base: usize,
}

/// One env's row: its slot, its action, obs `[D]`, reward, terminated, truncated, and the
/// mode's extra buffers `X`.
type Row<'s, 'o, E, X> = (
    &'s mut Slot<E>,
    &'s <E as Env>::Action,
    &'o mut [f32],
    &'o mut f64,
    &'o mut bool,
    &'o mut bool,
    X,
);

impl<'s, 'o, E: Env> Core<'s, 'o, E> {
    /// The index of the first row, and the rows zipped with `extra` (one item per row).
    #[inline(always)]
    fn rows<X: Iterator>(
        self,
        extra: X,
    ) -> (
        usize,
        impl Iterator<Item = (usize, Row<'s, 'o, E, X::Item>)>,
    ) {
        let rows = self
            .slots
            .iter_mut()
            .zip(self.actions)
            .zip(self.obs.chunks_exact_mut(self.d))
            .zip(self.rewards.iter_mut())
            .zip(self.terminated.iter_mut().zip(self.truncated.iter_mut()))
            .zip(extra)
            .map(|(((((slot, a), o), r), (te, tr)), x)| (slot, a, o, r, te, tr, x))
            .enumerate();
        (self.base, rows)
    }
}

/// Copies `src` into the start of `dst`; sized by the source, a constant once the env's step is
/// inlined, so no memcpy call is made per row.
#[inline(always)]
fn put_obs(dst: &mut [f32], src: &[f32]) {
    if let Some(d) = dst.get_mut(..src.len()) {
        d.copy_from_slice(src);
    }
}

/// Writes `info` into a row (nothing when the row is empty: a length known at compile time for
/// the placeholder rows, so that test disappears).
#[inline(always)]
fn put_info((v, p): InfoRow<'_>, info: &Info) {
    info.write_into(v, p);
}

/// Endless empty info rows, for a batch without info buffers.
fn no_info<'a>() -> impl Iterator<Item = InfoRow<'a>> {
    std::iter::repeat_with(|| (<&mut [f64]>::default(), <&mut [bool]>::default()))
}

/// The info rows of `info` (`k` >= 1).
fn info_rows(info: InfoMut<'_>, k: usize) -> impl Iterator<Item = InfoRow<'_>> {
    info.values
        .chunks_exact_mut(k)
        .zip(info.present.chunks_exact_mut(k))
}

/// Steps `slots[i]` with `actions[i]` into the rows of `out` (the actions are already checked;
/// `d` >= 1). An error names the env by `base + i`; rows after it are left as they were.
pub(super) fn step_rows<E: Env>(
    mode: AutoresetMode,
    slots: &mut [Slot<E>],
    actions: &[E::Action],
    out: BatchMut<'_>,
    d: usize,
    k: usize,
    base: usize,
) -> EnvResult<()> {
    let BatchMut {
        obs,
        rewards,
        terminated,
        truncated,
        info,
        final_obs,
    } = out;
    let core = Core {
        slots,
        actions,
        obs,
        rewards,
        terminated,
        truncated,
        d,
        base,
    };
    match info.filter(|_| k > 0) {
        Some(i) => by_mode(mode, core, info_rows(i, k), final_obs, k),
        None => by_mode(mode, core, no_info(), final_obs, k),
    }
}

/// Dispatches on the mode and the final buffers.
#[inline(always)]
fn by_mode<'o, E: Env>(
    mode: AutoresetMode,
    core: Core<'_, 'o, E>,
    info: impl Iterator<Item = InfoRow<'o>>,
    fin: Option<FinalMut<'o>>,
    k: usize,
) -> EnvResult<()> {
    match mode {
        AutoresetMode::NextStep | AutoresetMode::Disabled => {
            let n = core.slots.len();
            let r = if mode == AutoresetMode::NextStep {
                plain_loop::<E, true>(core, info)
            } else {
                plain_loop::<E, false>(core, info)
            };
            // No final observation in these modes: cleared once for every row written.
            if let Some(f) = fin {
                let done = r.as_ref().map_or_else(|&(i, _)| i, |()| n);
                if let Some(h) = f.has_final.get_mut(..done) {
                    h.fill(false);
                }
            }
            r.map_err(|(_, e)| e)
        }
        AutoresetMode::SameStep => {
            let d = core.d;
            let empty = || {
                (
                    <&mut [f32]>::default(),
                    <&mut [bool]>::default(),
                    <&mut [f64]>::default(),
                    <&mut [bool]>::default(),
                )
            };
            match fin {
                None => same_step_loop(core, info, std::iter::repeat_with(empty)),
                Some(FinalMut {
                    obs,
                    has_final,
                    info: Some(fi),
                }) if k > 0 => {
                    let rows = obs
                        .chunks_exact_mut(d)
                        .zip(has_final.chunks_exact_mut(1))
                        .zip(info_rows(fi, k))
                        .map(|((o, h), (v, p))| (o, h, v, p));
                    same_step_loop(core, info, rows)
                }
                Some(FinalMut { obs, has_final, .. }) => {
                    let rows = obs
                        .chunks_exact_mut(d)
                        .zip(has_final.chunks_exact_mut(1))
                        .map(|(o, h)| (o, h, <&mut [f64]>::default(), <&mut [bool]>::default()));
                    same_step_loop(core, info, rows)
                }
            }
        }
    }
}

/// `NextStep` (`NEXT`) or `Disabled`: a step, or (`NextStep`, the episode ended last call) a
/// reset with reward 0 and flags false. On an error returns the failing row.
#[inline(always)]
fn plain_loop<'o, E: Env, const NEXT: bool>(
    core: Core<'_, 'o, E>,
    info: impl Iterator<Item = InfoRow<'o>>,
) -> Result<(), (usize, crate::Error)> {
    let (base, rows) = core.rows(info);
    for (i, (slot, a, o, r, te, tr, inf)) in rows {
        if NEXT && slot.pending_reset {
            let (ob, ri) = slot
                .env
                .reset(None, None)
                .map_err(|e| (i, e.in_env(base + i)))?;
            slot.pending_reset = false;
            put_obs(o, ob.as_ref());
            (*r, *te, *tr) = (0.0, false, false);
            put_info(inf, &ri);
        } else {
            let s = slot.env.step(a).map_err(|e| (i, e.in_env(base + i)))?;
            if NEXT {
                slot.pending_reset = s.terminated | s.truncated;
            }
            put_obs(o, s.obs.as_ref());
            (*r, *te, *tr) = (s.reward, s.terminated, s.truncated);
            put_info(inf, &s.info);
        }
    }
    Ok(())
}

/// `SameStep`: a step; when it ends the episode, its obs / info go to the final rows and the
/// row gets the reset obs / info (reward and flags of the final step).
#[inline(always)]
fn same_step_loop<'o, E: Env>(
    core: Core<'_, 'o, E>,
    info: impl Iterator<Item = InfoRow<'o>>,
    fin: impl Iterator<Item = FinalRow<'o>>,
) -> EnvResult<()> {
    let (base, rows) = core.rows(info.zip(fin));
    for (i, (slot, a, o, r, te, tr, (inf, (fo, fh, fv, fp)))) in rows {
        let s = slot.env.step(a).map_err(|e| e.in_env(base + i))?;
        (*r, *te, *tr) = (s.reward, s.terminated, s.truncated);
        let ended = s.terminated | s.truncated;
        if let Some(h) = fh.first_mut() {
            *h = ended;
        }
        if ended {
            put_obs(fo, s.obs.as_ref());
            put_info((fv, fp), &s.info);
            let (ob, ri) = slot.env.reset(None, None).map_err(|e| e.in_env(base + i))?;
            put_obs(o, ob.as_ref());
            put_info(inf, &ri);
        } else {
            put_obs(o, s.obs.as_ref());
            put_info(inf, &s.info);
        }
    }
    Ok(())
}
