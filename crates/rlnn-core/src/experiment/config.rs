//! The experiment's one configuration: every setting of a run, defaults in one place,
//! validated once, written back resolved into every run folder.

use std::ops::Deref;
use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::coverage::CoverageGrid;
use crate::agent::{MAX_TABULAR_STATES, RlnnConfig, TabularConfig, TemperatureSchedule};
use crate::env::{ActionKind, EnvConfig};
use crate::sensors::SensorKind;
use crate::task::{Curriculum, TaskConfig, TiersConfig};
use crate::world::{Map, MapGenerator, Pose2};
use crate::{Error, KeyDocs, Result, refuse_if};

/// Which learner a run trains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize, KeyDocs)]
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize, KeyDocs)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectoryConfig {
    /// Epochs whose longest collision-free stretch is kept [7a: the first 13].
    ///
    /// 1-based.
    pub longest_of_epochs: Vec<usize>,
    /// Epochs kept whole.
    ///
    /// 1-based; every pose and collision (Figure 7b shows the last one).
    pub full_epochs: Vec<usize>,
    /// Keep the whole last epoch too [7b].
    ///
    /// Whatever `epochs` is.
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// Seed of every random stream of the run (learner, exploration, sensor noise).
    pub seed: u64,
    /// Learner: "rlnn" (network + replay, the paper's RLNN) or "tabular" (the paper's normal RL).
    pub algo: Algo,
    /// A built-in map name (rlnn maps), a path to a map TOML file, or a path to a ROS
    /// map_server YAML (.yaml, .yml) beside its image.
    pub map: String,
    /// Epochs to train [4.2: 500].
    pub epochs: usize,
    /// Steps per epoch [4.2: one epoch includes 1000 steps].
    pub steps_per_epoch: usize,
    /// Write a checkpoint (and the run's files) every this many epochs; 0: only at the end.
    pub checkpoint_every: usize,
    /// Cell size in metres of the coverage grid; 0: half the robot's diameter.
    pub coverage_cell: f32,
    /// Boltzmann exploration [3.2, eq. 3]: T(epoch) = max(floor, initial * decay^epoch).
    ///
    /// Shared by both learners.
    pub exploration: TemperatureSchedule,
    /// The simulated robot and its rewards.
    pub env: EnvConfig,
    /// The RLNN learner [3.1, 3.3].
    ///
    /// Used when `algo = "rlnn"`.
    #[serde(default = "RlnnConfig::following_observation")]
    pub rlnn: RlnnConfig,
    /// The tabular baseline, the paper's normal RL [eq. 1, Figure 8].
    ///
    /// Used when `algo = "tabular"`.
    pub tabular: TabularConfig,
    /// Trajectories to record [Figure 7].
    pub trajectories: TrajectoryConfig,
    /// Train on a freshly generated map every epoch (domain randomisation) instead of `map`.
    ///
    /// Epoch `e`'s map is `generator` seeded from the run seed and `e`.
    pub random_map_each_epoch: bool,
    /// Train each epoch on one of these maps (built-in names, suite rooms) instead of `map`.
    ///
    /// Epoch `e`'s is drawn uniformly from the run seed and `e`; empty: `map` every epoch.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub epoch_maps: Vec<String>,
    /// The random maps of random_map_each_epoch (the same generator as rlnn map gen).
    pub generator: MapGenerator,
    /// With several robots: "shared" (one learner fed by all, absent: the default) or "independent"
    /// (one each).
    ///
    /// Left out of the resolved config at its default.
    #[serde(skip_serializing_if = "is_shared")]
    pub learners: Learners,
    /// The robot's start pose `{ x, y, theta }` in place of the map's; absent: the map's, or for
    /// a map_server YAML (which has none) the centre of its most open free cell, heading 0.
    ///
    /// Left out of the resolved config when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<Pose2>,
    /// The task: the paper's wander (the default) or point-goal navigation.
    ///
    /// Left out of the resolved config at its defaults, so a wander run's files read as before
    /// tasks existed.
    #[serde(skip_serializing_if = "TaskConfig::is_default")]
    pub task: TaskConfig,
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
            epoch_maps: Vec::new(),
            generator: MapGenerator::default(),
            learners: Learners::default(),
            start: None,
            task: TaskConfig::default(),
        }
    }
}

impl ExperimentConfig {
    /// Parse a config from TOML text (missing keys take their defaults): the schema only (an
    /// unknown key, a wrong type), the values unchecked; [`ValidConfig::new`] checks them.
    pub fn parse_toml(text: &str, source_name: &str) -> Result<ExperimentConfig> {
        let mut config: ExperimentConfig =
            toml::from_str(text).map_err(|e| crate::input::toml_error(&e, source_name))?;
        config
            .task
            .resolve_on_collision(&mut config.env, sets_on_collision(text));
        Ok(config)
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
        // The task table is left out of a default config's TOML; printed here, after the rest.
        let text = default_toml_with_every_table() + &task_table_toml();
        for line in text.lines() {
            let trimmed = line.trim();
            if trimmed.is_empty() {
                continue;
            }
            if trimmed.starts_with('[') {
                if table.is_empty() {
                    // The last top-level key is behind: the optional top-level keys go here.
                    for (key, example) in optional_in("") {
                        push_optional(&mut out, key, key, example);
                    }
                }
                table = trimmed.trim_matches(|c| c == '[' || c == ']').to_string();
                for (optional, _) in OPTIONAL_TABLES.iter().filter(|(_, next)| *next == table) {
                    out.push('\n');
                    if let Some(doc) = key_doc(optional) {
                        out.push_str(&format!("# {doc}\n"));
                    }
                    out.push_str(&format!("[{optional}]\n"));
                    for (key, example) in optional_in(optional) {
                        let name = key.rsplit_once('.').map_or(*key, |(_, n)| n);
                        push_optional(&mut out, key, name, example);
                    }
                }
                out.push('\n');
                if let Some(doc) = key_doc(&table) {
                    out.push_str(&format!("# {doc}\n"));
                }
                out.push_str(line);
                out.push('\n');
                for (key, example) in optional_in(&table) {
                    let name = key.rsplit_once('.').map_or(*key, |(_, n)| n);
                    push_optional(&mut out, key, name, example);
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
        self.resolved_rlnn().validate("rlnn")?;
        self.tabular.validate("tabular")?;
        self.task.validate("task")?;
        self.check_inputs()?;
        self.refuse_continuous_actions()?;
        let actions = self.env.actions.discrete_count();
        refuse_if(
            self.rlnn.network.outputs != actions,
            "rlnn.network.outputs",
            || {
                let of = if self.env.actions.list.is_empty() {
                    "the paper's five patterns"
                } else {
                    "env.actions.list's actions"
                };
                format!(
                    "must be {actions}, one per action ({of}), got {}",
                    self.rlnn.network.outputs
                )
            },
        )?;
        self.check_epoch_maps()?;
        if self.algo == Algo::Tabular {
            let sensors = &self.env.sensors;
            let entries = self.observation_len();
            if !self.env.observation.is_default() {
                refuse_tabular_states(
                    self.tabular.bins,
                    entries,
                    "env.observation",
                    "observation entries (env.observation stacks readings)",
                    "a shorter history",
                )?;
            } else if sensors.kind == SensorKind::Lidar {
                refuse_tabular_states(
                    self.tabular.bins,
                    entries,
                    "env.sensors.beams",
                    "LiDAR beams",
                    "fewer beams",
                )?;
            }
            // A goal task's three entries are binned like readings (sine and cosine below 0
            // land in the first bin).
            self.tabular.num_states(entries, "tabular")?;
        }
        Ok(())
    }

    /// The observation's length: the env's readings ([`EnvConfig::observation_len`]), then a
    /// goal task's goal entries.
    pub fn observation_len(&self) -> usize {
        self.env.observation_len_with(&self.task)
    }

    /// The RLNN's input count: `rlnn.network.inputs`, or at 0 (the key absent) the
    /// observation's length.
    pub fn network_inputs(&self) -> usize {
        match self.rlnn.network.inputs {
            0 => self.observation_len(),
            n => n,
        }
    }

    /// Set an absent `rlnn.network.inputs` (0) to the observation's length, as the config is
    /// written back.
    pub fn resolve_inputs(&mut self) {
        self.rlnn.network.inputs = self.network_inputs();
    }

    /// `rlnn` with its input count resolved ([`Self::network_inputs`]).
    fn resolved_rlnn(&self) -> RlnnConfig {
        let mut rlnn = self.rlnn.clone();
        rlnn.network.inputs = self.network_inputs();
        rlnn
    }

    /// An `rlnn.network.inputs` set to something other than the observation's length, refused.
    fn check_inputs(&self) -> Result<()> {
        let (inputs, len) = (self.network_inputs(), self.observation_len());
        let sensors = &self.env.sensors;
        let readings = match sensors.kind {
            SensorKind::Ir => format!(
                "env.sensors.angles_deg has {} sensors",
                sensors.angles_deg.len()
            ),
            SensorKind::Lidar => format!("env.sensors.beams is {}", sensors.beams),
        };
        let stacked = if self.env.observation.is_default() {
            String::new()
        } else {
            format!(
                ", stacked {} deep{}",
                self.env.observation.history,
                if self.env.observation.deltas {
                    " with their deltas"
                } else {
                    ""
                }
            )
        };
        let goal = match self.task.observation_entries() {
            0 => String::new(),
            n => format!(", then the goal task's {n} goal entries"),
        };
        let goal = match self.env.last_action_entries() {
            0 => goal,
            n => format!("{goal}, then the last action's {n} entries"),
        };
        refuse_if(inputs != len, "rlnn.network.inputs", || {
            format!(
                "must equal the observation's length, {len} ({readings}{stacked}{goal}), got {inputs}; \
                 leave it out to follow the observation"
            )
        })
    }

    /// The in-process learners score each of a discrete set of actions: continuous actions are
    /// refused, naming the key, before a run writes anything.
    fn refuse_continuous_actions(&self) -> Result<()> {
        refuse_if(
            self.env.actions.kind == ActionKind::Continuous,
            "env.actions.kind",
            || {
                "is \"continuous\", but rlnn's learners (RLNN and tabular Q-learning) choose among \
                 discrete actions; train continuous actions with an outside learner (rlnn.envs, \
                 rlnn.VecEnv), or use kind = \"discrete\""
            },
        )
    }

    /// `map`, the one this config names however it was read, validated as [`Self::load_map`]
    /// validates it.
    pub(crate) fn checked_map(&self, map: Map) -> Result<Map> {
        self.checked_map_named(map, &self.map)
    }

    /// [`Self::checked_map`] of a map named `name`.
    pub(crate) fn checked_map_named(&self, map: Map, name: &str) -> Result<Map> {
        map.validate(name, self.env.robot.radius())?;
        crate::swarm::refuse_too_few_starts("env.robots", name, &map, self.env.robots, &self.task)?;
        CoverageGrid::check_robots(
            map.arena.width,
            map.arena.height,
            self.coverage_cell_metres(),
            self.env.robots,
        )?;
        Ok(map)
    }

    /// The coverage grid's cell size: `coverage_cell`, or half the robot's diameter at 0.
    pub fn coverage_cell_metres(&self) -> f32 {
        if self.coverage_cell > 0.0 {
            self.coverage_cell
        } else {
            CoverageGrid::default_cell(self.env.robot.diameter)
        }
    }
}

/// A tabular learner over `entries` observation entries whose table (`bins ^ entries` states)
/// is over the cap, refused under `key` naming the state count; `what` says what the entries
/// are, `instead` what else to try.
fn refuse_tabular_states(
    bins: usize,
    entries: usize,
    key: &str,
    what: &str,
    instead: &str,
) -> Result<()> {
    let states = u32::try_from(entries)
        .ok()
        .and_then(|e| bins.checked_pow(e))
        .filter(|s| *s <= MAX_TABULAR_STATES);
    refuse_if(states.is_none(), key, || {
        // Overflowing counts are given as a power of ten: log10(bins^entries).
        let log10 = entries as f64 * (bins as f64).log10();
        let count = match u32::try_from(entries)
            .ok()
            .and_then(|e| bins.checked_pow(e))
        {
            Some(n) => n.to_string(),
            None => format!("about 10^{log10:.0}"),
        };
        format!(
            "a tabular learner over {entries} {what} of {bins} bins each needs {bins}^{entries} = \
             {count} states, more than {MAX_TABULAR_STATES} (2^24); use algo = \"rlnn\" or {instead}"
        )
    })
}

/// The default config as TOML with the tables it leaves out at their defaults written in too
/// (`[env.observation]`), so that `rlnn config` shows and documents their keys.
fn default_toml_with_every_table() -> String {
    let text = ExperimentConfig::default().to_toml_string();
    // `last_action` is left out of a resolved config when false; printed here.
    let observation = toml::to_string(&crate::observation::ObservationConfig::default())
        .expect("the observation table always serialises")
        + "last_action = false\n";
    match text.find("\n[env.reward]\n") {
        Some(at) => format!(
            "{}\n[env.observation]\n{observation}{}",
            &text[..at],
            &text[at..]
        ),
        None => text,
    }
}

/// Whether the config text sets `env.on_collision` itself (else a goal task ends the episode
/// on a collision). The text parsed as a config already, so it is valid TOML.
fn sets_on_collision(text: &str) -> bool {
    text.parse::<toml::Table>().is_ok_and(|t| {
        t.get("env")
            .and_then(|e| e.as_table())
            .is_some_and(|e| e.contains_key("on_collision"))
    })
}

/// The default `[task]` table as TOML, as `rlnn config` prints it: with the curriculum's key
/// and table, which a resolved config leaves out at their defaults, written in.
fn task_table_toml() -> String {
    #[derive(Serialize)]
    struct OnlyTask {
        task: TaskConfig,
    }
    let text = toml::to_string(&OnlyTask {
        task: TaskConfig::default(),
    })
    .expect("the task table always serialises");
    let tiers = toml::to_string(&TiersConfig::default()).expect("the tiers table serialises");
    // The key goes with [task]'s own, before its first subtable.
    let at = text.find("\n[task.").map_or(text.len(), |i| i + 1);
    format!(
        "{}curriculum = \"{}\"\n{}\n[task.tiers]\n{tiers}",
        &text[..at],
        Curriculum::None.name(),
        &text[at..]
    )
}

/// The optional `key` commented out as `name = example`, under its doc.
fn push_optional(out: &mut String, key: &str, name: &str, example: &str) {
    if let Some(doc) = key_doc(key) {
        out.push_str(&format!("# {doc}\n"));
    }
    out.push_str(&format!("# {name} = {example}\n"));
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
    /// An absent `rlnn.network.inputs` (0) takes the observation's length here, so the config
    /// written back holds the count the network has.
    pub fn new(mut config: ExperimentConfig) -> Result<ValidConfig> {
        config.validate()?;
        config.resolve_inputs();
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

/// The keys of [`OPTIONAL_KEYS`] directly in `table` ("" for the top level), with their
/// examples.
fn optional_in(table: &str) -> impl Iterator<Item = &'static (&'static str, &'static str)> + '_ {
    OPTIONAL_KEYS
        .iter()
        .filter(move |(k, _)| k.rsplit_once('.').map_or("", |(t, _)| t) == table)
}

/// Tables that the default config leaves out whole, each with the table `rlnn config` prints it
/// before: it prints the table's header, and its keys ([`OPTIONAL_KEYS`]) commented out.
pub const OPTIONAL_TABLES: &[(&str, &str)] = &[("env.actions", "env.reward")];

/// Keys that are absent by default, with an example value: `rlnn config` prints them commented
/// out, under their docs.
pub const OPTIONAL_KEYS: &[(&str, &str)] = &[
    ("tabular.bin_edges", "[0.33, 0.66]"),
    ("learners", "\"independent\""),
    ("start", "{ x = 2.5, y = 3.5, theta = 0.0 }"),
    ("epoch_maps", "[\"nav-000\", \"nav-003\"]"),
    ("env.robots", "4"),
    ("env.sensors.kind", "\"lidar\""),
    ("env.sensors.beams", "180"),
    ("env.sensors.fov_deg", "360.0"),
    ("env.sensors.range_m", "5.0"),
    ("env.sensors.dropout", "0.0"),
    ("env.actions.kind", "\"continuous\""),
    (
        "env.actions.list",
        "[{ name = \"forward\", left = 5.0, right = 5.0 }, { name = \"left\", left = -2.5, right = 2.5 }]",
    ),
    ("env.actions.mode", "\"unicycle\""),
    ("env.actions.max_wheel_speed", "5.0"),
    ("env.reward.right_forward", "0.02"),
    ("env.reward.left_forward", "0.02"),
    ("env.reward.right_rotation", "-0.01"),
    ("env.reward.left_rotation", "-0.01"),
];

/// The doc of a key (or table) of the config, by dotted name: the first paragraph of its
/// field's doc comment.
pub fn key_doc(key: &str) -> Option<&'static str> {
    ExperimentConfig::key_docs()
        .into_iter()
        .find(|(k, _)| k == key)
        .map(|(_, d)| d)
}

/// The docs of every key and table of [`ExperimentConfig`], dotted, from its fields' doc
/// comments; a test checks that none is missing.
pub fn key_docs() -> Vec<(String, &'static str)> {
    ExperimentConfig::key_docs()
}
