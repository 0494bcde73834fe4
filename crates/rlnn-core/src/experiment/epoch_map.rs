//! The maps a run trains on: `map`, or for each epoch one drawn from the run's map stream
//! (`random_map_each_epoch`'s generated maps, `epoch_maps`' listed ones).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use super::config::ExperimentConfig;
use crate::seeding::{MAP_STREAM, stream_seed};
use crate::world::{Map, MapGenerator, generate_map, is_builtin_name};
use crate::{Real, Result, refuse_if};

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

impl ExperimentConfig {
    /// The map of 1-based `epoch` when each epoch trains on its own: with
    /// `random_map_each_epoch`, the generator's map for this robot seeded from the run seed and
    /// the epoch; with `epoch_maps`, the one of them drawn for the epoch.
    pub fn map_of_epoch(&self, epoch: usize) -> Result<Map> {
        match self.epoch_maps.is_empty() {
            true => random_map_of_epoch(&self.generator, self.env.robot.radius(), self.seed, epoch),
            false => self.load_named(self.epoch_map_name(epoch)),
        }
    }

    /// The map this config trains on first, loaded and validated for its robot and with a
    /// start for each of `env.robots`: `map`, or epoch 1's of `epoch_maps`.
    pub fn load_map(&self) -> Result<Map> {
        match self.epoch_maps.is_empty() {
            true => {
                let (map, _) = Map::resolve_starting_at(&self.map, self.start)?;
                self.checked_map(map)
            }
            false => match self.tier_rooms()? {
                // Epoch 1 trains on the easiest tier that lists a room.
                Some(rooms) => {
                    let first = rooms.first().expect("a curriculum lists rooms");
                    self.load_named(self.epoch_room_among(1, rooms.of_tier(first)))
                }
                None => self.map_of_epoch(1),
            },
        }
    }

    /// The `epoch_maps` entry of 1-based `epoch` (the list must not be empty): drawn uniformly
    /// from the run's map stream.
    pub fn epoch_map_name(&self, epoch: usize) -> &str {
        self.epoch_room_among(epoch, &self.epoch_maps)
    }

    /// The room of 1-based `epoch` among `rooms` (not empty): drawn uniformly from the run's
    /// map stream, as [`ExperimentConfig::epoch_map_name`] draws among all of `epoch_maps`.
    pub fn epoch_room_among<'a>(&self, epoch: usize, rooms: &'a [String]) -> &'a str {
        let seed = stream_seed(stream_seed(self.seed, MAP_STREAM), epoch as u64);
        let k = Pcg64::seed_from_u64(seed).random_range(0..rooms.len());
        &rooms[k]
    }

    /// The map named `name`, loaded and checked as [`ExperimentConfig::load_map`] checks its own.
    pub(crate) fn load_named(&self, name: &str) -> Result<Map> {
        let (map, _) = Map::resolve_starting_at(name, None)?;
        self.checked_map_named(map, name)
    }
}

impl ExperimentConfig {
    /// The checks of a config whose epochs each train on a map of their own.
    pub(super) fn check_epoch_maps(&self) -> Result<()> {
        check_epoch_maps(self)?;
        self.check_curriculum()
    }
}

fn check_epoch_maps(c: &ExperimentConfig) -> Result<()> {
    let listed = !c.epoch_maps.is_empty();
    refuse_if(
        c.random_map_each_epoch && listed,
        "epoch_maps",
        || "is set with random_map_each_epoch, which draws generated maps instead: set one of the two",
    )?;
    refuse_if(
        c.random_map_each_epoch && c.task.is_goal() && !c.task.goal.sample,
        "task.goal.sample",
        || {
            "generated maps list no goals, so random_map_each_epoch under a goal task needs \
             task.goal.sample = true"
        },
    )?;
    refuse_if(
        c.random_map_each_epoch && c.env.robots > 1,
        "env.robots",
        || {
            format!(
                "a generated map has one start, so random_map_each_epoch trains one robot, got {}; \
             train several on a map with `[[starts]]` (rlnn maps: swarm)",
                c.env.robots
            )
        },
    )?;
    for (on, key) in [
        (c.random_map_each_epoch, "random_map_each_epoch"),
        (listed, "epoch_maps"),
    ] {
        refuse_if(on && c.start.is_some(), "start", || {
            format!("each map of {key} places its own start, so {key} takes no `start`")
        })?;
    }
    if c.random_map_each_epoch {
        // The generator must be able to build maps for this robot: try the first one.
        c.map_of_epoch(1)?;
    }
    for name in &c.epoch_maps {
        // A file would need pinning, as `map`'s is, for a resume to train on the same maps.
        refuse_if(!is_builtin_name(name), "epoch_maps", || {
            format!(
                "holds `{name}`, which is no built-in map or suite room (rlnn maps, rlnn maps \
                 --suite nav); epoch_maps takes those only"
            )
        })?;
        let map = c.load_named(name)?;
        refuse_if(
            c.task.is_goal() && !c.task.goal.sample && map.goals.is_empty(),
            "epoch_maps",
            || {
                format!(
                    "`{name}` lists no [[goals]] for the goal task: list goals in it, or set \
                     task.goal.sample = true"
                )
            },
        )?;
    }
    Ok(())
}
