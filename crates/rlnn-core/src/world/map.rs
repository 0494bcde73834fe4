//! Maps: the TOML schema and its loading (from text, files, built-in names and occupancy
//! grids). Validation is in `validate`, the built-in maps in `builtin`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::arena::Arena;
use super::grid::{Grid, GridFiles, GridInfo, GridSource};
use super::obstacle::{Obstacle, overlapping_start};
use super::pose::Pose2;
use crate::error::MapFault;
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

    pub(super) fn parse(
        text: &str,
        source_name: &str,
        files: GridFiles<'_>,
    ) -> Result<(Map, Option<GridInfo>)> {
        let file: MapFile = toml::from_str(text).map_err(|e| Error::Parse {
            source_name: source_name.to_string(),
            message: one_line(&e.to_string()),
        })?;
        let err =
            |location: &str, message: String| MapFault::new(location, message).in_map(source_name);
        let MapFile {
            name,
            arena,
            grid,
            start,
            starts,
            obstacles,
        } = file;
        let Some(start) = start.or(starts.first().copied()) else {
            return Err(err(
                "start",
                "a map needs a `[start]` pose (or `[[starts]]`, one per robot)".into(),
            ));
        };
        let (arena, obstacles, info) = match (arena, grid) {
            (Some(arena), None) => (arena, obstacles, None),
            (None, Some(source)) => {
                let (arena, obstacles, info) =
                    Map::grid_world(source_name, &source, files, start, obstacles)?;
                (arena, obstacles, Some(info))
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
        let map = Map {
            name,
            arena,
            start,
            starts,
            obstacles,
        };
        map.validate(source_name, DEFAULT_ROBOT_RADIUS)?;
        Ok((map, info))
    }

    /// The arena and obstacles of a `[grid]` file: the arena is the image's extent, and the
    /// grid's blocked cells become wall boxes after the file's own obstacles.
    fn grid_world(
        source_name: &str,
        source: &GridSource,
        files: GridFiles<'_>,
        start: Pose2,
        mut obstacles: Vec<Obstacle>,
    ) -> Result<(Arena, Vec<Obstacle>, GridInfo)> {
        let err = |message: String| MapFault::new("start", message).in_map(source_name);
        let grid = Grid::load(source, files)?;
        let (width, height) = grid.extent();
        if grid.blocked_at(start.x, start.y) {
            return Err(err(format!(
                "({}, {}) is in a wall cell of the grid (occupied or unknown in {}); \
                     start the robot in a free cell",
                start.x,
                start.y,
                grid.info.image.display()
            )));
        }
        let mut info = grid.info.clone();
        info.first_wall = obstacles.len();
        let walls: Vec<Obstacle> = grid
            .wall_boxes()
            .into_iter()
            .map(|b| Obstacle::Box {
                center: b.center,
                half_extents: b.half_extents,
                angle: 0.0,
                motion: None,
            })
            .collect();
        info.walls = walls.len();
        if let Some(i) = overlapping_start(&walls, start, DEFAULT_ROBOT_RADIUS) {
            let Obstacle::Box { center, .. } = &walls[i] else {
                unreachable!("grid walls are boxes")
            };
            return Err(err(format!(
                "the robot (radius {DEFAULT_ROBOT_RADIUS} m) at ({}, {}) touches the grid's \
                     walls near ({}, {}); move the start into the open",
                start.x, start.y, center[0], center[1]
            )));
        }
        obstacles.extend(walls);
        let arena = Arena {
            width,
            height,
            wall_thickness: Arena::default_wall_thickness(),
        };
        Ok((arena, obstacles, info))
    }

    /// The map as TOML text (what `rlnn map gen` writes; parses back to an equal map).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a map always serialises")
    }

    /// The robots' starts: `starts`, or `[start]` alone when the map lists none.
    pub fn robot_starts(&self) -> Vec<Pose2> {
        if self.starts.is_empty() {
            vec![self.start]
        } else {
            self.starts.clone()
        }
    }

    /// Area of the arena in square metres.
    pub fn arena_area(&self) -> Real {
        self.arena.width * self.arena.height
    }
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
