//! Crashes and unclear errors found by `tests/fuzz_inputs.rs`, one test each.
//!
//! - A config error did not name the config file ("invalid config: env.robot.diameter: ...").
//! - A checkpoint whose replay buffer held an action index >= 5 (with a matching checksum)
//!   loaded, then panicked in back-propagation on the first update.
//! - `rlnn.network.hidden = 18446744073709551615` passed validation and aborted on allocation.
//! - A huge `rlnn.replay_capacity` overflowed the buffer's reservation.
//! - `generator.obstacles = 18446744073709551615` with `random_map_each_epoch` overflowed the
//!   generator's allocation (and its placement loop would have run for ever).
//! - A map with a 1e7 m arena validated, and `rlnn map check` then scanned it for minutes.
//! - A tiny `coverage_cell` (1e-30 m) made a coverage grid of 1e30 cells: an overflowed size and
//!   an out-of-bounds index.

use rlnn_core::Error;
use rlnn_core::experiment::{ExperimentConfig, Learner, Trainer, ValidConfig};

fn small() -> ValidConfig {
    ValidConfig::new(ExperimentConfig {
        epochs: 1,
        steps_per_epoch: 50,
        ..ExperimentConfig::default()
    })
    .unwrap()
}

/// `text` as a config must fail validation with one line naming `source` and `key`.
fn assert_config_error(text: &str, key: &str) {
    let err = match ExperimentConfig::from_toml_str(text, "my.toml") {
        Ok(config) => {
            let map = config.load_map().unwrap();
            Trainer::new(&config, &map).err().expect("must be refused")
        }
        Err(e) => e,
    };
    let message = err.to_string();
    assert!(!message.contains('\n'), "{message:?}");
    assert!(message.contains(key), "{message:?} does not name {key}");
    if matches!(
        err,
        Error::InvalidConfig {
            source_name: Some(_),
            ..
        }
    ) {
        assert!(message.starts_with("my.toml: "), "{message:?}");
    }
}

#[test]
fn config_errors_name_the_file() {
    let err = ExperimentConfig::from_toml_str("[env.robot]\ndiameter = nan\n", "my.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("my.toml: invalid config: env.robot.diameter"),
        "{err}"
    );
}

#[test]
fn huge_network_layers_are_refused() {
    assert_config_error(
        "[rlnn.network]\nhidden = 18446744073709551615\n",
        "rlnn.network.hidden",
    );
}

#[test]
fn huge_replay_capacity_is_refused() {
    assert_config_error("[rlnn]\nreplay_capacity = 18446744073709551615\n", "replay");
}

#[test]
fn tiny_coverage_cells_are_refused() {
    assert_config_error("coverage_cell = 1e-30\n", "coverage_cell");
}

#[test]
fn a_replayed_action_out_of_range_is_refused() {
    let config = small();
    let map = config.load_map().unwrap();
    let mut trainer = Trainer::new(&config, &map).unwrap();
    trainer.run_epoch().unwrap();
    let learner = trainer.snapshot().learner.clone();
    // postcard lays the replay buffer's actions out as a varint length then one byte per
    // action (all < 5), followed by the rewards' length: find that run and damage one action.
    let mut bytes = postcard::to_stdvec(&learner).unwrap();
    let n = 50u8; // one epoch of 50 steps, all in the buffer
    let at = (0..bytes.len() - 52)
        .find(|&i| {
            bytes[i] == n && bytes[i + 1..i + 51].iter().all(|&a| a < 5) && bytes[i + 51] == n
        })
        .expect("the actions are in the encoding");
    assert!(postcard::from_bytes::<Learner>(&bytes).is_ok());
    bytes[at + 1] = 6;
    assert!(postcard::from_bytes::<Learner>(&bytes).is_err());
}

#[test]
fn huge_generated_obstacle_counts_are_refused() {
    assert_config_error(
        "random_map_each_epoch = true\n[generator]\nobstacles = 18446744073709551615\n",
        "generator.obstacles",
    );
}

#[test]
fn huge_arenas_are_refused() {
    let text = "name = \"big\"\n[arena]\nwidth = 1e7\nheight = 8.0\n[start]\nx = 2.5\ny = 2.5\ntheta = 0.0\n";
    let err = rlnn_core::world::Map::from_toml_str(text, "big.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("big.toml: arena: `width` must be at most"),
        "{err}"
    );
}
