//! Sizes are capped before they are allocated (issue 31, items 5 and 6): each cap refuses the
//! request from its own numbers, in one line naming the key, the value and the cap, and lets
//! the largest request under it through.

use rlnn_core::Error;
use rlnn_core::env::EnvConfig;
use rlnn_core::experiment::{
    Algo, CoverageGrid, ExperimentConfig, MAX_SEEDS, MAX_TRIALS, SweepSpec, Trainer, ValidConfig,
    compare_seeds, compare_trials,
};
use rlnn_core::swarm::{MAX_ROBOTS, Swarm};
use rlnn_core::world::Map;

fn spec_error(text: &str) -> String {
    let err = SweepSpec::from_toml_str(text, "caps.toml", None).expect_err("must be refused");
    assert!(matches!(err, Error::InvalidSweep { .. }), "{err:?}");
    let message = err.to_string();
    assert_eq!(message.lines().count(), 1, "{message}");
    message
}

/// An open `side` x `side` m map with `starts` starts 2 m apart.
fn crowd(side: u32, starts: usize) -> Map {
    let per_row = (side / 2) as usize;
    let mut text = format!("name = \"crowd\"\n[arena]\nwidth = {side}.0\nheight = {side}.0\n");
    for k in 0..starts {
        let (c, r) = (k % per_row, k / per_row);
        text += &format!(
            "[[starts]]\nx = {}.0\ny = {}.0\ntheta = 0.0\n",
            1 + 2 * c,
            1 + 2 * r
        );
    }
    Map::from_toml_str(&text, "crowd").expect("the crowd map parses")
}

#[test]
fn a_seed_count_past_the_cap_is_refused_before_its_list_is_built() {
    for count in ["100000000000", "18446744073709551615"] {
        let message = spec_error(&format!("seeds = {count}\n"));
        for needle in ["seeds", count, &MAX_SEEDS.to_string()] {
            assert!(message.contains(needle), "`{needle}` missing: {message}");
        }
    }
}

#[test]
fn a_seed_count_at_the_cap_expands_to_that_many_trials() {
    let spec = SweepSpec::from_toml_str(&format!("seeds = {MAX_SEEDS}\n"), "caps.toml", None)
        .expect("the cap itself is allowed");
    assert_eq!(spec.seeds.len() as u64, MAX_SEEDS);
    assert_eq!(spec.trial_count() as u64, MAX_SEEDS);
}

#[test]
fn a_trial_count_that_overflows_is_refused_as_over_the_cap() {
    // 2^63 - 1 draws times 2 learners times 3 seeds does not fit a usize: checked, not wrapped
    // to a small count.
    let message = spec_error(
        "samples = 9223372036854775807\nalgos = [\"rlnn\", \"tabular\"]\nseeds = 3\n\
         [params]\n\"rlnn.gamma\" = { uniform = [0.5, 0.9] }\n",
    );
    for needle in ["params", "more than 2^64", &MAX_TRIALS.to_string()] {
        assert!(message.contains(needle), "`{needle}` missing: {message}");
    }
}

#[test]
fn compare_seeds_past_the_cap_are_refused_by_count_and_by_list() {
    let err = compare_seeds("--seeds", 100_000_000_000)
        .unwrap_err()
        .to_string();
    for needle in ["--seeds", "100000000000", &MAX_SEEDS.to_string()] {
        assert!(err.contains(needle), "`{needle}` missing: {err}");
    }
    assert_eq!(compare_seeds("seeds", 3).unwrap(), vec![0, 1, 2]);
    let seeds: Vec<u64> = (0..=MAX_SEEDS).collect();
    let err = compare_trials(&ExperimentConfig::default(), &Algo::ALL, &seeds)
        .unwrap_err()
        .to_string();
    assert!(err.contains(&MAX_SEEDS.to_string()), "{err}");
}

#[test]
fn robots_past_the_cap_are_refused_by_the_config_and_by_the_swarm() {
    let env = EnvConfig {
        robots: MAX_ROBOTS + 1,
        ..EnvConfig::default()
    };
    let err = env.validate("env").unwrap_err().to_string();
    for needle in [
        "env.robots",
        &(MAX_ROBOTS + 1).to_string(),
        &MAX_ROBOTS.to_string(),
    ] {
        assert!(err.contains(needle), "`{needle}` missing: {err}");
    }
    let map = crowd(200, MAX_ROBOTS + 1);
    let err = Swarm::new(&map, &EnvConfig::default(), MAX_ROBOTS + 1)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("robots") && err.contains(&MAX_ROBOTS.to_string()),
        "{err}"
    );
}

#[test]
fn robots_whose_coverage_grids_together_pass_the_cap_are_refused_before_the_world_is_built() {
    let map = crowd(1000, 100);
    let mut config = ExperimentConfig {
        map: "crowd".into(),
        ..ExperimentConfig::default()
    };
    config.env.robots = 100;
    let config = ValidConfig::new(config).expect("each value is valid on its own");
    let err = Trainer::new(&config, &map)
        .err()
        .expect("refused")
        .to_string();
    for needle in [
        "env.robots",
        "100 robots",
        &CoverageGrid::MAX_CELLS_ALL_ROBOTS.to_string(),
    ] {
        assert!(err.contains(needle), "`{needle}` missing: {err}");
    }
    // 4 robots in the same arena at the same cells fit: 4 x 16,000,000 cells.
    assert!(CoverageGrid::check_robots(1000.0, 1000.0, 0.25, 4).is_ok());
    assert!(CoverageGrid::check_robots(1000.0, 1000.0, 0.25, 5).is_err());
}
