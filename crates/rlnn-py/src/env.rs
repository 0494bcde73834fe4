//! The step API: `rlnn.Env` (one robot in one world) and `rlnn.VecEnv` (n worlds stepped in one
//! call, spread over cores with the GIL released).

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyInt, PyTuple};
use rlnn_core::env::{Action, Env, EnvConfig};
use rlnn_core::experiment::ExperimentConfig;
use rlnn_core::world::{Map, Pose2};

use crate::arrays;
use crate::convert::{from_py, serialize_to_py};
use crate::errors::{CoreResultExt, argument_error, detach_guarded, guarded};
use crate::maps::{PyMap, resolve_map};
use crate::worlds::{Op, Outcome, Worlds};

/// The env settings from what callers pass: `None` (the paper's defaults), a dict of the `[env]`
/// table's keys (`robot`, `sensors`, `reward`, `on_collision`), or a path to an experiment TOML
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

fn pose_tuple(p: Pose2) -> (f32, f32, f32) {
    (p.x, p.y, p.theta)
}

pub(crate) fn seed_value(seed: &Bound<'_, PyAny>) -> PyResult<u64> {
    arrays::integer(seed, "seed", |v| {
        argument_error(format!("seed must be an integer in 0..2**64, got {v}"))
    })
}

/// The most worlds a `VecEnv` holds. A world takes about 21 KiB on the paper map, so this is
/// about 1.4 GiB; without a cap, `VecEnv(10**12)` was killed by the kernel for want of memory.
pub const MAX_WORLDS: usize = 65_536;

/// One robot in one world: the paper's MDP with observations as numpy arrays.
///
/// `map` is a built-in name, a path to a map TOML file or an `rlnn.Map` (None: the `paper` map);
/// `config` is None, a dict of env settings (`robot`, `sensors`, `reward`, `on_collision`) or a
/// path to an experiment TOML file; `seed` seeds the sensor-noise RNG (None: seed 0).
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
    #[pyo3(signature = (map = None, config = None, seed = None))]
    fn new(
        map: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyEnv> {
        let map = match map {
            Some(m) if !m.is_none() => resolve_map(m)?,
            _ => guarded(|| Map::builtin("paper").or_raise())?,
        };
        let config = env_config(config)?;
        let seed = seed.map(seed_value).transpose()?;
        guarded(|| {
            let mut env = Env::new(&map, &config).or_raise()?;
            env.reset(seed);
            Ok(PyEnv { env, map })
        })
    }

    /// Put the robot at its start pose; a seed reseeds the sensor noise. Returns the observation:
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

    /// Hold action `action` (0..=4: FORWARD, RIGHT FORWARD, LEFT FORWARD, RIGHT ROTATION, LEFT
    /// ROTATION) for one control step. Returns `(obs, reward, collided, info)`; `info` holds
    /// `pose` (x, y, theta), `steps` since the reset, `terminated` (only with `on_collision =
    /// "end-episode"`) and `collision_pose` (where the refused move started, or None).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let index = arrays::action(action)?;
        let (obs, out, steps) = guarded(|| {
            let (obs, out) = self.env.step(Action::ALL[index]);
            Ok((PyArray1::from_slice(py, obs), out, self.env.steps()))
        })?;
        // Interned keys: this runs once per step, and a fresh key string costs as much as a value.
        let info = PyDict::new(py);
        info.set_item(intern!(py, "pose"), pose_tuple(out.pose))?;
        info.set_item(intern!(py, "steps"), steps)?;
        info.set_item(intern!(py, "terminated"), out.terminated)?;
        info.set_item(
            intern!(py, "collision_pose"),
            out.collision_pose.map(pose_tuple),
        )?;
        (obs, out.reward as f64, out.collided, info).into_pyobject(py)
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

    /// Steps since the last reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.env.steps()
    }

    /// Number of readings in an observation (one per sensor).
    #[getter]
    fn observation_size(&self) -> usize {
        self.env.observation_len()
    }

    /// Number of actions (5).
    #[getter]
    fn num_actions(&self) -> usize {
        Action::COUNT
    }

    /// The robot body's radius in metres.
    #[getter]
    fn robot_radius(&self) -> f32 {
        self.env.config().robot.radius()
    }

    /// The env settings in force, as a dict (`robot`, `sensors`, `reward`, `on_collision`).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serialize_to_py(py, self.env.config())
    }

    /// The map.
    #[getter]
    fn map(&self) -> PyMap {
        PyMap {
            inner: self.map.clone(),
        }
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

/// `n` worlds of the same map and settings, stepped together: `step(actions)` takes an int array
/// of shape `(n,)` and returns numpy arrays, with no Python loop per world and the work spread
/// over cores with the GIL released. World `i` is seeded `seed + i` (seed None: 0). `n` is 1 to
/// 65,536. Built already reset, and with no `close()`, as `Env`.
#[pyclass(module = "rlnn", name = "VecEnv")]
pub struct PyVecEnv {
    worlds: Worlds,
    map: Map,
    obs_len: usize,
}

/// The state of all worlds as numpy arrays: observations `(n, obs)`, poses `(n, 3)`, steps `(n,)`.
struct Gathered<'py> {
    obs: Bound<'py, PyAny>,
    poses: Bound<'py, PyAny>,
    steps: Bound<'py, PyArray1<u64>>,
}

impl PyVecEnv {
    /// Observations, poses and step counts of all worlds as numpy arrays, and the outcomes of
    /// the last operation.
    fn gather<'py>(&self, py: Python<'py>) -> PyResult<(Gathered<'py>, Vec<Outcome>)> {
        let n = self.worlds.len();
        let all = self.worlds.gather(self.obs_len);
        // One numpy object per 2-D array (from_vec + reshape would make a view on a 1-D one).
        let matrix = |cols: usize, values: Vec<f32>| {
            Array2::from_shape_vec((n, cols), values)
                .map(|a| PyArray2::from_owned_array(py, a).into_any())
                .map_err(|e| argument_error(e.to_string()))
        };
        let gathered = Gathered {
            obs: matrix(self.obs_len, all.obs)?,
            poses: matrix(3, all.poses)?,
            steps: PyArray1::from_vec(py, all.steps),
        };
        Ok((gathered, all.outcomes))
    }

    /// Per-world seeds from `None`, an int (world i: seed + i) or a sequence of n ints.
    fn seeds(&self, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<u64>>> {
        let n = self.worlds.len();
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
}

/// A `VecEnv` stepped or reset from a second thread while a call runs (the GIL is released
/// during it): PyO3's own message was a bare "Already borrowed".
fn in_use(_: pyo3::pycell::PyBorrowMutError) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err(
        "this VecEnv is in use by another thread (a step or reset is running); give each thread its own VecEnv, or hold a lock around its calls",
    )
}

#[pymethods]
impl PyVecEnv {
    #[new]
    #[pyo3(signature = (n, map = None, config = None, seed = None))]
    fn new(
        py: Python<'_>,
        n: &Bound<'_, PyAny>,
        map: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyVecEnv> {
        let worlds = |v: &str| {
            argument_error(format!(
                "a VecEnv needs at least 1 world and at most {MAX_WORLDS}, got n = {v}"
            ))
        };
        let n: usize = arrays::integer(n, "n", |v| worlds(&v))?;
        if n == 0 || n > MAX_WORLDS {
            return Err(worlds(&n.to_string()));
        }
        let map = match map {
            Some(m) if !m.is_none() => resolve_map(m)?,
            _ => guarded(|| Map::builtin("paper").or_raise())?,
        };
        let config = env_config(config)?;
        let base = seed.map(seed_value).transpose()?.unwrap_or(0);
        // Built one after the other on this thread, so each shard's worlds lie together in memory:
        // built in parallel, neighbouring worlds of different shards shared cache lines, and
        // stepping the shards on two cores ran at 1.3x instead of 1.9x.
        let envs = detach_guarded(py, || {
            (0..n as u64)
                .map(|i| {
                    let mut env = Env::new(&map, &config)?;
                    env.reset(Some(base.wrapping_add(i)));
                    Ok(env)
                })
                .collect::<rlnn_core::Result<Vec<Env>>>()
        })?
        .or_raise()?;
        let obs_len = envs[0].observation_len();
        Ok(PyVecEnv {
            worlds: Worlds::new(envs),
            map,
            obs_len,
        })
    }

    /// Number of worlds.
    #[getter]
    fn num_envs(&self) -> usize {
        self.worlds.len()
    }

    fn __len__(&self) -> usize {
        self.worlds.len()
    }

    /// Number of readings in one world's observation.
    #[getter]
    fn observation_size(&self) -> usize {
        self.obs_len
    }

    /// Number of actions (5).
    #[getter]
    fn num_actions(&self) -> usize {
        Action::COUNT
    }

    /// Reset worlds to their start pose and return all observations, shape `(n, obs)` float32.
    ///
    /// `seed`: None (keep each world's noise RNG), an int (world i reseeded `seed + i`) or one
    /// seed per world. `mask`: a bool array of shape `(n,)`; only worlds where it is True are
    /// reset (None: all), the others keep their state.
    #[pyo3(signature = (seed = None, mask = None))]
    fn reset<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        mask: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut guard = slf.try_borrow_mut().map_err(in_use)?;
        let this: &mut PyVecEnv = &mut guard; // a plain &mut is Send, for the detached work
        let n = this.worlds.len();
        let seeds = this.seeds(seed)?;
        let mask = mask
            .filter(|m| !m.is_none())
            .map(|m| arrays::mask(m, "mask", n))
            .transpose()?;
        let op = Op::Reset { seeds, mask };
        detach_guarded(py, || this.worlds.apply(op))?;
        Ok(this.gather(py)?.0.obs)
    }

    /// Step every world with its action: `actions` is an int64 (or int32) array of shape `(n,)`
    /// with values in 0..=4. Returns `(obs (n, obs) float32, rewards (n,) float32, collided (n,)
    /// bool, infos)`; `infos` is a dict of arrays: `pose (n, 3) float32`, `steps (n,) uint64`,
    /// `terminated (n,) bool` (only with `on_collision = "end-episode"`).
    ///
    /// `reset`, a bool array of shape `(n,)`, resets the worlds where it is True instead of
    /// stepping them (their reward is 0 and `collided` False): Gymnasium's next-step autoreset.
    #[pyo3(signature = (actions, reset = None))]
    fn step<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        reset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let mut guard = slf.try_borrow_mut().map_err(in_use)?;
        let this: &mut PyVecEnv = &mut guard; // a plain &mut is Send, for the detached work
        let n = this.worlds.len();
        let actions = arrays::actions(actions, n)?;
        let reset = reset
            .filter(|m| !m.is_none())
            .map(|m| arrays::mask(m, "reset", n))
            .transpose()?;
        let op = Op::Step { actions, reset };
        detach_guarded(py, || this.worlds.apply(op))?;
        let (Gathered { obs, poses, steps }, results) = this.gather(py)?;
        let rewards: Vec<f32> = results.iter().map(|r| r.0).collect();
        let collided: Vec<bool> = results.iter().map(|r| r.1).collect();
        let terminated: Vec<bool> = results.iter().map(|r| r.2).collect();
        let infos = PyDict::new(py);
        infos.set_item("pose", poses)?;
        infos.set_item("steps", steps)?;
        infos.set_item("terminated", PyArray1::from_vec(py, terminated))?;
        (
            obs,
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, collided),
            infos,
        )
            .into_pyobject(py)
    }

    /// The current observations, shape `(n, obs)` float32 (a copy).
    #[getter]
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.gather(py)?.0.obs)
    }

    /// The robots' poses, shape `(n, 3)` float32: x, y, theta.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.gather(py)?.0.poses)
    }

    /// Steps since each world's last reset, shape `(n,)` uint64.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u64>>> {
        Ok(self.gather(py)?.0.steps)
    }

    /// The env settings in force, as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let config = self
            .worlds
            .with_world(0, |env| env.config().clone())
            .expect("at least 1 world");
        serialize_to_py(py, &config)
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
        &mut self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let n = self.worlds.len();
        let out_of_range =
            |v: &str| argument_error(format!("world index {v} is out of range 0..{n}"));
        let index: usize = arrays::integer(index, "index", |v| out_of_range(&v))?;
        let distances = guarded(|| {
            self.worlds
                .with_world(index, |env| env.sensor_distances())
                .ok_or_else(|| out_of_range(&index.to_string()))
        })?;
        Ok(PyArray1::from_vec(py, distances))
    }

    fn __repr__(&self) -> String {
        format!("VecEnv(n={}, map={:?})", self.worlds.len(), self.map.name)
    }
}
