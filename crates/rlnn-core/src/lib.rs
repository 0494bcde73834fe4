//! rlnn-core: the obstacle-avoidance experiment of "Reinforcement learning neural network to the
//! problem of autonomous mobile robot obstacle avoidance" as a library.
//!
//! - [`world`]: maps (TOML), the walled arena and obstacles as rapier2d colliders, the
//!   differential-drive robot. The only module that knows rapier.
//! - [`sensors`]: the eight IR sensors, each a ray cast through rapier's scene queries.
//! - [`observation`]: what the learner sees of its sensors (stacked readings, their changes)
//!   and the layout naming every entry.
//! - [`env`]: the MDP the learner sees: `reset(seed) -> obs`, `step(action) -> obs, reward, ...`.
//! - [`task`]: the paper's wander task, or point-goal navigation (episodes, goals, SPL).
//! - [`vec_env`]: [`VecEnv`], `n` envs stepped together in one call, spread over cores.
//! - [`nn`]: the three-layer back-propagation network on nalgebra.
//! - [`agent`]: experience replay, Boltzmann exploration, the RLNN Q-learner, the tabular baseline.
//! - [`experiment`]: configuration, the epoch runner, metrics, trajectories, checkpoints.
//! - [`input`]: reading the files rlnn is given, with size and kind limits.
//! - [`output`]: writing the files rlnn makes, whole or not at all.
//! - [`render`]: frames of a world as RGB pixels (tiny-skia), and GIF or MP4 files of them.
//! - [`seeding`]: every random stream's id, and the seeds of streams.
//! - [`stats`]: interval statistics over seeds (IQM, bootstrap intervals), for reports.
//!
//! Nothing here prints or exits: progress reaches callers through observers.
#![warn(missing_docs)]

pub mod agent;
pub mod env;
mod error;
pub mod experiment;
mod hash;
pub mod input;
mod key_docs;
pub mod nn;
pub mod observation;
pub mod output;
pub mod render;
pub mod seeding;
pub mod sensors;
pub mod stats;
pub mod swarm;
pub mod task;
mod toml_text;
pub mod vec_env;
pub mod world;

pub(crate) use error::refuse_if;
pub use error::{Error, Result, one_line};
pub use key_docs::KeyDocs;
pub use vec_env::VecEnv;

/// The float type of the whole crate. rapier2d's default build is `f32`, and so is everything
/// the learner sees: one type end to end, no conversions on the hot path.
pub type Real = f32;

/// Everything most users need, in one import.
pub mod prelude {
    pub use crate::env::{Action, Env, EnvConfig, StepOutcome};
    pub use crate::vec_env::VecEnv;
    pub use crate::world::{Map, Pose2};
    pub use crate::{Error, Real, Result};
}
