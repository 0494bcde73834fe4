//! [`World`]: the map built in rapier, and the scene queries the robots need (ray casts and
//! disc overlaps).

use rapier2d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier2d::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier2d::parry::query;
use rapier2d::parry::shape::{Ball, Capsule, Segment, Shape, SharedShape};
use rapier2d::prelude::{
    BroadPhaseBvh, ColliderBuilder, ColliderHandle, ColliderSet, IntegrationParameters,
    NarrowPhase, QueryFilter, QueryPipeline, RigidBodyBuilder, RigidBodyHandle, RigidBodySet,
};

use super::arena::wall_shapes;
use super::map::Map;
use super::movers::{self, MoversState};
use super::pose::{Pose2, RapierPose, Vector};
use super::static_gather::StaticGather;
use crate::Real;

/// The map built in rapier: a fixed body holding the walls and obstacles, and a kinematic body
/// with the robot's disc. Scene queries run through the broad phase's BVH.
///
/// Worlds need no physics step: the BVH is filled once at construction. A robot's body only
/// marks what its own queries leave out; where it is, the swarm holds and passes to each query
/// (with several robots, its collider, which the others' queries see, follows it). Moving obstacles are kinematic
/// bodies of their own, their motion worked out ahead in legs, each leg's swept box a leaf of
/// a parry BVH of their own (`movers`): kept apart, the static tree never changes, and the
/// movers' tree is refitted along the paths of the leaves whose leg ended. Queries place a
/// mover's shape where its leg puts it now. (Moving them in rapier's own broad phase would not
/// do: `BroadPhaseBvh::update` re-inserts every leaf whose collider's change flags show a new
/// parent, and only a physics step clears those flags.)
pub struct World {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    /// The walls and static obstacles.
    broad_phase: BroadPhaseBvh,
    /// The moving obstacles' legs, leaf `k` mover `k`; with several robots, then the robots,
    /// leaf `movers + j` robot `j`.
    mover_bvh: Bvh,
    narrow_phase: NarrowPhase,
    /// The robot whose queries these are: its own body is left out of them.
    robot: RigidBodyHandle,
    /// Which of `robot_bodies` `robot` is.
    active: usize,
    /// Every robot's body, in start order.
    robot_bodies: Vec<RigidBodyHandle>,
    /// With several robots, each one's collider is a leaf of the movers' BVH, so that the others
    /// see it; with where that leaf was computed (loosened by `movers::LEAF_MARGIN`). Empty with one
    /// robot, which no query needs to see.
    robot_leaves: Vec<(ColliderHandle, Option<[Real; 2]>)>,
    robot_disc: Ball,
    /// How far the robots' sensors reach (0 until [`World::gather_for_sensors`]), and each
    /// robot's last gathering of the static colliders within it.
    sensing_reach: Real,
    static_gathers: Vec<StaticGather>,
    /// Each static collider's box, by its index: they never move.
    static_boxes: Vec<Aabb>,
    obstacle_count: usize,
    /// The edges of each convex polygon, in its collider's frame; a polygon collider's
    /// `user_data` is its index here plus one (other shapes': `scan::user_data_of`).
    polygon_edges: Vec<Box<[Segment]>>,
    movers: movers::Movers,
}

impl World {
    /// Build the world of `map` for a robot of radius `robot_radius` metres.
    ///
    /// The map must be valid (see [`Map::validate`]); `Map`'s constructors ensure that.
    pub fn new(map: &Map, robot_radius: Real) -> World {
        World::with_robots(map, robot_radius, 1)
    }

    /// The world of `map` with `robots` robots of radius `robot_radius`, robot `k` at the map's
    /// `k`-th start ([`Map::robot_starts`]; the map must list that many). Queries are those of
    /// robot 0 until [`World::select_robot`] picks another: each robot sees every other.
    pub fn with_robots(map: &Map, robot_radius: Real, robots: usize) -> World {
        let starts = if robots == 1 {
            vec![map.start]
        } else {
            map.robot_starts()
        };
        World::with_robots_at(map, robot_radius, &starts[..robots.clamp(1, starts.len())])
    }

    /// The world of `map` with one robot of radius `robot_radius` at each of `poses` (at
    /// least one), robot `k` at `poses[k]`; queries as [`World::with_robots`]'.
    pub(crate) fn with_robots_at(map: &Map, robot_radius: Real, poses: &[Pose2]) -> World {
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let MapColliders {
            statics: handles,
            movers: mover_handles,
            polygon_edges,
            moving,
            mover_shapes,
        } = insert_map(map, &mut bodies, &mut colliders);
        let starts = poses;
        let mut robot_bodies = Vec::with_capacity(poses.len());
        let mut robot_colliders = Vec::with_capacity(poses.len());
        for start in starts {
            let body =
                bodies.insert(RigidBodyBuilder::kinematic_position_based().pose(start.to_rapier()));
            let collider = colliders.insert_with_parent(
                ColliderBuilder::ball(robot_radius),
                body,
                &mut bodies,
            );
            robot_bodies.push(body);
            robot_colliders.push(collider);
        }
        let robot = robot_bodies[0];

        let mut broad_phase = BroadPhaseBvh::new();
        let params = IntegrationParameters::default();
        let mut static_boxes = Vec::new();
        for handle in handles {
            let aabb = colliders[handle].compute_aabb();
            broad_phase.set_aabb(&params, handle, aabb);
            let index = handle.into_raw_parts().0 as usize;
            static_boxes.resize(static_boxes.len().max(index + 1), Aabb::new_invalid());
            static_boxes[index] = aabb;
        }
        // Built at once (binned SAH) rather than leaf by leaf, for a shallow tree: each leg's
        // refit walks its leaf's path to the root. (parry 0.31's bulk build misindexes leaves
        // whose indices are not 0, 1, ...: these are.)
        let boxes: Vec<Aabb> = mover_handles
            .iter()
            .map(|h| colliders[*h].compute_aabb())
            .collect();
        let mut mover_bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
        let mut robot_leaves = Vec::new();
        if robot_colliders.len() > 1 {
            for (j, (handle, start)) in robot_colliders.iter().zip(starts).enumerate() {
                let aabb = colliders[*handle]
                    .compute_aabb()
                    .loosened(movers::LEAF_MARGIN);
                mover_bvh.insert(aabb, (mover_handles.len() + j) as u32);
                robot_leaves.push((*handle, Some([start.x, start.y])));
            }
        }
        let mut world = World {
            bodies,
            colliders,
            broad_phase,
            mover_bvh,
            narrow_phase: NarrowPhase::new(),
            robot,
            active: 0,
            robot_bodies,
            robot_leaves,
            robot_disc: Ball::new(robot_radius),
            sensing_reach: 0.0,
            static_gathers: Vec::new(),
            static_boxes,
            obstacle_count: map.obstacles.len(),
            polygon_edges,
            movers: movers::Movers::new(moving, mover_shapes, map, robot_radius),
        };
        world.reset_movers(Some(0));
        world
    }

    /// Number of map obstacles (the four walls not counted).
    pub fn obstacle_count(&self) -> usize {
        self.obstacle_count
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.robot_bodies.len()
    }

    /// Let each robot's contact test gather the static colliders within `reach` of where it
    /// would move, for its sensors' rays of that reach (`World::cast_rays`) to cast among.
    pub fn gather_for_sensors(&mut self, reach: Real) {
        self.sensing_reach = reach.max(self.robot_disc.radius);
        self.static_gathers = vec![StaticGather::default(); self.robot_count()];
    }

    /// Make robot `k` the one that moves and queries (0 to [`World::robot_count`] - 1).
    pub fn select_robot(&mut self, k: usize) {
        self.active = k;
        self.robot = self.robot_bodies[k];
    }

    /// The robot is now at `pose`: among several robots, its collider and its leaf move there,
    /// so that the others see it. (A lone robot is seen by no query, and its body's pose is
    /// read by none without a physics step, so nothing moves.)
    pub fn set_robot_pose(&mut self, pose: Pose2) {
        let Some((handle, leaf_at)) = self.robot_leaves.get_mut(self.active) else {
            return;
        };
        let collider = &mut self.colliders[*handle];
        collider.set_position(pose.to_rapier());
        if !movers::leaf_holds(*leaf_at, [pose.x, pose.y]) {
            let aabb = collider.compute_aabb().loosened(movers::LEAF_MARGIN);
            let leaf = (self.movers.list.len() + self.active) as u32;
            self.mover_bvh.insert_or_update_partially(aabb, leaf, 0.0);
            *leaf_at = Some([pose.x, pose.y]);
            self.mover_bvh.refit_partial(&[], &[leaf]);
        }
    }

    /// Whether the robot's disc at `pose` would overlap a wall or an obstacle.
    pub fn robot_overlaps(&self, pose: Pose2) -> bool {
        self.robot_overlaps_static(pose)
            || (self.has_moving_leaves() && self.moving_contacts(pose).next().is_some())
    }

    /// Whether the robot's disc at `pose` would overlap a wall or a static obstacle, as
    /// [`World::robot_overlaps_static`] says, gathering on the way what the robot's sensors
    /// will cast among if it moves there.
    fn robot_overlaps_static_gathering(&mut self, pose: Pose2) -> bool {
        let Some(mut gather) = self.static_gathers.get_mut(self.active).map(std::mem::take) else {
            return self.robot_overlaps_static(pose);
        };
        let queries = self.queries();
        gather.gather(
            &queries,
            &self.static_boxes,
            [pose.x, pose.y],
            self.sensing_reach,
        );
        let dispatcher = self.narrow_phase.query_dispatcher();
        let found = gather.disc_overlaps(&self.colliders, dispatcher, &self.robot_disc, pose);
        let overlaps = found.unwrap_or_else(|| self.robot_overlaps_static(pose));
        self.static_gathers[self.active] = gather;
        overlaps
    }

    /// Whether the movers' BVH holds anything: movers, or other robots. A static world with one
    /// robot, the paper's, skips its queries on the hot path.
    fn has_moving_leaves(&self) -> bool {
        !self.movers.list.is_empty() || !self.robot_leaves.is_empty()
    }

    /// Whether the robot's disc at `pose` would overlap a wall or an obstacle, moving or not;
    /// the other robots it would touch are appended to `robots` (by index).
    pub fn robot_contacts(&mut self, pose: Pose2, robots: &mut Vec<usize>) -> bool {
        let mut obstacle = self.robot_overlaps_static_gathering(pose);
        if !self.has_moving_leaves() {
            return obstacle;
        }
        let movers = self.movers.list.len();
        for leaf in self.moving_contacts(pose) {
            match (leaf as usize).checked_sub(movers) {
                Some(k) => robots.push(k),
                None => obstacle = true,
            }
        }
        obstacle
    }

    /// The leaves of the movers' BVH (movers, other robots) that the robot's disc at `pose`
    /// would overlap.
    fn moving_contacts(&self, pose: Pose2) -> impl Iterator<Item = u32> + '_ {
        let pose = pose.to_rapier();
        let reach = self.robot_disc.compute_aabb(&pose);
        self.mover_bvh
            .leaves(move |node| node.aabb().intersects(&reach))
            .filter(move |&leaf| {
                self.moving_leaf(leaf).is_some_and(|(shape, at, _)| {
                    // The box where it is now first: a leaf holds a whole leg, and the exact
                    // test's dispatch costs more than the box.
                    shape.compute_aabb(&at).intersects(&reach)
                        && query::intersection_test(&pose, &self.robot_disc, &at, shape)
                            .is_ok_and(|hit| hit.intersecting)
                })
            })
    }

    /// Leaf `leaf` of the movers' BVH where it is now: its shape, pose and collider user data;
    /// `None` for the robot whose queries these are.
    fn moving_leaf(&self, leaf: u32) -> Option<(&dyn Shape, RapierPose, u128)> {
        let leaf = leaf as usize;
        match leaf.checked_sub(self.movers.list.len()) {
            None => {
                let mover = &self.movers.list[leaf];
                Some((
                    &*self.movers.shapes[leaf],
                    mover.pose_now(self.movers.now),
                    mover.user_data,
                ))
            }
            Some(k) if k == self.active => None,
            Some(k) => {
                let collider = &self.colliders[self.robot_leaves[k].0];
                Some((collider.shape(), *collider.position(), collider.user_data))
            }
        }
    }

    /// Whether the robot's disc at `pose` would overlap a wall or a static obstacle (the
    /// moving ones not counted).
    pub fn robot_overlaps_static(&self, pose: Pose2) -> bool {
        self.queries()
            .intersect_shape(pose.to_rapier(), &self.robot_disc)
            .next()
            .is_some()
    }

    /// The bounding boxes of the walls and static obstacles.
    pub fn static_aabbs(&self) -> impl Iterator<Item = &Aabb> + '_ {
        self.static_boxes.iter().filter(|b| b.mins.x <= b.maxs.x)
    }

    /// Whether a disc of `radius` centred at `centre` would overlap a wall or a static obstacle.
    pub fn disc_overlaps_static(&self, centre: [Real; 2], radius: Real) -> bool {
        let pose = RapierPose::new(Vector::new(centre[0], centre[1]), 0.0);
        self.queries()
            .intersect_shape(pose, &Ball::new(radius))
            .next()
            .is_some()
    }

    /// Whether the robot's disc, swept in a straight line from `from` to `to`, would come
    /// within `margin` metres of a wall or a static obstacle on the way (the moving ones not
    /// counted). The swept disc is a capsule, tested for overlap through the static BVH: parry's
    /// shape cast of the disc (a time of impact by iteration) missed a 1 cm overlap with a
    /// paper-map obstacle at one margin and found it at others; the overlap test is exact.
    pub fn robot_sweep_hits_static(&self, from: [Real; 2], to: [Real; 2], margin: Real) -> bool {
        let capsule = Capsule::new(
            Vector::new(from[0], from[1]),
            Vector::new(to[0], to[1]),
            self.robot_disc.radius + margin,
        );
        self.queries()
            .intersect_shape(RapierPose::identity(), &capsule)
            .next()
            .is_some()
    }

    /// Number of moving obstacles.
    pub fn mover_count(&self) -> usize {
        self.movers.list.len()
    }

    /// Each moving obstacle's index among the map's obstacles and its reference point now.
    pub fn mover_positions(&self) -> impl Iterator<Item = (usize, [Real; 2])> + '_ {
        self.movers.positions()
    }

    /// Put every mover back where the map places it and restart the clock; `Some(seed)`
    /// reseeds the random walks. Random walks draw a new heading.
    pub fn reset_movers(&mut self, seed: Option<u64>) {
        let statics = all_static(
            &self.broad_phase,
            &self.narrow_phase,
            &self.bodies,
            &self.colliders,
        );
        self.movers.reset(seed, &statics, &mut self.mover_bvh);
    }

    /// Advance the clock by `dt` seconds (one control step), giving a new leg to every mover
    /// whose leg has ended by then.
    pub fn advance_movers(&mut self, dt: Real) {
        if self.movers.list.is_empty() {
            return;
        }
        let statics = all_static(
            &self.broad_phase,
            &self.narrow_phase,
            &self.bodies,
            &self.colliders,
        );
        self.movers.advance(dt, &statics, &mut self.mover_bvh);
    }

    /// The movers' state, to save; `None` in a world without movers.
    pub fn movers_state(&self) -> Option<MoversState> {
        self.movers.state()
    }

    /// Continue from a saved [`MoversState`] (of a world of the same map); a state of another
    /// number of movers is ignored.
    pub fn restore_movers(&mut self, state: &MoversState) {
        let statics = all_static(
            &self.broad_phase,
            &self.narrow_phase,
            &self.bodies,
            &self.colliders,
        );
        self.movers.restore(state, &statics, &mut self.mover_bvh);
    }

    /// Whether the point `[x, y]` lies inside no wall or obstacle.
    pub fn point_is_free(&self, point: [Real; 2]) -> bool {
        let point = Vector::new(point[0], point[1]);
        self.queries().intersect_point(point).next().is_none()
            && self
                .mover_bvh
                .intersect_aabb(&Aabb::new(point, point))
                .filter_map(|leaf| self.moving_leaf(leaf))
                .all(|(shape, pose, _)| !shape.contains_point(&pose, point))
    }

    /// Queries of the walls and static obstacles. The robot's collider is in neither broad
    /// phase; the filter keeps it out should that change.
    fn queries(&self) -> QueryPipeline<'_> {
        self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            QueryFilter::default().exclude_rigid_body(self.robot),
        )
    }
}

/// The colliders of a map's walls and obstacles, as [`insert_map`] made them.
struct MapColliders {
    /// The walls' and static obstacles', on the fixed ground body.
    statics: Vec<ColliderHandle>,
    /// The moving obstacles', each on a kinematic body of its own, in obstacle order.
    movers: Vec<ColliderHandle>,
    /// The edges of each convex polygon (see [`World`]'s field).
    polygon_edges: Vec<Box<[Segment]>>,
    /// The moving obstacles, and their shapes.
    moving: Vec<movers::Mover>,
    mover_shapes: Vec<SharedShape>,
}

/// Insert the map's walls and obstacles into `bodies` and `colliders`.
fn insert_map(map: &Map, bodies: &mut RigidBodySet, colliders: &mut ColliderSet) -> MapColliders {
    let ground = bodies.insert(RigidBodyBuilder::fixed());
    let walls = wall_shapes(&map.arena).map(|(pose, shape)| (None, pose, shape));
    let shapes = walls
        .into_iter()
        .chain(map.obstacles.iter().enumerate().map(|(i, o)| {
            let (pose, shape) = o.to_shape().expect("a validated map has valid shapes");
            (o.motion().map(|m| (i, m)), pose, shape)
        }));
    let mut handles: Vec<ColliderHandle> = Vec::new();
    let mut mover_handles: Vec<ColliderHandle> = Vec::new();
    let mut polygon_edges = Vec::new();
    let mut moving = Vec::new();
    let mut mover_shapes = Vec::new();
    for (motion, pose, shape) in shapes {
        // parry casts rays at convex polygons by GJK iterations, most of a step's cost on the
        // paper map (docs/BENCHMARKS.md); a ray from free space meets a convex polygon first at
        // an edge, and parry's 2-D segment cast is closed-form. The collider stays the solid
        // polygon for the overlap test.
        let mut user_data = scan::user_data_of(&*shape, &pose, motion.is_none());
        if let Some(polygon) = shape.as_convex_polygon() {
            let points = polygon.points();
            let edges = (0..points.len())
                .map(|i| Segment::new(points[i], points[(i + 1) % points.len()]))
                .collect();
            polygon_edges.push(edges);
            user_data = polygon_edges.len() as u128;
        }
        let collider = ColliderBuilder::new(shape.clone()).user_data(user_data);
        match motion {
            None => {
                let collider = collider.position(pose);
                handles.push(colliders.insert_with_parent(collider, ground, bodies));
            }
            Some((i, motion)) => {
                let body = bodies.insert(RigidBodyBuilder::kinematic_position_based().pose(pose));
                let handle = colliders.insert_with_parent(collider, body, bodies);
                mover_handles.push(handle);
                let origin = map.obstacles[i].reference_point();
                moving.push(movers::Mover::new(
                    i,
                    pose,
                    origin,
                    motion.clone(),
                    user_data,
                ));
                mover_shapes.push(shape);
            }
        }
    }
    MapColliders {
        statics: handles,
        movers: mover_handles,
        polygon_edges,
        moving,
        mover_shapes,
    }
}

/// Queries of every static collider, for the movers' legs (which no robot's body limits).
fn all_static<'a>(
    broad_phase: &'a BroadPhaseBvh,
    narrow_phase: &'a NarrowPhase,
    bodies: &'a RigidBodySet,
    colliders: &'a ColliderSet,
) -> QueryPipeline<'a> {
    broad_phase.as_query_pipeline(
        narrow_phase.query_dispatcher(),
        bodies,
        colliders,
        QueryFilter::default(),
    )
}

#[path = "scan.rs"]
mod scan;

#[cfg(test)]
#[path = "scene_tests.rs"]
mod tests;
