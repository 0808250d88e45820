//! `check_env`: a Rust port of Gymnasium's `utils/env_checker.py` (plus this crate's stricter
//! contract: `NeedsReset`, typed invalid-action errors that change nothing, bitwise determinism).
//!
//! Checks, in order (each name appears in `CheckReport::passed` or in the error):
//! `spaces`, `step_before_reset`, `reset_obs_in_space`, `reset_seed_determinism`,
//! `reset_seed_none`, `reset_options`, `step_contract`, `step_determinism`,
//! `fresh_env_determinism`, `invalid_actions`, `needs_reset_after_end`, `truncation_limit`,
//! `render`.

use mogt_mdp::seed::rng_from_seed;
use rand::RngCore;

use super::dyn_env::{DynEnv, StepOut};
use super::env::{ActionRef, Env};
use super::error::{EnvError, EnvResult};
use super::space::{Space, SpaceValue};

/// Settings of a check run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CheckOptions {
    /// Root seed of the run.
    pub seed: u64,
    /// Steps of each determinism rollout.
    pub rollout_steps: usize,
    /// Most steps spent driving an episode to its end for the `NeedsReset` check.
    pub episode_step_budget: usize,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            seed: 123,
            rollout_steps: 24,
            episode_step_budget: 400,
        }
    }
}

/// What a successful check run did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CheckReport {
    /// The env id.
    pub id: String,
    /// Names of the checks that passed.
    pub passed: Vec<&'static str>,
    /// Checks that could not run, with the reason (e.g. no episode ended within the budget).
    pub skipped: Vec<(&'static str, String)>,
    /// Total env steps taken.
    pub steps: usize,
}

/// An action drawn from the action space, owned.
#[derive(Clone, Debug)]
enum OwnedAction {
    Discrete(i64),
    Multi(Vec<i64>),
    Cont(Vec<f32>),
}

impl OwnedAction {
    fn as_ref(&self) -> ActionRef<'_> {
        match self {
            OwnedAction::Discrete(a) => ActionRef::Discrete(*a),
            OwnedAction::Multi(v) => ActionRef::MultiDiscrete(v),
            OwnedAction::Cont(v) => ActionRef::Continuous(v),
        }
    }
}

fn to_action(v: SpaceValue) -> Option<OwnedAction> {
    match v {
        SpaceValue::Discrete(a) => Some(OwnedAction::Discrete(a)),
        SpaceValue::MultiDiscrete(a) => Some(OwnedAction::Multi(a)),
        SpaceValue::Box(a) => Some(OwnedAction::Cont(a)),
        _ => None,
    }
}

/// Actions outside `space`, each of which must be rejected.
fn invalid_actions(space: &Space) -> Vec<OwnedAction> {
    match space {
        Space::Discrete(d) => vec![
            OwnedAction::Discrete(d.start() - 1),
            OwnedAction::Discrete(d.start().saturating_add_unsigned(d.n())),
            OwnedAction::Discrete(i64::MAX),
            OwnedAction::Cont(vec![0.0]),
        ],
        Space::MultiDiscrete(m) => {
            let k = m.nvec().len();
            let mut over = vec![0; k];
            over[k - 1] = m.nvec()[k - 1] as i64;
            vec![
                OwnedAction::Multi(over),
                OwnedAction::Multi(vec![-1; k]),
                OwnedAction::Multi(vec![0; k + 1]),
                OwnedAction::Discrete(0),
            ]
        }
        Space::Box(b) => {
            let d = b.size();
            let mut v = vec![
                OwnedAction::Cont(vec![f32::NAN; d]),
                OwnedAction::Cont(vec![0.0; d + 1]),
                OwnedAction::Discrete(0),
            ];
            if let Some(i) = b.high().iter().position(|h| h.is_finite()) {
                let mut x: Vec<f32> = b
                    .low()
                    .iter()
                    .zip(b.high())
                    .map(|(l, h)| if l.is_finite() { *l } else { h.min(0.0) })
                    .collect();
                x[i] = b.high()[i] + 1.0 + b.high()[i].abs();
                v.push(OwnedAction::Cont(x));
            }
            v
        }
        _ => Vec::new(),
    }
}

/// `Ok` when `ok`, else the failure of `check`.
impl CheckReport {
    /// Records `check` as passed when `ok`; otherwise fails it with `detail`.
    fn pass_if(&mut self, ok: bool, check: &'static str, detail: &str) -> EnvResult<()> {
        ensure(ok, &self.id, check, detail)?;
        self.passed.push(check);
        Ok(())
    }
}

fn ensure(ok: bool, id: &str, check: &'static str, detail: &str) -> EnvResult<()> {
    if ok {
        Ok(())
    } else {
        Err(fail(id, check, detail))
    }
}

fn fail(id: &str, check: &'static str, detail: impl Into<String>) -> EnvError {
    EnvError::CheckFailed {
        id: id.to_string(),
        check,
        detail: detail.into(),
    }
}

/// Fails `check` unless `r` is the `NeedsReset` error (a step that must be refused).
fn expect_needs_reset<T: std::fmt::Debug>(
    r: EnvResult<T>,
    id: &str,
    check: &'static str,
) -> EnvResult<()> {
    match r {
        Err(EnvError::NeedsReset) => Ok(()),
        other => Err(fail(
            id,
            check,
            format!("expected NeedsReset, got {other:?}"),
        )),
    }
}

fn bits(x: &[f32]) -> Vec<u32> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// One recorded transition (bitwise comparable).
#[derive(Debug, PartialEq)]
struct Rec {
    obs: Vec<u32>,
    out: Option<StepOut>,
    reward_bits: u64,
}

/// Runs `steps` steps with actions drawn by `act_rng`, resetting (seed None) at episode ends.
fn rollout(env: &mut dyn DynEnv, seed: u64, steps: usize, act_seed: u64) -> EnvResult<Vec<Rec>> {
    let mut obs = vec![0.0; env.obs_dim()];
    let info = env.reset_into(Some(seed), None, &mut obs)?;
    // A reset is recorded as a zero-reward step carrying the reset's info.
    let reset = |obs: &[f32], info| Rec {
        obs: bits(obs),
        out: Some(StepOut {
            reward: 0.0,
            terminated: false,
            truncated: false,
            info,
        }),
        reward_bits: 0,
    };
    let mut recs = vec![reset(&obs, info)];
    let mut rng = rng_from_seed(act_seed);
    let space = env.dyn_action_space().clone();
    for _ in 0..steps {
        let a = to_action(space.sample(&mut rng as &mut dyn RngCore))
            .ok_or_else(|| fail("?", "spaces", "action space cannot be type-erased"))?;
        let out = env.step_into(a.as_ref(), &mut obs)?;
        recs.push(Rec {
            obs: bits(&obs),
            out: Some(out),
            reward_bits: out.reward.to_bits(),
        });
        if out.terminated || out.truncated {
            let info = env.reset_into(None, None, &mut obs)?;
            recs.push(reset(&obs, info));
        }
    }
    Ok(recs)
}

/// Checks a typed env built by `make` (called several times for independent instances).
pub fn check_env<E: Env + 'static>(
    make: impl Fn() -> EnvResult<E>,
    opts: CheckOptions,
) -> EnvResult<CheckReport> {
    check_dyn_env(&|| make().map(|e| Box::new(e) as Box<dyn DynEnv>), opts)
}

/// Checks a type-erased env built by `make` (e.g. `|| registry::make(id, &config)`).
pub fn check_dyn_env(
    make: &dyn Fn() -> EnvResult<Box<dyn DynEnv>>,
    opts: CheckOptions,
) -> EnvResult<CheckReport> {
    let mut env = make()?;
    let meta = env.dyn_metadata();
    let id = meta.id;
    let mut rep = CheckReport {
        id: id.to_string(),
        ..CheckReport::default()
    };
    let d = env.obs_dim();
    let obs_space = env.dyn_observation_space().clone();
    let act_space = env.dyn_action_space().clone();

    // spaces
    if d == 0 || d != obs_space.flat_dim() {
        return Err(fail(id, "spaces", format!("observation dim {d} invalid")));
    }
    ensure(
        matches!(obs_space, Space::Box(_)),
        id,
        "spaces",
        "observation space must be a Box of f32",
    )?;
    let mut rng = rng_from_seed(opts.seed);
    for _ in 0..32 {
        let v = act_space.sample(&mut rng as &mut dyn RngCore);
        ensure(
            act_space.contains(&v) && to_action(v).is_some(),
            id,
            "spaces",
            "action space sample is not a type-erasable member",
        )?;
    }
    rep.pass_if(
        env.dyn_info_keys().len() <= super::env::INFO_CAPACITY,
        "spaces",
        "more info keys than INFO_CAPACITY",
    )?;

    // step_before_reset
    let mut obs = vec![0.0f32; d];
    let a0 = to_action(act_space.sample(&mut rng as &mut dyn RngCore))
        .ok_or_else(|| fail(id, "spaces", "action space cannot be type-erased"))?;
    expect_needs_reset(
        env.step_into(a0.as_ref(), &mut obs),
        id,
        "step_before_reset",
    )?;
    rep.passed.push("step_before_reset");

    // reset_obs_in_space + reset_seed_determinism
    let info1 = env.reset_into(Some(opts.seed), None, &mut obs)?;
    if !obs_space.contains_flat(&obs) {
        return Err(fail(
            id,
            "reset_obs_in_space",
            format!("reset obs {obs:?} not in {obs_space:?}"),
        ));
    }
    rep.pass_if(
        info1.keys() == env.dyn_info_keys(),
        "reset_obs_in_space",
        "info schema differs from info_keys()",
    )?;
    let first = obs.clone();
    let info2 = env.reset_into(Some(opts.seed), None, &mut obs)?;
    rep.pass_if(
        bits(&first) == bits(&obs) && info1 == info2,
        "reset_seed_determinism",
        "reset(seed) twice gave different obs/info",
    )?;
    env.reset_into(None, None, &mut obs)?;
    rep.pass_if(
        obs_space.contains_flat(&obs),
        "reset_seed_none",
        "reset(None) obs not in space",
    )?;
    let empty = serde_json::json!({});
    env.reset_into(Some(opts.seed), Some(&empty), &mut obs)?;
    ensure(
        bits(&first) == bits(&obs),
        id,
        "reset_options",
        "reset with empty options differs from no options",
    )?;
    let bogus = serde_json::json!({"definitely_not_an_option_key": 1});
    ensure(
        env.reset_into(Some(opts.seed), Some(&bogus), &mut obs)
            .is_err(),
        id,
        "reset_options",
        "an unknown reset option key was accepted",
    )?;
    rep.passed.push("reset_options");

    // step_contract + step_determinism + fresh_env_determinism
    let r1 = rollout(env.as_mut(), opts.seed, opts.rollout_steps, opts.seed ^ 1)?;
    let r2 = rollout(env.as_mut(), opts.seed, opts.rollout_steps, opts.seed ^ 1)?;
    rep.steps += 2 * opts.rollout_steps;
    for r in &r1 {
        let o: Vec<f32> = r.obs.iter().map(|b| f32::from_bits(*b)).collect();
        if !obs_space.contains_flat(&o) {
            return Err(fail(
                id,
                "step_contract",
                format!("step obs {o:?} not in the space"),
            ));
        }
        if let Some(out) = r.out {
            ensure(
                out.reward.is_finite(),
                id,
                "step_contract",
                "non-finite reward",
            )?;
            ensure(
                out.info.keys() == env.dyn_info_keys(),
                id,
                "step_contract",
                "info schema differs from info_keys()",
            )?;
        }
    }
    rep.passed.push("step_contract");
    rep.pass_if(
        r1 == r2,
        "step_determinism",
        "same seed and actions gave different steps",
    )?;
    let mut fresh = make()?;
    let r3 = rollout(fresh.as_mut(), opts.seed, opts.rollout_steps, opts.seed ^ 1)?;
    rep.steps += opts.rollout_steps;
    rep.pass_if(
        r1 == r3,
        "fresh_env_determinism",
        "a fresh env with the same seed differs",
    )?;

    // invalid_actions: rejected with InvalidAction, and the env is unchanged (compared with a
    // twin that never saw the bad action).
    let mut twin = make()?;
    let mut obs2 = vec![0.0f32; d];
    env.reset_into(Some(opts.seed), None, &mut obs)?;
    twin.reset_into(Some(opts.seed), None, &mut obs2)?;
    let bad = invalid_actions(&act_space);
    for b in &bad {
        match env.step_into(b.as_ref(), &mut obs) {
            Err(e) if matches!(e.root(), EnvError::InvalidAction { .. }) => {}
            other => {
                return Err(fail(
                    id,
                    "invalid_actions",
                    format!("{b:?} gave {other:?}, expected InvalidAction"),
                ));
            }
        }
    }
    let good = to_action(act_space.sample(&mut rng as &mut dyn RngCore))
        .ok_or_else(|| fail(id, "spaces", "action space cannot be type-erased"))?;
    let s1 = env.step_into(good.as_ref(), &mut obs)?;
    let s2 = twin.step_into(good.as_ref(), &mut obs2)?;
    rep.steps += 2;
    rep.pass_if(
        s1 == s2 && bits(&obs) == bits(&obs2),
        "invalid_actions",
        "a rejected action changed the env",
    )?;

    // needs_reset_after_end + truncation_limit
    env.reset_into(Some(opts.seed.wrapping_add(7)), None, &mut obs)?;
    let mut ended = None;
    for t in 1..=opts.episode_step_budget {
        let a = to_action(act_space.sample(&mut rng as &mut dyn RngCore))
            .ok_or_else(|| fail(id, "spaces", "action space cannot be type-erased"))?;
        let out = env.step_into(a.as_ref(), &mut obs)?;
        rep.steps += 1;
        if out.terminated || out.truncated {
            ended = Some((t, out));
            break;
        }
    }
    match ended {
        Some((t, _)) => {
            ensure(
                env.dyn_needs_reset(),
                id,
                "needs_reset_after_end",
                "needs_reset() is false after the end",
            )?;
            let last = obs.clone();
            expect_needs_reset(
                env.step_into(good.as_ref(), &mut obs),
                id,
                "needs_reset_after_end",
            )?;
            ensure(
                bits(&last) == bits(&obs),
                id,
                "needs_reset_after_end",
                "a refused step wrote the obs buffer",
            )?;
            env.reset_into(None, None, &mut obs)?;
            env.step_into(good.as_ref(), &mut obs)?;
            rep.passed.push("needs_reset_after_end");
            match meta.max_episode_steps {
                Some(m) if t as u64 > m => {
                    return Err(fail(
                        id,
                        "truncation_limit",
                        format!("episode ran {t} > {m} steps"),
                    ));
                }
                _ => rep.passed.push("truncation_limit"),
            }
        }
        None => {
            let why = format!("no episode ended within {} steps", opts.episode_step_budget);
            rep.skipped.push(("needs_reset_after_end", why.clone()));
            rep.skipped.push(("truncation_limit", why));
        }
    }

    // render
    if meta.render_modes.contains(&"rgb_array") {
        let img = env.dyn_render_rgb()?;
        ensure(
            img.height > 0 && img.width > 0 && img.data.len() == img.height * img.width * 3,
            id,
            "render",
            "rgb_array image has inconsistent size",
        )?;
    } else {
        ensure(
            env.dyn_render_rgb().is_err(),
            id,
            "render",
            "renders although rgb_array is not in render_modes",
        )?;
    }

    rep.passed.push("render");
    Ok(rep)
}
