//! Several robots in one world (issue 16): robot-steps per second of `Swarm::step` for 1 to 64
//! robots with random actions, in a square hall with a start every 1.5 m and a pillar between
//! every four starts, sized to the robot count so each robot has the same room. The goal: at
//! 4 robots, at least half the per-robot rate of 1.
//!
//! `cargo bench -p rlnn-core --bench swarm_step`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::env::{Action, EnvConfig};
use rlnn_core::swarm::Swarm;
use rlnn_core::world::Map;

const SPACING: f32 = 1.5;
const STEPS: usize = 1000;

/// A hall of `robots` starts on a lattice 1.5 m apart, pillars between them.
fn hall(robots: usize) -> Map {
    let side = (robots as f32).sqrt().ceil() as usize;
    let extent = SPACING * (side as f32 + 1.0);
    let mut text =
        format!("name = \"hall{robots}\"\n[arena]\nwidth = {extent}\nheight = {extent}\n");
    for k in 0..robots {
        let (x, y) = (
            SPACING * (1 + k % side) as f32,
            SPACING * (1 + k / side) as f32,
        );
        text += &format!("[[starts]]\nx = {x}\ny = {y}\ntheta = {}\n", k as f32 * 0.7);
    }
    for i in 0..side.saturating_sub(1) {
        for j in 0..side.saturating_sub(1) {
            let (x, y) = (SPACING * (1.5 + i as f32), SPACING * (1.5 + j as f32));
            text +=
                &format!("[[obstacles]]\nshape = \"circle\"\ncenter = [{x}, {y}]\nradius = 0.2\n");
        }
    }
    Map::from_toml_str(&text, "hall").expect("a valid hall")
}

fn swarm_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("swarm_step");
    for robots in [1, 2, 4, 8, 16, 32, 64] {
        let map = hall(robots);
        let mut swarm = Swarm::new(&map, &EnvConfig::default(), robots).unwrap();
        let mut rng = Pcg64::seed_from_u64(0);
        let actions: Vec<Vec<usize>> = (0..STEPS)
            .map(|_| {
                (0..robots)
                    .map(|_| rng.random_range(0..Action::COUNT))
                    .collect()
            })
            .collect();
        group.throughput(Throughput::Elements((robots * STEPS) as u64));
        group.bench_function(BenchmarkId::from_parameter(robots), |b| {
            b.iter(|| {
                for a in &actions {
                    swarm.step(a).unwrap();
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, swarm_step);
criterion_main!(benches);
