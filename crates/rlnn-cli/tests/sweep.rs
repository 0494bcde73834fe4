//! `rlnn sweep`: a local sweep writes one run folder per trial and sweep.csv; a sweep killed
//! part-way and restarted does not redo finished trials and ends with the table of an
//! uninterrupted one; a bad spec ends with one line naming the key, before anything is written;
//! `--backend ray` without a usable Python says how to get one.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

use common::{assert_usage_error, stderr};
use rlnn_core::experiment::LANES_REMOVED;

/// 2 hidden sizes x 2 seeds, tiny budgets: the spec every suite's sweep tests run.
const TINY: &str = include_str!("../../rlnn-core/tests/fixtures/tiny_sweep.toml");

fn tempdir(name: &str) -> PathBuf {
    let dir = common::tempdir("sweep-cli", name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A fresh folder `name` holding `s.toml` (the tiny spec): (the folder, the spec, `out` in it).
fn tiny_sweep(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = tempdir(name);
    let spec = dir.join("s.toml");
    std::fs::write(&spec, TINY).unwrap();
    let out = dir.join("out");
    (dir, spec, out)
}

fn rlnn() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rlnn"))
}

fn run(args: &[&str], spec: &Path, out: &Path) -> Output {
    rlnn()
        .arg("sweep")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// `rlnn sweep SPEC --out OUT --backend ray EXTRA...` with `python` as its Python.
fn ray_sweep(spec: &Path, out: &Path, python: &Path, extra: &[&str]) -> Output {
    rlnn()
        .arg("sweep")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .args(["--backend", "ray"])
        .args(extra)
        .env("RLNN_PYTHON", python)
        .output()
        .expect("the binary runs")
}

/// An executable shell script `dir/python` with `body`, standing in for Python.
#[cfg(unix)]
fn fake_python(dir: &Path, body: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let fake = dir.join("python");
    std::fs::write(&fake, format!("#!/bin/sh\n{body}")).unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    fake
}

fn trial_dirs(out: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs
}

#[test]
fn a_local_sweep_writes_a_folder_per_trial_and_the_table_and_a_rerun_skips_them() {
    let (dir, spec, out) = tiny_sweep("local");
    let first = run(&["--workers", "2"], &spec, &out);
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(
        stderr(&first).contains("4 trials: 4 run, 0 already finished"),
        "{}",
        stderr(&first)
    );
    let dirs = trial_dirs(&out);
    assert_eq!(dirs.len(), 4);
    for (i, d) in dirs.iter().enumerate() {
        let name = d.file_name().unwrap().to_string_lossy().into_owned();
        assert!(name.starts_with(&format!("trial-{i:04}-")), "{name}");
        for f in ["config.toml", "metrics.csv", "summary.json", "trial.json"] {
            assert!(d.join(f).exists(), "{name}/{f}");
        }
    }
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 5, "{table}");
    assert!(table.starts_with("trial,name,status,algo,map,seed,rlnn.network.hidden,epochs,"));
    let again = run(&[], &spec, &out);
    assert!(again.status.success());
    assert!(
        stderr(&again).contains("4 trials: 0 run, 4 already finished"),
        "{}",
        stderr(&again)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.csv")).unwrap(),
        table
    );

    let listed = run(&["--dry-run"], &spec, &dir.join("never"));
    assert!(listed.status.success());
    let text = String::from_utf8_lossy(&listed.stdout);
    assert_eq!(text.lines().count(), 4, "{text}");
    assert!(
        text.contains("rlnn.network.hidden=16") && text.contains("seed=1"),
        "{text}"
    );
    assert!(!dir.join("never").exists());
}

fn modified(path: &Path) -> SystemTime {
    std::fs::metadata(path).and_then(|m| m.modified()).unwrap()
}

#[test]
fn a_killed_sweep_resumes_without_redoing_finished_trials() {
    let dir = tempdir("kill");
    let spec = dir.join("s.toml");
    // Four trials of 20 epochs x 1000 steps: long enough to be killed inside the second.
    std::fs::write(
        &spec,
        "seeds = 2\n[base]\nepochs = 20\nsteps_per_epoch = 1000\ncheckpoint_every = 2\n\
         [params]\n\"exploration.decay\" = [0.9, 0.97]\n",
    )
    .unwrap();
    let whole = dir.join("whole");
    assert!(run(&["--quiet"], &spec, &whole).status.success());

    let out = dir.join("killed");
    let mut child = rlnn()
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .args(["--workers", "1", "--quiet"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let done = |out: &Path| {
        if !out.exists() {
            return 0;
        }
        trial_dirs(out)
            .iter()
            .filter(|d| d.join("summary.json").exists())
            .count()
    };
    while done(&out) < 1 && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let finished: Vec<(PathBuf, SystemTime)> = trial_dirs(&out)
        .into_iter()
        .filter(|d| d.join("summary.json").exists())
        .map(|d| {
            let t = modified(&d.join("summary.json"));
            (d, t)
        })
        .collect();
    assert!(
        !finished.is_empty() && finished.len() < 4,
        "killed with {} finished",
        finished.len()
    );

    let resumed = run(&[], &spec, &out);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    let err = stderr(&resumed);
    let ran = 4 - finished.len();
    assert!(
        err.contains(&format!(
            "4 trials: {ran} run, {} already finished",
            finished.len()
        )),
        "{err}"
    );
    for (d, t) in &finished {
        assert_eq!(
            modified(&d.join("summary.json")),
            *t,
            "{} was rerun",
            d.display()
        );
    }
    assert_eq!(
        std::fs::read(out.join("sweep.csv")).unwrap(),
        std::fs::read(whole.join("sweep.csv")).unwrap()
    );
    for (a, b) in trial_dirs(&out).iter().zip(trial_dirs(&whole)) {
        assert_eq!(
            std::fs::read(a.join("metrics.csv")).unwrap(),
            std::fs::read(b.join("metrics.csv")).unwrap()
        );
    }
}

#[test]
fn lanes_in_the_spec_or_as_the_removed_flag_get_one_note_and_the_same_results() {
    let (dir, spec, plain) = tiny_sweep("lanes");
    let plain_run = run(&[], &spec, &plain);
    assert!(plain_run.status.success(), "{}", stderr(&plain_run));
    assert!(
        !stderr(&plain_run).contains("note:"),
        "{}",
        stderr(&plain_run)
    );
    let lanes_spec = dir.join("lanes.toml");
    std::fs::write(&lanes_spec, format!("lanes = 2\n{TINY}")).unwrap();
    let note = format!("note: {LANES_REMOVED}");
    let cases: [(&Path, &[&str], &str); 3] = [
        (&spec, &["--lanes", "2"], "flag"),
        (&lanes_spec, &[], "spec"),
        (&lanes_spec, &["--lanes", "2"], "both"),
    ];
    for (spec, args, name) in cases {
        let out = dir.join(name);
        let done = run(args, spec, &out);
        assert!(done.status.success(), "{name}: {}", stderr(&done));
        let notes: Vec<String> = stderr(&done)
            .lines()
            .filter(|l| l.starts_with("note: "))
            .map(str::to_string)
            .collect();
        assert_eq!(
            notes,
            std::slice::from_ref(&note),
            "{name}: {}",
            stderr(&done)
        );
        assert_eq!(
            std::fs::read(out.join("sweep.csv")).unwrap(),
            std::fs::read(plain.join("sweep.csv")).unwrap(),
            "{name}"
        );
        for (a, b) in trial_dirs(&out).iter().zip(trial_dirs(&plain)) {
            for file in ["metrics.csv", "model.safetensors"] {
                assert_eq!(
                    std::fs::read(a.join(file)).unwrap(),
                    std::fs::read(b.join(file)).unwrap(),
                    "{name}: {}/{file}",
                    a.display()
                );
            }
        }
    }
}

#[test]
fn bad_specs_exit_2_naming_the_key_before_writing_anything() {
    let dir = tempdir("bad");
    let cases: &[(&str, &[&str])] = &[
        (
            "[params]\n\"rlnn.network.hiden\" = [8]\n",
            &[
                "params.rlnn.network.hiden",
                "did you mean `rlnn.network.hidden`",
            ],
        ),
        (
            "[params]\n\"rlnn.gamma\" = []\n",
            &["params.rlnn.gamma", "empty list"],
        ),
        (
            "[params]\n\"rlnn.network.hidden\" = [\"big\"]\n",
            &["params.rlnn.network.hidden", "does not fit"],
        ),
        (
            "[params]\n\"rlnn.optimizer.learning_rate\" = { log_uniform = [0, 1] }\n",
            &["params.rlnn.optimizer.learning_rate", "low > 0"],
        ),
        ("samples = \"x\"\n", &["samples"]),
        ("seeds = []\n", &["seeds", "empty list"]),
        ("[params\n", &["s.toml"]),
    ];
    for (i, (text, needles)) in cases.iter().enumerate() {
        let spec = dir.join("s.toml");
        std::fs::write(&spec, text).unwrap();
        let out = dir.join(format!("out{i}"));
        assert_usage_error(&run(&[], &spec, &out), needles);
        assert!(!out.exists(), "{text}: wrote {}", out.display());
    }
    assert_usage_error(
        &run(&[], &dir.join("missing.toml"), &dir.join("o")),
        &["missing.toml"],
    );
}

#[test]
fn the_ray_backend_without_a_usable_python_says_how_to_get_one() {
    let (dir, spec, out) = tiny_sweep("ray");
    let missing = ray_sweep(&spec, &out, &dir.join("no-such-python"), &[]);
    assert_usage_error(&missing, &["--backend ray", "RLNN_PYTHON", "rlnn[ray]"]);
    #[cfg(unix)]
    {
        // A "Python" that cannot import ray.
        let fake = fake_python(
            &dir,
            "echo \"ModuleNotFoundError: No module named 'ray'\" >&2\nexit 1\n",
        );
        let no_ray = ray_sweep(&spec, &out, &fake, &[]);
        assert_usage_error(&no_ray, &["No module named 'ray'", "RLNN_PYTHON"]);
    }
    assert!(!out.exists());
    // Ray's options are Python's: the local backend does not know them, and says where they go.
    assert_usage_error(
        &run(&["--address", "head:6379"], &spec, &out),
        &["--address", "--backend ray", "python -m rlnn sweep --help"],
    );
}

#[cfg(unix)]
#[test]
fn the_ray_backend_hands_the_command_line_to_python_as_given() {
    let (dir, spec, out) = tiny_sweep("ray-args");
    // A "Python" that records each command line it is given, one per line, passes the import
    // probe and ends the sweep with exit code 3.
    let log = dir.join("argv.txt");
    let fake = fake_python(
        &dir,
        &format!(
            "echo \"$*\" >> '{}'\n[ \"$1\" = -c ] && exit 0\nexit 3\n",
            log.display()
        ),
    );
    // Ray's own options (unknown to the CLI), the shared ones and the removed --lanes alike,
    // in the order given; Python checks them (tests/test_compare.py).
    let extra = [
        "--scheduler",
        "asha",
        "--metric",
        "collisions",
        "--report-every",
        "0",
        "--workers",
        "2",
        "--lanes",
        "2",
        "--quiet",
    ];
    let done = ray_sweep(&spec, &out, &fake, &extra);
    assert_eq!(
        done.status.code(),
        Some(3),
        "Python's exit code is the CLI's"
    );
    let calls = std::fs::read_to_string(&log).unwrap();
    let calls: Vec<&str> = calls.lines().collect();
    assert_eq!(calls[0], "-c import rlnn, ray", "the import probe first");
    assert_eq!(
        calls[1],
        format!(
            "-m rlnn sweep {} --out {} --backend ray {}",
            spec.display(),
            out.display(),
            extra.join(" ")
        )
    );
    assert_eq!(calls.len(), 2);
    assert!(!stderr(&done).contains("note:"), "Python notes --lanes");
}

#[test]
fn ray_only_options_are_refused_by_the_local_backend() {
    let (_dir, spec, out) = tiny_sweep("local-ray-only");
    for (args, flag) in [
        (&["--scheduler", "asha"][..], "--scheduler"),
        (&["--report-every", "3"][..], "--report-every"),
    ] {
        assert_usage_error(&run(args, &spec, &out), &[flag, "--backend ray"]);
    }
    assert!(!out.exists(), "nothing is written");
}
