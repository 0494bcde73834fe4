//! A map's validation: that a robot of a given radius can start in the world it describes.

use rapier2d::parry::query;
use rapier2d::parry::shape::{Ball, Shape};

use super::arena::{Arena, MAX_ARENA_SIDE, wall_shapes};
use super::map::Map;
use super::motion::{Motion, PathMode, WaypointPath};
use super::nav_grid::NavGrid;
use super::obstacle::overlapping_start;
use super::pose::{Pose2, RapierPose, Vector, pose_at};
use crate::error::MapFault;
use crate::{Real, Result};

/// The least clearance between the discs of two robots at their starts, in metres: starts
/// closer than two robot radii and this could not all be taken at once.
pub const START_CLEARANCE: Real = 0.05;

type Checked = std::result::Result<(), MapFault>;

impl Map {
    /// Check the map describes a world a robot of `robot_radius` can start in; errors name
    /// the map as `source_name`.
    pub fn validate(&self, source_name: &str, robot_radius: Real) -> Result<()> {
        self.check_arena(robot_radius)
            .and_then(|()| self.check_starts_fit(robot_radius))
            .and_then(|()| self.check_obstacles())
            .and_then(|()| self.check_starts_clear(robot_radius))
            .and_then(|()| self.check_movers(robot_radius))
            .and_then(|()| self.check_goals(robot_radius))
            .map_err(|fault| fault.in_map(source_name))
    }

    /// The arena and the obstacles' shapes, which building a world needs.
    pub(super) fn check_shapes(&self, robot_radius: Real) -> Checked {
        self.check_arena(robot_radius)
            .and_then(|()| self.check_obstacles())
    }

    /// Every listed goal is finite, inside the arena, clear of the obstacles by the robot's
    /// radius, and reachable from every start (on a [`NavGrid`] of the static world, built
    /// only for a map that lists goals).
    fn check_goals(&self, robot_radius: Real) -> Checked {
        if self.goals.is_empty() {
            return Ok(());
        }
        for (i, goal) in self.goals.iter().enumerate() {
            let location = format!("goals[{i}]");
            let pose = Pose2::new(goal.x, goal.y, 0.0);
            self.check_start_fits(pose, robot_radius, &location)?;
            if let Some(j) = overlapping_start(&self.obstacles, pose, robot_radius) {
                return Err(MapFault::new(
                    location,
                    format!(
                        "the robot (radius {robot_radius} m) at the goal ({}, {}) overlaps \
                         obstacles[{j}] ({}); move the goal into the open",
                        goal.x,
                        goal.y,
                        self.obstacles[j].kind()
                    ),
                ));
            }
        }
        let grid = NavGrid::shared_built(self, robot_radius);
        for (i, goal) in self.goals.iter().enumerate() {
            for (k, start) in self.robot_starts().iter().enumerate() {
                if grid.reachable((start.x, start.y), (goal.x, goal.y)) {
                    continue;
                }
                let which = if self.starts.is_empty() {
                    "start".to_string()
                } else {
                    format!("starts[{k}]")
                };
                return Err(MapFault::new(
                    format!("goals[{i}]"),
                    format!(
                        "({}, {}) cannot be reached from the {which} ({}, {}) by the robot \
                         (radius {robot_radius} m): walls or static obstacles close it off; move \
                         the goal or open a way to it",
                        goal.x, goal.y, start.x, start.y
                    ),
                ));
            }
        }
        Ok(())
    }

    fn check_arena(&self, robot_radius: Real) -> Checked {
        let Arena {
            width,
            height,
            wall_thickness,
        } = self.arena;
        for (key, v) in [("width", width), ("height", height)] {
            if v > MAX_ARENA_SIDE {
                return Err(MapFault::new(
                    "arena",
                    format!("`{key}` must be at most {MAX_ARENA_SIDE} m, got {v}"),
                ));
            }
            if !(v.is_finite() && v > 2.0 * robot_radius) {
                return Err(MapFault::new(
                    "arena",
                    format!(
                        "`{key}` must be a finite number of metres larger than the robot's \
                         diameter ({}), got {v}",
                        2.0 * robot_radius
                    ),
                ));
            }
        }
        if !(wall_thickness.is_finite() && wall_thickness > 0.0) {
            return Err(MapFault::new(
                "arena",
                format!("`wall_thickness` must be positive, got {wall_thickness}"),
            ));
        }
        Ok(())
    }

    /// Every start is finite and inside the arena.
    fn check_starts_fit(&self, robot_radius: Real) -> Checked {
        self.check_start_fits(self.start, robot_radius, "start")?;
        for (i, &pose) in self.starts.iter().enumerate() {
            self.check_start_fits(pose, robot_radius, &format!("starts[{i}]"))?;
        }
        Ok(())
    }

    /// Every obstacle is a valid shape, at least partly inside the arena.
    fn check_obstacles(&self) -> Checked {
        let (width, height) = (self.arena.width, self.arena.height);
        for (i, obstacle) in self.obstacles.iter().enumerate() {
            let location = format!("obstacles[{i}] ({})", obstacle.kind());
            let (pose, shape) = obstacle
                .to_shape()
                .map_err(|m| MapFault::new(location.as_str(), m))?;
            let aabb = shape.compute_aabb(&pose);
            if aabb.maxs.x <= 0.0
                || aabb.maxs.y <= 0.0
                || aabb.mins.x >= width
                || aabb.mins.y >= height
            {
                return Err(MapFault::new(
                    location,
                    format!("lies entirely outside the {width} x {height} m arena"),
                ));
            }
        }
        Ok(())
    }

    /// No start overlaps an obstacle, and the starts of several robots keep apart.
    fn check_starts_clear(&self, robot_radius: Real) -> Checked {
        if let Some(i) = overlapping_start(&self.obstacles, self.start, robot_radius) {
            let Pose2 { x, y, .. } = self.start;
            return Err(MapFault::new(
                format!("obstacles[{i}] ({})", self.obstacles[i].kind()),
                format!(
                    "overlaps the robot's start pose ({x}, {y}) (robot radius {robot_radius} m); \
                     move the obstacle or the start"
                ),
            ));
        }
        for (k, &pose) in self.starts.iter().enumerate() {
            let location = format!("starts[{k}]");
            if let Some(i) = overlapping_start(&self.obstacles, pose, robot_radius) {
                return Err(MapFault::new(
                    location,
                    format!(
                        "the robot (radius {robot_radius} m) at ({}, {}) overlaps obstacles[{i}] \
                         ({}); move the start or the obstacle",
                        pose.x,
                        pose.y,
                        self.obstacles[i].kind()
                    ),
                ));
            }
            let least = 2.0 * robot_radius + START_CLEARANCE;
            for (j, other) in self.starts[..k].iter().enumerate() {
                let gap = (pose.x - other.x).hypot(pose.y - other.y);
                if gap.is_nan() || gap < least {
                    return Err(MapFault::new(
                        location,
                        format!(
                            "({}, {}) is {gap:.3} m from starts[{j}] ({}, {}); starts must be at \
                             least two robot radii and {START_CLEARANCE} m apart ({least} m)",
                            pose.x, pose.y, other.x, other.y
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn check_movers(&self, robot_radius: Real) -> Checked {
        for (i, obstacle) in self.obstacles.iter().enumerate() {
            if let Some(motion) = obstacle.motion() {
                self.check_mover(i, motion, robot_radius)?;
            }
        }
        Ok(())
    }

    /// The checks of a moving obstacle `i` beyond its shape: its motion's values, and that a
    /// reset will find the start clear (a path keeps off the start disc; a reflecting mover
    /// starts clear of what it reflects off, or it would be caught inside).
    fn check_mover(&self, i: usize, motion: &Motion, robot_radius: Real) -> Checked {
        let obstacle = &self.obstacles[i];
        motion
            .check(
                obstacle.reference_point(),
                self.arena.width,
                self.arena.height,
            )
            .map_err(|f| {
                MapFault::new(format!("obstacles[{i}].motion.{}", f.location), f.message)
            })?;
        match motion {
            Motion::Waypoints { points, mode, .. } => {
                self.check_path_clear_of_starts(i, points, *mode, robot_radius)
            }
            Motion::Bounce { .. } | Motion::RandomWalk { .. } => {
                self.check_starts_clear_of(i, motion)
            }
        }
    }

    /// A waypoint mover `i`'s path never passes over a start.
    fn check_path_clear_of_starts(
        &self,
        i: usize,
        points: &[[Real; 2]],
        mode: PathMode,
        robot_radius: Real,
    ) -> Checked {
        let obstacle = &self.obstacles[i];
        let (pose, shape) = obstacle.to_shape().expect("checked before the motions");
        let robot = Ball::new(robot_radius);
        let at = obstacle.reference_point();
        for start_pose in std::iter::once(self.start).chain(self.starts.iter().copied()) {
            let start = pose_at([start_pose.x, start_pose.y], start_pose.theta);
            for (j, (a, b)) in WaypointPath::new(points, mode).segments().enumerate() {
                let from = RapierPose::new(
                    pose.translation + Vector::new(a[0] - at[0], a[1] - at[1]),
                    pose.rotation.angle(),
                );
                let sweep = Vector::new(b[0] - a[0], b[1] - a[1]);
                let hit = query::cast_shapes(
                    &from,
                    sweep,
                    shape.as_ref(),
                    &start,
                    Vector::ZERO,
                    &robot,
                    query::ShapeCastOptions::with_max_time_of_impact(1.0),
                )
                .map_or(true, |hit| hit.is_some());
                if hit {
                    let to = (j + 1) % points.len();
                    return Err(MapFault::new(
                        format!("obstacles[{i}].motion.points"),
                        format!(
                            "the path from points[{j}] to points[{to}] passes over the robot's \
                             start ({}, {}) (robot radius {robot_radius} m); keep paths clear \
                             of the start, so that a robot sent back there never lands on a mover",
                            start_pose.x, start_pose.y
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// A reflecting mover `i` starts clear of the walls and the static obstacles it bounces off.
    fn check_starts_clear_of(&self, i: usize, motion: &Motion) -> Checked {
        let obstacle = &self.obstacles[i];
        let (pose, shape) = obstacle.to_shape().expect("checked before the motions");
        let location = format!("obstacles[{i}] ({})", obstacle.kind());
        let touches = |p: &RapierPose, other: &dyn Shape| {
            query::intersection_test(&pose, shape.as_ref(), p, other)
                .map_or(true, |hit| hit.intersecting)
        };
        if wall_shapes(&self.arena)
            .iter()
            .any(|(p, wall)| touches(p, wall.as_ref()))
        {
            return Err(MapFault::new(
                location,
                format!(
                    "a {} mover must start clear of the arena's walls, and it touches them",
                    motion.kind()
                ),
            ));
        }
        for (j, other) in self.obstacles.iter().enumerate() {
            if other.motion().is_some() {
                continue;
            }
            let (p, s) = other.to_shape().expect("checked before the motions");
            if touches(&p, s.as_ref()) {
                return Err(MapFault::new(
                    location,
                    format!(
                        "a {} mover must start clear of the static obstacles it bounces \
                         off, and it touches obstacles[{j}] ({})",
                        motion.kind(),
                        other.kind()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Whether a robot of `robot_radius` at `pose` is finite and inside the arena.
    fn check_start_fits(&self, pose: Pose2, robot_radius: Real, location: &str) -> Checked {
        let Pose2 { x, y, theta } = pose;
        let (width, height) = (self.arena.width, self.arena.height);
        if ![x, y, theta].iter().all(|v| v.is_finite()) {
            return Err(MapFault::new(
                location,
                format!("x, y and theta must be finite, got ({x}, {y}, {theta})"),
            ));
        }
        if x < robot_radius
            || x > width - robot_radius
            || y < robot_radius
            || y > height - robot_radius
        {
            return Err(MapFault::new(
                location,
                format!(
                    "the robot (radius {robot_radius} m) at ({x}, {y}) does not fit inside the \
                     {width} x {height} m arena: keep x in [{robot_radius}, {}] and y in [{robot_radius}, {}]",
                    width - robot_radius,
                    height - robot_radius
                ),
            ));
        }
        Ok(())
    }
}
