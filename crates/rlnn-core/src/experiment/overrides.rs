//! Settings given beside a config file, each replacing one key: the CLI's flags and the
//! keywords of `rlnn.train`, resolved here once for both.

use std::path::Path;

use super::config::{Algo, ExperimentConfig, Learners, ValidConfig};
use crate::world::Pose2;
use crate::{Error, Result};

/// Values that replace their keys of a config (`None`: keep the config's).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// `map`: a built-in map name, or a path to a map TOML file or a map_server YAML.
    pub map: Option<String>,
    /// `algo`.
    pub algo: Option<Algo>,
    /// `epochs`.
    pub epochs: Option<usize>,
    /// `steps_per_epoch`.
    pub steps_per_epoch: Option<usize>,
    /// `seed`.
    pub seed: Option<u64>,
    /// `checkpoint_every`.
    pub checkpoint_every: Option<usize>,
    /// `env.robots`.
    pub robots: Option<usize>,
    /// `learners`.
    pub learners: Option<Learners>,
    /// `start`: the robot's start pose in place of the map's.
    pub start: Option<Pose2>,
}

impl Overrides {
    /// The keys these overrides set.
    pub fn keys(&self) -> Vec<&'static str> {
        [
            ("map", self.map.is_some()),
            ("algo", self.algo.is_some()),
            ("epochs", self.epochs.is_some()),
            ("steps_per_epoch", self.steps_per_epoch.is_some()),
            ("seed", self.seed.is_some()),
            ("checkpoint_every", self.checkpoint_every.is_some()),
            ("env.robots", self.robots.is_some()),
            ("learners", self.learners.is_some()),
            ("start", self.start.is_some()),
        ]
        .into_iter()
        .filter_map(|(key, set)| set.then_some(key))
        .collect()
    }

    /// `config` with these values over it, validated (once, after all of them are in). An
    /// invalid value of a key set here is named as it was given; one of any other key also names
    /// `source_name`, the file `config` was read from.
    pub fn apply(self, config: ExperimentConfig, source_name: Option<&str>) -> Result<ValidConfig> {
        let given = self.keys();
        let mut c = config;
        replace(&mut c.map, self.map);
        replace(&mut c.algo, self.algo);
        replace(&mut c.epochs, self.epochs);
        replace(&mut c.steps_per_epoch, self.steps_per_epoch);
        replace(&mut c.seed, self.seed);
        replace(&mut c.checkpoint_every, self.checkpoint_every);
        replace(&mut c.env.robots, self.robots);
        replace(&mut c.learners, self.learners);
        if self.start.is_some() {
            c.start = self.start;
        }
        ValidConfig::new(c).map_err(|e| match (&e, source_name) {
            (Error::InvalidConfig { key, .. }, Some(source)) if !given.contains(&key.as_str()) => {
                e.in_source(source)
            }
            _ => e,
        })
    }

    /// The config file at `path` (the defaults without one) with these values over it,
    /// validated as [`Overrides::apply`] does.
    pub fn resolve(self, path: Option<&Path>) -> Result<ValidConfig> {
        match path {
            None => self.apply(ExperimentConfig::default(), None),
            Some(path) => {
                let config = ExperimentConfig::read(path)?;
                self.apply(config, Some(&path.display().to_string()))
            }
        }
    }
}

/// `*slot = value` if there is one.
fn replace<T>(slot: &mut T, value: Option<T>) {
    if let Some(value) = value {
        *slot = value;
    }
}
