//! The `rlnn` binary: commands succeed with exit 0, bad input ends with one line on stderr and
//! exit code 2, never a panic.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::{assert_usage_error, rlnn, rlnn_command, rlnn_ok, stderr, wait_for, write_in};
use rlnn_core::experiment::LANES_REMOVED;

fn tempdir(name: &str) -> PathBuf {
    common::tempdir("cli", name)
}

/// `rlnn eval --model run --steps steps --json`'s report.
fn eval_json(run: &Path, steps: u64) -> serde_json::Value {
    let steps = steps.to_string();
    let out = rlnn_ok(&[
        "eval",
        "--model",
        run.to_str().unwrap(),
        "--steps",
        &steps,
        "--json",
    ]);
    serde_json::from_str(&out).unwrap()
}

/// `rlnn train --config cfg --out out` fails in one usage line holding every needle, and
/// writes nothing.
fn assert_train_refuses(cfg: &Path, out: &Path, needles: &[&str]) {
    let result = rlnn(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(cfg).unwrap();
    assert_usage_error(&result, needles);
    assert!(!out.exists(), "{text}: nothing written before the error");
}

#[test]
fn maps_and_map_check() {
    let text = rlnn_ok(&["maps"]);
    assert!(
        text.contains("paper") && text.contains("15 obstacles"),
        "{text}"
    );
    let text = rlnn_ok(&["map", "check", "paper"]);
    assert!(
        text.contains("8 x 8 m") && text.contains("free area"),
        "{text}"
    );
}

#[test]
fn map_check_lists_each_goal_with_its_shortest_path_and_refuses_an_unreachable_one() {
    let text = rlnn_ok(&["map", "check", "goals"]);
    assert!(
        text.contains("goals      4 (shortest collision-free paths"),
        "{text}"
    );
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("goals[")).collect();
    assert_eq!(lines.len(), 4, "{text}");
    // goals[3] at (2.5, 1.5) is in plain sight of the start (1, 1): the straight line.
    let straight = 1.5f32.hypot(0.5);
    assert!(
        lines[3].starts_with("goals[3]   (2.5, 1.5): reachable, ")
            && lines[3].ends_with(&format!("{straight:.2} m")),
        "{text}"
    );
    let dir = tempdir("goals");
    let map = write_in(
        &dir,
        "split.toml",
        "name = \"split\"\n[arena]\nwidth = 6.0\nheight = 4.0\n[start]\nx = 1.0\ny = 1.0\n\
         [[goals]]\nx = 5.0\ny = 2.0\n[[obstacles]]\nshape = \"wall\"\nfrom = [3.0, -0.5]\n\
         to = [3.0, 4.5]\nthickness = 0.2\n",
    );
    let out = rlnn(&["map", "check", map.to_str().unwrap()]);
    assert_usage_error(
        &out,
        &[
            "split.toml",
            "goals[0]",
            "(5, 2) cannot be reached from the start",
        ],
    );
}

#[test]
fn map_check_reads_an_occupancy_grid_map_and_refuses_a_bad_one() {
    let dir = tempdir("grid");
    // 30 x 20 cells of 0.1 m: a room with walls one cell thick.
    let mut image = b"P5\n30 20\n255\n".to_vec();
    for r in 0..20 {
        for c in 0..30 {
            let wall = r == 0 || r == 19 || c == 0 || c == 29;
            image.push(if wall { 0 } else { 254 });
        }
    }
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("room.pgm"), image).unwrap();
    let yaml = "image: room.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    write_in(&dir, "room.yaml", yaml);
    let map = write_in(
        &dir,
        "room.toml",
        "name = \"room\"\n[grid]\nyaml = \"room.yaml\"\n[start]\nx = 1.5\ny = 1.0\ntheta = 0.0\n",
    );
    let text = rlnn_ok(&["map", "check", map.to_str().unwrap()]);
    assert!(
        text.contains("3 x 2 m")
            && text.contains("30 x 20 cells of 0.1 m")
            && text.contains("504 free cells"),
        "{text}"
    );
    write_in(&dir, "room.yaml", &yaml.replace("0.1", "-0.1"));
    let out = rlnn(&["map", "check", map.to_str().unwrap()]);
    assert_usage_error(&out, &["room.yaml", "resolution"]);
}

#[test]
fn map_check_counts_the_movers_and_a_bad_motion_exits_2_naming_its_key() {
    let dir = tempdir("movers");
    std::fs::create_dir_all(&dir).unwrap();
    let text = "name = \"movers\"\n[arena]\nwidth = 6.0\nheight = 6.0\n[start]\nx = 1.0\ny = 1.0\n\
        [[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.3\n\
        [obstacles.motion]\nkind = \"bounce\"\nvelocity = [0.5, 0.2]\n\
        [[obstacles]]\nshape = \"box\"\ncenter = [4.0, 5.0]\nhalf_extents = [0.2, 0.2]\n\
        [obstacles.motion]\nkind = \"waypoints\"\npoints = [[4.0, 5.0], [5.0, 5.0]]\nspeed = 0.5\n";
    let map = write_in(&dir, "movers.toml", text);
    let out = rlnn_ok(&["map", "check", map.to_str().unwrap()]);
    assert!(
        out.contains("movers     2 (1 bounce, 1 waypoints)"),
        "{out}"
    );
    write_in(
        &dir,
        "movers.toml",
        &text.replace("speed = 0.5", "speed = -0.5"),
    );
    let out = rlnn(&["map", "check", map.to_str().unwrap()]);
    assert_usage_error(&out, &["movers.toml", "obstacles[1].motion.speed"]);
    // The built-in office is a grid map embedded with its YAML and image.
    let out = rlnn_ok(&["map", "check", "office"]);
    assert!(
        out.contains("grid       240 x 160 cells of 0.05 m from office.pgm")
            && out.contains("movers     2"),
        "{out}"
    );
}

#[test]
fn bad_maps_exit_2_with_one_line() {
    let dir = tempdir("badmap");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(&file, "name = \"b\"\n[arena]\nwidth = 5.0\nheight = 5.0\n[start]\nx = 1.0\ny = 1.0\n[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = -2.0\n").unwrap();
    assert_usage_error(
        &rlnn(&["map", "check", file.to_str().unwrap()]),
        &["bad.toml", "obstacles[0] (circle)", "radius"],
    );
    assert_usage_error(
        &rlnn(&["map", "check", "no-such-map"]),
        &["unknown map `no-such-map`"],
    );
    assert_usage_error(
        &rlnn(&["map", "check", "/no/such/file.toml"]),
        &["/no/such/file.toml"],
    );
}

#[test]
fn map_gen_writes_a_valid_map() {
    let dir = tempdir("gen");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("gen.toml");
    let out = rlnn(&[
        "map",
        "gen",
        "--seed",
        "4",
        "--obstacles",
        "9",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(rlnn_ok(&["map", "check", file.to_str().unwrap()]).contains("obstacles  9"));
}

#[test]
fn bench_env_prints_json() {
    let json = |args: &[&str]| -> serde_json::Value {
        serde_json::from_str(&rlnn_ok(&[&["bench", "env", "--json"], args].concat())).unwrap()
    };
    let v = json(&["--steps", "20000"]);
    assert_eq!(v["steps"], 20000);
    assert_eq!(v["map"], "paper");
    assert!(v["steps_per_s"].as_f64().unwrap() > 0.0);
    // The vector mode rounds up to whole calls of one step per world.
    let v = json(&["--steps", "1000", "--worlds", "64"]);
    assert_eq!(
        (v["worlds"].clone(), v["steps"].clone()),
        (64.into(), 1024.into())
    );
    assert_usage_error(
        &rlnn(&["bench", "env", "--worlds", "0"]),
        &["--worlds must be 1 to 65536, got 0"],
    );
}

#[test]
fn bench_env_steps_the_env_and_map_of_a_config() {
    let dir = tempdir("bench-config");
    let config = write_in(
        &dir,
        "one-ray.toml",
        "map = \"empty\"\n[env.sensors]\nbeam_rays = 1\n",
    );
    let config = config.to_str().unwrap();
    let v = bench_env_json(&["--config", config]);
    assert_eq!(
        (v["map"].clone(), v["rays_per_step"].clone()),
        ("empty".into(), 8.into())
    );
    assert_eq!(v["config"], config);
    let v = bench_env_json(&["--config", config, "--map", "paper"]);
    assert_eq!(
        (v["map"].clone(), v["rays_per_step"].clone()),
        ("paper".into(), 8.into())
    );
    let v = bench_env_json(&[]);
    assert_eq!(
        (v["map"].clone(), v["rays_per_step"].clone()),
        ("paper".into(), 24.into())
    );

    let bad = write_in(&dir, "bad.toml", "[env.sensors]\nbeam_rays = 0\n");
    assert_usage_error(
        &rlnn(&["bench", "env", "--config", bad.to_str().unwrap()]),
        &["bad.toml", "env.sensors.beam_rays"],
    );
}

#[test]
fn bench_env_drives_continuous_commands_along_the_discrete_trajectory_and_restarts_goal_episodes() {
    let dir = tempdir("bench-kinds");
    let collisions = |text: &str| -> u64 {
        let config = write_in(&dir, "c.toml", text);
        let out = rlnn_ok(&[
            "bench",
            "env",
            "--json",
            "--steps",
            "5000",
            "--config",
            config.to_str().unwrap(),
        ]);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        v["collisions"].as_u64().unwrap()
    };
    let discrete = collisions("");
    assert!(discrete > 0, "the random patterns collide on `paper`");
    // Each pattern's wheel speeds as a continuous command: the same moves, the same collisions.
    let continuous = "[env.actions]\nkind = \"continuous\"\nmode = \"wheels\"\n";
    assert_eq!(collisions(continuous), discrete);
    // A goal task ends an episode at a collision; the bench starts the next one, as training
    // does, rather than leave the robot against the obstacle to collide every step.
    let goal = collisions("map = \"goals\"\n[task]\nkind = \"goal\"\n");
    assert!(
        goal < 500,
        "{goal} collisions in 5000 steps: episodes not restarted"
    );
    assert_usage_error(
        &rlnn(&[
            "bench",
            "env",
            "--worlds",
            "2",
            "--config",
            dir.join("c.toml").to_str().unwrap(),
        ]),
        &["--worlds above 1 steps the wander task only"],
    );
}

#[test]
fn bench_env_drives_a_custom_action_list_not_the_paper_patterns() {
    let dir = tempdir("bench-list");
    // One action that stands still: nothing it drives collides, where the paper's patterns
    // collide on `paper` within 5000 steps.
    let config = write_in(
        &dir,
        "c.toml",
        "[env.actions]\nlist = [{ name = \"stand\", left = 0.0, right = 0.0 }]\n",
    );
    for worlds in ["1", "4"] {
        let v = bench_env_json(&["--worlds", worlds, "--config", config.to_str().unwrap()]);
        assert_eq!(v["collisions"].as_u64(), Some(0), "--worlds {worlds}: {v}");
    }
}

/// `rlnn bench env --json --steps 5000` with `args`, its JSON parsed.
fn bench_env_json(args: &[&str]) -> serde_json::Value {
    let base = ["bench", "env", "--json", "--steps", "5000"];
    serde_json::from_str(&rlnn_ok(&[&base[..], args].concat())).unwrap()
}

#[test]
fn bench_env_steps_the_lidar_case_of_the_repositorys_bench_config() {
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/lidar_paper.toml");
    let out = rlnn_ok(&[
        "bench",
        "env",
        "--json",
        "--steps",
        "2000",
        "--config",
        config.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (
            v["map"].clone(),
            v["rays_per_step"].clone(),
            v["steps"].clone()
        ),
        ("paper".into(), 180.into(), 2000.into())
    );
}

#[test]
fn train_refuses_a_bad_history_in_one_line_before_writing_anything() {
    let dir = tempdir("bad-history");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("r");
    for (table, needle) in [
        ("history = 0", "env.observation.history"),
        ("history = 1000", "env.observation.history"),
        (
            "history = 2\n[rlnn.network]\ninputs = 8",
            "rlnn.network.inputs",
        ),
        ("histroy = 2", "unknown field `histroy`"),
    ] {
        let cfg = write_in(&dir, "c.toml", &format!("[env.observation]\n{table}\n"));
        assert_train_refuses(&cfg, &out, &["c.toml", needle]);
    }
}

#[test]
fn rlnn_config_documents_the_observation_table_and_the_inputs_that_follow_it() {
    let text = rlnn_ok(&["config"]);
    let table = text.split("[env.observation]\n").nth(1).unwrap();
    let lines: Vec<&str> = table.lines().take(4).collect();
    assert!(lines[0].starts_with("# Readings stacked") && lines[0].contains("first reading"));
    assert_eq!(lines[1], "history = 1");
    assert!(lines[2].starts_with("# Add each reading's change"));
    assert_eq!(lines[3], "deltas = false");
    let inputs = text.split("\ninputs = 8\n").next().unwrap();
    assert!(
        inputs.ends_with("0 or absent: the observation's length."),
        "{}",
        &inputs[inputs.len() - 200..]
    );
}

#[test]
fn train_refuses_bad_lidar_keys_in_one_line_before_writing_anything() {
    let dir = tempdir("bad-lidar");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("r");
    for (table, needle) in [
        ("beams = 0", "env.sensors.beams"),
        ("beams = 100000", "env.sensors.beams"),
        ("fov_deg = nan", "env.sensors.fov_deg"),
        ("fov_deg = 400.0", "env.sensors.fov_deg"),
        ("range_m = 0.0", "env.sensors.range_m"),
        ("dropout = 2.0", "env.sensors.dropout"),
        ("angles_deg = [0.0]", "`angles_deg` is the IR sensors' key"),
    ] {
        let cfg = write_in(
            &dir,
            "c.toml",
            &format!("[env.sensors]\nkind = \"lidar\"\n{table}\n[rlnn.network]\ninputs = 180\n"),
        );
        assert_train_refuses(&cfg, &out, &["c.toml", needle]);
    }
    let cfg = write_in(&dir, "c.toml", "[env.sensors]\nbeams = 16\n");
    assert_train_refuses(&cfg, &out, &["c.toml", "`beams` is a LiDAR's key"]);
}

#[test]
fn train_eval_and_resume() {
    let dir = tempdir("train");
    let run = dir.join("run");
    let out = rlnn(&[
        "train",
        "--epochs",
        "4",
        "--steps-per-epoch",
        "200",
        "--seed",
        "2",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    for f in [
        "config.toml",
        "metrics.csv",
        "trajectories.csv",
        "model.safetensors",
        "summary.json",
        "checkpoint.bin",
    ] {
        assert!(run.join(f).exists(), "{f}");
    }
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    assert!(metrics.starts_with("epoch,collisions,reward"));
    assert_eq!(metrics.lines().count(), 5);
    let v = eval_json(&run, 300);
    for key in ["collisions", "reward", "coverage", "steps"] {
        assert!(v.get(key).is_some(), "{key} in {v}");
    }
    assert_eq!(v["steps"], 300);
    // Training again into the same folder is refused; resuming a finished run is a no-op.
    assert_usage_error(
        &rlnn(&[
            "train",
            "--epochs",
            "4",
            "--out",
            run.to_str().unwrap(),
            "--quiet",
        ]),
        &["already holds a run"],
    );
    let out = rlnn(&["train", "--resume", run.to_str().unwrap(), "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        std::fs::read_to_string(run.join("metrics.csv")).unwrap(),
        metrics
    );
}

#[test]
fn bad_train_input_exits_2_before_training() {
    let dir = tempdir("badcfg");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("c.toml");
    let out = dir.join("r");
    let train_with = |config: &str| {
        std::fs::write(&cfg, config).unwrap();
        rlnn(&[
            "train",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    assert_usage_error(
        &train_with("[rlnn]\ngama = 0.9\n"),
        &["c.toml", "unknown field `gama`"],
    );
    assert_usage_error(&train_with("[rlnn]\ngamma = 1.5\n"), &["rlnn.gamma"]);
    assert!(!dir.join("r").exists(), "nothing written before the error");
    assert_usage_error(
        &rlnn(&[
            "train",
            "--map",
            "atlantis",
            "--out",
            dir.join("r").to_str().unwrap(),
        ]),
        &["unknown map `atlantis`"],
    );
    assert_usage_error(
        &rlnn(&[
            "train",
            "--epochs",
            "0",
            "--out",
            dir.join("r").to_str().unwrap(),
        ]),
        &["epochs"],
    );
    assert_usage_error(
        &rlnn(&["eval", "--model", dir.join("missing").to_str().unwrap()]),
        &["missing"],
    );
    assert_usage_error(
        &rlnn(&["train", "--resume", dir.to_str().unwrap()]),
        &["checkpoint.bin"],
    );
    // clap's own usage errors also exit 2.
    let out = rlnn(&["train", "--epochs", "many"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn config_prints_every_key_commented() {
    let text = rlnn_ok(&["config"]);
    assert!(
        text.contains("# Epochs to train [4.2: 500].\nepochs = 500"),
        "{text}"
    );
    assert!(text.contains("[rlnn.network]"));
    // The LiDAR's keys, absent under the default IR sensors, are shown commented out.
    let sensors = text.split("[env.sensors]\n").nth(1).unwrap();
    for key in [
        "# kind = \"lidar\"\n",
        "# beams = 180\n",
        "# fov_deg = 360.0\n",
        "# range_m = 5.0\n",
        "# dropout = 0.0\n",
    ] {
        assert!(sensors.contains(key), "{key} in {sensors}");
    }
    assert!(
        sensors.contains("# LiDAR: beams per scan, 1 to 2048"),
        "{sensors}"
    );
}

#[test]
fn ctrl_c_stops_at_an_epoch_boundary_and_the_run_resumes_bit_identically() {
    let dir = tempdir("sigint");
    let (stopped, whole) = (dir.join("stopped"), dir.join("whole"));
    let args = |out: &PathBuf| {
        vec![
            "train".to_string(),
            "--epochs".into(),
            "50".into(),
            "--steps-per-epoch".into(),
            "4000".into(),
            "--checkpoint-every".into(),
            "0".into(),
            "--seed".into(),
            "4".into(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
        ]
    };
    let mut child = rlnn_command()
        .args(args(&stopped))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Ctrl-C goes once the first progress line is out: the handler is in place and epochs are
    // left (a run of at most 50 epochs prints a plain line after every epoch, so the first comes
    // after epoch 1 however fast the machine), so the signal comes before the end.
    // (metrics.csv cannot tell: without checkpoints it is written only when the run stops.)
    let mut progress = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut first = String::new();
    std::io::BufRead::read_line(&mut progress, &mut first).unwrap();
    assert!(first.contains("epoch"), "not a progress line: {first:?}");
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut progress, &mut rest).unwrap();
    let code = child.wait().unwrap().code();
    let err = first + &rest;
    assert_eq!(code, Some(130), "{err}");
    assert!(
        err.contains("interrupted after epoch") && err.contains("--resume"),
        "{err}"
    );
    let done: usize = std::fs::read_to_string(stopped.join("metrics.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(done < 50, "stopped early: {done} epochs");
    assert!(
        rlnn(&["train", "--resume", stopped.to_str().unwrap(), "--quiet"])
            .status
            .success()
    );
    let mut quiet = args(&whole);
    quiet.push("--quiet".into());
    let refs: Vec<&str> = quiet.iter().map(String::as_str).collect();
    assert!(rlnn(&refs).status.success());
    for f in ["metrics.csv", "model.safetensors", "trajectories.csv"] {
        assert_eq!(
            std::fs::read(stopped.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
}

/// Make a FIFO at `path` with mkfifo(1) (the tests deny unsafe code, so no libc call).
fn mkfifo(path: &Path) {
    let made = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo runs");
    assert!(made.success(), "mkfifo {}", path.display());
}

#[test]
fn a_fifo_given_as_any_input_file_is_refused_with_one_line() {
    // Opening a FIFO for reading waits for a writer: every command given one hung forever.
    let dir = tempdir("fifo");
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("input.toml");
    mkfifo(&fifo);
    let fifo = fifo.to_str().unwrap();
    let out = dir.join("r");
    let out = out.to_str().unwrap();
    for args in [
        vec!["train", "--config", fifo, "--out", out],
        vec!["train", "--map", fifo, "--out", out],
        vec!["map", "check", fifo],
        vec!["sweep", fifo, "--out", out],
    ] {
        let child = rlnn_command()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let done = wait_for(child, Duration::from_secs(30));
        let done = done.unwrap_or_else(|| panic!("`rlnn {}` hung on a FIFO", args.join(" ")));
        assert_usage_error(&done, &[fifo, "not a regular file"]);
    }
    assert!(!Path::new(out).exists(), "nothing written before the error");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_with_the_removed_lanes_flag_notes_it_once_and_trains_every_run_alone() {
    let dir = tempdir("lanes");
    let table = |lanes: &[&str]| {
        let folder = dir.join(format!("lanes{}", lanes.len()));
        let mut args = vec![
            "compare",
            "--seeds",
            "2",
            "--epochs",
            "2",
            "--steps-per-epoch",
            "200",
            "--checkpoint-every",
            "0",
            "--out",
            folder.to_str().unwrap(),
        ];
        args.extend(lanes);
        let out = rlnn(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let notes: Vec<String> = stderr(&out)
            .lines()
            .filter(|l| l.starts_with("note: "))
            .map(str::to_string)
            .collect();
        let expected = if lanes.is_empty() {
            vec![]
        } else {
            vec![format!("note: {LANES_REMOVED}")]
        };
        assert_eq!(notes, expected, "{}", stderr(&out));
        std::fs::read(folder.join("compare.csv")).unwrap()
    };
    assert!(table(&["--lanes", "3"]) == table(&[]), "the tables differ");
}

#[test]
fn map_check_counts_the_starts_and_a_crowded_start_exits_2_naming_it() {
    let out = rlnn_ok(&["map", "check", "swarm"]);
    assert!(out.contains("starts     8 (up to 8 robots"), "{out}");
    let dir = tempdir("starts");
    std::fs::create_dir_all(&dir).unwrap();
    let text = "name = \"pair\"\n[arena]\nwidth = 6.0\nheight = 6.0\n\
        [[starts]]\nx = 1.0\ny = 1.0\ntheta = 0.0\n[[starts]]\nx = 1.3\ny = 1.0\ntheta = 0.0\n";
    let map = write_in(&dir, "pair.toml", text);
    let out = rlnn(&["map", "check", map.to_str().unwrap()]);
    assert_usage_error(&out, &["pair.toml", "starts[1]", "apart"]);
}

#[test]
fn train_with_robots_writes_the_robots_table_and_bad_counts_exit_2() {
    let dir = tempdir("robots-run");
    let out = rlnn(&[
        "train",
        "--map",
        "swarm",
        "--robots",
        "3",
        "--learners",
        "independent",
        "--epochs",
        "2",
        "--steps-per-epoch",
        "60",
        "--seed",
        "4",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let robots = std::fs::read_to_string(dir.join("robots.csv")).unwrap();
    let mut lines = robots.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("epoch,robot,collisions,robot_collisions,")
    );
    assert_eq!(lines.count(), 2 * 3, "one row per robot per epoch");
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert!(
        metrics
            .lines()
            .next()
            .unwrap()
            .ends_with(",robot_collisions"),
        "{metrics}"
    );
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(config.contains("robots = 3") && config.contains("learners = \"independent\""));
    // Its model (robot 0's) evaluates as one robot on the map.
    let v = eval_json(&dir, 50);
    assert_eq!(v["steps"], 50, "{v}");
    for (robots, key) in [("0", "at least 1"), ("9", "has 8 starts")] {
        let out = rlnn(&[
            "train", "--map", "swarm", "--robots", robots, "--epochs", "1", "--quiet",
        ]);
        assert_usage_error(&out, &["env.robots", key]);
    }
    let out = rlnn(&["train", "--robots", "2", "--epochs", "1", "--quiet"]);
    assert_usage_error(&out, &["env.robots", "paper", "1 start,"]);
}

#[test]
fn train_refuses_continuous_actions_in_one_line_naming_env_actions_kind_before_writing_anything() {
    let dir = tempdir("continuous");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("r");
    for (algo, mode) in [("rlnn", "wheels"), ("tabular", "unicycle")] {
        let cfg = write_in(
            &dir,
            "c.toml",
            &format!(
                "algo = \"{algo}\"\n[env.actions]\nkind = \"continuous\"\nmode = \"{mode}\"\n"
            ),
        );
        assert_train_refuses(&cfg, &out, &["c.toml", "env.actions.kind", "continuous"]);
    }
}

#[test]
fn config_prints_the_actions_table_with_its_keys_commented() {
    let text = rlnn_ok(&["config"]);
    let actions = text.split("[env.actions]\n").nth(1).unwrap();
    let actions = actions.split("\n[").next().unwrap();
    for key in [
        "# kind = \"continuous\"\n",
        "# list = [{ name = \"forward\", left = 5.0, right = 5.0 }",
        "# mode = \"unicycle\"\n",
        "# max_wheel_speed = 5.0\n",
    ] {
        assert!(actions.contains(key), "{key} in {actions}");
    }
    // The table's header, printed uncommented, leaves the config the default.
    let parsed = rlnn_core::experiment::ExperimentConfig::parse_toml(&text, "rlnn config").unwrap();
    assert_eq!(parsed, rlnn_core::experiment::ExperimentConfig::default());
}

/// A goal task on `paper` with goals sampled in free space, over the IR sensors.
/// The network's inputs are left out: they follow the observation (8 readings, 3 goal entries).
const GOAL_TASK: &str = "[task]\nkind = \"goal\"\nmax_steps = 80\n[task.goal]\nsample = true\n";

#[test]
fn train_on_a_goal_task_writes_the_episode_columns_and_eval_reports_success_and_spl() {
    let dir = tempdir("goal");
    let cfg = write_in(&dir, "goal.toml", GOAL_TASK);
    let run = dir.join("run");
    rlnn_ok(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--epochs",
        "2",
        "--steps-per-epoch",
        "200",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
    ]);
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    assert!(
        metrics.lines().next().unwrap().ends_with(
            ",episodes,successes,success_rate,timeouts,collision_ends,mean_steps_to_goal,spl"
        ),
        "{metrics}"
    );
    let v = eval_json(&run, 300);
    let goal = &v["goal"];
    for key in ["episodes", "successes", "success_rate", "spl"] {
        assert!(goal.get(key).is_some(), "{key} in {v}");
    }
    // 300 greedy steps of episodes of at most 80 end at least 3 of them.
    assert!(goal["episodes"].as_u64().unwrap() >= 3, "{v}");
    let text = rlnn_ok(&["eval", "--model", run.to_str().unwrap(), "--steps", "300"]);
    assert!(text.contains("% success") && text.contains("SPL"), "{text}");
    // A wander run's eval has no goal figures.
    let wander = common::trained_run("cli", "goal-wander");
    let json = rlnn_ok(&["eval", "--model", wander.to_str().unwrap(), "--json"]);
    assert!(!json.contains("\"goal\""), "{json}");
}

#[test]
fn bad_goal_task_input_exits_2_naming_the_key_before_writing_anything() {
    let dir = tempdir("bad-goal");
    let out = dir.join("r");
    let closet = write_in(
        &dir,
        "closet.toml",
        "name = \"closet\"\n[arena]\nwidth = 0.9\nheight = 0.9\n[start]\nx = 0.45\ny = 0.45\n",
    );
    let goal = "[task]\nkind = \"goal\"\n";
    let sampled = "[task.goal]\nsample = true\n";
    let inputs = "[rlnn.network]\ninputs = 11\n";
    for (text, needle) in [
        (
            format!("{goal}{sampled}radius = -0.5\n{inputs}"),
            "task.goal.radius",
        ),
        (
            format!("{goal}max_steps = 0\n{sampled}{inputs}"),
            "task.max_steps",
        ),
        (
            format!("{goal}{sampled}min_distance = 4.0\nmax_distance = 2.0\n{inputs}"),
            "task.goal.min_distance",
        ),
        (
            format!("{goal}{sampled}[rlnn.network]\ninputs = 8\n"),
            "rlnn.network.inputs",
        ),
    ] {
        let cfg = write_in(&dir, "c.toml", &text);
        assert_train_refuses(&cfg, &out, &["c.toml", needle]);
    }
    // Sampled goals on a map with no room for them.
    let cfg = write_in(&dir, "c.toml", GOAL_TASK);
    let result = rlnn(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--map",
        closet.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_usage_error(&result, &["task.goal.sample", "closet"]);
    assert!(!out.exists());
}
