//! `rlnn bench env`: env steps per second under uniformly random actions, for one `Env` stepped
//! in a loop or for `--worlds N` stepped together as one `VecEnv`, at the env settings of any
//! experiment config.

use std::path::Path;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::Real;
use rlnn_core::VecEnv;
use rlnn_core::env::{Action, ActionKind, ActionSpace, Env, EnvConfig};
use rlnn_core::experiment::{ExperimentConfig, Overrides};
use rlnn_core::world::Pose2;

use super::{CommandResult, outln};

/// Distinct actions drawn before timing (reused cyclically), so the timing covers only the env.
const ACTION_POOL: u64 = 1 << 20;

pub fn env(
    config_path: Option<&Path>,
    map: Option<String>,
    start: Option<Pose2>,
    steps: u64,
    worlds: usize,
    json: bool,
) -> CommandResult {
    if steps == 0 {
        return Err("--steps must be at least 1".into());
    }
    if !(1..=VecEnv::MAX_WORLDS).contains(&worlds) {
        return Err(format!("--worlds must be 1 to {}, got {worlds}", VecEnv::MAX_WORLDS).into());
    }
    // Resolved as `rlnn train` resolves its config and --map: validated once, errors naming keys.
    // Continuous actions, which only the learners refuse, are set aside for that and stepped.
    let mut file = match config_path {
        Some(path) => ExperimentConfig::read(path).map_err(|e| e.to_string())?,
        None => ExperimentConfig::default(),
    };
    let actions = std::mem::take(&mut file.env.actions);
    let source = config_path.map(|p| p.display().to_string());
    let experiment = Overrides {
        map,
        start,
        ..Overrides::default()
    }
    .apply(file, source.as_deref())
    .map_err(|e| e.to_string())?;
    let map = experiment.load_map().map_err(|e| e.to_string())?;
    let config = EnvConfig {
        actions,
        ..experiment.env.clone()
    };
    if worlds > 1 && experiment.task.is_goal() {
        return Err(
            "--worlds above 1 steps the wander task only; bench a goal task with --worlds 1".into(),
        );
    }
    // Indices of the discrete actions, or under continuous actions of the paper's patterns
    // (driven as the wheel commands of their speeds).
    let count = match config.actions.kind {
        ActionKind::Discrete => config.actions.discrete_count(),
        ActionKind::Continuous => Action::COUNT,
    };
    let mut rng = Pcg64::seed_from_u64(0);
    let drawn: Vec<usize> = (0..steps.min(ACTION_POOL))
        .map(|_| rng.random_range(0..count))
        .collect();
    let (seconds, steps, collisions) = if worlds == 1 {
        let mut env = Env::with_task(&map, &config, &experiment.task).map_err(|e| e.to_string())?;
        time_single(&mut env, steps, &drawn).map_err(|e| e.to_string())?
    } else {
        let mut vec = VecEnv::new(&map, &config, worlds, 0).map_err(|e| e.to_string())?;
        time_vector(&mut vec, steps, &drawn).map_err(|e| e.to_string())?
    };
    let rate = steps as f64 / seconds;
    if json {
        outln!(
            "{}",
            serde_json::json!({"steps_per_s": rate, "steps": steps, "worlds": worlds, "map": map.name, "config": config_path.map(|p| p.display().to_string()), "rays_per_step": config.sensors.rays_per_step(), "seconds": seconds, "collisions": collisions})
        );
    } else {
        outln!(
            "{steps} steps on `{}` over {worlds} world{} in {seconds:.3} s: {rate:.0} steps/s ({collisions} collisions)",
            map.name,
            if worlds == 1 { "" } else { "s" }
        );
    }
    Ok(())
}

/// Seconds for `steps` steps of one env driving the actions `drawn` (under continuous actions,
/// the paper's patterns of those indices as wheel commands), the steps, and the collisions. A
/// goal task's ended episodes restart, as training restarts them.
fn time_single(env: &mut Env, steps: u64, drawn: &[usize]) -> rlnn_core::Result<(f64, u64, u64)> {
    let commands = continuous_commands(env.actions(), drawn);
    let mut collisions = 0u64;
    let started = Instant::now();
    for i in 0..steps {
        let i = (i as usize) % drawn.len();
        let out = match &commands {
            Some(commands) => env.step_continuous(commands[i])?.1,
            None => env.step_index(drawn[i])?.1,
        };
        collisions += out.collided as u64;
        if out.terminated || out.truncated {
            env.restart_episode();
        }
    }
    Ok((started.elapsed().as_secs_f64(), steps, collisions))
}

/// Under continuous actions, the wheel speeds over `max_wheel_speed` of the paper's pattern of
/// each index: the commands that drive what the discrete pattern drives.
fn continuous_commands(space: &ActionSpace, drawn: &[usize]) -> Option<Vec<[Real; 2]>> {
    (space.kind() == ActionKind::Continuous).then(|| {
        let max = space.max_wheel_speed();
        let wheels = |a: Action| space.paper(a).wheels.map(|w| w / max);
        drawn.iter().map(|&i| wheels(Action::ALL[i])).collect()
    })
}

/// Seconds for `steps` env steps rounded up to whole calls of one step per world, the env
/// steps taken, and the collisions; each world takes the next of the actions `drawn` in turn
/// (as wheel commands under continuous actions, as for one env).
fn time_vector(
    vec: &mut VecEnv,
    steps: u64,
    drawn: &[usize],
) -> rlnn_core::Result<(f64, u64, u64)> {
    let n = vec.len();
    let calls = steps.div_ceil(n as u64);
    let commands = continuous_commands(vec.actions(), drawn);
    let mut collisions = 0u64;
    let mut next = 0usize;
    let started = Instant::now();
    for _ in 0..calls {
        let batch: Vec<usize> = (0..n)
            .map(|_| {
                next = (next + 1) % drawn.len();
                next
            })
            .collect();
        match &commands {
            Some(commands) => {
                let pairs: Vec<[Real; 2]> = batch.iter().map(|&i| commands[i]).collect();
                vec.step_continuous(&pairs, None)?
            }
            None => {
                let indices: Vec<usize> = batch.iter().map(|&i| drawn[i]).collect();
                vec.step_indices(&indices, None)?
            }
        }
        let (outcomes, readings) = vec.gather();
        collisions += outcomes.collided.iter().filter(|&&c| c).count() as u64;
        std::hint::black_box(readings);
    }
    Ok((
        started.elapsed().as_secs_f64(),
        calls * n as u64,
        collisions,
    ))
}
