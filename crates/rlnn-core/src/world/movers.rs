//! Moving obstacles in the world: each a rapier kinematic (position-based) body, moved once per
//! control step, its collider and its leaf of the movers' BVH refreshed so that the robot's ray
//! casts and overlap test see it where it is.
//!
//! Waypoint movers are placed in closed form from the step count; bounce and random-walk movers
//! advance by parry shape casts against the static colliders (walls, static obstacles) and the
//! robot's start disc, reflecting their velocity about the normal at each hit. Movers pass
//! through one another, so each step's moves are independent of the order they are made in.

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use rapier2d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier2d::parry::query::{self, ShapeCastOptions};
use rapier2d::parry::shape::Ball;
use rapier2d::prelude::{ColliderHandle, QueryFilter, RigidBodyHandle};
use serde::{Deserialize, Serialize};

use super::motion::{Motion, WaypointPath};
use super::{Map, Pose2, RapierPose, Vector, World};
use crate::Real;
use crate::hash::stream_seed;

/// The movers' random stream of an env seed (random-walk headings), apart from the sensor
/// noise's so that adding a mover never changes the noise.
const MOVER_STREAM: u64 = 4;

/// The gap a reflecting mover keeps from what it bounces off, in metres: parry's casts stop
/// this short of contact, so the next cast starts clear of the surface it left.
const SKIN: Real = 1e-4;

/// Reflections resolved within one step; a mover wedged in a corner stops for the rest of it.
const MAX_REFLECTIONS: usize = 4;

/// How far a mover may go before its BVH leaf is refreshed, in metres. Each leaf holds the
/// mover's box loosened by this much (as rapier's broad phase loosens its boxes), so most steps
/// move colliders without touching the tree; every query still tests the exact shape where it
/// is, so what a ray or the robot meets is the same.
pub(super) const LEAF_MARGIN: Real = 0.1;

/// Rounding room kept inside [`LEAF_MARGIN`]: a box computed at a shifted pose may differ from
/// the shifted box by a few ulps.
const LEAF_SLACK: Real = 1e-4;

/// How far beyond a reflecting mover's swept box its look-up for static colliders reaches, in
/// metres. A look-up that finds nothing leaves a box known clear of them (the static tree never
/// changes), and moves inside it need no look-up.
const CLEAR_MARGIN: Real = 0.25;

/// Where one mover is and how fast it goes: what a checkpoint keeps of it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoverState {
    /// Its reference point `[x, y]`.
    pub position: [Real; 2],
    /// Its velocity `[vx, vy]` in m/s (bounce and random walk; zero for waypoints).
    pub velocity: [Real; 2],
}

/// The state of all the movers of a world: steps since the last reset, the random-walk RNG,
/// and each mover's position and velocity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoversState {
    /// Steps since the last reset (the clock of the waypoint paths).
    pub ticks: u64,
    /// The random-walk heading RNG.
    pub rng: Pcg64,
    /// One per mover, in obstacle order.
    pub movers: Vec<MoverState>,
}

/// A moving obstacle as the world holds it.
pub(super) struct Mover {
    /// Its index among the map's obstacles.
    obstacle: usize,
    body: RigidBodyHandle,
    collider: ColliderHandle,
    /// The collider's pose when the reference point is at `origin`.
    base: RapierPose,
    origin: [Real; 2],
    motion: Motion,
    path: Option<WaypointPath>,
    state: MoverState,
    /// The position its BVH leaf was last computed at (`None`: the leaf is stale).
    leaf_at: Option<[Real; 2]>,
    /// A box known to meet no static collider (bounce and random walk).
    clear: Option<Aabb>,
}

impl Mover {
    pub(super) fn new(
        obstacle: usize,
        body: RigidBodyHandle,
        collider: ColliderHandle,
        base: RapierPose,
        origin: [Real; 2],
        motion: Motion,
    ) -> Mover {
        let path = match &motion {
            Motion::Waypoints { points, mode, .. } => Some(WaypointPath::new(points, *mode)),
            _ => None,
        };
        Mover {
            obstacle,
            body,
            collider,
            base,
            origin,
            motion,
            path,
            state: MoverState {
                position: origin,
                velocity: [0.0; 2],
            },
            leaf_at: None,
            clear: None,
        }
    }

    /// Whether the BVH leaf computed at `leaf_at` still holds the mover where it is now.
    fn leaf_holds(&self) -> bool {
        leaf_holds(self.leaf_at, self.state.position)
    }

    /// The collider's pose with the reference point at `position`.
    fn pose_at(&self, position: [Real; 2]) -> RapierPose {
        // The base pose moved, its rotation kept as it is (rebuilding it from the angle would
        // cost an atan2 and a sin_cos per mover and step).
        let mut pose = self.base;
        pose.translation += Vector::new(position[0] - self.origin[0], position[1] - self.origin[1]);
        pose
    }
}

/// Whether a leaf loosened by [`LEAF_MARGIN`], computed with its shape at `leaf_at` (`None`:
/// never), still holds the shape moved (not turned) to `position`.
pub(super) fn leaf_holds(leaf_at: Option<[Real; 2]>, position: [Real; 2]) -> bool {
    leaf_at.is_some_and(|[x, y]| {
        (position[0] - x).abs().max((position[1] - y).abs()) <= LEAF_MARGIN - LEAF_SLACK
    })
}

/// The movers of a world, with what their steps share.
pub(super) struct Movers {
    pub(super) list: Vec<Mover>,
    ticks: u64,
    rng: Pcg64,
    /// The robots' start discs (`[start]` and every `[[starts]]`), which reflecting movers
    /// bounce off (a reset lands on them).
    starts: Vec<(RapierPose, Ball)>,
}

impl Movers {
    pub(super) fn new(list: Vec<Mover>, map: &Map, robot_radius: Real) -> Movers {
        let disc = |start: &Pose2| (start.to_rapier(), Ball::new(robot_radius));
        Movers {
            list,
            ticks: 0,
            rng: Pcg64::seed_from_u64(0),
            starts: std::iter::once(&map.start)
                .chain(&map.starts)
                .map(disc)
                .collect(),
        }
    }
}

impl World {
    /// Number of moving obstacles.
    pub fn mover_count(&self) -> usize {
        self.movers.list.len()
    }

    /// Each moving obstacle's index among the map's obstacles and its reference point now.
    pub fn mover_positions(&self) -> impl Iterator<Item = (usize, [Real; 2])> + '_ {
        self.movers
            .list
            .iter()
            .map(|m| (m.obstacle, m.state.position))
    }

    /// Put every mover back where the map places it and restart the clock; `Some(seed)`
    /// reseeds the random walks (from the env's seed, through their own stream). Random walks
    /// draw a new heading.
    pub fn reset_movers(&mut self, seed: Option<u64>) {
        if self.movers.list.is_empty() {
            return;
        }
        if let Some(seed) = seed {
            self.movers.rng = Pcg64::seed_from_u64(stream_seed(seed, MOVER_STREAM));
        }
        self.movers.ticks = 0;
        let Movers { list, rng, .. } = &mut self.movers;
        for mover in list.iter_mut() {
            let velocity = match mover.motion {
                Motion::Waypoints { .. } => [0.0; 2],
                Motion::Bounce { velocity } => velocity,
                Motion::RandomWalk { speed, .. } => {
                    let heading = rng.random_range(0.0..std::f32::consts::TAU);
                    [speed * heading.cos(), speed * heading.sin()]
                }
            };
            mover.state = MoverState {
                position: mover.origin,
                velocity,
            };
            mover.leaf_at = None;
        }
        self.place_movers();
    }

    /// Advance every mover by `dt` seconds (one control step).
    pub fn advance_movers(&mut self, dt: Real) {
        if self.movers.list.is_empty() {
            return;
        }
        self.movers.ticks += 1;
        let ticks = self.movers.ticks;
        // All moves are worked out first, against the static colliders only (movers pass
        // through one another), then written.
        let statics = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            QueryFilter::default(),
        );
        let Movers {
            list, rng, starts, ..
        } = &mut self.movers;
        for mover in list.iter_mut() {
            let shape = self.colliders[mover.collider].shape();
            mover.state = match mover.motion {
                Motion::Waypoints { speed, .. } => {
                    let travelled = ticks as f64 * dt as f64 * speed as f64;
                    MoverState {
                        position: mover
                            .path
                            .as_ref()
                            .expect("waypoint movers have a path")
                            .position_at(travelled),
                        velocity: [0.0; 2],
                    }
                }
                Motion::Bounce { .. } => {
                    let velocity = mover.state.velocity;
                    reflect_along(mover, velocity, dt, &statics, starts, shape)
                }
                Motion::RandomWalk { speed, turn_sd_deg } => {
                    let [vx, vy] = mover.state.velocity;
                    let noise: Real = StandardNormal.sample(rng);
                    let (sin, cos) = (noise * turn_sd_deg.to_radians() * dt.sqrt()).sin_cos();
                    // The velocity turned by the draw, rescaled so rounding never drifts the speed.
                    let (wx, wy) = (cos * vx - sin * vy, sin * vx + cos * vy);
                    let scale = speed / wx.hypot(wy);
                    reflect_along(mover, [wx * scale, wy * scale], dt, &statics, starts, shape)
                }
            };
        }
        self.place_movers();
    }

    /// The movers' state, to save; `None` in a world without movers.
    pub fn movers_state(&self) -> Option<MoversState> {
        (!self.movers.list.is_empty()).then(|| MoversState {
            ticks: self.movers.ticks,
            rng: self.movers.rng.clone(),
            movers: self.movers.list.iter().map(|m| m.state).collect(),
        })
    }

    /// Continue from a saved [`MoversState`] (of a world of the same map); a state of another
    /// number of movers is ignored.
    pub fn restore_movers(&mut self, state: &MoversState) {
        if state.movers.len() != self.movers.list.len() {
            return;
        }
        self.movers.ticks = state.ticks;
        self.movers.rng = state.rng.clone();
        for (mover, saved) in self.movers.list.iter_mut().zip(&state.movers) {
            mover.state = *saved;
            mover.leaf_at = None;
        }
        self.place_movers();
    }

    /// Write each mover's state into its body and its collider, and refresh the BVH leaves of
    /// those that left their loosened boxes.
    fn place_movers(&mut self) {
        let mut refit = false;
        for mover in &mut self.movers.list {
            let pose = mover.pose_at(mover.state.position);
            // The body's target (a physics step, which scripted motion never takes, would move
            // it there); `set_position` would also recompute its mass properties every step.
            self.bodies[mover.body].set_next_kinematic_position(pose);
            // What the queries see.
            let collider = &mut self.colliders[mover.collider];
            collider.set_position(pose);
            if !mover.leaf_holds() {
                let aabb = collider.compute_aabb().loosened(LEAF_MARGIN);
                self.mover_bvh.insert_or_update_partially(
                    aabb,
                    mover.collider.into_raw_parts().0,
                    0.0,
                );
                mover.leaf_at = Some(mover.state.position);
                refit = true;
            }
        }
        if refit {
            // In place: the tree's shape stays as built, and queries stay exact whatever it is.
            self.mover_bvh.refit_without_opt();
        }
    }
}

/// The state after `dt` seconds of straight motion at `velocity` from the mover's position,
/// reflected off the static colliders and the start discs at each contact.
fn reflect_along(
    mover: &mut Mover,
    velocity: [Real; 2],
    dt: Real,
    statics: &rapier2d::prelude::QueryPipeline<'_>,
    starts: &[(RapierPose, Ball)],
    shape: &dyn rapier2d::parry::shape::Shape,
) -> MoverState {
    let mut position = Vector::new(mover.state.position[0], mover.state.position[1]);
    let mut v = Vector::new(velocity[0], velocity[1]);
    let mut remaining = dt;
    for _ in 0..MAX_REFLECTIONS {
        if remaining <= 0.0 {
            break;
        }
        let from = mover.pose_at([position.x, position.y]);
        let options = ShapeCastOptions {
            max_time_of_impact: remaining,
            target_distance: SKIN,
            stop_at_penetration: false,
            compute_impact_geometry_on_penetration: true,
        };
        // Most steps meet nothing: one look-up of the box the move sweeps spares the casts,
        // whose BVH descent costs more than the rest of the step.
        let box_now = shape.compute_aabb(&from);
        let mut swept = box_now.merged(&box_now.translated(v * remaining));
        swept.loosen(2.0 * SKIN);
        let clear = mover.clear.is_some_and(|c| c.contains(&swept)) || {
            let around = swept.loosened(CLEAR_MARGIN);
            let clear = statics.intersect_aabb_conservative(around).next().is_none();
            mover.clear = clear.then_some(around);
            // Nothing near, or something near but perhaps not in the way.
            clear || statics.intersect_aabb_conservative(swept).next().is_none()
        };
        let wall = if clear {
            None
        } else {
            statics
                .cast_shape(&from, v, shape, options)
                .map(|(_, hit)| (hit.time_of_impact, hit.normal1))
        };
        let disc = starts
            .iter()
            .filter(|(at, ball)| swept.intersects(&ball.aabb(at)))
            .filter_map(|(at, ball)| {
                query::cast_shapes(&from, v, shape, at, Vector::ZERO, ball, options)
                    .ok()
                    .flatten()
                    // The disc's normal is in the mover's frame, which turns by its fixed
                    // rotation.
                    .map(|hit| (hit.time_of_impact, from.rotation * hit.normal2))
            })
            // The first disc met; the earlier of equal times, so the order is the map's.
            .fold(None, |best: Option<(Real, Vector)>, hit| match best {
                Some(b) if b.0 <= hit.0 => Some(b),
                _ => Some(hit),
            });
        let hit = match (wall, disc) {
            (Some(a), Some(b)) => Some(if b.0 < a.0 { b } else { a }),
            (a, b) => a.or(b),
        };
        match hit {
            None => {
                position += v * remaining;
                break;
            }
            Some((t, normal)) => {
                position += v * t;
                let along = v.dot(normal);
                if along < 0.0 {
                    v -= normal * (2.0 * along);
                }
                remaining -= t;
            }
        }
    }
    MoverState {
        position: [position.x, position.y],
        velocity: [v.x, v.y],
    }
}
