//! Integration tests of the physics world (docs/physics.md): pile settling, single-sphere lift,
//! taxels, ground-truth counts over 1,000 seeded trials, determinism across threads, exact resets,
//! domains, rendering and input errors, the footprint aim planner and multi-object lifts, and the
//! motor-driven finger variant.

use mogt_envs::Error;
use mogt_envs::grasp::{PreGrasp, run_close_lift_trial};
use mogt_envs::world::{
    AimMode, Domain, FEATURE_LEN, GraspWorld, HandConfig, HandDrive, NUM_TAXELS, Phase, SceneConfig,
};

/// A cheap scene: few objects, few cached piles.
fn small(count: usize) -> SceneConfig {
    let mut c = SceneConfig::default();
    c.pile.count = count;
    c.pile.cache_size = 4;
    c
}

/// A world over `small(count)` with `tweak` applied to the scene.
fn world_with(count: usize, seed: u64, tweak: impl FnOnce(&mut SceneConfig)) -> GraspWorld {
    let mut cfg = small(count);
    tweak(&mut cfg);
    GraspWorld::new(cfg, seed).expect("world")
}

fn best_pregrasp() -> PreGrasp {
    PreGrasp::from_degrees(0.0, 55.0, 75.0)
}

#[test]
fn piles_settle_inside_the_source_bin() {
    let mut w = GraspWorld::new(small(30), 11).expect("world");
    let (src, _) = w.bins();
    for pile in 0..4u64 {
        w.reset(pile).expect("reset");
        let c = w.counts();
        assert_eq!(c.source, 30, "pile {pile}: {c:?}");
        for p in w.object_positions() {
            assert!(
                src.contains_xy(p[0], p[1], 0.0),
                "outside the footprint: {p:?}"
            );
            assert!(
                p[2] > 0.0 && p[2] < src.height,
                "not resting in the bin: {p:?}"
            );
        }
        for (_, b) in w.physics().bodies.iter() {
            if b.is_dynamic() {
                assert!(b.linvel().length() < 0.05, "pile {pile} not settled");
            }
        }
    }
}

#[test]
fn closed_hand_lifts_a_single_sphere() {
    let mut w = world_with(1, 5, |c| {
        c.motion.wall_margin = 0.0;
        c.pile.cache_size = 10;
    });
    let mut lifted = 0;
    for t in 0..10u64 {
        w.reset(t).expect("reset");
        let p = w.object_positions()[0];
        w.approach(&PreGrasp::from_degrees(0.0, 10.0, 10.0), Some([p[0], p[1]]))
            .expect("approach");
        w.close_to_stop(60).expect("close");
        let l = w.lift().expect("lift");
        assert_eq!(l.counts.total(), 1);
        lifted += l.in_hand;
    }
    assert!(
        lifted >= 8,
        "lifted the single sphere in only {lifted}/10 trials"
    );
}

#[test]
fn taxels_zero_without_contact_and_positive_under_contact() {
    let mut w = GraspWorld::new(small(30), 3).expect("world");
    w.reset(0).expect("reset");
    let s = w.sensors();
    assert!(
        s.taxels.iter().all(|v| *v == 0.0),
        "parked hand must read zero"
    );
    assert!(s.strain.iter().all(|v| *v == 0.0));
    let mut seen = false;
    for pile in 0..4u64 {
        w.reset(pile).expect("reset");
        w.approach(&best_pregrasp(), None).expect("approach");
        for _ in 0..30 {
            let r = w.command_flex([0.05; 3]).expect("tick");
            let s = w.sensors();
            assert_eq!(s.taxels.len(), NUM_TAXELS);
            assert!(s.taxels.iter().all(|v| (0.0..=10.0).contains(v)));
            assert!(s.strain.iter().all(|v| (-1.0..=1.0).contains(v)));
            // A pad in contact reads positive somewhere on that pad.
            for k in 0..3 {
                if r.distal_force[k] > 0.5 && s.total_taxel() > 0.0 {
                    seen = true;
                }
            }
            if r.stalled {
                break;
            }
        }
        let f = w.sensors().features();
        assert_eq!(f.len(), FEATURE_LEN);
        assert_eq!(&f[0..7], &w.sensors().pregrasp);
    }
    assert!(seen, "no taxel ever read a contact");
}

#[test]
fn counts_sum_to_n_over_1000_seeded_trials() {
    // Cheap trial: 6 objects, short close, but real physics every step.
    let mut w = world_with(6, 77, |c| {
        c.motion.hold_time = 0.1;
        c.motion.release_time = 0.2;
    });
    let pgs = [
        PreGrasp::from_degrees(0.0, 55.0, 75.0),
        PreGrasp::from_degrees(60.0, 20.0, 20.0),
        PreGrasp::from_degrees(180.0, 40.0, 10.0),
    ];
    let mut lifted_total = 0;
    let mut spills = 0;
    for t in 0..1000u64 {
        let o = run_close_lift_trial(&mut w, &pgs[(t % 3) as usize], t, 12).expect("trial");
        let c = w.counts();
        assert_eq!(c.total(), 6, "trial {t}: {c:?}");
        // Every object is accounted for: a spilled one really is outside both bins and still
        // inside the world (resting on or falling to the ground), never lost.
        let (src, dst) = w.bins();
        let mut outside = 0;
        for p in w.object_positions() {
            assert!(
                p.iter().all(|v| v.is_finite())
                    && p[2] > -0.1
                    && p[0].abs() < 2.0
                    && p[1].abs() < 2.0
            );
            if !src.contains_xy(p[0], p[1], 0.005) && !dst.contains_xy(p[0], p[1], 0.005) {
                outside += 1;
            }
        }
        assert!(c.spilled <= outside, "trial {t}: {c:?}");
        spills += c.spilled;
        assert_eq!(o.lifted, c.hand);
        lifted_total += o.lifted;
        if t % 50 == 0 && o.lifted > 0 {
            let r = w.carry_and_release().expect("release");
            assert_eq!(r.counts.total(), 6);
            spills += r.counts.spilled;
        }
    }
    assert!(lifted_total > 0, "no trial lifted anything");
    // Objects leave the bins only rarely (flung over a wall while lifting near it).
    assert!(spills <= 5, "{spills} objects spilled in 1000 trials");
}

fn trajectory(seed: u64) -> Vec<u64> {
    let mut w = GraspWorld::new(small(30), seed).expect("world");
    let mut hashes = Vec::new();
    for pile in 0..2u64 {
        w.reset(pile).expect("reset");
        w.approach(&best_pregrasp(), None).expect("approach");
        for _ in 0..10 {
            w.command_flex([0.04, 0.05, 0.06]).expect("tick");
            hashes.push(w.state_hash());
        }
        w.lift().expect("lift");
        hashes.push(w.state_hash());
    }
    hashes
}

#[test]
fn same_seed_same_trajectory_also_on_another_thread() {
    let a = trajectory(9);
    let b = trajectory(9);
    assert_eq!(a, b);
    let c = std::thread::spawn(|| trajectory(9)).join().expect("thread");
    assert_eq!(a, c);
    let d = trajectory(10);
    assert_ne!(a, d, "a different seed must give a different trajectory");
}

#[test]
fn reset_restores_the_pile_exactly() {
    let mut w = GraspWorld::new(small(30), 4).expect("world");
    w.reset(1).expect("reset");
    let h0 = w.state_hash();
    let run = |w: &mut GraspWorld| {
        w.reset(1).expect("reset");
        w.approach_pose(&best_pregrasp(), [0.0, 0.0], 0.3)
            .expect("approach");
        w.close_to_stop(20).expect("close");
        w.lift().expect("lift");
        w.state_hash()
    };
    let h1 = run(&mut w);
    w.reset(2).expect("reset");
    let h2 = run(&mut w);
    assert_eq!(h1, h2, "a trial after reset must replay bit for bit");
    w.reset(1).expect("reset");
    assert_eq!(w.state_hash(), h0);
    assert_ne!(h0, h1);
}

#[test]
fn real_domain_is_perturbed_and_seeded() {
    let mut cfg = small(30);
    cfg.domain = Domain::Real;
    let run = |cfg: &SceneConfig| {
        let mut w = GraspWorld::new(cfg.clone(), 8).expect("world");
        w.reset(0).expect("reset");
        w.approach(&best_pregrasp(), None).expect("approach");
        w.close_to_stop(30).expect("close");
        (w.sensors().features(), w.state_hash())
    };
    let (fa, ha) = run(&cfg);
    let (fb, hb) = run(&cfg);
    assert_eq!(ha, hb);
    assert_eq!(fa.map(f32::to_bits), fb.map(f32::to_bits));
    let (fs, hs) = run(&small(30));
    assert_ne!(ha, hs, "Real must differ from Sim");
    // Encoder noise: Real joints differ from the clean configuration.
    assert_ne!(&fa[7..14], &fs[7..14]);
}

#[test]
fn phases_and_inputs_are_checked() {
    let mut w = GraspWorld::new(small(5), 1).expect("world");
    w.reset(0).expect("reset");
    assert_eq!(w.phase(), Phase::Parked);
    assert!(matches!(w.lift(), Err(Error::InvalidPhase(_))));
    assert!(matches!(
        w.command_joints(&HandConfig::default()),
        Err(Error::InvalidPhase(_))
    ));
    let bad = PreGrasp {
        spread: f64::NAN,
        ..PreGrasp::default()
    };
    assert!(matches!(
        w.approach(&bad, None),
        Err(Error::InvalidConfig { .. })
    ));
    w.approach(&best_pregrasp(), None).expect("approach");
    assert!(w.command_flex([f32::INFINITY, 0.0, 0.0]).is_err());
    // Targets beyond the limits are clamped, not rejected.
    let q = HandConfig {
        spread: 0.0,
        proximal: [10.0; 3],
        distal: [10.0; 3],
    };
    w.command_joints(&q).expect("clamped");
    assert!(w.hand_config().within(w.limits()));
    w.reopen().expect("reopen");
    assert_eq!(w.phase(), Phase::InPile);
    let mut cfg = SceneConfig::default();
    cfg.hand.a2 = -1.0;
    let e = GraspWorld::new(cfg, 0).expect_err("bad config");
    assert!(e.to_string().contains("hand.a2"), "{e}");
}

#[test]
fn render_shows_the_scene() {
    let mut w = GraspWorld::new(small(10), 2).expect("world");
    w.reset(0).expect("reset");
    let img = w.render_rgb(64, 48).expect("render");
    assert_eq!(img.len(), 64 * 48 * 3);
    let distinct: std::collections::BTreeSet<[u8; 3]> =
        img.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    assert!(distinct.len() > 10, "image looks blank");
    assert!(w.render_rgb(0, 10).is_err());
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("scene.png");
    w.write_png(&path, 32, 24).expect("png");
    let bytes = std::fs::read(&path).expect("read");
    assert_eq!(&bytes[1..4], b"PNG");
}

/// Objects (settled positions `pts`) inside the configured capture footprint of the hand
/// posed at `pose`, averaged over the 3 x 3 placement offsets, counted through the hand pose
/// itself (independent of the planner's maths).
fn in_footprint(w: &GraspWorld, pose: &rapier3d::math::Pose, pts: &[[f32; 3]]) -> f32 {
    let fp = &w.config().motion.footprint;
    let d = fp.placement_error;
    let rim = w.bins().0.height;
    let mut n = 0;
    for p in pts.iter().filter(|p| p[2] <= rim) {
        let h = pose.inverse_transform_point(rapier3d::math::Vector::new(p[0], p[1], p[2]));
        for ox in [-d, 0.0, d] {
            for oy in [-d, 0.0, d] {
                let (x, y) = (h.x - ox, h.y - oy);
                let centre = x.hypot(y) <= fp.centre_radius;
                let row = (fp.row_x[0]..=fp.row_x[1]).contains(&x)
                    && (fp.row_y[0]..=fp.row_y[1]).contains(&y);
                n += usize::from(centre || row);
            }
        }
    }
    n as f32 / 9.0
}

#[test]
fn footprint_aim_maximises_the_objects_in_the_hand_footprint() {
    let mut cfg = SceneConfig::default();
    cfg.pile.cache_size = 3;
    let mut w = GraspWorld::new(cfg, 5).expect("world");
    let pg = best_pregrasp();
    for pile in 0..3u64 {
        w.reset(pile).expect("reset");
        let pts = w.object_positions();
        let plan = w.plan_footprint_aim();
        assert!(plan.count >= 2.0, "pile {pile}: {plan:?}");
        // Other candidate poses (every object as the centre, 7 odd yaws) never hold more.
        for (i, c) in pts.iter().enumerate() {
            let yaw = 0.37 + 0.9 * i as f32;
            w.reset(pile).expect("reset");
            let r = w.approach_pose(&pg, [c[0], c[1]], yaw).expect("approach");
            if (r.target[0] - c[0]).abs() > 1e-6 || (r.target[1] - c[1]).abs() > 1e-6 {
                continue; // clamped by the wall margin: not a planner candidate
            }
            let n = in_footprint(&w, &w.hand_pose(), &pts);
            assert!(
                n <= plan.count,
                "pile {pile}: object {i} yaw {yaw} has {n} > {plan:?}"
            );
        }
        // The planned pose, posed for real, has exactly the planned count.
        w.reset(pile).expect("reset");
        let [x, y, yaw] = plan.target;
        w.approach_pose(&pg, [x, y], yaw).expect("approach");
        assert_eq!(
            in_footprint(&w, &w.hand_pose(), &pts),
            plan.count,
            "pile {pile}"
        );
    }
}

#[test]
fn footprint_aim_grasps_several_spheres_and_sometimes_four() {
    // Default scene (30 spheres), best pre-grasp: the multi-object criterion in small.
    let mut cfg = SceneConfig::default();
    let run = |cfg: SceneConfig| {
        let mut w = GraspWorld::new(cfg, 1).expect("world");
        let pg = PreGrasp::from_degrees(0.0, 55.0, 85.0);
        (0..64u64)
            .map(|t| {
                run_close_lift_trial(&mut w, &pg, 100 + t, 40)
                    .expect("trial")
                    .lifted
            })
            .collect::<Vec<_>>()
    };
    let planned = run(cfg.clone());
    cfg.motion.aim = AimMode::Densest;
    let densest = run(cfg);
    let mean = |v: &[usize]| v.iter().sum::<usize>() as f64 / v.len() as f64;
    assert!(mean(&planned) >= 2.0, "mean lifted {}", mean(&planned));
    assert!(planned.iter().any(|n| *n >= 4), "no 4+ grasp: {planned:?}");
    assert!(
        mean(&planned) > mean(&densest),
        "footprint {} vs densest {}",
        mean(&planned),
        mean(&densest)
    );
}

#[test]
fn motor_drive_tracks_commands_reads_link_angles_and_is_deterministic() {
    let mut cfg = small(1);
    cfg.hand.drive = HandDrive::Motor;
    let run = |cfg: SceneConfig| {
        let mut w = GraspWorld::new(cfg, 1).expect("world");
        w.reset(0).expect("reset");
        // Approach the bin corner farthest from the single ball: no contact while closing.
        let b = w.object_positions()[0];
        let xy = [-b[0].signum() * 0.1, -b[1].signum() * 0.1];
        let pg = PreGrasp::from_degrees(0.0, 30.0, 30.0);
        w.approach_pose(&pg, xy, 0.0).expect("approach");
        let q0 = w.hand_config();
        for k in 0..3 {
            let target = if k < 2 { pg.f12 } else { pg.f3 } as f32;
            assert!((q0.proximal[k] - target).abs() < 0.1, "{q0:?}");
        }
        let mut commanded = 0.0;
        for _ in 0..12 {
            let r = w.command_flex([0.05; 3]).expect("tick");
            assert!(r.proximal_force.iter().all(|f| *f == 0.0), "{r:?}");
            commanded += 0.05;
        }
        // Let the motors settle on the last set-point, then read the link angles.
        for _ in 0..6 {
            w.command_flex([0.0; 3]).expect("tick");
        }
        let q = w.hand_config();
        for k in 0..3 {
            let start = if k < 2 { pg.f12 } else { pg.f3 } as f32;
            let moved = q.proximal[k] - start;
            assert!(
                (moved - commanded).abs() < 0.1,
                "finger {k}: moved {moved} rad for {commanded} commanded ({q:?})"
            );
            assert!((q.distal[k] - q.proximal[k] / 3.0).abs() < 0.1, "{q:?}");
        }
        w.state_hash()
    };
    let a = run(cfg.clone());
    assert_eq!(a, run(cfg), "motor drive must be deterministic");
}
