//! One 480-pixel frame of the paper map (the robot mid-room, its rays, a 150-point trail), drawn
//! and read out as RGB; and the same frame of the warehouse, whose movers are drawn each frame.
//! docs/BENCHMARKS.md compares it with the matplotlib frames it replaced (bench/render_frame.py).

use criterion::{Criterion, criterion_group, criterion_main};
use rlnn_core::env::{Env, EnvConfig};
use rlnn_core::render::{FrameRenderer, RobotView};
use rlnn_core::world::Map;

fn frame(c: &mut Criterion) {
    let config = EnvConfig::default();
    for name in ["paper", "warehouse"] {
        let map = Map::builtin(name).unwrap();
        let mut env = Env::new(&map, &config).unwrap();
        env.reset(Some(0));
        let pose = env.pose();
        let distances = env.sensor_distances();
        let trail: Vec<[f32; 2]> = (0..150)
            .map(|i| {
                let a = i as f32 * 0.04;
                [pose.x - 1.0 + a.cos(), pose.y + a.sin()]
            })
            .collect();
        let mut renderer = FrameRenderer::new(
            &map,
            config.robot.radius(),
            &config.sensors.angles_deg,
            config.sensors.range,
            480,
        )
        .unwrap();
        let offsets = vec![[0.1, -0.1]; renderer.mover_origins().len()];
        let mut rgb = Vec::new();
        c.bench_function(&format!("render_frame/{name}/480"), |b| {
            b.iter(|| {
                let robot = RobotView {
                    pose,
                    distances: &distances,
                    trail: &trail,
                };
                renderer.draw(&[robot], &offsets).unwrap();
                renderer.rgb_into(&mut rgb);
                std::hint::black_box(&rgb);
            })
        });
    }
}

criterion_group!(benches, frame);
criterion_main!(benches);
