//! Pre-grasp search + evaluation of the scripted close-to-stop-and-lift trial.
//!
//! `cargo run --release -p mogt-envs --example physics_search -- [trials_per_pregrasp] [final_trials]`
//! Prints, per candidate pre-grasp, the mean count lifted; then runs `final_trials` trials of the
//! best one and prints the histogram, mean, share of 4+ and trials/s (one core).
use mogt_envs::world::{GraspWorld, PreGrasp, SceneConfig, run_close_lift_trial};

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
    let mut world = GraspWorld::new(cfg, 1)?;
    for i in 0..world.config().pile.cache_size {
        world.prepare_pile(i)?;
    }
    let grid: Vec<PreGrasp> = match std::env::var("MOGT_GRID") {
        Ok(s) => s
            .split(';')
            .map(|t| {
                let v: Vec<f32> = t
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
