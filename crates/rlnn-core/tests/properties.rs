//! Property tests: on random maps under random actions the robot never ends a step overlapping
//! anything, readings stay in [0, 1], and nothing panics.
//!
//! Some drawn maps cannot be generated (too many obstacles for the gap asked); those cases are
//! counted and skipped, and the test fails unless most cases did build a map and drive in it.

use std::sync::atomic::{AtomicU32, Ordering};

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rlnn_core::env::{Action, Env, EnvConfig};
use rlnn_core::world::{MapGenerator, generate_map};

const CASES: u32 = 48;

#[test]
fn robot_never_overlaps_and_readings_stay_in_range() {
    let driven = AtomicU32::new(0);
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        failure_persistence: None,
        ..Config::default()
    });
    let cases = (
        0u64..10_000,
        0usize..25,
        proptest::collection::vec(0usize..5, 200..600),
        prop_oneof![Just(0.0f32), 0.0f32..0.3],
    );
    runner
        .run(&cases, |(seed, obstacles, actions, noise)| {
            let params = MapGenerator {
                obstacles,
                min_gap: 0.3,
                ..MapGenerator::default()
            };
            let Ok(map) = generate_map(&params, seed) else {
                return Ok(());
            };
            let mut config = EnvConfig::default();
            config.sensors.noise_std = noise;
            let mut env = Env::new(&map, &config).unwrap();
            for a in actions {
                let (obs, out) = env.step(Action::ALL[a]).unwrap();
                prop_assert!(obs.iter().all(|v| (0.0..=1.0).contains(v)), "{obs:?}");
                prop_assert!(
                    env.robot_fits(out.pose),
                    "ended inside something at {:?}",
                    out.pose
                );
                prop_assert!(out.pose.x.is_finite() && out.pose.y.is_finite());
            }
            driven.fetch_add(1, Ordering::Relaxed);
            Ok(())
        })
        .unwrap();
    // Up to 24 obstacles with 0.3 m gaps fit the generator's default arena nearly always.
    let driven = driven.into_inner();
    assert!(
        driven >= CASES * 3 / 4,
        "only {driven} of {CASES} cases built a map and drove in it"
    );
}
