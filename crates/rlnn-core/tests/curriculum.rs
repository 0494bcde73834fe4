//! `task.curriculum = "tiers"`: each epoch trains on a listed suite room of the current tier,
//! easy first, and the run moves up a tier when the success rate over the last
//! `task.tiers.window` ended episodes reaches `task.tiers.threshold`; bit-identically twice and
//! across a resume, with a `tier` column in `metrics.csv`.

use crate::common::{
    assert_twice_and_resumed_equal, fresh_dir, train_into, train_twice_and_interrupted,
};
use rlnn_core::experiment::{
    CurriculumState, ExperimentConfig, RunOptions, Silent, TierRooms, Trainer, ValidConfig, files,
    load_run, resume, train,
};
use rlnn_core::task::{Curriculum, TaskConfig, TaskKind, TiersConfig};
use rlnn_core::world::{Tier, nav_index};

/// Two listed rooms of each tier (`rlnn maps --suite nav`), hard ones first: list order is no
/// tier order.
const ROOMS: [&str; 6] = [
    "nav-004", "nav-031", "nav-001", "nav-006", "nav-000", "nav-003",
];

fn tier_of(name: &str) -> Tier {
    nav_index()
        .unwrap()
        .into_iter()
        .find(|e| e.name == name)
        .unwrap()
        .difficulty
        .tier
}

fn curriculum_run(seed: u64, rooms: &[&str], tiers: TiersConfig) -> ExperimentConfig {
    let mut config = ExperimentConfig {
        seed,
        epochs: 6,
        steps_per_epoch: 120,
        checkpoint_every: 2,
        epoch_maps: rooms.iter().map(|r| r.to_string()).collect(),
        task: TaskConfig {
            kind: TaskKind::Goal,
            // Short episodes, so that every epoch ends several (timeouts, if nothing else).
            max_steps: 30,
            curriculum: Curriculum::Tiers,
            tiers,
            ..TaskConfig::default()
        },
        ..ExperimentConfig::default()
    };
    config.task.goal.sample = true;
    config.task.start.sample = true;
    config.rlnn.network.inputs = 0; // the observation's length, with the goal's entries
    config
}

/// A tiers curriculum that moves up after every epoch in which an episode ended.
fn eager() -> TiersConfig {
    TiersConfig {
        window: 1,
        threshold: 0.0,
    }
}

fn rooms_of(rooms: &[&str]) -> TierRooms {
    TierRooms::of(&curriculum_run(0, rooms, eager())).unwrap()
}

fn tempdir(name: &str) -> std::path::PathBuf {
    fresh_dir("rlnn-curriculum", name)
}

#[test]
fn the_listed_rooms_group_by_their_suite_tier_in_list_order() {
    let rooms = rooms_of(&ROOMS);
    assert_eq!(rooms.of_tier(Tier::Easy), ["nav-000", "nav-003"]);
    assert_eq!(rooms.of_tier(Tier::Medium), ["nav-001", "nav-006"]);
    assert_eq!(rooms.of_tier(Tier::Hard), ["nav-004", "nav-031"]);
    for tier in Tier::ALL {
        assert!(rooms.of_tier(tier).iter().all(|r| tier_of(r) == tier));
    }
    assert_eq!(rooms.first(), Some(Tier::Easy));
    assert_eq!(rooms.after(Tier::Easy), Some(Tier::Medium));
    assert_eq!(rooms.after(Tier::Hard), None);
}

#[test]
fn the_tier_moves_up_exactly_when_the_full_window_reaches_the_threshold() {
    let rooms = rooms_of(&ROOMS);
    let tiers = TiersConfig {
        window: 4,
        threshold: 0.75,
    };
    let mut c = CurriculumState::new(&rooms).unwrap();
    assert_eq!(c.tier, Tier::Easy);
    // Three successes of three: the window is not full yet, so no rate and no move.
    c.end_epoch(&[true, true, true], &tiers, &rooms);
    assert_eq!((c.tier, c.success_rate(4)), (Tier::Easy, None));
    // A failure fills the window at 3 of 4 = 0.75: exactly the threshold moves up.
    c.end_epoch(&[false], &tiers, &rooms);
    assert_eq!(c.tier, Tier::Medium);
    assert!(c.window.is_empty(), "the new tier's window starts empty");
    assert_eq!(c.epoch_tiers, [Tier::Easy, Tier::Easy]);
    // 2 of 4 stays; the window slides (the oldest outcomes drop out) to 3 of 4 and moves.
    c.end_epoch(&[false, false, true, true], &tiers, &rooms);
    assert_eq!((c.tier, c.success_rate(4)), (Tier::Medium, Some(0.5)));
    c.end_epoch(&[true], &tiers, &rooms);
    assert_eq!(c.tier, Tier::Hard);
    // The last tier stays, whatever the rate.
    c.end_epoch(&[true; 6], &tiers, &rooms);
    assert_eq!(c.tier, Tier::Hard);
    assert_eq!(c.window.len(), 4, "the window keeps its last 4");
    assert_eq!(
        c.epoch_tiers,
        [
            Tier::Easy,
            Tier::Easy,
            Tier::Medium,
            Tier::Medium,
            Tier::Hard
        ]
    );
}

#[test]
fn sixty_of_a_hundred_episodes_reach_the_default_threshold_and_fifty_nine_do_not() {
    let rooms = rooms_of(&ROOMS);
    let tiers = TiersConfig::default();
    assert_eq!((tiers.window, tiers.threshold), (100, 0.6));
    let outcomes = |successes: usize| -> Vec<bool> { (0..100).map(|i| i < successes).collect() };
    let mut c = CurriculumState::new(&rooms).unwrap();
    c.end_epoch(&outcomes(59), &tiers, &rooms);
    assert_eq!(c.tier, Tier::Easy);
    let mut c = CurriculumState::new(&rooms).unwrap();
    c.end_epoch(&outcomes(60), &tiers, &rooms);
    assert_eq!(c.tier, Tier::Medium);
}

#[test]
fn a_tier_with_no_listed_room_is_skipped() {
    let rooms = rooms_of(&["nav-004", "nav-000"]); // hard and easy, no medium
    assert!(rooms.of_tier(Tier::Medium).is_empty());
    assert_eq!(rooms.after(Tier::Easy), Some(Tier::Hard));
    let mut c = CurriculumState::new(&rooms).unwrap();
    c.end_epoch(&[true], &eager(), &rooms);
    assert_eq!(c.tier, Tier::Hard);
    // A run of medium rooms alone starts on medium.
    let medium = rooms_of(&["nav-006"]);
    assert_eq!(CurriculumState::new(&medium).unwrap().tier, Tier::Medium);
    let config = ValidConfig::new(curriculum_run(1, &["nav-006", "nav-001"], eager())).unwrap();
    assert_eq!(tier_of(&config.load_map().unwrap().name), Tier::Medium);
}

#[test]
fn every_epoch_trains_on_a_listed_room_of_its_tier_and_the_run_climbs() {
    let config = ValidConfig::new(curriculum_run(2, &ROOMS, eager())).unwrap();
    let map = config.load_map().unwrap();
    assert_eq!(tier_of(&map.name), Tier::Easy, "epoch 1 trains on easy");
    let mut trainer = Trainer::new(&config, &map).unwrap();
    let mut seen = Vec::new();
    while !trainer.is_done() {
        let tier = trainer.curriculum().unwrap().tier;
        trainer.run_epoch().unwrap();
        let room = trainer.map().name.clone();
        assert!(ROOMS.contains(&room.as_str()), "{room}");
        assert_eq!(tier_of(&room), tier, "{room}");
        assert_eq!(
            trainer.curriculum().unwrap().epoch_tiers.last(),
            Some(&tier)
        );
        seen.push((tier, room));
    }
    // Every epoch ended an episode, so the eager curriculum climbed a tier each epoch.
    let tiers: Vec<Tier> = seen.iter().map(|(t, _)| *t).collect();
    assert_eq!(
        tiers,
        [
            Tier::Easy,
            Tier::Medium,
            Tier::Hard,
            Tier::Hard,
            Tier::Hard,
            Tier::Hard
        ],
        "{seen:?}"
    );
    // Each hard epoch drew among both hard rooms from the map stream, as the uniform draw does.
    for (epoch, (tier, room)) in seen.iter().enumerate() {
        let among = TierRooms::of(&config).unwrap();
        assert_eq!(
            config.epoch_room_among(epoch + 1, among.of_tier(*tier)),
            room
        );
    }
}

#[test]
fn a_threshold_no_window_reaches_keeps_the_run_on_easy_rooms() {
    let tiers = TiersConfig {
        window: 1000,
        threshold: 0.6,
    };
    let output = train(
        &ValidConfig::new(curriculum_run(4, &ROOMS, tiers)).unwrap(),
        &RunOptions::default(),
        &mut Silent,
    )
    .unwrap();
    assert_eq!(output.tiers, [Tier::Easy; 6]);
    assert!(output.goals.iter().all(|g| g.episodes > 0));
}

#[test]
fn a_curriculum_run_is_bit_identical_twice_and_resumes_bit_identically() {
    let tiers = TiersConfig {
        window: 3,
        threshold: 0.0,
    };
    let config = curriculum_run(3, &ROOMS, tiers);
    let (a, b, parts) = (tempdir("a"), tempdir("b"), tempdir("parts"));
    train_twice_and_interrupted(&config, (&a, &b, &parts), 3);
    // The interrupted run's checkpoint is of the new format, with the curriculum in it.
    let checkpoint = std::fs::read(parts.join(files::CHECKPOINT)).unwrap();
    assert_eq!(checkpoint[8..12], 10u32.to_le_bytes());
    resume(&parts, &mut Silent).unwrap();
    assert_twice_and_resumed_equal(&a, &b, &parts);
    let config_text = std::fs::read_to_string(a.join(files::CONFIG)).unwrap();
    assert!(
        config_text.contains("curriculum = \"tiers\"") && config_text.contains("[task.tiers]"),
        "{config_text}"
    );
    // metrics.csv ends in the tier column, and reads back.
    let metrics = std::fs::read_to_string(a.join(files::METRICS)).unwrap();
    let header = metrics.lines().next().unwrap();
    assert!(header.ends_with(",spl,tier"), "{header}");
    let run = load_run(&a).unwrap();
    assert_eq!(run.tiers.len(), 6);
    assert_eq!(run.tiers[0], Tier::Easy);
    assert!(
        run.tiers.windows(2).all(|w| w[0] <= w[1]),
        "{:?}",
        run.tiers
    );
    assert!(run.tiers.contains(&Tier::Hard), "{:?}", run.tiers);
    for (line, tier) in metrics.lines().skip(1).zip(&run.tiers) {
        assert!(line.ends_with(&format!(",{}", tier.name())), "{line}");
    }
}

#[test]
fn a_goal_run_without_a_curriculum_writes_no_curriculum_key_and_no_tier_column() {
    let mut config = curriculum_run(3, &ROOMS, TiersConfig::default());
    config.task.curriculum = Curriculum::None;
    config.epochs = 2;
    let dir = tempdir("none");
    train_into(&config, &dir).unwrap();
    let text = std::fs::read_to_string(dir.join(files::CONFIG)).unwrap();
    assert!(
        !text.contains("curriculum") && !text.contains("tiers"),
        "{text}"
    );
    let metrics = std::fs::read_to_string(dir.join(files::METRICS)).unwrap();
    assert!(
        metrics.lines().next().unwrap().ends_with(",spl"),
        "{metrics}"
    );
    let checkpoint = std::fs::read(dir.join(files::CHECKPOINT)).unwrap();
    assert_eq!(checkpoint[8..12], 8u32.to_le_bytes(), "format 8, as before");
    assert!(load_run(&dir).unwrap().tiers.is_empty());
}

#[test]
fn a_curriculum_checkpoint_is_refused_by_a_config_without_one() {
    let config = ValidConfig::new(curriculum_run(3, &ROOMS, eager())).unwrap();
    let map = config.load_map().unwrap();
    let mut trainer = Trainer::new(&config, &map).unwrap();
    trainer.run_epoch().unwrap();
    let state = trainer.into_state();
    let mut plain = config.into_inner();
    plain.task.curriculum = Curriculum::None;
    let plain = ValidConfig::new(plain).unwrap();
    let err = Trainer::from_state(&plain, &map, state).err().unwrap();
    let text = err.to_string();
    assert!(
        text.contains("task.curriculum") && text.contains("with a curriculum"),
        "{text}"
    );
}

#[test]
fn the_curriculum_refuses_what_cannot_train_in_one_line_naming_the_key() {
    let refused = |config: ExperimentConfig, key: &str, needle: &str| {
        let err = ValidConfig::new(config).unwrap_err();
        let text = err.to_string();
        assert!(text.contains(key) && text.contains(needle), "{text}");
        assert_eq!(text.lines().count(), 1, "{text}");
    };
    let mut not_suite = curriculum_run(1, &ROOMS, eager());
    not_suite.epoch_maps.push("paper".into());
    refused(
        not_suite,
        "epoch_maps",
        "`paper`, which is no suite room (rlnn maps --suite nav)",
    );
    let mut wander = curriculum_run(1, &ROOMS, eager());
    wander.task.kind = TaskKind::Wander;
    wander.rlnn.network.inputs = 0;
    refused(wander, "task.curriculum", "task.kind is \"wander\"");
    let mut empty = curriculum_run(1, &ROOMS, eager());
    empty.epoch_maps.clear();
    refused(empty, "task.curriculum", "epoch_maps is empty");
    let mut zero = curriculum_run(1, &ROOMS, eager());
    zero.task.tiers.window = 0;
    refused(zero, "task.tiers.window", "at least 1");
    for bad in [1.5, -0.1, f32::NAN] {
        let mut over = curriculum_run(1, &ROOMS, eager());
        over.task.tiers.threshold = bad;
        refused(over, "task.tiers.threshold", "in [0, 1]");
    }
    let text = "epoch_maps = [\"nav-000\"]\n[task]\nkind = \"goal\"\ncurriculum = \"rooms\"\n";
    let err = ExperimentConfig::parse_toml(text, "bad.toml").unwrap_err();
    assert!(err.to_string().contains("curriculum"), "{err}");
}
