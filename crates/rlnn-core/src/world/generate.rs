//! A seeded generator of random maps whose start pose is always free.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rapier2d::parry::query;
use rapier2d::parry::shape::SharedShape;
use serde::{Deserialize, Serialize};

use super::arena::{Arena, MAX_ARENA_SIDE};
use super::map::{DEFAULT_ROBOT_RADIUS, Map};
use super::obstacle::Obstacle;
use super::pose::{Pose2, RapierPose, Vector};
use crate::{Error, KeyDocs, Real, Result, refuse_if};

/// Parameters of [`generate_map`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct MapGenerator {
    /// Arena width in metres.
    pub width: Real,
    /// Arena height in metres.
    pub height: Real,
    /// Obstacles per map.
    pub obstacles: usize,
    /// Smallest obstacle size (radius, half extent) in metres.
    pub min_size: Real,
    /// Largest obstacle size in metres.
    pub max_size: Real,
    /// Smallest gap between obstacles, walls and the start disc, in metres.
    ///
    /// The default 0.7 m lets the 0.5 m robot pass everywhere.
    pub min_gap: Real,
    /// Robot radius the start is kept clear for (taken from env.robot when training).
    pub robot_radius: Real,
}

impl Default for MapGenerator {
    fn default() -> Self {
        MapGenerator {
            width: 8.0,
            height: 8.0,
            obstacles: 12,
            min_size: 0.2,
            max_size: 0.6,
            min_gap: 0.7,
            robot_radius: DEFAULT_ROBOT_RADIUS,
        }
    }
}

/// The most obstacles a generated map may ask for. Placement tries 2,000 times per obstacle,
/// each try against every obstacle placed, so the cost grows with the square of the count;
/// the paper's room has 15.
pub const MAX_OBSTACLES: usize = 1_000;

/// A random map from `seed`: circles, boxes and convex polygons placed by rejection sampling
/// so that every gap is at least `min_gap`. The same parameters and seed give the same map.
///
/// Fails if the parameters are invalid, or if the obstacles do not fit after many tries.
pub fn generate_map(params: &MapGenerator, seed: u64) -> Result<Map> {
    let g = params;
    g.validate()?;
    let r = g.robot_radius;
    let mut rng = Pcg64::seed_from_u64(seed);
    let start = Pose2 {
        x: rng.random_range(r + g.min_gap..g.width - r - g.min_gap),
        y: rng.random_range(r + g.min_gap..g.height - r - g.min_gap),
        theta: rng.random_range(-std::f32::consts::PI..std::f32::consts::PI),
    };
    let start_disc: (RapierPose, SharedShape) = (
        RapierPose::new(Vector::new(start.x, start.y), 0.0),
        SharedShape::ball(r),
    );
    let mut placed: Vec<(RapierPose, SharedShape)> = vec![start_disc];
    let mut obstacles = Vec::with_capacity(g.obstacles);
    let attempts = 2000 * g.obstacles.max(1);
    for _ in 0..attempts {
        if obstacles.len() == g.obstacles {
            break;
        }
        let size = rng.random_range(g.min_size..=g.max_size);
        let margin = size * 1.5 + g.min_gap;
        if g.width <= 2.0 * margin || g.height <= 2.0 * margin {
            continue;
        }
        let center = [
            rng.random_range(margin..g.width - margin),
            rng.random_range(margin..g.height - margin),
        ];
        let obstacle = random_obstacle(&mut rng, g, size, center);
        let Ok(candidate) = obstacle.to_shape() else {
            continue;
        };
        let aabb = candidate.1.compute_aabb(&candidate.0);
        if aabb.mins.x < g.min_gap
            || aabb.mins.y < g.min_gap
            || aabb.maxs.x > g.width - g.min_gap
            || aabb.maxs.y > g.height - g.min_gap
        {
            continue;
        }
        let clear = placed.iter().all(|(pose, shape)| {
            query::distance(&candidate.0, candidate.1.as_ref(), pose, shape.as_ref())
                .map(|d| d.distance >= g.min_gap)
                .unwrap_or(false)
        });
        if clear {
            placed.push(candidate);
            obstacles.push(obstacle);
        }
    }
    refuse_if(obstacles.len() < g.obstacles, "generator.obstacles", || {
        format!(
            "placed only {} of {} obstacles in a {} x {} m arena with gaps of {} m; ask for fewer or smaller obstacles, or a larger arena",
            obstacles.len(),
            g.obstacles,
            g.width,
            g.height,
            g.min_gap
        )
    })?;
    let map = Map {
        name: format!("generated-{seed}"),
        arena: Arena {
            width: g.width,
            height: g.height,
            wall_thickness: 0.1,
        },
        start,
        starts: Vec::new(),
        goals: Vec::new(),
        obstacles,
    };
    map.validate(&map.name, r)?;
    Ok(map)
}

/// One obstacle of size `size` about `center`: a circle, a box or a convex polygon, drawn from
/// `rng` in that order of its draws.
fn random_obstacle(rng: &mut Pcg64, g: &MapGenerator, size: Real, center: [Real; 2]) -> Obstacle {
    match rng.random_range(0..3) {
        0 => Obstacle::Circle {
            center,
            radius: size,
            motion: None,
        },
        1 => Obstacle::Box {
            center,
            half_extents: [size, rng.random_range(g.min_size..=size)],
            angle: rng.random_range(0.0..std::f32::consts::PI),
            motion: None,
        },
        _ => {
            let n = rng.random_range(3..=6);
            let phase = rng.random_range(0.0..std::f32::consts::TAU);
            let points = (0..n)
                .map(|k| {
                    let a = phase + std::f32::consts::TAU * k as Real / n as Real;
                    [center[0] + size * a.cos(), center[1] + size * a.sin()]
                })
                .collect();
            Obstacle::Polygon {
                points,
                motion: None,
            }
        }
    }
}

impl MapGenerator {
    /// Check every value; errors name the key under `generator.`.
    pub fn validate(&self) -> Result<()> {
        let g = self;
        refuse_if(g.obstacles > MAX_OBSTACLES, "generator.obstacles", || {
            format!("must be at most {MAX_OBSTACLES}, got {}", g.obstacles)
        })?;
        refuse_if(
            !(g.min_size > 0.0 && g.max_size >= g.min_size && g.max_size.is_finite()),
            "generator.min_size",
            || {
                format!(
                    "need 0 < min_size <= max_size, got {} and {}",
                    g.min_size, g.max_size
                )
            },
        )?;
        refuse_if(
            !(g.min_gap >= 0.0 && g.min_gap.is_finite()),
            "generator.min_gap",
            || format!("must be >= 0, got {}", g.min_gap),
        )?;
        let side = MAX_ARENA_SIDE;
        refuse_if(g.width > side || g.height > side, "generator.width", || {
            format!(
                "the arena {} x {} m is larger than {side} m a side",
                g.width, g.height
            )
        })?;
        let r = g.robot_radius;
        if !(g.width.is_finite()
            && g.height.is_finite()
            && g.width > 4.0 * r + 2.0 * g.min_gap
            && g.height > 4.0 * r + 2.0 * g.min_gap)
        {
            return Err(Error::config(
                "generator.width",
                format!(
                    "the arena {} x {} m is too small for the robot and the gap",
                    g.width, g.height
                ),
            ));
        }
        Ok(())
    }
}
