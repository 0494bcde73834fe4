//! `[env.observation]`: stacked readings (`history`, newest first) and their changes
//! (`deltas`), the network's input count that follows the observation, the layout that names
//! every entry, the keys it refuses, and a run with a history that resumes bit-identically.

use crate::common::{assert_same_run_files, train_whole_and_resumed};

use rlnn_core::env::{Action, CollisionResponse, Env, EnvConfig};
use rlnn_core::experiment::{Algo, ExperimentConfig, RunOptions, Silent, ValidConfig, files};
use rlnn_core::observation::{EntrySource, MAX_HISTORY, ObservationConfig};
use rlnn_core::sensors::SensorConfig;
use rlnn_core::world::Map;

/// A 2 m room whose start sees the walls: every reading changes as the robot moves.
fn small_room() -> Map {
    let text = "name = \"small\"\n[arena]\nwidth = 2.0\nheight = 2.0\n\
                [start]\nx = 0.7\ny = 0.8\ntheta = 0.3\n";
    Map::from_toml_str(text, "small").unwrap()
}

fn env_with(history: usize, deltas: bool) -> Env {
    let config = EnvConfig {
        observation: ObservationConfig {
            history,
            deltas,
            ..ObservationConfig::default()
        },
        ..EnvConfig::default()
    };
    Env::new(&small_room(), &config).unwrap()
}

/// The readings a plain env (one instant) sees over `actions`, the reset's first.
fn plain_readings(actions: &[Action]) -> Vec<Vec<f32>> {
    let mut env = env_with(1, false);
    let mut seen = vec![env.reset(Some(3)).to_vec()];
    for &a in actions {
        seen.push(env.step(a).unwrap().0.to_vec());
    }
    seen
}

/// Forward moves with turns between: the readings change from step to step.
fn wander() -> Vec<Action> {
    [Action::Forward, Action::LeftForward, Action::RightRotation]
        .into_iter()
        .cycle()
        .take(12)
        .collect()
}

#[test]
fn a_history_stacks_the_last_readings_newest_first_and_starts_filled_with_the_first() {
    let actions = wander();
    let plain = plain_readings(&actions);
    let n = plain[0].len();
    assert!(
        plain.windows(2).filter(|w| w[0] != w[1]).count() >= 8,
        "{plain:?}"
    );
    let mut env = env_with(3, false);
    assert_eq!(env.observation_len(), 3 * n);
    let first = env.reset(Some(3)).to_vec();
    assert_eq!(first, [&plain[0][..], &plain[0], &plain[0]].concat());
    for (t, &a) in actions.iter().enumerate() {
        let t = t + 1;
        let (obs, outcome) = env.step(a).unwrap();
        assert!(!outcome.collided);
        let older = |age: usize| &plain[t.saturating_sub(age)][..];
        assert_eq!(obs, [older(0), older(1), older(2)].concat(), "step {t}");
    }
}

#[test]
fn deltas_are_each_readings_change_since_the_last_step_and_zero_after_a_reset() {
    let actions = wander();
    let plain = plain_readings(&actions);
    let n = plain[0].len();
    let mut env = env_with(1, true);
    let first = env.reset(Some(3)).to_vec();
    assert_eq!(first, [&plain[0][..], &vec![0.0; n]].concat());
    let mut nonzero = 0;
    for (t, &a) in actions.iter().enumerate() {
        let (obs, _) = env.step(a).unwrap();
        let (now, deltas) = obs.split_at(n);
        assert_eq!(now, &plain[t + 1][..]);
        for k in 0..n {
            assert_eq!(
                deltas[k],
                plain[t + 1][k] - plain[t][k],
                "step {t} reading {k}"
            );
        }
        nonzero += deltas.iter().filter(|d| **d != 0.0).count();
    }
    assert!(nonzero >= 8, "the deltas never moved");
    // With a history too, the deltas come after every stacked reading.
    let mut env = env_with(2, true);
    env.reset(Some(3));
    let (obs, _) = env.step(actions[0]).unwrap();
    assert_eq!(
        obs,
        [
            &plain[1][..],
            &plain[0],
            &plain[1]
                .iter()
                .zip(&plain[0])
                .map(|(a, b)| a - b)
                .collect::<Vec<_>>()
        ]
        .concat()
    );
}

#[test]
fn a_collisions_return_to_the_start_fills_the_history_with_the_start_reading() {
    for response in [
        CollisionResponse::ResetToStart,
        CollisionResponse::StayInPlace,
    ] {
        let config = EnvConfig {
            observation: ObservationConfig {
                history: 2,
                deltas: true,
                ..ObservationConfig::default()
            },
            on_collision: response,
            ..EnvConfig::default()
        };
        let mut env = Env::new(&small_room(), &config).unwrap();
        let start = env.reset(Some(1)).to_vec();
        let n = start.len() / 3;
        let mut before = start.clone();
        let (obs, steps) = loop {
            let (obs, outcome) = env.step(Action::Forward).unwrap();
            if outcome.collided {
                break (obs.to_vec(), env.steps());
            }
            before = obs.to_vec();
            assert!(env.steps() < 2000, "never hit a wall");
        };
        assert!(steps > 2);
        match response {
            // Back at the start: the start's reading in both slots, no change.
            CollisionResponse::ResetToStart => assert_eq!(obs, start, "{response:?}"),
            // Where it was: one step more of the same history.
            _ => {
                assert_eq!(&obs[n..2 * n], &before[..n]);
                assert_ne!(obs, start);
            }
        }
    }
}

#[test]
fn the_layout_names_every_entry_in_order_with_its_source_angle_and_scale() {
    let env = env_with(2, true);
    let layout = env.observation_layout();
    assert_eq!(layout.len(), env.observation_len());
    assert_eq!(layout.len(), 24);
    let names: Vec<&str> = layout.entries.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(&names[..3], ["ir0", "ir1", "ir2"]);
    assert_eq!(&names[8..10], ["ir0_prev1", "ir1_prev1"]);
    assert_eq!(&names[16..18], ["d_ir0", "d_ir1"]);
    let angles = EnvConfig::default().sensors.angles_deg;
    for (i, e) in layout.entries.iter().enumerate() {
        let (k, part) = (i % 8, i / 8);
        assert_eq!(e.reading, Some(k));
        assert_eq!(e.angle_deg, Some(angles[k]), "{}", e.name);
        assert_eq!(e.unit, "m");
        assert!(e.scale.contains("/ 0.8 m"), "{}", e.scale);
        let (source, age) = [
            (EntrySource::Sensor, 0),
            (EntrySource::History, 1),
            (EntrySource::Delta, 0),
        ][part];
        assert_eq!((e.source, e.age), (source, age), "{}", e.name);
        let low = if source == EntrySource::Delta {
            -1.0
        } else {
            0.0
        };
        assert_eq!((e.low, e.high), (low, 1.0), "{}", e.name);
    }
    // The paper's layout: eight IR readings; a LiDAR's are its beams, scaled by its range.
    let plain = env_with(1, false).observation_layout();
    assert_eq!(plain.len(), 8);
    assert!(
        plain
            .entries
            .iter()
            .all(|e| e.source == EntrySource::Sensor)
    );
    let lidar = EnvConfig {
        sensors: SensorConfig::lidar(4, 360.0, 5.0),
        ..EnvConfig::default()
    }
    .observation_layout();
    assert_eq!(lidar.entries[3].name, "beam3");
    assert_eq!(lidar.entries[3].angle_deg, Some(135.0));
    assert!(
        lidar.entries[3]
            .scale
            .starts_with("distance from the centre / 5 m")
    );
}

fn config_error(text: &str) -> String {
    let err = ExperimentConfig::from_toml_str(text, "c.toml")
        .unwrap_err()
        .to_string();
    assert!(!err.contains('\n'), "one line: {err}");
    err
}

#[test]
fn a_history_of_0_or_over_the_cap_and_unknown_keys_are_refused_naming_the_key() {
    for history in [0, MAX_HISTORY + 1, 1000] {
        let err = config_error(&format!("[env.observation]\nhistory = {history}\n"));
        assert!(
            err.contains("env.observation.history")
                && err.contains(&format!("1..={MAX_HISTORY}"))
                && err.contains(&format!("got {history}")),
            "{err}"
        );
    }
    let err = config_error("[env.observation]\nhistroy = 2\n");
    assert!(err.contains("unknown field `histroy`"), "{err}");
    // A LiDAR's widest scan stacked deep is wider than a network layer can be.
    let err = config_error(&format!(
        "[env.sensors]\nkind = \"lidar\"\nbeams = 2048\n[env.observation]\nhistory = {MAX_HISTORY}\n\
         deltas = true\n"
    ));
    assert!(
        err.contains("env.observation.history") && err.contains("67584 entries, more than 65536"),
        "{err}"
    );
    // The cap itself is taken.
    let ok = ExperimentConfig::from_toml_str(
        &format!("[env.observation]\nhistory = {MAX_HISTORY}\ndeltas = true\n"),
        "c.toml",
    )
    .unwrap();
    assert_eq!(ok.rlnn.network.inputs, 8 * (MAX_HISTORY + 1));
}

#[test]
fn the_networks_inputs_follow_the_observation_for_ir_lidar_and_history() {
    let inputs = |text: &str| {
        ExperimentConfig::from_toml_str(text, "c.toml")
            .unwrap()
            .rlnn
            .network
            .inputs
    };
    assert_eq!(inputs(""), 8);
    assert_eq!(inputs("[rlnn]\ngamma = 0.9\n"), 8);
    assert_eq!(inputs("[env.sensors]\nkind = \"lidar\"\nbeams = 16\n"), 16);
    assert_eq!(
        inputs("[env.sensors]\nangles_deg = [0.0, 90.0, -90.0]\n"),
        3
    );
    assert_eq!(inputs("[env.observation]\nhistory = 2\n"), 16);
    assert_eq!(inputs("[env.observation]\ndeltas = true\n"), 16);
    assert_eq!(
        inputs(
            "[env.sensors]\nkind = \"lidar\"\nbeams = 16\n[env.observation]\nhistory = 3\n\
             deltas = true\n[rlnn.network]\nhidden = 4\n"
        ),
        64
    );
    // 0 means the same as leaving it out; the right count is taken as given.
    assert_eq!(
        inputs("[env.observation]\nhistory = 2\n[rlnn.network]\ninputs = 0\n"),
        16
    );
    assert_eq!(
        inputs("[env.observation]\nhistory = 2\n[rlnn.network]\ninputs = 16\n"),
        16
    );
    // Any other count is refused, saying what the observation is.
    let err = config_error("[env.observation]\nhistory = 2\n[rlnn.network]\ninputs = 8\n");
    assert!(
        err.contains("rlnn.network.inputs")
            && err.contains("observation's length, 16")
            && err.contains("stacked 2 deep")
            && err.contains("got 8"),
        "{err}"
    );
    let err =
        config_error("[env.sensors]\nkind = \"lidar\"\nbeams = 16\n[rlnn.network]\ninputs = 8\n");
    assert!(err.contains("env.sensors.beams is 16"), "{err}");
    // The config written back holds the count, and reads back to itself.
    let config =
        ExperimentConfig::from_toml_str("[env.observation]\ndeltas = true\n", "c.toml").unwrap();
    let text = config.to_toml_string();
    assert!(
        text.contains("[env.observation]\nhistory = 1\ndeltas = true\n"),
        "{text}"
    );
    assert!(text.contains("inputs = 16\n"), "{text}");
    assert_eq!(
        ExperimentConfig::from_toml_str(&text, "back").unwrap(),
        config
    );
    // The paper's config writes neither the table nor another count.
    let paper = ValidConfig::default().to_toml_string();
    assert!(!paper.contains("observation") && paper.contains("inputs = 8\n"));
}

#[test]
fn a_tables_state_count_follows_the_observation_and_is_refused_over_the_cap() {
    // 3 bins over 2 x 8 readings: 3^16 states, over the 2^24 cap.
    let err = config_error("algo = \"tabular\"\n[env.observation]\nhistory = 2\n");
    assert!(
        err.contains("env.observation")
            && err.contains("16 observation entries")
            && err.contains("3^16 = 43046721 states"),
        "{err}"
    );
    // Four IR sensors stacked twice fit: 3^8 states.
    let config = ExperimentConfig::from_toml_str(
        "algo = \"tabular\"\n[env.sensors]\nangles_deg = [90.0, 30.0, -30.0, -90.0]\n\
         [env.observation]\nhistory = 2\n",
        "c.toml",
    )
    .unwrap();
    let out = rlnn_core::experiment::train(
        &ValidConfig::new(ExperimentConfig {
            epochs: 1,
            steps_per_epoch: 50,
            ..config.into_inner()
        })
        .unwrap(),
        &RunOptions::default(),
        &mut Silent,
    )
    .unwrap();
    match out.learner {
        rlnn_core::experiment::Learner::Tabular(t) => assert_eq!(t.inputs(), 8),
        _ => panic!("not a table"),
    }
}

#[test]
fn an_env_restored_mid_episode_continues_its_history_bit_identically() {
    let actions = wander();
    let mut env = env_with(3, true);
    env.reset(Some(9));
    for &a in &actions[..5] {
        env.step(a).unwrap();
    }
    let saved = env.state();
    let continued: Vec<Vec<f32>> = actions[5..]
        .iter()
        .map(|&a| env.step(a).unwrap().0.to_vec())
        .collect();
    let mut other = env_with(3, true);
    other.reset(Some(0));
    other.restore(&saved);
    let again: Vec<Vec<f32>> = actions[5..]
        .iter()
        .map(|&a| other.step(a).unwrap().0.to_vec())
        .collect();
    assert_eq!(continued, again);
    // Not vacuous: the history is what makes it so; a fresh start at the same pose differs.
    let mut fresh = env_with(3, true);
    fresh.reset(Some(9));
    fresh.set_pose(saved.pose);
    let from_fresh: Vec<f32> = fresh.step(actions[5]).unwrap().0.to_vec();
    assert_ne!(from_fresh, continued[0]);
}

/// A short RLNN run among the warehouse's movers, with a history and deltas.
fn history_run() -> ValidConfig {
    let text = "seed = 5\nmap = \"warehouse\"\nepochs = 3\nsteps_per_epoch = 300\n\
                checkpoint_every = 2\n[env.observation]\nhistory = 2\ndeltas = true\n";
    ExperimentConfig::from_toml_str(text, "history.toml").unwrap()
}

#[test]
fn a_run_with_a_history_stopped_after_an_epoch_resumes_bit_identically() {
    let root = std::env::temp_dir().join(format!("rlnn-history-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (whole, parts) = (root.join("whole"), root.join("parts"));
    train_whole_and_resumed(&history_run(), &whole, &parts);
    assert_same_run_files(
        &whole,
        &parts,
        &[
            files::METRICS,
            files::MODEL,
            files::TRAJECTORIES,
            files::CONFIG,
        ],
    );
    let config = std::fs::read_to_string(whole.join(files::CONFIG)).unwrap();
    assert!(
        config.contains("[env.observation]\nhistory = 2\ndeltas = true\n")
            && config.contains("inputs = 24\n"),
        "{config}"
    );
    assert_eq!(history_run().algo, Algo::Rlnn);
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn each_sweep_trials_network_follows_its_own_observation() {
    let text = "seeds = [0]\n[base]\nepochs = 1\nsteps_per_epoch = 10\n\
                [params]\n\"env.observation.history\" = [1, 2, 3]\n";
    let spec = rlnn_core::experiment::SweepSpec::from_toml_str(text, "s.toml", None).unwrap();
    let trials = spec.expand().unwrap();
    let inputs: Vec<usize> = trials
        .iter()
        .map(|t| t.config.rlnn.network.inputs)
        .collect();
    assert_eq!(inputs, [8, 16, 24]);
    // The paper's trial is named as before the key followed the observation: its config
    // holds the count, as the config written back does.
    let paper = ValidConfig::new(trials[0].config.clone()).unwrap();
    assert_eq!(paper.to_toml_string(), trials[0].config.to_toml_string());
}
