//! Helpers shared by the CLI's integration tests: running the binary, scratch folders, and the
//! one assertion every bad-input test makes.
// Each test binary compiles this whole module and uses only part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

#[path = "../../../rlnn-core/tests/common/mod.rs"]
mod core_common;
#[allow(unused_imports)] // used by fuzz_args.rs only
pub use core_common::fuzz_config;

/// The `rlnn` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_rlnn");

/// A command running the `rlnn` binary.
pub fn rlnn_command() -> Command {
    Command::new(BIN)
}

/// Run `rlnn ARGS...` to the end.
pub fn rlnn(args: &[&str]) -> Output {
    rlnn_command().args(args).output().expect("the binary runs")
}

/// Run `rlnn ARGS...`, assert that it succeeds, and return its stdout as text.
pub fn rlnn_ok(args: &[&str]) -> String {
    let out = rlnn(args);
    assert!(out.status.success(), "rlnn {args:?}: {}", stderr(&out));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A fresh (removed, not created) scratch path `rlnn-<group>-<pid>-<name>` in the temp folder.
pub fn tempdir(group: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rlnn-{group}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A run of 2 short epochs (its trajectories recorded by default) in the fresh folder
/// `rlnn-GROUP-PID-NAME/run`.
pub fn trained_run(group: &str, name: &str) -> PathBuf {
    let run = tempdir(group, name).join("run");
    let out = rlnn(&[
        "train",
        "--epochs",
        "2",
        "--steps-per-epoch",
        "100",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    run
}

/// `rlnn render --model RUN --out OUT` and then `extra`, as arguments.
pub fn render_args<'a>(run: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "render",
        "--model",
        run.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    args
}

/// Writes `text` to `dir/file`, creating `dir` first; returns the file's path.
pub fn write_in(dir: &Path, file: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path
}

/// The process's stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Exit code 2 and exactly one line on stderr mentioning every needle.
pub fn assert_usage_error(out: &Output, needles: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
}

/// Wait for `child` at most `limit`; kill it and return None if it is still running then.
pub fn wait_for(mut child: Child, limit: Duration) -> Option<Output> {
    let started = Instant::now();
    while started.elapsed() < limit {
        if child
            .try_wait()
            .expect("the child can be waited for")
            .is_some()
        {
            return Some(child.wait_with_output().expect("its output can be read"));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}
