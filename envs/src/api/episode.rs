//! Episode bookkeeping shared by every env: Gymnasium's `OrderEnforcing` (no `step` before
//! `reset` or after the end) and `TimeLimit` (truncation at `max_steps`) as one small `Copy`
//! struct an env embeds, so an env's `step` holds only its dynamics. Zero cost: a counter, a
//! limit and a flag, every method `#[inline]`.

use std::fmt::Debug;

use super::env::{ActionRef, Env, EnvMetadata, Info, RgbImage, Step};
use super::error::{EnvError, EnvResult};
use super::space::Space;

/// The step counter, step limit and done flag of the current episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Episode {
    steps: u32,
    max_steps: u32,
    done: bool,
}

impl Episode {
    /// An episode that truncates after `max_steps` steps; it needs a reset before the first
    /// step.
    #[must_use]
    pub const fn new(max_steps: u32) -> Self {
        Self {
            steps: 0,
            max_steps,
            done: true,
        }
    }

    /// Marks the episode ended before a reset's fallible work, so a failed reset leaves the
    /// env needing another reset.
    #[inline]
    pub fn end(&mut self) {
        self.done = true;
    }

    /// Starts a new episode (after the reset's work succeeded).
    #[inline]
    pub fn begin(&mut self) {
        self.steps = 0;
        self.done = false;
    }

    /// `Err(NeedsReset)` when the episode has ended or never started (`OrderEnforcing`).
    #[inline]
    pub fn ensure_running(&self) -> EnvResult<()> {
        if self.done {
            Err(EnvError::NeedsReset)
        } else {
            Ok(())
        }
    }

    /// Passes a step's result through, ending the episode when it failed: a failure mid-step
    /// leaves the world in an unknown state, so the next call must be a reset.
    #[inline]
    pub fn guard<T>(&mut self, result: EnvResult<T>) -> EnvResult<T> {
        if result.is_err() {
            self.done = true;
        }
        result
    }

    /// Counts a completed step and returns whether it truncated the episode (`TimeLimit`: the
    /// limit was reached without termination). Branch-free, for the vector envs' row loops.
    #[inline(always)]
    pub fn advance(&mut self, terminated: bool) -> bool {
        self.steps += 1;
        let truncated = !terminated & (self.steps >= self.max_steps);
        self.done = terminated | truncated;
        truncated
    }

    /// Steps taken in this episode.
    #[inline]
    #[must_use]
    pub const fn steps(&self) -> u32 {
        self.steps
    }

    /// The step limit.
    #[must_use]
    pub const fn max_steps(&self) -> u32 {
        self.max_steps
    }

    /// Whether `step` would fail with `NeedsReset`.
    #[inline]
    #[must_use]
    pub const fn is_done(&self) -> bool {
        self.done
    }

    /// The env's metadata with this episode's step limit.
    #[must_use]
    pub fn metadata(
        &self,
        id: &'static str,
        render_modes: &'static [&'static str],
        step_cost_ns: u64,
    ) -> EnvMetadata {
        EnvMetadata {
            id,
            render_modes,
            max_episode_steps: Some(u64::from(self.max_steps)),
            step_cost_ns,
        }
    }
}

/// Rejects any reset option, for envs that take none: `None` or `{}` pass, anything else is an
/// `InvalidOptions` naming the first key.
pub fn reject_options(id: &str, options: Option<&serde_json::Value>) -> EnvResult<()> {
    match options {
        None => Ok(()),
        Some(serde_json::Value::Object(m)) => match m.keys().next() {
            None => Ok(()),
            Some(k) => Err(EnvError::InvalidOptions {
                key: k.clone(),
                reason: format!("{id} takes no reset options"),
            }),
        },
        Some(_) => Err(EnvError::InvalidOptions {
            key: String::new(),
            reason: "options must be a JSON object".into(),
        }),
    }
}

/// What the blanket [`Env`] impl of an [`EnvDynamics`] reads: the config, the spaces and the
/// episode state.
#[derive(Debug, Clone)]
pub struct EnvCore<C> {
    /// The config that rebuilds the env.
    pub cfg: C,
    /// The observation space.
    pub obs_space: Space,
    /// The action space.
    pub act_space: Space,
    /// The episode state.
    pub episode: Episode,
}

impl<C> EnvCore<C> {
    /// A core whose episode truncates after `max_steps` steps.
    pub fn new(cfg: C, obs_space: Space, act_space: Space, max_steps: u32) -> Self {
        Self {
            cfg,
            obs_space,
            act_space,
            episode: Episode::new(max_steps),
        }
    }
}

/// An env written as its dynamics alone: the blanket [`Env`] impl adds the episode
/// bookkeeping (reset options, `NeedsReset`, action checks before any state change, ending
/// the episode on a failed step, truncation at the [`Episode`]'s limit, metadata and config).
/// Method names differ from [`Env`]'s so both traits can be in scope.
pub trait EnvDynamics: Send {
    /// The observation.
    type Obs: AsRef<[f32]> + Clone + Debug + Send;
    /// The action.
    type Action: Clone + Debug + Send + Sync;
    /// The config that rebuilds the env (serialised by `config_json`).
    type Config: serde::Serialize;
    /// The versioned id.
    const ENV_ID: &'static str;
    /// The info keys (a fixed schema).
    const INFO_KEYS: &'static [&'static str];
    /// Supported render modes.
    const RENDER_MODES: &'static [&'static str];
    /// Cost hint of one step, ns (see [`EnvMetadata::step_cost_ns`]).
    const STEP_COST_NS: u64;

    /// The config, spaces and episode state.
    fn core(&self) -> &EnvCore<Self::Config>;
    /// The same, mutably.
    fn core_mut(&mut self) -> &mut EnvCore<Self::Config>;
    /// Starts an episode (`seed` as in [`Env::reset`]); fills `info`, returns the observation.
    fn start(&mut self, seed: Option<u64>, info: &mut Info) -> EnvResult<Self::Obs>;
    /// `Ok` iff `action` is in the action space.
    fn validate(&self, action: &Self::Action) -> EnvResult<()>;
    /// Converts a type-erased action (kind, length, range).
    fn decode(&self, action: ActionRef<'_>) -> EnvResult<Self::Action>;
    /// Applies a checked action: returns (reward, terminated) and fills `info`. The episode's
    /// step count is not yet advanced.
    fn advance(&mut self, action: &Self::Action, info: &mut Info) -> EnvResult<(f64, bool)>;
    /// The observation after a step.
    fn observe(&self) -> Self::Obs;
    /// An RGB picture of the state.
    fn draw(&mut self) -> EnvResult<RgbImage> {
        Err(EnvError::RenderUnsupported {
            id: Self::ENV_ID.to_string(),
            mode: "rgb_array".into(),
        })
    }
}

impl<E: EnvDynamics> Env for E {
    type Obs = E::Obs;
    type Action = E::Action;

    fn reset(
        &mut self,
        seed: Option<u64>,
        options: Option<&serde_json::Value>,
    ) -> EnvResult<(Self::Obs, Info)> {
        reject_options(E::ENV_ID, options)?;
        self.core_mut().episode.end();
        let mut info = Info::new(E::INFO_KEYS);
        let obs = self.start(seed, &mut info)?;
        self.core_mut().episode.begin();
        Ok((obs, info))
    }

    #[inline]
    fn step(&mut self, action: &Self::Action) -> EnvResult<Step<Self::Obs>> {
        self.core().episode.ensure_running()?;
        self.validate(action)?;
        let mut info = Info::new(E::INFO_KEYS);
        let result = self.advance(action, &mut info);
        let (reward, terminated) = self.core_mut().episode.guard(result)?;
        let truncated = self.core_mut().episode.advance(terminated);
        Ok(Step {
            obs: self.observe(),
            reward,
            terminated,
            truncated,
            info,
        })
    }

    fn observation_space(&self) -> &Space {
        &self.core().obs_space
    }

    fn action_space(&self) -> &Space {
        &self.core().act_space
    }

    fn check_action(&self, action: &Self::Action) -> EnvResult<()> {
        self.validate(action)
    }

    fn decode_action(&self, action: ActionRef<'_>) -> EnvResult<Self::Action> {
        self.decode(action)
    }

    fn needs_reset(&self) -> bool {
        self.core().episode.is_done()
    }

    fn info_keys(&self) -> &'static [&'static str] {
        E::INFO_KEYS
    }

    fn metadata(&self) -> EnvMetadata {
        self.core()
            .episode
            .metadata(E::ENV_ID, E::RENDER_MODES, E::STEP_COST_NS)
    }

    fn config_json(&self) -> serde_json::Value {
        serde_json::to_value(&self.core().cfg).unwrap_or(serde_json::Value::Null)
    }

    fn render_rgb(&mut self) -> EnvResult<RgbImage> {
        self.draw()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_is_enforced_until_reset() {
        let mut e = Episode::new(3);
        assert!(matches!(e.ensure_running(), Err(EnvError::NeedsReset)));
        e.begin();
        assert!(e.ensure_running().is_ok());
        e.end();
        assert!(e.is_done());
    }

    #[test]
    fn truncates_at_the_limit_unless_terminated() {
        let mut e = Episode::new(2);
        e.begin();
        assert!(!e.advance(false));
        assert!(!e.is_done());
        assert!(e.advance(false));
        assert!(e.is_done() && e.steps() == 2);
        e.begin();
        assert!(!e.advance(true), "termination is not truncation");
        assert!(e.is_done() && e.steps() == 1);
        assert_eq!(e.metadata("x", &[], 1).max_episode_steps, Some(2));
    }

    #[test]
    fn a_failed_step_ends_the_episode() {
        let mut e = Episode::new(5);
        e.begin();
        assert!(e.guard(Ok::<_, EnvError>(1)).is_ok());
        assert!(!e.is_done());
        let r: EnvResult<()> = e.guard(Err(EnvError::invalid_action("x")));
        assert!(r.is_err() && e.is_done());
    }
}
