//! The MDP the learner sees: observations are IR readings, actions the five motion patterns
//! (or named wheel-speed pairs, or continuous wheel commands: [`ActionConfig`]),
//! rewards those of paper eq. 5. [`Env`] is the one-robot view of a [`Swarm`](crate::swarm::Swarm),
//! which holds the step: one MDP, however many robots share the world.

mod actions;
pub(crate) mod config;
mod one_robot;
pub(crate) mod outcome;
mod reward;

pub use crate::world::Action;
pub use actions::{
    ActionConfig, ActionKeys, ActionKind, ActionSpace, ContinuousMode, DEFAULT_MAX_WHEEL_SPEED,
    MAX_DISCRETE_ACTIONS, Move, NamedAction, Taken,
};
pub use config::{CollisionResponse, EnvConfig, MAX_ROBOTS};
pub use one_robot::{Env, EnvState};
pub use outcome::StepOutcome;
pub use reward::RewardConfig;
