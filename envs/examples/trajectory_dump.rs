//! Prints seeded trajectories of every registered env as exact bit patterns, one line per step,
//! so two builds can be diffed for bit-identical behaviour (refactors must not change dynamics):
//! `cargo run --release -p mogt-envs --example trajectory_dump > before.txt`.
//! Actions are drawn from each env's action space with a fixed xoshiro stream.

use mogt_envs::api::{ActionRef, SpaceValue};
use mogt_envs::registry;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn bits(v: &[f32]) -> String {
    v.iter()
        .map(|x| format!("{:08x}", x.to_bits()))
        .collect::<Vec<_>>()
        .join("")
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(1).map_or(Ok(12), |s| s.parse())?;
    for spec in registry::registry() {
        for (cfg_name, cfg) in [
            ("test", (spec.test_config)()),
            ("default", (spec.default_config)()),
        ] {
            for seed in 0..2u64 {
                let mut env = registry::make(spec.id, &cfg)?;
                let mut obs = vec![0f32; env.obs_dim()];
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5eed);
                let info = env.reset_into(Some(seed), None, &mut obs)?;
                println!(
                    "{} {cfg_name} seed={seed} reset obs={} info={:?}",
                    spec.id,
                    bits(&obs),
                    info.iter()
                        .map(|(k, v)| format!("{k}={:016x}", v.to_bits()))
                        .collect::<Vec<_>>()
                );
                for t in 0..steps {
                    let a = env.dyn_action_space().sample(&mut rng);
                    let r = match &a {
                        SpaceValue::Discrete(d) => {
                            env.step_into(ActionRef::Discrete(*d), &mut obs)?
                        }
                        SpaceValue::MultiDiscrete(v) => {
                            env.step_into(ActionRef::MultiDiscrete(v), &mut obs)?
                        }
                        SpaceValue::Box(v) => env.step_into(ActionRef::Continuous(v), &mut obs)?,
                        other => anyhow::bail!("unsupported action {other:?}"),
                    };
                    println!(
                        "  t={t} a={a:?} r={:016x} term={} trunc={} obs={} info={:?}",
                        r.reward.to_bits(),
                        r.terminated,
                        r.truncated,
                        bits(&obs),
                        r.info
                            .iter()
                            .map(|(k, v)| format!("{k}={:016x}", v.to_bits()))
                            .collect::<Vec<_>>()
                    );
                    if r.terminated || r.truncated {
                        break;
                    }
                }
            }
        }
    }
    Ok(())
}
