//! Lane groups (issue 14): runs of one config that differ only in their seed, trained in
//! lockstep so that their networks' updates share vector instructions ([`crate::nn::LaneParams`]).
//!
//! Each lane keeps its own env, replay buffer, rng streams and metrics (its own [`Trainer`]);
//! only the network arithmetic is batched, and it is the single run's arithmetic lane by lane,
//! so lane k ends bit-identical to `rlnn train --seed k`. Between epochs every lane's networks
//! live in its agent as usual, so checkpoints, model files and divergence checks are the single
//! run's.

use super::config::{Algo, ValidConfig};
use super::learner::Learner;
use super::metrics::EpochMetrics;
use super::runner::{EpochInProgress, StepRecord, Trainer};
use crate::agent::RlnnAgent;
use crate::nn::{
    LANE_WIDTH, LaneBatch, LaneParams, LaneUpdate, LaneWork, Lanes, MlpShape, lane_sgd_update,
    packed_products_fuse,
};
use crate::{Error, Real, Result};

/// Whether runs of `config` can share a lane group: RLNN runs on plain SGD without double
/// Q-learning ([`RlnnAgent::fits_lanes`]). Others train one at a time.
pub fn fits_lanes(config: &ValidConfig) -> bool {
    config.algo == Algo::Rlnn && config.env.robots == 1 && RlnnAgent::fits_lanes(&config.rlnn)
}

/// The key that lanes of one group share: the config but its seed.
pub fn lane_key(config: &ValidConfig) -> String {
    let mut c = (**config).clone();
    c.seed = 0;
    c.to_toml_string()
}

/// One chunk of [`LANE_WIDTH`] lanes: their networks side by side, and buffers.
struct Chunk {
    net: LaneParams,
    target: Option<LaneParams>,
    batch: LaneBatch,
    work: LaneWork,
    obs: Vec<Lanes>,
    q: Vec<Lanes>,
    q_lane: Vec<Real>,
}

impl Chunk {
    fn new(shape: MlpShape, target: bool) -> Self {
        Chunk {
            net: LaneParams::zeros(shape),
            target: target.then(|| LaneParams::zeros(shape)),
            batch: LaneBatch::default(),
            work: LaneWork::new(shape),
            obs: vec![[0.0; LANE_WIDTH]; shape.inputs],
            q: vec![[0.0; LANE_WIDTH]; shape.outputs],
            q_lane: vec![0.0; shape.outputs],
        }
    }
}

fn agent(trainer: &mut Trainer) -> &mut RlnnAgent {
    match trainer.learner_mut() {
        Learner::Rlnn(agent) => agent,
        Learner::Tabular(_) => {
            unreachable!("lane groups hold RLNN runs only (checked by check_lanes)")
        }
    }
}

/// Checks `trainers` can run as one lane group: RLNN on plain SGD, one config but the seed,
/// all at the same epoch.
pub fn check_lanes(trainers: &[Trainer]) -> Result<()> {
    let Some(first) = trainers.first() else {
        return Err(Error::InvalidArgument(
            "a lane group needs at least one run".into(),
        ));
    };
    if !fits_lanes(first.config()) {
        return Err(Error::InvalidArgument(
            "lane groups train one-robot RLNN runs on plain SGD without double Q-learning".into(),
        ));
    }
    let key = lane_key(first.config());
    for t in &trainers[1..] {
        if lane_key(t.config()) != key {
            return Err(Error::InvalidArgument(
                "the runs of a lane group must share their config but for the seed".into(),
            ));
        }
        if t.epoch() != first.epoch() {
            return Err(Error::InvalidArgument(format!(
                "the runs of a lane group must be at the same epoch, got {} and {}",
                first.epoch(),
                t.epoch()
            )));
        }
    }
    Ok(())
}

/// Run one epoch of every trainer in lockstep; the caller ([`super::drive_lanes`]) has checked
/// them with [`check_lanes`]. Returns each trainer's result, as [`Trainer::run_epoch`] would
/// give it; fails as a whole if an epoch cannot start (its map cannot be built).
pub(crate) fn run_lane_epoch(trainers: &mut [Trainer]) -> Result<Vec<Result<(EpochMetrics, f64)>>> {
    let config = trainers[0].config().clone();
    let shape = config.rlnn.network;
    let has_target = config.rlnn.target_sync_every.is_some();
    let mut chunks: Vec<Chunk> = (0..trainers.len().div_ceil(LANE_WIDTH))
        .map(|_| Chunk::new(shape, has_target))
        .collect();
    let mut epochs: Vec<EpochInProgress> = trainers
        .iter_mut()
        .map(Trainer::begin_epoch)
        .collect::<Result<_>>()?;
    for (k, trainer) in trainers.iter_mut().enumerate() {
        let chunk = &mut chunks[k / LANE_WIDTH];
        let agent = agent(trainer);
        chunk.net.load(k % LANE_WIDTH, agent.network());
        if let (Some(lanes), Some(target)) = (&mut chunk.target, agent.target_network()) {
            lanes.load(k % LANE_WIDTH, target);
        }
    }
    let mut rule = LaneUpdate {
        loss: config.rlnn.td_loss(),
        gamma: config.rlnn.gamma,
        terminal_on_collision: config.rlnn.terminal_on_collision,
        max_grad_norm: config.rlnn.optimizer.max_grad_norm,
        learning_rate: 0.0,
        fused: packed_products_fuse(),
    };
    let mut steps: Vec<StepRecord> = Vec::with_capacity(trainers.len());
    for step in 1..=config.steps_per_epoch as u32 {
        steps.clear();
        let mut staged = 0;
        for ((chunk, lanes), epochs) in chunks
            .iter_mut()
            .zip(trainers.chunks_mut(LANE_WIDTH))
            .zip(epochs.chunks_mut(LANE_WIDTH))
        {
            for (slot, trainer) in lanes.iter().enumerate() {
                for (x, &v) in chunk.obs.iter_mut().zip(trainer.observation()) {
                    x[slot] = v;
                }
            }
            chunk.net.forward_one(&chunk.obs, &mut chunk.q);
            for (slot, trainer) in lanes.iter_mut().enumerate() {
                for (q, lanes) in chunk.q_lane.iter_mut().zip(&chunk.q) {
                    *q = lanes[slot];
                }
                let epoch = &mut epochs[slot];
                let action = agent(trainer).sample_action(&chunk.q_lane, epoch.temperature);
                let (record, learns) = trainer.take_step(epoch, step, action, |learner, t| {
                    let Learner::Rlnn(agent) = learner else {
                        unreachable!("checked by check_lanes")
                    };
                    agent.stage_indices(t)
                });
                steps.push(record);
                staged += usize::from(learns);
            }
        }
        // Same config, same step: every lane trains, or none yet (learning_starts).
        assert!(
            staged == 0 || staged == trainers.len(),
            "lanes of one config train at the same steps"
        );
        if staged == 0 {
            for (epoch, &record) in epochs.iter_mut().zip(&steps) {
                epoch.record(record, 0.0);
            }
            continue;
        }
        // Each lane's batch, read only now: its rows were asked for when it was drawn, and
        // have arrived while the other lanes stepped their worlds.
        for (chunk, lanes) in chunks.iter_mut().zip(trainers.chunks_mut(LANE_WIDTH)) {
            for (slot, trainer) in lanes.iter_mut().enumerate() {
                let agent = agent(trainer);
                if slot == 0 {
                    chunk.batch.reset(agent.staged().count(), shape.inputs);
                }
                for (b, t) in agent.staged().enumerate() {
                    let outcome = (t.action, t.reward, t.terminal);
                    chunk.batch.set(slot, b, t.obs, t.next_obs, outcome);
                }
            }
        }
        for (c, (chunk, lanes)) in chunks
            .iter_mut()
            .zip(trainers.chunks_mut(LANE_WIDTH))
            .enumerate()
        {
            // The lanes' optimisers and update counts move alike (one config, one step).
            let mut sync = false;
            for trainer in lanes.iter_mut() {
                let agent = agent(trainer);
                rule.learning_rate = agent.advance_optimizer();
                sync = agent.count_update();
            }
            let Chunk {
                net,
                target,
                batch,
                work,
                ..
            } = chunk;
            let loss = lane_sgd_update(net, target.as_ref(), batch, &rule, work);
            if sync && let Some(target) = target {
                target.clone_from(net);
            }
            for (slot, &loss) in loss.iter().enumerate().take(lanes.len()) {
                let k = c * LANE_WIDTH + slot;
                epochs[k].record(steps[k], loss);
            }
        }
    }
    for (k, trainer) in trainers.iter_mut().enumerate() {
        let chunk = &chunks[k / LANE_WIDTH];
        let (net, target) = agent(trainer).networks_mut();
        chunk.net.store(k % LANE_WIDTH, net);
        if let (Some(lanes), Some(target)) = (&chunk.target, target) {
            lanes.store(k % LANE_WIDTH, target);
        }
    }
    Ok(trainers
        .iter_mut()
        .zip(epochs)
        .map(|(trainer, epoch)| {
            trainer
                .finish_epoch(epoch)
                .map(|(metrics, wall)| (metrics.clone(), wall))
        })
        .collect())
}
