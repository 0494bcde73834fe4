//! Both agents are deterministic for a seed, and a serialised agent (a checkpoint) resumes
//! bit-identically.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::Real;
use rlnn_core::agent::{Agent, RlnnAgent, RlnnConfig, TabularAgent, TabularConfig, Transition};
use rlnn_core::nn::{OptimizerConfig, OptimizerKind};

/// A toy stream of transitions: readings in [0, 1], the agent's own actions, eq. 5's rewards.
struct Stream {
    rng: Pcg64,
    obs: Vec<Real>,
}

impl Stream {
    fn new(seed: u64) -> Self {
        let mut rng = Pcg64::seed_from_u64(seed);
        let obs = (0..8).map(|_| rng.random_range(0.0..1.0)).collect();
        Stream { rng, obs }
    }

    /// One step: act, learn; returns (action, loss bits, Q bits) to compare runs exactly.
    fn step(&mut self, agent: &mut dyn Agent, temperature: Real) -> (usize, u32, Vec<u32>) {
        let action = agent.act(&self.obs, temperature);
        let next: Vec<Real> = (0..8).map(|_| self.rng.random_range(0.0..1.0)).collect();
        let collided = next[0] < 0.05;
        let reward = if collided {
            -1.0
        } else if action == 0 {
            0.02
        } else {
            -0.01
        };
        let loss = agent.learn(Transition::new(&self.obs, action, reward, &next, collided));
        self.obs = next;
        let mut q = vec![0.0; agent.num_actions()];
        agent.q_values(&self.obs, &mut q);
        (
            action,
            loss.to_bits(),
            q.iter().map(|v| v.to_bits()).collect(),
        )
    }
}

fn run(agent: &mut dyn Agent, stream: &mut Stream, steps: usize) -> Vec<(usize, u32, Vec<u32>)> {
    (0..steps)
        .map(|i| stream.step(agent, 0.2 / (1.0 + i as Real * 0.01)))
        .collect()
}

fn rlnn_configs() -> Vec<RlnnConfig> {
    vec![
        RlnnConfig {
            replay_capacity: 100,
            ..RlnnConfig::paper()
        },
        RlnnConfig {
            replay_capacity: 50,
            batch_size: 16,
            target_sync_every: Some(7),
            optimizer: OptimizerConfig {
                kind: OptimizerKind::Adam,
                learning_rate: 1e-3,
                max_grad_norm: Some(1.0),
                ..OptimizerConfig::paper()
            },
            ..RlnnConfig::paper()
        },
        RlnnConfig {
            optimizer: OptimizerConfig {
                kind: OptimizerKind::Momentum,
                ..OptimizerConfig::paper()
            },
            learning_starts: 10,
            ..RlnnConfig::paper()
        },
    ]
}

#[test]
fn rlnn_agent_is_deterministic_for_a_seed() {
    for cfg in rlnn_configs() {
        let mut a = RlnnAgent::new(cfg.clone(), 3).unwrap();
        let mut b = RlnnAgent::new(cfg.clone(), 3).unwrap();
        let mut c = RlnnAgent::new(cfg, 4).unwrap();
        let ra = run(&mut a, &mut Stream::new(1), 300);
        assert_eq!(ra, run(&mut b, &mut Stream::new(1), 300));
        assert_ne!(ra, run(&mut c, &mut Stream::new(1), 300));
    }
}

#[test]
fn rlnn_checkpoint_resumes_bit_identically() {
    for cfg in rlnn_configs() {
        let mut agent = RlnnAgent::new(cfg, 5).unwrap();
        let mut stream = Stream::new(2);
        run(&mut agent, &mut stream, 150); // wraps the smaller replay buffers
        let checkpoint = serde_json::to_string(&agent).unwrap();
        let mut resumed: RlnnAgent = serde_json::from_str(&checkpoint).unwrap();
        let mut stream2 = Stream {
            rng: stream.rng.clone(),
            obs: stream.obs.clone(),
        };
        assert_eq!(
            run(&mut agent, &mut stream, 200),
            run(&mut resumed, &mut stream2, 200)
        );
        assert_eq!(agent.network(), resumed.network());
        assert_eq!(
            serde_json::to_string(&agent).unwrap(),
            serde_json::to_string(&resumed).unwrap()
        );
    }
}

#[test]
fn corrupt_rlnn_checkpoints_are_rejected() {
    // Edited as text: the rng's state is a u128, which serde_json::Value cannot hold. The
    // values edited below are pinned here, independent of the defaults. The settings are TOML
    // text inside the state (see `toml_text`), so the edits are TOML lines.
    let mut config = RlnnConfig {
        gamma: 0.9,
        target_sync_every: None,
        ..RlnnConfig::default()
    };
    config.optimizer.learning_rate = 0.05;
    let agent = RlnnAgent::new(config, 0).unwrap();
    let good = serde_json::to_string(&agent).unwrap();
    let edit = |from: &str, to: &str| {
        assert!(good.contains(from), "checkpoint lacks {from}");
        serde_json::from_str::<RlnnAgent>(&good.replacen(from, to, 1))
    };
    assert!(
        edit("hidden = 16", "hidden = 12").is_err(),
        "network shape differs from config"
    );
    assert!(
        edit("target_sync_every = 0", "target_sync_every = 5").is_err(),
        "no target network"
    );
    let err = edit("gamma = 0.9", "gamma = 2.0").unwrap_err();
    assert!(err.to_string().contains("rlnn.gamma"), "{err}");
    // The first learning_rate is agent.optimizer's; the optimiser's own copy then disagrees.
    let err = edit("learning_rate = 0.05", "learning_rate = 0.5").unwrap_err();
    assert!(err.to_string().contains("optimizer"), "{err}");
    assert!(edit("gamma = 0.9", "gamma = 0.9").is_ok());
}

#[test]
fn tabular_agent_is_deterministic_and_resumes_bit_identically() {
    let cfg = TabularConfig::default();
    let mut a = TabularAgent::new(cfg.clone(), 8, 5, 9).unwrap();
    let mut b = TabularAgent::new(cfg, 8, 5, 9).unwrap();
    let (mut sa, mut sb) = (Stream::new(3), Stream::new(3));
    assert_eq!(run(&mut a, &mut sa, 500), run(&mut b, &mut sb, 500));
    let mut resumed: TabularAgent =
        serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
    assert_eq!(run(&mut a, &mut sa, 500), run(&mut resumed, &mut sb, 500));
}
