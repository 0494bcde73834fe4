//! The "normal RL" baseline of Figure 8: a Q lookup table over discretised readings, updated by
//! eq. 1 exactly, exploring with the same Boltzmann rule as the RLNN agent.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::Agent;
use super::boltzmann::{greedy, sample_boltzmann};
use super::replay::Transition;
use crate::{Error, KeyDocs, Real, Result, refuse_if};

/// Most states a table may have (2^24): 8 readings at 8 bins, times 5 actions of f32, is already
/// 320 MiB; beyond that the table would not fit in memory nor be visited enough to learn.
pub const MAX_TABULAR_STATES: usize = 1 << 24;

/// Settings of a [`TabularAgent`] (the `tabular` table of a config).
///
/// Every default is set in [`Default`] below, with the reason for its value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct TabularConfig {
    /// Bins per reading; states = bins ^ sensors.
    ///
    /// At least 2.
    pub bins: usize,
    /// Alpha of eq. 1.
    ///
    /// In (0, 1].
    pub learning_rate: Real,
    /// Gamma of eq. 1.
    ///
    /// The discount factor, in (0, 1).
    pub gamma: Real,
    /// A collision ends the bootstrap: target = r.
    pub terminal_on_collision: bool,
    /// Inner bin edges in (0, 1), bins - 1 increasing values (absent: evenly spaced).
    ///
    /// Evenly spaced: `k / bins` for `k = 1..bins`.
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
        refuse_if(self.bins < 2, key("bins"), || {
            format!("must be at least 2, got {}", self.bins)
        })?;
        refuse_if(
            !(self.learning_rate > 0.0 && self.learning_rate <= 1.0),
            key("learning_rate"),
            || {
                format!(
                    "must be in (0, 1] (alpha of eq. 1), got {}",
                    self.learning_rate
                )
            },
        )?;
        refuse_if(
            !(self.gamma > 0.0 && self.gamma < 1.0),
            key("gamma"),
            || format!("must be in (0, 1) (eq. 1), got {}", self.gamma),
        )?;
        if let Some(edges) = &self.bin_edges {
            refuse_if(edges.len() != self.bins - 1, key("bin_edges"), || {
                format!(
                    "must have {prefix}.bins - 1 = {} values, got {}",
                    self.bins - 1,
                    edges.len()
                )
            })?;
            if let Some(e) = edges.iter().find(|e| !(**e > 0.0 && **e < 1.0)) {
                return Err(Error::config(
                    key("bin_edges"),
                    format!("every edge must be inside (0, 1), got {e}"),
                ));
            }
            refuse_if(
                edges.windows(2).any(|w| w[0] >= w[1]),
                key("bin_edges"),
                || format!("must be strictly increasing, got {edges:?}"),
            )?;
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
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "TabularAgentState")]
pub struct TabularAgent {
    state: TabularAgentState,
    /// Whether every entry is finite, kept up by each update so that a run's per-epoch
    /// divergence check need not scan a table of millions of entries.
    finite: bool,
}

/// What a checkpoint holds of a [`TabularAgent`], checked on the way in (`TryFrom`): the shape
/// and edges must follow from the config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TabularAgentState {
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

serialize_as_state!(TabularAgent);

impl TryFrom<TabularAgentState> for TabularAgent {
    type Error = Error;

    fn try_from(s: TabularAgentState) -> Result<Self> {
        s.config.validate("tabular")?;
        let (states, edges) = table_layout(&s.config, s.inputs, s.actions)?;
        if s.states != states || s.edges != edges {
            return Err(Error::InvalidArgument(format!(
                "tabular agent state: {} states and edges {:?} do not follow from its config ({states} states, edges {edges:?})",
                s.states, s.edges
            )));
        }
        check_table(&s.q, states, s.actions)?;
        Ok(TabularAgent {
            state: s,
            finite: true,
        })
    }
}

/// The states and inner bin edges of a table over `inputs` readings for `actions` actions.
fn table_layout(
    config: &TabularConfig,
    inputs: usize,
    actions: usize,
) -> Result<(usize, Vec<Real>)> {
    if inputs == 0 || actions == 0 {
        return Err(Error::InvalidArgument(format!(
            "tabular agent needs at least one reading and one action, got {inputs} readings and {actions} actions"
        )));
    }
    Ok((
        config.num_states(inputs, "tabular")?,
        config.resolved_bin_edges(),
    ))
}

/// Errors unless `table` has `states * actions` finite values.
fn check_table(table: &[Real], states: usize, actions: usize) -> Result<()> {
    if table.len() != states * actions {
        return Err(Error::InvalidArgument(format!(
            "Q-table has {} values, expected states x actions = {states} x {actions} = {}",
            table.len(),
            states * actions
        )));
    }
    if table.iter().any(|v| !v.is_finite()) {
        return Err(Error::InvalidArgument(
            "Q-table has a non-finite value".into(),
        ));
    }
    Ok(())
}

impl TabularAgent {
    /// A zero table for `inputs` readings and `actions` actions; the rng is seeded from `seed`.
    /// Validates `config`.
    pub fn new(config: TabularConfig, inputs: usize, actions: usize, seed: u64) -> Result<Self> {
        config.validate("tabular")?;
        Self::from_valid(config, inputs, actions, seed)
    }

    /// [`TabularAgent::new`] for a config already validated (a run's, from `ValidConfig`).
    pub(crate) fn from_valid(
        config: TabularConfig,
        inputs: usize,
        actions: usize,
        seed: u64,
    ) -> Result<Self> {
        let (states, edges) = table_layout(&config, inputs, actions)?;
        let state = TabularAgentState {
            config,
            inputs,
            actions,
            states,
            edges,
            q: vec![0.0; states * actions],
            rng: Pcg64::seed_from_u64(seed),
            updates: 0,
        };
        Ok(TabularAgent {
            state,
            finite: true,
        })
    }

    /// The settings.
    pub fn config(&self) -> &TabularConfig {
        &self.state.config
    }

    /// Whether every entry of the table is finite (O(1): kept up by every update).
    pub fn is_finite(&self) -> bool {
        self.finite
    }

    /// The Q-table, row-major `[states, actions]`.
    pub fn q_table(&self) -> &[Real] {
        &self.state.q
    }

    /// `(states, actions)`, the table's shape.
    pub fn table_shape(&self) -> (usize, usize) {
        (self.state.states, self.state.actions)
    }

    /// Readings per observation.
    pub fn inputs(&self) -> usize {
        self.state.inputs
    }

    /// The inner bin edges (`bins - 1` values); bin `k` is `[edge[k-1], edge[k])`.
    pub fn bin_edges(&self) -> &[Real] {
        &self.state.edges
    }

    /// Updates made so far.
    pub fn updates(&self) -> u64 {
        self.state.updates
    }

    /// Replaces the table (e.g. loaded from a model file); errors unless it has
    /// `states * actions` finite values.
    pub fn set_q_table(&mut self, table: Vec<Real>) -> Result<()> {
        check_table(&table, self.state.states, self.state.actions)?;
        self.state.q = table;
        self.finite = true;
        Ok(())
    }

    /// The bin of one reading: the number of edges at or below it (readings outside [0, 1]
    /// land in the end bins; NaN in bin 0).
    pub fn bin_of(&self, reading: Real) -> usize {
        self.state.edges.partition_point(|&e| e <= reading)
    }

    /// The table row of an observation.
    ///
    /// # Panics
    /// If `obs.len() != inputs`.
    pub fn state_index(&self, obs: &[Real]) -> usize {
        assert_eq!(
            obs.len(),
            self.state.inputs,
            "tabular agent: observation has {} values, expected {}",
            obs.len(),
            self.state.inputs
        );
        let bins = self.state.config.bins;
        obs.iter().fold(0, |s, &x| s * bins + self.bin_of(x))
    }

    fn row(&self, state: usize) -> &[Real] {
        &self.state.q[state * self.state.actions..(state + 1) * self.state.actions]
    }
}

impl Agent for TabularAgent {
    fn act(&mut self, obs: &[Real], temperature: Real) -> usize {
        let s = self.state_index(obs);
        let row = &self.state.q[s * self.state.actions..(s + 1) * self.state.actions];
        sample_boltzmann(row, temperature, &mut self.state.rng)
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
            t.action < self.state.actions,
            "learn: action {} out of range for {} actions",
            t.action,
            self.state.actions
        );
        let s = self.state_index(t.obs);
        let target = if t.terminal && self.state.config.terminal_on_collision {
            t.reward
        } else {
            let next_max = self
                .row(self.state_index(t.next_obs))
                .iter()
                .copied()
                .fold(Real::NEG_INFINITY, Real::max);
            t.reward + self.state.config.gamma * next_max
        };
        let q = &mut self.state.q[s * self.state.actions + t.action];
        let td = target - *q;
        *q += self.state.config.learning_rate * td;
        self.finite &= q.is_finite();
        self.state.updates += 1;
        0.5 * td * td
    }

    fn num_actions(&self) -> usize {
        self.state.actions
    }
}
