//! One RLNN update (eq. 4, Figure 4): Q(x, a) moves toward its target, the output-layer weights
//! of the actions not taken stay exactly as they were, terminal transitions do not bootstrap.

use crate::common;

use common::assert_half_squared;
use rlnn_core::Real;
use rlnn_core::agent::{Agent, RlnnAgent, RlnnConfig, Transition};
use rlnn_core::nn::{Mlp, OptimizerConfig};

const OBS: [Real; 8] = [0.1, 0.9, 0.3, 0.0, 0.5, 1.0, 0.2, 0.7];
const NEXT: [Real; 8] = [0.2, 0.8, 0.3, 0.1, 0.4, 0.9, 0.2, 0.6];

fn config() -> RlnnConfig {
    RlnnConfig {
        optimizer: OptimizerConfig {
            learning_rate: 0.1,
            ..OptimizerConfig::paper()
        },
        ..RlnnConfig::paper()
    }
}

fn q(net: &Mlp, x: &[Real]) -> Vec<Real> {
    let mut out = vec![0.0; net.shape().outputs];
    net.forward(x, &mut out);
    out
}

fn max(v: &[Real]) -> Real {
    v.iter().copied().fold(Real::NEG_INFINITY, Real::max)
}

/// Asserts that W2's rows and b2's entries of every action but `taken` are bit-identical.
fn assert_other_output_rows_unchanged(before: &Mlp, after: &Mlp, taken: &[usize]) {
    for a in (0..before.shape().outputs).filter(|a| !taken.contains(a)) {
        assert_eq!(
            before.w2().row(a),
            after.w2().row(a),
            "W2 row of untaken action {a} changed"
        );
        assert_eq!(
            before.b2()[a],
            after.b2()[a],
            "b2 of untaken action {a} changed"
        );
    }
}

#[test]
fn bootstrap_update_moves_the_taken_q_toward_r_plus_gamma_max_next_q() {
    let mut agent = RlnnAgent::new(config(), 11).unwrap();
    let before = agent.network().clone();
    let (action, reward) = (2, 0.02);
    let target = reward + 0.9 * max(&q(&before, &NEXT));
    let err_before = q(&before, &OBS)[action] - target;

    let loss = agent.learn(Transition::new(&OBS, action, reward, &NEXT, false));

    assert_half_squared(loss, err_before, "eq. 4's target");
    let after = agent.network();
    let err_after = q(after, &OBS)[action] - target;
    assert!(
        err_after.abs() < 0.9 * err_before.abs(),
        "error {err_before} -> {err_after}"
    );
    assert_other_output_rows_unchanged(&before, after, &[action]);
    assert_ne!(
        before.w2().row(action),
        after.w2().row(action),
        "the taken action's row must learn"
    );
    assert_ne!(before.w1(), after.w1(), "the hidden layer must learn");
}

#[test]
fn terminal_update_targets_the_reward_alone() {
    let mut agent = RlnnAgent::new(config(), 12).unwrap();
    let before = agent.network().clone();
    let (action, reward) = (0, -1.0);
    let err_before = q(&before, &OBS)[action] - reward;

    let loss = agent.learn(Transition::new(&OBS, action, reward, &NEXT, true));

    assert_half_squared(loss, err_before, "a terminal target must be r");
    let err_after = q(agent.network(), &OBS)[action] - reward;
    assert!(err_after.abs() < err_before.abs());
    assert_other_output_rows_unchanged(&before, agent.network(), &[action]);
}

#[test]
fn without_terminal_on_collision_a_collision_still_bootstraps() {
    let cfg = RlnnConfig {
        terminal_on_collision: false,
        ..config()
    };
    let mut agent = RlnnAgent::new(cfg, 13).unwrap();
    let before = agent.network().clone();
    let target = -1.0 + 0.9 * max(&q(&before, &NEXT));
    let err = q(&before, &OBS)[1] - target;
    let loss = agent.learn(Transition::new(&OBS, 1, -1.0, &NEXT, true));
    assert_half_squared(loss, err, "bootstrapped");
}

#[test]
fn replayed_batches_never_touch_the_rows_of_actions_not_taken() {
    let mut agent = RlnnAgent::new(
        RlnnConfig {
            batch_size: 8,
            ..config()
        },
        14,
    )
    .unwrap();
    let before = agent.network().clone();
    for step in 0..50 {
        let x: Vec<Real> = (0..8)
            .map(|i| ((step * 7 + i * 3) % 10) as Real / 10.0)
            .collect();
        let y: Vec<Real> = x.iter().map(|v| (v + 0.1).min(1.0)).collect();
        let action = if step % 2 == 0 { 1 } else { 3 };
        agent.learn(Transition::new(&x, action, 0.02, &y, step % 10 == 9));
    }
    assert_eq!(agent.updates(), 50);
    assert_other_output_rows_unchanged(&before, agent.network(), &[1, 3]);
}

#[test]
fn repeated_terminal_updates_converge_to_the_reward() {
    let mut agent = RlnnAgent::new(config(), 15).unwrap();
    for _ in 0..300 {
        agent.learn(Transition::new(&OBS, 4, -1.0, &NEXT, true));
    }
    let q4 = q(agent.network(), &OBS)[4];
    assert!(
        (q4 + 1.0).abs() < 1e-2,
        "Q(x, 4) = {q4} after 300 updates toward -1"
    );
}

#[test]
fn target_network_stays_frozen_between_syncs() {
    let cfg = RlnnConfig {
        target_sync_every: Some(3),
        ..config()
    };
    let mut agent = RlnnAgent::new(cfg, 16).unwrap();
    let initial = agent.network().clone();
    assert_eq!(agent.target_network(), Some(&initial));
    agent.learn(Transition::new(&OBS, 0, 0.02, &NEXT, false));
    agent.learn(Transition::new(&OBS, 0, 0.02, &NEXT, false));
    assert_eq!(
        agent.target_network(),
        Some(&initial),
        "target changed before its sync"
    );
    assert_ne!(agent.network(), &initial);

    agent.learn(Transition::new(&OBS, 0, 0.02, &NEXT, false));
    assert_eq!(
        agent.target_network(),
        Some(agent.network()),
        "synced after the third update"
    );
}

/// The bootstrap uses the frozen target, not the network being trained. Every transition in
/// the buffer is the same, so the batch loss is the newest's.
#[test]
fn learn_returns_the_frozen_target_loss() {
    let cfg = RlnnConfig {
        target_sync_every: Some(100),
        ..config()
    };
    let mut agent = RlnnAgent::new(cfg, 17).unwrap();
    let frozen = agent.network().clone();
    agent.learn(Transition::new(&OBS, 0, 0.02, &NEXT, false));
    let err = q(agent.network(), &OBS)[0] - (0.02 + 0.9 * max(&q(&frozen, &NEXT)));
    let loss = agent.learn(Transition::new(&OBS, 0, 0.02, &NEXT, false));
    assert_half_squared(loss, err, "the frozen target");
}

#[test]
fn learning_starts_delays_training() {
    let cfg = RlnnConfig {
        learning_starts: 5,
        ..config()
    };
    let mut agent = RlnnAgent::new(cfg, 18).unwrap();
    let initial = agent.network().clone();
    for _ in 0..4 {
        assert_eq!(
            agent.learn(Transition::new(&OBS, 0, 0.02, &NEXT, false)),
            0.0
        );
    }
    assert_eq!(agent.network(), &initial);
    assert_eq!(agent.updates(), 0);
    agent.learn(Transition::new(&OBS, 0, 0.02, &NEXT, false));
    assert_eq!(agent.updates(), 1);
    assert_eq!(agent.replay().len(), 5);
}

#[test]
fn config_errors_name_their_key() {
    // The paper's config with one change.
    let paper_with = |change: fn(&mut RlnnConfig)| {
        let mut c = RlnnConfig::paper();
        change(&mut c);
        c
    };
    let cases: Vec<(RlnnConfig, &str)> = vec![
        (paper_with(|c| c.gamma = 1.0), "rlnn.gamma"),
        (paper_with(|c| c.gamma = 0.0), "rlnn.gamma"),
        (paper_with(|c| c.batch_size = 0), "rlnn.batch_size"),
        (paper_with(|c| c.batch_size = 20_000), "rlnn.batch_size"),
        (
            paper_with(|c| c.replay_capacity = 0),
            "rlnn.replay_capacity",
        ),
        (
            paper_with(|c| c.target_sync_every = Some(0)),
            "rlnn.target_sync_every",
        ),
        (
            paper_with(|c| {
                c.optimizer = OptimizerConfig {
                    learning_rate: -1.0,
                    ..OptimizerConfig::paper()
                }
            }),
            "rlnn.optimizer.learning_rate",
        ),
        (
            paper_with(|c| {
                c.optimizer = OptimizerConfig {
                    beta2: 1.0,
                    ..OptimizerConfig::paper()
                }
            }),
            "rlnn.optimizer.beta2",
        ),
        (
            paper_with(|c| {
                c.network = rlnn_core::nn::MlpShape {
                    hidden: 0,
                    ..Default::default()
                }
            }),
            "rlnn.network.hidden",
        ),
    ];
    for (cfg, key) in cases {
        let err = cfg.validate("rlnn").unwrap_err();
        assert!(err.to_string().contains(key), "expected {key} in: {err}");
        assert!(RlnnAgent::new(cfg, 0).is_err());
    }
    assert!(RlnnConfig::default().validate("rlnn").is_ok());
    // Read from another table, errors name that table.
    let err = paper_with(|c| c.gamma = 1.0)
        .validate("elsewhere")
        .unwrap_err();
    assert!(err.to_string().contains("elsewhere.gamma"), "{err}");
    let bad_lr = paper_with(|c| {
        c.optimizer = OptimizerConfig {
            learning_rate: 0.0,
            ..OptimizerConfig::paper()
        }
    });
    let err = bad_lr.validate("elsewhere").unwrap_err();
    assert!(
        err.to_string()
            .contains("elsewhere.optimizer.learning_rate"),
        "{err}"
    );
}

#[test]
fn config_parses_from_json_with_defaults_and_rejects_unknown_keys() {
    let cfg: RlnnConfig = serde_json::from_str(
        r#"{"gamma": 0.95, "optimizer": {"kind": "adam", "learning_rate": 0.001}}"#,
    )
    .unwrap();
    assert_eq!(cfg.gamma, 0.95);
    assert_eq!(cfg.batch_size, 32);
    assert_eq!(cfg.optimizer.kind, rlnn_core::nn::OptimizerKind::Adam);
    assert!(serde_json::from_str::<RlnnConfig>(r#"{"gamma": 0.9, "gama": 0.9}"#).is_err());
    assert!(serde_json::from_str::<RlnnConfig>(r#"{"optimizer": {"kind": "rmsprop"}}"#).is_err());
}

#[test]
fn set_network_checks_the_shape_and_resets_the_target() {
    let cfg = RlnnConfig {
        target_sync_every: Some(10),
        ..config()
    };
    let mut agent = RlnnAgent::new(cfg, 19).unwrap();
    let other = RlnnAgent::new(config(), 20).unwrap().into_network();
    agent.set_network(other.clone()).unwrap();
    assert_eq!(agent.network(), &other);
    assert_eq!(agent.target_network(), Some(&other));
    let small = RlnnAgent::new(
        RlnnConfig {
            network: rlnn_core::nn::MlpShape {
                hidden: 4,
                ..Default::default()
            },
            ..config()
        },
        0,
    )
    .unwrap()
    .into_network();
    assert!(agent.set_network(small).is_err());
}
