//! Q-learners: experience replay, Boltzmann exploration, the RLNN agent, the tabular baseline.

/// `Serialize` for an agent as its `state` field alone: what its `TryFrom<state>` reads back (the
/// scratch buffers beside it are not state).
macro_rules! serialize_as_state {
    ($agent:ty) => {
        impl serde::Serialize for $agent {
            fn serialize<S: serde::Serializer>(
                &self,
                serializer: S,
            ) -> std::result::Result<S::Ok, S::Error> {
                self.state.serialize(serializer)
            }
        }
    };
}

mod boltzmann;
mod replay;
mod rlnn;
mod tabular;

pub use boltzmann::{
    GREEDY_TEMPERATURE, TemperatureSchedule, boltzmann_probabilities, greedy, sample_boltzmann,
};
pub use replay::{ReplayBatch, ReplayBuffer, Transition};
pub use rlnn::{LossKind, RlnnAgent, RlnnConfig};
pub use tabular::{MAX_TABULAR_STATES, TabularAgent, TabularConfig};

use crate::Real;

/// A Q-learning agent over a discrete action set: what the experiment runner drives.
pub trait Agent: Send {
    /// Exploring action at this temperature (Boltzmann, eq. 3), drawn from the agent's own rng.
    fn act(&mut self, obs: &[Real], temperature: Real) -> usize;
    /// Greedy action (eq. 2).
    fn greedy_action(&self, obs: &[Real]) -> usize;
    /// Q-values of all actions into `out`.
    fn q_values(&self, obs: &[Real], out: &mut [Real]);
    /// Learn from one transition; returns the TD loss of this update (the mean loss of what
    /// was trained: 0.5 * squared TD error, or its Huber form).
    fn learn(&mut self, transition: Transition<'_>) -> Real;
    /// Number of actions.
    fn num_actions(&self) -> usize;
}
