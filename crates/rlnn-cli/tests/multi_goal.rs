//! `rlnn train` of four robots with goals in a suite room of two starts (issue 34, part 5):
//! with sampled starts it trains one shared network and writes each robot's episode columns;
//! without, it exits 2 in one line saying what to set.

use crate::common;

use common::{assert_usage_error, rlnn, stderr, write_in};

const CONFIG: &str = "map = \"nav-000\"\nepochs = 2\nsteps_per_epoch = 100\nseed = 7\n\
                      checkpoint_every = 0\n[env]\nrobots = 4\n[task]\nkind = \"goal\"\n\
                      max_steps = 60\n[task.goal]\nsample = true\n";

#[test]
fn train_runs_four_robots_with_sampled_starts_in_a_suite_room_and_counts_each_robots_episodes() {
    let dir = common::tempdir("multi-goal", "run");
    let cfg = write_in(
        &dir,
        "c.toml",
        &format!("{CONFIG}[task.start]\nsample = true\n"),
    );
    let out_dir = dir.join("run");
    let out = rlnn(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let robots = std::fs::read_to_string(out_dir.join("robots.csv")).unwrap();
    let mut lines = robots.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("epoch,robot,collisions,robot_collisions,")
            && header.ends_with(
                ",episodes,successes,success_rate,timeouts,collision_ends,mean_steps_to_goal,spl"
            ),
        "{header}"
    );
    assert_eq!(lines.count(), 2 * 4, "one row per robot per epoch");
    let config = std::fs::read_to_string(out_dir.join("config.toml")).unwrap();
    assert!(config.contains("robots = 4"), "{config}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn train_refuses_four_robots_on_two_listed_starts_saying_to_sample_the_starts() {
    let dir = common::tempdir("multi-goal", "refused");
    let cfg = write_in(&dir, "c.toml", CONFIG);
    let out_dir = dir.join("run");
    let out = rlnn(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_usage_error(
        &out,
        &[
            "env.robots",
            "`nav-000` has 2 starts",
            "set task.start.sample = true",
        ],
    );
    assert!(!out_dir.exists(), "nothing written before the error");
    let _ = std::fs::remove_dir_all(dir);
}
