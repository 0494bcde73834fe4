//! End to end: both agents learn a small contextual task with their Boltzmann exploration
//! (each step ends, so Q(x, a) should become the expected reward).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::Real;
use rlnn_core::agent::{Agent, RlnnAgent, RlnnConfig, TabularAgent, TabularConfig, Transition};

/// The right action depends on which of two readings is larger: a wall on the left means turn
/// right (action 3), on the right turn left (action 4); a clear view means go forward (0).
fn best_action(obs: &[Real]) -> usize {
    if obs[0] > 0.6 {
        3
    } else if obs[7] > 0.6 {
        4
    } else {
        0
    }
}

fn observation(rng: &mut Pcg64) -> Vec<Real> {
    (0..8).map(|_| rng.random_range(0.0..1.0)).collect()
}

fn train_and_score(agent: &mut dyn Agent, steps: usize) -> Real {
    let mut rng = Pcg64::seed_from_u64(77);
    for i in 0..steps {
        let obs = observation(&mut rng);
        let temperature = (0.3 * (1.0 - i as Real / steps as Real)).max(0.02);
        let action = agent.act(&obs, temperature);
        let reward = if action == best_action(&obs) {
            0.02
        } else {
            -1.0
        };
        agent.learn(Transition::new(&obs, action, reward, &obs, true));
    }
    let hits = (0..1000)
        .filter(|_| {
            let obs = observation(&mut rng);
            agent.greedy_action(&obs) == best_action(&obs)
        })
        .count();
    hits as Real / 1000.0
}

#[test]
fn rlnn_agent_learns_the_task() {
    // A one-step task: plain unclipped SGD at 0.05 and no target network learn it in 4000
    // updates (the paper-run defaults are tuned for 500,000).
    let mut config = RlnnConfig {
        target_sync_every: None,
        ..RlnnConfig::default()
    };
    config.optimizer.learning_rate = 0.05;
    config.optimizer.max_grad_norm = None;
    let mut agent = RlnnAgent::new(config, 1).unwrap();
    // A random policy scores about 0.2; the sharp 0.6 thresholds cost the sigmoid net a few
    // percent near the boundaries (0.90 to 0.93 over seeds 1 to 4).
    let score = train_and_score(&mut agent, 4000);
    assert!(score > 0.85, "greedy accuracy {score}");
    assert!(agent.network().is_finite());
}

#[test]
fn tabular_agent_learns_the_task() {
    // 2 bins per reading around 0.6: 256 states.
    let cfg = TabularConfig {
        bins: 2,
        bin_edges: Some(vec![0.6]),
        ..Default::default()
    };
    let mut agent = TabularAgent::new(cfg, 8, 5, 1).unwrap();
    let score = train_and_score(&mut agent, 20000);
    assert!(score > 0.9, "greedy accuracy {score}");
}
