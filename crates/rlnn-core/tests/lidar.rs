//! The 2D LiDAR (`[env.sensors] kind = "lidar"`): where its beams point, what it reads in a
//! room whose walls are known, its seeded noise and dropout, the keys it refuses, and a run
//! trained on it.

use crate::common::stop_after;
use rlnn_core::env::{Action, Env, EnvConfig};

use rlnn_core::experiment::{
    Algo, ExperimentConfig, RunOptions, Silent, ValidConfig, files, resume,
};
use rlnn_core::sensors::{SensorConfig, SensorKind};
use rlnn_core::world::{Map, Pose2};

/// An empty square room, `side` metres, the robot (radius 0.25) at its centre.
fn room(side: f32) -> Map {
    let c = side / 2.0;
    let text = format!(
        "name = \"room\"\n[arena]\nwidth = {side}\nheight = {side}\n[start]\nx = {c}\ny = {c}\ntheta = 0.0\n"
    );
    Map::from_toml_str(&text, "room").unwrap()
}

fn lidar_env(map: &Map, sensors: SensorConfig) -> Env {
    let config = EnvConfig {
        sensors,
        ..EnvConfig::default()
    };
    Env::new(map, &config).unwrap()
}

/// The distance from `(x, y)` along `angle` (radians) to the walls of the room `[0, side]^2`,
/// by arithmetic alone: the nearest of the two walls the ray heads for.
fn distance_to_walls(x: f32, y: f32, angle: f32, side: f32) -> f32 {
    let (s, c) = angle.sin_cos();
    let along = |p: f32, d: f32| {
        if d > 1e-9 {
            (side - p) / d
        } else if d < -1e-9 {
            -p / d
        } else {
            f32::INFINITY
        }
    };
    along(x, c).min(along(y, s))
}

#[test]
fn beams_spread_evenly_over_the_fov_centred_on_the_heading() {
    let angles = |beams, fov| SensorConfig::lidar(beams, fov, 5.0).reading_angles_deg();
    // A full circle: 360 / n apart, symmetric about the heading, nothing cast twice at +-180.
    assert_eq!(angles(4, 360.0), vec![-135.0, -45.0, 45.0, 135.0]);
    let full = angles(180, 360.0);
    assert_eq!(full.len(), 180);
    assert_eq!((full[0], full[179]), (-179.0, 179.0));
    for pair in full.windows(2) {
        assert!((pair[1] - pair[0] - 2.0).abs() < 1e-4, "{pair:?}");
    }
    // The gap across the back equals the others, so no direction is cast twice.
    assert!((full[0] + 360.0 - full[179] - 2.0).abs() < 1e-4);
    // A partial fan reaches both edges of its field of view.
    assert_eq!(angles(3, 90.0), vec![-45.0, 0.0, 45.0]);
    assert_eq!(angles(5, 270.0), vec![-135.0, -67.5, 0.0, 67.5, 135.0]);
    // One beam looks straight ahead, whatever the field of view.
    assert_eq!(angles(1, 360.0), vec![0.0]);
    assert_eq!(angles(1, 30.0), vec![0.0]);
    // The observation has one reading per beam.
    let env = lidar_env(&room(6.0), SensorConfig::lidar(37, 200.0, 5.0));
    assert_eq!((env.observation_len(), env.observation().len()), (37, 37));
}

#[test]
fn a_lidar_in_an_empty_square_room_reads_the_analytic_wall_distances() {
    let side = 6.0;
    let map = room(side);
    let sensors = SensorConfig::lidar(64, 360.0, 10.0);
    let angles = sensors.reading_angles_deg();
    let mut env = lidar_env(&map, sensors);
    let mut checked = 0;
    for pose in [
        Pose2::new(3.0, 3.0, 0.0),
        Pose2::new(1.0, 4.5, 0.7),
        Pose2::new(5.2, 0.6, -2.0),
    ] {
        assert!(env.set_pose(pose));
        let distances = env.sensor_distances();
        let observation = env.observation().to_vec();
        for (k, a) in angles.iter().enumerate() {
            let want = distance_to_walls(pose.x, pose.y, pose.theta + a.to_radians(), side);
            // Measured from the centre, a reading is distance / range_m; drawings get the
            // distance from the body's surface.
            assert!(
                (distances[k] - (want - 0.25)).abs() < 1e-3,
                "{pose:?} beam {k}: {} vs {want}",
                distances[k]
            );
            assert!((observation[k] - want / 10.0).abs() < 1e-4);
            checked += 1;
        }
    }
    assert_eq!(checked, 3 * 64);
    // With a range shorter than the walls, beams read their maximum: 1 = nothing hit.
    let mut short = lidar_env(&map, SensorConfig::lidar(16, 360.0, 1.5));
    assert!(short.set_pose(Pose2::new(3.0, 3.0, 0.0)));
    assert!(short.observation().iter().all(|&r| r == 1.0));
    assert!(short.sensor_distances().iter().all(|&d| d == 1.25));
    // Near the east wall the forward beams see it, the others do not.
    assert!(short.set_pose(Pose2::new(5.0, 3.0, 0.0)));
    let front = SensorConfig::lidar(16, 360.0, 1.5)
        .reading_angles_deg()
        .iter()
        .position(|a| a.abs() < 12.0)
        .unwrap();
    let reading = short.observation()[front];
    let a = SensorConfig::lidar(16, 360.0, 1.5).reading_angles_deg()[front];
    let want = distance_to_walls(5.0, 3.0, a.to_radians(), side) / 1.5;
    assert!((reading - want).abs() < 1e-4, "{reading} vs {want}");
}

/// `steps` observations of a LiDAR env seeded with `seed`, turning on the spot.
fn scans(sensors: &SensorConfig, seed: u64, steps: usize) -> Vec<Vec<f32>> {
    let mut env = lidar_env(&room(6.0), sensors.clone());
    let mut out = vec![env.reset(Some(seed)).to_vec()];
    for _ in 0..steps {
        out.push(env.step(Action::LeftRotation).unwrap().0.to_vec());
    }
    out
}

#[test]
fn noise_and_dropout_are_seeded_and_deterministic() {
    let sensors = SensorConfig {
        noise_std: 0.02,
        dropout: 0.3,
        ..SensorConfig::lidar(32, 360.0, 10.0)
    };
    let a = scans(&sensors, 7, 40);
    assert_eq!(a, scans(&sensors, 7, 40), "same seed, same readings");
    assert_ne!(a, scans(&sensors, 8, 40), "another seed, other readings");
    // Every wall is within range, so a reading of 1 is a dropped beam: about 30% of them.
    let readings: Vec<f32> = a.iter().flatten().copied().collect();
    let dropped = readings.iter().filter(|&&r| r == 1.0).count() as f64;
    let share = dropped / readings.len() as f64;
    assert!((0.25..0.35).contains(&share), "{share} of beams dropped");
    assert!(readings.iter().all(|r| (0.0..=1.0).contains(r)));
    // No dropout: the beams all see a wall.
    let clean = scans(&SensorConfig::lidar(32, 360.0, 10.0), 7, 5);
    assert!(clean.iter().flatten().all(|&r| r < 0.5));
    // Dropout 1: every beam reads its maximum.
    let blind = SensorConfig {
        dropout: 1.0,
        ..SensorConfig::lidar(32, 360.0, 10.0)
    };
    assert!(scans(&blind, 7, 5).iter().flatten().all(|&r| r == 1.0));
}

fn error_of(text: &str) -> String {
    ExperimentConfig::from_toml_str(text, "c.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_lidar_keys_are_refused_in_one_line_naming_the_key() {
    let lidar = "[env.sensors]\nkind = \"lidar\"\n";
    let cases = [
        ("beams = 0", "env.sensors.beams"),
        ("beams = 100000", "env.sensors.beams"),
        ("fov_deg = 0.0", "env.sensors.fov_deg"),
        ("fov_deg = nan", "env.sensors.fov_deg"),
        ("fov_deg = 360.5", "env.sensors.fov_deg"),
        ("range_m = 0.0", "env.sensors.range_m"),
        ("range_m = -1.0", "env.sensors.range_m"),
        ("dropout = -0.1", "env.sensors.dropout"),
        ("dropout = 1.5", "env.sensors.dropout"),
        ("noise_std = -1.0", "env.sensors.noise_std"),
        // The IR sensors' keys have no meaning for a LiDAR.
        ("angles_deg = [0.0]", "`angles_deg`"),
        ("range = 0.8", "`range`"),
        ("response = \"linear\"", "`response`"),
        ("beam_rays = 1", "`beam_rays`"),
        ("beam_width_deg = 10.0", "`beam_width_deg`"),
    ];
    for (line, key) in cases {
        let err = error_of(&format!("{lidar}{line}\n"));
        assert!(err.starts_with("c.toml: "), "{line}: {err}");
        assert!(err.contains(key), "{line}: {err}");
        assert!(!err.contains('\n'), "one line: {err}");
    }
    // And a LiDAR's keys under IR sensors, named or by default.
    for table in ["[env.sensors]\n", "[env.sensors]\nkind = \"ir\"\n"] {
        for key in [
            "beams = 16",
            "fov_deg = 90.0",
            "range_m = 2.0",
            "dropout = 0.1",
        ] {
            let err = error_of(&format!("{table}{key}\n"));
            let name = key.split(' ').next().unwrap();
            assert!(err.contains(&format!("`{name}` is a LiDAR's key")), "{err}");
            assert!(!err.contains('\n'), "one line: {err}");
        }
    }
    // At the edges of their ranges, the values are taken.
    let edges = format!(
        "{lidar}beams = 2048\nfov_deg = 360.0\nrange_m = 0.01\ndropout = 1.0\n\
         [rlnn.network]\ninputs = 2048\n"
    );
    ExperimentConfig::from_toml_str(&edges, "c.toml").unwrap();
}

#[test]
fn the_network_takes_one_input_per_beam_and_a_table_over_a_lidar_is_refused_by_its_size() {
    let err = error_of("[env.sensors]\nkind = \"lidar\"\nbeams = 16\n[rlnn.network]\ninputs = 8\n");
    assert!(
        err.contains("rlnn.network.inputs") && err.contains("env.sensors.beams is 16"),
        "{err}"
    );
    for text in ["", "[rlnn.network]\ninputs = 16\n"] {
        let config = ExperimentConfig::from_toml_str(
            &format!("[env.sensors]\nkind = \"lidar\"\nbeams = 16\n{text}"),
            "c.toml",
        )
        .unwrap();
        assert_eq!(config.rlnn.network.inputs, 16);
    }
    // 3 bins over 16 beams: 43046721 states, over the 2^24 cap.
    let err = error_of(
        "algo = \"tabular\"\n[env.sensors]\nkind = \"lidar\"\nbeams = 16\n[rlnn.network]\ninputs = 16\n",
    );
    assert!(
        err.contains("env.sensors.beams") && err.contains("3^16 = 43046721 states"),
        "{err}"
    );
    // A count past u64 is given as a power of ten, not an overflow.
    let err = error_of(
        "algo = \"tabular\"\n[env.sensors]\nkind = \"lidar\"\nbeams = 2048\n[rlnn.network]\ninputs = 2048\n",
    );
    assert!(err.contains("3^2048 = about 10^977 states"), "{err}");
    // A small scan fits a table.
    ExperimentConfig::from_toml_str(
        "algo = \"tabular\"\n[env.sensors]\nkind = \"lidar\"\nbeams = 8\nfov_deg = 180.0\n\
         [rlnn.network]\ninputs = 8\n",
        "c.toml",
    )
    .unwrap();
}

/// The `[env.sensors]` table's lines of a config's TOML.
fn sensors_table(text: &str) -> &str {
    let table = text.split("[env.sensors]\n").nth(1).unwrap();
    table.split("\n\n").next().unwrap()
}

#[test]
fn an_ir_config_writes_no_lidar_key_and_a_lidar_config_no_ir_key() {
    let ir = ExperimentConfig::default().to_toml_string();
    assert_eq!(
        sensors_table(&ir),
        "angles_deg = [90.0, 45.0, 12.5, -12.5, -45.0, -90.0, -167.5, 167.5]\nrange = 0.8\n\
         response = \"linear\"\nnoise_std = 0.0\nbeam_rays = 3\nbeam_width_deg = 30.0"
    );
    let mut config = ExperimentConfig::default();
    config.env.sensors = SensorConfig {
        noise_std: 0.01,
        dropout: 0.05,
        ..SensorConfig::lidar(24, 270.0, 3.5)
    };
    config.rlnn.network.inputs = 24;
    let text = config.to_toml_string();
    assert_eq!(
        sensors_table(&text),
        "kind = \"lidar\"\nbeams = 24\nfov_deg = 270.0\nrange_m = 3.5\nnoise_std = 0.01\ndropout = 0.05"
    );
    let back = ExperimentConfig::from_toml_str(&text, "back").unwrap();
    assert_eq!(back.into_inner(), config);
    assert_eq!(config.env.sensors.kind, SensorKind::Lidar);
}

/// A short RLNN run on a 16-beam LiDAR with noise and dropout.
fn lidar_run() -> ValidConfig {
    let mut config = ExperimentConfig {
        seed: 4,
        epochs: 3,
        steps_per_epoch: 200,
        checkpoint_every: 2,
        algo: Algo::Rlnn,
        ..ExperimentConfig::default()
    };
    config.env.sensors = SensorConfig {
        noise_std: 0.02,
        dropout: 0.05,
        ..SensorConfig::lidar(16, 360.0, 3.0)
    };
    config.rlnn.network.inputs = 16;
    ValidConfig::new(config).unwrap()
}

fn into(dir: &std::path::Path) -> RunOptions {
    RunOptions {
        out: Some(dir.to_path_buf()),
        overwrite: false,
        ..RunOptions::default()
    }
}

/// [`lidar_run`] trained into `dir`.
fn train_lidar(dir: &std::path::Path) {
    rlnn_core::experiment::train(&lidar_run(), &into(dir), &mut Silent).unwrap();
}

#[test]
fn an_rlnn_run_on_a_16_beam_lidar_is_bit_identical_twice() {
    let root = std::env::temp_dir().join(format!("rlnn-lidar-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (a, b) = (root.join("a"), root.join("b"));
    train_lidar(&a);
    train_lidar(&b);
    for name in [files::METRICS, files::MODEL, files::CONFIG] {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(!x.is_empty(), "{name} is empty");
        assert!(x == y, "{name} differs between two runs of one seed");
    }
    let config = std::fs::read_to_string(a.join(files::CONFIG)).unwrap();
    assert!(config.contains("kind = \"lidar\"") && !config.contains("angles_deg"));
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_lidar_run_stopped_after_an_epoch_resumes_bit_identically() {
    let root = std::env::temp_dir().join(format!("rlnn-lidar-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (whole, parts) = (root.join("whole"), root.join("parts"));
    train_lidar(&whole);
    // Stopped after epoch 2 (a checkpoint): the dropout and noise draws come from the robot's
    // RNG, which the checkpoint keeps.
    let mut stop = stop_after(2);
    let err = rlnn_core::experiment::train(&lidar_run(), &into(&parts), &mut stop).unwrap_err();
    assert!(
        err.to_string().contains("interrupted after epoch 2"),
        "{err}"
    );
    resume(&parts, &mut Silent).unwrap();
    for name in [files::METRICS, files::MODEL, files::TRAJECTORIES] {
        assert!(
            std::fs::read(whole.join(name)).unwrap() == std::fs::read(parts.join(name)).unwrap(),
            "{name} differs after the resume"
        );
    }
    let _ = std::fs::remove_dir_all(&root);
}
