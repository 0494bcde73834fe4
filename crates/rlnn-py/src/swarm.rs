//! `rlnn.Swarm`: several robots in one world, stepped together in one call with the GIL
//! released; the PettingZoo env (`rlnn.envs.MultiRobotEnv`) is built on it.

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rlnn_core::env::ActionKind;
use rlnn_core::swarm::Swarm;
use rlnn_core::world::{Map, Pose2};

use crate::arrays;
use crate::env::{env_and_task, map_or_paper, points_array, seed_value};
use crate::errors::{CoreResultExt, detach_guarded, guarded};
use crate::world_view::{WorldView, mover_positions, world_view_getters};

/// `robots` robots in one world: each senses the walls, the obstacles and the other robots, and
/// a contact between two robots is a collision for both.
///
/// `map` is a built-in name, a path or an `rlnn.Map` listing at least `robots` starts
/// (`[[starts]]`; any number under a goal task whose starts are sampled); `config`, `seed` and
/// `task` are as for `rlnn.Env`. In a step the robots move
/// one after another in start order; one that collides goes back to its start, or, if a robot
/// stands there, to the free start nearest it (staying where it was when none is free). Under a
/// goal task every robot runs its own episodes towards its own goal; one whose episode ended
/// goes on (and is scored) until `restart_episode(k)` begins its next.
#[pyclass(module = "rlnn", name = "Swarm")]
pub struct PySwarm {
    swarm: Swarm,
    map: Map,
}

/// Poses as a float32 `(poses, 3)` array of x, y, theta rows.
pub(crate) fn poses_array<'py>(
    py: Python<'py>,
    poses: impl Iterator<Item = Pose2>,
) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = poses.flat_map(|p| [p.x, p.y, p.theta]).collect();
    let rows = flat.len() / 3;
    PyArray2::from_owned_array(
        py,
        Array2::from_shape_vec((rows, 3), flat).expect("three values a pose"),
    )
}

impl PySwarm {
    fn observations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let n = self.swarm.observation_len();
        let flat: Vec<f32> = (0..self.swarm.robot_count())
            .flat_map(|k| self.swarm.observation(k).iter().copied())
            .collect();
        let rows = self.swarm.robot_count();
        PyArray2::from_owned_array(
            py,
            Array2::from_shape_vec((rows, n), flat).expect("one row a robot"),
        )
    }

    fn goals<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f32>>> {
        let goals: Option<Vec<[f32; 2]>> = (0..self.swarm.robot_count())
            .map(|k| self.swarm.episode_start_and_goal(k).map(|(_, g)| g))
            .collect();
        goals.map(|g| points_array(py, &g))
    }

    fn goal_distances<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f32>>> {
        let distances: Option<Vec<f32>> = (0..self.swarm.robot_count())
            .map(|k| self.swarm.goal_distance(k))
            .collect();
        distances.map(|d| PyArray1::from_vec(py, d))
    }

    fn poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        poses_array(
            py,
            (0..self.swarm.robot_count()).map(|k| self.swarm.pose(k)),
        )
    }
}

#[pymethods]
impl PySwarm {
    #[new]
    #[pyo3(signature = (map = None, robots = None, config = None, seed = None, task = None))]
    fn new(
        map: Option<&Bound<'_, PyAny>>,
        robots: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        task: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PySwarm> {
        let map = map_or_paper(map)?;
        let robots: usize = match robots {
            Some(r) if !r.is_none() => arrays::integer(r, "robots", |v| {
                crate::errors::argument_error(format!("robots must be a positive integer, got {v}"))
            })?,
            _ => 2,
        };
        let (config, task) = env_and_task(config, task)?;
        let seed = seed.map(seed_value).transpose()?;
        guarded(|| {
            let mut swarm = Swarm::with_task(&map, &config, &task, robots).or_raise()?;
            swarm.reset(seed);
            Ok(PySwarm { swarm, map })
        })
    }

    /// Put every robot at its start and the movers where the map places them; a seed reseeds
    /// the sensor noise and the movers' random walks. Returns the observations, float32
    /// `(robots, sensors)`.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let seed = seed.map(seed_value).transpose()?;
        guarded(|| {
            self.swarm.reset(seed);
            Ok(())
        })?;
        Ok(self.observations(py))
    }

    /// Step every robot with its action (`actions`: one integer 0..=4 per robot). Returns
    /// `(obs, rewards, collided, info)`: float32 `(robots, sensors)`, float32 and bool
    /// `(robots,)`; `info` holds `robot_collision` and `terminated` (bool `(robots,)`),
    /// `pose` (float32 `(robots, 3)`), `steps`, on a map with movers `mover_positions`, and
    /// under a goal task `truncated` and `is_success` (bool `(robots,)`: the episode ran
    /// `max_steps`; the goal reached this step), `goal_distance` (float32 `(robots,)`, metres)
    /// and `goal` (float32 `(robots, 2)`).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.swarm.robot_count();
        let swarm: &mut Swarm = &mut self.swarm; // a plain &mut is Send, for the detached work
        let outcomes = if swarm.actions().kind() == ActionKind::Continuous {
            let actions = arrays::continuous_actions(actions, n)?;
            detach_guarded(py, || swarm.step_continuous(&actions).map(|o| o.to_vec()))?
        } else {
            let actions = arrays::actions(actions, n, swarm.actions())?;
            detach_guarded(py, || swarm.step(&actions).map(|o| o.to_vec()))?
        }
        .or_raise()?;
        let rewards: Vec<f32> = outcomes.iter().map(|o| o.reward).collect();
        let collided: Vec<bool> = outcomes.iter().map(|o| o.collided).collect();
        let info = PyDict::new(py);
        info.set_item(
            "robot_collision",
            PyArray1::from_vec(py, outcomes.iter().map(|o| o.robot_collision).collect()),
        )?;
        info.set_item(
            "terminated",
            PyArray1::from_vec(py, outcomes.iter().map(|o| o.terminated).collect()),
        )?;
        info.set_item("pose", self.poses(py))?;
        info.set_item("steps", self.swarm.steps())?;
        if self.swarm.has_goal_task() {
            let success = outcomes.iter().map(|o| o.terminated && !o.collided);
            let truncated = outcomes.iter().map(|o| o.truncated);
            info.set_item("truncated", PyArray1::from_vec(py, truncated.collect()))?;
            info.set_item("is_success", PyArray1::from_vec(py, success.collect()))?;
            info.set_item("goal_distance", self.goal_distances(py))?;
            info.set_item("goal", self.goals(py))?;
        }
        if self.swarm.world().mover_count() > 0 {
            info.set_item(
                "mover_positions",
                points_array(py, &mover_positions(&self.swarm)),
            )?;
        }
        (
            self.observations(py),
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, collided),
            info,
        )
            .into_pyobject(py)
    }

    /// Number of robots.
    #[getter]
    fn robots(&self) -> usize {
        self.swarm.robot_count()
    }

    /// The current observations, float32 `(robots, sensors)` (a copy).
    #[getter]
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.observations(py)
    }

    /// Every robot's pose, float32 `(robots, 3)`: x, y (metres), theta (radians).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.poses(py)
    }

    /// The starts robots return to, float32 `(starts, 3)`; robot `k`'s own is row `k`.
    #[getter]
    fn starts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        poses_array(py, self.swarm.starts().iter().copied())
    }

    /// Robot `k`'s distances in metres along each sensor ray, without noise.
    fn sensor_distances<'py>(
        &mut self,
        py: Python<'py>,
        k: usize,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        self.check_robot(k)?;
        Ok(PyArray1::from_vec(py, self.swarm.sensor_distances(k)))
    }

    /// The task's kind: "wander" or "goal".
    #[getter]
    fn task(&self) -> &'static str {
        self.swarm.task_config().kind.name()
    }

    /// Under a goal task, every robot's goal `(x, y)` in metres, float32 `(robots, 2)`; None
    /// under the wander task.
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f32>>> {
        self.goals(py)
    }

    /// Under a goal task, every robot centre's distance to its goal in metres, float32
    /// `(robots,)`; None under the wander task.
    #[getter]
    fn goal_distance<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f32>>> {
        self.goal_distances(py)
    }

    /// Under a goal task, begin robot `k`'s next episode (a new goal, and a new start if
    /// starts are sampled) at that episode's start, the others going on; returns its first
    /// observation. Under the wander task it changes nothing and returns the observation.
    fn restart_episode<'py>(
        &mut self,
        py: Python<'py>,
        k: usize,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        self.check_robot(k)?;
        guarded(|| {
            self.swarm.restart_episode(k);
            Ok(PyArray1::from_slice(py, self.swarm.observation(k)))
        })
    }

    /// Teleport robot `k` to `(x, y, theta)` if its body fits there; returns whether it moved.
    fn set_pose(&mut self, k: usize, x: f32, y: f32, theta: f32) -> PyResult<bool> {
        self.check_robot(k)?;
        guarded(|| Ok(self.swarm.set_pose(k, Pose2::new(x, y, theta))))
    }

    fn __repr__(&self) -> String {
        format!(
            "Swarm(map={:?}, robots={}, steps={})",
            self.map.name,
            self.swarm.robot_count(),
            self.swarm.steps()
        )
    }
}

impl PySwarm {
    fn check_robot(&self, k: usize) -> PyResult<()> {
        if k >= self.swarm.robot_count() {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "robot {k} out of range: this swarm has {} robots",
                self.swarm.robot_count()
            )));
        }
        Ok(())
    }
}

impl WorldView for PySwarm {
    fn swarm(&self) -> &Swarm {
        &self.swarm
    }

    fn world_map(&self) -> &Map {
        &self.map
    }
}

world_view_getters!(PySwarm);
