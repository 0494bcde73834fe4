//! The epoch runner: the robot wanders continuously, the learner learns after every action,
//! and each epoch of `steps_per_epoch` steps yields its metrics (paper 4.2).
//!
//! With `env.robots > 1` the robots share one world (a [`Swarm`]): each world step, every robot
//! acts (in robot order, each choosing from its own observation), the world moves them all, and
//! each robot's transition goes to its learner in robot order, one update each. By default one
//! learner takes every robot's transitions (`learners = "shared"`); with independent learners,
//! robot `k` has its own. An epoch is `steps_per_epoch` world steps; its metrics sum the robots'
//! (`robots.csv` keeps each robot's row), and trajectories follow robot 0.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::config::Learners;
use super::config::ValidConfig;
use super::coverage::CoverageGrid;
use super::curriculum::{CurriculumState, TierRooms};
use super::learner::Learner;
use super::metrics::{EpochAccumulator, EpochMetrics, EpochTiming, RobotEpochMetrics};
use super::trajectory::{Trajectory, TrajectoryGoal, TrajectoryRecorder};
use crate::agent::{Agent, Transition};
use crate::env::EnvState;
use crate::seeding::{AGENT_STREAM, ENV_STREAM, robot_agent_seed, stream_seed};
use crate::swarm::{Swarm, SwarmRobotState, SwarmState};
use crate::task::{Curriculum, EpisodeEnd, GoalEpochMetrics, GoalTally, GoalTaskState};
use crate::world::{Map, MoversState};
use crate::{Error, Real, Result, refuse_if};

/// What a progress observer sees after each epoch.
#[derive(Debug)]
pub struct EpochReport<'a> {
    /// The epoch's metrics.
    pub metrics: &'a EpochMetrics,
    /// Epochs in the run.
    pub epochs: usize,
    /// Seconds this epoch took.
    pub wall_seconds: f64,
}

/// Receives progress; returning `Break` stops the run at this epoch boundary.
pub trait Observer {
    /// Called after every epoch.
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> ControlFlow<()>;
}

/// An observer that watches nothing.
pub struct Silent;

impl Observer for Silent {
    fn epoch_done(&mut self, _: &EpochReport<'_>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

impl<F: FnMut(&EpochReport<'_>) -> ControlFlow<()>> Observer for F {
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> ControlFlow<()> {
        self(report)
    }
}

/// An epoch being run (see [`Trainer::run_epoch`]).
struct EpochInProgress {
    started: Instant,
    /// The Boltzmann temperature of this epoch.
    temperature: Real,
    recording: bool,
    acc: EpochAccumulator,
    /// A goal task's episodes that ended in the epoch.
    goals: GoalTally,
    /// With several robots, each one's share of `goals`; empty with one.
    robot_goals: Vec<GoalTally>,
    /// Under a curriculum, whether each episode that ended in the epoch reached its goal.
    reached: Option<Vec<bool>>,
}

/// Everything of a run that changes as it trains: what a checkpoint holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainerState {
    /// Completed epochs.
    pub epoch: usize,
    /// The learner, with its optimiser, replay buffer and RNG.
    pub learner: Learner,
    /// The robot's pose, step count and sensor-noise RNG.
    pub env: EnvState,
    /// Metrics of the completed epochs.
    pub metrics: Vec<EpochMetrics>,
    /// Recorded trajectories.
    pub trajectories: Vec<Trajectory>,
    /// Wall time of the completed epochs.
    pub timing: Vec<EpochTiming>,
    /// The moving obstacles' clock, positions and RNG; `None` in a static world. Last, so that
    /// a checkpoint of format 3 (before movers) reads as one with `None` here.
    #[serde(default)]
    pub movers: Option<MoversState>,
    /// Several robots (`env.robots > 1`): their world, the other learners and the per-robot
    /// rows; `None` for one robot. Then `env` is robot 0's, `learner` is the shared learner or
    /// robot 0's, and `movers` is `None` (the world holds them). Last, so that a checkpoint of
    /// format 4 (before several robots) reads as one with `None` here.
    #[serde(default)]
    pub robots: Option<RobotsState>,
    /// A goal task's episodes and episode columns; `None` under the wander task. Last, so
    /// that a checkpoint of format 6 (before tasks) reads as one with `None` here.
    #[serde(default)]
    pub task: Option<GoalRunState>,
}

/// The part of a goal task's run that a wander run has not.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GoalRunState {
    /// Every robot's episode, and the goals' and starts' streams.
    pub world: GoalTaskState,
    /// The episode columns of each completed epoch.
    pub metrics: Vec<GoalEpochMetrics>,
    /// Each recorded trajectory's points' episodes, one list per trajectory in
    /// [`TrainerState::trajectories`] (empty for one recorded before format 8, which had
    /// none). Last, so that a checkpoint of format 7 reads as one with none here.
    #[serde(default)]
    pub trajectory_goals: Vec<Vec<TrajectoryGoal>>,
    /// With several robots, each robot's episode columns of each completed epoch, epoch after
    /// epoch, robot after robot (`robots.csv`'s last columns); empty for one robot, and for a
    /// run begun before format 9, which had none. Last, so that a checkpoint of format 8 reads
    /// as one with none here.
    #[serde(default)]
    pub robot_metrics: Vec<GoalEpochMetrics>,
    /// The tiers curriculum's tier, window and tiers so far; `None` without a curriculum.
    /// Last, so that a checkpoint of format 9 reads as one with `None` here.
    #[serde(default)]
    pub curriculum: Option<CurriculumState>,
}

/// The part of a run of several robots that a one-robot run has not.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RobotsState {
    /// Every robot's pose, sensor RNG and observation, and the moving obstacles.
    pub world: SwarmState,
    /// With independent learners, those of robots 1 and up, in order (robot 0's is
    /// [`TrainerState::learner`]); empty when the robots share one.
    pub learners: Vec<Learner>,
    /// Each robot's row of each completed epoch, epoch after epoch, robot after robot.
    pub metrics: Vec<RobotEpochMetrics>,
}

/// The learner robot `k` acts and learns with.
fn learner_of<'a>(shared: &'a mut Learner, others: &'a mut [Learner], k: usize) -> &'a mut Learner {
    if k == 0 || others.is_empty() {
        shared
    } else {
        &mut others[k - 1]
    }
}

/// The coverage grids of `config`'s robots on `map`, refused past their cap before the world
/// is built (the map may not have come through [`ExperimentConfig::load_map`]).
fn check_coverage_size(config: &ValidConfig, map: &Map) -> Result<()> {
    CoverageGrid::check_robots(
        map.arena.width,
        map.arena.height,
        config.coverage_cell_metres(),
        config.env.robots,
    )
}

/// The run's world, with what stepping it needs.
struct Robots {
    swarm: Swarm,
    /// Each robot's observation, robot after robot.
    obs: Vec<Real>,
    actions: Vec<usize>,
    /// With several robots, each one's coverage of the epoch (for `robots.csv`; the trainer's
    /// grid holds them all); empty with one.
    coverage: Vec<CoverageGrid>,
    /// The robots whose goal episode ended this step (a scratch list).
    ended: Vec<usize>,
}

impl Robots {
    fn new(swarm: Swarm, coverage: &CoverageGrid) -> Robots {
        let n = swarm.robot_count();
        Robots {
            obs: (0..n).flat_map(|k| swarm.observation(k).to_vec()).collect(),
            actions: vec![0; n],
            coverage: if n > 1 {
                vec![coverage.clone(); n]
            } else {
                Vec::new()
            },
            ended: Vec::new(),
            swarm,
        }
    }
}

/// A training run in progress.
pub struct Trainer {
    config: ValidConfig,
    map: Map,
    robots: Robots,
    coverage: CoverageGrid,
    state: TrainerState,
    recorder: TrajectoryRecorder,
    /// The maps of `epoch_maps` built so far, by name: an epoch's map is built once a run.
    epoch_maps: BTreeMap<String, Map>,
    /// Under the tiers curriculum, `epoch_maps` by tier.
    tier_rooms: Option<TierRooms>,
}

impl Trainer {
    /// A fresh run of `config` on `map`.
    pub fn new(config: &ValidConfig, map: &Map) -> Result<Trainer> {
        let n = config.env.robots;
        check_coverage_size(config, map)?;
        let mut swarm = Swarm::with_valid_task(map, &config.env, &config.task, n)?;
        swarm.reset(Some(stream_seed(config.seed, ENV_STREAM)));
        let learner = Learner::new(config, stream_seed(config.seed, AGENT_STREAM))?;
        let curriculum = config.tier_rooms()?.as_ref().and_then(CurriculumState::new);
        let robots = if n > 1 {
            let learners = match config.learners {
                Learners::Shared => Vec::new(),
                Learners::Independent => (1..n)
                    .map(|k| Learner::new(config, robot_agent_seed(config.seed, k)))
                    .collect::<Result<_>>()?,
            };
            Some(RobotsState {
                world: swarm.state(),
                learners,
                metrics: Vec::new(),
            })
        } else {
            None
        };
        let state = TrainerState {
            epoch: 0,
            learner,
            env: EnvState::of_robot(swarm.steps(), &swarm.robot_state(0)),
            metrics: Vec::new(),
            trajectories: Vec::new(),
            timing: Vec::new(),
            movers: if n > 1 {
                None
            } else {
                swarm.world().movers_state()
            },
            robots,
            task: swarm.task_state().map(|world| GoalRunState {
                world,
                metrics: Vec::new(),
                trajectory_goals: Vec::new(),
                robot_metrics: Vec::new(),
                curriculum,
            }),
        };
        Self::with_state(config, map, swarm, state)
    }

    /// A run continuing from `state` (a checkpoint's).
    pub fn from_state(config: &ValidConfig, map: &Map, mut state: TrainerState) -> Result<Trainer> {
        if let Some(task) = &mut state.task {
            // A checkpoint of format 7 holds no episodes of the trajectories it recorded.
            let missing = state
                .trajectories
                .len()
                .saturating_sub(task.trajectory_goals.len());
            task.trajectory_goals
                .splice(0..0, std::iter::repeat_n(Vec::new(), missing));
        }
        check_coverage_size(config, map)?;
        refuse_if(state.learner.algo() != config.algo, "algo", || {
            format!(
                "the checkpoint holds a {} learner, the config asks for {}",
                state.learner.algo().name(),
                config.algo.name()
            )
        })?;
        let robots = state.robots.as_ref().map_or(1, |r| r.world.robots.len());
        refuse_if(robots != config.env.robots, "env.robots", || {
            format!(
                "the checkpoint holds {robots} robot(s), the config asks for {}",
                config.env.robots
            )
        })?;
        let learners = state.robots.as_ref().map_or(0, |r| r.learners.len());
        let independent = config.learners == Learners::Independent && robots > 1;
        refuse_if(
            learners != if independent { robots - 1 } else { 0 },
            "learners",
            || {
                format!(
                    "the checkpoint's robots do not match the config's learners = \"{}\"",
                    config.learners.name()
                )
            },
        )?;
        refuse_if(
            state.task.is_some() != config.task.is_goal(),
            "task.kind",
            || {
                format!(
                    "the checkpoint holds a {} run, the config asks for {}",
                    if state.task.is_some() {
                        "goal"
                    } else {
                        "wander"
                    },
                    config.task.kind.name()
                )
            },
        )?;
        let curriculum = state.task.as_ref().is_some_and(|t| t.curriculum.is_some());
        refuse_if(
            curriculum != (config.task.curriculum == Curriculum::Tiers),
            "task.curriculum",
            || {
                format!(
                    "the checkpoint holds a run {} a curriculum, the config asks for \"{}\"",
                    if curriculum { "with" } else { "without" },
                    config.task.curriculum.name()
                )
            },
        )?;
        let mut swarm = Swarm::with_valid_task(map, &config.env, &config.task, robots)?;
        if let Some(task) = &state.task {
            swarm.restore_task(&task.world)?;
        }
        match &state.robots {
            Some(several) => swarm.restore(&several.world)?,
            None => {
                swarm.restore_robot(0, state.env.steps, &state.env.robot());
                if let Some(movers) = &state.movers {
                    swarm.restore_movers(movers);
                }
            }
        }
        Self::with_state(config, map, swarm, state)
    }

    fn with_state(
        config: &ValidConfig,
        map: &Map,
        swarm: Swarm,
        state: TrainerState,
    ) -> Result<Trainer> {
        let cell = config.coverage_cell_metres();
        let coverage = CoverageGrid::new(swarm.world(), map.arena.width, map.arena.height, cell)?;
        Ok(Trainer {
            config: config.clone(),
            map: map.clone(),
            robots: Robots::new(swarm, &coverage),
            coverage,
            state,
            recorder: TrajectoryRecorder::default(),
            epoch_maps: BTreeMap::new(),
            tier_rooms: config.tier_rooms()?,
        })
    }

    /// The run's config.
    pub fn config(&self) -> &ValidConfig {
        &self.config
    }

    /// The map.
    pub fn map(&self) -> &Map {
        &self.map
    }

    /// Completed epochs.
    pub fn epoch(&self) -> usize {
        self.state.epoch
    }

    /// Whether all epochs are done.
    pub fn is_done(&self) -> bool {
        self.state.epoch >= self.config.epochs
    }

    /// The tiers curriculum's state, under one.
    pub fn curriculum(&self) -> Option<&CurriculumState> {
        self.state.task.as_ref()?.curriculum.as_ref()
    }

    /// The state so far (metrics, trajectories, learner).
    pub fn state(&self) -> &TrainerState {
        &self.state
    }

    /// The state, with the robots' poses and RNGs brought up to date: what a checkpoint saves.
    pub fn snapshot(&mut self) -> &TrainerState {
        self.sync_state();
        &self.state
    }

    /// Give up the trainer for its state.
    pub fn into_state(mut self) -> TrainerState {
        self.sync_state();
        self.state
    }

    /// The world's state into the checkpoint's shape: robot 0 in `env` (with the movers, in a
    /// one-robot run, as checkpoints have always held them), every robot in `robots.world`.
    fn sync_state(&mut self) {
        let swarm = &self.robots.swarm;
        self.state.env = EnvState::of_robot(swarm.steps(), &swarm.robot_state(0));
        match &mut self.state.robots {
            Some(robots) => {
                robots.world = swarm.state();
                self.state.movers = None;
            }
            None => self.state.movers = swarm.world().movers_state(),
        }
        if let (Some(task), Some(world)) = (&mut self.state.task, swarm.task_state()) {
            task.world = world;
        }
    }

    /// Run one epoch; fails if a learner diverged (non-finite parameters). Each world step,
    /// every robot acts (in robot order, each choosing from its own observation), the world
    /// moves them all, and each robot's transition goes to its learner in robot order.
    pub fn run_epoch(&mut self) -> Result<(&EpochMetrics, f64)> {
        let mut epoch = self.begin_epoch()?;
        let Robots {
            swarm,
            obs,
            actions,
            coverage,
            ended,
        } = &mut self.robots;

        let n = swarm.robot_count();
        let m = swarm.observation_len();
        let mut parts = vec![EpochAccumulator::default(); n];
        let mut robot_collisions = vec![0u32; n];
        let shared = &mut self.state.learner;
        let others = self
            .state
            .robots
            .as_mut()
            .map_or(&mut [][..], |r| &mut r.learners[..]);
        for step in 1..=self.config.steps_per_epoch as u32 {
            for (k, (action, obs)) in actions.iter_mut().zip(obs.chunks(m)).enumerate() {
                *action = learner_of(shared, others, k).act(obs, epoch.temperature);
            }
            swarm.step_with(|space, k| space.moves()[actions[k]]);
            let outcomes = swarm.outcomes();
            for (k, (o, obs)) in outcomes.iter().zip(obs.chunks_mut(m)).enumerate() {
                let action = actions[k];
                let next = swarm.observation(k);
                let loss = learner_of(shared, others, k).learn(Transition {
                    obs,
                    action,
                    reward: o.reward,
                    next_obs: next,
                    // A goal reached ends the return too; a timeout does not (it bootstraps).
                    terminal: o.collided || o.terminated,
                });
                obs.copy_from_slice(next);
                let end = EpisodeEnd::of(o).filter(|_| swarm.has_goal_task());
                if let Some(end) = end {
                    let episode = || swarm.episode(k).expect("a goal task");
                    epoch.goals.record_ended(end, episode);
                    if let Some(tally) = epoch.robot_goals.get_mut(k) {
                        tally.record_ended(end, episode);
                    }
                    if let Some(reached) = &mut epoch.reached {
                        reached.push(end == EpisodeEnd::Reached);
                    }
                    ended.push(k);
                }
                let forward = swarm.actions().moves()[action].forward;
                parts[k].record(o.reward, o.collided, forward, loss);
                robot_collisions[k] += o.robot_collision as u32;
                self.coverage.visit(o.pose);
                if let Some(grid) = coverage.get_mut(k) {
                    grid.visit(o.pose);
                }
                if k == 0 && epoch.recording {
                    let goal = swarm.episode_start_and_goal(0).map(TrajectoryGoal::of);
                    self.recorder.record(step, o.pose, o.collision_pose, goal);
                }
            }
            for k in ended.drain(..) {
                swarm.restart_episode(k);
                obs[k * m..(k + 1) * m].copy_from_slice(swarm.observation(k));
            }
        }

        let index = self.state.epoch + 1;
        if let Some(k) = others.iter().position(|l| !l.is_finite()) {
            return Err(Error::Diverged {
                epoch: index,
                message: format!(
                    "robot {}'s Q-function has non-finite parameters; the learning rate is likely too high (try a lower rlnn.optimizer.learning_rate, or set rlnn.optimizer.max_grad_norm)",
                    k + 1
                ),
            });
        }
        if let Some(robots) = &mut self.state.robots {
            for (k, part) in parts.iter().enumerate() {
                let row = part.finish(index, epoch.temperature, coverage[k].coverage());
                robots.metrics.push(RobotEpochMetrics {
                    epoch: index,
                    robot: k,
                    collisions: row.collisions,
                    robot_collisions: robot_collisions[k],
                    reward: row.reward,
                    mean_td_loss: row.mean_td_loss,
                    forward_share: row.forward_share,
                    longest_free_steps: row.longest_free_steps,
                    coverage: row.coverage,
                    steps: row.steps,
                });
            }
        }
        epoch.acc = EpochAccumulator::merged(&parts);
        self.finish_epoch(epoch)
    }

    /// Starts the next epoch: its map (when each epoch draws one), temperature, recorders.
    fn begin_epoch(&mut self) -> Result<EpochInProgress> {
        let started = Instant::now();
        let index = self.state.epoch; // 0-based
        let epoch = index + 1;
        if self.config.random_map_each_epoch {
            self.switch_map(self.config.map_of_epoch(epoch)?)?;
        } else if !self.config.epoch_maps.is_empty() {
            let name = match (&self.tier_rooms, self.curriculum()) {
                (Some(rooms), Some(c)) => {
                    self.config.epoch_room_among(epoch, rooms.of_tier(c.tier))
                }
                _ => self.config.epoch_map_name(epoch),
            }
            .to_string();
            let map = match self.epoch_maps.get(&name) {
                Some(map) => map.clone(),
                None => self.config.load_named(&name)?,
            };
            self.epoch_maps.insert(name, map.clone());
            self.switch_map(map)?;
        }
        let traj = &self.config.trajectories;
        let last = epoch == self.config.epochs;
        let swarm = &self.robots.swarm;
        self.recorder.begin(
            swarm.pose(0),
            swarm.episode_start_and_goal(0).map(TrajectoryGoal::of),
            traj.longest_of_epochs.contains(&epoch),
            traj.full_epochs.contains(&epoch) || (traj.full_last_epoch && last),
        );
        self.coverage.clear();
        self.coverage.visit(swarm.pose(0));
        for (k, grid) in self.robots.coverage.iter_mut().enumerate() {
            let pose = swarm.pose(k);
            grid.clear();
            grid.visit(pose);
            self.coverage.visit(pose);
        }
        let n = swarm.robot_count();
        let several_goals = n > 1 && swarm.has_goal_task();
        Ok(EpochInProgress {
            started,
            temperature: self.config.exploration.at_epoch(index),
            recording: self.recorder.is_recording(),
            acc: EpochAccumulator::default(),
            goals: GoalTally::default(),
            robot_goals: vec![GoalTally::default(); if several_goals { n } else { 0 }],
            reached: self.curriculum().map(|_| Vec::new()),
        })
    }

    /// Ends the epoch: fails if the learner diverged (non-finite parameters), else keeps its
    /// metrics, trajectories and timing.
    fn finish_epoch(&mut self, e: EpochInProgress) -> Result<(&EpochMetrics, f64)> {
        let epoch = self.state.epoch + 1;
        if !self.state.learner.is_finite() {
            return Err(Error::Diverged {
                epoch,
                message: "the Q-function has non-finite parameters; the learning rate is likely too high (try a lower rlnn.optimizer.learning_rate, or set rlnn.optimizer.max_grad_norm)".into(),
            });
        }
        let metrics = e.acc.finish(epoch, e.temperature, self.coverage.coverage());
        if !(metrics.mean_td_loss.is_finite()) {
            return Err(Error::Diverged {
                epoch,
                message: "the TD loss is not finite; the learning rate is likely too high".into(),
            });
        }
        for (trajectory, goals) in self.recorder.finish(epoch) {
            self.state.trajectories.push(trajectory);
            if let Some(task) = &mut self.state.task {
                task.trajectory_goals.push(goals);
            }
        }
        let wall_seconds = e.started.elapsed().as_secs_f64();
        self.state.timing.push(EpochTiming {
            epoch,
            wall_seconds,
        });
        self.state.metrics.push(metrics);
        if let Some(task) = &mut self.state.task {
            task.metrics.push(e.goals.finish());
            task.robot_metrics
                .extend(e.robot_goals.iter().map(GoalTally::finish));
            if let (Some(c), Some(rooms)) = (&mut task.curriculum, &self.tier_rooms) {
                let reached = e.reached.as_deref().unwrap_or_default();
                c.end_epoch(reached, &self.config.task.tiers, rooms);
            }
        }
        self.state.epoch = epoch;
        Ok((
            self.state.metrics.last().expect("just pushed"),
            wall_seconds,
        ))
    }

    /// Move the robots into a new world (each at its start), keeping their sensor-noise RNGs.
    fn switch_map(&mut self, map: Map) -> Result<()> {
        let old = &self.robots.swarm;
        let n = old.robot_count();
        let mut swarm = Swarm::with_valid_task(&map, &self.config.env, &self.config.task, n)?;
        for k in 0..n {
            let robot = SwarmRobotState {
                pose: swarm.starts()[k],
                rng: old.robot_state(k).rng,
                observation: Vec::new(),
            };
            swarm.restore_robot(k, 0, &robot);
        }
        // The goals and starts go on drawing from the run's streams on the new map.
        swarm.begin_episodes_drawing_from(old);
        let cell = self.coverage.cell();
        self.coverage = CoverageGrid::new(swarm.world(), map.arena.width, map.arena.height, cell)?;
        self.robots = Robots::new(swarm, &self.coverage);
        self.map = map;
        Ok(())
    }

    /// Run the remaining epochs, reporting each to `observer`; `on_epoch` runs after each
    /// epoch (checkpointing). Stops early with [`Error::Interrupted`] when the observer asks.
    pub fn run(
        &mut self,
        observer: &mut dyn Observer,
        mut on_epoch: impl FnMut(&mut Trainer) -> Result<()>,
    ) -> Result<()> {
        while !self.is_done() {
            let epochs = self.config.epochs;
            let (metrics, wall_seconds) = self.run_epoch()?;
            let flow = observer.epoch_done(&EpochReport {
                metrics,
                epochs,
                wall_seconds,
            });
            on_epoch(self)?;
            if flow.is_break() && !self.is_done() {
                return Err(Error::Interrupted {
                    epoch: self.state.epoch,
                });
            }
        }
        Ok(())
    }
}
