//! What `rlnn.Env` and `rlnn.Swarm` both show of their world, written once: each class says
//! where its swarm and map are ([`WorldView`]), and [`world_view_getters!`] gives it the
//! getters.

use rlnn_core::swarm::Swarm;
use rlnn_core::world::Map;

/// A class over one world: its robots (an `Env` is a swarm of one) and its map.
pub(crate) trait WorldView {
    fn swarm(&self) -> &Swarm;
    fn world_map(&self) -> &Map;
}

/// Each moving obstacle's reference point now, in obstacle order.
pub(crate) fn mover_positions(swarm: &Swarm) -> Vec<[f32; 2]> {
    swarm.world().mover_positions().map(|(_, p)| p).collect()
}

/// Where the map places each moving obstacle's reference point, in obstacle order.
pub(crate) fn mover_origins(map: &Map) -> Vec<[f32; 2]> {
    map.obstacles
        .iter()
        .filter(|o| o.motion().is_some())
        .map(|o| o.reference_point())
        .collect()
}

/// The getters of a [`WorldView`] class, as a `#[pymethods]` block of its own.
macro_rules! world_view_getters {
    ($class:ty) => {
        #[pyo3::pymethods]
        impl $class {
            /// Steps since the last reset.
            #[getter]
            fn steps(&self) -> u64 {
                $crate::world_view::WorldView::swarm(self).steps()
            }

            /// Number of entries in one robot's observation (one per sensor reading, times
            /// `env.observation.history`, plus the deltas, then a goal task's three goal entries).
            #[getter]
            fn observation_size(&self) -> usize {
                $crate::world_view::WorldView::swarm(self).observation_len()
            }

            /// Every entry of an observation, in order: a dict each of `name` (`ir3`,
            /// `ir3_prev1`, `d_ir3`, `beam17`), `source` (`sensor`, `history`, `delta`),
            /// `reading` (the sensor reading's index), `age` (steps ago), `angle_deg`, `unit`
            /// and `scale`.
            #[getter]
            fn observation_layout<'py>(
                &self,
                py: pyo3::Python<'py>,
            ) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::PyAny>> {
                $crate::convert::serialize_to_py(
                    py,
                    &$crate::world_view::WorldView::swarm(self)
                        .observation_layout()
                        .entries,
                )
            }

            /// Number of discrete actions (5, the paper's, unless `env.actions.list` replaces
            /// them; 0 under continuous actions).
            #[getter]
            fn num_actions(&self) -> usize {
                $crate::world_view::WorldView::swarm(self).actions().len()
            }

            /// "discrete" (an action is an index) or "continuous" (two numbers in [-1, 1]).
            #[getter]
            fn action_kind(&self) -> &'static str {
                $crate::world_view::WorldView::swarm(self)
                    .actions()
                    .kind()
                    .name()
            }

            /// The discrete actions' names in index order: the paper's five, or those of
            /// `env.actions.list` (empty under continuous actions).
            #[getter]
            fn action_labels(&self) -> Vec<String> {
                $crate::world_view::WorldView::swarm(self)
                    .actions()
                    .names()
                    .to_vec()
            }

            /// The robot body's radius in metres.
            #[getter]
            fn robot_radius(&self) -> f32 {
                $crate::world_view::WorldView::swarm(self)
                    .config()
                    .robot
                    .radius()
            }

            /// Each reading's bearing in degrees from the heading, counter-clockwise: the IR
            /// sensors' angles, or the LiDAR's beams.
            #[getter]
            fn sensor_angles_deg(&self) -> Vec<f32> {
                $crate::world_view::WorldView::swarm(self)
                    .config()
                    .sensors
                    .reading_angles_deg()
            }

            /// How far a reading sees past the body's surface in metres: what
            /// `sensor_distances` gives when nothing is in range, and the reach a drawing shows.
            #[getter]
            fn sensor_reach(&self) -> f32 {
                let config = $crate::world_view::WorldView::swarm(self).config();
                config.sensors.reach_from_surface(config.robot.radius())
            }

            /// Under a goal task, the distance in metres from the goal within which a robot's
            /// centre reaches it (`task.goal.radius`); None under the wander task.
            #[getter]
            fn goal_radius(&self) -> Option<f32> {
                let swarm = $crate::world_view::WorldView::swarm(self);
                swarm
                    .has_goal_task()
                    .then(|| swarm.task_config().goal.radius)
            }

            /// The env settings in force, as a dict (`robot`, `sensors`, `actions`, `reward`, `on_collision`).
            #[getter]
            fn config<'py>(
                &self,
                py: pyo3::Python<'py>,
            ) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::PyAny>> {
                $crate::convert::serialize_to_py(
                    py,
                    $crate::world_view::WorldView::swarm(self).config(),
                )
            }

            /// The map.
            #[getter]
            fn map(&self) -> $crate::maps::PyMap {
                $crate::maps::PyMap {
                    inner: $crate::world_view::WorldView::world_map(self).clone(),
                }
            }

            /// The indices in `map.obstacles` of the moving obstacles, in the order of
            /// `mover_positions` (empty on a static map).
            #[getter]
            fn mover_indices(&self) -> Vec<usize> {
                $crate::world_view::WorldView::swarm(self)
                    .world()
                    .mover_positions()
                    .map(|(i, _)| i)
                    .collect()
            }

            /// Where each moving obstacle is now: float32 `(movers, 2)`, the `[x, y]` of its
            /// reference point (a circle's or box's centre, a wall's midpoint, a polygon's
            /// vertex mean).
            fn mover_positions<'py>(
                &self,
                py: pyo3::Python<'py>,
            ) -> pyo3::Bound<'py, numpy::PyArray2<f32>> {
                $crate::env::points_array(
                    py,
                    &$crate::world_view::mover_positions($crate::world_view::WorldView::swarm(
                        self,
                    )),
                )
            }

            /// Where the map places each moving obstacle's reference point (its position at a
            /// reset): float32 `(movers, 2)`. A drawing moves obstacle `mover_indices[k]` by
            /// `mover_positions()[k] - mover_origins[k]`.
            #[getter]
            fn mover_origins<'py>(
                &self,
                py: pyo3::Python<'py>,
            ) -> pyo3::Bound<'py, numpy::PyArray2<f32>> {
                $crate::env::points_array(
                    py,
                    &$crate::world_view::mover_origins($crate::world_view::WorldView::world_map(
                        self,
                    )),
                )
            }
        }
    };
}
pub(crate) use world_view_getters;
