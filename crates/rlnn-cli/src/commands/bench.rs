//! `rlnn bench env`: env steps per second under uniformly random actions.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::env::{Action, Env, EnvConfig};
use rlnn_core::world::Map;

use super::{CommandResult, outln};

pub fn env(map_name: &str, steps: u64, json: bool) -> CommandResult {
    if steps == 0 {
        return Err("--steps must be at least 1".into());
    }
    let map = Map::resolve(map_name).map_err(|e| e.to_string())?;
    let mut env = Env::new(&map, &EnvConfig::default()).map_err(|e| e.to_string())?;
    let mut rng = Pcg64::seed_from_u64(0);
    // Draw the actions first so the timing covers only the env.
    let actions: Vec<Action> = (0..steps.min(1 << 20))
        .map(|_| Action::ALL[rng.random_range(0..5)])
        .collect();
    let mut collisions = 0u64;
    let started = Instant::now();
    for i in 0..steps {
        let (_, out) = env.step(actions[(i as usize) % actions.len()]);
        collisions += out.collided as u64;
    }
    let seconds = started.elapsed().as_secs_f64();
    let rate = steps as f64 / seconds;
    if json {
        outln!(
            "{}",
            serde_json::json!({"steps_per_s": rate, "steps": steps, "map": map.name, "seconds": seconds, "collisions": collisions})
        );
    } else {
        outln!(
            "{steps} steps on `{}` in {seconds:.3} s: {rate:.0} steps/s ({collisions} collisions)",
            map.name
        );
    }
    Ok(())
}
