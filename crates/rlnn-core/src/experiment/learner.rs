//! The two learners of the comparison behind one type, so runs, checkpoints and models treat
//! them alike.

use serde::{Deserialize, Serialize};

use super::config::{Algo, ValidConfig};
use crate::agent::{Agent, RlnnAgent, TabularAgent, Transition};
use crate::{Real, Result};

/// A trained or training learner: the RLNN agent or the tabular baseline.
// One learner per run: boxing the larger variant would buy nothing but an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Learner {
    /// Q-learning with the back-propagation network.
    Rlnn(RlnnAgent),
    /// Tabular Q-learning.
    Tabular(TabularAgent),
}

impl Learner {
    /// A fresh learner for `config.algo`, seeded with `seed`.
    pub fn new(config: &ValidConfig, seed: u64) -> Result<Learner> {
        Ok(match config.algo {
            Algo::Rlnn => Learner::Rlnn(RlnnAgent::from_valid(config.rlnn.clone(), seed)?),
            Algo::Tabular => Learner::Tabular(TabularAgent::from_valid(
                config.tabular.clone(),
                config.observation_len(),
                config.env.actions.discrete_count(),
                seed,
            )?),
        })
    }

    /// Which algorithm this is.
    pub fn algo(&self) -> Algo {
        match self {
            Learner::Rlnn(_) => Algo::Rlnn,
            Learner::Tabular(_) => Algo::Tabular,
        }
    }

    /// Whether every parameter is finite (a diverged network is not).
    pub fn is_finite(&self) -> bool {
        match self {
            Learner::Rlnn(a) => a.network().is_finite(),
            Learner::Tabular(a) => a.is_finite(),
        }
    }

    fn agent(&self) -> &dyn Agent {
        match self {
            Learner::Rlnn(a) => a,
            Learner::Tabular(a) => a,
        }
    }

    fn agent_mut(&mut self) -> &mut dyn Agent {
        match self {
            Learner::Rlnn(a) => a,
            Learner::Tabular(a) => a,
        }
    }
}

impl Agent for Learner {
    fn act(&mut self, obs: &[Real], temperature: Real) -> usize {
        self.agent_mut().act(obs, temperature)
    }

    fn greedy_action(&self, obs: &[Real]) -> usize {
        self.agent().greedy_action(obs)
    }

    fn q_values(&self, obs: &[Real], out: &mut [Real]) {
        self.agent().q_values(obs, out)
    }

    fn learn(&mut self, transition: Transition<'_>) -> Real {
        self.agent_mut().learn(transition)
    }

    fn num_actions(&self) -> usize {
        self.agent().num_actions()
    }
}
