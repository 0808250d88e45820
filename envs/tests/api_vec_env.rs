//! `VecEnv` equals N sequential envs, bit for bit, in every autoreset mode and for any rayon
//! pool size (1 or 2 threads, serial or split into one-env chunks).

use mogt_envs::api::{Env, EnvError, Info};
use mogt_envs::envs::{TransferModelConfig, TransferModelEnv};
use mogt_envs::vec_env::{
    ActionBatch, BatchMut, DynVecEnv, FinalMut, InfoMut, Parallelism, SeedSpec, VecBuffers,
};
use mogt_envs::{AutoresetMode, VecEnv, VecEnvConfig};
use proptest::prelude::*;

fn cfg(max_steps: u32) -> TransferModelConfig {
    TransferModelConfig {
        max_steps,
        ..TransferModelConfig::default()
    }
}

fn vec_env(
    n: usize,
    mode: AutoresetMode,
    par: Parallelism,
    max_steps: u32,
) -> VecEnv<TransferModelEnv> {
    let vc = VecEnvConfig {
        autoreset: mode,
        parallelism: par,
        grain_ns: 1, // one env per parallel chunk: the most splitting possible
        ..VecEnvConfig::default()
    };
    VecEnv::from_fn(n, vc, |_| TransferModelEnv::new(cfg(max_steps))).unwrap()
}

/// One recorded batch step, as bits.
fn snapshot(b: &VecBuffers) -> Vec<u64> {
    let mut v: Vec<u64> = b.obs.iter().map(|x| u64::from(x.to_bits())).collect();
    v.extend(b.rewards.iter().map(|x| x.to_bits()));
    v.extend(
        b.terminated
            .iter()
            .chain(&b.truncated)
            .chain(&b.info_present)
            .map(|&x| u64::from(x)),
    );
    v.extend(b.info_values.iter().map(|x| x.to_bits()));
    v.extend(b.has_final.iter().map(|&x| u64::from(x)));
    for (i, &h) in b.has_final.iter().enumerate() {
        if h {
            let d = b.obs.len() / b.rewards.len();
            let k = b.info_values.len() / b.rewards.len();
            v.extend(
                b.final_obs[i * d..(i + 1) * d]
                    .iter()
                    .map(|x| u64::from(x.to_bits())),
            );
            v.extend(
                b.final_info_values[i * k..(i + 1) * k]
                    .iter()
                    .map(|x| x.to_bits()),
            );
            v.extend(
                b.final_info_present[i * k..(i + 1) * k]
                    .iter()
                    .map(|&x| u64::from(x)),
            );
        }
    }
    v
}

/// One rollout of the property below: N envs, their autoreset mode, the root seed, the episode
/// limit and every step's actions.
struct Rollout {
    n: usize,
    mode: AutoresetMode,
    root: u64,
    max_steps: u32,
    actions: Vec<Vec<usize>>,
}

/// The same rollout with N independent envs stepped one after another by hand.
fn sequential(r: &Rollout) -> Vec<Vec<u64>> {
    let (n, mode, root, max_steps) = (r.n, r.mode, r.root, r.max_steps);
    let mut envs: Vec<TransferModelEnv> = (0..n)
        .map(|_| TransferModelEnv::new(cfg(max_steps)).unwrap())
        .collect();
    let mut bufs = VecBuffers::new(n, 3, envs[0].info_keys().len());
    let k = envs[0].info_keys().len();
    // (reward, terminated, truncated) travel as one tuple.
    let put = |b: &mut VecBuffers,
               i: usize,
               obs: &[f32; 3],
               (r, te, tr): (f64, bool, bool),
               info: &Info| {
        b.obs[i * 3..i * 3 + 3].copy_from_slice(obs);
        b.rewards[i] = r;
        b.terminated[i] = te;
        b.truncated[i] = tr;
        info.write_into(
            &mut b.info_values[i * k..(i + 1) * k],
            &mut b.info_present[i * k..(i + 1) * k],
        );
    };
    for (i, e) in envs.iter_mut().enumerate() {
        let (o, info) = e.reset(SeedSpec::Hash(root).seed_of(i), None).unwrap();
        put(&mut bufs, i, &o, (0.0, false, false), &info);
        bufs.has_final[i] = false;
    }
    let mut out = vec![snapshot(&bufs)];
    let mut pending = vec![false; n];
    for step in &r.actions {
        for (i, e) in envs.iter_mut().enumerate() {
            bufs.has_final[i] = false;
            match mode {
                AutoresetMode::NextStep if pending[i] => {
                    let (o, info) = e.reset(None, None).unwrap();
                    put(&mut bufs, i, &o, (0.0, false, false), &info);
                    pending[i] = false;
                }
                AutoresetMode::SameStep => {
                    let s = e.step(&step[i]).unwrap();
                    if s.done() {
                        bufs.final_obs[i * 3..i * 3 + 3].copy_from_slice(&s.obs);
                        s.info.write_into(
                            &mut bufs.final_info_values[i * k..(i + 1) * k],
                            &mut bufs.final_info_present[i * k..(i + 1) * k],
                        );
                        bufs.has_final[i] = true;
                        let (o, info) = e.reset(None, None).unwrap();
                        put(
                            &mut bufs,
                            i,
                            &o,
                            (s.reward, s.terminated, s.truncated),
                            &info,
                        );
                    } else {
                        put(
                            &mut bufs,
                            i,
                            &s.obs,
                            (s.reward, s.terminated, s.truncated),
                            &s.info,
                        );
                    }
                }
                _ => {
                    if mode == AutoresetMode::Disabled && e.needs_reset() {
                        // Mirrors the vector env's masked reset below.
                        continue;
                    }
                    let s = e.step(&step[i]).unwrap();
                    pending[i] = s.done();
                    put(
                        &mut bufs,
                        i,
                        &s.obs,
                        (s.reward, s.terminated, s.truncated),
                        &s.info,
                    );
                }
            }
        }
        out.push(snapshot(&bufs));
        if mode == AutoresetMode::Disabled {
            for (i, e) in envs.iter_mut().enumerate() {
                if e.needs_reset() {
                    let (o, info) = e.reset(None, None).unwrap();
                    put(&mut bufs, i, &o, (0.0, false, false), &info);
                }
            }
        }
    }
    out
}

/// The rollout in one vector env stepping its envs by `par`.
fn vectorised(r: &Rollout, par: Parallelism) -> Vec<Vec<u64>> {
    let (n, mode) = (r.n, r.mode);
    let mut v = vec_env(n, mode, par, r.max_steps);
    v.reset(SeedSpec::Hash(r.root), None, None).unwrap();
    let mut out = vec![snapshot(v.buffers())];
    for step in &r.actions {
        v.step(step).unwrap();
        out.push(snapshot(v.buffers()));
        if mode == AutoresetMode::Disabled {
            let mask: Vec<bool> = (0..n).map(|i| v.env(i).unwrap().needs_reset()).collect();
            v.reset(SeedSpec::Continue, Some(&mask), None).unwrap();
        }
    }
    out
}

fn modes() -> impl Strategy<Value = AutoresetMode> {
    prop_oneof![
        Just(AutoresetMode::NextStep),
        Just(AutoresetMode::SameStep),
        Just(AutoresetMode::Disabled)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn vec_env_equals_sequential_envs_for_any_pool_size(
        n in 1usize..12,
        mode in modes(),
        root in any::<u64>(),
        max_steps in 2u32..12,
        raw in proptest::collection::vec(proptest::collection::vec(0usize..4, 12), 1..30),
    ) {
        let actions: Vec<Vec<usize>> = raw.iter().map(|r| r[..n].to_vec()).collect();
        let rollout = Rollout { n, mode, root, max_steps, actions };
        let want = sequential(&rollout);
        let serial = vectorised(&rollout, Parallelism::Serial);
        prop_assert_eq!(&serial, &want);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let par = pool.install(|| vectorised(&rollout, Parallelism::Parallel));
            prop_assert_eq!(&par, &want, "threads = {}", threads);
        }
    }
}

#[test]
fn seeds_offset_and_per_env_match_single_envs() {
    let mut v = vec_env(3, AutoresetMode::NextStep, Parallelism::Serial, 50);
    v.reset(SeedSpec::Offset(100), None, None).unwrap();
    v.step(&[0, 0, 0]).unwrap();
    let per: Vec<Option<u64>> = vec![Some(100), Some(101), Some(102)];
    let mut w = vec_env(3, AutoresetMode::NextStep, Parallelism::Serial, 50);
    w.reset(SeedSpec::PerEnv(&per), None, None).unwrap();
    w.step(&[0, 0, 0]).unwrap();
    assert_eq!(snapshot(v.buffers()), snapshot(w.buffers()));
    let mut single = TransferModelEnv::new(cfg(50)).unwrap();
    single.reset(Some(102), None).unwrap();
    let s = single.step(&0).unwrap();
    assert_eq!(&v.buffers().obs[6..9], &s.obs);
    assert_eq!(v.buffers().rewards[2].to_bits(), s.reward.to_bits());
}

#[test]
fn bad_batches_move_nothing_and_report_the_env() {
    let mut v = vec_env(4, AutoresetMode::NextStep, Parallelism::Serial, 50);
    v.reset(SeedSpec::Hash(9), None, None).unwrap();
    let before = snapshot(v.buffers());
    let e = v.step(&[0, 1, 9, 0]).unwrap_err();
    assert!(matches!(e, EnvError::InEnv { index: 2, .. }), "{e}");
    assert!(matches!(e.root(), EnvError::InvalidAction { .. }));
    assert!(v.step(&[0, 1]).is_err());
    // Type-erased path: out of range, negative, wrong kind, wrong length.
    let d: &mut dyn DynVecEnv = &mut v;
    assert!(d.step_owned(ActionBatch::Discrete(&[0, 0, -1, 0])).is_err());
    assert!(
        d.step_owned(ActionBatch::Continuous {
            data: &[0.0; 4],
            width: 1
        })
        .is_err()
    );
    assert!(
        d.step_owned(ActionBatch::Continuous {
            data: &[f32::NAN; 4],
            width: 1
        })
        .is_err()
    );
    assert!(d.step_owned(ActionBatch::Discrete(&[0, 0, 0])).is_err());
    assert_eq!(
        snapshot(d.buffers()),
        before,
        "a rejected batch wrote the buffers"
    );
    // The env is still usable and matches a twin that never saw the bad batches.
    let mut twin = vec_env(4, AutoresetMode::NextStep, Parallelism::Serial, 50);
    twin.reset(SeedSpec::Hash(9), None, None).unwrap();
    d.step_owned(ActionBatch::Discrete(&[0, 1, 2, 3])).unwrap();
    twin.step(&[0, 1, 2, 3]).unwrap();
    assert_eq!(snapshot(d.buffers()), snapshot(twin.buffers()));
}

#[test]
fn disabled_autoreset_refuses_ended_envs() {
    let mut v = vec_env(2, AutoresetMode::Disabled, Parallelism::Serial, 2);
    v.reset(SeedSpec::Hash(1), None, None).unwrap();
    v.step(&[0, 0]).unwrap();
    v.step(&[0, 0]).unwrap(); // truncated at 2 steps at the latest
    let e = v.step(&[0, 0]).unwrap_err();
    assert!(matches!(e.root(), EnvError::NeedsReset), "{e}");
    v.reset(SeedSpec::Continue, Some(&[true, true]), None)
        .unwrap();
    v.step(&[0, 0]).unwrap();
}

#[test]
fn masked_reset_leaves_other_rows_alone() {
    let mut v = vec_env(3, AutoresetMode::NextStep, Parallelism::Serial, 50);
    v.reset(SeedSpec::Hash(4), None, None).unwrap();
    v.step(&[0, 0, 0]).unwrap();
    let before = v.buffers().clone();
    v.reset(SeedSpec::Hash(5), Some(&[false, true, false]), None)
        .unwrap();
    let after = v.buffers();
    assert_eq!(before.obs[..3], after.obs[..3]);
    assert_eq!(before.obs[6..], after.obs[6..]);
    assert_eq!(before.rewards[0].to_bits(), after.rewards[0].to_bits());
    assert_eq!(
        after.obs[3], 0.0,
        "the masked env restarted with an empty receiving bin"
    );
    assert!(v.reset(SeedSpec::Continue, Some(&[true]), None).is_err());
}

#[test]
fn next_step_ignores_the_action_of_a_resetting_env_and_errors_name_the_first_bad_env() {
    // max_steps = 1: every env ends after one step, so the next call resets all of them.
    let mut v = vec_env(3, AutoresetMode::NextStep, Parallelism::Serial, 1);
    v.reset(SeedSpec::Hash(2), None, None).unwrap();
    v.step(&[0, 1, 2]).unwrap();
    assert!((0..3).all(|i| v.env(i).unwrap().needs_reset()));
    // Out-of-range actions of resetting envs are ignored (their action is not used).
    v.step(&[0, 99, 7]).unwrap();
    assert!(v.buffers().rewards.iter().all(|&r| r == 0.0));
    assert_eq!(&v.buffers().obs[3..6], &[0.0, 10.0, 14.0]);
    // Now no env resets: two bad actions, the first one is reported and nothing moves.
    let before = snapshot(v.buffers());
    let e = v.step(&[0, 9, 8]).unwrap_err();
    assert!(matches!(e, EnvError::InEnv { index: 1, .. }), "{e}");
    assert!(matches!(e.root(), EnvError::InvalidAction { .. }), "{e}");
    assert_eq!(snapshot(v.buffers()), before);
    assert!((0..3).all(|i| !v.env(i).unwrap().needs_reset()));
}

#[test]
fn disabled_autoreset_reports_the_first_of_mixed_errors() {
    let mut v = vec_env(3, AutoresetMode::Disabled, Parallelism::Serial, 1);
    v.reset(SeedSpec::Hash(3), None, None).unwrap();
    v.step(&[0, 0, 0]).unwrap();
    // Env 1 alone is reset: env 0 needs a reset and env 1 gets a bad action.
    v.reset(SeedSpec::Continue, Some(&[false, true, false]), None)
        .unwrap();
    let e = v.step(&[0, 5, 0]).unwrap_err();
    assert!(matches!(e, EnvError::InEnv { index: 0, .. }), "{e}");
    assert!(matches!(e.root(), EnvError::NeedsReset), "{e}");
    v.reset(SeedSpec::Continue, Some(&[true, false, true]), None)
        .unwrap();
    let e = v.step(&[0, 5, 0]).unwrap_err();
    assert!(matches!(e, EnvError::InEnv { index: 1, .. }), "{e}");
    assert!(matches!(e.root(), EnvError::InvalidAction { .. }), "{e}");
    v.step(&[0, 3, 0]).unwrap();
}

#[test]
fn type_erased_steps_equal_typed_steps_in_every_mode() {
    for mode in [
        AutoresetMode::NextStep,
        AutoresetMode::SameStep,
        AutoresetMode::Disabled,
    ] {
        let mut typed = vec_env(5, mode, Parallelism::Serial, 3);
        let mut erased = vec_env(5, mode, Parallelism::Serial, 3);
        typed.reset(SeedSpec::Hash(7), None, None).unwrap();
        erased.reset(SeedSpec::Hash(7), None, None).unwrap();
        for step in 0..20usize {
            let a: Vec<usize> = (0..5).map(|i| (i + step) % 4).collect();
            let ai: Vec<i64> = a.iter().map(|&x| x as i64).collect();
            let r1 = typed.step(&a);
            let d: &mut dyn DynVecEnv = &mut erased;
            let r2 = d.step_owned(ActionBatch::Discrete(&ai));
            assert_eq!(r1.is_ok(), r2.is_ok(), "{mode:?} step {step}");
            assert_eq!(snapshot(typed.buffers()), snapshot(erased.buffers()));
            if mode == AutoresetMode::Disabled {
                let mask: Vec<bool> = (0..5)
                    .map(|i| typed.env(i).unwrap().needs_reset())
                    .collect();
                typed.reset(SeedSpec::Continue, Some(&mask), None).unwrap();
                erased.reset(SeedSpec::Continue, Some(&mask), None).unwrap();
            }
        }
    }
}

fn info_mut<'a>(values: &'a mut [f64], present: &'a mut [bool]) -> Option<InfoMut<'a>> {
    Some(InfoMut { values, present })
}

/// Which optional buffers a caller passes to `step_into`.
#[derive(Clone, Copy, Debug)]
enum Wanted {
    Nothing,
    InfoOnly,
    FinalWithoutInfo,
    Everything,
}

#[test]
fn caller_buffers_without_info_or_final_rows_get_the_same_rows() {
    let n = 6;
    for mode in [
        AutoresetMode::NextStep,
        AutoresetMode::SameStep,
        AutoresetMode::Disabled,
    ] {
        for wanted in [
            Wanted::Nothing,
            Wanted::InfoOnly,
            Wanted::FinalWithoutInfo,
            Wanted::Everything,
        ] {
            let mut owned = vec_env(n, mode, Parallelism::Serial, 3);
            let mut caller = vec_env(n, mode, Parallelism::Serial, 3);
            owned.reset(SeedSpec::Hash(11), None, None).unwrap();
            caller.reset(SeedSpec::Hash(11), None, None).unwrap();
            let mut b = VecBuffers::new(n, 3, 6);
            for step in 0..12usize {
                let a: Vec<usize> = (0..n).map(|i| (i * 3 + step) % 4).collect();
                owned.step(&a).unwrap();
                let VecBuffers {
                    obs,
                    rewards,
                    terminated,
                    truncated,
                    info_values,
                    info_present,
                    final_obs,
                    has_final,
                    final_info_values,
                    final_info_present,
                } = &mut b;
                let with_info = matches!(wanted, Wanted::InfoOnly | Wanted::Everything);
                let out = BatchMut {
                    obs,
                    rewards,
                    terminated,
                    truncated,
                    info: if with_info {
                        info_mut(info_values, info_present)
                    } else {
                        None
                    },
                    final_obs: match wanted {
                        Wanted::Nothing | Wanted::InfoOnly => None,
                        Wanted::FinalWithoutInfo => Some(FinalMut {
                            obs: final_obs,
                            has_final,
                            info: None,
                        }),
                        Wanted::Everything => Some(FinalMut {
                            obs: final_obs,
                            has_final,
                            info: info_mut(final_info_values, final_info_present),
                        }),
                    },
                };
                caller.step_into(&a, out).unwrap();
                let o = owned.buffers();
                let ctx = format!("{mode:?} {wanted:?} step {step}");
                assert_eq!(o.obs, b.obs, "{ctx}");
                assert_eq!(o.rewards, b.rewards, "{ctx}");
                assert_eq!((&o.terminated, &o.truncated), (&b.terminated, &b.truncated));
                if with_info {
                    assert_eq!(
                        (&o.info_values, &o.info_present),
                        (&b.info_values, &b.info_present)
                    );
                }
                if matches!(wanted, Wanted::FinalWithoutInfo | Wanted::Everything) {
                    assert_eq!(o.has_final, b.has_final, "{ctx}");
                    for i in (0..n).filter(|&i| o.has_final[i]) {
                        assert_eq!(o.final_obs[i * 3..i * 3 + 3], b.final_obs[i * 3..i * 3 + 3]);
                        if matches!(wanted, Wanted::Everything) {
                            assert_eq!(
                                o.final_info_values[i * 6..i * 6 + 6],
                                b.final_info_values[i * 6..i * 6 + 6]
                            );
                        }
                    }
                }
                if mode == AutoresetMode::Disabled {
                    let mask: Vec<bool> = (0..n)
                        .map(|i| owned.env(i).unwrap().needs_reset())
                        .collect();
                    owned.reset(SeedSpec::Continue, Some(&mask), None).unwrap();
                    caller.reset(SeedSpec::Continue, Some(&mask), None).unwrap();
                    for i in (0..n).filter(|&i| mask[i]) {
                        b.obs[i * 3..i * 3 + 3]
                            .copy_from_slice(&owned.buffers().obs[i * 3..i * 3 + 3]);
                    }
                }
            }
            if matches!(mode, AutoresetMode::SameStep) {
                assert!(
                    owned.buffers().has_final.iter().any(|&h| h),
                    "no episode ended"
                );
            }
        }
    }
}
