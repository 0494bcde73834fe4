//! The RLNN agent: Q-learning whose Q-function is the back-propagation network (section 3),
//! trained after every action on the newest transition plus replayed experience.

use nalgebra::SimdPartialOrd;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::Agent;
use super::boltzmann::{greedy, sample_boltzmann};
use super::replay::{ReplayBatch, ReplayBuffer, Transition};
use crate::nn::{
    Mlp, MlpBatch, MlpGradients, MlpShape, MlpWorkspace, Optimizer, OptimizerConfig, TdLoss,
};
use crate::{Error, KeyDocs, Real, Result, refuse_if};

/// Settings of an [`RlnnAgent`] (the `rlnn` table of a config).
///
/// Every default is set in [`Default`] below, with the reason for its value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct RlnnConfig {
    /// Layer sizes [4.2: 8 linear inputs, 16 sigmoid hidden, 5 linear outputs].
    #[serde(default = "MlpShape::following_observation")]
    pub network: MlpShape,
    /// Back-propagation optimiser.
    ///
    /// Its default, with the reason for each value, is [`OptimizerConfig::default`].
    pub optimizer: OptimizerConfig,
    /// Discount factor of eq. 1 and eq. 4, in (0, 1).
    pub gamma: Real,
    /// Transitions kept for replay [3.1: we record our experiences and retrain on them].
    pub replay_capacity: usize,
    /// Transitions per update, the newest always included [4.2: weights adjusted after every
    /// action].
    pub batch_size: usize,
    /// Copy the network into a frozen target network every this many updates; 0: none, bootstrap
    /// from the trained network as the paper does.
    ///
    /// `None` here is the `0` of a config file (TOML has no null).
    #[serde(
        serialize_with = "crate::nn::none_as_zero",
        deserialize_with = "crate::nn::zero_as_none"
    )]
    pub target_sync_every: Option<usize>,
    /// A collision ends the bootstrap: target = r.
    ///
    /// The target is then `r` instead of `r + gamma * max_b Q(y, b)`.
    pub terminal_on_collision: bool,
    /// Store transitions without training until the buffer holds this many.
    ///
    /// 0 or 1: train from the first step, as the paper does.
    pub learning_starts: usize,
    /// Double Q-learning targets: the trained network picks the next action, the target network
    /// values it (needs target_sync_every).
    ///
    /// van Hasselt et al. 2016; `false`: eq. 4's max.
    pub double_q: bool,
    /// Loss over the TD errors: "squared" (the paper's back-propagation) or "huber".
    pub loss: LossKind,
    /// Where the Huber loss turns linear (loss = "huber").
    ///
    /// Greater than 0.
    pub huber_delta: Real,
    /// Collisions kept in a memory of their own that only collisions enter, so they are not
    /// forgotten once the robot stops colliding; 0: none (the paper's single buffer).
    ///
    /// Selective replay (Isele & Cosgun 2018; de Bruin et al. 2018).
    pub collision_memory: usize,
    /// Least share of collisions in every batch, in [0, 1): when the replay buffer holds fewer, the
    /// shortfall is drawn from the collision memory; 0: the buffer alone.
    ///
    /// The shortfall is of the batch after its newest transition, rounded at random.
    pub collision_share: Real,
}

/// The loss of [`RlnnConfig::loss`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, KeyDocs)]
#[serde(rename_all = "lowercase")]
pub enum LossKind {
    /// `e^2 / 2` (section 3.1's back-propagation of the squared error).
    #[default]
    Squared,
    /// Huber's loss with `huber_delta`.
    Huber,
}

impl RlnnConfig {
    /// The defaults with the network's input count left to follow the observation (0): what
    /// a config file without `rlnn.network.inputs` means.
    pub fn following_observation() -> RlnnConfig {
        RlnnConfig {
            network: MlpShape::following_observation(),
            ..RlnnConfig::default()
        }
    }
}

impl Default for RlnnConfig {
    fn default() -> Self {
        RlnnConfig {
            network: MlpShape::default(),
            // SGD at learning rate 0.02, clipped (see OptimizerConfig::default).
            optimizer: OptimizerConfig::default(),
            // The paper gives no value for gamma; 0.95 looks about 20 steps (1 m) ahead, past
            // the 0.8 m sensor range (section 4.2), and values forward moves well above
            // rotations. 0.9 left more seeds spinning in place.
            gamma: 0.95,
            // A hundred epochs of the paper's 1000 steps (section 4.2): with only the last ten
            // a nearly greedy policy forgets what a collision looks like and relearns it.
            replay_capacity: 100_000,
            batch_size: 32,
            // Beyond the paper: a target network synced each epoch steadies eq. 4's bootstrap;
            // without it 2 of 3 seeds kept colliding (docs/RESULTS.md). `None` is the paper's.
            target_sync_every: Some(1000),
            terminal_on_collision: true,
            learning_starts: 0,
            // Measured against the late collapse on the tuning seeds 0-15 (docs/RESULTS.md, "The
            // late collapse"): neither double Q-learning nor the Huber loss helped.
            double_q: false,
            loss: LossKind::Squared,
            huber_delta: 1.0,
            // Ten epochs' worth of collisions, and a floor of 0.3% of each batch: about one
            // collision in 330 transitions, what a robot that has nearly learned still meets.
            // On the tuning seeds 0.2% left 2 collapses of 32 and 0.3% one; floors of 1% and
            // more taught most seeds to spin in place (docs/RESULTS.md, "The late collapse").
            collision_memory: 10_000,
            collision_share: 0.003,
        }
    }
}

impl RlnnConfig {
    /// The paper's learner as literally described (sections 3 and 4.2): plain SGD, no target
    /// network, no clipping, gamma 0.9, ten epochs of replay. The defaults add what made it
    /// reliable on the built-in map (see `Default`).
    pub fn paper() -> Self {
        RlnnConfig {
            optimizer: OptimizerConfig::paper(),
            gamma: 0.9,
            replay_capacity: 10_000,
            target_sync_every: None,
            double_q: false,
            loss: LossKind::Squared,
            collision_memory: 0,
            collision_share: 0.0,
            ..RlnnConfig::default()
        }
    }

    /// The loss to back-propagate.
    pub fn td_loss(&self) -> TdLoss {
        match self.loss {
            LossKind::Squared => TdLoss::Squared,
            LossKind::Huber => TdLoss::Huber {
                delta: self.huber_delta,
            },
        }
    }

    /// Checks every value; errors name the dotted key `<prefix>.<field>`, `prefix` being the
    /// table this config was read from (`rlnn` in an experiment config).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let key = |field: &str| format!("{prefix}.{field}");
        self.network.validate(&key("network"))?;
        self.optimizer.validate(&key("optimizer"))?;
        refuse_if(
            !(self.gamma > 0.0 && self.gamma < 1.0),
            key("gamma"),
            || format!("must be in (0, 1) (eq. 1), got {}", self.gamma),
        )?;
        refuse_if(
            self.replay_capacity == 0,
            key("replay_capacity"),
            || "must be at least 1",
        )?;
        refuse_if(
            self.batch_size == 0,
            key("batch_size"),
            || "must be at least 1",
        )?;
        refuse_if(
            self.batch_size > self.replay_capacity,
            key("batch_size"),
            || {
                format!(
                    "must not exceed {prefix}.replay_capacity = {}, got {}",
                    self.replay_capacity, self.batch_size
                )
            },
        )?;
        refuse_if(
            self.target_sync_every == Some(0),
            key("target_sync_every"),
            || "must be at least 1 (or absent for no target network)",
        )?;
        refuse_if(
            self.double_q && self.target_sync_every.is_none(),
            key("double_q"),
            || {
                format!(
                    "needs a target network to value the next action: set {prefix}.target_sync_every"
                )
            },
        )?;
        refuse_if(
            !(self.huber_delta.is_finite() && self.huber_delta > 0.0),
            key("huber_delta"),
            || format!("must be finite and > 0, got {}", self.huber_delta),
        )?;
        refuse_if(
            !(0.0..1.0).contains(&self.collision_share),
            key("collision_share"),
            || format!("must be in [0, 1), got {}", self.collision_share),
        )?;
        refuse_if(
            self.collision_share > 0.0 && self.collision_memory == 0,
            key("collision_share"),
            || format!("needs a collision memory to draw from: set {prefix}.collision_memory"),
        )?;
        refuse_if(
            self.learning_starts > self.replay_capacity,
            key("learning_starts"),
            || {
                format!(
                    "must not exceed {prefix}.replay_capacity = {} (training would never start), got {}",
                    self.replay_capacity, self.learning_starts
                )
            },
        )?;
        Ok(())
    }
}

/// Q-learning with the network as Q (Figure 3), Boltzmann exploration (eq. 3), targets of
/// eq. 4, and replay of past transitions with the newest always included.
///
/// Deterministic for a seed: the same seed and the same calls give bit-identical results on the
/// same machine. Serialising it captures everything (network, target, optimiser state, replay,
/// rng, counters), so a deserialised agent continues bit-identically.
#[derive(Debug, Clone, Deserialize)]
#[serde(try_from = "RlnnAgentState")]
pub struct RlnnAgent {
    state: RlnnAgentState,
    scratch: Scratch,
}

/// What a checkpoint holds of an [`RlnnAgent`]: everything but the scratch buffers. It is checked
/// on the way in (`TryFrom`), so a deserialised agent always fits its config.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RlnnAgentState {
    /// As TOML text in checkpoints (see `toml_text`).
    #[serde(with = "crate::toml_text")]
    config: RlnnConfig,
    net: Mlp,
    target: Option<Mlp>,
    optimizer: Optimizer,
    replay: ReplayBuffer,
    /// Collisions only, when `collision_memory > 0`.
    collisions: Option<ReplayBuffer>,
    rng: Pcg64,
    updates: u64,
}

serialize_as_state!(RlnnAgent);

/// Buffers reused by every update; no state, so checkpoints skip them.
#[derive(Debug, Clone, Default)]
struct Scratch {
    ws: MlpWorkspace,
    grads: MlpGradients,
    batch: ReplayBatch,
    targets: Vec<Real>,
    /// Double Q-learning's next actions, picked by the trained network.
    next_actions: Vec<usize>,
    q: Vec<Real>,
}

impl Scratch {
    fn new(config: &RlnnConfig) -> Self {
        let n = config.batch_size;
        let d = config.network.inputs;
        let batch = ReplayBatch {
            indices: Vec::with_capacity(n),
            obs: Vec::with_capacity(n * d),
            next_obs: Vec::with_capacity(n * d),
            actions: Vec::with_capacity(n),
            rewards: Vec::with_capacity(n),
            terminals: Vec::with_capacity(n),
        };
        Scratch {
            ws: MlpWorkspace::new(config.network, n),
            grads: MlpGradients::zeros(config.network),
            batch,
            targets: Vec::with_capacity(n),
            next_actions: Vec::with_capacity(n),
            q: vec![0.0; config.network.outputs],
        }
    }
}

impl TryFrom<RlnnAgentState> for RlnnAgent {
    type Error = Error;

    fn try_from(s: RlnnAgentState) -> Result<Self> {
        s.config.validate("rlnn")?;
        let shape = s.config.network;
        let bad = |what: String| Err(Error::InvalidArgument(format!("RLNN agent state: {what}")));
        if s.net.shape() != shape {
            return bad(format!(
                "network shape {:?} differs from rlnn.network {shape:?}",
                s.net.shape()
            ));
        }
        match (&s.target, s.config.target_sync_every) {
            (Some(t), Some(_)) if t.shape() != shape => {
                return bad(format!(
                    "target network shape {:?} differs from rlnn.network {shape:?}",
                    t.shape()
                ));
            }
            (None, Some(_)) => {
                return bad("rlnn.target_sync_every is set but there is no target network".into());
            }
            (Some(_), None) => {
                return bad(
                    "a target network is stored but rlnn.target_sync_every is not set".into(),
                );
            }
            _ => {}
        }
        if s.optimizer.config() != &s.config.optimizer {
            return bad("optimizer settings differ from rlnn.optimizer".into());
        }
        if !s.optimizer.fits(shape) {
            return bad(format!(
                "optimizer state does not fit rlnn.network {shape:?}"
            ));
        }
        if s.replay.obs_dim() != shape.inputs || s.replay.capacity() != s.config.replay_capacity {
            return bad(format!(
                "replay buffer (obs_dim {}, capacity {}) does not fit rlnn.network.inputs = {} and \
                 rlnn.replay_capacity = {}",
                s.replay.obs_dim(),
                s.replay.capacity(),
                shape.inputs,
                s.config.replay_capacity
            ));
        }
        if !s.replay.actions_below(shape.outputs) {
            return bad(format!(
                "the replay buffer holds an action outside 0..{}",
                shape.outputs
            ));
        }
        match (&s.collisions, s.config.collision_memory) {
            (None, 0) => {}
            (Some(m), capacity)
                if m.capacity() == capacity
                    && m.obs_dim() == shape.inputs
                    && m.actions_below(shape.outputs) => {}
            _ => {
                return bad(format!(
                    "the collision memory does not fit rlnn.collision_memory = {}",
                    s.config.collision_memory
                ));
            }
        }
        let scratch = Scratch::new(&s.config);
        Ok(RlnnAgent { state: s, scratch })
    }
}

impl RlnnAgent {
    /// A fresh agent: validates `config`, initialises the network from `seed` (Glorot, see
    /// [`Mlp::new`]), copies it into the target network if one is configured.
    pub fn new(config: RlnnConfig, seed: u64) -> Result<Self> {
        config.validate("rlnn")?;
        Self::from_valid(config, seed)
    }

    /// [`RlnnAgent::new`] for a config already validated (a run's, from `ValidConfig`).
    pub(crate) fn from_valid(config: RlnnConfig, seed: u64) -> Result<Self> {
        let mut rng = Pcg64::seed_from_u64(seed);
        let net = Mlp::new(config.network, &mut rng)?;
        let target = config.target_sync_every.map(|_| net.clone());
        let optimizer = Optimizer::from_valid(config.optimizer.clone());
        // A capacity too large for memory is refused when the buffer reserves it; named here by
        // the key that asked for it.
        let buffer = |capacity: usize, key: &str| {
            ReplayBuffer::new(config.network.inputs, capacity)
                .map_err(|e| Error::config(format!("rlnn.{key}"), e.to_string()))
        };
        let replay = buffer(config.replay_capacity, "replay_capacity")?;
        let collisions = match config.collision_memory {
            0 => None,
            capacity => Some(buffer(capacity, "collision_memory")?),
        };
        let scratch = Scratch::new(&config);
        let state = RlnnAgentState {
            config,
            net,
            target,
            optimizer,
            replay,
            collisions,
            rng,
            updates: 0,
        };
        Ok(RlnnAgent { state, scratch })
    }

    /// The settings.
    pub fn config(&self) -> &RlnnConfig {
        &self.state.config
    }

    /// The network being trained.
    pub fn network(&self) -> &Mlp {
        &self.state.net
    }

    /// The frozen target network, if `target_sync_every` is set.
    pub fn target_network(&self) -> Option<&Mlp> {
        self.state.target.as_ref()
    }

    /// The network, consuming the agent.
    pub fn into_network(self) -> Mlp {
        self.state.net
    }

    /// Replaces the network (e.g. loaded from a model file): also resets the target network to
    /// it and forgets the optimiser state, which belonged to the old weights. Keeps the replay
    /// buffer and rng. Errors if the shape is not `rlnn.network`'s.
    pub fn set_network(&mut self, net: Mlp) -> Result<()> {
        if net.shape() != self.state.config.network {
            return Err(Error::InvalidArgument(format!(
                "network shape {:?} does not match rlnn.network {:?}",
                net.shape(),
                self.state.config.network
            )));
        }
        if let Some(target) = &mut self.state.target {
            target.copy_parameters_from(&net);
        }
        self.state.net = net;
        self.state.optimizer.reset();
        Ok(())
    }

    /// The replay buffer.
    pub fn replay(&self) -> &ReplayBuffer {
        &self.state.replay
    }

    /// The collision memory, if `collision_memory > 0`.
    pub fn collision_memory(&self) -> Option<&ReplayBuffer> {
        self.state.collisions.as_ref()
    }

    /// The last minibatch trained on (empty before the first update).
    pub fn last_batch(&self) -> &ReplayBatch {
        &self.scratch.batch
    }

    /// The optimiser and its state.
    pub fn optimizer(&self) -> &Optimizer {
        &self.state.optimizer
    }

    /// Network updates made so far.
    pub fn updates(&self) -> u64 {
        self.state.updates
    }

    /// The first half of [`Agent::learn`]: stores the transition (a collision into the
    /// collision memory too) and draws the update's batch into [`RlnnAgent::last_batch`];
    /// false, and no batch, while the buffer holds fewer than `learning_starts` transitions.
    ///
    /// # Panics
    /// If `action >= num_actions()` or an observation has the wrong length.
    fn stage(&mut self, t: Transition<'_>) -> bool {
        let outputs = self.state.config.network.outputs;
        assert!(
            t.action < outputs,
            "learn: action {} out of range for {outputs} actions",
            t.action
        );
        self.state.replay.push(t);
        if let Some(memory) = &mut self.state.collisions
            && t.terminal
        {
            memory.push(t);
        }
        if self.state.replay.len() < self.state.config.learning_starts {
            return false;
        }
        let remembered = self.collision_shortfall();
        self.state.replay.sample_into(
            self.state.config.batch_size - remembered,
            &mut self.state.rng,
            &mut self.scratch.batch,
        );
        if let Some(memory) = &self.state.collisions {
            memory.append_sample(remembered, &mut self.state.rng, &mut self.scratch.batch);
        }
        true
    }

    /// Counts an update made; true when the target network is due to be synced after it.
    fn count_update(&mut self) -> bool {
        self.state.updates += 1;
        self.state
            .config
            .target_sync_every
            .is_some_and(|every| self.state.updates.is_multiple_of(every as u64))
    }

    /// How many of this batch's transitions come from the collision memory: the replay
    /// buffer's shortfall of collisions below `collision_share` (rounded at random, so that on
    /// average the batch holds the share). The rng is drawn from only for a fractional shortfall:
    /// while the buffer has collisions enough, training is exactly as without a memory.
    fn collision_shortfall(&mut self) -> usize {
        let batch = self.state.config.batch_size;
        let Some(memory) = &self.state.collisions else {
            return 0;
        };
        if memory.is_empty() || self.state.replay.len() <= batch {
            return 0;
        }
        let own = self.state.replay.terminal_count() as Real / self.state.replay.len() as Real;
        let wanted = (self.state.config.collision_share - own).max(0.0) * (batch - 1) as Real;
        let whole = wanted.floor();
        let extra = wanted > whole && self.state.rng.random::<Real>() < wanted - whole;
        (whole as usize + usize::from(extra)).min(batch - 1)
    }

    /// Bootstrap targets of eq. 4 for the gathered batch into `scratch.targets`.
    fn compute_targets(&mut self) {
        let Scratch {
            ws,
            batch,
            targets,
            next_actions,
            ..
        } = &mut self.scratch;
        let bootstrap_net = self.state.target.as_ref().unwrap_or(&self.state.net);
        targets.clear();
        if self.state.config.double_q {
            // Double Q-learning: argmax from the trained network, value from the target.
            let q_online = self.state.net.forward_batch(&batch.next_obs, ws);
            next_actions.clear();
            next_actions.extend(q_online.row_iter().map(|row| {
                let (mut best, mut best_q) = (0, row[0]);
                for (a, &q) in row.iter().enumerate().skip(1) {
                    if q > best_q {
                        (best, best_q) = (a, q);
                    }
                }
                best
            }));
            let q_next = bootstrap_net.forward_batch(&batch.next_obs, ws);
            targets.extend(
                next_actions
                    .iter()
                    .enumerate()
                    .map(|(b, &a)| q_next[(b, a)]),
            );
        } else {
            let q_next = bootstrap_net.forward_batch(&batch.next_obs, ws);
            // max_a Q(next, a) of every sample, a column (contiguous over the batch) at a time;
            // nalgebra's `row(b).max()` folds the same way but through a strided iterator.
            targets.extend_from_slice(q_next.column(0).as_slice());
            for column in q_next.column_iter().skip(1) {
                for (max, &q) in targets.iter_mut().zip(column.as_slice()) {
                    *max = max.simd_max(q);
                }
            }
        }
        for ((target, &r), &terminal) in
            targets.iter_mut().zip(&batch.rewards).zip(&batch.terminals)
        {
            let ends = terminal && self.state.config.terminal_on_collision;
            *target = if ends {
                r
            } else {
                r + self.state.config.gamma * *target
            };
        }
    }
}

impl Agent for RlnnAgent {
    fn act(&mut self, obs: &[Real], temperature: Real) -> usize {
        let q = &mut self.scratch.q;
        q.resize(self.state.config.network.outputs, 0.0);
        self.state.net.forward(obs, q);
        sample_boltzmann(q, temperature, &mut self.state.rng)
    }

    fn greedy_action(&self, obs: &[Real]) -> usize {
        let mut stack = [0.0; 16];
        let outputs = self.state.config.network.outputs;
        if outputs <= stack.len() {
            let q = &mut stack[..outputs];
            self.state.net.forward(obs, q);
            greedy(q)
        } else {
            let mut q = vec![0.0; outputs];
            self.state.net.forward(obs, &mut q);
            greedy(&q)
        }
    }

    fn q_values(&self, obs: &[Real], out: &mut [Real]) {
        self.state.net.forward(obs, out);
    }

    /// Pushes the transition (a collision into the collision memory too), samples a batch that
    /// includes it (all stored transitions while fewer than `batch_size`; with a collision
    /// memory, the buffer's shortfall of collisions drawn from there), computes eq. 4's targets from the
    /// target network (or the network itself, or both for double Q-learning), and makes one
    /// back-propagation step. Returns the batch's loss before the step;
    /// 0 while the buffer holds fewer than `learning_starts` transitions.
    ///
    /// # Panics
    /// If `action >= num_actions()` or an observation has the wrong length.
    fn learn(&mut self, t: Transition<'_>) -> Real {
        if !self.stage(t) {
            return 0.0;
        }
        self.compute_targets();
        let Scratch {
            ws,
            grads,
            batch,
            targets,
            ..
        } = &mut self.scratch;
        let td_batch = MlpBatch {
            loss: self.state.config.td_loss(),
            x: &batch.obs,
            actions: &batch.actions,
            targets,
        };
        let loss = self.state.net.backprop_with(td_batch, ws, grads);
        self.state.optimizer.step(&mut self.state.net, grads);
        if self.count_update()
            && let Some(target) = &mut self.state.target
        {
            target.copy_parameters_from(&self.state.net);
        }
        loss
    }

    fn num_actions(&self) -> usize {
        self.state.config.network.outputs
    }
}
