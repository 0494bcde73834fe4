//! IR sensors: known distances to a wall or a disc read back, out of range reads 1.0, the back
//! sensors see behind, both response curves stay in [0, 1].

use rlnn_core::env::{Env, EnvConfig};
use rlnn_core::sensors::{SensorResponse, normalise};
use rlnn_core::world::{Map, Pose2};

fn room(obstacles: &str) -> Map {
    let text = format!(
        "name = \"room\"\n[arena]\nwidth = 6.0\nheight = 6.0\n[start]\nx = 3.0\ny = 3.0\ntheta = 0.0\n{obstacles}"
    );
    Map::from_toml_str(&text, "room").unwrap()
}

/// Ideal single-ray sensors: the geometry below is checked along each sensor's one ray.
fn ray_config() -> EnvConfig {
    let mut config = EnvConfig::default();
    config.sensors.beam_rays = 1;
    config
}

fn env(map: &Map) -> Env {
    Env::new(map, &ray_config()).unwrap()
}

/// Index of each default sensor: 0 left (90), 2 and 3 front, 5 right, 6 and 7 back.
#[test]
fn front_sensors_read_the_distance_to_a_wall() {
    let map = room("");
    let mut env = env(&map);
    // Facing +x, 0.5 m from the body's surface to the right-hand wall at x = 6.
    assert!(env.set_pose(Pose2::new(6.0 - 0.25 - 0.5, 3.0, 0.0)));
    let d = env.sensor_distances();
    // Front sensors at +-12.5 degrees: the wall is 0.5 m away along the heading, so along the
    // ray the distance is (0.5 + r) / cos(12.5 deg) - r.
    let expected = (0.75 / 12.5f32.to_radians().cos()) - 0.25;
    for i in [2, 3] {
        assert!(
            (d[i] - expected).abs() < 1e-4,
            "sensor {i}: {} vs {expected}",
            d[i]
        );
        assert!((env.observation()[i] - expected / 0.8).abs() < 1e-4);
    }
    // The side sensors look along the wall and the back ones away: nothing within 0.8 m.
    for i in [0, 5, 6, 7] {
        assert_eq!(env.observation()[i], 1.0, "sensor {i}");
    }
}

#[test]
fn sensors_read_a_disc_at_a_known_distance() {
    let map = room("[[obstacles]]\nshape = \"circle\"\ncenter = [4.3, 3.0]\nradius = 0.5\n");
    let mut env = env(&map);
    // Facing the disc: centre 1.3 m away, so the surfaces are 1.3 - 0.5 - 0.25 = 0.55 m apart.
    // At 12.5 degrees the ray meets the disc slightly further along.
    let d = env.sensor_distances();
    let along = |bearing: f32| {
        // Ray from the centre along `bearing` against the circle (closed form, test only).
        let (s, c) = bearing.to_radians().sin_cos();
        let (ox, oy) = (3.0 - 4.3, 0.0);
        let b = ox * c + oy * s;
        let disc = b * b - (ox * ox + oy * oy - 0.25);
        -b - disc.sqrt() - 0.25
    };
    assert!(
        (d[2] - along(12.5)).abs() < 1e-4,
        "{} vs {}",
        d[2],
        along(12.5)
    );
    assert!((d[3] - along(-12.5)).abs() < 1e-4);
    assert!((along(0.0) - 0.55).abs() < 1e-5);
}

#[test]
fn back_sensors_see_behind() {
    let map = room("");
    let mut env = env(&map);
    // Back to the left wall at x = 0, 0.3 m from it; facing +x.
    assert!(env.set_pose(Pose2::new(0.25 + 0.3, 3.0, 0.0)));
    let d = env.sensor_distances();
    let expected = 0.55 / 167.5f32.to_radians().cos().abs() - 0.25;
    for i in [6, 7] {
        assert!(
            (d[i] - expected).abs() < 1e-4,
            "sensor {i}: {} vs {expected}",
            d[i]
        );
    }
    for (i, &distance) in d[..6].iter().enumerate() {
        assert_eq!(distance, 0.8, "front/side sensor {i} must see nothing");
    }
}

#[test]
fn side_sensors_and_rotation() {
    let map = room("");
    let mut env = env(&map);
    // Facing +y, the right-hand wall is on the robot's right: sensor 5 (-90 degrees).
    assert!(env.set_pose(Pose2::new(
        6.0 - 0.25 - 0.4,
        3.0,
        std::f32::consts::FRAC_PI_2
    )));
    let d = env.sensor_distances();
    assert!((d[5] - 0.4).abs() < 1e-4, "{}", d[5]);
    assert_eq!(d[0], 0.8);
}

#[test]
fn response_curves_map_range_to_unit_interval() {
    for response in [SensorResponse::Linear, SensorResponse::InverseSquare] {
        assert_eq!(normalise(response, 0.0, 0.8), 0.0);
        assert!((normalise(response, 0.8, 0.8) - 1.0).abs() < 1e-6);
        let mut last = -1.0;
        for k in 0..=80 {
            let v = normalise(response, k as f32 * 0.01, 0.8);
            assert!(
                (0.0..=1.0).contains(&v) && v >= last,
                "{response:?} not monotone at {k}"
            );
            last = v;
        }
    }
    // The IR-like curve changes faster near obstacles than far.
    let near = normalise(SensorResponse::InverseSquare, 0.1, 0.8)
        - normalise(SensorResponse::InverseSquare, 0.0, 0.8);
    let far = normalise(SensorResponse::InverseSquare, 0.8, 0.8)
        - normalise(SensorResponse::InverseSquare, 0.7, 0.8);
    assert!(near > 5.0 * far);
}

#[test]
fn noise_is_seeded_and_bounded() {
    let map = room("[[obstacles]]\nshape = \"circle\"\ncenter = [4.2, 3.0]\nradius = 0.3\n");
    let mut config = ray_config();
    config.sensors.noise_std = 0.05;
    let mut a = Env::new(&map, &config).unwrap();
    let mut b = Env::new(&map, &config).unwrap();
    let oa = a.reset(Some(7)).to_vec();
    let ob = b.reset(Some(7)).to_vec();
    assert_eq!(oa, ob);
    let oc = b.reset(Some(8)).to_vec();
    assert_ne!(oa, oc);
    assert!(oa.iter().all(|v| (0.0..=1.0).contains(v)));
    // The noisy front reading differs from the clean one.
    let clean = Env::new(&map, &ray_config())
        .unwrap()
        .observation()
        .to_vec();
    assert_ne!(clean[2], oa[2]);
}

#[test]
fn a_cone_sees_a_corner_between_two_rays() {
    // A small disc at 30 degrees, between the 12.5 and 45 degree rays, close to the body.
    let (bearing, dist) = (30f32.to_radians(), 0.25 + 0.2 + 0.08);
    let (cx, cy) = (3.0 + dist * bearing.cos(), 3.0 + dist * bearing.sin());
    let map = room(&format!(
        "[[obstacles]]\nshape = \"circle\"\ncenter = [{cx}, {cy}]\nradius = 0.08\n"
    ));
    let single = Env::new(&map, &ray_config()).unwrap();
    assert!(
        single.observation().iter().all(|r| *r == 1.0),
        "single rays miss it: {:?}",
        single.observation()
    );
    let cone = Env::new(&map, &EnvConfig::default()).unwrap();
    let (beam, width) = (
        cone.config().sensors.beam_rays,
        cone.config().sensors.beam_width_deg,
    );
    assert_eq!((beam, width), (3, 30.0), "the documented default cone");
    // The 45 degree sensor's cone spans 30..60 degrees: its edge ray hits the disc's centre line.
    let seen = cone.observation()[1];
    assert!((seen - 0.2 / 0.8).abs() < 0.01, "cone reading {seen}");
}
