//! `check_env` (the port of Gymnasium's env checker) over every registered id, and checks that
//! the checker itself catches broken envs.

use mogt_envs::api::{
    ActionRef, BoxSpace, CheckOptions, Discrete, Env, EnvError, EnvMetadata, EnvResult, Info,
    Space, Step, check_dyn_env, check_env,
};
use mogt_envs::registry::{self, registry};

#[test]
fn check_env_passes_for_every_registered_id() {
    assert!(registry().len() >= 1);
    for spec in registry() {
        let cfg = (spec.test_config)();
        // Physics-backed envs get short rollouts (their test configs truncate after few steps).
        let probe = registry::make(spec.id, &cfg).unwrap_or_else(|e| panic!("{}: {e}", spec.id));
        let opts = if probe.dyn_metadata().step_cost_ns > 100_000 {
            CheckOptions {
                rollout_steps: 2,
                episode_step_budget: 8,
                ..CheckOptions::default()
            }
        } else {
            CheckOptions::default()
        };
        drop(probe);
        let rep = check_dyn_env(&|| registry::make(spec.id, &cfg), opts)
            .unwrap_or_else(|e| panic!("{}: {e}", spec.id));
        for must in [
            "spaces",
            "step_before_reset",
            "reset_seed_determinism",
            "step_determinism",
            "fresh_env_determinism",
            "invalid_actions",
            "needs_reset_after_end",
            "truncation_limit",
        ] {
            assert!(
                rep.passed.contains(&must),
                "{}: {must} not passed: {rep:?}",
                spec.id
            );
        }
        assert!(
            rep.skipped.is_empty(),
            "{}: skipped {:?}",
            spec.id,
            rep.skipped
        );
    }
}

#[test]
fn make_rejects_unknown_ids_and_fields() {
    let e = registry::make("mogt/Nope-v0", &serde_json::Value::Null)
        .err()
        .unwrap();
    assert!(matches!(e, EnvError::UnknownEnv { .. }));
    assert!(e.to_string().contains("mogt/TransferModel-v0"), "{e}");
    let e = registry::make(
        "mogt/TransferModel-v0",
        &serde_json::json!({"max_stepz": 3}),
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("max_stepz"), "{e}");
    // A config round-trips through config_json (what pickling uses).
    let env = registry::make(
        "mogt/TransferModel-v0",
        &serde_json::json!({"max_steps": 7}),
    )
    .unwrap();
    let again = registry::make("mogt/TransferModel-v0", &env.dyn_config_json()).unwrap();
    assert_eq!(again.dyn_metadata().max_episode_steps, Some(7));
}

/// A counter env with a configurable defect, to show the checker fails when it should.
#[derive(Clone)]
struct Faulty {
    defect: u8,
    t: u32,
    done: bool,
    calls: u64,
    obs_space: Space,
    act_space: Space,
}

const KEYS: &[&str] = &["t"];

impl Faulty {
    fn new(defect: u8) -> Self {
        Self {
            defect,
            t: 0,
            done: true,
            calls: 0,
            obs_space: Space::Box(BoxSpace::uniform(1, 0.0, 5.0).unwrap()),
            act_space: Space::Discrete(Discrete::new(2).unwrap()),
        }
    }
}

impl Env for Faulty {
    type Obs = [f32; 1];
    type Action = usize;
    fn reset(
        &mut self,
        _seed: Option<u64>,
        options: Option<&serde_json::Value>,
    ) -> EnvResult<([f32; 1], Info)> {
        if options.is_some_and(|o| o.as_object().is_some_and(|m| !m.is_empty())) && self.defect != 4
        {
            return Err(EnvError::InvalidOptions {
                key: "?".into(),
                reason: "none known".into(),
            });
        }
        self.calls += 1;
        self.t = 0;
        self.done = false;
        // Defect 1: reset ignores the seed and depends on a call counter.
        let o = if self.defect == 1 {
            (self.calls % 3) as f32
        } else {
            0.0
        };
        Ok(([o], Info::new(KEYS)))
    }
    fn step(&mut self, a: &usize) -> EnvResult<Step<[f32; 1]>> {
        if self.done && self.defect != 2 {
            return Err(EnvError::NeedsReset);
        }
        self.t += 1 + *a as u32;
        // Defect 3: the observation leaves the space.
        let obs = if self.defect == 3 {
            9.0
        } else {
            self.t.min(5) as f32
        };
        self.done = self.t >= 5;
        let mut info = Info::new(KEYS);
        info.set(0, f64::from(self.t));
        Ok(Step {
            obs: [obs],
            reward: 1.0,
            terminated: self.done,
            truncated: false,
            info,
        })
    }
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }
    fn action_space(&self) -> &Space {
        &self.act_space
    }
    fn check_action(&self, a: &usize) -> EnvResult<()> {
        if *a < 2 {
            Ok(())
        } else {
            Err(EnvError::invalid_action("out of range"))
        }
    }
    fn decode_action(&self, a: ActionRef<'_>) -> EnvResult<usize> {
        let a = a.discrete()?;
        if (0..2).contains(&a) {
            Ok(a as usize)
        } else {
            Err(EnvError::invalid_action("out of range"))
        }
    }
    fn needs_reset(&self) -> bool {
        self.done
    }
    fn info_keys(&self) -> &'static [&'static str] {
        KEYS
    }
    fn metadata(&self) -> EnvMetadata {
        EnvMetadata {
            id: "test/Faulty-v0",
            render_modes: &[],
            max_episode_steps: None,
            step_cost_ns: 5,
        }
    }
    fn config_json(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
}

#[test]
fn checker_accepts_a_correct_env_and_names_each_defect() {
    let rep = check_env(|| Ok(Faulty::new(0)), CheckOptions::default()).unwrap();
    assert!(rep.passed.contains(&"render"));
    let expect = [
        (1, "reset_seed_determinism"),
        (2, "step_before_reset"),
        (3, "step_contract"),
        (4, "reset_options"),
    ];
    for (defect, check) in expect {
        match check_env(move || Ok(Faulty::new(defect)), CheckOptions::default()) {
            Err(EnvError::CheckFailed { check: c, .. }) => assert_eq!(c, check, "defect {defect}"),
            other => panic!("defect {defect}: expected {check} to fail, got {other:?}"),
        }
    }
}
