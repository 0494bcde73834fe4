//! Runs trained today give the bytes an earlier build wrote: `fixtures/golden/*` (see its
//! README for the commit and command). The other pair tests run the same code on both sides
//! (CLI against Python, resume against uninterrupted, Ray against local), so only these see a
//! change of any stream (exploration, replay sampling, sensor noise, movers) or of the physics.

use std::path::{Path, PathBuf};

use rlnn_core::experiment::{ExperimentConfig, RunOptions, Silent, files, train};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/golden")
        .join(name)
}

/// Where two files first differ, for the failure message: the line of a text file, else the
/// byte offset.
fn first_difference(want: &[u8], got: &[u8]) -> String {
    if let (Ok(want), Ok(got)) = (std::str::from_utf8(want), std::str::from_utf8(got)) {
        let (w, g): (Vec<_>, Vec<_>) = (want.lines().collect(), got.lines().collect());
        for i in 0..w.len().max(g.len()) {
            if w.get(i) != g.get(i) {
                return format!(
                    "line {}: wrote {:?}, fixture has {:?}",
                    i + 1,
                    g.get(i),
                    w.get(i)
                );
            }
        }
    }
    let at = want.iter().zip(got).take_while(|(a, b)| a == b).count();
    format!(
        "byte {at} of {} (fixture) and {} (this build)",
        want.len(),
        got.len()
    )
}

/// Train `fixtures/golden/<name>/config.toml` into a fresh folder and compare each of
/// `compared` with the fixture's copy, byte for byte.
fn trains_to_the_fixture(name: &str, compared: &[&str]) {
    let golden = fixture(name);
    let config = ExperimentConfig::load(golden.join(files::CONFIG)).unwrap();
    let out = std::env::temp_dir().join(format!("rlnn-golden-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let options = RunOptions {
        out: Some(out.clone()),
        overwrite: false,
        ..RunOptions::default()
    };
    train(&config, &options, &mut Silent).unwrap();
    let mut differ = Vec::new();
    for file in compared {
        let want = std::fs::read(golden.join(file)).unwrap();
        let got = std::fs::read(out.join(file)).unwrap();
        if want != got {
            differ.push(format!("{file}: {}", first_difference(&want, &got)));
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        differ.is_empty(),
        "{name} no longer trains to its golden run:\n{}",
        differ.join("\n")
    );
}

const RUN_FILES: [&str; 3] = [files::METRICS, files::MODEL, files::TRAJECTORIES];

#[test]
fn the_paper_rlnn_run_writes_the_golden_metrics_model_and_trajectories() {
    trains_to_the_fixture("paper_rlnn", &RUN_FILES);
}

#[test]
fn the_paper_tabular_run_writes_the_golden_metrics_model_and_trajectories() {
    trains_to_the_fixture("paper_tabular", &RUN_FILES);
}

#[test]
fn a_four_robot_swarm_run_writes_the_golden_metrics_model_trajectories_and_robot_rows() {
    let mut compared = RUN_FILES.to_vec();
    compared.push(files::ROBOTS);
    trains_to_the_fixture("swarm_4_robots", &compared);
}

#[test]
fn a_warehouse_run_among_movers_writes_the_golden_metrics_model_and_trajectories() {
    trains_to_the_fixture("warehouse", &RUN_FILES);
}

#[test]
fn a_goal_run_over_suite_rooms_without_a_curriculum_writes_the_golden_metrics_model_and_trajectories()
 {
    trains_to_the_fixture("goal_rooms", &RUN_FILES);
}

const GOLDEN: [&str; 5] = [
    "paper_rlnn",
    "paper_tabular",
    "swarm_4_robots",
    "warehouse",
    "goal_rooms",
];

#[test]
fn every_golden_run_writes_back_the_config_toml_it_was_given_byte_for_byte() {
    // Each fixture's config.toml is the resolved config an earlier build wrote: a key added
    // since (the LiDAR's, `kind`; the curriculum's) must not appear in a run that leaves it at
    // its default.
    for name in GOLDEN {
        let text = std::fs::read_to_string(fixture(name).join(files::CONFIG)).unwrap();
        let config = ExperimentConfig::load(fixture(name).join(files::CONFIG)).unwrap();
        let written = config.to_toml_string();
        assert!(
            written == text,
            "{name}: {}",
            first_difference(text.as_bytes(), written.as_bytes())
        );
    }
}

#[test]
fn every_golden_run_records_whole_epochs_of_trajectory() {
    // A fixture whose trajectories.csv held only a header would fix nothing of the motion.
    for name in GOLDEN {
        let text = std::fs::read_to_string(fixture(name).join(files::TRAJECTORIES)).unwrap();
        let full = text.lines().filter(|l| l.contains(",full,")).count();
        let config = ExperimentConfig::load(fixture(name).join(files::CONFIG)).unwrap();
        assert!(
            full > 2 * config.steps_per_epoch,
            "{name}: {full} rows of full epochs"
        );
    }
}
