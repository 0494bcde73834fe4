//! Cost of one learning step: an RLNN update at the paper's 8-16-5 and batch 32 (one runs after
//! every env step, 500,000 in a full run), and one tabular update.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::Real;
use rlnn_core::agent::{Agent, RlnnAgent, RlnnConfig, TabularAgent, TabularConfig, Transition};
use rlnn_core::nn::{Mlp, MlpShape};

/// `(obs, action, reward, next_obs, terminal)`, owned.
type Stored = (Vec<Real>, usize, Real, Vec<Real>, bool);

/// 1024 random transitions, replayed in a loop so the bench measures the learner alone.
fn transitions() -> Vec<Stored> {
    let mut rng = Pcg64::seed_from_u64(0);
    (0..1024)
        .map(|_| {
            let obs = (0..8).map(|_| rng.random_range(0.0..1.0)).collect();
            let next = (0..8).map(|_| rng.random_range(0.0..1.0)).collect();
            let collided = rng.random_bool(0.02);
            (
                obs,
                rng.random_range(0..5),
                if collided { -1.0 } else { 0.02 },
                next,
                collided,
            )
        })
        .collect()
}

/// Drives `agent.learn` over the transitions; fills the replay buffer first.
fn bench_learn(c: &mut Criterion, name: &str, agent: &mut dyn Agent) {
    let data = transitions();
    for (o, a, r, n, t) in data.iter().cycle().take(20_000) {
        agent.learn(Transition::new(o, *a, *r, n, *t));
    }
    let mut i = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (o, a, r, n, t) = &data[i % data.len()];
            i += 1;
            black_box(agent.learn(Transition::new(black_box(o), *a, *r, n, *t)))
        })
    });
}

fn rlnn_learn(c: &mut Criterion) {
    let mut agent = RlnnAgent::new(RlnnConfig::default(), 1).unwrap();
    bench_learn(c, "rlnn_learn_batch32_sgd", &mut agent);
    let cfg = RlnnConfig {
        target_sync_every: Some(1000),
        ..Default::default()
    };
    let mut agent = RlnnAgent::new(cfg, 1).unwrap();
    bench_learn(c, "rlnn_learn_batch32_sgd_target_net", &mut agent);
}

fn rlnn_act(c: &mut Criterion) {
    let mut agent = RlnnAgent::new(RlnnConfig::default(), 1).unwrap();
    let obs: Vec<Real> = (0..8).map(|i| i as Real / 8.0).collect();
    c.bench_function("rlnn_act", |b| {
        b.iter(|| black_box(agent.act(black_box(&obs), 0.1)))
    });
    let net = Mlp::new(MlpShape::default(), &mut Pcg64::seed_from_u64(0)).unwrap();
    let mut q = [0.0; 5];
    c.bench_function("mlp_forward_single", |b| {
        b.iter(|| net.forward(black_box(&obs), black_box(&mut q)))
    });
}

fn tabular_learn(c: &mut Criterion) {
    let mut agent = TabularAgent::new(TabularConfig::default(), 8, 5, 1).unwrap();
    bench_learn(c, "tabular_learn", &mut agent);
}

/// Minibatches of 32 drawn from 16 full replay buffers of the default 100,000 transitions (8 MB
/// each: together far larger than the caches), one batch from each buffer: divide by 16 for one
/// draw and gather.
fn replay_gather(c: &mut Criterion) {
    use rlnn_core::agent::{ReplayBatch, ReplayBuffer};
    let data = transitions();
    let buffers: Vec<ReplayBuffer> = (0..16)
        .map(|_| {
            let mut buffer = ReplayBuffer::new(8, 100_000).unwrap();
            for (o, a, r, n, t) in data.iter().cycle().take(100_000) {
                buffer.push(Transition::new(o, *a, *r, n, *t));
            }
            buffer
        })
        .collect();
    let mut rng = Pcg64::seed_from_u64(1);
    let mut batch = ReplayBatch::default();
    c.bench_function("replay_gather_batch32_16_buffers", |b| {
        b.iter(|| {
            for buffer in &buffers {
                buffer.sample_into(32, &mut rng, &mut batch);
                black_box(&batch);
            }
        })
    });
}

criterion_group!(benches, rlnn_learn, rlnn_act, tabular_learn, replay_gather);
criterion_main!(benches);
