//! `env.observation.last_action`: the action taken last step ends the observation, one-hot for
//! discrete actions and the clipped numbers for continuous ones, 0 after a reset and after a
//! collision's return to a start; the layout names it, the network's inputs count it, the
//! default observation is unchanged, and a run with it resumes bit-identically.

use crate::common::{assert_same_run_files, fresh_dir, train_whole_and_resumed};

use rlnn_core::env::{ActionKind, ContinuousMode, Env, EnvConfig};
use rlnn_core::experiment::{ExperimentConfig, RunOptions, Silent, ValidConfig, files, train};
use rlnn_core::observation::{EntrySource, ObservationConfig};
use rlnn_core::task::{TaskConfig, TaskKind};
use rlnn_core::world::Map;

/// A 3 m room, the start near its left wall facing it: three forward steps collide.
fn room() -> Map {
    let text = "name = \"room\"\n[arena]\nwidth = 3.0\nheight = 3.0\n\
                [start]\nx = 0.4\ny = 1.5\ntheta = 3.14159\n[[goals]]\nx = 2.5\ny = 1.5\n";
    Map::from_toml_str(text, "room").unwrap()
}

fn with_last_action(mut config: EnvConfig) -> EnvConfig {
    config.observation = ObservationConfig {
        last_action: true,
        ..ObservationConfig::default()
    };
    config
}

fn goal() -> TaskConfig {
    TaskConfig {
        kind: TaskKind::Goal,
        ..TaskConfig::default()
    }
}

#[test]
fn the_last_action_is_one_hot_after_the_goal_entries_and_zero_after_a_reset() {
    let config = with_last_action(EnvConfig::default());
    let mut env = Env::with_task(&room(), &config, &goal()).unwrap();
    let plain = Env::with_task(&room(), &EnvConfig::default(), &goal()).unwrap();
    assert_eq!(env.observation_len(), plain.observation_len() + 5);
    let n = plain.observation_len();
    let first = env.reset(Some(1)).to_vec();
    assert_eq!(first[n..], [0.0; 5]);
    for a in [3, 1, 4, 4, 0] {
        let obs = env.step_index(a).unwrap().0.to_vec();
        let mut want = [0.0; 5];
        want[a] = 1.0;
        assert_eq!(obs[n..], want, "after action {a}");
        // Everything before the last action is what the plain observation holds.
        let mut other = Env::with_task(&room(), &EnvConfig::default(), &goal()).unwrap();
        other.reset(Some(1));
        other.set_pose(env.pose());
        assert_eq!(obs[..8], other.observation()[..8]);
    }
    assert_eq!(env.reset(Some(2))[n..], [0.0; 5]);
}

#[test]
fn a_collisions_return_to_the_start_clears_the_last_action() {
    // The wander task sends the robot back to its start on a collision.
    let mut env = Env::new(&room(), &with_last_action(EnvConfig::default())).unwrap();
    env.reset(Some(0));
    let n = env.observation_len() - 5;
    let mut collided = false;
    for _ in 0..40 {
        let (obs, out) = env.step_index(0).unwrap();
        let obs = obs.to_vec();
        if out.collided {
            assert_eq!(obs[n..], [0.0; 5]);
            collided = true;
            break;
        }
        assert_eq!(obs[n..], [1.0, 0.0, 0.0, 0.0, 0.0]);
    }
    assert!(collided, "the robot never reached the wall");
}

#[test]
fn continuous_actions_show_their_clipped_numbers() {
    let mut config = with_last_action(EnvConfig::default());
    config.actions.kind = ActionKind::Continuous;
    config.actions.mode = ContinuousMode::Unicycle;
    let mut env = Env::with_task(&room(), &config, &goal()).unwrap();
    let m = env.observation_len();
    assert_eq!(m, 8 + 3 + 2);
    env.reset(Some(0));
    let obs = env.step_continuous([0.5, 7.0]).unwrap().0.to_vec();
    assert_eq!(obs[m - 2..], [0.5, 1.0]);
    let names: Vec<String> = env.observation_layout().entries[m - 2..]
        .iter()
        .map(|e| e.name.clone())
        .collect();
    assert_eq!(names, ["last_forward", "last_turn"]);
}

#[test]
fn the_layout_names_each_action_last_with_its_source() {
    let config = with_last_action(EnvConfig::default());
    let env = Env::with_task(&room(), &config, &goal()).unwrap();
    let layout = env.observation_layout();
    assert_eq!(layout.entries.len(), env.observation_len());
    let tail: Vec<(&str, EntrySource, f32, f32)> = layout.entries[11..]
        .iter()
        .map(|e| (e.name.as_str(), e.source, e.low, e.high))
        .collect();
    let names = [
        "last_forward",
        "last_right_forward",
        "last_left_forward",
        "last_right_rotation",
        "last_left_rotation",
    ];
    assert_eq!(
        tail,
        names.map(|n| (n, EntrySource::Action, 0.0, 1.0)).to_vec()
    );
    assert_eq!(EntrySource::Action.name(), "action");
    // A custom list names its own actions.
    let text = "[observation]\nlast_action = true\n[actions]\nlist = [{ name = \"go\", left = 5.0, right = 5.0 }, \
                { name = \"spin\", left = -2.5, right = 2.5 }]\n";
    let config: EnvConfig = toml::from_str(text).unwrap();
    let env = Env::new(&room(), &config).unwrap();
    let names: Vec<String> = env.observation_layout().entries[8..]
        .iter()
        .map(|e| e.name.clone())
        .collect();
    assert_eq!(names, ["last_go", "last_spin"]);
}

fn into(dir: &std::path::Path) -> RunOptions {
    RunOptions {
        out: Some(dir.to_path_buf()),
        ..RunOptions::default()
    }
}

fn run(last_action: bool) -> ValidConfig {
    let text = format!(
        "seed = 4\nmap = \"warehouse\"\nepochs = 3\nsteps_per_epoch = 300\ncheckpoint_every = 2\n\
         [task]\nkind = \"goal\"\n[task.goal]\nsample = true\n[task.start]\nsample = true\n\
         [env.observation]\nlast_action = {last_action}\n"
    );
    ExperimentConfig::from_toml_str(&text, "last_action.toml").unwrap()
}

#[test]
fn the_network_counts_the_last_action_and_the_default_config_leaves_it_out() {
    assert_eq!(run(true).network_inputs(), 8 + 3 + 5);
    assert_eq!(run(false).network_inputs(), 8 + 3);
    let text = "[env.observation]\nlast_action = true\n[rlnn.network]\ninputs = 8\n";
    let err = ExperimentConfig::from_toml_str(text, "x.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("rlnn.network.inputs") && err.contains("the last action's 5 entries"),
        "{err}"
    );
    let dir = fresh_dir("last-action", "default");
    train(&run(false), &into(&dir), &mut Silent).unwrap();
    let config = std::fs::read_to_string(dir.join(files::CONFIG)).unwrap();
    assert!(!config.contains("last_action"), "{config}");
}

#[test]
fn a_run_with_the_last_action_stopped_after_an_epoch_resumes_bit_identically() {
    let (whole, parts) = (
        fresh_dir("last-action", "whole"),
        fresh_dir("last-action", "parts"),
    );
    train_whole_and_resumed(&run(true), &whole, &parts);
    assert_same_run_files(
        &whole,
        &parts,
        &[files::METRICS, files::MODEL, files::CONFIG],
    );
    let config = std::fs::read_to_string(whole.join(files::CONFIG)).unwrap();
    assert!(
        config.contains("last_action = true") && config.contains("inputs = 16\n"),
        "{config}"
    );
}
