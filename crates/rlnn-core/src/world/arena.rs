//! The walled rectangle every map is set in.

use rapier2d::parry::shape::SharedShape;
use serde::{Deserialize, Serialize};

use super::pose::{RapierPose, pose_at};
use crate::Real;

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
    pub(crate) fn default_wall_thickness() -> Real {
        0.1
    }
}

/// The longest side an arena may have, in metres. The paper's room is 8 m; at the default
/// 0.25 m coverage cells a 1000 m square has 16 million cells, about the most a coverage grid
/// holds, and larger arenas made `rlnn map check` scan for minutes.
pub const MAX_ARENA_SIDE: Real = 1000.0;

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
