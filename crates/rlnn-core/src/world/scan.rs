//! [`World`]'s ray casts: one gathering of the colliders within reach of a point, then each
//! ray (a sensor ring's, a LiDAR's beams through their [`Fan`]'s wedges) cast against those few.

use rapier2d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier2d::parry::math::Rotation;
use rapier2d::parry::query::{PointQuery, RayCast};
use rapier2d::parry::shape::{Cuboid, HalfSpace, Segment, Shape, SupportMap, Triangle};
use rapier2d::prelude::{QueryPipeline, Ray};

use super::World;
use crate::Real;
use crate::world::fan::Fan;
use crate::world::pose::{RapierPose, Vector};
use crate::world::static_gather::{MAX_NEAR, reach_box, statics_within};

/// A collider near a sensor ring: its box where it is now, and what a ray that meets the box
/// casts at.
#[derive(Clone, Copy)]
struct Near<'a> {
    aabb: Aabb,
    target: Target<'a>,
}

/// What a ray casts at once it meets a neighbour's box.
#[derive(Clone, Copy)]
enum Target<'a> {
    /// The shape at its pose, by parry's own cast.
    Shape(&'a dyn Shape, RapierPose),
    /// A convex polygon's edges (in its frame, see [`World`]'s `polygon_edges`) at its pose:
    /// parry's cast on a convex polygon walks its support map, and a few segment casts cost less.
    Edges(&'a [Segment], RapierPose),
    /// A static unturned cuboid (a wall, a box at angle 0), which is its own box: a LiDAR's
    /// beam takes the box's cast as its hit ([`Near::beam_hit`]); every other ray casts at the
    /// shape.
    OwnBox(&'a dyn Shape, RapierPose),
    /// A disc: a LiDAR's beam casts at it without the box test first, which costs more than
    /// the disc's own cast ([`Near::beam_hit`]); every other ray tests the box first.
    Disc(&'a dyn Shape, RapierPose),
}

impl Near<'_> {
    /// An empty slot of a gathering, never cast at.
    const EMPTY: Near<'static> = Near {
        aabb: Aabb {
            mins: Vector::ZERO,
            maxs: Vector::ZERO,
        },
        target: Target::Edges(&[], RapierPose::IDENTITY),
    };

    /// The hit of `ray` on this neighbour within `limit`, the box test first: most rays miss
    /// most neighbours.
    #[inline(always)]
    fn hit(&self, ray: &Ray, limit: Real) -> Option<Real> {
        self.aabb.cast_local_ray(ray, limit, true)?;
        let hit = match &self.target {
            Target::Shape(shape, pose)
            | Target::OwnBox(shape, pose)
            | Target::Disc(shape, pose) => shape.cast_ray(pose, ray, limit, true),
            Target::Edges(edges, pose) => {
                let local = ray.inverse_transform_by(pose);
                edges
                    .iter()
                    .filter_map(|e| e.cast_local_ray(&local, limit, true))
                    .reduce(Real::min)
            }
        };
        hit.filter(|&t| t <= limit)
    }

    /// [`Near::hit`] for a LiDAR's beam: at a neighbour that is its own box, the box's cast (in
    /// the world frame) is the hit, which saves the shape's cast (the same slab test, in the
    /// cuboid's frame: the two differ by the rounding of the frames, a few ulps of the distance);
    /// at a disc, the disc's cast alone (the box test differs from it only for a ray that grazes
    /// the disc where it touches its box).
    #[inline(always)]
    fn beam_hit(&self, ray: &Ray, limit: Real) -> Option<Real> {
        match self.target {
            Target::OwnBox(..) => self.aabb.cast_local_ray(ray, limit, true),
            Target::Disc(shape, pose) => shape
                .cast_ray(&pose, ray, limit, true)
                .filter(|&t| t <= limit),
            _ => self.hit(ray, limit),
        }
    }
}

/// The `user_data` of an unturned cuboid's collider and of a disc's (a polygon's counts its
/// edges from 1, any other shape's is 0): the shape's kind read once, where the map's colliders
/// are made, rather than at every gathering.
const OWN_BOX: u128 = u128::MAX;
const DISC: u128 = u128::MAX - 1;

/// The `user_data` of a collider of `shape` at `pose` that is not a convex polygon: which
/// [`Target`] its rays take. Only a static cuboid keeps its pose (a mover may spin).
pub(super) fn user_data_of(shape: &dyn Shape, pose: &RapierPose, fixed: bool) -> u128 {
    if fixed && shape.as_cuboid().is_some() && pose.rotation == Rotation::IDENTITY {
        OWN_BOX
    } else if shape.as_ball().is_some() {
        DISC
    } else {
        0
    }
}

/// How far, relative to a ray's best hit, a neighbour's box may lie before the ray skips it:
/// well above the few ulps by which a computed hit can fall short of its box's distance.
const BOX_DISTANCE_SLACK: Real = 1e-4;

/// The rays from one point from which [`World::cast_rays`] sorts the neighbours nearest first
/// (a LiDAR scan; the IR ring's two dozen rays are fewer).
pub(super) const SCAN_RAYS: usize = 64;

impl World {
    /// Distances along rays from one origin: for each unit direction in `directions`, the
    /// distance to the first wall or obstacle within `max_distance` (or `None`), written to `out`.
    ///
    /// One BVH query gathers the colliders within reach of the origin (or none: a robot's contact
    /// test at this point gathered them, see [`World::gather_for_sensors`]); each ray is then cast
    /// against those few with parry's exact ray casts, nearest box first, and stops at the first
    /// box beyond its best hit. Many rays from one point (a sensor ring, a LiDAR scan) cost one
    /// tree traversal instead of one per ray, and a ray that hits something close skips the
    /// neighbours behind it.
    pub fn cast_rays(
        &self,
        origin: [Real; 2],
        directions: &[[Real; 2]],
        max_distance: Real,
        out: &mut [Option<Real>],
    ) {
        let queries = self.queries();
        let mut near = [Near::EMPTY; MAX_NEAR];
        let count = self.gather_near(&queries, origin, max_distance, &mut near);
        let centre = Vector::new(origin[0], origin[1]);
        if count != usize::MAX && directions.len() >= SCAN_RAYS {
            return self.cast_scan(&near[..count], centre, directions, max_distance, out);
        }
        for (dir, hit) in directions.iter().zip(out.iter_mut()) {
            let ray = Ray::new(centre, Vector::new(dir[0], dir[1]));
            *hit = if count == usize::MAX {
                // A crowded neighbourhood: let the BVHs prune per ray.
                let fixed = queries.cast_ray(&ray, max_distance, true).map(|(_, t)| t);
                let moving = self.movers_cast(&ray, max_distance);
                match (fixed, moving) {
                    (Some(a), Some(b)) => Some(a.min(b)),
                    (a, b) => a.or(b),
                }
            } else {
                near[..count].iter().fold(None, |best: Option<Real>, n| {
                    n.hit(&ray, best.unwrap_or(max_distance)).or(best)
                })
            };
        }
    }

    /// The first hit of `ray` within `max_distance` on a moving obstacle, through their BVH.
    pub(super) fn movers_cast(&self, ray: &Ray, max_distance: Real) -> Option<Real> {
        if !self.has_moving_leaves() {
            return None;
        }
        self.mover_bvh
            .cast_ray(ray, max_distance, |leaf, best| {
                let (shape, pose, _) = self.moving_leaf(leaf)?;
                shape.cast_ray(&pose, ray, best, true)
            })
            .map(|(_, t)| t)
    }

    /// One of a LiDAR's beams cast alone through every neighbour within reach, as
    /// [`World::cast_fan`]'s beams take them ([`Near::beam_hit`]): what the fan's wedges and
    /// ordering must read to the bit.
    #[cfg(test)]
    pub(super) fn cast_beam_alone(
        &self,
        origin: [Real; 2],
        direction: [Real; 2],
        max_distance: Real,
        out: &mut Option<Real>,
    ) {
        let mut near = [Near::EMPTY; MAX_NEAR];
        let count = self.gather_near(&self.queries(), origin, max_distance, &mut near);
        assert_ne!(count, usize::MAX, "a crowded neighbourhood takes no fan");
        let ray = Ray::new(
            Vector::new(origin[0], origin[1]),
            Vector::new(direction[0], direction[1]),
        );
        *out = near[..count].iter().fold(None, |best: Option<Real>, n| {
            n.beam_hit(&ray, best.unwrap_or(max_distance)).or(best)
        });
    }

    /// [`World::cast_rays`] for the beams of a [`Fan`] (turned to the heading of `directions`):
    /// each beam tries only the neighbours whose boxes meet its wedge's triangle, as parry's
    /// separating-axis tests say. A neighbour outside the triangle cannot meet the beam within
    /// `max_distance`, which the fan's wedges reach beyond, so the readings are the same bits.
    pub fn cast_fan(
        &self,
        origin: [Real; 2],
        directions: &[[Real; 2]],
        fan: &Fan,
        max_distance: Real,
        out: &mut [Option<Real>],
    ) {
        let queries = self.queries();
        let mut near = [Near::EMPTY; MAX_NEAR];
        let count = self.gather_near(&queries, origin, max_distance, &mut near);
        if count == usize::MAX || directions.len() < SCAN_RAYS || fan.beams() != directions.len() {
            // Crowded, or too few beams to repay the wedges: the rays one by one.
            return self.cast_rays(origin, directions, max_distance, out);
        }
        let centre = Vector::new(origin[0], origin[1]);
        cast_wedges(&near[..count], centre, directions, fan, max_distance, out);
    }

    /// The colliders within `max_distance` of `origin`, static then moving, into `near` as the
    /// ray casts take them; their count, or `usize::MAX` when there are more than [`MAX_NEAR`].
    #[inline(always)]
    fn gather_near<'w>(
        &'w self,
        queries: &QueryPipeline<'_>,
        origin: [Real; 2],
        max_distance: Real,
        near: &mut [Near<'w>; MAX_NEAR],
    ) -> usize {
        let centre = Vector::new(origin[0], origin[1]);
        let reach = reach_box(centre, max_distance);
        let mut count = 0;
        let gathered = self.static_gathers.get(self.active);
        if let Some(found) = gathered.and_then(|g| g.at(origin, max_distance)) {
            for (handle, aabb) in found {
                let co = &self.colliders[*handle];
                near[count] = self.near(co.shape(), *co.position(), *aabb, co.user_data);
                count += 1;
            }
        } else {
            for (handle, _, aabb) in
                statics_within(queries, &self.static_boxes, centre, max_distance)
            {
                if count == MAX_NEAR {
                    count = usize::MAX;
                    break;
                }
                let co = &self.colliders[handle];
                near[count] = self.near(co.shape(), *co.position(), aabb, co.user_data);
                count += 1;
            }
        }
        if count != usize::MAX && self.has_moving_leaves() {
            let moving = self
                .mover_bvh
                .intersect_aabb(&reach)
                .filter_map(|leaf| self.moving_leaf(leaf));
            for (shape, pose, user_data) in moving {
                let aabb = shape.compute_aabb(&pose);
                // A mover's leaf holds its whole leg: where it is now may be out of reach.
                if aabb.distance_to_local_point(centre, true) > max_distance {
                    continue;
                }
                if count == MAX_NEAR {
                    count = usize::MAX;
                    break;
                }
                near[count] = self.near(shape, pose, aabb, user_data);
                count += 1;
            }
        }
        count
    }

    /// A collider of `shape` at `pose`, with its box and user data, as the ray casts take it: a
    /// polygon's user data `k` (counted from 1) names its edges.
    #[inline(always)]
    fn near<'w>(&'w self, shape: &'w dyn Shape, pose: RapierPose, aabb: Aabb, k: u128) -> Near<'w> {
        let target = match k {
            OWN_BOX => Target::OwnBox(shape, pose),
            DISC => Target::Disc(shape, pose),
            0 => Target::Shape(shape, pose),
            k => Target::Edges(&self.polygon_edges[k as usize - 1], pose),
        };
        Near { aabb, target }
    }

    /// [`World::cast_rays`] for a scan, many rays from one point: each ray tries the gathered
    /// neighbours nearest box first. A box's distance bounds every hit on it from below, so a
    /// ray stops at the first box beyond its best hit (ties keep the gathering order); the
    /// minimum is the same in any order. A ring of a few dozen rays does not repay the sort.
    #[inline(never)]
    fn cast_scan(
        &self,
        near: &[Near<'_>],
        centre: Vector,
        directions: &[[Real; 2]],
        max_distance: Real,
        out: &mut [Option<Real>],
    ) {
        let (order, count) = nearest_first(near, centre);
        for (dir, hit) in directions.iter().zip(out.iter_mut()) {
            let ray = Ray::new(centre, Vector::new(dir[0], dir[1]));
            let mut best = None;
            for &(box_distance, k) in &order[..count] {
                let limit = best.unwrap_or(max_distance);
                // The slack keeps a hit that rounding puts a hair before its box's distance.
                if box_distance > limit * (1.0 + BOX_DISTANCE_SLACK) {
                    break;
                }
                if let Some(t) = near[k].hit(&ray, limit) {
                    best = Some(t);
                }
            }
            *hit = best;
        }
    }
}

/// [`World::cast_scan`] through a fan's wedges: each wedge keeps, nearest box first, the
/// neighbours whose boxes meet its triangle, and its beams try only those.
#[inline(never)]
fn cast_wedges(
    near: &[Near<'_>],
    centre: Vector,
    directions: &[[Real; 2]],
    fan: &Fan,
    max_distance: Real,
    out: &mut [Option<Real>],
) {
    let (order, count) = nearest_first(near, centre);
    // The neighbours nearest box first, each with its box's distance, and its box as a cuboid
    // at its centre for the half-space tests.
    let mut ranked = [(0.0, Near::EMPTY); MAX_NEAR];
    let mut boxes = [(Cuboid::new(Vector::ZERO), Vector::ZERO); MAX_NEAR];
    for ((r, b), &(box_distance, k)) in ranked.iter_mut().zip(&mut boxes).zip(&order[..count]) {
        let n = near[k];
        *b = (Cuboid::new(n.aabb.half_extents()), n.aabb.center());
        *r = (box_distance, n);
    }
    let (ranked, boxes) = (&ranked[..count], &boxes[..count]);
    let mut start = 0;
    for (end, triangle) in fan.wedges(centre) {
        let inside = wedge_neighbours(&triangle, ranked, boxes);
        for (dir, hit) in directions[start..end].iter().zip(&mut out[start..end]) {
            let ray = Ray::new(centre, Vector::new(dir[0], dir[1]));
            let (mut best, mut limit) = (None, max_distance);
            let mut beyond = limit * (1.0 + BOX_DISTANCE_SLACK);
            let mut left = inside;
            while left != 0 {
                let (box_distance, n) = &ranked[left.trailing_zeros() as usize];
                left &= left - 1;
                if *box_distance > beyond {
                    break;
                }
                if let Some(t) = n.beam_hit(&ray, limit) {
                    (best, limit) = (Some(t), t);
                    beyond = limit * (1.0 + BOX_DISTANCE_SLACK);
                }
            }
            *hit = best;
        }
        start = end;
    }
}

/// Which of the `ranked` neighbours (bit `rank`) have boxes that meet a wedge's `triangle`.
///
/// A separating-axis test of a box and the triangle, axis by axis, in parry's parts: the box's
/// own axes (their bounds overlap) and the two sides' normals (the box's support point deepest
/// into the half-plane inside each side lies in it, as parry's half-space test of a support map
/// asks, with the box's pose a translation). The far edge lies beyond the range, so it cannot
/// separate a gathered box: leaving it out only keeps a box that it would.
#[inline(always)]
fn wedge_neighbours(
    triangle: &Triangle,
    ranked: &[(Real, Near<'_>)],
    boxes: &[(Cuboid, Vector)],
) -> u32 {
    let bounds = triangle.local_aabb();
    let [side_a, _, side_b] = triangle.edges();
    let sides = [side_a, side_b].map(|e| e.normal().map(HalfSpace::new));
    let apex = triangle.a;
    let mut inside: u32 = 0;
    for (rank, ((_, n), (cuboid, box_centre))) in ranked.iter().zip(boxes).enumerate() {
        let at = *box_centre - apex;
        let meets = n.aabb.intersects(&bounds)
            && sides.iter().flatten().all(|side| {
                side.contains_local_point(at + cuboid.local_support_point(-side.normal))
            });
        inside |= u32::from(meets) << rank;
    }
    inside
}

/// The gathered neighbours' indices, nearest box first (ties in the gathering order), with
/// their boxes' distances from `centre`; sorted on the stack, as a step's scan allocates nothing.
fn nearest_first(near: &[Near<'_>], centre: Vector) -> ([(Real, usize); MAX_NEAR], usize) {
    // A box's distance is never negative, so its bits order as it does: the keys sort as
    // integers, the index in the low half breaking ties.
    let mut keys = [0u64; MAX_NEAR];
    for (key, (k, n)) in keys.iter_mut().zip(near.iter().enumerate()) {
        let distance = n.aabb.distance_to_local_point(centre, true);
        *key = (u64::from(distance.to_bits()) << 32) | k as u64;
    }
    let count = near.len().min(MAX_NEAR);
    keys[..count].sort_unstable();
    let mut order = [(0.0, 0); MAX_NEAR];
    for (o, key) in order.iter_mut().zip(&keys[..count]) {
        *o = (
            Real::from_bits((key >> 32) as u32),
            (key & 0xffff_ffff) as usize,
        );
    }
    (order, count)
}
