//! Pre-grasp search + evaluation of the scripted close-to-stop-and-lift trial.
//!
//! `cargo run --release -p mogt-envs --example physics_search -- [trials_per_pregrasp] [final_trials]`
//! Prints, per candidate pre-grasp, the mean count lifted; then runs `final_trials` trials of the
//! best one and prints the histogram, mean, share of 4+ and trials/s (one core).

mod common;
use mogt_envs::grasp::PreGrasp;
use mogt_envs::world::{GraspWorld, SceneConfig};

/// The scripted trial, or (env `CLOSE_SEQ=f3|f12`) one finger group closed to stop first.
fn run_close_lift_trial(
    world: &mut GraspWorld,
    pg: &PreGrasp,
    seed: u64,
    max_ticks: u32,
) -> mogt_envs::Result<mogt_envs::grasp::TrialOutcome> {
    let first = match std::env::var("CLOSE_SEQ").as_deref() {
        Ok("f3") => [0.0, 0.0, 1.0],
        Ok("f12") => [1.0, 1.0, 0.0],
        _ => return mogt_envs::grasp::run_close_lift_trial(world, pg, seed, max_ticks),
    };
    let s0 = world.total_steps();
    world.reset(seed)?;
    world.approach(pg, None)?;
    let full = world.config().hand.proximal_speed
        * world.dt()
        * world.config().physics.steps_per_tick as f32;
    let mut stall = 0;
    for _ in 0..max_ticks {
        let r = world.command_flex(first.map(|v| v * full))?;
        stall = if r.stalled { stall + 1 } else { 0 };
        if stall >= 3 {
            break;
        }
    }
    let close = world.close_to_stop(max_ticks)?;
    let lift = world.lift()?;
    Ok(mogt_envs::grasp::TrialOutcome {
        lifted: lift.in_hand,
        spilled: lift.counts.spilled,
        final_joints: close.final_config.to_array(),
        peak_taxel: world.sensors().peak_taxel(),
        steps: world.total_steps() - s0,
    })
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let per: u64 = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(20);
    let fin: u64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(200);
    let cfg = match std::env::var("MOGT_SCENE") {
        Ok(p) => serde_json::from_str(&std::fs::read_to_string(p)?)?,
        Err(_) => SceneConfig::default(),
    };
    let mut cfg = cfg;
    if let Ok(v) = std::env::var("OFF") {
        cfg.hand.distal_offset_deg = v.parse()?;
    }
    if let Ok(v) = std::env::var("BRK") {
        cfg.hand.breakaway_force = v.parse()?;
        cfg.hand.distal_stop_force = v.parse()?;
    }
    if let Ok(v) = std::env::var("FRIC") {
        cfg.hand.friction = v.parse()?;
    }
    if let Ok(v) = std::env::var("PRESS") {
        cfg.motion.press_force = v.parse()?;
    }
    let pair = |v: String| -> anyhow::Result<[f32; 2]> {
        let p: Vec<f32> = v
            .split(',')
            .map(|x| x.trim().parse())
            .collect::<Result<_, _>>()?;
        Ok([p[0], p[1]])
    };
    if let Ok(v) = std::env::var("FP_X") {
        cfg.motion.footprint.row_x = pair(v)?;
    }
    if let Ok(v) = std::env::var("FP_Y") {
        cfg.motion.footprint.row_y = pair(v)?;
    }
    if let Ok(v) = std::env::var("FP_R") {
        cfg.motion.footprint.centre_radius = v.parse()?;
    }
    common::apply_drive_overrides(&mut cfg)?;
    if let Ok(v) = std::env::var("FP_ERR") {
        cfg.motion.footprint.placement_error = v.parse()?;
    }
    if let Ok(v) = std::env::var("CACHE") {
        cfg.pile.cache_size = v.parse()?;
    }
    if let Ok(v) = std::env::var("JIT") {
        cfg.motion.target_jitter = v.parse()?;
    }
    if std::env::var("AIM_DENSEST").is_ok() {
        cfg.motion.aim = mogt_envs::world::AimMode::Densest;
    }
    // World seed (which 32 cached piles): `WSEED`, default 1.
    let wseed: u64 = std::env::var("WSEED").map_or(Ok(1), |v| v.parse())?;
    let mut world = GraspWorld::new(cfg, wseed)?;
    for i in 0..world.config().pile.cache_size {
        world.prepare_pile(i)?;
    }
    let grid: Vec<PreGrasp> = match std::env::var("MOGT_GRID") {
        Ok(s) => s
            .split(';')
            .map(|t| {
                let v: Vec<f64> = t
                    .split(',')
                    .map(|x| x.trim().parse().unwrap_or(0.0))
                    .collect();
                PreGrasp::from_degrees(v[0], v[1], v[2])
            })
            .collect(),
        Err(_) => {
            let mut g = Vec::new();
            for spread in [0.0, 60.0, 90.0] {
                for f in [30.0, 50.0, 70.0] {
                    g.push(PreGrasp::from_degrees(spread, f, f));
                }
            }
            g
        }
    };
    if std::env::var("MOGT_MAP").is_ok() {
        return capture_map(&mut world, &grid[0], fin);
    }
    let mut best = (f64::MIN, grid[0]);
    for pg in &grid {
        let mut sum = 0usize;
        for t in 0..per {
            sum += run_close_lift_trial(&mut world, pg, 1000 + t, 40)?.lifted;
        }
        let mean = sum as f64 / per as f64;
        println!(
            "pregrasp spread {:5.1} f12 {:5.1} f3 {:5.1}: mean lifted {:.2} over {per}",
            pg.spread.to_degrees(),
            pg.f12.to_degrees(),
            pg.f3.to_degrees(),
            mean
        );
        if mean > best.0 {
            best = (mean, *pg);
        }
    }
    let pg = best.1;
    let mut hist = [0usize; 12];
    let mut steps = 0u64;
    let t0 = std::time::Instant::now();
    for t in 0..fin {
        // Evaluation seeds differ from the search seeds.
        let o = run_close_lift_trial(&mut world, &pg, 1_000_000 + t, 40)?;
        hist[o.lifted.min(11)] += 1;
        steps += o.steps;
    }
    let el = t0.elapsed().as_secs_f64();
    let mean: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, c)| (i * c) as f64)
        .sum::<f64>()
        / fin as f64;
    let four: usize = hist[4..].iter().sum();
    println!(
        "best spread {:.1} f12 {:.1} f3 {:.1}: {fin} trials mean lifted {mean:.3}, 4+ {:.1} %, hist {:?}",
        pg.spread.to_degrees(),
        pg.f12.to_degrees(),
        pg.f3.to_degrees(),
        100.0 * four as f64 / fin as f64,
        &hist[..8]
    );
    println!(
        "{:.1} trials/s, {:.1} steps/trial, {:.1} us/step",
        fin as f64 / el,
        steps as f64 / fin as f64,
        el * 1e6 / steps as f64
    );
    Ok(())
}

/// Where, in the hand frame of the approach pose, the held objects lay before the approach: per 1 cm cell
/// (hand x across, y along the F3 -> F1/F2 axis), objects seen and the share of them held.
fn capture_map(world: &mut GraspWorld, pg: &PreGrasp, trials: u64) -> anyhow::Result<()> {
    use rapier3d::math::Vector;
    const NX: usize = 16;
    const NY: usize = 20;
    let mut seen = [[0u32; NX]; NY];
    let mut held = [[0u32; NX]; NY];
    let rim = world.bins().0.height;
    for t in 0..trials {
        world.reset(1_000_000 + t)?;
        // Settled positions (what a camera sees), in the frame of the hand's approach pose.
        let settled = world.object_positions();
        world.approach(pg, None)?;
        let pose = world.hand_pose();
        let before: Vec<Vector> = settled
            .iter()
            .map(|p| pose.inverse_transform_point(Vector::new(p[0], p[1], p[2])))
            .collect();
        world.close_to_stop(40)?;
        world.lift()?;
        let after = world.object_positions();
        for (b, a) in before.iter().zip(&after) {
            let ix = ((b.x + 0.08) / 0.01).floor();
            let iy = ((b.y + 0.10) / 0.01).floor();
            if ix < 0.0 || iy < 0.0 || ix >= NX as f32 || iy >= NY as f32 {
                continue;
            }
            let (ix, iy) = (ix as usize, iy as usize);
            seen[iy][ix] += 1;
            if a[2] > rim {
                held[iy][ix] += 1;
            }
        }
    }
    println!(
        "capture map: rows hand y from -0.10 (F3 side) to +0.10, cols x -0.08..0.08; held% (seen)"
    );
    for iy in 0..NY {
        let mut line = format!("y {:+.2} ", -0.10 + 0.01 * iy as f32);
        for ix in 0..NX {
            let s = seen[iy][ix];
            match (100 * held[iy][ix]).checked_div(s) {
                None => line.push_str("   .   "),
                Some(p) => line.push_str(&format!("{p:3}({:2})", s.min(99))),
            }
        }
        println!("{line}");
    }
    Ok(())
}
