//! The epoch runner: the robot wanders continuously, the learner learns after every action,
//! and each epoch of `steps_per_epoch` steps yields its metrics (paper 4.2).

use std::ops::ControlFlow;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::config::ValidConfig;
use super::coverage::CoverageGrid;
use super::learner::Learner;
use super::metrics::{EpochAccumulator, EpochMetrics, EpochTiming};
use super::seeding::{AGENT_STREAM, ENV_STREAM, stream_seed};
use super::trajectory::{Trajectory, TrajectoryRecorder};
use crate::agent::{Agent, Transition};
use crate::env::{Action, Env, EnvState};
use crate::world::Map;
use crate::world::MoversState;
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
pub(crate) struct EpochInProgress {
    started: Instant,
    /// The Boltzmann temperature of this epoch.
    pub(crate) temperature: Real,
    recording: bool,
    acc: EpochAccumulator,
}

impl EpochInProgress {
    /// Counts a step of the epoch with its update's loss (0 without an update).
    pub(crate) fn record(&mut self, step: StepRecord, loss: Real) {
        self.acc
            .record(step.reward, step.collided, step.forward, loss);
    }
}

/// What an epoch's metrics keep of a step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepRecord {
    reward: Real,
    collided: bool,
    forward: bool,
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
}

/// A training run in progress.
pub struct Trainer {
    config: ValidConfig,
    map: Map,
    env: Env,
    coverage: CoverageGrid,
    state: TrainerState,
    recorder: TrajectoryRecorder,
    obs: Vec<Real>,
}

impl Trainer {
    /// A fresh run of `config` on `map`.
    pub fn new(config: &ValidConfig, map: &Map) -> Result<Trainer> {
        let mut env = Env::with_valid_config(map, &config.env)?;
        env.reset(Some(stream_seed(config.seed, ENV_STREAM)));
        let learner = Learner::new(config, stream_seed(config.seed, AGENT_STREAM))?;
        let state = TrainerState {
            epoch: 0,
            learner,
            env: env.state(),
            metrics: Vec::new(),
            trajectories: Vec::new(),
            timing: Vec::new(),
            movers: env.movers_state(),
        };
        Self::with_state(config, map, env, state)
    }

    /// A run continuing from `state` (a checkpoint's).
    pub fn from_state(config: &ValidConfig, map: &Map, state: TrainerState) -> Result<Trainer> {
        refuse_if(state.learner.algo() != config.algo, "algo", || {
            format!(
                "the checkpoint holds a {} learner, the config asks for {}",
                state.learner.algo().name(),
                config.algo.name()
            )
        })?;
        let mut env = Env::with_valid_config(map, &config.env)?;
        env.restore(&state.env);
        if let Some(movers) = &state.movers {
            env.restore_movers(movers);
        }
        Self::with_state(config, map, env, state)
    }

    fn with_state(
        config: &ValidConfig,
        map: &Map,
        env: Env,
        state: TrainerState,
    ) -> Result<Trainer> {
        let cell = if config.coverage_cell > 0.0 {
            config.coverage_cell
        } else {
            CoverageGrid::default_cell(config.env.robot.diameter)
        };
        let coverage = CoverageGrid::new(&env, map.arena.width, map.arena.height, cell)?;
        let obs = env.observation().to_vec();
        Ok(Trainer {
            config: config.clone(),
            map: map.clone(),
            env,
            coverage,
            state,
            recorder: TrajectoryRecorder::default(),
            obs,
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

    /// The state so far (metrics, trajectories, learner).
    pub fn state(&self) -> &TrainerState {
        &self.state
    }

    /// The state, with the env's pose and RNG brought up to date: what a checkpoint saves.
    pub fn snapshot(&mut self) -> &TrainerState {
        self.state.env = self.env.state();
        self.state.movers = self.env.movers_state();
        &self.state
    }

    /// Give up the trainer for its state.
    pub fn into_state(mut self) -> TrainerState {
        self.state.env = self.env.state();
        self.state.movers = self.env.movers_state();
        self.state
    }

    /// Run one epoch; fails if the learner diverged (non-finite parameters).
    pub fn run_epoch(&mut self) -> Result<(&EpochMetrics, f64)> {
        let mut epoch = self.begin_epoch()?;
        for step in 1..=self.config.steps_per_epoch as u32 {
            let action = self.state.learner.act(&self.obs, epoch.temperature);
            let (step, loss) = self.take_step(&mut epoch, step, action, Learner::learn);
            epoch.record(step, loss);
        }
        self.finish_epoch(epoch)
    }

    /// Starts the next epoch: its map (when each epoch draws one), temperature, recorders.
    pub(crate) fn begin_epoch(&mut self) -> Result<EpochInProgress> {
        let started = Instant::now();
        let index = self.state.epoch; // 0-based
        let epoch = index + 1;
        if self.config.random_map_each_epoch {
            self.switch_map(self.config.map_of_epoch(epoch)?)?;
        }
        let traj = &self.config.trajectories;
        let last = epoch == self.config.epochs;
        self.recorder.begin(
            self.env.pose(),
            traj.longest_of_epochs.contains(&epoch),
            traj.full_epochs.contains(&epoch) || (traj.full_last_epoch && last),
        );
        self.coverage.clear();
        self.coverage.visit(self.env.pose());
        Ok(EpochInProgress {
            started,
            temperature: self.config.exploration.at_epoch(index),
            recording: self.recorder.is_recording(),
            acc: EpochAccumulator::default(),
        })
    }

    /// Step `step` (1-based) of the epoch: `action` in the env, the transition handed to
    /// `learn` (whose result is returned beside the step), the robot's path recorded. The
    /// caller records the step into the epoch with its loss.
    pub(crate) fn take_step<T>(
        &mut self,
        epoch: &mut EpochInProgress,
        step: u32,
        action: usize,
        learn: impl FnOnce(&mut Learner, Transition<'_>) -> T,
    ) -> (StepRecord, T) {
        let (next, out) = self.env.step(Action::ALL[action]);
        let learned = learn(
            &mut self.state.learner,
            Transition {
                obs: &self.obs,
                action,
                reward: out.reward,
                next_obs: next,
                terminal: out.collided,
            },
        );
        self.obs.copy_from_slice(next);
        self.coverage.visit(out.pose);
        if epoch.recording {
            self.recorder.record(step, out.pose, out.collision_pose);
        }
        let record = StepRecord {
            reward: out.reward,
            collided: out.collided,
            forward: Action::ALL[action].is_forward(),
        };
        (record, learned)
    }

    /// The observation the next action is chosen from.
    pub(crate) fn observation(&self) -> &[Real] {
        &self.obs
    }

    /// The learner, to train outside [`Trainer::run_epoch`] (a lane group).
    pub(crate) fn learner_mut(&mut self) -> &mut Learner {
        &mut self.state.learner
    }

    /// Ends the epoch: fails if the learner diverged (non-finite parameters), else keeps its
    /// metrics, trajectories and timing.
    pub(crate) fn finish_epoch(&mut self, e: EpochInProgress) -> Result<(&EpochMetrics, f64)> {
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
        self.state.trajectories.extend(self.recorder.finish(epoch));
        let wall_seconds = e.started.elapsed().as_secs_f64();
        self.state.timing.push(EpochTiming {
            epoch,
            wall_seconds,
        });
        self.state.metrics.push(metrics);
        self.state.epoch = epoch;
        Ok((
            self.state.metrics.last().expect("just pushed"),
            wall_seconds,
        ))
    }

    /// Move the robot into a new world (at its start pose), keeping the sensor-noise RNG.
    fn switch_map(&mut self, map: Map) -> Result<()> {
        let old = self.env.state();
        let mut env = Env::with_valid_config(&map, &self.config.env)?;
        env.restore(&EnvState {
            pose: map.start,
            steps: 0,
            rng: old.rng,
            observation: Vec::new(),
        });
        self.coverage = CoverageGrid::new(
            &env,
            map.arena.width,
            map.arena.height,
            self.coverage.cell(),
        )?;
        self.obs = env.observation().to_vec();
        self.env = env;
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
