//! `rlnn.VecEnv`: the core's [`VecEnv`] with numpy arrays in and out, stepped with the GIL
//! released.
//!
//! The class is frozen: what never changes (size, map, settings) is read without a lock, the
//! readings after the last call are kept apart, and the worlds sit behind a mutex. A thread that
//! finds the worlds busy (another thread's step runs with the GIL released) waits for that call
//! to end, with the GIL released too, and then goes on: calls from several threads take turns
//! instead of failing with "Already borrowed". Reading `observations`, `poses` or `steps` never
//! waits for a step: it copies the readings of the last finished call.

use std::sync::{Arc, Mutex, MutexGuard};

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyInt, PyTuple};
use rlnn_core::VecEnv;
use rlnn_core::env::{ActionKind, ActionSpace, EnvConfig};
use rlnn_core::observation::ObservationLayout;
use rlnn_core::task::TaskConfig;
use rlnn_core::vec_env::Readings;
use rlnn_core::world::{Map, Pose2};

use crate::arrays;
use crate::convert::serialize_to_py;
use crate::env::{env_and_task, map_or_paper, seed_value};
use crate::errors::{CoreResultExt, argument_error, detach_guarded, guarded};
use crate::maps::PyMap;

/// `n` worlds of the same map and settings, stepped together: `step(actions)` takes an int array
/// of shape `(n,)` and returns numpy arrays, with no Python loop per world and the work spread
/// over cores with the GIL released. World `i` is seeded `seed + i` (seed None: 0). `n` is 1 to
/// 65,536. Built already reset, and with no `close()`, as `Env`. One `VecEnv` may be used from
/// several threads: their calls take turns. `task` is as for `Env`: under a goal task every world
/// runs its own episodes towards its own goals, and a world whose episode ended goes on until it
/// is reset (`reset(mask=...)` or `step(..., reset=...)`).
#[pyclass(module = "rlnn", name = "VecEnv", frozen)]
pub struct PyVecEnv {
    worlds: Mutex<VecEnv>,
    /// The readings after the last finished call; locked only with the GIL held, briefly.
    latest: Mutex<Arc<Readings>>,
    len: usize,
    obs_len: usize,
    map: Map,
    config: EnvConfig,
    actions: ActionSpace,
    task: TaskConfig,
    layout: ObservationLayout,
}

/// One call's actions, checked: discrete indices or continuous pairs.
enum Commands {
    Indices(Vec<usize>),
    Pairs(Vec<[f32; 2]>),
}

/// The readings of all worlds as numpy arrays: observations `(n, obs)`, poses `(n, 3)`, steps
/// `(n,)`; under a goal task goals `(n, 2)` and goal distances `(n,)`.
struct Arrays<'py> {
    obs: Bound<'py, PyAny>,
    poses: Bound<'py, PyAny>,
    steps: Bound<'py, PyArray1<u64>>,
    goals: Option<(Bound<'py, PyAny>, Bound<'py, PyArray1<f32>>)>,
}

impl PyVecEnv {
    /// The worlds, once no other thread's call holds them (waiting with the GIL released, as the
    /// holder needs the GIL to finish).
    fn worlds(&self, py: Python<'_>) -> MutexGuard<'_, VecEnv> {
        loop {
            match self.worlds.try_lock() {
                Ok(guard) => return guard,
                // A panic while stepping is re-raised to its caller; the worlds stay usable.
                Err(std::sync::TryLockError::Poisoned(p)) => return p.into_inner(),
                Err(std::sync::TryLockError::WouldBlock) => {
                    py.detach(|| drop(self.worlds.lock()));
                }
            }
        }
    }

    /// Readings as numpy arrays (copies).
    fn arrays<'py>(&self, py: Python<'py>, readings: &Readings) -> PyResult<Arrays<'py>> {
        let n = self.len;
        // One numpy object per 2-D array (from_vec + reshape would make a view on a 1-D one).
        let matrix = |cols: usize, values: &[f32]| {
            Array2::from_shape_vec((n, cols), values.to_vec())
                .map(|a| PyArray2::from_owned_array(py, a).into_any())
                .map_err(|e| argument_error(e.to_string()))
        };
        let goals = match self.task.is_goal() {
            true => Some((
                matrix(2, &readings.goals)?,
                PyArray1::from_slice(py, &readings.goal_distances),
            )),
            false => None,
        };
        Ok(Arrays {
            obs: matrix(self.obs_len, &readings.obs)?,
            poses: matrix(3, &readings.poses)?,
            steps: PyArray1::from_slice(py, &readings.steps),
            goals,
        })
    }

    /// The readings after the last finished call, as numpy arrays.
    fn readings<'py>(&self, py: Python<'py>) -> PyResult<Arrays<'py>> {
        let latest = Arc::clone(&self.latest.lock().unwrap_or_else(|p| p.into_inner()));
        self.arrays(py, &latest)
    }

    /// Keep `readings` as the latest, and return them as numpy arrays.
    fn publish<'py>(&self, py: Python<'py>, readings: Readings) -> PyResult<Arrays<'py>> {
        let arrays = self.arrays(py, &readings)?;
        *self.latest.lock().unwrap_or_else(|p| p.into_inner()) = Arc::new(readings);
        Ok(arrays)
    }

    /// Per-world seeds from `None`, an int (world i: seed + i) or a sequence of n ints.
    fn seeds(&self, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<u64>>> {
        let n = self.len;
        let Some(seed) = seed.filter(|s| !s.is_none()) else {
            return Ok(None);
        };
        if seed.extract::<i128>().is_ok() || seed.is_instance_of::<PyInt>() {
            let base = seed_value(seed)?;
            return Ok(Some((0..n as u64).map(|i| base.wrapping_add(i)).collect()));
        }
        let seeds: Vec<Bound<'_, PyAny>> = seed.extract().map_err(|_| {
            argument_error(format!(
                "seed must be None, an int or a sequence of {n} ints, got {}",
                arrays::describe(seed)
            ))
        })?;
        if seeds.len() != n {
            return Err(argument_error(format!(
                "seed must hold one seed per world ({n}), got {}",
                seeds.len()
            )));
        }
        seeds
            .iter()
            .map(seed_value)
            .collect::<PyResult<Vec<u64>>>()
            .map(Some)
    }

    /// A bool array of shape `(n,)` named `what`, or None.
    fn mask(&self, mask: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Vec<bool>>> {
        mask.filter(|m| !m.is_none())
            .map(|m| arrays::mask(m, what, self.len))
            .transpose()
    }
}

#[pymethods]
impl PyVecEnv {
    #[new]
    #[pyo3(signature = (n, map = None, config = None, seed = None, task = None))]
    fn new(
        py: Python<'_>,
        n: &Bound<'_, PyAny>,
        map: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        task: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyVecEnv> {
        let n: usize = arrays::integer(n, "n", |v| {
            argument_error(format!(
                "a VecEnv needs at least 1 world and at most {}, got n = {v}",
                VecEnv::MAX_WORLDS
            ))
        })?;
        let map = map_or_paper(map)?;
        let (config, task) = env_and_task(config, task)?;
        let seed = seed.map(seed_value).transpose()?.unwrap_or(0);
        let worlds =
            detach_guarded(py, || VecEnv::with_task(&map, &config, &task, n, seed))?.or_raise()?;
        Ok(PyVecEnv {
            latest: Mutex::new(Arc::new(worlds.gather().1)),
            len: worlds.len(),
            obs_len: worlds.observation_len(),
            config: worlds.config().clone(),
            actions: worlds.actions().clone(),
            task: worlds.task().clone(),
            layout: worlds.observation_layout().clone(),
            worlds: Mutex::new(worlds),
            map,
        })
    }

    /// Number of worlds.
    #[getter]
    fn num_envs(&self) -> usize {
        self.len
    }

    fn __len__(&self) -> usize {
        self.len
    }

    /// Number of entries in one world's observation, as `Env.observation_size`.
    #[getter]
    fn observation_size(&self) -> usize {
        self.obs_len
    }

    /// Every entry of an observation, in order, as `Env.observation_layout`.
    #[getter]
    fn observation_layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serialize_to_py(py, &self.layout.entries)
    }

    /// The task's kind: "wander" or "goal".
    #[getter]
    fn task(&self) -> &'static str {
        self.task.kind.name()
    }

    /// Number of discrete actions (5, the paper's, unless `env.actions.list` replaces them; 0
    /// under continuous actions).
    #[getter]
    fn num_actions(&self) -> usize {
        self.actions.len()
    }

    /// "discrete" (an action is an index) or "continuous" (two numbers in [-1, 1]).
    #[getter]
    fn action_kind(&self) -> &'static str {
        self.actions.kind().name()
    }

    /// Reset worlds to their start pose and return all observations, shape `(n, obs)` float32.
    ///
    /// `seed`: None (keep each world's noise RNG), an int (world i reseeded `seed + i`) or one
    /// seed per world. `mask`: a bool array of shape `(n,)`; only worlds where it is True are
    /// reset (None: all), the others keep their state.
    #[pyo3(signature = (seed = None, mask = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        mask: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let seeds = self.seeds(seed)?;
        let mask = self.mask(mask, "mask")?;
        let mut worlds = self.worlds(py);
        let worlds: &mut VecEnv = &mut worlds; // a plain &mut is Send, for the detached work
        detach_guarded(py, || worlds.reset(seeds, mask))?.or_raise()?;
        let readings = worlds.gather().1;
        Ok(self.publish(py, readings)?.obs)
    }

    /// Step every world with its action: `actions` is an int64 (or int32) array of shape `(n,)`
    /// with values in 0..num_actions, or under continuous actions a float32 array of shape
    /// `(n, 2)` (clipped to [-1, 1]; NaN or infinity raises `ArgumentError` and nothing moves).
    /// Returns `(obs (n, obs) float32, rewards (n,) float32, collided (n,) bool, infos)`; `infos`
    /// is a dict of arrays: `pose (n, 3) float32`, `steps (n,) uint64`, `terminated (n,) bool`
    /// (with `on_collision = "end-episode"`, or a goal task's goal reached), and under a goal
    /// task `truncated (n,) bool` (the episode ran `max_steps`), `is_success (n,) bool` (the goal
    /// reached this step), `goal_distance (n,) float32` (metres) and `goal (n, 2) float32`.
    ///
    /// `reset`, a bool array of shape `(n,)`, resets the worlds where it is True instead of
    /// stepping them (their reward is 0 and `collided` False): Gymnasium's next-step autoreset.
    #[pyo3(signature = (actions, reset = None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        reset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let actions = if self.actions.kind() == ActionKind::Continuous {
            Commands::Pairs(arrays::continuous_actions(actions, self.len)?)
        } else {
            Commands::Indices(arrays::actions(actions, self.len, &self.actions)?)
        };
        let reset = self.mask(reset, "reset")?;
        let mut worlds = self.worlds(py);
        let worlds: &mut VecEnv = &mut worlds; // a plain &mut is Send, for the detached work
        detach_guarded(py, || match &actions {
            Commands::Indices(indices) => worlds.step_indices(indices, reset),
            Commands::Pairs(pairs) => worlds.step_continuous(pairs, reset),
        })?
        .or_raise()?;
        let (outcomes, readings) = worlds.gather();
        let Arrays {
            obs,
            poses,
            steps,
            goals,
        } = self.publish(py, readings)?;
        let infos = PyDict::new(py);
        infos.set_item("pose", poses)?;
        infos.set_item("steps", steps)?;
        if let Some((goals, distances)) = goals {
            let success: Vec<bool> = (outcomes.terminated.iter().zip(&outcomes.collided))
                .map(|(&t, &c)| t && !c)
                .collect();
            infos.set_item("truncated", PyArray1::from_vec(py, outcomes.truncated))?;
            infos.set_item("is_success", PyArray1::from_vec(py, success))?;
            infos.set_item("goal_distance", distances)?;
            infos.set_item("goal", goals)?;
        }
        infos.set_item("terminated", PyArray1::from_vec(py, outcomes.terminated))?;
        (
            obs,
            PyArray1::from_vec(py, outcomes.rewards),
            PyArray1::from_vec(py, outcomes.collided),
            infos,
        )
            .into_pyobject(py)
    }

    /// The current observations, shape `(n, obs)` float32 (a copy).
    #[getter]
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.readings(py)?.obs)
    }

    /// The robots' poses, shape `(n, 3)` float32: x, y, theta.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.readings(py)?.poses)
    }

    /// Steps since each world's last reset, shape `(n,)` uint64.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u64>>> {
        Ok(self.readings(py)?.steps)
    }

    /// Under a goal task, each world's goal `(x, y)` in metres, shape `(n, 2)` float32; None
    /// under the wander task.
    #[getter]
    fn goals<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Ok(self.readings(py)?.goals.map(|(goals, _)| goals))
    }

    /// Under a goal task, each robot centre's distance to its goal in metres, shape `(n,)`
    /// float32; None under the wander task.
    #[getter]
    fn goal_distances<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<f32>>>> {
        Ok(self.readings(py)?.goals.map(|(_, distances)| distances))
    }

    /// Each world's start `(x, y, theta)`, float32 `(n, 3)`: where its robot returns after a
    /// collision, and under a goal task where its episode began (as `Swarm.starts`).
    #[getter]
    fn starts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let mut worlds = self.worlds(py);
        let starts: Vec<Pose2> = (0..self.len)
            .filter_map(|i| worlds.with_world(i, |env| env.start()))
            .collect();
        crate::swarm::poses_array(py, starts.into_iter())
    }

    /// Under a goal task, the distance in metres from the goal within which a robot's centre
    /// reaches it (`task.goal.radius`); None under the wander task.
    #[getter]
    fn goal_radius(&self) -> Option<f32> {
        self.task.is_goal().then_some(self.task.goal.radius)
    }

    /// Each reading's bearing in degrees from the heading, as `Env.sensor_angles_deg`.
    #[getter]
    fn sensor_angles_deg(&self) -> Vec<f32> {
        self.config.sensors.reading_angles_deg()
    }

    /// How far a reading sees past the body's surface in metres, as `Env.sensor_reach`.
    #[getter]
    fn sensor_reach(&self) -> f32 {
        self.config
            .sensors
            .reach_from_surface(self.config.robot.radius())
    }

    /// The env settings in force, as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serialize_to_py(py, &self.config)
    }

    /// The map.
    #[getter]
    fn map(&self) -> PyMap {
        PyMap {
            inner: self.map.clone(),
        }
    }

    /// Noise-free sensor distances in metres of world `index`, as `Env.sensor_distances`.
    fn sensor_distances<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let n = self.len;
        let out_of_range =
            |v: &str| argument_error(format!("world index {v} is out of range 0..{n}"));
        let index: usize = arrays::integer(index, "index", |v| out_of_range(&v))?;
        let mut worlds = self.worlds(py);
        let distances = guarded(|| {
            worlds
                .with_world(index, |env| env.sensor_distances())
                .ok_or_else(|| out_of_range(&index.to_string()))
        })?;
        Ok(PyArray1::from_vec(py, distances))
    }

    /// Where the moving obstacles of world `index` are: float32 `(movers, 2)`, as
    /// `Env.mover_positions`.
    fn mover_positions<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.len;
        let out_of_range =
            |v: &str| argument_error(format!("world index {v} is out of range 0..{n}"));
        let index: usize = arrays::integer(index, "index", |v| out_of_range(&v))?;
        let mut worlds = self.worlds(py);
        let positions = guarded(|| {
            worlds
                .with_world(index, |env| crate::world_view::mover_positions(env.swarm()))
                .ok_or_else(|| out_of_range(&index.to_string()))
        })?;
        Ok(crate::env::points_array(py, &positions))
    }

    /// Where the map places each moving obstacle: float32 `(movers, 2)`, as `Env.mover_origins`.
    #[getter]
    fn mover_origins<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        crate::env::points_array(py, &crate::world_view::mover_origins(&self.map))
    }

    fn __repr__(&self) -> String {
        format!("VecEnv(n={}, map={:?})", self.len, self.map.name)
    }
}
