//! The "normal RL" baseline of Figure 8: a Q lookup table over discretised readings, updated by
//! eq. 1 exactly, exploring with the same Boltzmann rule as the RLNN agent.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::Agent;
use super::boltzmann::{greedy, sample_boltzmann};
use super::replay::Transition;
use crate::{Error, Real, Result};

/// Most states a table may have (2^24): 8 readings at 8 bins, times 5 actions of f32, is already
/// 320 MiB; beyond that the table would not fit in memory nor be visited enough to learn.
pub const MAX_TABULAR_STATES: usize = 1 << 24;

/// Settings of a [`TabularAgent`] (the `tabular` table of a config).
///
/// Every default is set in [`Default`] below, with the reason for its value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TabularConfig {
    /// Bins per reading, >= 2. States are `bins^inputs`.
    pub bins: usize,
    /// Learning rate alpha of eq. 1, in (0, 1].
    pub learning_rate: Real,
    /// Discount factor of eq. 1, in (0, 1).
    pub gamma: Real,
    /// Whether a terminal transition (a collision) ends the bootstrap: target `= r`.
    pub terminal_on_collision: bool,
    /// Explicit inner bin edges, `bins - 1` values strictly increasing inside (0, 1); default
    /// `k / bins` for `k = 1..bins`.
    pub bin_edges: Option<Vec<Real>>,
}

impl Default for TabularConfig {
    fn default() -> Self {
        TabularConfig {
            // 3 bins per reading (far / near / very near): 3^8 = 6561 states, few enough to be
            // visited in the paper's 500 epochs of 1000 steps.
            bins: 3,
            // A usual tabular step size; large enough to learn in 500 epochs.
            learning_rate: 0.2,
            // The same as the RLNN agent's, so the comparison of Figure 8 is like for like.
            gamma: 0.95,
            terminal_on_collision: true,
            bin_edges: None,
        }
    }
}

impl TabularConfig {
    /// Checks every value; errors name the dotted key `<prefix>.<field>`, `prefix` being the
    /// table this config was read from (`tabular` in an experiment config).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let key = |field: &str| format!("{prefix}.{field}");
        if self.bins < 2 {
            return Err(Error::config(
                key("bins"),
                format!("must be at least 2, got {}", self.bins),
            ));
        }
        if !(self.learning_rate > 0.0 && self.learning_rate <= 1.0) {
            return Err(Error::config(
                key("learning_rate"),
                format!(
                    "must be in (0, 1] (alpha of eq. 1), got {}",
                    self.learning_rate
                ),
            ));
        }
        if !(self.gamma > 0.0 && self.gamma < 1.0) {
            return Err(Error::config(
                key("gamma"),
                format!("must be in (0, 1) (eq. 1), got {}", self.gamma),
            ));
        }
        if let Some(edges) = &self.bin_edges {
            if edges.len() != self.bins - 1 {
                return Err(Error::config(
                    key("bin_edges"),
                    format!(
                        "must have {prefix}.bins - 1 = {} values, got {}",
                        self.bins - 1,
                        edges.len()
                    ),
                ));
            }
            if let Some(e) = edges.iter().find(|e| !(**e > 0.0 && **e < 1.0)) {
                return Err(Error::config(
                    key("bin_edges"),
                    format!("every edge must be inside (0, 1), got {e}"),
                ));
            }
            if edges.windows(2).any(|w| w[0] >= w[1]) {
                return Err(Error::config(
                    key("bin_edges"),
                    format!("must be strictly increasing, got {edges:?}"),
                ));
            }
        }
        Ok(())
    }

    /// Number of table states for `inputs` readings; errors (key `<prefix>.bins`, `prefix` as
    /// in [`TabularConfig::validate`]) above [`MAX_TABULAR_STATES`].
    pub fn num_states(&self, inputs: usize, prefix: &str) -> Result<usize> {
        let key = |field: &str| format!("{prefix}.{field}");
        let exponent = u32::try_from(inputs).ok();
        match exponent.and_then(|e| self.bins.checked_pow(e)) {
            Some(states) if states <= MAX_TABULAR_STATES => Ok(states),
            _ => Err(Error::config(
                key("bins"),
                format!(
                    "{} bins per reading over {inputs} readings is more than {MAX_TABULAR_STATES} (2^24) states; \
                     use fewer bins",
                    self.bins
                ),
            )),
        }
    }

    /// The inner bin edges in use: the explicit ones, or `k / bins` for `k = 1..bins`.
    pub fn resolved_bin_edges(&self) -> Vec<Real> {
        match &self.bin_edges {
            Some(edges) => edges.clone(),
            None => (1..self.bins)
                .map(|k| k as Real / self.bins as Real)
                .collect(),
        }
    }
}

/// Tabular Q-learning (eq. 1) over readings in [0, 1], each discretised into `bins` bins.
///
/// The table is row-major `[states, actions]`, zero at start. State index: reading 0 is the
/// most significant digit, `s = sum_i bin_i * bins^(inputs - 1 - i)`. Deterministic for a seed;
/// serialising captures the table, rng and counters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TabularAgentState")]
pub struct TabularAgent {
    /// As TOML text in checkpoints (see `toml_text`).
    #[serde(with = "crate::toml_text")]
    config: TabularConfig,
    inputs: usize,
    actions: usize,
    states: usize,
    edges: Vec<Real>,
    q: Vec<Real>,
    rng: Pcg64,
    updates: u64,
}

/// The serialised form of a [`TabularAgent`], checked on the way in.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TabularAgentState {
    #[serde(with = "crate::toml_text")]
    config: TabularConfig,
    inputs: usize,
    actions: usize,
    states: usize,
    edges: Vec<Real>,
    q: Vec<Real>,
    rng: Pcg64,
    updates: u64,
}

impl TryFrom<TabularAgentState> for TabularAgent {
    type Error = Error;

    fn try_from(s: TabularAgentState) -> Result<Self> {
        let mut agent = TabularAgent::new(s.config, s.inputs, s.actions, 0)?;
        if s.states != agent.states || s.edges != agent.edges {
            return Err(Error::InvalidArgument(format!(
                "tabular agent state: {} states and edges {:?} do not follow from its config ({} states, edges {:?})",
                s.states, s.edges, agent.states, agent.edges
            )));
        }
        agent.set_q_table(s.q)?;
        agent.rng = s.rng;
        agent.updates = s.updates;
        Ok(agent)
    }
}

impl TabularAgent {
    /// A zero table for `inputs` readings and `actions` actions; the rng is seeded from `seed`.
    pub fn new(config: TabularConfig, inputs: usize, actions: usize, seed: u64) -> Result<Self> {
        config.validate("tabular")?;
        if inputs == 0 || actions == 0 {
            return Err(Error::InvalidArgument(format!(
                "tabular agent needs at least one reading and one action, got {inputs} readings and {actions} actions"
            )));
        }
        let states = config.num_states(inputs, "tabular")?;
        let edges = config.resolved_bin_edges();
        Ok(TabularAgent {
            config,
            inputs,
            actions,
            states,
            edges,
            q: vec![0.0; states * actions],
            rng: Pcg64::seed_from_u64(seed),
            updates: 0,
        })
    }

    /// The settings.
    pub fn config(&self) -> &TabularConfig {
        &self.config
    }

    /// The Q-table, row-major `[states, actions]`.
    pub fn q_table(&self) -> &[Real] {
        &self.q
    }

    /// `(states, actions)`, the table's shape.
    pub fn table_shape(&self) -> (usize, usize) {
        (self.states, self.actions)
    }

    /// Readings per observation.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// The inner bin edges (`bins - 1` values); bin `k` is `[edge[k-1], edge[k])`.
    pub fn bin_edges(&self) -> &[Real] {
        &self.edges
    }

    /// Updates made so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Replaces the table (e.g. loaded from a model file); errors unless it has
    /// `states * actions` finite values.
    pub fn set_q_table(&mut self, table: Vec<Real>) -> Result<()> {
        if table.len() != self.states * self.actions {
            return Err(Error::InvalidArgument(format!(
                "Q-table has {} values, expected states x actions = {} x {} = {}",
                table.len(),
                self.states,
                self.actions,
                self.states * self.actions
            )));
        }
        if table.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidArgument(
                "Q-table has a non-finite value".into(),
            ));
        }
        self.q = table;
        Ok(())
    }

    /// The bin of one reading: the number of edges at or below it (readings outside [0, 1]
    /// land in the end bins; NaN in bin 0).
    pub fn bin_of(&self, reading: Real) -> usize {
        self.edges.partition_point(|&e| e <= reading)
    }

    /// The table row of an observation.
    ///
    /// # Panics
    /// If `obs.len() != inputs`.
    pub fn state_index(&self, obs: &[Real]) -> usize {
        assert_eq!(
            obs.len(),
            self.inputs,
            "tabular agent: observation has {} values, expected {}",
            obs.len(),
            self.inputs
        );
        let bins = self.config.bins;
        obs.iter().fold(0, |s, &x| s * bins + self.bin_of(x))
    }

    fn row(&self, state: usize) -> &[Real] {
        &self.q[state * self.actions..(state + 1) * self.actions]
    }
}

impl Agent for TabularAgent {
    fn act(&mut self, obs: &[Real], temperature: Real) -> usize {
        let s = self.state_index(obs);
        let row = &self.q[s * self.actions..(s + 1) * self.actions];
        sample_boltzmann(row, temperature, &mut self.rng)
    }

    fn greedy_action(&self, obs: &[Real]) -> usize {
        greedy(self.row(self.state_index(obs)))
    }

    fn q_values(&self, obs: &[Real], out: &mut [Real]) {
        out.copy_from_slice(self.row(self.state_index(obs)));
    }

    /// Eq. 1: `Q(x,a) += alpha * (r + gamma * max_b Q(y,b) - Q(x,a))` (target `r` for a terminal
    /// transition when `terminal_on_collision`). Returns `0.5 * td^2` of the error before it.
    ///
    /// # Panics
    /// If `action >= num_actions()` or an observation has the wrong length.
    fn learn(&mut self, t: Transition<'_>) -> Real {
        assert!(
            t.action < self.actions,
            "learn: action {} out of range for {} actions",
            t.action,
            self.actions
        );
        let s = self.state_index(t.obs);
        let target = if t.terminal && self.config.terminal_on_collision {
            t.reward
        } else {
            let next_max = self
                .row(self.state_index(t.next_obs))
                .iter()
                .copied()
                .fold(Real::NEG_INFINITY, Real::max);
            t.reward + self.config.gamma * next_max
        };
        let q = &mut self.q[s * self.actions + t.action];
        let td = target - *q;
        *q += self.config.learning_rate * td;
        self.updates += 1;
        0.5 * td * td
    }

    fn num_actions(&self) -> usize {
        self.actions
    }
}
