//! The epoch runner end to end: determinism, resume equals uninterrupted, the learning result,
//! model files, trajectories and the config's documentation (the comparison: `compare.rs`).

use crate::common::stop_after;
use std::path::Path;

use rlnn_core::Error;
use rlnn_core::agent::Agent;
use rlnn_core::env::{Action, Env};
use rlnn_core::experiment::{
    Algo, ExperimentConfig, Observer, RunOptions, RunOutput, Silent, TrajectoryKind, ValidConfig,
    evaluate, files, load_learner, load_model, load_model_file, load_run, load_run_model,
    model_bytes, resume,
};

/// The core's `train` on a config built here (validated first, as every caller does).
fn train(
    config: &ExperimentConfig,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> rlnn_core::Result<RunOutput> {
    rlnn_core::experiment::train(&ValidConfig::new(config.clone())?, options, observer)
}

fn tiny(algo: Algo, seed: u64) -> ExperimentConfig {
    ExperimentConfig {
        algo,
        seed,
        epochs: 6,
        steps_per_epoch: 300,
        checkpoint_every: 2,
        ..ExperimentConfig::default()
    }
}

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap()
}

/// Train `config` into the run folder `dir`.
fn train_into(
    config: &ExperimentConfig,
    dir: &Path,
) -> rlnn_core::Result<rlnn_core::experiment::RunOutput> {
    train(
        config,
        &RunOptions {
            out: Some(dir.to_path_buf()),
            overwrite: false,
            ..RunOptions::default()
        },
        &mut Silent,
    )
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rlnn-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Train `tiny(algo, seed)` into a fresh folder `<name>-<algo>`: the config, the folder, the run.
fn train_tiny(
    algo: Algo,
    seed: u64,
    name: &str,
) -> (ExperimentConfig, std::path::PathBuf, RunOutput) {
    let config = tiny(algo, seed);
    let dir = tempdir(&format!("{name}-{}", algo.name()));
    let out = train_into(&config, &dir).unwrap();
    (config, dir, out)
}

#[test]
fn same_config_and_seed_give_bit_identical_runs() {
    for algo in Algo::ALL {
        let (a, b) = (
            tempdir(&format!("det-a-{}", algo.name())),
            tempdir(&format!("det-b-{}", algo.name())),
        );
        let config = tiny(algo, 3);
        train_into(&config, &a).unwrap();
        train_into(&config, &b).unwrap();
        for file in [
            files::METRICS,
            files::TRAJECTORIES,
            files::MODEL,
            files::CONFIG,
        ] {
            assert_eq!(read(&a, file), read(&b, file), "{} {file}", algo.name());
        }
        let other = train(&tiny(algo, 4), &RunOptions::default(), &mut Silent).unwrap();
        let first = std::str::from_utf8(&read(&a, files::METRICS))
            .unwrap()
            .to_string();
        assert_ne!(
            first,
            rlnn_core::experiment::metrics_csv(&other.metrics),
            "another seed, another run"
        );
        assert!(first.starts_with("epoch,collisions,reward"));
    }
}

#[test]
fn a_resumed_run_ends_bit_identical_to_an_uninterrupted_one() {
    for algo in Algo::ALL {
        let whole = tempdir(&format!("whole-{}", algo.name()));
        let parts = tempdir(&format!("parts-{}", algo.name()));
        let mut config = tiny(algo, 9);
        config.env.sensors.noise_std = 0.02; // the noise RNG must resume too
        train_into(&config, &whole).unwrap();
        // Stop after epoch 3 (between checkpoints), as Ctrl-C would.
        let mut stop_at_3 = stop_after(3);
        let err = train(
            &config,
            &RunOptions {
                out: Some(parts.clone()),
                overwrite: false,
                ..RunOptions::default()
            },
            &mut stop_at_3,
        )
        .unwrap_err();
        assert!(matches!(err, Error::Interrupted { epoch: 3 }), "{err}");
        let out = resume(&parts, &mut Silent).unwrap();
        assert_eq!(out.metrics.len(), 6);
        for file in [files::METRICS, files::TRAJECTORIES, files::MODEL] {
            assert_eq!(
                read(&whole, file),
                read(&parts, file),
                "{} {file}",
                algo.name()
            );
        }
    }
}

#[test]
fn an_existing_run_is_not_overwritten_silently() {
    let dir = tempdir("exists");
    let config = tiny(Algo::Tabular, 0);
    train_into(&config, &dir).unwrap();
    let err = train_into(&config, &dir).unwrap_err();
    assert!(err.to_string().contains("already holds a run"), "{err}");
    train(
        &config,
        &RunOptions {
            out: Some(dir),
            overwrite: true,
            ..RunOptions::default()
        },
        &mut Silent,
    )
    .unwrap();
}

/// Collisions of `policy` over `steps` steps from the start of `config`'s map.
fn collisions(
    config: &ExperimentConfig,
    steps: usize,
    mut policy: impl FnMut(&[f32]) -> usize,
) -> u32 {
    let map = config.load_map().unwrap();
    let mut env = Env::new(&map, &config.env).unwrap();
    let mut n = 0;
    for _ in 0..steps {
        let a = policy(env.observation());
        n += env.step(Action::ALL[a]).unwrap().1.collided as u32;
    }
    n
}

#[test]
fn a_short_training_collides_far_less_than_a_random_policy() {
    // 60 epochs of 1000 steps with a quicker cooling than the 500-epoch default.
    let mut config = ExperimentConfig {
        epochs: 60,
        checkpoint_every: 0,
        ..ExperimentConfig::default()
    };
    config.exploration.decay = 0.93;
    let out = train(&config, &RunOptions::default(), &mut Silent).unwrap();
    let steps = 5000;
    let trained = collisions(&config, steps, |obs| out.learner.greedy_action(obs));
    let mut rng = rlnn_core::experiment::stream_seed(1, 1);
    let random = collisions(&config, steps, |_| {
        rng = rlnn_core::experiment::stream_seed(rng, 7);
        (rng % 5) as usize
    });
    assert!(
        random >= 20,
        "the random baseline must collide to compare against: {random}"
    );
    assert!(
        trained * 5 <= random,
        "trained {trained} vs random {random} collisions in {steps} steps"
    );
    let eval = evaluate(
        &out.learner,
        &config.load_map().unwrap(),
        &config.env,
        &config.task,
        steps,
        0,
        0.0,
    )
    .unwrap();
    assert_eq!(eval.collisions, trained);
}

#[test]
fn model_files_round_trip_and_keep_the_documented_layout() {
    for algo in Algo::ALL {
        let (config, dir, out) = train_tiny(algo, 5, "model");
        let bytes = read(&dir, files::MODEL);
        assert_eq!(bytes, model_bytes(&out.learner));
        let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
        let mut names = st.names();
        names.sort();
        match algo {
            Algo::Rlnn => {
                assert_eq!(names, ["b1", "b2", "w1", "w2"]);
                assert_eq!(st.tensor("w1").unwrap().shape(), [16, 8]);
                assert_eq!(st.tensor("w2").unwrap().shape(), [5, 16]);
            }
            Algo::Tabular => {
                assert_eq!(names, ["bin_edges", "q_table"]);
                assert_eq!(st.tensor("q_table").unwrap().shape(), [6561, 5]);
            }
        }
        let (_, loaded) = load_run_model(&dir).unwrap();
        let map = config.load_map().unwrap();
        let mut env = Env::new(&map, &config.env).unwrap();
        let (mut q1, mut q2) = ([0.0f32; 5], [0.0f32; 5]);
        for i in 0..200 {
            out.learner.q_values(env.observation(), &mut q1);
            loaded.q_values(env.observation(), &mut q2);
            assert_eq!(q1, q2);
            env.step(Action::ALL[i % 3]).unwrap();
        }
        // A model of the wrong shape is refused with a message naming it.
        let mut small = config.clone();
        small.env.sensors.angles_deg.truncate(6);
        let err = load_model(&dir.join(files::MODEL), &small.rlnn, &small.tabular, 6)
            .unwrap_err()
            .to_string();
        assert!(err.contains("model.safetensors"), "{err}");
    }
}

#[test]
fn a_run_folder_reads_back_as_the_run_that_wrote_it() {
    for algo in Algo::ALL {
        let (_, dir, out) = train_tiny(algo, 2, "load");
        let saved = load_run(&dir).unwrap();
        assert_eq!(saved.config, out.config);
        assert_eq!(saved.metrics, out.metrics);
        assert_eq!(saved.timing, out.timing);
        assert_eq!(saved.trajectories, out.trajectories);
        assert_eq!(saved.summary, Some(out.summary.clone()));
        assert_eq!(model_bytes(&saved.learner), model_bytes(&out.learner));
        // A run stopped before its end has no summary yet, and still loads.
        std::fs::remove_file(dir.join(files::SUMMARY)).unwrap();
        assert_eq!(load_run(&dir).unwrap().summary, None);
        // A damaged table names its file and line.
        let metrics = dir.join(files::METRICS);
        let text = std::fs::read_to_string(&metrics).unwrap();
        std::fs::write(&metrics, text.replacen("\n1,", "\n1,x", 1)).unwrap();
        let err = load_run(&dir).unwrap_err().to_string();
        assert!(
            err.contains("metrics.csv") && err.contains("line 2"),
            "{err}"
        );
    }
}

#[test]
fn a_bare_model_file_loads_with_its_shapes_inferred() {
    for algo in Algo::ALL {
        let mut config = tiny(algo, 1);
        config.epochs = 1;
        config.env.sensors.angles_deg.truncate(6);
        config.rlnn.network.inputs = 6;
        config.rlnn.network.hidden = 7;
        let out = train(&config, &RunOptions::default(), &mut Silent).unwrap();
        let path = tempdir(&format!("bare-{}", algo.name())).with_extension("safetensors");
        std::fs::write(&path, model_bytes(&out.learner)).unwrap();
        let loaded = load_model_file(&path).unwrap();
        assert_eq!(model_bytes(&loaded), model_bytes(&out.learner));
        // The run folder's way and the bare file's way agree.
        assert_eq!(
            model_bytes(&load_learner(&path).unwrap()),
            model_bytes(&out.learner)
        );
        let _ = std::fs::remove_file(&path);
    }
}

#[test]
fn trajectories_follow_figure_7() {
    let config = ExperimentConfig {
        epochs: 14,
        steps_per_epoch: 200,
        checkpoint_every: 0,
        ..ExperimentConfig::default()
    };
    let out = train(&config, &RunOptions::default(), &mut Silent).unwrap();
    let longest: Vec<_> = out
        .trajectories
        .iter()
        .filter(|t| t.kind == TrajectoryKind::Longest)
        .collect();
    assert_eq!(
        longest.iter().map(|t| t.epoch).collect::<Vec<_>>(),
        (1..=13).collect::<Vec<_>>()
    );
    for t in &longest {
        let m = &out.metrics[t.epoch - 1];
        let free = t.points.iter().filter(|p| !p.collision).count() as u32;
        // The stretch's poses: its first pose plus one per collision-free step.
        assert_eq!(free, m.longest_free_steps + 1, "epoch {}", t.epoch);
        assert!(t.points.iter().filter(|p| p.collision).count() <= 1);
    }
    let full: Vec<_> = out
        .trajectories
        .iter()
        .filter(|t| t.kind == TrajectoryKind::Full)
        .collect();
    assert_eq!(full.len(), 1);
    assert_eq!(full[0].epoch, 14);
    let marks = full[0].points.iter().filter(|p| p.collision).count() as u32;
    assert_eq!(marks, out.metrics[13].collisions);
    assert_eq!(full[0].points.len() as u32, 201 + marks);
}

#[test]
fn every_config_key_is_documented_and_the_commented_default_parses() {
    let text = ExperimentConfig::default_toml_commented();
    let back = ExperimentConfig::from_toml_str(&text, "commented").unwrap();
    assert_eq!(*back, ExperimentConfig::default());
    let mut table = String::new();
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        if line.starts_with('[') {
            table = line.trim_matches(|c| c == '[' || c == ']').to_string();
            assert!(
                rlnn_core::experiment::key_doc(&table).is_some(),
                "table [{table}] undocumented"
            );
            continue;
        }
        let key = line.split(" = ").next().unwrap();
        let dotted = if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        };
        assert!(
            rlnn_core::experiment::key_doc(&dotted).is_some(),
            "`{dotted}` undocumented"
        );
    }
}

#[test]
fn config_errors_name_the_key() {
    let cases = [
        ("epochs = 0", "epochs"),
        ("[rlnn]\ngamma = 1.5", "rlnn.gamma"),
        ("[tabular]\nbins = 1", "tabular.bins"),
        ("[exploration]\ndecay = 0.0", "exploration.decay"),
        ("[env.robot]\nwheelbase = -1.0", "env.robot.wheelbase"),
        ("[env.sensors]\nrange = nan", "env.sensors.range"),
        ("[rlnn.network]\ninputs = 7", "rlnn.network.inputs"),
        ("[rlnn]\nlearnig_rate = 0.1", "unknown field `learnig_rate`"),
        ("algo = \"dqn\"", "unknown variant `dqn`"),
    ];
    for (text, needle) in cases {
        let err = ExperimentConfig::from_toml_str(text, "c.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains(needle), "{text}: {err}");
        assert!(!err.contains('\n'), "one line: {err}");
    }
    let err = ExperimentConfig {
        map: "nowhere".into(),
        ..ExperimentConfig::default()
    }
    .load_map()
    .unwrap_err();
    assert!(err.to_string().contains("unknown map `nowhere`"), "{err}");
}

#[test]
fn zero_turns_off_the_target_network_and_clipping() {
    let text = "[rlnn]\ntarget_sync_every = 0\n[rlnn.optimizer]\nmax_grad_norm = 0.0\n";
    let config = ExperimentConfig::from_toml_str(text, "off.toml").unwrap();
    assert_eq!(config.rlnn.target_sync_every, None);
    assert_eq!(config.rlnn.optimizer.max_grad_norm, None);
    let on = ExperimentConfig::default();
    assert_eq!(
        (on.rlnn.target_sync_every, on.rlnn.optimizer.max_grad_norm),
        (Some(1000), Some(0.5))
    );
    // And it survives the resolved config written into run folders.
    let back = ExperimentConfig::from_toml_str(&config.to_toml_string(), "back").unwrap();
    assert_eq!(back, config);
}

#[test]
fn a_fresh_random_map_each_epoch_is_seeded_and_resumable() {
    let mut config = tiny(Algo::Rlnn, 11);
    config.random_map_each_epoch = true;
    config.generator.obstacles = 8;
    let first = config.map_of_epoch(1).unwrap();
    let second = config.map_of_epoch(2).unwrap();
    assert_ne!(first, second, "each epoch its own map");
    assert_eq!(first, config.map_of_epoch(1).unwrap());
    let whole = tempdir("random-whole");
    let parts = tempdir("random-parts");
    train_into(&config, &whole).unwrap();
    let mut stop = stop_after(3);
    assert!(
        train(
            &config,
            &RunOptions {
                out: Some(parts.clone()),
                overwrite: false,
                ..RunOptions::default()
            },
            &mut stop
        )
        .is_err()
    );
    resume(&parts, &mut Silent).unwrap();
    for file in [files::METRICS, files::MODEL] {
        assert_eq!(read(&whole, file), read(&parts, file), "{file}");
    }
    // The same run on the fixed paper map differs.
    let fixed = train(&tiny(Algo::Rlnn, 11), &RunOptions::default(), &mut Silent).unwrap();
    assert_ne!(
        std::fs::read_to_string(whole.join(files::METRICS)).unwrap(),
        rlnn_core::experiment::metrics_csv(&fixed.metrics)
    );
}

#[test]
fn json_configs_may_say_null_for_off() {
    let json = r#"{"rlnn": {"target_sync_every": null, "optimizer": {"max_grad_norm": null}}}"#;
    let config: ExperimentConfig = serde_json::from_str(json).unwrap();
    assert_eq!(
        (
            config.rlnn.target_sync_every,
            config.rlnn.optimizer.max_grad_norm
        ),
        (None, None)
    );
    let json = r#"{"rlnn": {"target_sync_every": 50, "optimizer": {"max_grad_norm": 2.0}}}"#;
    let config: ExperimentConfig = serde_json::from_str(json).unwrap();
    assert_eq!(
        (
            config.rlnn.target_sync_every,
            config.rlnn.optimizer.max_grad_norm
        ),
        (Some(50), Some(2.0))
    );
}

#[test]
fn a_periodic_checkpoint_that_cannot_be_written_fails_the_run_naming_the_file() {
    // Periodic checkpoints are written in the background; a failed one must still end the run
    // with an error that names the file, not be lost. A folder where checkpoint.bin goes makes
    // the write's final rename fail.
    let dir = tempdir("unwritable-checkpoint");
    std::fs::create_dir_all(dir.join(files::CHECKPOINT).join("in-the-way")).unwrap();
    let err = train(
        &tiny(Algo::Tabular, 0),
        &RunOptions {
            out: Some(dir.clone()),
            overwrite: true,
            ..RunOptions::default()
        },
        &mut Silent,
    )
    .expect_err("the checkpoint cannot be written");
    assert!(
        matches!(err, rlnn_core::Error::Io { .. }) && err.to_string().contains(files::CHECKPOINT),
        "{err}"
    );
}

#[test]
fn a_run_into_an_empty_path_is_refused_and_writes_nothing() {
    let options = RunOptions {
        out: Some("".into()),
        ..RunOptions::default()
    };
    let err = train(&tiny(Algo::Tabular, 0), &options, &mut Silent).unwrap_err();
    assert!(
        matches!(&err, Error::InvalidArgument(m) if m.contains("empty path")),
        "{err}"
    );
    assert!(
        !Path::new(files::CONFIG).exists(),
        "a config.toml in the working folder"
    );
}

#[test]
fn a_run_on_a_map_file_pins_it_and_one_replacing_it_on_a_built_in_map_leaves_no_stale_pin() {
    let dir = tempdir("pins-replaced");
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("room.toml");
    std::fs::write(
        &map,
        rlnn_core::world::Map::builtin("empty")
            .unwrap()
            .to_toml_string(),
    )
    .unwrap();
    let run = dir.join("run");
    let on_file = ExperimentConfig {
        map: map.display().to_string(),
        epochs: 1,
        ..tiny(Algo::Tabular, 0)
    };
    train_into(&on_file, &run).unwrap();
    let pins = rlnn_core::experiment::RunPins::read(&run).unwrap();
    assert_eq!(pins.map.len(), 1, "{pins:?}");
    assert_eq!(pins.map[0].path, map);

    let built_in = ExperimentConfig {
        epochs: 1,
        ..tiny(Algo::Tabular, 0)
    };
    let options = RunOptions {
        out: Some(run.clone()),
        overwrite: true,
        ..RunOptions::default()
    };
    train(&built_in, &options, &mut Silent).unwrap();
    assert!(
        !run.join(files::PINS).exists(),
        "the replaced run's pin is left"
    );
}
