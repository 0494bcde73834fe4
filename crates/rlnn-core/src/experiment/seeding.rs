//! Every random stream of a run, derived from the run seed in one place: the learner's, the
//! env's (sensor noise) and the maps of `random_map_each_epoch`. Depends on the world only, so
//! the config can check its generator and the runner can draw its maps without depending on
//! each other.

use crate::world::{Map, MapGenerator, generate_map};
use crate::{Real, Result};

/// The learner's stream: network initialisation, exploration, replay sampling.
pub const AGENT_STREAM: u64 = 1;
/// The env's stream: sensor noise.
pub const ENV_STREAM: u64 = 2;
/// The stream of the per-epoch maps of `random_map_each_epoch`.
pub const MAP_STREAM: u64 = 3;
// Stream 4 of the env's own seed drives its movers' random walks (`world::movers`).
/// With independent learners, robot `k >= 1`'s learner takes stream `ROBOT_AGENT_STREAM_BASE + k`
/// (robot 0's is [`AGENT_STREAM`], as in a one-robot run).
pub const ROBOT_AGENT_STREAM_BASE: u64 = 1 << 16;

/// The seed of robot `k`'s learner in a run seeded `run_seed`.
pub fn robot_agent_seed(run_seed: u64, k: usize) -> u64 {
    if k == 0 {
        stream_seed(run_seed, AGENT_STREAM)
    } else {
        stream_seed(run_seed, ROBOT_AGENT_STREAM_BASE + k as u64)
    }
}

pub use crate::hash::stream_seed;

/// The map of 1-based `epoch` of a run seeded `run_seed` with `random_map_each_epoch`: `generator`
/// with the start kept clear for a robot of `robot_radius`. Rejection sampling can fail on an
/// unlucky seed when the generator's settings are tight; the next derived seeds are tried then
/// (still deterministic), and only a generator that fails 100 times is an error.
pub fn random_map_of_epoch(
    generator: &MapGenerator,
    robot_radius: Real,
    run_seed: u64,
    epoch: usize,
) -> Result<Map> {
    let generator = MapGenerator {
        robot_radius,
        ..generator.clone()
    };
    let base = stream_seed(stream_seed(run_seed, MAP_STREAM), epoch as u64);
    let mut last = None;
    for attempt in 0..100 {
        match generate_map(&generator, stream_seed(base, attempt)) {
            Ok(map) => return Ok(map),
            Err(e) => last = Some(e),
        }
    }
    Err(last.expect("at least one attempt"))
}
