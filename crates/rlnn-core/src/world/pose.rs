//! Poses in the plane, and the one alias of each rapier math type the crate uses.

use serde::{Deserialize, Serialize};

use crate::Real;

/// rapier's planar pose (glam-based since rapier 0.32). The one alias of it in the crate.
pub(crate) type RapierPose = rapier2d::math::Pose;
/// rapier's 2-vector (glam `Vec2`).
pub(crate) type Vector = rapier2d::math::Vector;

/// A planar pose: position in metres, heading in radians (0 along +x, counter-clockwise).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose2 {
    /// x in metres.
    pub x: Real,
    /// y in metres.
    pub y: Real,
    /// Heading in radians.
    #[serde(default)]
    pub theta: Real,
}

impl Pose2 {
    /// A pose from its parts.
    pub fn new(x: Real, y: Real, theta: Real) -> Self {
        Pose2 { x, y, theta }
    }

    pub(crate) fn to_rapier(self) -> RapierPose {
        RapierPose::new(Vector::new(self.x, self.y), self.theta)
    }
}

/// The rapier pose of a point and a heading.
pub(crate) fn pose_at(center: [Real; 2], angle: Real) -> RapierPose {
    RapierPose::new(Vector::new(center[0], center[1]), angle)
}
