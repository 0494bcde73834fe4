//! TEMPORARY stand-in for navpath's `crate::world::NavGrid` (same signatures), until that
//! branch is merged: free space by the world's own overlap query, every free point reachable,
//! straight-line lengths.

use crate::world::{Map, Pose2, World};
use crate::{Real, Result};

pub(crate) struct NavGrid {
    world: World,
}

impl NavGrid {
    pub fn new(map: &Map, robot_radius: Real) -> Result<NavGrid> {
        Ok(NavGrid {
            world: World::new(map, robot_radius),
        })
    }
    pub fn is_free(&self, x: Real, y: Real) -> bool {
        !self.world.robot_overlaps_static(Pose2::new(x, y, 0.0))
    }
    pub fn reachable(&self, _from: (Real, Real), to: (Real, Real)) -> bool {
        self.is_free(to.0, to.1)
    }
    pub fn shortest_path_length(&self, from: (Real, Real), to: (Real, Real)) -> Option<Real> {
        Some((to.0 - from.0).hypot(to.1 - from.1))
    }
}

pub(crate) fn map_goals(_map: &Map) -> Vec<[Real; 2]> {
    Vec::new()
}
