//! Env stepping cost: the paper map (one env, continuous actions, 64 in turn, 64 as a `VecEnv`, a
//! 180-beam LiDAR), and random maps of 10 to 10,000 obstacles (the BVH should
//! keep the cost far below linear in the obstacle count).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::VecEnv;
use rlnn_core::env::{Action, ActionConfig, ContinuousMode, Env, EnvConfig};
use rlnn_core::sensors::SensorConfig;
use rlnn_core::world::{Arena, Map, Obstacle, Pose2};

fn random_actions(n: usize) -> Vec<Action> {
    let mut rng = Pcg64::seed_from_u64(1);
    (0..n)
        .map(|_| Action::ALL[rng.random_range(0..5)])
        .collect()
}

/// `count` obstacles (alternating discs and boxes) on a 1.4 m lattice, the robot in a free
/// corner: the density of the paper map at any size, built without rejection sampling.
fn lattice_map(count: usize) -> Map {
    let per_row = (count as f32).sqrt().ceil() as usize;
    let side = 1.4 * (per_row + 1) as f32;
    let obstacles = (0..count)
        .map(|k| {
            let center = [
                1.4 * (1 + k % per_row) as f32,
                1.4 * (1 + k / per_row) as f32,
            ];
            if k % 2 == 0 {
                Obstacle::Circle {
                    center,
                    radius: 0.3,
                    motion: None,
                }
            } else {
                Obstacle::Box {
                    center,
                    half_extents: [0.3, 0.2],
                    angle: 0.4,
                    motion: None,
                }
            }
        })
        .collect();
    let map = Map {
        name: format!("lattice-{count}"),
        arena: Arena {
            width: side,
            height: side,
            wall_thickness: 0.1,
        },
        start: Pose2::new(0.7, 0.7, 0.8),
        starts: Vec::new(),
        goals: Vec::new(),
        obstacles,
    };
    map.validate(&map.name, 0.25).expect("lattice map is valid");
    map
}

fn bench_env(c: &mut Criterion) {
    let actions = random_actions(4096);
    let mut group = c.benchmark_group("env_step");
    group.throughput(Throughput::Elements(1));
    let paper = Map::builtin("paper").unwrap();
    let mut env = Env::new(&paper, &EnvConfig::default()).unwrap();
    let mut i = 0;
    group.bench_function("paper", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            std::hint::black_box(env.step(actions[i]).unwrap().1.reward)
        })
    });
    // Continuous wheel commands driving the same motions as `paper` (each pattern's wheel speeds
    // over max_wheel_speed): the same trajectory, so the two cases differ by the continuous
    // path's own cost (the "at most 10% over discrete").
    let continuous = EnvConfig {
        actions: ActionConfig::continuous(ContinuousMode::Wheels),
        ..EnvConfig::default()
    };
    let mut env = Env::new(&paper, &continuous).unwrap();
    let max = continuous.actions.max_wheel_speed;
    let commands: Vec<[f32; 2]> = actions
        .iter()
        .map(|&a| continuous.robot.wheel_speeds.of(a).map(|w| w / max))
        .collect();
    group.bench_function("paper_continuous", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            std::hint::black_box(env.step_continuous(commands[i]).unwrap().1.reward)
        })
    });
    // 64 worlds stepped in turn on one thread, as one shard of a VecEnv: per-world cost when the
    // worlds do not all fit in cache at once.
    let mut worlds: Vec<Env> = (0..64)
        .map(|_| Env::new(&paper, &EnvConfig::default()).unwrap())
        .collect();
    group.throughput(Throughput::Elements(64));
    group.bench_function("paper_64_worlds", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            let mut total = 0.0;
            for (k, env) in worlds.iter_mut().enumerate() {
                total += env.step(actions[(i + k) & 4095]).unwrap().1.reward;
            }
            std::hint::black_box(total)
        })
    });
    // The same 64 worlds as one VecEnv: chunks stepped on every core, readings gathered.
    let mut vec = VecEnv::new(&paper, &EnvConfig::default(), 64, 0).unwrap();
    group.bench_function("paper_vec_env_64", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            let batch = (0..64).map(|k| actions[(i + k) & 4095]).collect();
            vec.step(batch, None).unwrap();
            std::hint::black_box(vec.gather())
        })
    });
    group.throughput(Throughput::Elements(1));
    // A 180-beam, 360-degree, 5 m LiDAR on the paper map (the LiDAR speed case, also
    // `rlnn bench env --config bench/lidar_paper.toml`): one gathering query per scan.
    let lidar = EnvConfig {
        sensors: SensorConfig::lidar(180, 360.0, 5.0),
        ..EnvConfig::default()
    };
    let mut env = Env::new(&paper, &lidar).unwrap();
    group.bench_function("paper_lidar_180", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            std::hint::black_box(env.step(actions[i]).unwrap().1.reward)
        })
    });
    for count in [10usize, 100, 1000, 10_000] {
        let map = lattice_map(count);
        let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
        group.bench_with_input(BenchmarkId::new("obstacles", count), &count, |b, _| {
            b.iter(|| {
                i = (i + 1) & 4095;
                std::hint::black_box(env.step(actions[i]).unwrap().1.reward)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_env);
criterion_main!(benches);
