//! Physics-backed envs: thread count changes no bit of a vector rollout, bad actions are typed
//! errors that leave the env usable, and the transfer env's counts stay consistent. Short: small
//! piles, few steps.

use mogt_envs::VecEnvConfig;
use mogt_envs::api::{ActionRef, Env, EnvError};
use mogt_envs::envs::{GraspEnv, LiftEnv, TransferEnv};
use mogt_envs::registry::{self, RegisteredEnv};
use mogt_envs::vec_env::{ActionBatch, Parallelism, SeedSpec};

fn rollout(id: &str, threads: usize, actions: ActionBatch<'_>, steps: usize) -> Vec<u64> {
    let cfg = (registry::spec(id).unwrap().test_config)();
    let vc = VecEnvConfig {
        parallelism: Parallelism::Parallel,
        grain_ns: 1,
        ..VecEnvConfig::default()
    };
    mogt_envs::threads::with_threads(Some(threads), || {
        let mut v = registry::make_vec(id, &cfg, 2, &vc).unwrap();
        v.reset_owned(SeedSpec::Offset(11), None, None).unwrap();
        let mut bits = Vec::new();
        for _ in 0..steps {
            v.step_owned(actions).unwrap();
            let b = v.buffers();
            bits.extend(b.obs.iter().map(|x| u64::from(x.to_bits())));
            bits.extend(b.rewards.iter().map(|x| x.to_bits()));
            bits.extend(
                b.terminated
                    .iter()
                    .chain(&b.truncated)
                    .map(|&x| u64::from(x)),
            );
            bits.extend(b.info_values.iter().map(|x| x.to_bits()));
        }
        bits
    })
    .unwrap()
}

#[test]
fn physics_vec_envs_do_not_depend_on_thread_count() {
    let cases: [(&str, ActionBatch<'_>, usize); 3] = [
        (TransferEnv::ID, ActionBatch::Discrete(&[1, 3]), 2),
        (LiftEnv::ID, ActionBatch::Discrete(&[0, 0]), 4),
        (
            GraspEnv::ID,
            ActionBatch::Continuous {
                data: &[0.0, 0.2, 0.0, 0.0, 0.0, 0.9, 0.0, 0.0],
                width: 4,
            },
            4,
        ),
    ];
    for (id, actions, steps) in cases {
        let one = rollout(id, 1, actions, steps);
        let two = rollout(id, 2, actions, steps);
        assert_eq!(one, two, "{id}: 1 vs 2 threads");
        assert!(one.iter().any(|&b| b != 0), "{id}: nothing recorded");
    }
}

#[test]
fn bad_actions_are_errors_and_the_env_stays_usable() {
    let mut g = GraspEnv::from_config(&GraspEnv::test_config()).unwrap();
    g.reset(Some(1), None).unwrap();
    assert!(matches!(
        g.step(&[f32::NAN, 0.0, 0.0, 0.0]),
        Err(EnvError::InvalidAction { .. })
    ));
    assert!(matches!(
        g.step(&[2.0, 0.0, 0.0, 0.0]),
        Err(EnvError::InvalidAction { .. })
    ));
    assert!(g.decode_action(ActionRef::Continuous(&[0.0; 3])).is_err());
    assert!(g.decode_action(ActionRef::Discrete(0)).is_err());
    g.step(&[0.0, 0.0, 0.0, 0.0]).unwrap();

    let mut l = LiftEnv::from_config(&LiftEnv::test_config()).unwrap();
    assert!(matches!(l.step(&0), Err(EnvError::NeedsReset)));
    l.reset(Some(1), None).unwrap();
    assert!(matches!(l.step(&3), Err(EnvError::InvalidAction { .. })));
    l.step(&0).unwrap();
}

#[test]
fn transfer_counts_stay_consistent() {
    let mut env = TransferEnv::from_config(&TransferEnv::test_config()).unwrap();
    let pile = TransferEnv::test_config().physics.scene.pile.count as f32;
    let (obs, _) = env.reset(Some(3), None).unwrap();
    assert_eq!(obs, [0.0, 2.0, pile]);
    let s = env.step(&3).unwrap();
    let (lifted, kept) = (s.info.get("lifted").unwrap(), s.info.get("kept").unwrap());
    assert!(kept <= lifted, "kept {kept} > lifted {lifted}");
    assert_eq!(f64::from(s.obs[0]), kept.min(2.0));
    assert!(s.obs[0] + s.obs[2] <= pile);
    let c = env.world().counts();
    assert_eq!(c.total(), pile as usize);
    assert_eq!(s.info.get("lifts"), Some(1.0));
    let img = env.render_rgb().unwrap();
    assert_eq!(img.data.len(), img.width * img.height * 3);
    assert!(img.data.iter().any(|&p| p != img.data[0]), "a blank image");
}
