//! Maps: the TOML schema, its validation, and the built-in maps.

use std::path::Path;

use rapier2d::parry::query;
use rapier2d::parry::shape::{Ball, SharedShape};
use rapier2d::parry::transformation::convex_hull;
use serde::{Deserialize, Serialize};

use super::grid::{Grid, GridFiles, GridInfo, GridSource};
use super::motion::{Motion, WaypointPath};
use super::{Pose2, RapierPose, Vector};
use crate::{Error, Real, Result};

/// A map: a walled rectangular arena, the robot's start pose, and the obstacles inside.
///
/// Coordinates are metres with the origin at the arena's lower-left corner; angles are radians,
/// 0 along +x, counter-clockwise positive. See `docs/maps.md` for the schema.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Map {
    /// A short name, shown in summaries and run folders.
    pub name: String,
    /// The arena the four walls enclose.
    pub arena: Arena,
    /// Where the robot starts, and returns to after a collision (paper 3.3, step 7). A map
    /// that lists `[[starts]]` and no `[start]` starts one robot at the first of them.
    pub start: Pose2,
    /// The starts of several robots in one world (`[[starts]]`): robot `k` starts at
    /// `starts[k]`. Empty: one robot, at `start`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub starts: Vec<Pose2>,
    /// The obstacles, in file order (errors name them by this index).
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
}

/// The least clearance between the discs of two robots at their starts, in metres: starts
/// closer than two robot radii and this could not all be taken at once.
pub const START_CLEARANCE: Real = 0.05;

/// A map file as written: its arena given by `[arena]`, or read from an occupancy grid
/// (`[grid]`, see [`super::grid`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    name: String,
    arena: Option<Arena>,
    grid: Option<GridSource>,
    start: Option<Pose2>,
    #[serde(default)]
    starts: Vec<Pose2>,
    #[serde(default)]
    obstacles: Vec<Obstacle>,
}

/// The walled rectangle `[0, width] x [0, height]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arena {
    /// Inner width in metres.
    pub width: Real,
    /// Inner height in metres.
    pub height: Real,
    /// Thickness of the four walls, outside the rectangle. Only matters to drawings: the
    /// inner faces are what the robot meets.
    #[serde(default = "Arena::default_wall_thickness")]
    pub wall_thickness: Real,
}

impl Arena {
    fn default_wall_thickness() -> Real {
        0.1
    }
}

/// One obstacle. The `shape` key selects the variant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum Obstacle {
    /// A disc.
    Circle {
        /// Centre `[x, y]`.
        center: [Real; 2],
        /// Radius in metres.
        radius: Real,
        /// How it moves, if it does ([`Motion`]); absent: it stays put.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        motion: Option<Motion>,
    },
    /// A rectangle, rotated by `angle` about its centre.
    Box {
        /// Centre `[x, y]`.
        center: [Real; 2],
        /// Half width and half height.
        half_extents: [Real; 2],
        /// Rotation in radians.
        #[serde(default)]
        angle: Real,
        /// How it moves, if it does ([`Motion`]); absent: it stays put.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        motion: Option<Motion>,
    },
    /// A convex polygon, its vertices in either winding order.
    Polygon {
        /// At least three vertices `[x, y]`, strictly convex.
        points: Vec<[Real; 2]>,
        /// How it moves, if it does ([`Motion`]); absent: it stays put.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        motion: Option<Motion>,
    },
    /// A straight wall segment of some thickness (a thin rotated box).
    Wall {
        /// One end `[x, y]` of the centre line.
        from: [Real; 2],
        /// The other end.
        to: [Real; 2],
        /// Thickness in metres.
        thickness: Real,
        /// How it moves, if it does ([`Motion`]); absent: it stays put.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        motion: Option<Motion>,
    },
}

impl Obstacle {
    /// The schema's name of this obstacle's shape.
    pub fn kind(&self) -> &'static str {
        match self {
            Obstacle::Circle { .. } => "circle",
            Obstacle::Box { .. } => "box",
            Obstacle::Polygon { .. } => "polygon",
            Obstacle::Wall { .. } => "wall",
        }
    }

    /// How the obstacle moves, if it does.
    pub fn motion(&self) -> Option<&Motion> {
        match self {
            Obstacle::Circle { motion, .. }
            | Obstacle::Box { motion, .. }
            | Obstacle::Polygon { motion, .. }
            | Obstacle::Wall { motion, .. } => motion.as_ref(),
        }
    }

    /// The point a motion moves and reported poses place: a circle's or box's centre, a wall's
    /// midpoint, the mean of a polygon's vertices.
    pub fn reference_point(&self) -> [Real; 2] {
        match self {
            Obstacle::Circle { center, .. } | Obstacle::Box { center, .. } => *center,
            Obstacle::Polygon { points, .. } => {
                let n = points.len().max(1) as Real;
                let (sx, sy) = points
                    .iter()
                    .fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
                [sx / n, sy / n]
            }
            Obstacle::Wall { from, to, .. } => [(from[0] + to[0]) * 0.5, (from[1] + to[1]) * 0.5],
        }
    }

    /// The obstacle as a parry shape and its pose, or what is wrong with it.
    ///
    /// This is the single place a map's numbers become geometry: validation, the world, the
    /// map generator and drawings all go through it.
    pub fn to_shape(&self) -> std::result::Result<(RapierPose, SharedShape), String> {
        fn finite(name: &str, values: &[Real]) -> std::result::Result<(), String> {
            match values.iter().find(|v| !v.is_finite()) {
                Some(v) => Err(format!("`{name}` must be finite, got {v}")),
                None => Ok(()),
            }
        }
        fn positive(name: &str, v: Real) -> std::result::Result<(), String> {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(format!(
                    "`{name}` must be a positive number of metres, got {v}"
                ))
            }
        }
        match self {
            Obstacle::Circle { center, radius, .. } => {
                finite("center", center)?;
                positive("radius", *radius)?;
                Ok((pose_at(*center, 0.0), SharedShape::ball(*radius)))
            }
            Obstacle::Box {
                center,
                half_extents,
                angle,
                ..
            } => {
                finite("center", center)?;
                finite("angle", &[*angle])?;
                positive("half_extents[0]", half_extents[0])?;
                positive("half_extents[1]", half_extents[1])?;
                Ok((
                    pose_at(*center, *angle),
                    SharedShape::cuboid(half_extents[0], half_extents[1]),
                ))
            }
            Obstacle::Polygon { points, .. } => {
                if points.len() < 3 {
                    return Err(format!(
                        "a polygon needs at least 3 points, got {}",
                        points.len()
                    ));
                }
                for (i, p) in points.iter().enumerate() {
                    finite(&format!("points[{i}]"), p)?;
                }
                let vertices: Vec<Vector> =
                    points.iter().map(|p| Vector::new(p[0], p[1])).collect();
                let hull = convex_hull(&vertices);
                if hull.len() < 3 {
                    return Err("the polygon's points are collinear: it has no area".into());
                }
                if hull.len() != vertices.len() {
                    let inner = vertices
                        .iter()
                        .position(|v| !hull.contains(v))
                        .map_or(String::new(), |i| {
                            format!(" (points[{i}] is inside it or on an edge)")
                        });
                    return Err(format!(
                        "the polygon is not strictly convex{inner}; split it into convex polygons"
                    ));
                }
                let shape = SharedShape::convex_polyline(hull).ok_or_else(|| {
                    "the polygon is degenerate (points too close together)".to_string()
                })?;
                Ok((RapierPose::identity(), shape))
            }
            Obstacle::Wall {
                from,
                to,
                thickness,
                ..
            } => {
                finite("from", from)?;
                finite("to", to)?;
                positive("thickness", *thickness)?;
                let (a, b) = (Vector::new(from[0], from[1]), Vector::new(to[0], to[1]));
                let length = a.distance(b);
                if length <= 1e-6 {
                    return Err(
                        "the wall has zero length: `from` and `to` are the same point".into(),
                    );
                }
                let d = b - a;
                let mid = (a + b) * 0.5;
                Ok((
                    pose_at([mid.x, mid.y], d.y.atan2(d.x)),
                    SharedShape::cuboid(length * 0.5, thickness * 0.5),
                ))
            }
        }
    }
}

fn pose_at(center: [Real; 2], angle: Real) -> RapierPose {
    RapierPose::new(Vector::new(center[0], center[1]), angle)
}

/// The four arena walls as shapes: boxes just outside `[0, w] x [0, h]`, overlapping at the
/// corners so no ray escapes between them.
pub(crate) fn wall_shapes(arena: &Arena) -> [(RapierPose, SharedShape); 4] {
    let (w, h, t) = (arena.width, arena.height, arena.wall_thickness.max(0.01));
    let horizontal = SharedShape::cuboid(w * 0.5 + t, t * 0.5);
    let vertical = SharedShape::cuboid(t * 0.5, h * 0.5 + t);
    [
        (pose_at([w * 0.5, -t * 0.5], 0.0), horizontal.clone()),
        (pose_at([w * 0.5, h + t * 0.5], 0.0), horizontal),
        (pose_at([-t * 0.5, h * 0.5], 0.0), vertical.clone()),
        (pose_at([w + t * 0.5, h * 0.5], 0.0), vertical),
    ]
}

/// The built-in maps: name and TOML text, embedded in the binary.
pub const BUILTIN_MAPS: &[(&str, &str)] = &[
    ("paper", include_str!("../../../../maps/paper.toml")),
    ("empty", include_str!("../../../../maps/empty.toml")),
    ("corridor", include_str!("../../../../maps/corridor.toml")),
    ("warehouse", include_str!("../../../../maps/warehouse.toml")),
    ("office", include_str!("../../../../maps/office.toml")),
    ("swarm", include_str!("../../../../maps/swarm.toml")),
];

/// The files the built-in grid maps name (their `map_server` YAML and image), by file name.
const BUILTIN_GRID_FILES: &[(&str, &[u8])] = &[
    (
        "office.yaml",
        include_bytes!("../../../../maps/office.yaml"),
    ),
    ("office.pgm", include_bytes!("../../../../maps/office.pgm")),
];

/// The longest side an arena may have, in metres. The paper's room is 8 m; at the default
/// 0.25 m coverage cells a 1000 m square has 16 million cells, about the most a coverage grid
/// holds, and larger arenas made `rlnn map check` scan for minutes.
pub const MAX_ARENA_SIDE: Real = 1000.0;

/// The robot radius validation assumes when a map is loaded on its own (paper 4.2: 0.5 m
/// diameter). The env re-checks the start pose with its configured robot.
pub const DEFAULT_ROBOT_RADIUS: Real = 0.25;

impl Map {
    /// Parse and validate a map from TOML text; `source_name` names it in errors. A `[grid]`
    /// YAML path is taken relative to the working directory.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Map> {
        Ok(Map::parse(text, source_name, GridFiles::Disk(Path::new(".")))?.0)
    }

    /// Read, parse and validate a map file.
    pub fn load(path: impl AsRef<Path>) -> Result<Map> {
        Ok(Map::load_with_grid(path)?.0)
    }

    /// [`Map::load`], with what the map's occupancy grid was, if it has one (`[grid]`, its
    /// YAML relative to the map file).
    pub fn load_with_grid(path: impl AsRef<Path>) -> Result<(Map, Option<GridInfo>)> {
        let path = path.as_ref();
        let text = crate::input::read_text(path)?;
        let base = path.parent().unwrap_or(Path::new("."));
        Map::parse(&text, &path.display().to_string(), GridFiles::Disk(base))
    }

    fn parse(
        text: &str,
        source_name: &str,
        files: GridFiles<'_>,
    ) -> Result<(Map, Option<GridInfo>)> {
        let file: MapFile = toml::from_str(text).map_err(|e| Error::Parse {
            source_name: source_name.to_string(),
            message: one_line(&e.to_string()),
        })?;
        let err = |location: &str, message: String| Error::InvalidMap {
            source_name: source_name.to_string(),
            location: location.to_string(),
            message,
        };
        let MapFile {
            name,
            arena,
            grid,
            start,
            starts,
            mut obstacles,
        } = file;
        let Some(start) = start.or(starts.first().copied()) else {
            return Err(err(
                "start",
                "a map needs a `[start]` pose (or `[[starts]]`, one per robot)".into(),
            ));
        };
        let (map, info) = match (arena, grid) {
            (Some(arena), None) => {
                let map = Map {
                    name,
                    arena,
                    start,
                    starts,
                    obstacles,
                };
                (map, None)
            }
            (None, Some(source)) => {
                let grid = Grid::load(&source, files)?;
                let (width, height) = grid.extent();
                if grid.blocked_at(start.x, start.y) {
                    return Err(err(
                        "start",
                        format!(
                            "({}, {}) is in a wall cell of the grid (occupied or unknown in {}); \
                             start the robot in a free cell",
                            start.x,
                            start.y,
                            grid.info.image.display()
                        ),
                    ));
                }
                let mut info = grid.info.clone();
                info.first_wall = obstacles.len();
                let walls = grid.wall_boxes();
                info.walls = walls.len();
                if let Some(i) = overlapping_start(&walls, start, DEFAULT_ROBOT_RADIUS) {
                    let Obstacle::Box { center, .. } = &walls[i] else {
                        unreachable!("grid walls are boxes")
                    };
                    return Err(err(
                        "start",
                        format!(
                            "the robot (radius {DEFAULT_ROBOT_RADIUS} m) at ({}, {}) touches the grid's \
                             walls near ({}, {}); move the start into the open",
                            start.x, start.y, center[0], center[1]
                        ),
                    ));
                }
                obstacles.extend(walls);
                let arena = Arena {
                    width,
                    height,
                    wall_thickness: Arena::default_wall_thickness(),
                };
                let map = Map {
                    name,
                    arena,
                    start,
                    starts,
                    obstacles,
                };
                (map, Some(info))
            }
            (Some(_), Some(_)) => {
                return Err(err(
                    "grid",
                    "a map takes its arena from `[arena]` or from `[grid]`, not both".into(),
                ));
            }
            (None, None) => {
                return Err(Error::Parse {
                    source_name: source_name.to_string(),
                    message: "missing `[arena]` (or `[grid]`, an occupancy-grid map)".into(),
                });
            }
        };
        map.validate(source_name, DEFAULT_ROBOT_RADIUS)?;
        Ok((map, info))
    }

    /// A built-in map by name.
    pub fn builtin(name: &str) -> Result<Map> {
        Ok(Map::builtin_with_grid(name)?.0)
    }

    /// [`Map::builtin`], with what its occupancy grid was, if it has one (`office`).
    pub fn builtin_with_grid(name: &str) -> Result<(Map, Option<GridInfo>)> {
        let (_, text) = BUILTIN_MAPS
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| Error::UnknownMap {
                name: name.to_string(),
                known: builtin_names().join(", "),
            })?;
        let files = GridFiles::Embedded(BUILTIN_GRID_FILES);
        Map::parse(text, &format!("built-in map `{name}`"), files)
    }

    /// A built-in map name, or else a path to a TOML file: what the CLI's `--map` takes.
    pub fn resolve(name_or_path: &str) -> Result<Map> {
        Ok(Map::resolve_with_grid(name_or_path)?.0)
    }

    /// [`Map::resolve`], with what the map's occupancy grid was, if it has one.
    pub fn resolve_with_grid(name_or_path: &str) -> Result<(Map, Option<GridInfo>)> {
        if BUILTIN_MAPS.iter().any(|(n, _)| *n == name_or_path) {
            return Map::builtin_with_grid(name_or_path);
        }
        let path = Path::new(name_or_path);
        if path.extension().is_some() || path.components().count() > 1 || path.exists() {
            Map::load_with_grid(path)
        } else {
            Err(Error::UnknownMap {
                name: name_or_path.to_string(),
                known: builtin_names().join(", "),
            })
        }
    }

    /// The map as TOML text (what `rlnn map gen` writes; parses back to an equal map).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a map always serialises")
    }

    /// Check the map describes a world a robot of `robot_radius` can start in.
    pub fn validate(&self, source_name: &str, robot_radius: Real) -> Result<()> {
        let err = |location: &str, message: String| Error::InvalidMap {
            source_name: source_name.to_string(),
            location: location.to_string(),
            message,
        };
        let Arena {
            width,
            height,
            wall_thickness,
        } = self.arena;
        for (key, v) in [("width", width), ("height", height)] {
            if v > MAX_ARENA_SIDE {
                return Err(err(
                    "arena",
                    format!("`{key}` must be at most {MAX_ARENA_SIDE} m, got {v}"),
                ));
            }
            if !(v.is_finite() && v > 2.0 * robot_radius) {
                return Err(err(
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
            return Err(err(
                "arena",
                format!("`wall_thickness` must be positive, got {wall_thickness}"),
            ));
        }
        self.check_start_fits(self.start, robot_radius)
            .map_err(|m| err("start", m))?;
        for (i, &pose) in self.starts.iter().enumerate() {
            let location = format!("starts[{i}]");
            self.check_start_fits(pose, robot_radius)
                .map_err(|m| err(&location, m))?;
        }
        for (i, obstacle) in self.obstacles.iter().enumerate() {
            let location = format!("obstacles[{i}] ({})", obstacle.kind());
            let (pose, shape) = obstacle.to_shape().map_err(|m| err(&location, m))?;
            let aabb = shape.compute_aabb(&pose);
            if aabb.maxs.x <= 0.0
                || aabb.maxs.y <= 0.0
                || aabb.mins.x >= width
                || aabb.mins.y >= height
            {
                return Err(err(
                    &location,
                    format!("lies entirely outside the {width} x {height} m arena"),
                ));
            }
        }
        if let Some(i) = overlapping_start(&self.obstacles, self.start, robot_radius) {
            let location = format!("obstacles[{i}] ({})", self.obstacles[i].kind());
            let Pose2 { x, y, .. } = self.start;
            return Err(err(
                &location,
                format!(
                    "overlaps the robot's start pose ({x}, {y}) (robot radius {robot_radius} m); \
                     move the obstacle or the start"
                ),
            ));
        }
        for (k, &pose) in self.starts.iter().enumerate() {
            let location = format!("starts[{k}]");
            if let Some(i) = overlapping_start(&self.obstacles, pose, robot_radius) {
                return Err(err(
                    &location,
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
                    return Err(err(
                        &location,
                        format!(
                            "({}, {}) is {gap:.3} m from starts[{j}] ({}, {}); starts must be at \
                             least two robot radii and {START_CLEARANCE} m apart ({least} m)",
                            pose.x, pose.y, other.x, other.y
                        ),
                    ));
                }
            }
        }
        for (i, obstacle) in self.obstacles.iter().enumerate() {
            if let Some(motion) = obstacle.motion() {
                self.check_mover(i, motion, robot_radius)
                    .map_err(|(location, message)| err(&location, message))?;
            }
        }
        Ok(())
    }

    /// The checks of a moving obstacle `i` beyond its shape: its motion's values, and that a
    /// reset will find the start clear (a path keeps off the start disc; a reflecting mover
    /// starts clear of what it reflects off, or it would be caught inside). Errors are a
    /// location and a message.
    fn check_mover(
        &self,
        i: usize,
        motion: &Motion,
        robot_radius: Real,
    ) -> std::result::Result<(), (String, String)> {
        let obstacle = &self.obstacles[i];
        let (width, height) = (self.arena.width, self.arena.height);
        motion
            .check(obstacle.reference_point(), width, height)
            .map_err(|(key, message)| (format!("obstacles[{i}].motion.{key}"), message))?;
        let (pose, shape) = obstacle.to_shape().expect("checked before the motions");
        let robot = Ball::new(robot_radius);
        match motion {
            Motion::Waypoints { points, mode, .. } => {
                let at = obstacle.reference_point();
                for start_pose in std::iter::once(self.start).chain(self.starts.iter().copied()) {
                    let start = pose_at([start_pose.x, start_pose.y], start_pose.theta);
                    for (j, (a, b)) in WaypointPath::new(points, *mode).segments().enumerate() {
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
                            return Err((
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
            }
            Motion::Bounce { .. } | Motion::RandomWalk { .. } => {
                let location = format!("obstacles[{i}] ({})", obstacle.kind());
                let touches = |p: &RapierPose, other: &dyn rapier2d::parry::shape::Shape| {
                    query::intersection_test(&pose, shape.as_ref(), p, other)
                        .map_or(true, |hit| hit.intersecting)
                };
                if wall_shapes(&self.arena)
                    .iter()
                    .any(|(p, wall)| touches(p, wall.as_ref()))
                {
                    return Err((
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
                        return Err((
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
            }
        }
        Ok(())
    }

    /// The robots' starts: `starts`, or `[start]` alone when the map lists none.
    pub fn robot_starts(&self) -> Vec<Pose2> {
        if self.starts.is_empty() {
            vec![self.start]
        } else {
            self.starts.clone()
        }
    }

    /// Whether a robot of `robot_radius` at `pose` is finite and inside the arena; the error
    /// message says how it is not.
    fn check_start_fits(&self, pose: Pose2, robot_radius: Real) -> std::result::Result<(), String> {
        let Pose2 { x, y, theta } = pose;
        let (width, height) = (self.arena.width, self.arena.height);
        if ![x, y, theta].iter().all(|v| v.is_finite()) {
            return Err(format!(
                "x, y and theta must be finite, got ({x}, {y}, {theta})"
            ));
        }
        if x < robot_radius
            || x > width - robot_radius
            || y < robot_radius
            || y > height - robot_radius
        {
            return Err(format!(
                "the robot (radius {robot_radius} m) at ({x}, {y}) does not fit inside the \
                 {width} x {height} m arena: keep x in [{robot_radius}, {}] and y in [{robot_radius}, {}]",
                width - robot_radius,
                height - robot_radius
            ));
        }
        Ok(())
    }

    /// Area of the arena in square metres.
    pub fn arena_area(&self) -> Real {
        self.arena.width * self.arena.height
    }
}

/// The first of `obstacles` (valid shapes) that a robot of `robot_radius` at `start` overlaps.
fn overlapping_start(obstacles: &[Obstacle], start: Pose2, robot_radius: Real) -> Option<usize> {
    let robot = Ball::new(robot_radius);
    let start_pose = pose_at([start.x, start.y], start.theta);
    obstacles.iter().position(|obstacle| {
        obstacle.to_shape().is_ok_and(|(pose, shape)| {
            query::intersection_test(&start_pose, &robot, &pose, shape.as_ref())
                .map_or(true, |hit| hit.intersecting)
        })
    })
}

/// The names of the built-in maps.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN_MAPS.iter().map(|(n, _)| *n).collect()
}

/// TOML errors span several lines (a source excerpt with a caret); errors here are one line.
fn one_line(message: &str) -> String {
    let mut lines = message.lines().map(str::trim).filter(|l| {
        !l.is_empty() && !l.starts_with('|') && !l.chars().all(|c| c == '^' || c == ' ')
    });
    let head = lines.next().unwrap_or_default().to_string();
    let rest: Vec<&str> = lines
        .filter(|l| !l.chars().next().is_some_and(|c| c.is_ascii_digit()))
        .collect();
    if rest.is_empty() {
        head
    } else {
        format!("{head}: {}", rest.join("; "))
    }
}
