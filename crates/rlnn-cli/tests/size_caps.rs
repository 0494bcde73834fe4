//! Sizes are capped before they are allocated (issue 31, items 5 and 6): a request for more
//! seeds, trials, robots or coverage cells than the core's caps is one line and exit 2 under a
//! 2 GB address-space limit, where the list, grid or world it asks for would not fit.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::{BIN, assert_usage_error, tempdir, write_in};
use rlnn_core::experiment::{CoverageGrid, MAX_SEEDS, MAX_TRIALS};
use rlnn_core::swarm::MAX_ROBOTS;

/// `rlnn ARGS...` with at most 2 GB of address space: a refusal must come before any large
/// allocation, which under the limit fails (an abort) instead of swapping.
fn rlnn_capped(args: &[&str]) -> Output {
    Command::new("prlimit")
        .arg("--as=2000000000")
        .arg("--")
        .arg(BIN)
        .args(args)
        .output()
        .expect("prlimit runs")
}

fn sweep_capped(dir: &Path, spec: &str) -> (Output, PathBuf) {
    let spec = write_in(dir, "spec.toml", spec);
    let out = dir.join("out");
    let output = rlnn_capped(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    (output, out)
}

/// A map of `side` x `side` m, open, with `starts` starts on a grid 2 m apart.
fn map_with_starts(dir: &Path, side: u32, starts: usize) -> PathBuf {
    let per_row = (side / 2) as usize;
    let mut text = format!(
        "name = \"crowd\"\n[arena]\nwidth = {side}.0\nheight = {side}.0\n[start]\nx = 1.0\ny = 1.0\ntheta = 0.0\n"
    );
    for k in 0..starts {
        let (c, r) = (k % per_row, k / per_row);
        text.push_str(&format!(
            "[[starts]]\nx = {}.0\ny = {}.0\ntheta = 0.0\n",
            1 + 2 * c,
            1 + 2 * r
        ));
    }
    write_in(dir, "crowd.toml", &text)
}

#[test]
fn a_sweep_of_a_hundred_billion_seeds_is_refused_naming_the_count_and_the_cap() {
    let dir = tempdir("caps", "seeds-1e11");
    let (out, folder) = sweep_capped(&dir, "seeds = 100000000000\n");
    assert_usage_error(&out, &["seeds", "100000000000", &MAX_SEEDS.to_string()]);
    assert!(!folder.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_of_u64_max_seeds_is_refused_not_a_capacity_overflow_panic() {
    let dir = tempdir("caps", "seeds-max");
    let (out, folder) = sweep_capped(&dir, "seeds = 18446744073709551615\n");
    assert_usage_error(
        &out,
        &["seeds", "18446744073709551615", &MAX_SEEDS.to_string()],
    );
    assert!(!folder.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_grid_past_the_trial_cap_is_refused_before_it_is_expanded() {
    let dir = tempdir("caps", "trials");
    // 10,000 seeds (the cap) x 2 learners x 10 values: 200,000 trials.
    let (out, folder) = sweep_capped(
        &dir,
        &format!(
            "seeds = {MAX_SEEDS}\nalgos = [\"rlnn\", \"tabular\"]\n[params]\n\"rlnn.gamma\" = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95]\n"
        ),
    );
    assert_usage_error(&out, &["params", "200000 trials", &MAX_TRIALS.to_string()]);
    assert!(!folder.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_of_a_hundred_billion_seeds_is_refused_naming_the_flag_and_the_cap() {
    let dir = tempdir("caps", "compare");
    let out = rlnn_capped(&[
        "compare",
        "--seeds",
        "100000000000",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_usage_error(&out, &["--seeds", "100000000000", &MAX_SEEDS.to_string()]);
    assert!(!dir.exists());
}

#[test]
fn ten_thousand_robots_in_a_200_m_arena_are_refused_naming_the_count_and_the_cap() {
    refused_robots(
        "robots",
        200,
        10_000,
        &["env.robots", "10000", &MAX_ROBOTS.to_string()],
    );
}

/// `robots` robots in a `side` m arena of as many starts, under the memory cap: refused in one
/// line holding each of `expected`, and no run folder made.
fn refused_robots(name: &str, side: u32, robots: usize, expected: &[&str]) {
    let dir = tempdir("caps", name);
    let map = map_with_starts(&dir, side, robots);
    let out = dir.join("run");
    let output = rlnn_capped(&[
        "train",
        "--map",
        map.to_str().unwrap(),
        "--robots",
        &robots.to_string(),
        "--epochs",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_usage_error(&output, expected);
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_hundred_robots_in_a_1000_m_arena_are_refused_for_their_coverage_grids() {
    // The default cell (0.25 m for the paper robot) keeps each grid under its own cap: the
    // robots' grids together are what does not fit.
    let cap = CoverageGrid::MAX_CELLS_ALL_ROBOTS.to_string();
    refused_robots(
        "coverage",
        1000,
        100,
        &["env.robots", "100 robots", "4000 x 4000", &cap],
    );
}
