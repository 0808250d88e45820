//! Prints a trace of one scripted grasp trial (debugging aid).

mod common;
use mogt_envs::grasp::PreGrasp;
use mogt_envs::world::{GraspWorld, SceneConfig};

/// Writes a `size` PNG of the hand from a camera beside and above it, looking at height `look_z`.
fn snapshot(w: &GraspWorld, path: &str, size: (usize, usize), look_z: f32) -> anyhow::Result<()> {
    let hp = w.hand_pose().translation;
    let img = w.render_rgb_from(
        size.0,
        size.1,
        [hp.x + 0.07, hp.y - 0.1, 0.12],
        [hp.x, hp.y, look_z],
    )?;
    mogt_envs::world::render::write_png_image(std::path::Path::new(path), &img, size.0, size.1)?;
    Ok(())
}

/// The heights of the objects whose centre is above `z`.
fn heights_above(w: &GraspWorld, z: f32) -> Vec<f32> {
    w.object_positions()
        .iter()
        .map(|p| p[2])
        .filter(|h| *h > z)
        .collect()
}

fn main() -> anyhow::Result<()> {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap_or(0.0))
        .collect();
    let pg = PreGrasp::from_degrees(
        *a.first().unwrap_or(&0.0),
        *a.get(1).unwrap_or(&50.0),
        *a.get(2).unwrap_or(&50.0),
    );
    let seed = *a.get(3).unwrap_or(&0.0) as u64;
    let mut cfg: SceneConfig = match std::env::var("MOGT_SCENE") {
        Ok(p) => serde_json::from_str(&std::fs::read_to_string(p)?)?,
        Err(_) => SceneConfig::default(),
    };
    if let Ok(n) = std::env::var("N") {
        cfg.pile.count = n.parse()?;
    }
    common::apply_drive_overrides(&mut cfg)?;
    if let Ok(n) = std::env::var("CACHE") {
        cfg.pile.cache_size = n.parse()?;
    }
    let ws: u64 = std::env::var("WSEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let mut w = GraspWorld::new(cfg, ws)?;
    w.reset(seed)?;
    let zs: Vec<f32> = w.object_positions().iter().map(|p| p[2]).collect();
    println!(
        "pile z min {:.3} max {:.3}, counts {:?}",
        zs.iter().cloned().fold(9.0, f32::min),
        zs.iter().cloned().fold(0.0, f32::max),
        w.counts()
    );
    let target = if std::env::var("ON_OBJ").is_ok() {
        let p = w.object_positions()[0];
        Some([p[0], p[1]])
    } else {
        None
    };
    let r = w.approach(&pg, target)?;
    println!("approach {r:?} hand {:?}", w.hand_pose().translation);
    w.write_png(std::path::Path::new("/tmp/dbg_approach.png"), 480, 360)?;
    for t in 0..40 {
        let full = w.config().hand.proximal_speed * w.dt() * 4.0;
        let r = w.command_flex([full; 3])?;
        let q = w.hand_config();
        println!(
            "tick {t:2} p {:?} d {:?} broke {:?} fp {:?} fd {:?} palm {:.2} taxsum {:.2}",
            q.proximal.map(|v| v.to_degrees().round()),
            q.distal.map(|v| v.to_degrees().round()),
            r.broke_away,
            r.proximal_force.map(|v| (v * 100.0).round() / 100.0),
            r.distal_force.map(|v| (v * 100.0).round() / 100.0),
            r.palm_force,
            w.sensors().total_taxel()
        );
        if t < 3 || std::env::var("ALLC").is_ok() {
            for c in w.hand_contacts() {
                println!("     {c:?}");
            }
        }
        if t % 4 == 0 {
            snapshot(&w, &format!("/tmp/dbg_t{t}.png"), (320, 240), 0.03)?;
            println!("   palm z {:.3}", w.hand_pose().translation.z);
        }
        if r.stalled {
            break;
        }
    }
    snapshot(&w, "/tmp/dbg_closed.png", (480, 360), 0.04)?;
    let up = heights_above(&w, 0.025);
    println!("after close: objects off the floor: {up:?}");
    let l = w.lift()?;
    w.write_png(std::path::Path::new("/tmp/dbg_lifted.png"), 480, 360)?;
    println!("lift {l:?} hand {:?}", w.hand_pose().translation);
    let hz = heights_above(&w, 0.05);
    println!("objects above 5cm: {hz:?}");
    Ok(())
}
