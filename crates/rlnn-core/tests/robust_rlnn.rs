//! The RLNN learner's options beyond the paper (docs/RESULTS.md, "The late collapse"): the
//! collision memory and its share of every batch, double Q-learning targets, the Huber loss, a
//! halving learning rate. Each is off in `RlnnConfig::paper()`, and each does what it says.

use crate::common;

use common::assert_half_squared;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::Real;
use rlnn_core::agent::{Agent, LossKind, RlnnAgent, RlnnConfig, Transition};
use rlnn_core::nn::{
    Mlp, MlpBatch, MlpGradients, MlpShape, MlpWorkspace, Optimizer, OptimizerConfig, TdLoss,
};

fn random_obs(rng: &mut Pcg64) -> [Real; 8] {
    std::array::from_fn(|_| rng.random::<Real>())
}

fn q(net: &Mlp, x: &[Real]) -> Vec<Real> {
    let mut out = vec![0.0; net.shape().outputs];
    net.forward(x, &mut out);
    out
}

/// Feeds `steps` random transitions, one in `collision_every` a collision.
fn feed(agent: &mut RlnnAgent, rng: &mut Pcg64, steps: usize, collision_every: usize) {
    for step in 0..steps {
        let (x, y) = (random_obs(rng), random_obs(rng));
        let collided = collision_every > 0 && step % collision_every == collision_every - 1;
        let reward = if collided { -1.0 } else { 0.02 };
        agent.learn(Transition::new(&x, step % 5, reward, &y, collided));
    }
}

fn with_memory(memory: usize, share: Real) -> RlnnConfig {
    RlnnConfig {
        replay_capacity: 500,
        collision_memory: memory,
        collision_share: share,
        ..RlnnConfig::default()
    }
}

/// An agent without a collision memory and one with `memory` slots and `share`, both seeded 9
/// and fed the same 700 transitions, one in `collision_every` a collision.
fn plain_and_kept(memory: usize, share: Real, collision_every: usize) -> (RlnnAgent, RlnnAgent) {
    let mut plain = RlnnAgent::new(with_memory(0, 0.0), 9).unwrap();
    let mut kept = RlnnAgent::new(with_memory(memory, share), 9).unwrap();
    let (mut r1, mut r2) = (Pcg64::seed_from_u64(1), Pcg64::seed_from_u64(1));
    feed(&mut plain, &mut r1, 700, collision_every);
    feed(&mut kept, &mut r2, 700, collision_every);
    (plain, kept)
}

#[test]
fn the_collision_memory_holds_collisions_only_and_tops_every_batch_up_to_its_share() {
    let mut agent = RlnnAgent::new(with_memory(64, 0.25), 3).unwrap();
    let mut rng = Pcg64::seed_from_u64(5);
    feed(&mut agent, &mut rng, 2_000, 50);
    let memory = agent.collision_memory().unwrap();
    assert_eq!(memory.len(), 40);
    assert!((0..memory.len()).all(|i| memory.get(i).terminal));

    // A run of collision-free steps long enough for the replay buffer to forget every collision:
    // then 0.25 of the 31 transitions after the newest, 7.75, come from the memory, as 7 or 8,
    // at the batch's end, 8 in about three batches of four.
    let mut drawn = Vec::new();
    for step in 0..600 {
        feed(&mut agent, &mut rng, 1, 0);
        let batch = agent.last_batch();
        assert_eq!(batch.len(), 32);
        let collisions = batch.terminals.iter().filter(|&&t| t).count();
        if step >= 500 {
            assert!(batch.terminals[32 - collisions..].iter().all(|&t| t));
        }
        drawn.push(collisions);
    }
    assert_eq!(agent.replay().terminal_count(), 0);
    let late = &drawn[500..];
    assert!(late.iter().all(|&n| n == 7 || n == 8), "{late:?}");
    let mean = late.iter().sum::<usize>() as f64 / late.len() as f64;
    assert!((mean - 7.75).abs() < 0.15, "mean {mean}");
}

#[test]
fn while_the_buffer_holds_its_share_of_collisions_the_memory_changes_nothing() {
    // One step in two collides: the buffer's own share (0.5) is above the floor (0.25).
    let (plain, kept) = plain_and_kept(64, 0.25, 2);
    assert_eq!(plain.network(), kept.network());
    assert_eq!(kept.replay().terminal_count(), 250);
}

#[test]
fn without_a_memory_the_batches_forget_collisions_once_the_buffer_has() {
    let mut agent = RlnnAgent::new(with_memory(0, 0.0), 3).unwrap();
    let mut rng = Pcg64::seed_from_u64(5);
    feed(&mut agent, &mut rng, 2_000, 50);
    feed(&mut agent, &mut rng, 600, 0);
    assert!(agent.collision_memory().is_none());
    assert!(agent.last_batch().terminals.iter().all(|&t| !t));
}

#[test]
fn a_memory_with_no_share_trains_exactly_as_no_memory() {
    let (plain, kept) = plain_and_kept(64, 0.0, 7);
    assert_eq!(plain.network(), kept.network());
}

#[test]
fn double_q_values_the_trained_networks_choice_with_the_target_network() {
    let config = RlnnConfig {
        batch_size: 1,
        target_sync_every: Some(1_000_000),
        double_q: true,
        optimizer: OptimizerConfig {
            learning_rate: 0.5,
            max_grad_norm: None,
            ..OptimizerConfig::default()
        },
        ..RlnnConfig::default()
    };
    let mut agent = RlnnAgent::new(config, 4).unwrap();
    let mut rng = Pcg64::seed_from_u64(8);
    feed(&mut agent, &mut rng, 300, 10);
    let (net, target) = (
        agent.network().clone(),
        agent.target_network().unwrap().clone(),
    );
    let (x, y) = (random_obs(&mut rng), random_obs(&mut rng));
    let online_next = q(&net, &y);
    let choice = (0..5).fold(0, |b, a| {
        if online_next[a] > online_next[b] {
            a
        } else {
            b
        }
    });
    let target_next = q(&target, &y);
    let best_by_target = target_next
        .iter()
        .copied()
        .fold(Real::NEG_INFINITY, Real::max);
    assert_ne!(
        target_next[choice], best_by_target,
        "pick a case where double Q-learning differs from eq. 4's max"
    );
    let expected = 0.02 + 0.95 * target_next[choice];
    let e = q(&net, &x)[2] - expected;

    let loss = agent.learn(Transition::new(&x, 2, 0.02, &y, false));

    assert_half_squared(loss, e, "double Q-learning's target");
}

#[test]
fn double_q_needs_a_target_network() {
    let config = RlnnConfig {
        double_q: true,
        target_sync_every: None,
        ..RlnnConfig::default()
    };
    let message = RlnnAgent::new(config, 0).unwrap_err().to_string();
    assert!(
        message.contains("double_q") && message.contains("target_sync_every"),
        "{message}"
    );
}

/// Gradients of one sample whose TD error is `e`, under `loss`.
fn one_sample_gradients(loss: TdLoss, e: Real) -> (Real, MlpGradients) {
    let shape = MlpShape::default();
    let net = Mlp::new(shape, &mut Pcg64::seed_from_u64(2)).unwrap();
    let x = [0.3; 8];
    let target = q(&net, &x)[1] - e;
    let mut ws = MlpWorkspace::new(shape, 1);
    let mut grads = MlpGradients::zeros(shape);
    let batch = MlpBatch {
        loss,
        x: &x,
        actions: &[1],
        targets: &[target],
    };
    let value = net.backprop_with(batch, &mut ws, &mut grads);
    (value, grads)
}

#[test]
fn the_huber_loss_is_the_squared_loss_inside_delta_and_linear_beyond() {
    let huber = TdLoss::Huber { delta: 0.5 };
    let (small_sq, small_sq_grads) = one_sample_gradients(TdLoss::Squared, 0.25);
    let (small_h, small_h_grads) = one_sample_gradients(huber, 0.25);
    assert_eq!(small_sq, small_h);
    assert_eq!(small_sq_grads.tensors(), small_h_grads.tensors());

    let (big_sq, big_sq_grads) = one_sample_gradients(TdLoss::Squared, 2.0);
    let (big_h, big_h_grads) = one_sample_gradients(huber, 2.0);
    assert!((big_sq - 2.0).abs() < 1e-5 && (big_h - 0.5 * (2.0 - 0.25)).abs() < 1e-5);
    // The slope is clipped from 2 to 0.5: every gradient a quarter of the squared loss's.
    for (h, s) in big_h_grads.tensors().iter().zip(big_sq_grads.tensors()) {
        for (h, s) in h.iter().zip(s) {
            assert!(
                (h - s / 4.0).abs() <= 1e-6 * s.abs().max(1e-3),
                "{h} vs {s} / 4"
            );
        }
    }
}

#[test]
fn the_config_selects_the_huber_loss() {
    let config = RlnnConfig {
        loss: LossKind::Huber,
        huber_delta: 0.1,
        ..RlnnConfig::default()
    };
    assert_eq!(config.td_loss(), TdLoss::Huber { delta: 0.1 });
    assert_eq!(RlnnConfig::paper().td_loss(), TdLoss::Squared);
}

#[test]
fn the_learning_rate_halves_every_half_life() {
    let config = OptimizerConfig {
        learning_rate: 0.08,
        lr_half_life: Some(100),
        max_grad_norm: None,
        ..OptimizerConfig::default()
    };
    let shape = MlpShape::default();
    let mut net = Mlp::new(shape, &mut Pcg64::seed_from_u64(1)).unwrap();
    let mut grads = MlpGradients::zeros(shape);
    let mut optimizer = Optimizer::new(config).unwrap();
    assert_eq!(optimizer.learning_rate(), 0.08);
    for _ in 0..100 {
        optimizer.step(&mut net, &mut grads);
    }
    assert!((optimizer.learning_rate() - 0.04).abs() < 1e-7);
    for _ in 0..200 {
        optimizer.step(&mut net, &mut grads);
    }
    assert!((optimizer.learning_rate() - 0.01).abs() < 1e-7);
    let constant = Optimizer::new(OptimizerConfig::default()).unwrap();
    assert_eq!(
        constant.learning_rate(),
        OptimizerConfig::default().learning_rate
    );
}

#[test]
fn bad_values_of_the_new_keys_name_their_key() {
    let cases: Vec<(RlnnConfig, &str)> = vec![
        (
            RlnnConfig {
                huber_delta: 0.0,
                ..RlnnConfig::default()
            },
            "rlnn.huber_delta",
        ),
        (
            RlnnConfig {
                huber_delta: Real::NAN,
                ..RlnnConfig::default()
            },
            "rlnn.huber_delta",
        ),
        (with_memory(10, 1.0), "rlnn.collision_share"),
        (with_memory(10, -0.1), "rlnn.collision_share"),
        (with_memory(0, 0.25), "rlnn.collision_share"),
        (
            RlnnConfig {
                optimizer: OptimizerConfig {
                    lr_half_life: Some(0),
                    ..OptimizerConfig::default()
                },
                ..RlnnConfig::default()
            },
            "rlnn.optimizer.lr_half_life",
        ),
    ];
    for (config, key) in cases {
        let message = config.validate("rlnn").unwrap_err().to_string();
        assert!(message.contains(key), "{message} should name {key}");
    }
}

#[test]
fn a_checkpointed_agent_with_a_collision_memory_continues_bit_identically() {
    let mut agent = RlnnAgent::new(with_memory(64, 0.25), 21).unwrap();
    let mut rng = Pcg64::seed_from_u64(2);
    feed(&mut agent, &mut rng, 800, 20);
    let bytes = postcard::to_stdvec(&agent).unwrap();
    let mut restored: RlnnAgent = postcard::from_bytes(&bytes).unwrap();
    let mut rng2 = rng.clone();
    feed(&mut agent, &mut rng, 300, 20);
    feed(&mut restored, &mut rng2, 300, 20);
    assert_eq!(agent.network(), restored.network());
    assert_eq!(agent.collision_memory(), restored.collision_memory());
}

#[test]
fn a_buffer_too_large_for_memory_is_a_config_error_naming_its_key() {
    // 2^44 transitions of 16 values do not fit any address space, so the reservation fails on
    // every machine, overcommit or not.
    for (config, key) in [
        (
            RlnnConfig {
                replay_capacity: 1 << 44,
                ..RlnnConfig::default()
            },
            "rlnn.replay_capacity",
        ),
        (with_memory(1 << 44, 0.003), "rlnn.collision_memory"),
    ] {
        match RlnnAgent::new(config, 0) {
            Err(rlnn_core::Error::InvalidConfig {
                key: k, message, ..
            }) => {
                assert_eq!(k, key);
                assert!(message.contains("lower the replay capacity"), "{message}");
            }
            other => panic!("{key}: expected a config error, got {other:?}"),
        }
    }
}
