//! One obstacle of a map, as the schema writes it, and its geometry.

use rapier2d::parry::query;
use rapier2d::parry::shape::{Ball, SharedShape};
use rapier2d::parry::transformation::convex_hull;
use serde::{Deserialize, Serialize};

use super::motion::Motion;
use super::pose::{Pose2, RapierPose, Vector, pose_at};
use crate::Real;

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

/// The first of `obstacles` (valid shapes) that a robot of `robot_radius` at `start` overlaps.
pub(crate) fn overlapping_start(
    obstacles: &[Obstacle],
    start: Pose2,
    robot_radius: Real,
) -> Option<usize> {
    let robot = Ball::new(robot_radius);
    let start_pose = pose_at([start.x, start.y], start.theta);
    obstacles.iter().position(|obstacle| {
        obstacle.to_shape().is_ok_and(|(pose, shape)| {
            query::intersection_test(&start_pose, &robot, &pose, shape.as_ref())
                .map_or(true, |hit| hit.intersecting)
        })
    })
}
