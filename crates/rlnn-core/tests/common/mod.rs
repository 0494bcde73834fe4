//! Helpers shared by rlnn-core's integration tests (and, through a `#[path]` module, by the
//! CLI's fuzz tests, which count their cases the same way).
// Each test binary compiles this whole module and uses only part of it.
#![allow(dead_code)]

use std::ops::ControlFlow;

use proptest::test_runner::{Config, RngSeed};
use std::path::{Path, PathBuf};

use rlnn_core::experiment::{
    EpochReport, ExperimentConfig, RunOptions, Silent, ValidConfig, files, train,
};

/// The seed of every fuzz test's case stream unless `RLNN_FUZZ_SEED` says otherwise.
pub const FUZZ_SEED: u64 = 34;

/// A proptest config running `RLNN_FUZZ_CASES` cases if set, else `default`, from the seed
/// `RLNN_FUZZ_SEED` (a number, or `random` for a fresh stream each run; default
/// [`FUZZ_SEED`]), so that CI runs the same cases every time and a fuzzing session can roam;
/// no regression files (a failure prints its minimal case, which becomes a named regression
/// test).
pub fn fuzz_config(default: u32) -> Config {
    let cases = std::env::var("RLNN_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    let rng_seed = match std::env::var("RLNN_FUZZ_SEED").ok().as_deref() {
        Some("random") => RngSeed::Random,
        Some(seed) => RngSeed::Fixed(seed.parse().unwrap_or(FUZZ_SEED)),
        None => RngSeed::Fixed(FUZZ_SEED),
    };
    Config {
        cases,
        failure_persistence: None,
        rng_seed,
        ..Config::default()
    }
}

/// Asserts that `loss` is the squared TD loss `0.5 * td^2` of the TD error `td`, to 1e-6;
/// `what` says which target the error was measured against.
pub fn assert_half_squared(loss: rlnn_core::Real, td: rlnn_core::Real, what: &str) {
    let expected = 0.5 * td * td;
    assert!(
        (loss - expected).abs() < 1e-6,
        "loss {loss}, expected 0.5 * {td}^2 = {expected} ({what})"
    );
}

/// An observer that stops the run after `epoch`, as Ctrl-C would.
pub fn stop_after(epoch: usize) -> impl FnMut(&EpochReport<'_>) -> ControlFlow<()> {
    move |r: &EpochReport<'_>| {
        if r.metrics.epoch == epoch {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// Frames collected in memory, as an animation writer.
#[derive(Default)]
pub struct Frames(pub Vec<Vec<u8>>);

impl rlnn_core::render::AnimationWriter for Frames {
    fn add_frame(&mut self, rgb: &[u8]) -> rlnn_core::Result<()> {
        self.0.push(rgb.to_vec());
        Ok(())
    }
    fn frames(&self) -> usize {
        self.0.len()
    }
    fn finish(self: Box<Self>) -> rlnn_core::Result<()> {
        Ok(())
    }
}

/// An empty folder for test `name`, under the temp dir: `prefix`, the process and `name`.
pub fn fresh_dir(prefix: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Train `config` into the run folder `dir`, silently.
pub fn train_into(config: &ExperimentConfig, dir: &Path) -> rlnn_core::Result<()> {
    let options = RunOptions {
        out: Some(dir.to_path_buf()),
        ..RunOptions::default()
    };
    train(&ValidConfig::new(config.clone())?, &options, &mut Silent).map(|_| ())
}

/// Assert that each of the files `names` holds the same, non-empty bytes in the run folders `a`
/// and `b` (a run straight through and the same run stopped and resumed).
pub fn assert_same_run_files(a: &Path, b: &Path, names: &[&str]) {
    for name in names {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(!x.is_empty() && x == y, "{name} differs after the resume");
    }
}

/// Train `config` into `whole` straight through, and into `parts` stopped after epoch 2 and
/// resumed: the two folders of a resume test.
pub fn train_whole_and_resumed(config: &ValidConfig, whole: &Path, parts: &Path) {
    let into = |dir: &Path| RunOptions {
        out: Some(dir.to_path_buf()),
        ..RunOptions::default()
    };
    train(config, &into(whole), &mut Silent).unwrap();
    let err = train(config, &into(parts), &mut stop_after(2)).unwrap_err();
    assert!(
        err.to_string().contains("interrupted after epoch 2"),
        "{err}"
    );
    rlnn_core::experiment::resume(parts, &mut Silent).unwrap();
}

/// Assert that the run folders `a` and `b` (one config run twice) and `resumed` (the same run
/// stopped and resumed) hold the same metrics, model, trajectories and config.
pub fn assert_twice_and_resumed_equal(a: &Path, b: &Path, resumed: &Path) {
    for file in [
        files::METRICS,
        files::MODEL,
        files::TRAJECTORIES,
        files::CONFIG,
    ] {
        let want = std::fs::read(a.join(file)).unwrap();
        assert_eq!(want, std::fs::read(b.join(file)).unwrap(), "twice: {file}");
        assert_eq!(
            want,
            std::fs::read(resumed.join(file)).unwrap(),
            "resumed: {file}"
        );
    }
}

/// Train `config` into `a` and `b`, and into `parts` stopped after epoch `stop` (checked to be
/// interrupted there): the folders of a twice-and-resumed test, before its resume.
pub fn train_twice_and_interrupted(
    config: &ExperimentConfig,
    (a, b, parts): (&Path, &Path, &Path),
    stop: usize,
) {
    train_into(config, a).unwrap();
    train_into(config, b).unwrap();
    let options = RunOptions {
        out: Some(parts.to_path_buf()),
        ..RunOptions::default()
    };
    let err = train(
        &ValidConfig::new(config.clone()).unwrap(),
        &options,
        &mut stop_after(stop),
    )
    .unwrap_err();
    assert!(
        matches!(err, rlnn_core::Error::Interrupted { epoch } if epoch == stop),
        "{err}"
    );
}
