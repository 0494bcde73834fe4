//! `rlnn train` killed with SIGKILL at several moments, then `rlnn train --resume DIR`: the
//! run ends bit-identical to one never interrupted, no checkpoint is ever left half-written,
//! and a run killed before its first checkpoint refuses to resume with one line.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use rlnn_core::experiment::{files, load_checkpoint};

/// A run long enough (40 epochs of 200 steps) that a kill after its first checkpoint (epoch 2)
/// lands mid-run.
pub(crate) const TRAIN: &[&str] = &[
    "train",
    "--epochs",
    "40",
    "--steps-per-epoch",
    "200",
    "--checkpoint-every",
    "2",
    "--seed",
    "3",
    "--quiet",
];

use crate::common;

use common::rlnn_command;

fn tempdir(name: &str) -> PathBuf {
    common::tempdir("kill", name)
}

fn train(out: &Path) -> Command {
    let mut cmd = rlnn_command();
    cmd.args(TRAIN).arg("--out").arg(out);
    cmd
}

fn run(mut cmd: Command) -> Output {
    cmd.output().expect("the binary runs")
}

fn resume(dir: &Path) -> Output {
    let mut cmd = rlnn_command();
    cmd.args(["train", "--quiet", "--resume"]).arg(dir);
    run(cmd)
}

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(name).display()))
}

/// Files a run folder may hold after a kill: the run's files and `write_atomic`'s temp files.
fn assert_only_known_files(dir: &Path) {
    let known = [
        files::CONFIG,
        files::METRICS,
        files::TIMING,
        files::TRAJECTORIES,
        files::MODEL,
        files::CHECKPOINT,
        files::SUMMARY,
    ];
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        // `.NAME.tmp-PID-N`, the temp file of an interrupted write.
        let temp = name.starts_with('.')
            && name
                .split_once(".tmp-")
                .is_some_and(|(file, _)| known.contains(&&file[1..]));
        assert!(
            known.contains(&name.as_str()) || temp,
            "unexpected file {name}"
        );
    }
}

/// Kill `child` once `ready` holds (or at once), and reap it.
fn kill_when(mut child: Child, ready: impl Fn() -> bool, delay: Duration) {
    let started = Instant::now();
    while !ready() && started.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_micros(200));
    }
    std::thread::sleep(delay);
    child.kill().expect("SIGKILL");
    child.wait().unwrap();
}

#[test]
fn killed_runs_resume_bit_identically() {
    let reference = tempdir("reference");
    let out = run(train(&reference));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (metrics, model) = (
        read(&reference, files::METRICS),
        read(&reference, files::MODEL),
    );

    // Kill points: once the first checkpoint exists, and 1, 10, 25 and 60 ms after it, which
    // lands in epochs and in checkpoint writes (a checkpoint of this run takes milliseconds).
    let mut resumed = 0;
    for (i, delay_ms) in [0u64, 1, 10, 25, 60].into_iter().enumerate() {
        let dir = tempdir(&format!("killed-{i}"));
        let child = train(&dir)
            .stderr(Stdio::null())
            .spawn()
            .expect("the binary starts");
        let checkpoint = dir.join(files::CHECKPOINT);
        kill_when(
            child,
            || checkpoint.exists(),
            Duration::from_millis(delay_ms),
        );
        assert_only_known_files(&dir);
        // Whatever the moment, the checkpoint there is whole.
        let (config, state) = load_checkpoint(&checkpoint)
            .unwrap_or_else(|e| panic!("kill point {i}: a torn checkpoint: {e}"));
        eprintln!(
            "kill point {i} (+{delay_ms} ms): checkpoint at epoch {}",
            state.epoch
        );
        // A kill after the last epoch's checkpoint would leave nothing to resume, and the
        // comparison below would pass without a resume having been tested.
        assert!(
            state.epoch < config.epochs,
            "kill point {i}: the kill landed after the run ended (checkpoint at epoch {} of {})",
            state.epoch,
            config.epochs
        );
        let out = resume(&dir);
        assert!(
            out.status.success(),
            "kill point {i}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            read(&dir, files::METRICS),
            metrics,
            "kill point {i}: metrics.csv"
        );
        assert_eq!(
            read(&dir, files::MODEL),
            model,
            "kill point {i}: model.safetensors"
        );
        assert_only_known_files(&dir);
        resumed += 1;
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert_eq!(resumed, 5);
    let _ = std::fs::remove_dir_all(&reference);
}

#[test]
fn a_run_killed_before_its_first_checkpoint_does_not_resume() {
    let dir = tempdir("early");
    let child = train(&dir)
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary starts");
    // At once: before the first epoch ends (the binary takes milliseconds just to start).
    kill_when(child, || true, Duration::ZERO);
    if dir.join(files::CHECKPOINT).exists() {
        // The machine was fast enough to checkpoint first; the other test covers this case.
        eprintln!("the early kill landed after the first checkpoint; nothing to check");
        return;
    }
    let out = resume(&dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(files::CHECKPOINT), "{err}");
    // A fresh run in the same folder works.
    let out = run(train(&dir));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join(files::MODEL).exists());
    let _ = std::fs::remove_dir_all(&dir);
}
