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

/// The measurements behind two choices of `render/style.rs` and `render/frame.rs`, each pair on
/// one 480 x 480 canvas with tiny-skia alone: eight rays 1.11 px wide (matplotlib's 0.8 pt, a
/// filled stroke outline) against 1 px (a hairline); the body's rim stroked against drawn as a
/// black disc under the body's.
fn parts(c: &mut Criterion) {
    use tiny_skia::{FillRule, LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};
    let mut canvas = Pixmap::new(480, 480).unwrap();
    let id = Transform::identity();
    let (cx, cy) = (240.0f32, 240.0f32);
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    paint.set_color_rgba8(214, 38, 41, 255);
    // Rays of 15 to 61 px, as a robot of 0.25 m sees at 58 px a metre.
    let mut rays = PathBuilder::new();
    for (k, a) in [-90.0f32, -45.0, -12.0, 12.0, 45.0, 90.0, 135.0, -135.0]
        .iter()
        .enumerate()
    {
        let (s, co) = (a.to_radians() + 0.3).sin_cos();
        let r = 14.6 + 46.0 * ((k * 37 % 10) as f32 / 10.0);
        rays.move_to(cx, cy);
        rays.line_to(cx + r * co, cy + r * s);
    }
    let rays = rays.finish().unwrap();
    for (name, width) in [("filled_1.11px", 0.8 * 100.0 / 72.0), ("hairline_1px", 1.0)] {
        let line = Stroke {
            width,
            line_cap: LineCap::Butt,
            ..Stroke::default()
        };
        c.bench_function(&format!("render_parts/rays/{name}"), |b| {
            b.iter(|| canvas.stroke_path(&rays, &paint, &line, id, None))
        });
    }
    let (r, w) = (14.6f32, 100.0f32 / 72.0);
    let disc = PathBuilder::from_circle(cx, cy, r).unwrap();
    let rim = Stroke {
        width: w,
        ..Stroke::default()
    };
    c.bench_function("render_parts/body/stroked_rim", |b| {
        b.iter(|| {
            canvas.fill_path(&disc, &paint, FillRule::Winding, id, None);
            canvas.stroke_path(&disc, &paint, &rim, id, None);
        })
    });
    let outer = PathBuilder::from_circle(cx, cy, r + w / 2.0).unwrap();
    let inner = PathBuilder::from_circle(cx, cy, r - w / 2.0).unwrap();
    c.bench_function("render_parts/body/two_discs", |b| {
        b.iter(|| {
            canvas.fill_path(&outer, &paint, FillRule::Winding, id, None);
            canvas.fill_path(&inner, &paint, FillRule::Winding, id, None);
        })
    });
}

criterion_group!(benches, frame, parts);
criterion_main!(benches);
