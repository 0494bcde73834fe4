//! The policy card: what a robot's runtime needs to feed an exported Q-network without rlnn,
//! written as JSON beside the ONNX file (`q.onnx` gets `q.onnx.json`).
//!
//! It says, in the network's input order, what every observation entry is and how a raw
//! distance (metres) or goal (distance and bearing) becomes it, in float32 arithmetic as the
//! env computes it; the action of each output with its wheel speeds; the step, the robot and
//! its sensors. Every number is the float32 value rlnn uses, written in its shortest form, so
//! reading it as float32 gives that value back exactly.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::config::ExperimentConfig;
use super::files;
use super::folder::load_run_model;
use super::learner::Learner;
use super::model::load_model_file;
use super::onnx::{NO_TABLE_ONNX, ONNX_OPSET, network_onnx_bytes};
use crate::env::{ActionKind, ActionSpace};
use crate::nn::{Mlp, MlpShape};
use crate::observation::{EntrySource, ObservationEntry, ObservationLayout};
use crate::output::{check_output, write_output};
use crate::sensors::{SensorKind, SensorResponse};
use crate::world::RobotConfig;
use crate::{Error, Real, Result};

/// The card's format version: raised when a field changes meaning or goes away.
pub const POLICY_CARD_VERSION: u32 = 1;

/// Everything a runtime needs to feed the exported network.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyCard {
    /// [`POLICY_CARD_VERSION`].
    pub card_version: u32,
    /// The rlnn that wrote the card.
    pub rlnn_version: String,
    /// The network and its ONNX graph's names.
    pub network: NetworkCard,
    /// Seconds each action's wheel speeds are held for: the control period.
    pub step_seconds: Real,
    /// The robot's body and drive.
    pub robot: RobotCard,
    /// The range sensors the readings come from.
    pub sensors: SensorsCard,
    /// The network's input vector.
    pub observation: ObservationCard,
    /// One action per network output, in output order.
    pub actions: Vec<ActionCard>,
}

/// The network's shape and how to read its outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NetworkCard {
    /// The ONNX input: float32 `[batch, inputs]`.
    pub input: String,
    /// The ONNX output: float32 `[batch, outputs]`.
    pub output: String,
    /// The ONNX operator set of the graph.
    pub opset: i64,
    /// Observation entries in.
    pub inputs: usize,
    /// Sigmoid hidden units.
    pub hidden: usize,
    /// Q-values out, one per action.
    pub outputs: usize,
    /// What the graph computes.
    pub q: String,
    /// Which action the policy takes.
    pub policy: String,
}

/// The robot's body and differential drive.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotCard {
    /// Body radius, metres.
    pub radius_m: Real,
    /// Distance between the wheels, metres.
    pub wheel_base_m: Real,
    /// Wheel diameter, metres.
    pub wheel_diameter_m: Real,
}

/// The range sensors: an IR ring or a LiDAR.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorsCard {
    /// `ir` or `lidar`.
    pub kind: String,
    /// Readings per step (IR sensors or LiDAR beams).
    pub readings: usize,
    /// The distance that reads 1, metres.
    pub range_m: Real,
    /// Where a distance is measured from: `surface` (the body's, IR) or `centre` (LiDAR).
    pub measured_from: String,
    /// `linear` or `inverse-square`.
    pub response: String,
    /// How a distance `d` becomes the reading `r`.
    pub reading: String,
    /// Standard deviation of the Gaussian noise training added to each reading before the
    /// clamp (reading units); 0: none.
    pub noise_std: Real,
    /// IR: rays per sensor, spread evenly over its cone; the sensor reads the nearest hit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam_rays: Option<usize>,
    /// IR: full width of each sensor's cone, radians.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam_width_rad: Option<Real>,
    /// LiDAR: beams per scan.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beams: Option<usize>,
    /// LiDAR: field of view centred on the heading, radians.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fov_rad: Option<Real>,
    /// LiDAR: the chance training gave a beam of reading 1 (no return).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dropout: Option<Real>,
}

/// The observation vector: its recipes and its entries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObservationCard {
    /// Entries, the network's inputs.
    pub size: usize,
    /// Readings stacked, the newest first.
    pub history: usize,
    /// Whether each reading's change since the last step follows the readings.
    pub deltas: bool,
    /// Whether the last action's entries end the observation (absent: they do not).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub last_action: bool,
    /// A goal task's scale of the goal distance, metres (absent: no goal entries).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub goal_max_distance_m: Option<Real>,
    /// How each source's entries are computed, by source name.
    pub recipes: Recipes,
    /// Every entry, in input order.
    pub entries: Vec<EntryCard>,
}

/// How each source's entries are computed (absent: no entry of that source).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recipes {
    /// `sensor`: this step's reading.
    pub sensor: String,
    /// `history`: an older reading.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub history: Option<String>,
    /// `delta`: a reading's change since the last step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delta: Option<String>,
    /// `goal`: the goal seen from the robot.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub goal: Option<String>,
    /// `action`: the action taken last step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub action: Option<String>,
}

/// One observation entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EntryCard {
    /// Its index in the input vector.
    pub index: usize,
    /// A unique name: `ir3`, `beam17`, `ir3_prev1`, `d_ir3`, `goal_distance`.
    pub name: String,
    /// `sensor`, `history`, `delta` or `goal`.
    pub source: EntrySource,
    /// The reading (sensor or beam index, 0-based) it is made from, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reading: Option<usize>,
    /// Steps ago of the reading it holds (0: this step's).
    pub age: usize,
    /// The reading's bearing from the heading, counter-clockwise, radians.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_rad: Option<Real>,
    /// The same bearing in degrees, as the config gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<Real>,
    /// The unit of the raw quantity.
    pub unit: String,
    /// How the raw quantity becomes the entry.
    pub scale: String,
    /// The least value the entry takes.
    pub low: Real,
    /// The greatest value the entry takes.
    pub high: Real,
}

/// One discrete action: the network output of the same index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionCard {
    /// Its output index.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// Left wheel's angular speed, rad/s.
    pub left_rad_s: Real,
    /// Right wheel's angular speed, rad/s.
    pub right_rad_s: Real,
    /// The body's forward speed these wheels give, m/s.
    pub forward_m_s: Real,
    /// The body's counter-clockwise turn rate these wheels give, rad/s.
    pub turn_rad_s: Real,
}

impl PolicyCard {
    /// The card of a network of `shape` trained under `config`; refused (naming the key) when
    /// the config's observation or actions do not fit the network, or its actions are
    /// continuous (a Q-network's outputs are discrete actions).
    pub fn new(config: &ExperimentConfig, shape: MlpShape) -> Result<PolicyCard> {
        let env = &config.env;
        let (layout, actions) = fitting_layout_and_actions(config, shape)?;
        Ok(PolicyCard {
            card_version: POLICY_CARD_VERSION,
            rlnn_version: env!("CARGO_PKG_VERSION").to_string(),
            network: NetworkCard::new(shape),
            step_seconds: env.robot.step_seconds,
            robot: RobotCard::new(&env.robot),
            sensors: SensorsCard::new(config),
            observation: ObservationCard::new(config, &layout),
            actions: action_cards(&actions, &env.robot),
        })
    }

    /// The card as JSON text: pretty, its fields in a fixed order, ending in a newline, so
    /// one config and network always give the same bytes.
    pub fn to_json(&self) -> Vec<u8> {
        let mut bytes = serde_json::to_vec_pretty(self).expect("a card is plain data");
        bytes.push(b'\n');
        bytes
    }
}

/// The config's observation layout (its task's entries last) and action space, refused when
/// the actions are continuous or either does not fit the network.
fn fitting_layout_and_actions(
    config: &ExperimentConfig,
    shape: MlpShape,
) -> Result<(ObservationLayout, ActionSpace)> {
    let env = &config.env;
    if env.actions.kind == ActionKind::Continuous {
        return Err(Error::config(
            "env.actions.kind",
            "is \"continuous\": a Q-network's outputs are discrete actions, so there is no card",
        ));
    }
    let layout = env.observation_layout_with(&config.task);
    let actions = ActionSpace::new(&env.actions, &env.robot, &env.reward);
    if layout.len() != shape.inputs || actions.len() != shape.outputs {
        return Err(Error::config(
            "rlnn.network",
            format!(
                "the network takes {} inputs and gives {} outputs, but the config's \
                 observation has {} entries and its actions number {}",
                shape.inputs,
                shape.outputs,
                layout.len(),
                actions.len()
            ),
        ));
    }
    Ok((layout, actions))
}

impl NetworkCard {
    fn new(shape: MlpShape) -> NetworkCard {
        NetworkCard {
            input: "obs".into(),
            output: "q".into(),
            opset: ONNX_OPSET,
            inputs: shape.inputs,
            hidden: shape.hidden,
            outputs: shape.outputs,
            q: "q = w2 @ sigmoid(w1 @ obs + b1) + b2, float32".into(),
            policy: "the action of the largest q; a tie goes to the lowest index".into(),
        }
    }
}

impl RobotCard {
    fn new(robot: &RobotConfig) -> RobotCard {
        RobotCard {
            radius_m: robot.radius(),
            wheel_base_m: robot.wheelbase,
            wheel_diameter_m: robot.wheel_diameter,
        }
    }
}

impl SensorsCard {
    /// The IR ring's or the LiDAR's card: each kind fills its own optional fields.
    fn new(config: &ExperimentConfig) -> SensorsCard {
        let s = &config.env.sensors;
        let ir = s.kind == SensorKind::Ir;
        SensorsCard {
            kind: s.kind.name().into(),
            readings: s.readings(),
            range_m: if ir { s.range } else { s.range_m },
            measured_from: if ir { "surface" } else { "centre" }.into(),
            response: if ir {
                response_name(s.response)
            } else {
                "linear"
            }
            .into(),
            reading: reading_formula(config),
            noise_std: s.noise_std,
            beam_rays: ir.then_some(s.beam_rays),
            beam_width_rad: ir.then(|| s.beam_width_deg.to_radians()),
            beams: (!ir).then_some(s.beams),
            fov_rad: (!ir).then(|| s.fov_deg.to_radians()),
            dropout: (!ir).then_some(s.dropout),
        }
    }
}

impl ObservationCard {
    fn new(config: &ExperimentConfig, layout: &ObservationLayout) -> ObservationCard {
        let observation = &config.env.observation;
        ObservationCard {
            size: layout.len(),
            history: observation.history,
            deltas: observation.deltas,
            last_action: observation.last_action,
            goal_max_distance_m: config.task.is_goal().then_some(config.task.max_distance),
            recipes: Recipes::new(config, layout),
            entries: layout.entries.iter().enumerate().map(entry_card).collect(),
        }
    }
}

impl Recipes {
    /// The recipe of each source `layout` has entries of.
    fn new(config: &ExperimentConfig, layout: &ObservationLayout) -> Recipes {
        let has = |s: EntrySource| layout.entries.iter().any(|e| e.source == s);
        Recipes {
            sensor: sensor_recipe(config),
            history: has(EntrySource::History).then(|| {
                "the sensor entry of the same reading `age` steps ago; after a reset, and after a \
                 collision puts the robot back at a start, every older entry holds the first \
                 reading"
                    .to_string()
            }),
            delta: has(EntrySource::Delta).then(|| {
                "float32 r_now - r_prev: the reading's sensor entry now minus the same entry a step \
                 ago; 0 after a reset or a return to a start"
                    .to_string()
            }),
            goal: has(EntrySource::Goal).then(|| {
                "from the goal's distance g (metres, from the robot's centre) and bearing b \
                 (radians from the heading, counter-clockwise), in float32: goal_distance = \
                 min(g / goal_max_distance_m, 1), goal_sin = sin(b), goal_cos = cos(b); rlnn \
                 computes dx = goal_x - x, dy = goal_y - y, g = hypot(dx, dy), b = atan2(dy, dx) \
                 - theta (not wrapped: sin and cos do not need it)"
                    .to_string()
            }),
            action: has(EntrySource::Action).then(|| {
                "the action the robot took last step: 1.0 in the entry of its index, 0.0 in the                  others (actions in output order); all 0.0 after a reset and after a collision                  puts the robot back at a start"
                    .to_string()
            }),
        }
    }
}

/// One card per action, in output order, with the body's motion its wheels give.
fn action_cards(actions: &ActionSpace, robot: &RobotConfig) -> Vec<ActionCard> {
    actions
        .names()
        .iter()
        .zip(actions.moves())
        .enumerate()
        .map(|(index, (name, m))| {
            let (forward, turn) = robot.wheels_velocity(m.wheels);
            ActionCard {
                index,
                name: name.clone(),
                left_rad_s: m.wheels[0],
                right_rad_s: m.wheels[1],
                forward_m_s: forward,
                turn_rad_s: turn,
            }
        })
        .collect()
}

fn response_name(r: SensorResponse) -> &'static str {
    match r {
        SensorResponse::Linear => "linear",
        SensorResponse::InverseSquare => "inverse-square",
    }
}

/// `d` to `r`, as `sensors::normalise` computes it.
fn reading_formula(config: &ExperimentConfig) -> String {
    let s = &config.env.sensors;
    let x = "x = min(max(d / range_m, 0), 1)";
    match (s.kind, s.response) {
        (SensorKind::Ir, SensorResponse::InverseSquare) => format!(
            "float32: {x}; i(v) = 1 / ((v + 0.1) * (v + 0.1)); r = 1 - (i(x) - i(1)) / (i(0) - i(1))"
        ),
        _ => format!("float32: {x}; r = x"),
    }
}

/// Where `d` comes from, for the `sensor` recipe.
fn sensor_recipe(config: &ExperimentConfig) -> String {
    let s = &config.env.sensors;
    let d = match s.kind {
        SensorKind::Ir => {
            "d = the distance in metres from the body's surface to the nearest obstacle over the \
             sensor's `beam_rays` rays (spread evenly over `beam_width_rad` about its angle), \
             range_m where none is in range"
        }
        SensorKind::Lidar => {
            "d = the distance in metres from the robot's centre to the nearest obstacle along the \
             beam's angle, range_m where none is in range"
        }
    };
    format!("{d}; then the sensors' `reading` formula gives the entry r")
}

fn entry_card((index, e): (usize, &ObservationEntry)) -> EntryCard {
    EntryCard {
        index,
        name: e.name.clone(),
        source: e.source,
        reading: e.reading,
        age: e.age,
        angle_rad: e.angle_deg.map(Real::to_radians),
        angle_deg: e.angle_deg,
        unit: e.unit.clone(),
        scale: e.scale.clone(),
        low: e.low,
        high: e.high,
    }
}

/// The card's path for the ONNX file `onnx`: its name with `.json` added (`q.onnx.json`).
pub fn card_path(onnx: &Path) -> PathBuf {
    let mut name = onnx.as_os_str().to_os_string();
    name.push(".json");
    PathBuf::from(name)
}

/// What [`export_onnx`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct OnnxExport {
    /// The ONNX file.
    pub onnx: PathBuf,
    /// Its size in bytes.
    pub onnx_len: usize,
    /// The policy card, or `None` for a bare model file (no `config.toml` to build it from).
    pub card: Option<PathBuf>,
}

/// The run folder a model path belongs to: the path itself when it is a folder, or the folder
/// of a file named `model.safetensors` beside a `config.toml`; `None` for a bare model file.
pub fn run_dir_of_model(model: &Path) -> Option<PathBuf> {
    if model.is_dir() {
        return Some(model.to_path_buf());
    }
    let dir = model.parent().unwrap_or(Path::new(""));
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    (model.file_name().is_some_and(|n| n == files::MODEL) && dir.join(files::CONFIG).is_file())
        .then(|| dir.to_path_buf())
}

/// Export the Q-network of `model` (a run folder, or a model file) to the ONNX file `onnx`
/// and, when the model comes with its run's config, its policy card to [`card_path`] (see
/// [`run_dir_of_model`]). Neither output may be the model itself or a run's own file; both are
/// checked before either is written.
pub fn export_onnx(model: &Path, onnx: &Path) -> Result<OnnxExport> {
    let run_dir = run_dir_of_model(model);
    let model_file = match &run_dir {
        Some(dir) => dir.join(files::MODEL),
        None => model.to_path_buf(),
    };
    let card = run_dir.as_ref().map(|_| card_path(onnx));
    let targets = [("ONNX file", Some(onnx)), ("policy card", card.as_deref())];
    for (what, target) in targets {
        let Some(target) = target else { continue };
        check_output(target)?;
        if same_file(&model_file, target) {
            return Err(Error::InvalidArgument(format!(
                "{}: the {what} would replace the model it is exported from; write it elsewhere",
                target.display()
            )));
        }
    }
    let (config, learner) = match &run_dir {
        Some(dir) => {
            let (config, learner) = load_run_model(dir)?;
            (Some(config), learner)
        }
        None => (None, load_model_file(model)?),
    };
    let Learner::Rlnn(agent) = &learner else {
        return Err(Error::InvalidArgument(format!(
            "{}: {NO_TABLE_ONNX}",
            model.display()
        )));
    };
    write_onnx_export(agent.network(), config.as_deref(), onnx)
}

/// Write the network `net` as the ONNX file `onnx` and, when `config` (the config it was
/// trained under) is given, its policy card to [`card_path`]: what `rlnn export --onnx` and
/// `QNetwork.to_onnx` both write. The card is built and both outputs checked before either
/// is written.
pub fn write_onnx_export(
    net: &Mlp,
    config: Option<&ExperimentConfig>,
    onnx: &Path,
) -> Result<OnnxExport> {
    let card = config
        .map(|c| Ok::<_, Error>((card_path(onnx), PolicyCard::new(c, net.shape())?.to_json())))
        .transpose()?;
    check_output(onnx)?;
    if let Some((path, _)) = &card {
        check_output(path)?;
    }
    let bytes = network_onnx_bytes(net);
    write_output(onnx, &bytes)?;
    if let Some((path, card_bytes)) = &card {
        write_output(path, card_bytes)?;
    }
    Ok(OnnxExport {
        onnx: onnx.to_path_buf(),
        onnx_len: bytes.len(),
        card: card.map(|(path, _)| path),
    })
}

/// Whether `a` and `b` name one existing file (through links and `..`).
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}
