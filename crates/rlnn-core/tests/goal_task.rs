//! The goal task (`[task] kind = "goal"`): episodes end on the goal (with `reach`), on a
//! collision and after `max_steps`; the progress reward telescopes; sampled goals are free,
//! reachable and seeded; SPL; a goal run is deterministic and resumes bit-identically; bad keys
//! are refused naming them.

use crate::common::{
    assert_twice_and_resumed_equal, fresh_dir, train_into, train_twice_and_interrupted,
};

use rlnn_core::Error;
use rlnn_core::env::{Action, CollisionResponse, Env, EnvConfig};
use rlnn_core::experiment::{
    Algo, ExperimentConfig, RunOptions, Silent, TrajectoryKind, ValidConfig, files,
    load_checkpoint, load_run, resume, train,
};
use rlnn_core::task::{Episode, EpisodeEnd, GoalTally, TaskConfig, TaskKind, spl_term};
use rlnn_core::world::{Map, NavGrid};

/// An empty 6 m x 4 m room, the start at (1, 2) facing +x and one goal `ahead` metres in front.
fn corridor(ahead: f32) -> Map {
    Map::from_toml_str(
        &format!(
            "name = \"corridor\"\n[arena]\nwidth = 6.0\nheight = 4.0\n[start]\nx = 1.0\ny = 2.0\n\
             theta = 0.0\n[[goals]]\nx = {}\ny = 2.0\n",
            1.0 + ahead
        ),
        "corridor",
    )
    .unwrap()
}

fn goal_task() -> TaskConfig {
    TaskConfig {
        kind: TaskKind::Goal,
        ..TaskConfig::default()
    }
}

fn sampled() -> TaskConfig {
    let mut task = goal_task();
    task.goal.sample = true;
    task
}

fn end_episode() -> EnvConfig {
    EnvConfig {
        on_collision: CollisionResponse::EndEpisode,
        ..EnvConfig::default()
    }
}

#[test]
fn driving_at_a_listed_goal_reaches_it_ending_the_episode_with_reach_and_progress_that_telescopes()
{
    let task = goal_task();
    let mut env = Env::with_task(&corridor(2.0), &end_episode(), &task).unwrap();
    let d0 = env.episode().unwrap().distance;
    assert!((d0 - 2.0).abs() < 1e-6, "{d0}");
    assert_eq!(env.observation_len(), 8 + 3);
    let obs = env.observation();
    // Distance / max_distance, then sin and cos of a bearing of 0: the goal straight ahead.
    assert!((obs[8] - 2.0 / task.max_distance).abs() < 1e-6, "{obs:?}");
    assert!(
        obs[9].abs() < 1e-6 && (obs[10] - 1.0).abs() < 1e-6,
        "{obs:?}"
    );
    let r = &task.reward;
    let mut shaped = 0.0f64;
    let mut last = None;
    for step in 1..=100 {
        let (_, out) = env.step(Action::Forward).unwrap();
        assert!(!out.collided && !out.truncated);
        if out.terminated {
            assert_eq!(EpisodeEnd::of(&out), Some(EpisodeEnd::Reached));
            let end = env.episode().unwrap().distance;
            assert!(end <= task.goal.radius, "{end}");
            // The last step pays reach besides its progress and time.
            shaped += f64::from(out.reward - r.time - r.reach);
            last = Some((step, end));
            break;
        }
        assert!(
            env.episode().unwrap().distance > task.goal.radius,
            "step {step}"
        );
        shaped += f64::from(out.reward - r.time);
    }
    let (steps, end) = last.expect("the goal 2 m ahead is reached within 100 forward steps");
    // 5 cm a step: the centre comes within 0.3 m of the goal after 1.7 m, the 34th step, or
    // the 35th as the f32 sum of the steps falls a hair short.
    assert!((34..=35).contains(&steps), "{steps}");
    let want = f64::from(r.progress) * f64::from(d0 - end);
    assert!(
        (shaped - want).abs() < 1e-4,
        "progress paid {shaped}, want {want}"
    );
    // A straight drive is the shortest path: SPL 1.
    let episode = env.episode().unwrap();
    assert!((episode.spl_if_reached() - 1.0).abs() < 1e-6, "{episode:?}");
}

#[test]
fn an_episode_that_runs_max_steps_is_truncated_not_terminated() {
    let mut task = goal_task();
    task.max_steps = 5;
    let mut env = Env::with_task(&corridor(3.0), &end_episode(), &task).unwrap();
    for step in 1..=5 {
        let (_, out) = env.step(Action::LeftRotation).unwrap();
        assert!(!out.terminated, "step {step}");
        assert_eq!(out.truncated, step == 5, "step {step}");
        if step == 5 {
            assert_eq!(EpisodeEnd::of(&out), Some(EpisodeEnd::TimedOut));
        }
        // Turning in place makes no progress: the time cost alone.
        assert!(
            (out.reward - task.reward.time).abs() < 1e-6,
            "{}",
            out.reward
        );
    }
    env.restart_episode();
    assert_eq!(env.episode().unwrap().steps, 0);
}

#[test]
fn a_collision_ends_a_goal_episode_with_the_collision_reward_and_no_progress() {
    // The goal behind a wall of the room is no matter: drive into the wall 0.75 m ahead.
    let map = Map::from_toml_str(
        "name = \"wall\"\n[arena]\nwidth = 2.0\nheight = 4.0\n[start]\nx = 1.0\ny = 2.0\n\
         theta = 0.0\n[[goals]]\nx = 1.0\ny = 3.5\n",
        "wall",
    )
    .unwrap();
    let task = goal_task();
    let mut env = Env::with_task(&map, &end_episode(), &task).unwrap();
    for _ in 0..40 {
        let (_, out) = env.step(Action::Forward).unwrap();
        if out.collided {
            assert!(out.terminated && !out.truncated);
            assert_eq!(EpisodeEnd::of(&out), Some(EpisodeEnd::Collided));
            let want = task.reward.collision + task.reward.time;
            assert!((out.reward - want).abs() < 1e-6, "{}", out.reward);
            return;
        }
    }
    panic!("the robot never reached the wall");
}

#[test]
fn sampled_goals_are_free_reachable_within_their_distances_and_the_same_per_seed() {
    let map = Map::builtin("paper").unwrap();
    let mut task = sampled();
    task.start.sample = true;
    let env_config = EnvConfig::default();
    let nav = NavGrid::new(&map, env_config.robot.radius()).unwrap();
    let draws = |seed: u64| -> Vec<Episode> {
        let mut env = Env::with_task(&map, &env_config, &task).unwrap();
        env.reset(Some(seed));
        (0..40)
            .map(|_| {
                let e = env.episode().unwrap();
                env.restart_episode();
                e
            })
            .collect()
    };
    let episodes = draws(7);
    let mut checked = 0;
    for e in &episodes {
        let ([gx, gy], s) = (e.goal, e.start);
        assert!(nav.is_free(gx, gy), "goal {:?} is not free", e.goal);
        assert!(nav.is_free(s.x, s.y), "start {s:?} is not free");
        assert!(nav.reachable((s.x, s.y), (gx, gy)), "{e:?}");
        let d = (gx - s.x).hypot(gy - s.y);
        assert!(
            (task.goal.min_distance..=task.goal.max_distance + 1e-4).contains(&d),
            "{d} m from the start"
        );
        assert!(
            e.shortest >= d - 1e-3,
            "a path shorter than the line: {e:?}"
        );
        checked += 1;
    }
    assert_eq!(checked, 40);
    assert_eq!(episodes, draws(7), "the same seed draws the same episodes");
    assert_ne!(episodes, draws(8), "another seed, other episodes");
}

#[test]
fn spl_weighs_each_success_by_shortest_over_travelled_and_counts_failures_as_zero() {
    assert_eq!(spl_term(4.0, 5.0), 0.8);
    assert_eq!(
        spl_term(4.0, 3.0),
        1.0,
        "a path shorter than l_i counts as l_i"
    );
    let episode = |steps, shortest, travelled| Episode {
        start: Default::default(),
        goal: [0.0, 0.0],
        steps,
        distance: 0.0,
        travelled,
        shortest,
    };
    let mut tally = GoalTally::default();
    tally.record(EpisodeEnd::Reached, &episode(40, 4.0, 5.0));
    tally.record(EpisodeEnd::Reached, &episode(20, 2.0, 2.0));
    tally.record(EpisodeEnd::TimedOut, &episode(400, 3.0, 9.0));
    tally.record(EpisodeEnd::Collided, &episode(7, 3.0, 0.3));
    let m = tally.finish();
    assert_eq!(
        (m.episodes, m.successes, m.timeouts, m.collision_ends),
        (4, 2, 1, 1)
    );
    assert_eq!(m.success_rate, 0.5);
    assert_eq!(m.mean_steps_to_goal, 30.0);
    // (0.8 + 1 + 0 + 0) / 4.
    assert!((m.spl - 0.45).abs() < 1e-6, "{}", m.spl);
    assert_eq!(GoalTally::default().finish().spl, 0.0);
}

fn goal_run(seed: u64) -> ExperimentConfig {
    let mut config = ExperimentConfig {
        seed,
        epochs: 4,
        steps_per_epoch: 250,
        checkpoint_every: 2,
        task: sampled(),
        ..ExperimentConfig::default()
    };
    config.task.max_steps = 60;
    config.task.start.sample = true;
    config.env.on_collision = CollisionResponse::EndEpisode;
    config.env.sensors.noise_std = 0.02;
    config.rlnn.network.inputs = 11;
    config
}

fn tempdir(name: &str) -> std::path::PathBuf {
    fresh_dir("rlnn-goal", name)
}

#[test]
fn a_goal_run_is_bit_identical_twice_and_resumes_bit_identically() {
    let config = goal_run(3);
    let (a, b, parts) = (tempdir("a"), tempdir("b"), tempdir("parts"));
    train_twice_and_interrupted(&config, (&a, &b, &parts), 3);
    let (_, state) = load_checkpoint(&parts.join(files::CHECKPOINT)).unwrap();
    assert_eq!(state.task.as_ref().unwrap().metrics.len(), 3);
    resume(&parts, &mut Silent).unwrap();
    assert_twice_and_resumed_equal(&a, &b, &parts);
    let text = std::fs::read_to_string(a.join(files::METRICS)).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.ends_with(
            ",steps,episodes,successes,success_rate,timeouts,collision_ends,mean_steps_to_goal,spl"
        ),
        "{header}"
    );
    let run = load_run(&a).unwrap();
    assert_eq!(run.goals.len(), 4);
    // Every step ends at most one episode; 250 steps of episodes of at most 60 end at least 4.
    for g in &run.goals {
        assert!(g.episodes >= 4 && g.episodes == g.successes + g.timeouts + g.collision_ends);
    }
    let config_text = std::fs::read_to_string(a.join(files::CONFIG)).unwrap();
    assert!(config_text.contains("[task]") && config_text.contains("kind = \"goal\""));
    for dir in [a, b, parts] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn a_goal_task_defaults_to_ending_the_episode_on_a_collision_unless_the_file_says_otherwise() {
    let goal = "[task]\nkind = \"goal\"\n[task.goal]\nsample = true\n[rlnn.network]\ninputs = 11\n";
    let config = ExperimentConfig::from_toml_str(goal, "goal.toml").unwrap();
    assert_eq!(config.env.on_collision, CollisionResponse::EndEpisode);
    let kept = format!("{goal}[env]\non_collision = \"reset-to-start\"\n");
    let config = ExperimentConfig::from_toml_str(&kept, "goal.toml").unwrap();
    assert_eq!(config.env.on_collision, CollisionResponse::ResetToStart);
    // The wander task's resolved config has no task table.
    assert!(
        !ExperimentConfig::default()
            .to_toml_string()
            .contains("task")
    );
}

#[test]
fn bad_goal_task_keys_are_refused_naming_the_key() {
    let refused = |edit: &dyn Fn(&mut ExperimentConfig), key: &str| {
        let mut config = goal_run(0);
        edit(&mut config);
        let err = ValidConfig::new(config).unwrap_err();
        let message = err.to_string();
        assert!(
            matches!(&err, Error::InvalidConfig { key: k, .. } if k == key),
            "{key}: {message}"
        );
        assert!(!message.contains('\n'), "{message}");
    };
    refused(&|c| c.task.goal.radius = -0.1, "task.goal.radius");
    refused(&|c| c.task.max_steps = 0, "task.max_steps");
    refused(
        &|c| {
            c.task.goal.min_distance = 3.0;
            c.task.goal.max_distance = 2.0;
        },
        "task.goal.min_distance",
    );
    refused(&|c| c.rlnn.network.inputs = 8, "rlnn.network.inputs");
    // A room too small for goals 1 to 5 m away, and a map without goals when none is sampled:
    // refused when the run is built, before anything is written.
    let tiny_room = Map::from_toml_str(
        "name = \"closet\"\n[arena]\nwidth = 0.9\nheight = 0.9\n[start]\nx = 0.45\ny = 0.45\n",
        "closet",
    )
    .unwrap();
    let err = Env::with_task(&tiny_room, &EnvConfig::default(), &sampled())
        .err()
        .unwrap();
    assert!(
        matches!(&err, Error::InvalidConfig { key, .. } if key == "task.goal.sample"),
        "{err}"
    );
    let paper = Map::builtin("paper").unwrap();
    let err = Env::with_task(&paper, &EnvConfig::default(), &goal_task())
        .err()
        .unwrap();
    assert!(
        matches!(&err, Error::InvalidConfig { key, .. } if key == "task.goal.sample")
            && err.to_string().contains("lists no [[goals]]"),
        "{err}"
    );
}

#[test]
fn a_tabular_learner_trains_on_a_goal_task_over_the_readings_and_the_goal_entries() {
    let config = ExperimentConfig {
        algo: Algo::Tabular,
        epochs: 2,
        ..goal_run(1)
    };
    let out = train(
        &ValidConfig::new(config).unwrap(),
        &RunOptions::default(),
        &mut Silent,
    )
    .unwrap();
    assert_eq!(out.goals.len(), 2);
    assert!(out.goals.iter().all(|g| g.episodes >= 4), "{:?}", out.goals);
}

#[test]
fn a_goal_runs_trajectories_record_each_points_episode_and_a_reached_goal_begins_the_next() {
    let mut config = goal_run(5);
    config.epochs = 2;
    config.trajectories.full_last_epoch = true;
    let dir = tempdir("trajectory-goals");
    train_into(&config, &dir).unwrap();
    let text = std::fs::read_to_string(dir.join(files::TRAJECTORIES)).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.ends_with(",collision,start_x,start_y,goal_x,goal_y"),
        "{header}"
    );
    let run = load_run(&dir).unwrap();
    assert_eq!(run.trajectory_goals.len(), run.trajectories.len());
    let full = run
        .trajectories
        .iter()
        .position(|t| t.epoch == 2 && t.kind == TrajectoryKind::Full)
        .expect("the last epoch's full trajectory");
    let (points, goals) = (&run.trajectories[full].points, &run.trajectory_goals[full]);
    assert_eq!(goals.len(), points.len());
    // A point within the reach of its goal ends that episode: the next point is another's.
    let radius = config.task.goal.radius;
    for (i, (p, g)) in points.iter().zip(goals).enumerate().skip(1) {
        assert!(g.goal_x.is_finite() && g.start_y.is_finite());
        let d = (p.x - g.goal_x).hypot(p.y - g.goal_y);
        if d <= radius && i + 1 < points.len() && !p.collision {
            assert_ne!(
                goals[i + 1],
                *g,
                "point {i} reached its goal; the next begins anew"
            );
        }
    }
    let episodes: std::collections::BTreeSet<_> = goals
        .iter()
        .map(|g| [g.start_x, g.start_y, g.goal_x, g.goal_y].map(f32::to_bits))
        .collect();
    assert!(
        episodes.len() >= 4,
        "{} episodes in 250 steps of at most 60",
        episodes.len()
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The episodes a robot heading for its goal (forward when the goal is ahead, else turning
/// toward it) ends on a suite room with sampled starts and goals, from the env seed 3; with
/// `early`, each episode is also read as it begins, which searches its shortest path then.
fn steered_episodes(map: &Map, early: bool) -> Vec<(EpisodeEnd, Episode)> {
    let mut task = sampled();
    task.start.sample = true;
    let mut env = Env::with_task(map, &end_episode(), &task).unwrap();
    env.reset(Some(3));
    let mut ended = Vec::new();
    while ended.len() < 30 {
        if early {
            assert_eq!(env.episode().unwrap().steps, 0);
        }
        let end = loop {
            let obs = env.observation();
            let (sin, cos) = (obs[obs.len() - 2], obs[obs.len() - 1]);
            let action = match (cos > 0.9, sin > 0.0) {
                (true, _) => Action::Forward,
                (false, true) => Action::LeftRotation,
                (false, false) => Action::RightRotation,
            };
            if let Some(end) = EpisodeEnd::of(&env.step(action).unwrap().1) {
                break end;
            }
        };
        ended.push((end, env.episode().unwrap()));
        env.restart_episode();
    }
    ended
}

#[test]
fn an_episodes_shortest_path_and_spl_are_the_same_searched_as_it_begins_or_once_it_ends() {
    let map = Map::resolve("nav-001").unwrap();
    let nav = NavGrid::new(&map, EnvConfig::default().robot.radius()).unwrap();
    let late = steered_episodes(&map, false);
    let early = steered_episodes(&map, true);
    let bits = |e: &Episode| {
        (
            e.start,
            e.goal,
            e.steps,
            e.travelled.to_bits(),
            e.shortest.to_bits(),
        )
    };
    assert_eq!(
        late.iter()
            .map(|(end, e)| (*end, bits(e)))
            .collect::<Vec<_>>(),
        early
            .iter()
            .map(|(end, e)| (*end, bits(e)))
            .collect::<Vec<_>>()
    );
    let mut reached = 0;
    for (end, e) in &late {
        let [gx, gy] = e.goal;
        let straight = (gx - e.start.x).hypot(gy - e.start.y);
        let direct = nav
            .shortest_path_length((e.start.x, e.start.y), (gx, gy))
            .unwrap_or(straight);
        assert_eq!(e.shortest.to_bits(), direct.to_bits(), "{e:?}");
        if *end == EpisodeEnd::Reached {
            reached += 1;
            assert_eq!(e.spl_if_reached(), spl_term(direct, e.travelled), "{e:?}");
        }
    }
    assert!(
        reached >= 5,
        "only {reached} of {} episodes reached the goal",
        late.len()
    );
}

#[test]
fn a_saved_goal_task_holds_the_shortest_path_of_an_episode_no_one_read() {
    let map = Map::resolve("nav-001").unwrap();
    let nav = NavGrid::new(&map, EnvConfig::default().robot.radius()).unwrap();
    let mut task = sampled();
    task.start.sample = true;
    let mut env = Env::with_task(&map, &end_episode(), &task).unwrap();
    env.reset(Some(5));
    env.step(Action::Forward).unwrap();
    let saved = env.task_state().unwrap();
    let e = &saved.episodes[0];
    let direct = nav.shortest_path_length((e.start.x, e.start.y), (e.goal[0], e.goal[1]));
    assert_eq!(Some(e.shortest), direct, "{e:?}");
    assert!(e.shortest > 0.0);
    // Restored, the saved length stands, and reads back as saved.
    let mut other = Env::with_task(&map, &end_episode(), &task).unwrap();
    other.restore_task(&saved).unwrap();
    assert_eq!(other.episode().unwrap(), saved.episodes[0]);
}

#[test]
fn reading_a_steps_goal_and_distance_searches_no_shortest_path_and_reading_the_episode_does() {
    // A map of this test's own, so that no other test's episodes search on its shared grid.
    let map = Map::from_toml_str(
        "name = \"lazy-reads\"\n[arena]\nwidth = 5.0\nheight = 4.0\n[start]\nx = 0.6\ny = 2.0\n\
         theta = 0.0\n[[obstacles]]\nshape = \"box\"\ncenter = [2.5, 2.0]\nhalf_extents = [0.3, 1.2]\n",
        "lazy-reads",
    )
    .unwrap();
    let config = end_episode();
    let grid = NavGrid::shared(&map, config.robot.radius()).unwrap();
    let mut env = Env::with_task(&map, &config, &sampled()).unwrap();
    env.reset(Some(4));
    let mut vec = rlnn_core::VecEnv::with_task(&map, &config, &sampled(), 3, 4).unwrap();
    let before = grid.searches();
    let mut ended = 0;
    for t in 0..300 {
        let (_, out) = env.step_index(t % 3).unwrap();
        assert!(env.goal_distance().is_some() && env.episode_start_and_goal().is_some());
        if out.terminated || out.truncated {
            ended += 1;
            env.restart_episode();
        }
        let (outcomes, readings) = vec.gather();
        let done: Vec<bool> = (0..3)
            .map(|i| outcomes.terminated[i] || outcomes.truncated[i])
            .collect();
        vec.step_indices(&[t % 5, (t + 1) % 5, 0], Some(done))
            .unwrap();
        assert_eq!(readings.goals.len(), 6);
    }
    assert!(ended >= 3, "only {ended} episodes ended");
    assert_eq!(
        grid.searches(),
        before,
        "a read of goals or distances searched"
    );
    // What they read is the episode's, and the episode itself searches its shortest path.
    let (start, goal) = env.episode_start_and_goal().unwrap();
    let distance = env.goal_distance().unwrap();
    let episode = env.episode().unwrap();
    assert_eq!(grid.searches(), before + 1);
    assert_eq!((episode.start, episode.goal), (start, goal));
    assert_eq!(episode.distance.to_bits(), distance.to_bits());
    let (_, readings) = vec.gather();
    for i in 0..3 {
        let e = vec.with_world(i, |w| w.episode().unwrap()).unwrap();
        assert_eq!(readings.goals[2 * i..2 * i + 2], e.goal);
        assert_eq!(readings.goal_distances[i].to_bits(), e.distance.to_bits());
    }
}
