//! A run pins what it depends on (issue 31): its map's files by content and its
//! `--tensorboard` folder, in `pins.toml`. A resume, an eval or a render reads the map the run
//! trained on from any working folder and refuses one changed since; a plain `--resume` keeps
//! writing events; a checkpoint of another run is refused; a refused train or sweep leaves no
//! folder or table behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use rlnn_core::experiment::files;

use crate::common::{self, assert_usage_error, rlnn_command, stderr};

use crate::kill_resume::TRAIN;

/// A fresh, empty scratch folder.
fn tempdir(name: &str) -> PathBuf {
    let dir = common::tempdir("pins", name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `rlnn ARGS...` run in the folder `cwd`.
fn rlnn_in(cwd: &Path, args: &[&str]) -> Command {
    let mut cmd = rlnn_command();
    cmd.current_dir(cwd).args(args);
    cmd
}

fn output(mut cmd: Command) -> Output {
    cmd.output().expect("the binary runs")
}

fn ok(cmd: Command) -> Output {
    let out = output(cmd);
    assert!(out.status.success(), "{}", stderr(&out));
    out
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `rlnn map gen --seed SEED` into `dir/name`.
fn generated_map(dir: &Path, name: &str, seed: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(name);
    let mut cmd = rlnn_command();
    cmd.args(["map", "gen", "--seed", seed, "--out"]).arg(&path);
    ok(cmd);
    path
}

/// `cmd` (a train into `out`) killed by SIGKILL as soon as its first checkpoint exists; the
/// run is asserted to be cut short, so a resume has epochs left to train.
fn killed_after_first_checkpoint(mut cmd: Command, out: &Path) {
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary starts");
    let started = Instant::now();
    while !out.join(files::CHECKPOINT).exists() && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_micros(200));
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        out.join(files::CHECKPOINT).exists(),
        "no checkpoint written"
    );
    assert!(
        !out.join(files::SUMMARY).exists(),
        "the run finished before the kill"
    );
}

fn train_args<'a>(map: &'a str, out: &'a Path) -> Vec<&'a str> {
    let mut args = TRAIN.to_vec();
    args.extend(["--map", map, "--out", out.to_str().unwrap()]);
    args
}

/// `flag`'s value in `args` replaced with `value`.
fn set<'a>(args: &mut [&'a str], flag: &str, value: &'a str) {
    let at = args.iter().position(|a| *a == flag).unwrap() + 1;
    args[at] = value;
}

#[test]
fn a_resume_from_another_folder_holding_another_map_of_that_name_ends_as_the_uninterrupted_run() {
    let root = tempdir("elsewhere");
    let (here, there) = (root.join("here"), root.join("there"));
    generated_map(&here, "office.toml", "1");
    generated_map(&there, "office.toml", "2");
    let (whole, cut) = (root.join("whole"), root.join("cut"));
    ok(rlnn_in(&here, &train_args("office.toml", &whole)));
    killed_after_first_checkpoint(rlnn_in(&here, &train_args("office.toml", &cut)), &cut);

    ok(rlnn_in(
        &there,
        &["train", "--quiet", "--resume", cut.to_str().unwrap()],
    ));
    for name in [files::METRICS, files::MODEL, files::TRAJECTORIES] {
        assert!(
            read(&cut.join(name)) == read(&whole.join(name)),
            "{name} differs from the uninterrupted run's"
        );
    }
}

#[test]
fn editing_the_map_between_a_kill_and_its_resume_is_refused_naming_the_file() {
    let root = tempdir("edited");
    let map = generated_map(&root, "room.toml", "1");
    let cut = root.join("cut");
    killed_after_first_checkpoint(rlnn_in(&root, &train_args("room.toml", &cut)), &cut);
    let checkpoint = read(&cut.join(files::CHECKPOINT));
    let mut text = std::fs::read_to_string(&map).unwrap();
    text = text.replacen("name = ", "name = \"edited\"\n# was: ", 1);
    std::fs::write(&map, text).unwrap();

    let out = output(rlnn_in(
        &root,
        &["train", "--quiet", "--resume", cut.to_str().unwrap()],
    ));
    assert_usage_error(&out, &["room.toml", "changed since this run started"]);
    assert!(read(&cut.join(files::CHECKPOINT)) == checkpoint);
}

#[test]
fn a_grid_map_whose_image_changed_since_the_run_started_is_refused_naming_the_image() {
    let root = tempdir("grid");
    let maps = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps");
    for name in ["office.toml", "office.yaml", "office.pgm"] {
        std::fs::copy(maps.join(name), root.join(name)).unwrap();
    }
    let cut = root.join("cut");
    killed_after_first_checkpoint(rlnn_in(&root, &train_args("office.toml", &cut)), &cut);
    let pins = std::fs::read_to_string(cut.join(files::PINS)).unwrap();
    for name in ["office.toml", "office.yaml", "office.pgm"] {
        assert!(pins.contains(name), "{name} not pinned: {pins}");
    }
    // One pixel of the image's last row, which the PGM header does not reach.
    let image = root.join("office.pgm");
    let mut bytes = read(&image);
    let last = bytes.len() - 1;
    bytes[last] ^= 0xff;
    std::fs::write(&image, bytes).unwrap();

    let out = output(rlnn_in(
        &root,
        &["train", "--quiet", "--resume", cut.to_str().unwrap()],
    ));
    assert_usage_error(&out, &["office.pgm", "changed since this run started"]);
}

#[test]
fn eval_and_render_of_a_run_on_a_map_file_work_from_any_folder() {
    let root = tempdir("eval");
    let (here, there, empty) = (root.join("here"), root.join("there"), root.join("empty"));
    generated_map(&here, "m.toml", "1");
    generated_map(&there, "m.toml", "2");
    std::fs::create_dir_all(&empty).unwrap();
    let run = root.join("run");
    let mut args = train_args("m.toml", &run);
    set(&mut args, "--epochs", "2");
    ok(rlnn_in(&here, &args));
    let run_arg = run.to_str().unwrap();
    let eval = ["eval", "--model", run_arg, "--steps", "200", "--json"];
    let at_home = ok(rlnn_in(&here, &eval)).stdout;
    for cwd in [&there, &empty] {
        let elsewhere = ok(rlnn_in(cwd, &eval)).stdout;
        assert_eq!(
            String::from_utf8_lossy(&elsewhere),
            String::from_utf8_lossy(&at_home),
            "eval from {}",
            cwd.display()
        );
    }
    let gif = root.join("run.gif");
    let render = [
        "render",
        "--model",
        run_arg,
        "--steps",
        "5",
        "--out",
        gif.to_str().unwrap(),
    ];
    ok(rlnn_in(&empty, &render));
    assert!(read(&gif).starts_with(b"GIF89a"));
}

#[test]
fn a_checkpoint_copied_from_another_run_is_refused_naming_the_key_that_differs() {
    let root = tempdir("copied");
    let (mine, theirs) = (root.join("mine"), root.join("theirs"));
    killed_after_first_checkpoint(rlnn_in(&root, &train_args("paper", &mine)), &mine);
    let mut args = train_args("paper", &theirs);
    set(&mut args, "--seed", "4");
    killed_after_first_checkpoint(rlnn_in(&root, &args), &theirs);
    std::fs::copy(theirs.join(files::CHECKPOINT), mine.join(files::CHECKPOINT)).unwrap();
    let metrics = read(&mine.join(files::METRICS));

    let out = output(rlnn_in(
        &root,
        &["train", "--quiet", "--resume", mine.to_str().unwrap()],
    ));
    assert_usage_error(
        &out,
        &["checkpoint.bin", "belongs to another run", "`seed`"],
    );
    assert!(read(&mine.join(files::METRICS)) == metrics);
}

/// The event files in `dir`, oldest first (their names start with the second they were made).
fn event_files(dir: &Path) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    found.sort();
    found
}

#[test]
fn a_plain_resume_keeps_writing_events_to_the_runs_tensorboard_folder() {
    let root = tempdir("events");
    let (run, events) = (root.join("run"), root.join("tb"));
    let mut args = train_args("paper", &run);
    args.extend(["--tensorboard", "tb"]);
    killed_after_first_checkpoint(rlnn_in(&root, &args), &run);
    let before = event_files(&events);
    assert_eq!(before.len(), 1, "{before:?}");

    // From another folder, so a relative `tb` would land elsewhere.
    let elsewhere = root.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    ok(rlnn_in(
        &elsewhere,
        &["train", "--quiet", "--resume", run.to_str().unwrap()],
    ));
    let after = event_files(&events);
    assert_eq!(after.len(), 2, "a second event file: {after:?}");
    let resumed = after.iter().find(|p| !before.contains(p)).unwrap();
    // The file-version record alone is about 30 bytes; each epoch adds one of about 130.
    assert!(
        read(resumed).len() > 30 * 130,
        "{} holds no epochs",
        resumed.display()
    );
    assert!(!elsewhere.join("tb").exists());
}

#[test]
fn a_train_refused_for_a_too_fine_coverage_cell_leaves_no_run_folder_and_names_the_file() {
    let root = tempdir("coverage");
    let config = common::write_in(&root, "fine.toml", "coverage_cell = 0.0001\n");
    let run = root.join("run");
    let mut cmd = rlnn_command();
    cmd.args(["train", "--quiet", "--config"])
        .arg(&config)
        .arg("--out")
        .arg(&run);
    let out = output(cmd);
    assert_usage_error(&out, &["fine.toml", "coverage_cell"]);
    assert!(!run.exists(), "the refused run left {}", run.display());
}

#[test]
fn a_tensorboard_folder_that_is_a_file_is_refused_as_such_leaving_no_run_folder() {
    let root = tempdir("tbfile");
    let file = common::write_in(&root, "tb", "not a folder\n");
    let run = root.join("run");
    let mut cmd = rlnn_command();
    cmd.args(["train", "--quiet", "--epochs", "1", "--tensorboard"])
        .arg(&file)
        .arg("--out")
        .arg(&run);
    let out = output(cmd);
    assert_usage_error(&out, &["tb", "the TensorBoard folder is a file"]);
    assert!(!run.exists(), "the refused run left {}", run.display());
}

#[test]
fn a_sweep_with_an_unwritable_tensorboard_folder_leaves_no_sweep_table() {
    let root = tempdir("sweeptb");
    let spec =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../rlnn-core/tests/fixtures/tiny_sweep.toml");
    let file = common::write_in(&root, "file", "a file\n");
    let out_dir = root.join("sweep");
    let mut cmd = rlnn_command();
    cmd.arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&out_dir)
        .arg("--quiet")
        .arg("--tensorboard")
        .arg(file.join("tb"));
    let out = output(cmd);
    assert_usage_error(&out, &["file/tb"]);
    assert!(
        !out_dir.exists(),
        "the refused sweep left {}",
        out_dir.display()
    );
}
