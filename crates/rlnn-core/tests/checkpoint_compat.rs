//! Checkpoints written by earlier builds still resume, bit-identically.
//!
//! `fixtures/checkpoint_v3_paper_2x40.bin` was written by the first build of checkpoint format
//! version 3 (learner settings as TOML text): `rlnn train --epochs 2 --steps-per-epoch 40` on
//! the defaults of then. `fixtures/checkpoint_v4_warehouse_2x40.bin` was written by the last
//! build of format 4 (moving obstacles, before several robots), at c39a8fe: `rlnn train --map
//! warehouse --epochs 2 --steps-per-epoch 40 --seed 3`; its movers moved step by step, which
//! format 6 replaced with legs, so it is refused. `fixtures/checkpoint_v6_warehouse_2x40.bin`
//! is the same run by the first build of format 6 (movers in legs).
//! `fixtures/checkpoint_v8_goal_rooms_2x40.bin` was written by the last build of format 8 (goal
//! tasks, before the tiers curriculum), at 0e57f57: a goal run over three suite rooms,
//! `epoch_maps = ["nav-000", "nav-001", "nav-004"]`, seed 3, 2 x 40 (sampled starts and goals,
//! `max_steps = 30`). Each embeds its own config, so later
//! changes of the defaults do not touch it; a change of the binary layout of the trainer state
//! does, and fails here.

use std::path::Path;

use rlnn_core::experiment::{
    ExperimentConfig, Trainer, ValidConfig, load_checkpoint, model_bytes, save_checkpoint,
};

fn resumes_as_if_never_stopped(fixture: &str) {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(fixture);
    let (config, state) = load_checkpoint(&fixture).unwrap();
    assert_eq!(
        (config.epochs, config.steps_per_epoch, state.epoch),
        (2, 40, 2)
    );
    assert!(state.robots.is_none(), "one robot, before several existed");
    let config = ValidConfig::new(ExperimentConfig {
        epochs: 3,
        ..config.into_inner()
    })
    .unwrap();
    let map = config.load_map().unwrap();

    let mut resumed = Trainer::from_state(&config, &map, state).unwrap();
    resumed.run_epoch().unwrap();
    let mut fresh = Trainer::new(&config, &map).unwrap();
    for _ in 0..3 {
        fresh.run_epoch().unwrap();
    }
    assert_eq!(resumed.state().metrics, fresh.state().metrics);
    assert_eq!(
        model_bytes(&resumed.state().learner),
        model_bytes(&fresh.state().learner)
    );
}

#[test]
fn a_version_3_checkpoint_of_an_earlier_build_resumes_as_if_never_stopped() {
    resumes_as_if_never_stopped("checkpoint_v3_paper_2x40.bin");
}

#[test]
fn a_version_4_checkpoint_with_movers_is_refused_saying_why() {
    // Format 4 and 5 hold each mover's position and velocity of the step-by-step motion that
    // legs replaced: such a run cannot continue, and the message says so and what still works.
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/checkpoint_v4_warehouse_2x40.bin");
    let message = load_checkpoint(&fixture).unwrap_err().to_string();
    for part in [
        "checkpoint_v4_warehouse_2x40.bin",
        "format version 4",
        "moving obstacles",
        "model files are still usable",
        "train it again",
    ] {
        assert!(message.contains(part), "{part:?} not in {message:?}");
    }
    assert_eq!(message.lines().count(), 1, "{message}");
}

#[test]
fn a_version_6_checkpoint_with_movers_resumes_as_if_never_stopped() {
    let (config, state) = load_checkpoint(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/checkpoint_v6_warehouse_2x40.bin"),
    )
    .unwrap();
    assert_eq!(config.map, "warehouse");
    assert!(state.movers.is_some(), "the warehouse's movers are in it");
    resumes_as_if_never_stopped("checkpoint_v6_warehouse_2x40.bin");
}

#[test]
fn a_version_8_goal_checkpoint_over_suite_rooms_resumes_as_if_never_stopped() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/checkpoint_v8_goal_rooms_2x40.bin");
    let bytes = std::fs::read(&fixture).unwrap();
    assert_eq!(bytes[8..12], 8u32.to_le_bytes(), "written as format 8");
    let (config, state) = load_checkpoint(&fixture).unwrap();
    assert_eq!(config.epoch_maps.len(), 3);
    let task = state.task.as_ref().expect("a goal run");
    assert!(task.curriculum.is_none(), "format 8 had no curriculum");
    assert!(task.metrics.iter().any(|m| m.episodes > 0));
    // Saved again, the same state is the same bytes: a goal run without a curriculum still
    // writes format 8 as it was.
    let again = std::env::temp_dir().join(format!("rlnn-v8-again-{}.bin", std::process::id()));
    save_checkpoint(&again, &config, &state).unwrap();
    assert!(
        std::fs::read(&again).unwrap() == bytes,
        "re-saved bytes differ"
    );
    let _ = std::fs::remove_file(&again);
    resumes_as_if_never_stopped("checkpoint_v8_goal_rooms_2x40.bin");
}
