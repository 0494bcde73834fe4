//! ROS `map_server` maps as they come (issue 32): a YAML beside its image is a map in every
//! command that takes one, with no TOML written by hand; `--start` places the robot; a grid too
//! speckled to build is refused before its walls are built, under a 2 GB address-space limit.

use crate::common;

use std::path::{Path, PathBuf};

use common::{assert_usage_error, rlnn, rlnn_ok, write_in};

fn tempdir(name: &str) -> PathBuf {
    common::tempdir("yaml", name)
}

/// `dir/room.yaml` beside `room.pgm`: 40 x 30 cells of 0.1 m, walls one cell thick and a
/// 0.5 m pillar left of the middle.
fn room(dir: &Path) -> String {
    let (w, h) = (40, 30);
    let mut image = format!("P5\n{w} {h}\n255\n").into_bytes();
    for r in 0..h {
        for c in 0..w {
            let wall = r == 0 || r == h - 1 || c == 0 || c == w - 1;
            let pillar = (8..13).contains(&c) && (12..17).contains(&r);
            image.push(if wall || pillar { 0 } else { 254 });
        }
    }
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("room.pgm"), image).unwrap();
    let yaml = "image: room.pgm\nresolution: 0.1\norigin: [-2.0, -1.5, 0.0]\nnegate: 0\n\
                occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n";
    write_in(dir, "room.yaml", yaml).display().to_string()
}

/// `rlnn train --map MAP` with `args` into `dir/run`, which it returns.
fn train_on(map: &str, dir: &Path, args: &[&str]) -> PathBuf {
    let run = dir.join("run");
    let mut command = vec!["train", "--map", map, "--out", run.to_str().unwrap(), "-q"];
    command.extend_from_slice(args);
    rlnn_ok(&command);
    run
}

#[test]
fn a_map_server_yaml_trains_evaluates_renders_and_benches_with_no_toml_written() {
    let dir = tempdir("run");
    let yaml = room(&dir);
    let text = rlnn_ok(&["map", "check", &yaml]);
    assert!(
        text.contains("map        room (valid)")
            && text.contains("arena      4 x 3 m")
            && text.contains("grid       40 x 30 cells of 0.1 m")
            && text.contains("ROS origin [-2, -1.5, 0]"),
        "{text}"
    );
    // The most open cell: the middle of the room's open right part, facing +x.
    assert!(
        text.contains("start      x 2.55 m, y 1.55 m, theta 0 rad"),
        "{text}"
    );
    let run = train_on(&yaml, &dir, &["--epochs", "2", "--steps-per-epoch", "50"]);
    let run_s = run.to_str().unwrap();
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    assert_eq!(metrics.lines().count(), 3, "{metrics}");
    let text = rlnn_ok(&["eval", "--model", run_s, "--steps", "50"]);
    assert!(text.contains("on `room`, 50 greedy steps"), "{text}");
    let gif = dir.join("room.gif");
    rlnn_ok(&common::render_args(&run, &gif, &["--steps", "10"]));
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
    let text = rlnn_ok(&["bench", "env", "--map", &yaml, "--steps", "1000"]);
    assert!(text.contains("1000 steps on `room`"), "{text}");
    let compare = dir.join("compare");
    rlnn_ok(&[
        "compare",
        "--map",
        &yaml,
        "--seeds",
        "1",
        "--epochs",
        "1",
        "--steps-per-epoch",
        "20",
        "--out",
        compare.to_str().unwrap(),
        "-q",
    ]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn start_places_the_robot_and_the_run_keeps_it() {
    let dir = tempdir("start");
    let yaml = room(&dir);
    let run = train_on(
        &yaml,
        &dir,
        &[
            "--start",
            "0.5,2.5,-1.5",
            "--epochs",
            "1",
            "--steps-per-epoch",
            "20",
        ],
    );
    let run_s = run.to_str().unwrap();
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(
        config.contains("[start]\nx = 0.5\ny = 2.5\ntheta = -1.5"),
        "{config}"
    );
    let trajectories = std::fs::read_to_string(run.join("trajectories.csv")).unwrap();
    let first = trajectories.lines().nth(1).expect("a recorded pose");
    assert!(
        first.contains(",0.5,2.5,"),
        "the run starts at --start: {first}"
    );
    rlnn_ok(&["eval", "--model", run_s, "--steps", "10"]);
    // A start in the pillar, outside the grid, or not a pose: one line, exit 2.
    for (start, needles) in [
        ("1.0,1.4", &["start", "wall cell"][..]),
        ("7,1", &["start", "outside the grid"][..]),
        ("1,2,3,4", &["--start", "x,y,theta"][..]),
    ] {
        let out = rlnn(&[
            "train",
            "--map",
            &yaml,
            "--start",
            start,
            "--epochs",
            "1",
            "--out",
            dir.join("refused").to_str().unwrap(),
        ]);
        assert_usage_error(&out, needles);
        assert!(
            !dir.join("refused").exists(),
            "{start}: a refusal leaves no run folder"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_speckled_grid_over_the_wall_box_cap_is_refused_in_one_line_within_2_gb() {
    let dir = tempdir("speckle");
    std::fs::create_dir_all(&dir).unwrap();
    // 8000 x 8000 cells of 0.05 m (400 m a side) of random noise, about 10 million boxes,
    // around a free 2 m square in the middle where the robot could start: without the cap the
    // walls would be built.
    let side = 8000usize;
    let mut image = format!("P5\n{side} {side}\n255\n").into_bytes();
    let mut state = 1u64;
    let open = side / 2 - 20..side / 2 + 20;
    image.extend((0..side * side).map(|i| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let free = open.contains(&(i / side)) && open.contains(&(i % side));
        if !free && state >> 63 == 1 { 0 } else { 254 }
    }));
    std::fs::write(dir.join("noise.pgm"), image).unwrap();
    let yaml = write_in(
        &dir,
        "noise.yaml",
        "image: noise.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    );
    let out = std::process::Command::new("prlimit")
        .args(["--as=2000000000", common::BIN, "map", "check"])
        .arg(&yaml)
        .output()
        .expect("prlimit (util-linux) runs");
    assert_usage_error(&out, &["noise.pgm", "wall boxes", "250000"]);
    let _ = std::fs::remove_dir_all(&dir);
}
