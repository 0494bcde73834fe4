//! The experiment's one configuration: every setting of a run, defaults in one place,
//! validated once, written back resolved into every run folder.

use std::ops::Deref;
use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::epoch_map::random_map_of_epoch;
use crate::agent::{RlnnConfig, TabularConfig, TemperatureSchedule};
use crate::env::EnvConfig;
use crate::world::{Map, MapGenerator};
use crate::{Error, Result, refuse_if};

/// Which learner a run trains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Algo {
    /// Q-learning with the back-propagation network and replay (the paper's RLNN).
    #[default]
    Rlnn,
    /// Tabular Q-learning on discretised readings (the paper's "normal RL").
    Tabular,
}

impl Algo {
    /// Both, in the order figures list them.
    pub const ALL: [Algo; 2] = [Algo::Rlnn, Algo::Tabular];

    /// The lowercase name used in configs, folders and tables.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Rlnn => "rlnn",
            Algo::Tabular => "tabular",
        }
    }
}

impl FromStr for Algo {
    type Err = Error;

    /// The algo of its config name; any other name is an error naming the key `algo`.
    fn from_str(name: &str) -> Result<Algo> {
        Algo::ALL
            .into_iter()
            .find(|a| a.name() == name)
            .ok_or_else(|| {
                Error::config(
                    "algo",
                    format!("must be \"rlnn\" or \"tabular\", got {name:?}"),
                )
            })
    }
}

/// Who learns in a run of several robots (`env.robots > 1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Learners {
    /// One learner (one Q-network or table, one replay buffer) fed by every robot's
    /// transitions: parameter sharing, the common choice for homogeneous robots.
    #[default]
    Shared,
    /// One learner per robot, each fed by its own robot only.
    Independent,
}

impl Learners {
    /// The lowercase name used in configs.
    pub fn name(self) -> &'static str {
        match self {
            Learners::Shared => "shared",
            Learners::Independent => "independent",
        }
    }
}

fn is_shared(l: &Learners) -> bool {
    *l == Learners::Shared
}

/// Which trajectories a run records (paper Figure 7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectoryConfig {
    /// 1-based epochs whose longest collision-free stretch is kept (Figure 7a: epochs 1 to 13).
    pub longest_of_epochs: Vec<usize>,
    /// 1-based epochs kept whole, every pose and collision (Figure 7b shows the last one).
    pub full_epochs: Vec<usize>,
    /// Also keep the whole last epoch, whatever `epochs` is.
    pub full_last_epoch: bool,
}

impl Default for TrajectoryConfig {
    fn default() -> Self {
        TrajectoryConfig {
            longest_of_epochs: (1..=13).collect(),
            full_epochs: Vec::new(),
            full_last_epoch: true,
        }
    }
}

/// Every setting of one training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// Seed of every random stream of the run (agent, exploration, sensor noise).
    pub seed: u64,
    /// The learner.
    pub algo: Algo,
    /// A built-in map name or a path to a map TOML file.
    pub map: String,
    /// Epochs to train (paper 4.2: 500).
    pub epochs: usize,
    /// Steps per epoch (paper 4.2: "one epoch includes 1000 steps").
    pub steps_per_epoch: usize,
    /// Write a checkpoint every this many epochs (0: only at the end).
    pub checkpoint_every: usize,
    /// Cell size of the coverage grid in metres (0: half the robot's diameter).
    pub coverage_cell: f32,
    /// Boltzmann temperature schedule (paper 3.2), shared by both learners.
    pub exploration: TemperatureSchedule,
    /// The robot, its sensors and rewards.
    pub env: EnvConfig,
    /// The RLNN learner's settings (used when `algo = "rlnn"`).
    pub rlnn: RlnnConfig,
    /// The tabular learner's settings (used when `algo = "tabular"`).
    pub tabular: TabularConfig,
    /// Trajectories to record.
    pub trajectories: TrajectoryConfig,
    /// Train on a freshly generated map every epoch (domain randomisation) instead of `map`;
    /// epoch `e`'s map is `generator` seeded from the run seed and `e`.
    pub random_map_each_epoch: bool,
    /// The generator of those maps.
    pub generator: MapGenerator,
    /// With several robots: one learner for all of them or one each. Left out of the resolved
    /// config at its default.
    #[serde(skip_serializing_if = "is_shared")]
    pub learners: Learners,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        ExperimentConfig {
            seed: 0,
            algo: Algo::Rlnn,
            map: "paper".to_string(),
            epochs: 500,
            steps_per_epoch: 1000,
            checkpoint_every: 50,
            coverage_cell: 0.0,
            exploration: TemperatureSchedule::default(),
            env: EnvConfig::default(),
            rlnn: RlnnConfig::default(),
            tabular: TabularConfig::default(),
            trajectories: TrajectoryConfig::default(),
            random_map_each_epoch: false,
            generator: MapGenerator::default(),
            learners: Learners::default(),
        }
    }
}

impl ExperimentConfig {
    /// Parse a config from TOML text (missing keys take their defaults): the schema only (an
    /// unknown key, a wrong type), the values unchecked; [`ValidConfig::new`] checks them.
    pub fn parse_toml(text: &str, source_name: &str) -> Result<ExperimentConfig> {
        toml::from_str(text).map_err(|e| crate::input::toml_error(&e, source_name))
    }

    /// Read a config file, as [`ExperimentConfig::parse_toml`]: values unchecked.
    pub fn read(path: impl AsRef<Path>) -> Result<ExperimentConfig> {
        let path = path.as_ref();
        let text = crate::input::read_text(path)?;
        ExperimentConfig::parse_toml(&text, &path.display().to_string())
    }

    /// Parse and validate a config from TOML text; errors name `source_name`.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<ValidConfig> {
        ValidConfig::new(ExperimentConfig::parse_toml(text, source_name)?)
            .map_err(|e| e.in_source(source_name))
    }

    /// Read and validate a config file.
    pub fn load(path: impl AsRef<Path>) -> Result<ValidConfig> {
        let path = path.as_ref();
        ValidConfig::new(ExperimentConfig::read(path)?)
            .map_err(|e| e.in_source(&path.display().to_string()))
    }

    /// The default config as TOML with a comment above every key (what `rlnn config` prints).
    /// Keys whose default is "absent" are shown commented out.
    pub fn default_toml_commented() -> String {
        let mut out = String::from(
            "# rlnn experiment config: every key with its default. Missing keys take these values.\n\
             # Paper sections in brackets refer to the RLNN obstacle-avoidance paper.\n",
        );
        let mut table = String::new();
        for line in ExperimentConfig::default().to_toml_string().lines() {
            let trimmed = line.trim();
            if trimmed.is_empty() {
                continue;
            }
            if trimmed.starts_with('[') {
                if table.is_empty() {
                    // The last top-level key is behind: the optional top-level keys go here.
                    for (key, example, doc) in optional_in("") {
                        out.push_str(&format!("# {doc}\n# {key} = {example}\n"));
                    }
                }
                table = trimmed.trim_matches(|c| c == '[' || c == ']').to_string();
                out.push('\n');
                if let Some(doc) = key_doc(&table) {
                    out.push_str(&format!("# {doc}\n"));
                }
                out.push_str(line);
                out.push('\n');
                for (key, example, doc) in optional_in(&table) {
                    let name = key.rsplit_once('.').map_or(*key, |(_, n)| n);
                    out.push_str(&format!("# {doc}\n# {name} = {example}\n"));
                }
                continue;
            }
            if let Some((key, _)) = trimmed.split_once(" = ") {
                let dotted = if table.is_empty() {
                    key.to_string()
                } else {
                    format!("{table}.{key}")
                };
                if let Some(doc) = key_doc(&dotted) {
                    out.push_str(&format!("# {doc}\n"));
                }
            }
            out.push_str(line);
            out.push('\n');
        }
        out
    }

    /// The resolved config as TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("the config always serialises")
    }

    /// Check every value; errors name the dotted key. The root of the config's checks: each
    /// table's `validate(key)` checks its own keys, this adds the checks across tables. Hold the
    /// result as a [`ValidConfig`] ([`ValidConfig::new`] calls this).
    pub fn validate(&self) -> Result<()> {
        refuse_if(self.epochs == 0, "epochs", || "must be at least 1")?;
        refuse_if(
            self.steps_per_epoch == 0,
            "steps_per_epoch",
            || "must be at least 1",
        )?;
        refuse_if(
            !(self.coverage_cell.is_finite() && self.coverage_cell >= 0.0),
            "coverage_cell",
            || format!("must be >= 0 metres, got {}", self.coverage_cell),
        )?;
        self.exploration.validate("exploration")?;
        self.env.validate("env")?;
        self.rlnn.validate("rlnn")?;
        self.tabular.validate("tabular")?;
        refuse_if(
            self.rlnn.network.inputs != self.env.sensors.angles_deg.len(),
            "rlnn.network.inputs",
            || {
                format!(
                    "must equal the number of sensors (env.sensors.angles_deg has {}), got {}",
                    self.env.sensors.angles_deg.len(),
                    self.rlnn.network.inputs
                )
            },
        )?;
        refuse_if(
            self.rlnn.network.outputs != crate::env::Action::COUNT,
            "rlnn.network.outputs",
            || {
                format!(
                    "must be 5, one per action, got {}",
                    self.rlnn.network.outputs
                )
            },
        )?;
        refuse_if(
            self.random_map_each_epoch && self.env.robots > 1,
            "env.robots",
            || {
                format!(
                    "a generated map has one start, so random_map_each_epoch trains one robot, \
                     got {}; train several on a map with `[[starts]]` (rlnn maps: swarm)",
                    self.env.robots
                )
            },
        )?;
        if self.random_map_each_epoch {
            // The generator must be able to build maps for this robot: try the first one.
            self.map_of_epoch(1)?;
        }
        if self.algo == Algo::Tabular {
            self.tabular
                .num_states(self.env.sensors.angles_deg.len(), "tabular")?;
        }
        Ok(())
    }

    /// The map of 1-based `epoch` when `random_map_each_epoch` is on: the generator's map for
    /// this robot, seeded from the run seed and the epoch.
    pub fn map_of_epoch(&self, epoch: usize) -> Result<Map> {
        random_map_of_epoch(&self.generator, self.env.robot.radius(), self.seed, epoch)
    }

    /// The map this config names, loaded and validated for its robot and with a start for
    /// each of `env.robots`.
    pub fn load_map(&self) -> Result<Map> {
        let map = Map::resolve(&self.map)?;
        map.validate(&self.map, self.env.robot.radius())?;
        let starts = map.robot_starts().len();
        refuse_if(self.env.robots > starts, "env.robots", || {
            format!(
                "the map `{}` has {starts} start{}, so it holds at most that many robots, got {}; \
                 list one `[[starts]]` pose per robot in the map (rlnn maps: swarm has 8)",
                self.map,
                if starts == 1 { "" } else { "s" },
                self.env.robots
            )
        })?;
        Ok(map)
    }
}

/// An [`ExperimentConfig`] whose every value passed [`ExperimentConfig::validate`]: what
/// training, resuming and the learners take, so nothing downstream checks the config again.
/// Read it through `Deref`; to change it, take it apart ([`ValidConfig::into_inner`]) and
/// validate the result.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct ValidConfig(ExperimentConfig);

impl ValidConfig {
    /// `config`, if every value is valid; the error names the first key that is not.
    pub fn new(config: ExperimentConfig) -> Result<ValidConfig> {
        config.validate()?;
        Ok(ValidConfig(config))
    }

    /// The plain config, to change or to store.
    pub fn into_inner(self) -> ExperimentConfig {
        self.0
    }
}

impl Default for ValidConfig {
    fn default() -> Self {
        ValidConfig::new(ExperimentConfig::default()).expect("the defaults are valid")
    }
}

impl Deref for ValidConfig {
    type Target = ExperimentConfig;

    fn deref(&self) -> &ExperimentConfig {
        &self.0
    }
}

impl AsRef<ExperimentConfig> for ValidConfig {
    fn as_ref(&self) -> &ExperimentConfig {
        &self.0
    }
}

impl TryFrom<ExperimentConfig> for ValidConfig {
    type Error = Error;

    fn try_from(config: ExperimentConfig) -> Result<ValidConfig> {
        ValidConfig::new(config)
    }
}

/// The keys of [`OPTIONAL_KEYS`] directly in `table` ("" for the top level).
fn optional_in(
    table: &str,
) -> impl Iterator<Item = &'static (&'static str, &'static str, &'static str)> + '_ {
    OPTIONAL_KEYS
        .iter()
        .filter(move |(k, _, _)| k.rsplit_once('.').map_or("", |(t, _)| t) == table)
}

/// Keys that are absent by default, with an example value and their doc (`rlnn config` prints
/// them commented out).
pub const OPTIONAL_KEYS: &[(&str, &str, &str)] = &[
    (
        "tabular.bin_edges",
        "[0.33, 0.66]",
        "Inner bin edges in (0, 1), bins - 1 increasing values (absent: evenly spaced).",
    ),
    (
        "learners",
        "\"independent\"",
        "With several robots: \"shared\" (one learner fed by all, absent: the default) or \"independent\" (one each).",
    ),
    (
        "env.robots",
        "4",
        "Robots in one world, each at its own [[starts]] pose of the map (absent: 1).",
    ),
    (
        "env.reward.right_forward",
        "0.02",
        "For RIGHT FORWARD (absent: env.reward.forward).",
    ),
    (
        "env.reward.left_forward",
        "0.02",
        "For LEFT FORWARD (absent: env.reward.forward).",
    ),
    (
        "env.reward.right_rotation",
        "-0.01",
        "For RIGHT ROTATION (absent: env.reward.rotation).",
    ),
    (
        "env.reward.left_rotation",
        "-0.01",
        "For LEFT ROTATION (absent: env.reward.rotation).",
    ),
];

/// The doc of every key (and table) of the config, by dotted name.
pub fn key_doc(key: &str) -> Option<&'static str> {
    KEY_DOCS.iter().find(|(k, _)| *k == key).map(|(_, d)| *d)
}

/// Docs of every key and table of [`ExperimentConfig`]; a test checks none is missing.
pub const KEY_DOCS: &[(&str, &str)] = &[
    (
        "seed",
        "Seed of every random stream of the run (learner, exploration, sensor noise).",
    ),
    (
        "algo",
        "Learner: \"rlnn\" (network + replay, the paper's RLNN) or \"tabular\" (the paper's normal RL).",
    ),
    (
        "map",
        "A built-in map name (rlnn maps) or a path to a map TOML file.",
    ),
    ("epochs", "Epochs to train [4.2: 500]."),
    (
        "steps_per_epoch",
        "Steps per epoch [4.2: one epoch includes 1000 steps].",
    ),
    (
        "checkpoint_every",
        "Write a checkpoint (and the run's files) every this many epochs; 0: only at the end.",
    ),
    (
        "coverage_cell",
        "Cell size in metres of the coverage grid; 0: half the robot's diameter.",
    ),
    (
        "exploration",
        "Boltzmann exploration [3.2, eq. 3]: T(epoch) = max(floor, initial * decay^epoch).",
    ),
    ("exploration.initial", "Temperature of the first epoch."),
    ("exploration.decay", "Factor applied per epoch, in (0, 1]."),
    ("exploration.floor", "Lowest temperature; 0 ends greedy."),
    ("env", "The simulated robot and its rewards."),
    (
        "env.on_collision",
        "After a collision: \"reset-to-start\" [3.3 step 7], \"stay-in-place\" or \"end-episode\".",
    ),
    ("env.robot", "The robot [4.2]."),
    ("env.robot.diameter", "Body diameter in metres [4.2: 0.5]."),
    (
        "env.robot.wheelbase",
        "Distance between the wheels in metres [4.2: 0.35].",
    ),
    (
        "env.robot.wheel_diameter",
        "Wheel diameter in metres [4.2: 0.2].",
    ),
    (
        "env.robot.step_seconds",
        "Duration of one control step in seconds (wheel speeds are held for it).",
    ),
    (
        "env.robot.wheel_speeds",
        "Wheel angular speeds [left, right] in rad/s per action [4.1, Figure 5b].",
    ),
    (
        "env.robot.wheel_speeds.forward",
        "FORWARD: 5 rad/s on 0.1 m wheels, 5 cm per step.",
    ),
    (
        "env.robot.wheel_speeds.right_forward",
        "RIGHT FORWARD: inner wheel at half speed, 3.75 cm and 4.1 degrees per step.",
    ),
    (
        "env.robot.wheel_speeds.left_forward",
        "LEFT FORWARD: mirror of RIGHT FORWARD.",
    ),
    (
        "env.robot.wheel_speeds.right_rotation",
        "RIGHT ROTATION: turns 8.2 degrees in place per step.",
    ),
    (
        "env.robot.wheel_speeds.left_rotation",
        "LEFT ROTATION: mirror of RIGHT ROTATION.",
    ),
    ("env.sensors", "The IR distance sensors [4.1]."),
    (
        "env.sensors.angles_deg",
        "Sensor bearings in degrees from the heading, counter-clockwise (Khepera layout: six front and sides, two back).",
    ),
    (
        "env.sensors.range",
        "Largest distance a sensor detects from the body's surface, metres [4.2: 0.8].",
    ),
    (
        "env.sensors.response",
        "Distance to reading: \"linear\" (distance / range) or \"inverse-square\" (IR-like intensity). 1 = nothing in range.",
    ),
    (
        "env.sensors.noise_std",
        "Gaussian noise added to each reading (reading units); 0: off.",
    ),
    (
        "env.sensors.beam_rays",
        "Rays per sensor, spread over its cone; the sensor reports the nearest hit (1: an ideal ray).",
    ),
    (
        "env.sensors.beam_width_deg",
        "Full width of each sensor's cone in degrees.",
    ),
    ("env.reward", "Rewards [eq. 5]."),
    (
        "env.reward.forward",
        "For FORWARD, and RIGHT FORWARD and LEFT FORWARD unless set apart [eq. 5: +0.02 for forward action].",
    ),
    (
        "env.reward.rotation",
        "For RIGHT ROTATION and LEFT ROTATION unless set apart [eq. 5: -0.01 for rotation action].",
    ),
    (
        "env.reward.collision",
        "For a collision, instead of the above [eq. 5: -1.00].",
    ),
    ("rlnn", "The RLNN learner [3.1, 3.3]."),
    (
        "rlnn.gamma",
        "Discount factor of eq. 1 and eq. 4, in (0, 1).",
    ),
    (
        "rlnn.replay_capacity",
        "Transitions kept for replay [3.1: we record our experiences and retrain on them].",
    ),
    (
        "rlnn.batch_size",
        "Transitions per update, the newest always included [4.2: weights adjusted after every action].",
    ),
    (
        "rlnn.terminal_on_collision",
        "A collision ends the bootstrap: target = r.",
    ),
    (
        "rlnn.target_sync_every",
        "Copy the network into a frozen target network every this many updates; 0: none, bootstrap from the trained network as the paper does.",
    ),
    (
        "rlnn.learning_starts",
        "Store transitions without training until the buffer holds this many.",
    ),
    (
        "rlnn.double_q",
        "Double Q-learning targets: the trained network picks the next action, the target network values it (needs target_sync_every).",
    ),
    (
        "rlnn.loss",
        "Loss over the TD errors: \"squared\" (the paper's back-propagation) or \"huber\".",
    ),
    (
        "rlnn.huber_delta",
        "Where the Huber loss turns linear (loss = \"huber\").",
    ),
    (
        "rlnn.collision_memory",
        "Collisions kept in a memory of their own that only collisions enter, so they are not forgotten once the robot stops colliding; 0: none (the paper's single buffer).",
    ),
    (
        "rlnn.collision_share",
        "Least share of collisions in every batch, in [0, 1): when the replay buffer holds fewer, the shortfall is drawn from the collision memory; 0: the buffer alone.",
    ),
    (
        "rlnn.network",
        "Layer sizes [4.2: 8 linear inputs, 16 sigmoid hidden, 5 linear outputs].",
    ),
    ("rlnn.network.inputs", "Inputs: one per sensor."),
    ("rlnn.network.hidden", "Sigmoid hidden units."),
    (
        "rlnn.network.outputs",
        "Linear outputs: one Q-value per action.",
    ),
    ("rlnn.optimizer", "Back-propagation optimiser."),
    (
        "rlnn.optimizer.kind",
        "\"sgd\" (the paper's), \"momentum\" or \"adam\".",
    ),
    ("rlnn.optimizer.learning_rate", "Step size."),
    (
        "rlnn.optimizer.momentum",
        "Momentum coefficient (kind = \"momentum\").",
    ),
    ("rlnn.optimizer.beta1", "Adam's first-moment decay."),
    ("rlnn.optimizer.beta2", "Adam's second-moment decay."),
    ("rlnn.optimizer.epsilon", "Adam's denominator offset."),
    (
        "rlnn.optimizer.lr_half_life",
        "Halve the learning rate every this many updates; 0: constant (the paper's).",
    ),
    (
        "rlnn.optimizer.max_grad_norm",
        "Clip each update's gradient to this norm; 0: no clipping (the paper's plain back-propagation).",
    ),
    (
        "tabular",
        "The tabular baseline, the paper's normal RL [eq. 1, Figure 8].",
    ),
    ("tabular.bins", "Bins per reading; states = bins ^ sensors."),
    ("tabular.learning_rate", "Alpha of eq. 1."),
    ("tabular.gamma", "Gamma of eq. 1."),
    (
        "tabular.terminal_on_collision",
        "A collision ends the bootstrap: target = r.",
    ),
    ("trajectories", "Trajectories to record [Figure 7]."),
    (
        "trajectories.longest_of_epochs",
        "Epochs whose longest collision-free stretch is kept [7a: the first 13].",
    ),
    ("trajectories.full_epochs", "Epochs kept whole."),
    (
        "trajectories.full_last_epoch",
        "Keep the whole last epoch too [7b].",
    ),
    (
        "random_map_each_epoch",
        "Train on a freshly generated map every epoch (domain randomisation) instead of `map`.",
    ),
    (
        "generator",
        "The random maps of random_map_each_epoch (the same generator as rlnn map gen).",
    ),
    ("generator.width", "Arena width in metres."),
    ("generator.height", "Arena height in metres."),
    ("generator.obstacles", "Obstacles per map."),
    (
        "generator.min_size",
        "Smallest obstacle size (radius, half extent) in metres.",
    ),
    ("generator.max_size", "Largest obstacle size in metres."),
    (
        "generator.min_gap",
        "Smallest gap between obstacles, walls and the start disc, in metres.",
    ),
    (
        "generator.robot_radius",
        "Robot radius the start is kept clear for (taken from env.robot when training).",
    ),
];
