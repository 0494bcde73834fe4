//! Moving obstacles in the world: each a rapier kinematic (position-based) body whose motion is
//! worked out ahead as a sequence of straight legs, so that a step costs a mover nothing until
//! its leg ends. The body and its collider stay where the map places them: the queries read
//! a mover's leg, not its body, so nothing moves them.
//!
//! A leg is where a mover goes over a span of time. A waypoint mover's legs are [`LEG_METRES`]
//! of its path, its position closed form from the clock (a path whose box is that small is one
//! leg for ever). A bounce or random-walk mover's leg is a straight line at constant velocity,
//! from a parry shape cast against the static colliders (walls, static obstacles) and the
//! robots' start discs, ending at the first contact, at the walk's next turn (once every
//! [`TURN_SECONDS`]) or after [`LEG_METRES`], whichever comes first; at a contact its velocity
//! reflects about the normal there.
//!
//! Each mover's leaf in the movers' BVH holds the box its shape sweeps over its leg, and the
//! queries (ray casts, the robot's overlap test) place its shape where its leg puts it at the
//! step's time. A step works only on the movers whose leg ended: a scan of the legs' ends finds
//! them, each gets its next legs, and only their leaves' paths to the root are refitted.
//! Movers pass through one another, so each mover's legs depend on nothing but its own motion,
//! the static world and its own random stream: the order movers are worked on changes nothing.

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use rapier2d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier2d::parry::partitioning::Bvh;
use rapier2d::parry::query::{self, ShapeCastOptions};
use rapier2d::parry::shape::{Ball, Shape, SharedShape};
use rapier2d::prelude::QueryPipeline;
use serde::{Deserialize, Serialize};

use super::map::Map;
use super::motion::{Motion, WaypointPath};
use super::pose::{Pose2, RapierPose, Vector};
use crate::Real;
use crate::seeding::{MOVER_STREAM, stream_seed};

/// The gap a reflecting mover keeps from what it bounces off, in metres: parry's casts stop
/// this short of contact, so the next cast starts clear of the surface it left.
const SKIN: Real = 1e-4;

/// Legs of no length in a row (a mover wedged in a corner) before it rests until the next step.
const MAX_REFLECTIONS: usize = 4;

/// The longest leg, in metres travelled: the box a leg sweeps, which every query near it
/// gathers, stays about this size, and a mover at 0.3 m/s starts a new leg every 33 steps.
pub(super) const LEG_METRES: f64 = 1.0;

/// How often a random walk turns, in seconds: by a normal draw of deviation `turn_sd_deg`.
pub const TURN_SECONDS: f64 = 1.0;

/// How far the robots' leaves (several robots) may move before they are refreshed, in metres.
/// Each holds its disc's box loosened by this much, as rapier's broad phase loosens its boxes;
/// every query still tests the exact shape where it is.
pub(super) const LEAF_MARGIN: Real = 0.1;

/// Rounding room around every leaf: a box computed at a shifted pose may differ from the
/// shifted box by a few ulps, and a leg's clock from the step's by as little.
const LEAF_SLACK: Real = 1e-4;

/// How much larger than its leg's box a mover's leaf is, in metres: a next leg that stays
/// inside it leaves the tree as it is (a random walker's second-long legs mostly do).
const LEAF_ROOM: Real = 0.3;

/// How far beyond a reflecting mover's swept box its look-up for static colliders reaches, in
/// metres. A look-up that finds nothing leaves a box known clear of them (the static tree never
/// changes), and legs inside it need no look-up.
const CLEAR_MARGIN: Real = 1.0;

/// One straight piece of a mover's motion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Leg {
    /// When it starts, in seconds since the last reset.
    pub start: f64,
    /// When it ends (`f64::INFINITY`: a short waypoint path, one leg for ever).
    pub end: f64,
    /// The reference point at `start` (bounce and random walk; a waypoint's is closed form).
    pub from: [f64; 2],
    /// The velocity along it in m/s (bounce and random walk; zero while a wedged mover rests).
    pub velocity: [f64; 2],
}

impl Leg {
    /// The reference point of a straight leg at `t` seconds.
    fn at(&self, t: f64) -> [f64; 2] {
        let dt = t - self.start;
        [
            self.from[0] + self.velocity[0] * dt,
            self.from[1] + self.velocity[1] * dt,
        ]
    }
}

/// Where one mover is going: what a checkpoint keeps of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoverState {
    /// The leg it is on.
    pub leg: Leg,
    /// Its velocity once the leg ends: the leg's, reflected if the leg ends at a contact.
    pub next_velocity: [f64; 2],
    /// When a random walk turns next, in seconds since the last reset.
    pub next_turn: f64,
    /// Its random-walk heading stream.
    pub rng: Pcg64,
}

/// The state of all the movers of a world: the clock, and each mover's leg and stream.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoversState {
    /// Steps since the last reset.
    pub ticks: u64,
    /// Seconds since the last reset.
    pub seconds: f64,
    /// One per mover, in obstacle order.
    pub movers: Vec<MoverState>,
}

/// A moving obstacle as the world holds it.
pub(super) struct Mover {
    /// Its index among the map's obstacles.
    obstacle: usize,
    /// The collider's user data, kept here with its shape (in [`Movers`]): a leg and a query
    /// then read the movers alone, not rapier's collider arena too (at 1000 movers, a cache
    /// miss each).
    pub(super) user_data: u128,
    /// The collider's pose when the reference point is at `origin`.
    base: RapierPose,
    origin: [Real; 2],
    motion: Motion,
    path: Option<WaypointPath>,
    state: MoverState,
    /// A box known to meet no static collider (bounce and random walk).
    clear: Option<Aabb>,
    /// The box its BVH leaf holds (`None`: to be set), its leg's loosened by [`LEAF_ROOM`].
    leaf: Option<Aabb>,
}

impl Mover {
    pub(super) fn new(
        obstacle: usize,
        base: RapierPose,
        origin: [Real; 2],
        motion: Motion,
        user_data: u128,
    ) -> Mover {
        let path = match &motion {
            Motion::Waypoints { points, mode, .. } => Some(WaypointPath::new(points, *mode)),
            _ => None,
        };
        let here = [origin[0] as f64, origin[1] as f64];
        Mover {
            obstacle,
            user_data,
            base,
            origin,
            motion,
            path,
            state: MoverState {
                leg: Leg {
                    start: 0.0,
                    end: 0.0,
                    from: here,
                    velocity: [0.0; 2],
                },
                next_velocity: [0.0; 2],
                next_turn: TURN_SECONDS,
                rng: Pcg64::seed_from_u64(0),
            },
            clear: None,
            leaf: None,
        }
    }

    /// The collider's pose with the reference point at `position`.
    fn pose_at(&self, position: [Real; 2]) -> RapierPose {
        // The base pose moved, its rotation kept as it is (rebuilding it from the angle would
        // cost an atan2 and a sin_cos per mover and look-up).
        let mut pose = self.base;
        pose.translation += Vector::new(position[0] - self.origin[0], position[1] - self.origin[1]);
        pose
    }

    /// The reference point at `t` seconds since the last reset (within the current leg).
    pub(super) fn position_at(&self, t: f64) -> [Real; 2] {
        match (&self.motion, &self.path) {
            (Motion::Waypoints { speed, .. }, Some(path)) => path.position_at(t * *speed as f64),
            _ => {
                let [x, y] = self.state.leg.at(t);
                [x as Real, y as Real]
            }
        }
    }

    /// The collider's pose at `t` seconds since the last reset (within the current leg).
    pub(super) fn pose_now(&self, t: f64) -> RapierPose {
        self.pose_at(self.position_at(t))
    }

    /// The box the shape sweeps over the current leg, with rounding room.
    fn leg_box(&self, shape: &dyn Shape) -> Aabb {
        let leg = &self.state.leg;
        let box_at = |p: [Real; 2]| shape.compute_aabb(&self.pose_at(p));
        let swept = match (&self.motion, &self.path) {
            (Motion::Waypoints { speed, .. }, Some(path)) => {
                let speed = *speed as f64;
                if leg.end.is_infinite() {
                    path.points()
                        .map(box_at)
                        .reduce(|a, b| a.merged(&b))
                        .expect("a path has points")
                } else {
                    let (d0, d1) = (leg.start * speed, leg.end * speed);
                    path.corners_between(d0, d1)
                        .chain([path.position_at(d0), path.position_at(d1)])
                        .map(box_at)
                        .reduce(|a, b| a.merged(&b))
                        .expect("two ends")
                }
            }
            _ => {
                let end = leg.at(leg.end);
                let from = [leg.from[0] as Real, leg.from[1] as Real];
                box_at(from).merged(&box_at([end[0] as Real, end[1] as Real]))
            }
        };
        swept.loosened(LEAF_SLACK)
    }
}

/// Whether a leaf loosened by [`LEAF_MARGIN`], computed with its shape at `leaf_at` (`None`:
/// never), still holds the shape moved (not turned) to `position`.
pub(super) fn leaf_holds(leaf_at: Option<[Real; 2]>, position: [Real; 2]) -> bool {
    leaf_at.is_some_and(|[x, y]| {
        (position[0] - x).abs().max((position[1] - y).abs()) <= LEAF_MARGIN - LEAF_SLACK
    })
}

/// The movers of a world, with what their legs share.
pub(super) struct Movers {
    pub(super) list: Vec<Mover>,
    /// Each mover's shape (its collider's), apart from `list` so that a leg can read it while
    /// its mover changes.
    pub(super) shapes: Vec<SharedShape>,
    ticks: u64,
    /// Seconds since the last reset: the time every query places the movers at.
    pub(super) now: f64,
    /// Each mover's leg end (`f64::INFINITY`: a leg without end), and the soonest of them. A
    /// step scans them for the ended ones, which costs less than a heap's pop and push a leg
    /// (docs/BENCHMARKS.md).
    ends: Vec<f64>,
    soonest: f64,
    /// The movers given new legs by the last step.
    changed: Vec<u32>,
    /// Those of them whose leaves changed (and are refitted).
    refit: Vec<u32>,
    /// The robots' start discs (`[start]` and every `[[starts]]`), which reflecting movers
    /// bounce off (a reset lands on them), with their boxes.
    starts: Vec<(RapierPose, Ball, Aabb)>,
}

impl Movers {
    pub(super) fn new(
        list: Vec<Mover>,
        shapes: Vec<SharedShape>,
        map: &Map,
        robot_radius: Real,
    ) -> Movers {
        let disc = |start: &Pose2| {
            let (at, ball) = (start.to_rapier(), Ball::new(robot_radius));
            (at, ball, ball.aabb(&at))
        };
        Movers {
            list,
            shapes,
            ticks: 0,
            now: 0.0,
            ends: Vec::new(),
            soonest: f64::INFINITY,
            changed: Vec::new(),
            refit: Vec::new(),
            starts: std::iter::once(&map.start)
                .chain(&map.starts)
                .map(disc)
                .collect(),
        }
    }
}

impl Movers {
    /// Each moving obstacle's index among the map's obstacles and its reference point now.
    pub(super) fn positions(&self) -> impl Iterator<Item = (usize, [Real; 2])> + '_ {
        let now = self.now;
        self.list
            .iter()
            .map(move |m| (m.obstacle, m.position_at(now)))
    }

    /// Put every mover back where the map places it and restart the clock; `Some(seed)`
    /// reseeds the random walks (from the env's seed, mover `k` from stream `k` of the movers'
    /// stream). Random walks draw a new heading. `statics` are the walls and static obstacles
    /// legs end at; `bvh` holds the movers' leaves.
    pub(super) fn reset(&mut self, seed: Option<u64>, statics: &QueryPipeline<'_>, bvh: &mut Bvh) {
        if self.list.is_empty() {
            return;
        }
        let base = seed.map(|seed| stream_seed(seed, MOVER_STREAM));
        self.ticks = 0;
        self.now = 0.0;
        for (k, mover) in self.list.iter_mut().enumerate() {
            if let Some(base) = base {
                mover.state.rng = Pcg64::seed_from_u64(stream_seed(base, k as u64));
            }
            let velocity = match mover.motion {
                Motion::Waypoints { .. } => [0.0; 2],
                Motion::Bounce { velocity } => [velocity[0] as f64, velocity[1] as f64],
                Motion::RandomWalk { speed, .. } => {
                    let heading: f64 = mover.state.rng.random_range(0.0..std::f64::consts::TAU);
                    let speed = speed as f64;
                    [speed * heading.cos(), speed * heading.sin()]
                }
            };
            let here = [mover.origin[0] as f64, mover.origin[1] as f64];
            // A leg of no length ending at 0: the first catch-up starts the mover from here.
            mover.state.leg = Leg {
                start: 0.0,
                end: 0.0,
                from: here,
                velocity: [0.0; 2],
            };
            mover.state.next_velocity = velocity;
            mover.state.next_turn = TURN_SECONDS;
        }
        self.start_legs(true, true, statics, bvh);
    }

    /// Advance the clock by `dt` seconds (one control step), giving a new leg to every mover
    /// whose leg has ended by then.
    pub(super) fn advance(&mut self, dt: Real, statics: &QueryPipeline<'_>, bvh: &mut Bvh) {
        if self.list.is_empty() {
            return;
        }
        self.ticks += 1;
        // The clock as the waypoint paths have always had it: steps times the step length.
        self.now = self.ticks as f64 * dt as f64;
        self.start_legs(false, false, statics, bvh);
    }

    /// The movers' state, to save; `None` in a world without movers.
    pub(super) fn state(&self) -> Option<MoversState> {
        (!self.list.is_empty()).then(|| MoversState {
            ticks: self.ticks,
            seconds: self.now,
            movers: self.list.iter().map(|m| m.state.clone()).collect(),
        })
    }

    /// Continue from a saved [`MoversState`] (of a world of the same map); a state of another
    /// number of movers is ignored.
    pub(super) fn restore(
        &mut self,
        state: &MoversState,
        statics: &QueryPipeline<'_>,
        bvh: &mut Bvh,
    ) {
        if state.movers.len() != self.list.len() {
            return;
        }
        self.ticks = state.ticks;
        self.now = state.seconds;
        for (mover, saved) in self.list.iter_mut().zip(&state.movers) {
            mover.state = saved.clone();
        }
        self.start_legs(true, false, statics, bvh);
    }

    /// Give every mover whose leg ended before now its next legs, up to one that holds now,
    /// and refresh their leaves. `all`: every mover (after a reset or a restore), whose queue
    /// is rebuilt; `fresh`: after a reset, each mover's first leg starts now.
    fn start_legs(&mut self, all: bool, fresh: bool, statics: &QueryPipeline<'_>, bvh: &mut Bvh) {
        let Movers {
            list,
            shapes,
            now,
            ends,
            soonest,
            changed,
            refit,
            starts,
            ..
        } = self;
        let now = *now;
        changed.clear();
        refit.clear();
        if all {
            ends.clear();
            ends.resize(list.len(), f64::INFINITY);
            changed.extend(0..list.len() as u32);
            for mover in list.iter_mut() {
                mover.leaf = None;
            }
        } else {
            if *soonest >= now {
                return;
            }
            let ended = ends.iter().enumerate().filter(|&(_, &end)| end < now);
            changed.extend(ended.map(|(k, _)| k as u32));
        }
        for &k in changed.iter() {
            let (mover, shape) = (&mut list[k as usize], &*shapes[k as usize]);
            catch_up(mover, now, fresh, statics, starts, shape);
            let leg = mover.leg_box(shape);
            if !mover.leaf.is_some_and(|leaf| leaf.contains(&leg)) {
                let leaf = leg.loosened(LEAF_ROOM);
                bvh.insert_or_update_partially(leaf, k, 0.0);
                mover.leaf = Some(leaf);
                refit.push(k);
            }
            ends[k as usize] = mover.state.leg.end;
        }
        // Ends are never NaN, so a plain compare finds the least.
        *soonest = ends
            .iter()
            .fold(f64::INFINITY, |a, &b| if b < a { b } else { a });
        if all {
            bvh.refit_without_opt();
        } else {
            // Only the changed leaves' paths to the root: the tree's shape stays as built, and
            // queries stay exact whatever it is.
            bvh.refit_partial(&[], refit);
        }
    }
}

/// Give `mover` legs from the end of its current one until one holds `now`.
fn catch_up(
    mover: &mut Mover,
    now: f64,
    mut fresh: bool,
    statics: &QueryPipeline<'_>,
    starts: &[(RapierPose, Ball, Aabb)],
    shape: &dyn Shape,
) {
    let mut empty = 0;
    while fresh || mover.state.leg.end < now {
        fresh = false;
        let t = mover.state.leg.end;
        let (speed, turn_sd_deg) = match mover.motion {
            Motion::Waypoints { speed, .. } => {
                let path = mover.path.as_ref().expect("waypoint movers have a path");
                mover.state.leg.start = t;
                mover.state.leg.end = if path.extent() <= LEG_METRES {
                    f64::INFINITY
                } else {
                    t + LEG_METRES / speed as f64
                };
                continue;
            }
            Motion::Bounce { velocity } => (norm([velocity[0] as f64, velocity[1] as f64]), None),
            Motion::RandomWalk { speed, turn_sd_deg } => (speed as f64, Some(turn_sd_deg)),
        };
        let from = mover.state.leg.at(t);
        let mut velocity = mover.state.next_velocity;
        let mut horizon = t + LEG_METRES / speed;
        if let Some(sd) = turn_sd_deg {
            while mover.state.next_turn <= t {
                let noise: f64 = StandardNormal.sample(&mut mover.state.rng);
                // The turn in f32 (half the cost of f64's sin_cos), applied in f64.
                let turn = (noise * (sd as f64).to_radians() * TURN_SECONDS.sqrt()) as Real;
                let (sin, cos) = turn.sin_cos();
                let (sin, cos) = (sin as f64, cos as f64);
                let [vx, vy] = velocity;
                let (wx, wy) = (cos * vx - sin * vy, sin * vx + cos * vy);
                // Rescaled, so that rounding never drifts the speed.
                let scale = speed / norm([wx, wy]);
                velocity = [wx * scale, wy * scale];
                mover.state.next_turn += TURN_SECONDS;
            }
            horizon = horizon.min(mover.state.next_turn);
        }
        empty = if mover.state.leg.end > mover.state.leg.start {
            0
        } else {
            empty + 1
        };
        if empty > MAX_REFLECTIONS {
            // Wedged: rest here until the next step, then try again.
            mover.state.leg = Leg {
                start: t,
                end: now,
                from,
                velocity: [0.0; 2],
            };
            mover.state.next_velocity = velocity;
            break;
        }
        let (end, next_velocity) =
            first_contact(mover, t, from, velocity, horizon, statics, starts, shape);
        mover.state.leg = Leg {
            start: t,
            end,
            from,
            velocity,
        };
        mover.state.next_velocity = next_velocity;
    }
}

/// Where a straight leg from `from` at `velocity`, starting at `t` and ending at `horizon` at
/// the latest, ends, and the velocity after it: reflected about the normal at the first contact
/// with a static collider or a start disc, if it meets one.
#[allow(clippy::too_many_arguments)]
fn first_contact(
    mover: &mut Mover,
    t: f64,
    from: [f64; 2],
    velocity: [f64; 2],
    horizon: f64,
    statics: &QueryPipeline<'_>,
    starts: &[(RapierPose, Ball, Aabb)],
    shape: &dyn Shape,
) -> (f64, [f64; 2]) {
    let duration = (horizon - t) as Real;
    let pose = mover.pose_at([from[0] as Real, from[1] as Real]);
    let v = Vector::new(velocity[0] as Real, velocity[1] as Real);
    let options = ShapeCastOptions {
        max_time_of_impact: duration,
        target_distance: SKIN,
        stop_at_penetration: false,
        compute_impact_geometry_on_penetration: true,
    };
    // Most legs meet nothing: one look-up of the box the leg sweeps spares the casts, whose
    // BVH descent costs more than the rest.
    let box_now = shape.compute_aabb(&pose);
    let mut swept = box_now.merged(&box_now.translated(v * duration));
    swept.loosen(2.0 * SKIN);
    let clear = mover.clear.is_some_and(|c| c.contains(&swept)) || {
        // One look-up around the leg; the boxes of what it finds then tell whether the leg
        // itself is clear of them (a cast meets only what its swept box meets).
        let around = swept.loosened(CLEAR_MARGIN);
        let mut near = statics
            .intersect_aabb_conservative(around)
            .map(|(_, co)| co.compute_aabb());
        let first = near.next();
        mover.clear = first.is_none().then_some(around);
        first.is_none_or(|b| !b.intersects(&swept)) && near.all(|b| !b.intersects(&swept))
    };
    let wall = if clear {
        None
    } else {
        statics
            .cast_shape(&pose, v, shape, options)
            .map(|(_, hit)| (hit.time_of_impact, hit.normal1))
    };
    let disc = starts
        .iter()
        .filter(|(_, _, aabb)| swept.intersects(aabb))
        .filter_map(|(at, ball, _)| {
            query::cast_shapes(&pose, v, shape, at, Vector::ZERO, ball, options)
                .ok()
                .flatten()
                // parry gives the disc's normal in the disc's own frame: the start's heading.
                .map(|hit| (hit.time_of_impact, at.rotation * hit.normal2))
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
        None => (horizon, velocity),
        Some((toi, normal)) => {
            let (nx, ny) = (normal.x as f64, normal.y as f64);
            let along = velocity[0] * nx + velocity[1] * ny;
            let reflected = if along < 0.0 {
                [
                    velocity[0] - 2.0 * along * nx,
                    velocity[1] - 2.0 * along * ny,
                ]
            } else {
                velocity
            };
            ((t + toi as f64).min(horizon), reflected)
        }
    }
}

/// The length of `v` (its parts are metres or m/s: no overflow for `hypot` to guard against,
/// and libm's `hypot` costs several times a square root).
fn norm(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}
