//! Greedy evaluation by episodes (`evaluate_episodes`): each episode is its seed's alone (the
//! same record whatever comes before it), ends as the goal task ends it, and adds up to the
//! summary a goal run's metrics count; a wander task and an empty plan are refused.

use rlnn_core::env::{CollisionResponse, EnvConfig};
use rlnn_core::experiment::{
    ExperimentConfig, Learner, ValidConfig, evaluate_episodes, summarize_episodes,
};
use rlnn_core::task::{EpisodeEnd, TaskConfig, TaskKind};
use rlnn_core::world::Map;
use rlnn_core::{Error, Real};

/// A goal config with sampled starts and goals (the navigation experiment's kind of plan), and
/// an untrained network of the right size.
fn setup() -> (ValidConfig, Learner, Map) {
    let mut config = ExperimentConfig::default();
    config.task.kind = TaskKind::Goal;
    config.task.goal.sample = true;
    config.task.start.sample = true;
    config.task.max_steps = 80;
    config.env.on_collision = CollisionResponse::EndEpisode;
    config.env.sensors.noise_std = 0.02;
    config.rlnn.network.inputs = 11;
    let config = ValidConfig::new(config).unwrap();
    let learner = Learner::new(&config, 5).unwrap();
    let (map, _) = Map::resolve_starting_at("nav-002", None).unwrap();
    (config, learner, map)
}

fn run(seeds: &[u64]) -> Vec<rlnn_core::experiment::EpisodeRecord> {
    let (config, learner, map) = setup();
    evaluate_episodes(&learner, &map, &config.env, &config.task, seeds).unwrap()
}

#[test]
fn each_episode_is_its_seeds_alone_whatever_runs_before_it() {
    let all = run(&[10, 11, 12, 13]);
    assert_eq!(all.len(), 4);
    for (k, record) in all.iter().enumerate() {
        assert_eq!(record.seed, 10 + k as u64);
        assert_eq!(&run(&[record.seed])[0], record, "seed {}", record.seed);
    }
    // Different seeds draw different episodes.
    assert_ne!(all[0].episode.goal, all[1].episode.goal);
    assert_eq!(run(&[13, 10]), vec![all[3].clone(), all[0].clone()]);
}

#[test]
fn an_episode_ends_as_the_goal_task_ends_it_and_scores_spl_only_on_success() {
    let (config, _, _) = setup();
    let records = run(&(0..12).collect::<Vec<_>>());
    for r in &records {
        let e = &r.episode;
        match r.outcome {
            EpisodeEnd::Reached => {
                assert!(e.distance <= config.task.goal.radius, "{r:?}");
                assert!(
                    r.spl > 0.0 && r.spl <= 1.0 && r.spl == e.spl_if_reached(),
                    "{r:?}"
                );
            }
            EpisodeEnd::TimedOut => {
                assert_eq!(e.steps as usize, config.task.max_steps, "{r:?}");
                assert_eq!(r.spl, 0.0);
            }
            EpisodeEnd::Collided => {
                assert!((e.steps as usize) < config.task.max_steps, "{r:?}");
                assert_eq!(r.spl, 0.0);
            }
        }
        assert!(e.shortest > 0.0 && e.travelled >= 0.0, "{r:?}");
    }
    // An untrained network seldom reaches a goal in 80 steps: the plan shows more than one end.
    let ends: std::collections::BTreeSet<_> =
        records.iter().map(|r| format!("{:?}", r.outcome)).collect();
    assert!(ends.len() >= 2, "{ends:?}");
}

#[test]
fn the_summary_counts_the_records_as_a_goal_runs_metrics_count_an_epoch() {
    let records = run(&(0..12).collect::<Vec<_>>());
    let s = summarize_episodes(&records);
    let count = |end: EpisodeEnd| records.iter().filter(|r| r.outcome == end).count() as u32;
    assert_eq!(s.episodes, 12);
    assert_eq!(s.successes, count(EpisodeEnd::Reached));
    assert_eq!(s.timeouts, count(EpisodeEnd::TimedOut));
    assert_eq!(s.collision_ends, count(EpisodeEnd::Collided));
    let spl: f64 = records.iter().map(|r| f64::from(r.spl)).sum::<f64>() / 12.0;
    assert!((f64::from(s.spl) - spl).abs() < 1e-6, "{} vs {spl}", s.spl);
    assert_eq!(s.success_rate, s.successes as Real / 12.0);
}

#[test]
fn episodes_need_a_goal_task_and_at_least_one_seed() {
    let (config, learner, map) = setup();
    let wander = TaskConfig::default();
    let err = evaluate_episodes(&learner, &map, &config.env, &wander, &[0]).unwrap_err();
    assert!(
        matches!(&err, Error::InvalidArgument(m) if m.contains("goal task")),
        "{err}"
    );
    let err = evaluate_episodes(&learner, &map, &config.env, &config.task, &[]).unwrap_err();
    assert!(
        matches!(&err, Error::InvalidArgument(m) if m.contains("episodes")),
        "{err}"
    );
    let one = EnvConfig {
        robots: 1,
        ..config.env.clone()
    };
    assert!(evaluate_episodes(&learner, &map, &one, &config.task, &[0]).is_ok());
}
