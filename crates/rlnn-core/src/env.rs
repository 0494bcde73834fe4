//! The MDP the learner sees: observations are IR readings, actions the five motion patterns,
//! rewards those of paper eq. 5. [`Env`] is the one-robot view of a [`Swarm`], which holds the
//! step: one MDP, however many robots share the world.

use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::sensors::SensorConfig;
use crate::swarm::{Swarm, SwarmRobotState};
pub use crate::world::Action;
use crate::world::{Map, MoversState, Pose2, RobotConfig, World};
use crate::{KeyDocs, Real, Result, refuse_if};

/// Rewards of paper eq. 5, per action.
///
/// Eq. 5 pays "0.02 for forward action" and "-0.01 for rotation action" without saying which of
/// the five motion patterns count as forward: `forward` and `rotation` set the classes, and the
/// optional per-action keys override them for one action (absent: the class's value).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// For FORWARD, and RIGHT FORWARD and LEFT FORWARD unless set apart [eq. 5: +0.02 for forward
    /// action].
    pub forward: Real,
    /// For RIGHT ROTATION and LEFT ROTATION unless set apart [eq. 5: -0.01 for rotation action].
    pub rotation: Real,
    /// For a collision, instead of the above [eq. 5: -1.00].
    ///
    /// A collision is a move that would hit a wall or an obstacle.
    pub collision: Real,
    /// For RIGHT FORWARD (absent: env.reward.forward).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_forward: Option<Real>,
    /// For LEFT FORWARD (absent: env.reward.forward).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_forward: Option<Real>,
    /// For RIGHT ROTATION (absent: env.reward.rotation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_rotation: Option<Real>,
    /// For LEFT ROTATION (absent: env.reward.rotation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_rotation: Option<Real>,
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            forward: 0.02,
            rotation: -0.01,
            collision: -1.0,
            right_forward: None,
            left_forward: None,
            right_rotation: None,
            left_rotation: None,
        }
    }
}

impl RewardConfig {
    /// The reward of a move by `action` that does not collide.
    pub fn of(&self, action: Action) -> Real {
        let own = match action {
            Action::Forward => None,
            Action::RightForward => self.right_forward,
            Action::LeftForward => self.left_forward,
            Action::RightRotation => self.right_rotation,
            Action::LeftRotation => self.left_rotation,
        };
        own.unwrap_or(if action.is_forward() {
            self.forward
        } else {
            self.rotation
        })
    }

    /// Every key with its value, absent per-action keys left out: what validation checks.
    fn entries(&self) -> impl Iterator<Item = (&'static str, Real)> {
        [
            ("forward", Some(self.forward)),
            ("rotation", Some(self.rotation)),
            ("collision", Some(self.collision)),
            ("right_forward", self.right_forward),
            ("left_forward", self.left_forward),
            ("right_rotation", self.right_rotation),
            ("left_rotation", self.left_rotation),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, v)))
    }
}

/// What happens after a collision.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, KeyDocs)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum CollisionResponse {
    /// The robot goes back to its start pose and carries on (paper 3.3, step 7).
    #[default]
    ResetToStart,
    /// The move is refused: the robot stays where it was.
    StayInPlace,
    /// The move is refused and the step reports `terminated`; call `reset` to go on.
    EndEpisode,
}

/// Everything about the simulated robot and its rewards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// The robot [4.2].
    pub robot: RobotConfig,
    /// The range sensors: the IR ring [4.1] (the default) or a 2D LiDAR.
    pub sensors: SensorConfig,
    /// Rewards [eq. 5].
    pub reward: RewardConfig,
    /// After a collision: "reset-to-start" [3.3 step 7], "stay-in-place" or "end-episode".
    pub on_collision: CollisionResponse,
    /// Robots in one world, each at its own \[\[starts\]\] pose of the map (absent: 1).
    ///
    /// A training run's count; an [`Env`] holds one, a [`crate::swarm::Swarm`] several. Left out of
    /// the resolved config at 1, so one-robot run folders read as before it existed.
    #[serde(skip_serializing_if = "is_one")]
    pub robots: usize,
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            robot: RobotConfig::default(),
            sensors: SensorConfig::default(),
            reward: RewardConfig::default(),
            on_collision: CollisionResponse::default(),
            robots: 1,
        }
    }
}

impl EnvConfig {
    /// Check every value; errors name the key under `prefix` (normally `env`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        refuse_if(
            self.robots == 0,
            format!("{prefix}.robots"),
            || "must be at least 1, got 0",
        )?;
        refuse_if(
            self.robots > crate::swarm::MAX_ROBOTS,
            format!("{prefix}.robots"),
            || {
                format!(
                    "is {}, more than {}, the most robots a world holds",
                    self.robots,
                    crate::swarm::MAX_ROBOTS
                )
            },
        )?;
        self.robot.validate(&format!("{prefix}.robot"))?;
        self.sensors.validate(&format!("{prefix}.sensors"))?;
        for (key, v) in self.reward.entries() {
            refuse_if(!v.is_finite(), format!("{prefix}.reward.{key}"), || {
                format!("must be finite, got {v}")
            })?;
        }
        Ok(())
    }
}

/// What one step did to one robot (the observation after it is [`Env::observation`], or
/// [`Swarm::observation`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StepOutcome {
    /// Reward of eq. 5.
    pub reward: Real,
    /// The robot collided: its move would have overlapped a wall, an obstacle or a robot, or
    /// another robot moved into it.
    pub collided: bool,
    /// The collision was with another robot (counted in `collided` too).
    pub robot_collision: bool,
    /// The episode ended (only with [`CollisionResponse::EndEpisode`]).
    pub terminated: bool,
    /// The robot's pose after the step (after the return to start, on a collision).
    pub pose: Pose2,
    /// Where the robot was when it collided: the pose from which the refused move started.
    pub collision_pose: Option<Pose2>,
}

/// The part of an env that changes as it runs: enough to continue bit-identically.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvState {
    /// The robot's pose.
    pub pose: Pose2,
    /// Steps since the last reset.
    pub steps: u64,
    /// The sensor-noise RNG.
    pub rng: Pcg64,
    /// The last observation (with its noise, which cannot be drawn again).
    pub observation: Vec<Real>,
}

/// One robot in one world: a [`Swarm`] of one.
pub struct Env {
    swarm: Swarm,
}

impl Env {
    /// The env of `map` with `config`; validates both (the start pose against this robot's size).
    pub fn new(map: &Map, config: &EnvConfig) -> Result<Env> {
        config.validate("env")?;
        refuse_if(config.robots != 1, "env.robots", || {
            format!(
                "an Env holds one robot, got {}; several robots share a world in a Swarm \
                 (rlnn.Swarm, rlnn.envs.MultiRobotEnv)",
                config.robots
            )
        })?;
        Env::with_valid_config(map, config)
    }

    /// [`Env::new`] for a config already validated (a run's, from `ValidConfig`): only the map
    /// is checked, against this robot's size.
    pub(crate) fn with_valid_config(map: &Map, config: &EnvConfig) -> Result<Env> {
        Ok(Env {
            swarm: Swarm::with_valid_config(map, config, 1)?,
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
    pub fn step(&mut self, action: Action) -> (&[Real], StepOutcome) {
        let outcome = self.swarm.step_with(|_| action)[0];
        (self.swarm.observation(0), outcome)
    }

    /// Step with an action index (0..5), as learners and bindings give it.
    pub fn step_index(&mut self, action: usize) -> Result<(&[Real], StepOutcome)> {
        Ok(self.step(Action::from_index(action)?))
    }

    /// The current readings, in [0, 1].
    pub fn observation(&self) -> &[Real] {
        self.swarm.observation(0)
    }

    /// The robot's pose.
    pub fn pose(&self) -> Pose2 {
        self.swarm.pose(0)
    }

    /// Steps since the last reset.
    pub fn steps(&self) -> u64 {
        self.swarm.steps()
    }

    /// Number of sensors (the observation length).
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
