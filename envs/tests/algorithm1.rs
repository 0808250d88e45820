//! Algorithm 1 in physics (`mogt/Transfer-v0`): the stuck episode completes, objects dropped
//! in the carry are counted, and `run_algorithm1` is independent of the thread count.

use mogt_envs::api::Env;
use mogt_envs::envs::algorithm1::run_episode;
use mogt_envs::envs::{EndReason, TransferConfig, TransferEnv, role_policy, run_algorithm1};
use mogt_envs::grasp::GraspTypes;
use mogt_envs::world::AimMode;
use mogt_mdp::seed::substream;

/// The defaults with the acceptance budget of 30 actions, as a user's JSON config gives it.
fn config() -> TransferConfig {
    serde_json::from_value(serde_json::json!({"max_steps": 30})).expect("a valid config")
}

/// Episode 0 of seed 0 with the built-in grasp types and the naive policy by roles: with the
/// ground-truth aim and no retry rule its CPPG-1 failed at one spot of an unchanged pile until
/// the step limit, the case the retry rule exists for (docs/algorithm1.md).
#[test]
fn the_stuck_episode_completes() {
    let policy = role_policy(&GraspTypes::default(), 10).unwrap();
    let mut stuck = config();
    stuck.max_steps = 20;
    let m = &mut stuck.physics.scene.motion;
    m.aim = AimMode::Oracle;
    m.retry.memory = 0;
    m.retry.shake_after = 0;
    m.hold_while_carrying = false;
    let mut env = TransferEnv::new(stuck).unwrap();
    let before = run_episode(&mut env, &policy, 0, substream(0, 0)).unwrap();
    assert!(!before.success, "{before:?}");
    assert!(before.max_repeated_failures > 3, "{before:?}");

    let mut env = TransferEnv::new(config()).unwrap();
    let after = run_episode(&mut env, &policy, 0, substream(0, 0)).unwrap();
    assert!(after.success, "{after:?}");
    assert_eq!(after.reason, EndReason::Target);
    assert_eq!(after.transferred, 10);
    assert!(after.lifts <= 30);
    assert!(after.max_repeated_failures <= 3, "{after:?}");
}

/// With the fingers squeezing on during the carry, spheres fall out of the hand: every step
/// must account for them (lifted = kept + dropped), they land back in the source bin, and
/// the observation's counts always add up to the pile.
#[test]
fn objects_dropped_in_the_carry_are_counted() {
    let mut cfg = config();
    cfg.physics.scene.motion.hold_while_carrying = false;
    let pile = cfg.physics.scene.pile.count as f32;
    let mut env = TransferEnv::new(cfg).unwrap();
    let bepg = env.action_names().position(|n| n == "bepg").unwrap();
    let (mut obs, _) = env.reset(Some(5), None).unwrap();
    let mut dropped = 0.0;
    for _ in 0..12 {
        let st = env.step(&bepg).unwrap();
        let i = |k: &str| st.info.get(k).unwrap();
        if i("overshoot") == 0.0 {
            assert_eq!(i("lifted"), i("kept") + i("dropped"), "{:?}", st.info);
            // Only what arrived is added to the receiving bin.
            assert_eq!(st.obs[0], obs[0] + i("kept") as f32);
        }
        let c = env.world().counts();
        assert_eq!(c.spilled, 0, "strays are returned to the source bin");
        assert_eq!(st.obs[0] + st.obs[2], pile, "{:?}", st.obs);
        assert_eq!(st.obs[2], c.source as f32);
        dropped += i("dropped");
        obs = st.obs;
        if st.done() {
            break;
        }
    }
    assert!(
        dropped > 0.0,
        "no sphere fell out in the carry: the test saw nothing"
    );
}

#[test]
fn run_algorithm1_is_the_same_on_one_and_two_threads() {
    let mut cfg = config();
    cfg.target = 4;
    cfg.physics.scene.pile.count = 12;
    cfg.physics.scene.pile.cache_size = 4;
    let policy = role_policy(&GraspTypes::default(), 4).unwrap();
    let run = |threads| {
        mogt_envs::threads::with_threads(Some(threads), || {
            run_algorithm1(&cfg, &policy, 4, 9).unwrap()
        })
        .unwrap()
    };
    let one = run(1);
    assert_eq!(one.len(), 4);
    assert!(one.iter().all(|r| r.lifts >= 1 && r.robot_time_s > 0.0));
    assert_eq!(one, run(2));
}

#[test]
fn too_few_objects_for_the_target_is_a_config_error() {
    let mut cfg = config();
    cfg.target = 31;
    let e = TransferEnv::new(cfg).unwrap_err();
    assert!(e.to_string().contains("target"), "{e}");
}
