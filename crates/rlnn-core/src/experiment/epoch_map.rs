//! The maps of `random_map_each_epoch`: one drawn for each epoch from the run's map stream.

use crate::seeding::{MAP_STREAM, stream_seed};
use crate::world::{Map, MapGenerator, generate_map};
use crate::{Real, Result};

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
