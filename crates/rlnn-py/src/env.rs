//! `rlnn.Env`: one robot in one world, the paper's MDP with numpy observations; and what it
//! shares with `rlnn.VecEnv` (vec_env.rs): the env settings, seeds and the default map.

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rlnn_core::Error;
use rlnn_core::env::{Action, ActionKind, Env, EnvConfig};
use rlnn_core::experiment::ExperimentConfig;
use rlnn_core::swarm::Swarm;
use rlnn_core::task::TaskConfig;
use rlnn_core::world::{Map, Pose2};

use crate::arrays;
use crate::convert::{from_py, serialize_to_py};
use crate::errors::{CoreError, CoreResultExt, argument_error, guarded};
use crate::maps::resolve_map;
use crate::world_view::{WorldView, mover_positions, world_view_getters};

/// The env settings from what callers pass: `None` (the paper's defaults), a dict of the `[env]`
/// table's keys (`robot`, `sensors`, `actions`, `reward`, `on_collision`), or a path to an experiment TOML
/// file (its `[env]` table is used). Validated.
pub fn env_config(obj: Option<&Bound<'_, PyAny>>) -> PyResult<EnvConfig> {
    let config = match obj {
        None => EnvConfig::default(),
        Some(o) if o.is_none() => EnvConfig::default(),
        Some(o) if o.cast::<PyDict>().is_ok() => from_py(o, "env config dict")?,
        Some(o) => {
            let path: std::path::PathBuf = o.extract().map_err(|_| {
                argument_error(format!(
                    "config must be None, a dict of env settings or a path to an experiment TOML file, got {}",
                    arrays::describe(o)
                ))
            })?;
            guarded(|| ExperimentConfig::load(&path).or_raise())?
                .into_inner()
                .env
        }
    };
    guarded(|| config.validate("env").or_raise())?;
    Ok(config)
}

/// Whether the dict `obj` holds `table.key` (a dict under `table` holding `key`).
pub(crate) fn sets_key(obj: &Bound<'_, PyAny>, table: &str, key: &str) -> PyResult<bool> {
    let Ok(dict) = obj.cast::<PyDict>() else {
        return Ok(false);
    };
    match dict.get_item(table)? {
        Some(t) => match t.cast::<PyDict>() {
            Ok(t) => t.contains(key),
            Err(_) => Ok(false),
        },
        None => Ok(false),
    }
}

/// The env settings and the task from what `rlnn.Env` is given: `config` as [`env_config`]
/// reads it, and `task` None (a config file's `[task]`, else the wander task) or a dict of the
/// `[task]` table's keys. Under a goal task, settings that do not give `on_collision` end the
/// episode on a collision. Validated.
pub fn env_and_task(
    config: Option<&Bound<'_, PyAny>>,
    task: Option<&Bound<'_, PyAny>>,
) -> PyResult<(EnvConfig, TaskConfig)> {
    let mut env = env_config(config)?;
    let from_file = match config {
        Some(o) if !o.is_none() && o.cast::<PyDict>().is_err() => {
            let path: std::path::PathBuf = o.extract()?;
            Some(guarded(|| ExperimentConfig::load(&path).or_raise())?.into_inner())
        }
        _ => None,
    };
    let task = match task {
        Some(t) if !t.is_none() => {
            let task: TaskConfig = from_py(t, "task dict")?;
            refuse_curriculum(&task)?;
            let given = match (&from_file, config) {
                (Some(_), _) => true,
                (None, Some(c)) => c
                    .cast::<PyDict>()
                    .is_ok_and(|d| d.contains("on_collision").unwrap_or(false)),
                (None, None) => false,
            };
            task.resolve_on_collision(&mut env, given);
            task
        }
        _ => from_file.map(|c| c.task).unwrap_or_default(),
    };
    guarded(|| task.validate("task").or_raise())?;
    Ok((env, task))
}

/// A `task` dict's curriculum is refused, not ignored: it picks each training epoch's room
/// from `epoch_maps` by the success rate so far, and an env steps the one map it was given.
/// A config file's `[task]` may keep one, as it keeps `epoch_maps` (a curriculum run's
/// `config.toml` builds the env its policy is evaluated in).
fn refuse_curriculum(task: &TaskConfig) -> PyResult<()> {
    if task.curriculum.is_none() {
        return Ok(());
    }
    Err(CoreError(Error::config(
        "task.curriculum",
        format!(
            "is \"{}\", which picks each training epoch's room from epoch_maps (rlnn.train, \
             rlnn train), but an env steps the one map it is given: leave task.curriculum out",
            task.curriculum.name()
        ),
    ))
    .into())
}

/// The map callers pass: a built-in name, a path, an `rlnn.Map`, or None for the paper's map.
pub(crate) fn map_or_paper(map: Option<&Bound<'_, PyAny>>) -> PyResult<Map> {
    match map {
        Some(m) if !m.is_none() => resolve_map(m),
        _ => guarded(|| Map::builtin("paper").or_raise()),
    }
}

/// Points `[x, y]` as a float32 `(n, 2)` array.
pub(crate) fn points_array<'py>(py: Python<'py>, points: &[[f32; 2]]) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = points.iter().flatten().copied().collect();
    let array = Array2::from_shape_vec((points.len(), 2), flat).expect("two values a point");
    PyArray2::from_owned_array(py, array)
}

pub(crate) fn pose_tuple(p: Pose2) -> (f32, f32, f32) {
    (p.x, p.y, p.theta)
}

pub(crate) fn seed_value(seed: &Bound<'_, PyAny>) -> PyResult<u64> {
    arrays::integer(seed, "seed", |v| {
        argument_error(format!("seed must be an integer in 0..2**64, got {v}"))
    })
}

/// One robot in one world: the paper's MDP with observations as numpy arrays.
///
/// `map` is a built-in name, a path to a map TOML file or an `rlnn.Map` (None: the `paper` map);
/// `config` is None, a dict of env settings (`robot`, `sensors`, `actions`, `reward`, `on_collision`) or a
/// path to an experiment TOML file; `seed` seeds the sensor-noise RNG (None: seed 0). `task` is
/// None (the config file's `[task]`, else the paper's wander task) or a dict of the `[task]`
/// table's keys, such as `{"kind": "goal", "goal": {"sample": True}}`: then the observation ends
/// with the goal's scaled distance and the sine and cosine of its bearing, `step` ends episodes
/// on the goal (terminated) and after `max_steps` (info `truncated`), and `reset` begins a new
/// episode. A `task` with a `curriculum` is a `ConfigError`: a curriculum picks training
/// epochs' rooms from `epoch_maps` (`rlnn.train`), and an env steps one map.
///
/// It is built already reset, so `step` may come before any `reset`. It holds only memory (no
/// files, threads or windows), so it has no `close()`: the memory goes with the last reference.
#[pyclass(module = "rlnn", name = "Env")]
pub struct PyEnv {
    env: Env,
    map: Map,
}

#[pymethods]
impl PyEnv {
    #[new]
    #[pyo3(signature = (map = None, config = None, seed = None, task = None))]
    fn new(
        map: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        task: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyEnv> {
        let map = map_or_paper(map)?;
        let (config, task) = env_and_task(config, task)?;
        let seed = seed.map(seed_value).transpose()?;
        guarded(|| {
            let mut env = Env::with_task(&map, &config, &task).or_raise()?;
            env.reset(seed);
            Ok(PyEnv { env, map })
        })
    }

    /// Put the robot at its start pose and the moving obstacles where the map places them; a
    /// seed reseeds the sensor noise and the movers' random walks. Returns the observation:
    /// float32 readings in [0, 1], one per sensor (1 = nothing in range).
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let seed = seed.map(seed_value).transpose()?;
        guarded(|| Ok(PyArray1::from_slice(py, self.env.reset(seed))))
    }

    /// Hold action `action` for one control step: an int, 0..=4 (FORWARD, RIGHT FORWARD, LEFT
    /// FORWARD, RIGHT ROTATION, LEFT ROTATION) or an index of `env.actions.list`; under
    /// `env.actions.kind = "continuous"` two numbers in [-1, 1] (a float array of shape (2,),
    /// clipped to the range; NaN or infinity raises `ArgumentError`). Returns `(obs, reward, collided, info)`; `info` holds
    /// `pose` (x, y, theta), `steps` since the reset, `terminated` (only with `on_collision =
    /// "end-episode"`, or a goal task's goal reached), `collision_pose` (where the refused move
    /// started, or None), on a map with moving obstacles `mover_positions` (as the method of
    /// that name), and under a goal task `truncated` (the episode ran `max_steps`),
    /// `is_success` (the goal reached this step) and `goal_distance` (metres).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (obs, out, steps) = if self.env.actions().kind() == ActionKind::Continuous {
            let action = arrays::continuous_action(action, "action")?;
            guarded(|| {
                let (obs, out) = self.env.step_continuous(action).or_raise()?;
                Ok((PyArray1::from_slice(py, obs), out, self.env.steps()))
            })?
        } else {
            let index = arrays::action(action, self.env.actions())?;
            guarded(|| {
                let (obs, out) = self.env.step_index(index).or_raise()?;
                Ok((PyArray1::from_slice(py, obs), out, self.env.steps()))
            })?
        };
        // Interned keys: this runs once per step, and a fresh key string costs as much as a value.
        let info = PyDict::new(py);
        info.set_item(intern!(py, "pose"), pose_tuple(out.pose))?;
        info.set_item(intern!(py, "steps"), steps)?;
        info.set_item(intern!(py, "terminated"), out.terminated)?;
        info.set_item(
            intern!(py, "collision_pose"),
            out.collision_pose.map(pose_tuple),
        )?;
        if self.env.world().mover_count() > 0 {
            let movers = points_array(py, &mover_positions(self.env.swarm()));
            info.set_item(intern!(py, "mover_positions"), movers)?;
        }
        // Not `episode()`, which would search the episode's shortest path.
        if let Some(distance) = self.env.goal_distance() {
            info.set_item(intern!(py, "truncated"), out.truncated)?;
            info.set_item(intern!(py, "is_success"), out.terminated && !out.collided)?;
            info.set_item(intern!(py, "goal_distance"), distance as f64)?;
        }
        (obs, out.reward as f64, out.collided, info).into_pyobject(py)
    }

    /// Under a goal task, the episode's goal `(x, y)` in metres; None under the wander task.
    #[getter]
    fn goal(&self) -> Option<(f32, f32)> {
        self.env.episode_start_and_goal().map(|(_, g)| (g[0], g[1]))
    }

    /// Under a goal task, the robot centre's distance to the goal in metres; None under the
    /// wander task.
    #[getter]
    fn goal_distance(&self) -> Option<f32> {
        self.env.goal_distance()
    }

    /// Under a goal task, the episode so far (or just ended) as a dict: `start`, `goal`,
    /// `steps`, `distance` (to the goal), `travelled` and `shortest` (metres, SPL's p and l)
    /// and `spl_if_reached` (its SPL term were it a success); None under the wander task.
    #[getter]
    fn episode<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(episode) = self.env.episode() else {
            return Ok(None);
        };
        let dict = serialize_to_py(py, &episode)?;
        // Through the same conversion as the episode's own numbers (and as `evaluate_episodes`'
        // records), so that a value compares equal whichever way it came.
        dict.set_item(
            "spl_if_reached",
            serialize_to_py(py, &episode.spl_if_reached())?,
        )?;
        Ok(Some(dict))
    }

    /// The task's kind: "wander" or "goal".
    #[getter]
    fn task(&self) -> &'static str {
        self.env.swarm().task_config().kind.name()
    }

    /// The current observation (a copy).
    #[getter]
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.env.observation())
    }

    /// The robot's pose `(x, y, theta)`: metres and radians.
    #[getter]
    fn pose(&self) -> (f32, f32, f32) {
        pose_tuple(self.env.pose())
    }

    /// The start pose `(x, y, theta)`.
    #[getter]
    fn start(&self) -> (f32, f32, f32) {
        pose_tuple(self.env.start())
    }

    /// Distances in metres from the body's surface along each sensor ray, without noise (the
    /// sensor range where nothing is seen): what drawings show.
    fn sensor_distances<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        guarded(|| Ok(PyArray1::from_vec(py, self.env.sensor_distances())))
    }

    /// Teleport the robot to `(x, y, theta)` if its body fits there; returns whether it moved.
    fn set_pose(&mut self, x: f32, y: f32, theta: f32) -> PyResult<bool> {
        guarded(|| Ok(self.env.set_pose(Pose2::new(x, y, theta))))
    }

    /// Whether the robot's body at `(x, y, theta)` would overlap nothing.
    #[pyo3(signature = (x, y, theta = 0.0))]
    fn robot_fits(&self, x: f32, y: f32, theta: f32) -> PyResult<bool> {
        guarded(|| Ok(self.env.robot_fits(Pose2::new(x, y, theta))))
    }

    /// The paper's names of the five actions, in index order.
    #[staticmethod]
    fn action_names() -> Vec<&'static str> {
        Action::ALL.iter().map(|a| a.name()).collect()
    }

    fn __repr__(&self) -> String {
        let p = self.env.pose();
        format!(
            "Env(map={:?}, pose=({:.3}, {:.3}, {:.3}), steps={})",
            self.map.name,
            p.x,
            p.y,
            p.theta,
            self.env.steps()
        )
    }
}

impl WorldView for PyEnv {
    fn swarm(&self) -> &Swarm {
        self.env.swarm()
    }

    fn world_map(&self) -> &Map {
        &self.map
    }
}

world_view_getters!(PyEnv);

/// The action index `action` stands for, checked as `Env.step` checks it (an int in
/// 0..num_actions, not a bool, float or string; numpy integers are fine), its messages naming
/// it `what`: what `MultiRobotEnv.step` checks each agent's action with.
#[pyfunction]
#[pyo3(signature = (action, what, num_actions = 5))]
pub fn check_action(action: &Bound<'_, PyAny>, what: &str, num_actions: usize) -> PyResult<usize> {
    let paper: Vec<String> = Action::ALL.iter().map(|a| a.name().to_string()).collect();
    let names = if num_actions == Action::COUNT {
        &paper[..]
    } else {
        &[]
    };
    arrays::named_action(action, what, num_actions, names)
}

/// The continuous action `action` stands for (two numbers), checked as `Env.step` checks it
/// under `env.actions.kind = "continuous"` (two finite numbers; out of range is clipped), its
/// messages naming it `what`: what `MultiRobotEnv.step` checks each agent's pair with.
#[pyfunction]
pub fn check_continuous_action(action: &Bound<'_, PyAny>, what: &str) -> PyResult<(f32, f32)> {
    let [a, b] = arrays::continuous_action(action, what)?;
    if !(a.is_finite() && b.is_finite()) {
        return Err(argument_error(format!(
            "{what} [{a}, {b}] holds a NaN or infinite number; give finite numbers in [-1, 1]"
        )));
    }
    Ok((a, b))
}
