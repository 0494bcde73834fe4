//! Helpers shared by rlnn-core's integration tests (and, through a `#[path]` module, by the
//! CLI's fuzz tests, which count their cases the same way).
// Each test binary compiles this whole module and uses only part of it.
#![allow(dead_code)]

use proptest::test_runner::Config;

/// A proptest config running `RLNN_FUZZ_CASES` cases if set, else `default`; no regression
/// files (a failure prints its minimal case, which becomes a named regression test).
pub fn fuzz_config(default: u32) -> Config {
    let cases = std::env::var("RLNN_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    }
}
