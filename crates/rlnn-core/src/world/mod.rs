//! The physical world: the map's walls and obstacles as rapier2d colliders, the robot as a
//! rapier body, and the two scene queries the robot needs (ray casts and disc overlap).
//!
//! This is the only module that knows rapier; everything else sees [`Pose2`] and plain floats.
//!
//! - [`Map`] (`map`): the TOML schema and its loading; `arena`, `obstacle` and `motion` are its
//!   parts, `validate` its checks, `builtin` the maps shipped in the binary, `grid` the
//!   occupancy-grid images a map may take its walls from (`grid_image` decodes them),
//!   `generate` random maps.
//! - [`World`] (`scene`): a map built in rapier, with the queries; `scan` (beside it) casts its
//!   rays among the colliders gathered within reach, `movers` moves its moving obstacles,
//!   `static_gather` lets a robot's contact test and sensing share one gathering, and [`Fan`]
//!   (`fan`) groups a LiDAR's beams in wedges that its scan culls neighbours by.
//! - [`NavGrid`] (`nav_grid`): a map's static free space for one robot radius, and the
//!   shortest collision-free paths through it; [`Difficulty`] (`difficulty`): BARN's metrics
//!   along those paths.
//! - [`nav_suite`] (`nav_suite`): the navigation suite's generated rooms, `nav-000` on.
//! - [`RobotConfig`] (`robot`): the differential-drive robot and its five actions.
//! - [`Pose2`] (`pose`): poses, and the crate's aliases of rapier's math types.

mod arena;
mod builtin;
mod difficulty;
mod fan;
mod generate;
mod grid;
mod grid_image;
mod map;
mod motion;
mod movers;
mod nav_grid;
mod nav_index;
mod nav_suite;
mod obstacle;
mod pose;
mod robot;
mod scene;
mod static_gather;
mod validate;

pub use arena::{Arena, MAX_ARENA_SIDE};
pub use builtin::{BUILTIN_MAPS, builtin_names, is_builtin_name};
pub use difficulty::{
    CLEARANCE_SCALE, DIMENSION_SCALE, DISPERSION_RADIUS, Difficulty, HARD_FROM, MEDIUM_FROM,
    PATH_STEP, RAYS, TORTUOSITY_SCALE, Tier, VISIBILITY_SCALE,
};
pub use fan::Fan;
pub use generate::{MapGenerator, generate_map};
pub use grid::{GridInfo, GridSource, MAX_GRID_SIDE, MAX_GRID_WALL_BOXES};
pub(crate) use map::is_grid_yaml;
pub use map::{DEFAULT_ROBOT_RADIUS, Goal, Map};
pub use motion::{MAX_MOVER_SPEED, Motion, PathMode};
pub use movers::{Leg, MoverState, MoversState, TURN_SECONDS};
pub use nav_grid::{MAX_NAV_CELLS, NAV_CELL, NavGrid};
pub use nav_index::{
    NAV_INDEX_COLUMNS, NAV_INDEX_CSV, NavEntry, nav_index, nav_index_csv, nav_room_hash,
};
pub use nav_suite::{
    NAV_PREFIX, NAV_ROOMS, NavRoom, RoomKind, Split, nav_room, nav_room_at, nav_room_index,
    nav_room_kind, nav_room_map, nav_room_name, nav_room_named, nav_room_split, nav_suite,
};
pub use obstacle::Obstacle;
pub use pose::Pose2;
pub use robot::{Action, RobotConfig, WheelSpeeds, wrap_angle};
pub use scene::World;
pub use validate::START_CLEARANCE;
