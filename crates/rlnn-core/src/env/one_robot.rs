//! [`Env`]: one robot in one world, the one-robot view of a [`Swarm`], and its state.

use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::{ActionSpace, EnvConfig, Move, StepOutcome};
use crate::observation::ObservationLayout;
use crate::swarm::{Swarm, SwarmRobotState};
use crate::task::{Episode, GoalTaskState, TaskConfig};
use crate::world::{Action, Map, MoversState, Pose2, World};
use crate::{Real, Result, refuse_if};

/// The part of an env that changes as it runs: enough to continue bit-identically.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvState {
    /// The robot's pose.
    pub pose: Pose2,
    /// Steps since the last reset.
    pub steps: u64,
    /// The sensor-noise RNG.
    pub rng: Pcg64,
    /// The last observation (with its noise, which cannot be drawn again, and its stacked
    /// history).
    pub observation: Vec<Real>,
}

/// One robot in one world: a [`Swarm`] of one.
pub struct Env {
    swarm: Swarm,
}

impl Env {
    /// The env of `map` with `config`; validates both (the start pose against this robot's size).
    pub fn new(map: &Map, config: &EnvConfig) -> Result<Env> {
        Env::with_task(map, config, &TaskConfig::default())
    }

    /// [`Env::new`] with a task: under a goal task the robot runs episodes towards goals (see
    /// [`crate::task`]); [`Env::reset`] begins a new one. Validates all three.
    pub fn with_task(map: &Map, config: &EnvConfig, task: &TaskConfig) -> Result<Env> {
        config.validate("env")?;
        task.validate("task")?;
        refuse_if(config.robots != 1, "env.robots", || {
            format!(
                "an Env holds one robot, got {}; several robots share a world in a Swarm \
                 (rlnn.Swarm, rlnn.envs.MultiRobotEnv)",
                config.robots
            )
        })?;
        Ok(Env {
            swarm: Swarm::with_valid_task(map, config, task, 1)?,
        })
    }

    /// Put the robot at its start pose and the moving obstacles where the map places them;
    /// `Some(seed)` reseeds the sensor-noise RNG and the movers' random walks.
    pub fn reset(&mut self, seed: Option<u64>) -> &[Real] {
        self.swarm.reset(seed);
        self.swarm.observation(0)
    }

    /// Hold `action` for one control step. The moving obstacles move over the same step, and
    /// the robot collides if its new pose touches anything where it now is: a mover that runs
    /// into a standing robot is a collision too. A collision sends the robot back to its start,
    /// which movers never cross (the map's validation and their reflections see to it).
    ///
    /// `action` is one of the paper's patterns by name: under `env.actions.list`, the list's
    /// action of that name, the step [`Env::step_index`] takes with its index (and the index
    /// the observation's last action marks). A list without the name, or continuous actions,
    /// is an error naming the pattern, and nothing moves.
    pub fn step(&mut self, action: Action) -> Result<(&[Real], StepOutcome)> {
        let m = self.swarm.actions().of_pattern(action)?;
        Ok(self.step_move(m))
    }

    /// Step with a discrete action's index (0..5 for the paper's patterns, else an index of
    /// `env.actions.list`), as learners and bindings give it.
    pub fn step_index(&mut self, action: usize) -> Result<(&[Real], StepOutcome)> {
        let m = self.swarm.actions().of_index(action)?;
        Ok(self.step_move(m))
    }

    /// Step with a continuous action, two numbers in [-1, 1] read as `env.actions.mode` says
    /// (clipped to the range; a NaN or infinite number is refused, and nothing moves).
    pub fn step_continuous(&mut self, action: [Real; 2]) -> Result<(&[Real], StepOutcome)> {
        let m = self.swarm.actions().of_continuous(action)?;
        Ok(self.step_move(m))
    }

    /// Step with a move already resolved from this env's actions.
    pub(crate) fn step_move(&mut self, m: Move) -> (&[Real], StepOutcome) {
        let outcome = self.swarm.step_with(|_, _| m)[0];
        (self.swarm.observation(0), outcome)
    }

    /// The actions: what each one drives and pays.
    pub fn actions(&self) -> &ActionSpace {
        self.swarm.actions()
    }

    /// The current observation: the readings in [0, 1], then what `env.observation` adds
    /// (older readings, their changes), as [`Env::observation_layout`] lays it out.
    pub fn observation(&self) -> &[Real] {
        self.swarm.observation(0)
    }

    /// The name, source, sensor angle, unit and scale of every observation entry, in order.
    pub fn observation_layout(&self) -> ObservationLayout {
        self.swarm.observation_layout()
    }

    /// The robot's pose.
    pub fn pose(&self) -> Pose2 {
        self.swarm.pose(0)
    }

    /// Steps since the last reset.
    pub fn steps(&self) -> u64 {
        self.swarm.steps()
    }

    /// Entries per observation: the readings (one per IR sensor or LiDAR beam) times
    /// `env.observation.history`, plus one delta per reading with `deltas`, then a goal task's
    /// three goal entries.
    pub fn observation_len(&self) -> usize {
        self.swarm.observation_len()
    }

    /// The configuration in force.
    pub fn config(&self) -> &EnvConfig {
        self.swarm.config()
    }

    /// The start pose.
    pub fn start(&self) -> Pose2 {
        self.swarm.starts()[0]
    }

    /// Teleport the robot to `pose` if its body fits there (for tests, demos and custom
    /// starts); returns whether it moved. The observation is refreshed.
    pub fn set_pose(&mut self, pose: Pose2) -> bool {
        self.swarm.set_pose(0, pose)
    }

    /// Whether the robot's body at `pose` overlaps nothing.
    pub fn robot_fits(&self, pose: Pose2) -> bool {
        !self.world().robot_overlaps(pose)
    }

    /// Whether the robot's body at `pose` overlaps no wall and no static obstacle, wherever
    /// the moving obstacles are.
    pub fn robot_fits_among_static(&self, pose: Pose2) -> bool {
        !self.world().robot_overlaps_static(pose)
    }

    /// Distances in metres from the body's surface along each reading's rays, without noise:
    /// what drawings show (the sensors' reach past the surface, IR `range` or a LiDAR's
    /// `range_m` less the radius, means nothing seen).
    pub fn sensor_distances(&mut self) -> Vec<Real> {
        self.swarm.sensor_distances(0)
    }

    /// The state to save for a later [`Env::restore`].
    pub fn state(&self) -> EnvState {
        EnvState::of_robot(self.swarm.steps(), &self.swarm.robot_state(0))
    }

    /// Continue from a saved state (of an env on the same map and config).
    pub fn restore(&mut self, state: &EnvState) {
        self.swarm.restore_robot(0, state.steps, &state.robot());
    }

    /// The moving obstacles' state, to save; `None` in a static world.
    pub fn movers_state(&self) -> Option<MoversState> {
        self.world().movers_state()
    }

    /// Continue the moving obstacles from a saved state (of an env on the same map).
    pub fn restore_movers(&mut self, state: &MoversState) {
        self.swarm.restore_movers(state);
    }

    /// The underlying world.
    pub fn world(&self) -> &World {
        self.swarm.world()
    }

    /// The goal task's episode; `None` under the wander task. Its shortest path is searched on
    /// the first call of the episode ([`Env::episode_start_and_goal`] and
    /// [`Env::goal_distance`] need none).
    pub fn episode(&self) -> Option<Episode> {
        self.swarm.episode(0)
    }

    /// The goal task's episode's start and goal `[x, y]`; `None` under the wander task. Needs
    /// no search.
    pub fn episode_start_and_goal(&self) -> Option<(Pose2, [Real; 2])> {
        self.swarm.episode_start_and_goal(0)
    }

    /// The robot centre's distance to the goal in metres; `None` under the wander task. Needs
    /// no search.
    pub fn goal_distance(&self) -> Option<Real> {
        self.swarm.goal_distance(0)
    }

    /// Under a goal task, begin the next episode (a new start and goal) and return its first
    /// observation, keeping the sensor noise and movers going; under the wander task, the
    /// observation as it is.
    pub fn restart_episode(&mut self) -> &[Real] {
        self.swarm.restart_episode(0);
        self.swarm.observation(0)
    }

    /// A goal task's state, to save with [`Env::state`]; `None` under the wander task.
    pub fn task_state(&self) -> Option<GoalTaskState> {
        self.swarm.task_state()
    }

    /// Continue a goal task's episode and streams from a saved state.
    pub fn restore_task(&mut self, state: &GoalTaskState) -> Result<()> {
        self.swarm.restore_task(state)
    }

    /// The one-robot swarm this env is.
    pub fn swarm(&self) -> &Swarm {
        &self.swarm
    }
}

impl EnvState {
    /// The state of a swarm's robot, `steps` into its episode.
    pub(crate) fn of_robot(steps: u64, robot: &SwarmRobotState) -> EnvState {
        EnvState {
            pose: robot.pose,
            steps,
            rng: robot.rng.clone(),
            observation: robot.observation.clone(),
        }
    }

    /// The robot's part of it.
    pub(crate) fn robot(&self) -> SwarmRobotState {
        SwarmRobotState {
            pose: self.pose,
            rng: self.rng.clone(),
            observation: self.observation.clone(),
        }
    }
}
