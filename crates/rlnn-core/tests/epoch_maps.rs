//! `epoch_maps`: each epoch trains on one of a list of maps (e.g. the navigation suite's
//! training rooms), drawn from the run seed and the epoch, bit-identically and resumably.

use crate::common::{assert_twice_and_resumed_equal, fresh_dir, train_twice_and_interrupted};
use rlnn_core::experiment::{ExperimentConfig, Silent, ValidConfig, files, load_run, resume};
use rlnn_core::task::{TaskConfig, TaskKind};

const ROOMS: [&str; 3] = ["nav-000", "nav-003", "nav-006"];

fn rooms_run(seed: u64) -> ExperimentConfig {
    let mut config = ExperimentConfig {
        seed,
        epochs: 6,
        steps_per_epoch: 150,
        checkpoint_every: 2,
        epoch_maps: ROOMS.iter().map(|r| r.to_string()).collect(),
        task: TaskConfig {
            kind: TaskKind::Goal,
            max_steps: 50,
            ..TaskConfig::default()
        },
        ..ExperimentConfig::default()
    };
    config.rlnn.network.inputs = 0; // the observation's length, with the goal's entries
    config
}

fn tempdir(name: &str) -> std::path::PathBuf {
    fresh_dir("rlnn-epoch-maps", name)
}

#[test]
fn each_epoch_draws_one_of_the_listed_maps_from_the_run_seed() {
    let config = rooms_run(1);
    let drawn: Vec<&str> = (1..=30).map(|e| config.epoch_map_name(e)).collect();
    for room in ROOMS {
        assert!(drawn.contains(&room), "{room} never drawn in {drawn:?}");
    }
    assert_eq!(
        drawn,
        (1..=30)
            .map(|e| config.epoch_map_name(e))
            .collect::<Vec<_>>()
    );
    let other = rooms_run(2);
    assert_ne!(
        drawn,
        (1..=30)
            .map(|e| other.epoch_map_name(e))
            .collect::<Vec<_>>(),
        "another seed draws another sequence"
    );
    // The run starts on epoch 1's map.
    assert_eq!(config.load_map().unwrap().name, config.epoch_map_name(1));
}

#[test]
fn a_run_over_epoch_maps_is_bit_identical_twice_and_resumes_bit_identically() {
    let config = rooms_run(3);
    let (a, b, parts) = (tempdir("a"), tempdir("b"), tempdir("parts"));
    train_twice_and_interrupted(&config, (&a, &b, &parts), 3);
    resume(&parts, &mut Silent).unwrap();
    assert_twice_and_resumed_equal(&a, &b, &parts);
    let config_text = std::fs::read_to_string(a.join(files::CONFIG)).unwrap();
    assert!(config_text.contains("epoch_maps = ["), "{config_text}");
    // Trained on the rooms, not on `map` (paper, which lists no goals the task could use).
    let run = load_run(&a).unwrap();
    assert_eq!(run.goals.len(), 6);
    assert!(run.goals.iter().all(|g| g.episodes > 0));
}

#[test]
fn a_run_without_epoch_maps_writes_no_such_key() {
    let text = ValidConfig::new(ExperimentConfig::default())
        .unwrap()
        .to_toml_string();
    assert!(!text.contains("epoch_maps"), "{text}");
}

#[test]
fn epoch_maps_refuse_what_cannot_train_in_one_line_naming_the_key() {
    let refused = |config: ExperimentConfig, key: &str, needle: &str| {
        let err = ValidConfig::new(config).unwrap_err();
        let text = err.to_string();
        assert!(text.contains(key) && text.contains(needle), "{text}");
        assert_eq!(text.lines().count(), 1, "{text}");
    };
    refused(
        ExperimentConfig {
            random_map_each_epoch: true,
            ..rooms_run(1)
        },
        "epoch_maps",
        "random_map_each_epoch",
    );
    refused(
        ExperimentConfig {
            start: Some(rlnn_core::world::Pose2 {
                x: 1.0,
                y: 1.0,
                theta: 0.0,
            }),
            ..rooms_run(1)
        },
        "start",
        "epoch_maps takes no `start`",
    );
    let mut unknown = rooms_run(1);
    unknown.epoch_maps.push("nav-999".into());
    refused(
        unknown,
        "epoch_maps",
        "`nav-999`, which is no built-in map or suite room",
    );
    let mut no_goals = rooms_run(1);
    no_goals.epoch_maps.push("paper".into());
    refused(no_goals, "epoch_maps", "`paper` lists no [[goals]]");
}
