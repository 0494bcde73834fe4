//! The RLNN agent: Q-learning whose Q-function is the back-propagation network (section 3),
//! trained after every action on the newest transition plus replayed experience.

use nalgebra::SimdPartialOrd;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::Agent;
use super::boltzmann::{greedy, sample_boltzmann};
use super::replay::{ReplayBatch, ReplayBuffer};
use crate::nn::{Mlp, MlpGradients, MlpShape, MlpWorkspace, Optimizer, OptimizerConfig};
use crate::{Error, Real, Result};

/// Settings of an [`RlnnAgent`] (the `rlnn` table of a config).
///
/// Defaults will be tuned by the experiment owner; every one is set in [`Default`] below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RlnnConfig {
    /// Layer sizes; default the paper's 8-16-5 (section 4.2).
    pub network: MlpShape,
    /// Optimiser; default plain SGD, the paper's back-propagation.
    pub optimizer: OptimizerConfig,
    /// Discount factor of eq. 1 and eq. 4, in (0, 1).
    pub gamma: Real,
    /// Transitions kept for replay (section 3.1).
    pub replay_capacity: usize,
    /// Transitions per update, the newest included.
    pub batch_size: usize,
    /// Copy the network into a frozen target network every this many updates; `None` (the
    /// paper's) bootstraps eq. 4 from the network being trained. In a config file, `0` means
    /// `None` (TOML has no null).
    #[serde(
        serialize_with = "crate::nn::none_as_zero",
        deserialize_with = "crate::nn::zero_as_none"
    )]
    pub target_sync_every: Option<usize>,
    /// Whether a terminal transition (a collision) ends the bootstrap: target `= r` instead of
    /// `r + gamma * max_b Q(y, b)`.
    pub terminal_on_collision: bool,
    /// Store transitions without training until the buffer holds this many (0 or 1: train from
    /// the first step, as the paper does).
    pub learning_starts: usize,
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
            ..RlnnConfig::default()
        }
    }

    /// Checks every value; errors name the dotted key `<prefix>.<field>`, `prefix` being the
    /// table this config was read from (`rlnn` in an experiment config).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let key = |field: &str| format!("{prefix}.{field}");
        self.network.validate(&key("network"))?;
        self.optimizer.validate(&key("optimizer"))?;
        if !(self.gamma > 0.0 && self.gamma < 1.0) {
            return Err(Error::config(
                key("gamma"),
                format!("must be in (0, 1) (eq. 1), got {}", self.gamma),
            ));
        }
        if self.replay_capacity == 0 {
            return Err(Error::config(key("replay_capacity"), "must be at least 1"));
        }
        if self.batch_size == 0 {
            return Err(Error::config(key("batch_size"), "must be at least 1"));
        }
        if self.batch_size > self.replay_capacity {
            return Err(Error::config(
                key("batch_size"),
                format!(
                    "must not exceed {prefix}.replay_capacity = {}, got {}",
                    self.replay_capacity, self.batch_size
                ),
            ));
        }
        if self.target_sync_every == Some(0) {
            return Err(Error::config(
                key("target_sync_every"),
                "must be at least 1 (or absent for no target network)",
            ));
        }
        if self.learning_starts > self.replay_capacity {
            return Err(Error::config(
                key("learning_starts"),
                format!(
                    "must not exceed {prefix}.replay_capacity = {} (training would never start), got {}",
                    self.replay_capacity, self.learning_starts
                ),
            ));
        }
        Ok(())
    }
}

/// Q-learning with the network as Q (Figure 3), Boltzmann exploration (eq. 3), targets of
/// eq. 4, and replay of past transitions with the newest always included.
///
/// Deterministic for a seed: the same seed and the same calls give bit-identical results on the
/// same machine. Serialising it captures everything (network, target, optimiser state, replay,
/// rng, counters), so a deserialised agent continues bit-identically.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "RlnnAgentState")]
pub struct RlnnAgent {
    config: RlnnConfig,
    net: Mlp,
    target: Option<Mlp>,
    optimizer: Optimizer,
    replay: ReplayBuffer,
    rng: Pcg64,
    updates: u64,
    #[serde(skip)]
    scratch: Scratch,
}

/// Buffers reused by every update; no state, so checkpoints skip them.
#[derive(Debug, Clone, Default)]
struct Scratch {
    ws: MlpWorkspace,
    grads: MlpGradients,
    batch: ReplayBatch,
    targets: Vec<Real>,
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
            q: vec![0.0; config.network.outputs],
        }
    }
}

/// The serialised form of an [`RlnnAgent`], checked on the way in.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RlnnAgentState {
    config: RlnnConfig,
    net: Mlp,
    target: Option<Mlp>,
    optimizer: Optimizer,
    replay: ReplayBuffer,
    rng: Pcg64,
    updates: u64,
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
        let scratch = Scratch::new(&s.config);
        Ok(RlnnAgent {
            config: s.config,
            net: s.net,
            target: s.target,
            optimizer: s.optimizer,
            replay: s.replay,
            rng: s.rng,
            updates: s.updates,
            scratch,
        })
    }
}

impl RlnnAgent {
    /// A fresh agent: validates `config`, initialises the network from `seed` (Glorot, see
    /// [`Mlp::new`]), copies it into the target network if one is configured.
    pub fn new(config: RlnnConfig, seed: u64) -> Result<Self> {
        config.validate("rlnn")?;
        let mut rng = Pcg64::seed_from_u64(seed);
        let net = Mlp::new(config.network, &mut rng)?;
        let target = config.target_sync_every.map(|_| net.clone());
        let optimizer = Optimizer::new(config.optimizer.clone())?;
        let replay = ReplayBuffer::new(config.network.inputs, config.replay_capacity)?;
        let scratch = Scratch::new(&config);
        Ok(RlnnAgent {
            config,
            net,
            target,
            optimizer,
            replay,
            rng,
            updates: 0,
            scratch,
        })
    }

    /// The settings.
    pub fn config(&self) -> &RlnnConfig {
        &self.config
    }

    /// The network being trained.
    pub fn network(&self) -> &Mlp {
        &self.net
    }

    /// The frozen target network, if `target_sync_every` is set.
    pub fn target_network(&self) -> Option<&Mlp> {
        self.target.as_ref()
    }

    /// The network, consuming the agent.
    pub fn into_network(self) -> Mlp {
        self.net
    }

    /// Replaces the network (e.g. loaded from a model file): also resets the target network to
    /// it and forgets the optimiser state, which belonged to the old weights. Keeps the replay
    /// buffer and rng. Errors if the shape is not `rlnn.network`'s.
    pub fn set_network(&mut self, net: Mlp) -> Result<()> {
        if net.shape() != self.config.network {
            return Err(Error::InvalidArgument(format!(
                "network shape {:?} does not match rlnn.network {:?}",
                net.shape(),
                self.config.network
            )));
        }
        if let Some(target) = &mut self.target {
            target.copy_parameters_from(&net);
        }
        self.net = net;
        self.optimizer.reset();
        Ok(())
    }

    /// The replay buffer.
    pub fn replay(&self) -> &ReplayBuffer {
        &self.replay
    }

    /// The optimiser and its state.
    pub fn optimizer(&self) -> &Optimizer {
        &self.optimizer
    }

    /// Network updates made so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Bootstrap targets of eq. 4 for the gathered batch into `scratch.targets`.
    fn compute_targets(&mut self) {
        let Scratch {
            ws, batch, targets, ..
        } = &mut self.scratch;
        let bootstrap_net = self.target.as_ref().unwrap_or(&self.net);
        let q_next = bootstrap_net.forward_batch(&batch.next_obs, ws);
        // max_a Q(next, a) of every sample, a column (contiguous over the batch) at a time;
        // nalgebra's `row(b).max()` folds the same way but through a strided iterator.
        targets.clear();
        targets.extend_from_slice(q_next.column(0).as_slice());
        for column in q_next.column_iter().skip(1) {
            for (max, &q) in targets.iter_mut().zip(column.as_slice()) {
                *max = max.simd_max(q);
            }
        }
        for ((target, &r), &terminal) in
            targets.iter_mut().zip(&batch.rewards).zip(&batch.terminals)
        {
            let ends = terminal && self.config.terminal_on_collision;
            *target = if ends {
                r
            } else {
                r + self.config.gamma * *target
            };
        }
    }
}

impl Agent for RlnnAgent {
    fn act(&mut self, obs: &[Real], temperature: Real) -> usize {
        let q = &mut self.scratch.q;
        q.resize(self.config.network.outputs, 0.0);
        self.net.forward(obs, q);
        sample_boltzmann(q, temperature, &mut self.rng)
    }

    fn greedy_action(&self, obs: &[Real]) -> usize {
        let mut stack = [0.0; 16];
        let outputs = self.config.network.outputs;
        if outputs <= stack.len() {
            let q = &mut stack[..outputs];
            self.net.forward(obs, q);
            greedy(q)
        } else {
            let mut q = vec![0.0; outputs];
            self.net.forward(obs, &mut q);
            greedy(&q)
        }
    }

    fn q_values(&self, obs: &[Real], out: &mut [Real]) {
        self.net.forward(obs, out);
    }

    /// Pushes the transition, samples a batch that includes it (all stored transitions while
    /// fewer than `batch_size`), computes eq. 4's targets from the target network (or the network
    /// itself), and makes one back-propagation step. Returns the batch's loss before the step;
    /// 0 while the buffer holds fewer than `learning_starts` transitions.
    ///
    /// # Panics
    /// If `action >= num_actions()` or an observation has the wrong length.
    fn learn(
        &mut self,
        obs: &[Real],
        action: usize,
        reward: Real,
        next_obs: &[Real],
        terminal: bool,
    ) -> Real {
        let outputs = self.config.network.outputs;
        assert!(
            action < outputs,
            "learn: action {action} out of range for {outputs} actions"
        );
        self.replay.push(obs, action, reward, next_obs, terminal);
        if self.replay.len() < self.config.learning_starts {
            return 0.0;
        }
        self.replay.sample_into(
            self.config.batch_size,
            &mut self.rng,
            &mut self.scratch.batch,
        );
        self.compute_targets();
        let Scratch {
            ws,
            grads,
            batch,
            targets,
            ..
        } = &mut self.scratch;
        let loss = self
            .net
            .backprop(&batch.obs, &batch.actions, targets, ws, grads);
        self.optimizer.step(&mut self.net, grads);
        self.updates += 1;
        if let (Some(target), Some(every)) = (&mut self.target, self.config.target_sync_every)
            && self.updates.is_multiple_of(every as u64)
        {
            target.copy_parameters_from(&self.net);
        }
        loss
    }

    fn num_actions(&self) -> usize {
        self.config.network.outputs
    }
}
