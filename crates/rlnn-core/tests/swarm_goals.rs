//! Several robots on a goal task (issue 34, section 5): four robots with sampled starts share a
//! suite room of two `[[starts]]`, each running its own episodes; `robots.csv` counts each
//! robot's episodes, successes and SPL beside its collisions with robots and with the rest; the
//! run resumes bit-identically, and a checkpoint from before the per-robot columns still does.

use crate::common::{fresh_dir, stop_after, train_into};
use std::path::Path;

use rlnn_core::Error;
use rlnn_core::env::EnvConfig;
use rlnn_core::experiment::{
    ExperimentConfig, RunOptions, Silent, ValidConfig, files, load_checkpoint, load_run, resume,
    save_checkpoint, train,
};
use rlnn_core::swarm::Swarm;
use rlnn_core::task::{TaskConfig, TaskKind};
use rlnn_core::world::Map;

/// An easy open room of the suite, with two starts.
const ROOM: &str = "nav-000";

fn sampled_starts() -> TaskConfig {
    let mut task = TaskConfig {
        kind: TaskKind::Goal,
        ..TaskConfig::default()
    };
    task.start.sample = true;
    task.goal.sample = true;
    task.max_steps = 80;
    task
}

fn four_robots(seed: u64) -> ExperimentConfig {
    let mut config = ExperimentConfig {
        seed,
        map: ROOM.into(),
        epochs: 4,
        steps_per_epoch: 200,
        checkpoint_every: 2,
        task: sampled_starts(),
        ..ExperimentConfig::default()
    };
    config.env.robots = 4;
    config.env.sensors.noise_std = 0.02;
    config.rlnn.network.inputs = 11;
    config.task.resolve_on_collision(&mut config.env, false);
    config
}

fn tempdir(name: &str) -> std::path::PathBuf {
    fresh_dir("rlnn-swarm-goals", name)
}

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap()
}

fn version(checkpoint: &Path) -> u32 {
    u32::from_le_bytes(
        std::fs::read(checkpoint).unwrap()[8..12]
            .try_into()
            .unwrap(),
    )
}

#[test]
fn four_robots_with_sampled_starts_stand_apart_inside_a_room_of_two_starts() {
    let map = Map::resolve(ROOM).unwrap();
    assert_eq!(map.robot_starts().len(), 2);
    let env = EnvConfig::default();
    let mut swarm = Swarm::with_task(&map, &env, &sampled_starts(), 4).unwrap();
    let r = env.robot.radius();
    for round in 0..20 {
        if round > 0 {
            swarm.reset(Some(round));
            swarm.restart_episode((round % 4) as usize);
        }
        for k in 0..4 {
            let p = swarm.pose(k);
            assert!(
                (r..=map.arena.width - r).contains(&p.x)
                    && (r..=map.arena.height - r).contains(&p.y),
                "round {round}: robot {k} at ({}, {}) is outside the room",
                p.x,
                p.y
            );
            assert_eq!(
                swarm.episode(k).unwrap().start,
                p,
                "robot {k} stands at its start"
            );
            for j in 0..k {
                let q = swarm.pose(j);
                assert!(
                    (p.x - q.x).hypot(p.y - q.y) >= 2.0 * r,
                    "round {round}: robots {j} and {k} overlap"
                );
            }
        }
    }
}

#[test]
fn more_robots_than_starts_without_sampled_starts_are_refused_saying_what_to_set() {
    let mut config = four_robots(1);
    config.task.start.sample = false;
    let message = ValidConfig::new(config.clone())
        .and_then(|c| c.load_map().map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("env.robots")
            && message.contains("`nav-000` has 2 starts")
            && message.contains("set task.start.sample = true")
            && !message.contains('\n'),
        "{message}"
    );
    let map = Map::resolve(ROOM).unwrap();
    let mut task = sampled_starts();
    task.start.sample = false;
    let err = Swarm::with_task(&map, &EnvConfig::default(), &task, 3)
        .err()
        .unwrap();
    assert!(
        err.to_string().contains("set task.start.sample = true"),
        "{err}"
    );
    // The wander task has no starts to sample: it is told to list them.
    config.task = TaskConfig::default();
    config.rlnn.network.inputs = 8;
    let message = ValidConfig::new(config)
        .and_then(|c| c.load_map().map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("list one `[[starts]]` pose per robot") && !message.contains("sample"),
        "{message}"
    );
}

#[test]
fn each_robots_row_counts_its_own_episodes_and_the_rows_add_up_to_the_epochs() {
    let dir = tempdir("rows");
    train_into(&four_robots(2), &dir).unwrap();
    let text = String::from_utf8(read(&dir, files::ROBOTS)).unwrap();
    assert!(
        text.lines().next().unwrap().ends_with(
            ",coverage,steps,episodes,successes,success_rate,timeouts,collision_ends,mean_steps_to_goal,spl"
        ),
        "{}",
        text.lines().next().unwrap()
    );
    let run = load_run(&dir).unwrap();
    assert_eq!(run.robots.len(), 4 * 4);
    assert_eq!(run.robot_goals.len(), run.robots.len());
    let mut robot_collisions = 0;
    let mut episodes = 0;
    for (m, g) in run.metrics.iter().zip(&run.goals) {
        let rows: Vec<_> = run
            .robots
            .iter()
            .zip(&run.robot_goals)
            .filter(|(r, _)| r.epoch == m.epoch)
            .collect();
        assert_eq!(rows.len(), 4);
        let sum = |f: &dyn Fn(&rlnn_core::task::GoalEpochMetrics) -> u32| {
            rows.iter().map(|(_, g)| f(g)).sum::<u32>()
        };
        assert_eq!(g.episodes, sum(&|g| g.episodes));
        assert_eq!(g.successes, sum(&|g| g.successes));
        assert_eq!(g.timeouts, sum(&|g| g.timeouts));
        assert_eq!(g.collision_ends, sum(&|g| g.collision_ends));
        // SPL is a mean over episodes: the robots' means, weighted by their episodes.
        let spl: f32 = rows.iter().map(|(_, g)| g.spl * g.episodes as f32).sum();
        assert!(
            (g.spl * g.episodes as f32 - spl).abs() < 1e-3,
            "{} vs {spl}",
            g.spl
        );
        for (r, rg) in &rows {
            assert_eq!(rg.episodes, rg.successes + rg.timeouts + rg.collision_ends);
            // A collision ends the robot's episode (end-episode, a goal task's default): the
            // collisions of its row are its collision ends, robot-robot ones among them.
            assert_eq!(r.collisions, rg.collision_ends, "robot {}", r.robot);
            assert!(r.robot_collisions <= r.collisions);
            robot_collisions += r.robot_collisions;
        }
        episodes += g.episodes;
    }
    // 800 world steps of four robots in episodes of at most 80 steps end many episodes, and
    // four robots exploring one room from scratch meet.
    assert!(episodes >= 40, "{episodes} episodes");
    assert!(robot_collisions > 0, "no robot ever touched another");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_goal_run_of_four_robots_is_bit_identical_twice_and_resumes_bit_identically() {
    let config = four_robots(3);
    let (whole, again, parts) = (tempdir("whole"), tempdir("again"), tempdir("parts"));
    train_into(&config, &whole).unwrap();
    train_into(&config, &again).unwrap();
    let options = RunOptions {
        out: Some(parts.clone()),
        ..RunOptions::default()
    };
    let valid = ValidConfig::new(config).unwrap();
    let err = train(&valid, &options, &mut stop_after(3)).unwrap_err();
    assert!(matches!(err, Error::Interrupted { epoch: 3 }), "{err}");
    let checkpoint = parts.join(files::CHECKPOINT);
    assert_eq!(
        version(&checkpoint),
        9,
        "it holds each robot's episode columns"
    );
    resume(&parts, &mut Silent).unwrap();
    for file in [
        files::METRICS,
        files::ROBOTS,
        files::TRAJECTORIES,
        files::MODEL,
        files::CONFIG,
    ] {
        assert_eq!(read(&whole, file), read(&again, file), "{file} twice");
        assert_eq!(read(&whole, file), read(&parts, file), "{file} resumed");
    }
    for dir in [whole, again, parts] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn a_goal_checkpoint_without_per_robot_episodes_resumes_to_the_same_run_without_their_columns() {
    let config = four_robots(4);
    let (whole, parts) = (tempdir("whole-v8"), tempdir("parts-v8"));
    train_into(&config, &whole).unwrap();
    let options = RunOptions {
        out: Some(parts.clone()),
        ..RunOptions::default()
    };
    let valid = ValidConfig::new(config).unwrap();
    train(&valid, &options, &mut stop_after(2)).unwrap_err();
    // The checkpoint an earlier build wrote: no episode columns per robot, format 8.
    let checkpoint = parts.join(files::CHECKPOINT);
    let (saved, mut state) = load_checkpoint(&checkpoint).unwrap();
    state.task.as_mut().unwrap().robot_metrics.clear();
    save_checkpoint(&checkpoint, &saved, &state).unwrap();
    assert_eq!(version(&checkpoint), 8);
    resume(&parts, &mut Silent).unwrap();
    for file in [files::METRICS, files::TRAJECTORIES, files::MODEL] {
        assert_eq!(read(&whole, file), read(&parts, file), "{file} resumed");
    }
    let robots = String::from_utf8(read(&parts, files::ROBOTS)).unwrap();
    assert!(
        robots.lines().next().unwrap().ends_with(",coverage,steps"),
        "{robots}"
    );
    let run = load_run(&parts).unwrap();
    assert_eq!(run.robots, load_run(&whole).unwrap().robots);
    assert!(run.robot_goals.is_empty());
    for dir in [whole, parts] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn a_one_robot_goal_runs_checkpoint_is_still_written_in_format_8() {
    let mut config = four_robots(5);
    config.env.robots = 1;
    config.epochs = 1;
    let dir = tempdir("one");
    train_into(&config, &dir).unwrap();
    assert_eq!(version(&dir.join(files::CHECKPOINT)), 8);
    assert!(!dir.join(files::ROBOTS).exists());
    let _ = std::fs::remove_dir_all(dir);
}
