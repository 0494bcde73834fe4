//! The navigation map suite (issue 34): [`NAV_ROOMS`] rooms drawn by a seeded generator, each
//! with starts and goals, scored by BARN's difficulty metrics ([`Difficulty`]), and split into
//! fixed training and test rooms. A room is a map name, `nav-000` to `nav-059`, wherever a
//! map is taken (docs/maps.md, "The navigation suite").
//!
//! Room `i` is of kind `RoomKind::ALL[i % 5]` and level `i / 5` (of 12, from the sparsest to
//! the densest layout of its kind), drawn from its own random stream, so one room is built
//! without the others; it is a test room when `i % 3 == 2`, which puts four rooms of every
//! kind, at spread levels, in the test split.

use std::path::PathBuf;
use std::sync::OnceLock;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::arena::Arena;
use super::difficulty::Difficulty;
use super::generate::{MapGenerator, generate_map};
use super::grid::Grid;
use super::map::{DEFAULT_ROBOT_RADIUS, Goal, Map};
use super::motion::Motion;
use super::nav_grid::NavGrid;
use super::obstacle::{Obstacle, overlapping_start};
use super::pose::Pose2;
use super::validate::START_CLEARANCE;
use crate::{Error, Real, Result};

/// Rooms in the suite.
pub const NAV_ROOMS: usize = 60;

/// A suite room's name is this prefix and its index in three digits (`nav-003`).
pub const NAV_PREFIX: &str = "nav-";

/// The suite's seed (the number): room `i` draws from `Pcg64` seeded with
/// `SUITE_SEED * 1000 + i`.
const SUITE_SEED: u64 = 34;

/// Levels of each kind: rooms per kind.
const LEVELS: usize = NAV_ROOMS / RoomKind::ALL.len();

/// Starts and goals of every room: two robots may share it, and three goals per start.
const STARTS: usize = 2;
const GOALS: usize = 3;

/// Metres a start or goal keeps from every obstacle beyond the robot's radius (movers included,
/// where they start), so that a start is not a collision one step away.
const END_MARGIN: Real = 0.1;

/// Random points tried for each start and goal before the layout is drawn again.
const END_TRIES: usize = 4000;

/// Layouts tried for a room before it is given up: every seed is derived, so the retries are
/// the same on every machine.
const LAYOUT_TRIES: usize = 20;

/// What a room is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RoomKind {
    /// An 8 m square with 4 to 12 scattered discs, boxes and polygons, wide gaps.
    Open,
    /// A 7 m square with 12 to 20 small shapes and gaps down to 0.65 m.
    Cluttered,
    /// An 8 x 6 m room cut by one to three partitions, each with one door (1.3 m to 0.8 m
    /// wide); the starts are before the first, the goals beyond the last.
    Corridors,
    /// An 8 m square with 4 to 10 static shapes and 1 to 4 bouncing movers (0.2 to 0.5 m/s).
    Movers,
    /// An 8 x 6 m office drawn as a 0.1 m occupancy grid: a corridor down the middle, two to
    /// four rooms each side with a 0.9 m door onto it, and desks; the walls are the grid's
    /// merged wall boxes, as a `[grid]` map's are.
    Office,
}

impl RoomKind {
    /// Every kind, in the order rooms cycle through them.
    pub const ALL: [RoomKind; 5] = [
        RoomKind::Open,
        RoomKind::Cluttered,
        RoomKind::Corridors,
        RoomKind::Movers,
        RoomKind::Office,
    ];

    /// Its name in listings.
    pub fn name(self) -> &'static str {
        match self {
            RoomKind::Open => "open",
            RoomKind::Cluttered => "cluttered",
            RoomKind::Corridors => "corridors",
            RoomKind::Movers => "movers",
            RoomKind::Office => "office",
        }
    }
}

/// Which side of the fixed split a room is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Trained on.
    Train,
    /// Held out: evaluated on, never trained on.
    Test,
}

impl Split {
    /// Its name in listings: `train` or `test`.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Test => "test",
        }
    }
}

/// One room of the suite.
#[derive(Clone, Debug, PartialEq)]
pub struct NavRoom {
    /// Its index, 0 to [`NAV_ROOMS`] - 1.
    pub index: usize,
    /// Its kind.
    pub kind: RoomKind,
    /// Its side of the split.
    pub split: Split,
    /// The map, named `nav-NNN`, with two `[[starts]]` and three `[[goals]]`.
    pub map: Map,
    /// BARN's metrics for the default robot ([`DEFAULT_ROBOT_RADIUS`]), and the score and tier.
    pub difficulty: Difficulty,
}

impl NavRoom {
    /// Its name: `nav-` and the index in three digits.
    pub fn name(&self) -> &str {
        &self.map.name
    }
}

/// The name of room `index`.
pub fn nav_room_name(index: usize) -> String {
    format!("{NAV_PREFIX}{index:03}")
}

/// The index of the suite room called `name` (`nav-` and three digits below [`NAV_ROOMS`]).
pub fn nav_room_index(name: &str) -> Option<usize> {
    let digits = name.strip_prefix(NAV_PREFIX)?;
    if digits.len() != 3 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok().filter(|&i| i < NAV_ROOMS)
}

/// The kind of room `index`.
pub fn nav_room_kind(index: usize) -> RoomKind {
    RoomKind::ALL[index % RoomKind::ALL.len()]
}

/// The split of room `index`: every third room (2, 5, 8, ...) is a test room.
pub fn nav_room_split(index: usize) -> Split {
    if index % 3 == 2 {
        Split::Test
    } else {
        Split::Train
    }
}

/// Every room of the suite, in index order.
pub fn nav_suite() -> Result<Vec<NavRoom>> {
    (0..NAV_ROOMS).map(nav_room_at).collect()
}

/// The suite room called `name`, measured; an unknown name is [`Error::UnknownMap`].
pub fn nav_room(name: &str) -> Result<NavRoom> {
    nav_room_at(known_index(name)?)
}

/// The map of the suite room called `name` ([`nav_room_map`]); an unknown name is
/// [`Error::UnknownMap`].
pub fn nav_room_named(name: &str) -> Result<Map> {
    nav_room_map(known_index(name)?)
}

fn known_index(name: &str) -> Result<usize> {
    nav_room_index(name).ok_or_else(|| Error::UnknownMap {
        name: name.to_string(),
        known: super::builtin::known_names(),
    })
}

/// Room `index` (below [`NAV_ROOMS`]), generated and measured.
pub fn nav_room_at(index: usize) -> Result<NavRoom> {
    let map = nav_room_map(index)?;
    // Measured on the free space of the room as listed: its goals' kept fields choose the grid
    // paths the metrics sample, as they do for anyone who loads the room.
    let nav = NavGrid::shared_built(&map, DEFAULT_ROBOT_RADIUS);
    let difficulty = Difficulty::measure(&map, &nav)?;
    Ok(NavRoom {
        index,
        kind: nav_room_kind(index),
        split: nav_room_split(index),
        map,
        difficulty,
    })
}

/// The map of room `index` (below [`NAV_ROOMS`]), generated but not measured: what loading a
/// room by name needs. A room is generated once a process: the same bits every time, and
/// generating one (its layouts' reachability searches) costs more than a short run on it, which
/// a training run over many rooms and an evaluation on each test room would pay again and again.
pub fn nav_room_map(index: usize) -> Result<Map> {
    if index >= NAV_ROOMS {
        return Err(Error::InvalidArgument(format!(
            "the navigation suite has rooms 0 to {}, got {index}",
            NAV_ROOMS - 1
        )));
    }
    static GENERATED: [OnceLock<Map>; NAV_ROOMS] = [const { OnceLock::new() }; NAV_ROOMS];
    if let Some(map) = GENERATED[index].get() {
        return Ok(map.clone());
    }
    let map = generate_room(index)?;
    Ok(GENERATED[index].get_or_init(|| map).clone())
}

fn generate_room(index: usize) -> Result<Map> {
    let kind = nav_room_kind(index);
    let level = (index / RoomKind::ALL.len()) as Real / (LEVELS - 1) as Real;
    let mut rng = Pcg64::seed_from_u64(SUITE_SEED * 1000 + index as u64);
    for _ in 0..LAYOUT_TRIES {
        let Some(plan) = layout(kind, level, &mut rng)? else {
            continue;
        };
        let mut map = plan.map;
        map.name = nav_room_name(index);
        let nav = NavGrid::build(&map, DEFAULT_ROBOT_RADIUS);
        if place_ends(&mut map, &nav, &mut rng, &plan.ends) {
            return Ok(map);
        }
    }
    Err(Error::InvalidArgument(format!(
        "navigation room {index}: no layout with reachable starts and goals in {LAYOUT_TRIES} tries"
    )))
}

/// Where a room's starts and goals are drawn, as `[x0, x1, y0, y1]` boxes of centres, and how
/// far every goal keeps from every start.
struct Ends {
    starts: [Real; 4],
    goals: [Real; 4],
    min_distance: Real,
}

/// A layout: the map without its starts and goals, and where to put them.
struct Plan {
    map: Map,
    ends: Ends,
}

/// The layout of a room of `kind` at `level` in [0, 1], or None if this draw did not fit.
fn layout(kind: RoomKind, level: Real, rng: &mut Pcg64) -> Result<Option<Plan>> {
    let lerp = |a: Real, b: Real| a + (b - a) * level;
    let count = |a: Real, b: Real| lerp(a, b).round() as usize;
    let scattered =
        |width: Real, height: Real, obstacles: usize, size: [Real; 2], gap: Real| MapGenerator {
            width,
            height,
            obstacles,
            min_size: size[0],
            max_size: size[1],
            min_gap: gap,
            robot_radius: DEFAULT_ROBOT_RADIUS,
        };
    let plan = match kind {
        RoomKind::Open => {
            let g = scattered(8.0, 8.0, count(4.0, 12.0), [0.2, 0.6], lerp(1.0, 0.75));
            generated(&g, rng, 3.5)
        }
        RoomKind::Cluttered => {
            let g = scattered(7.0, 7.0, count(12.0, 20.0), [0.15, 0.3], lerp(0.8, 0.65));
            generated(&g, rng, 3.0)
        }
        RoomKind::Movers => {
            let movers = count(1.0, 4.0);
            let g = scattered(
                8.0,
                8.0,
                count(4.0, 10.0) + movers,
                [0.2, 0.5],
                lerp(0.9, 0.75),
            );
            let speed = lerp(0.2, 0.5);
            generated(&g, rng, 3.5).map(|mut plan| {
                let n = plan.map.obstacles.len();
                for o in &mut plan.map.obstacles[n - movers..] {
                    let a = rng.random_range(0.0..std::f32::consts::TAU);
                    set_motion(
                        o,
                        Motion::Bounce {
                            velocity: [speed * a.cos(), speed * a.sin()],
                        },
                    );
                }
                plan
            })
        }
        RoomKind::Corridors => Some(corridors(level, rng)),
        RoomKind::Office => Some(office(level, rng)),
    };
    Ok(plan)
}

/// A room of scattered shapes from [`generate_map`], on a seed drawn from `rng` (None if they
/// do not fit), its starts and goals anywhere.
fn generated(g: &MapGenerator, rng: &mut Pcg64, min_distance: Real) -> Option<Plan> {
    let map = generate_map(g, rng.random::<u64>()).ok()?;
    let whole = inset(g.width, g.height);
    Some(Plan {
        map,
        ends: Ends {
            starts: whole,
            goals: whole,
            min_distance,
        },
    })
}

/// The box of centres a robot fits in, in a `width x height` arena.
fn inset(width: Real, height: Real) -> [Real; 4] {
    let m = DEFAULT_ROBOT_RADIUS + END_MARGIN;
    [m, width - m, m, height - m]
}

fn set_motion(obstacle: &mut Obstacle, m: Motion) {
    let slot = match obstacle {
        Obstacle::Circle { motion, .. }
        | Obstacle::Box { motion, .. }
        | Obstacle::Polygon { motion, .. }
        | Obstacle::Wall { motion, .. } => motion,
    };
    *slot = Some(m);
}

/// An empty map of `width x height` to lay out in; its start is set by [`place_ends`].
fn empty_map(width: Real, height: Real) -> Map {
    Map {
        name: String::new(),
        arena: Arena {
            width,
            height,
            wall_thickness: Arena::default_wall_thickness(),
        },
        start: Pose2::new(width * 0.5, height * 0.5, 0.0),
        starts: Vec::new(),
        goals: Vec::new(),
        obstacles: Vec::new(),
    }
}

/// Partitions across an 8 x 6 m room, each with one door at a random height.
fn corridors(level: Real, rng: &mut Pcg64) -> Plan {
    let (width, height, thickness) = (8.0, 6.0, 0.15);
    let partitions = (1 + (3.0 * level) as usize).min(3);
    let door = 1.3 - 0.5 * level;
    let mut map = empty_map(width, height);
    let xs: Vec<Real> = (0..partitions)
        .map(|k| width * (k + 1) as Real / (partitions + 1) as Real)
        .collect();
    for &x in &xs {
        let centre = rng.random_range(0.4 + door * 0.5..height - 0.4 - door * 0.5);
        for (from, to) in [(0.0, centre - door * 0.5), (centre + door * 0.5, height)] {
            map.obstacles.push(Obstacle::Wall {
                from: [x, from],
                to: [x, to],
                thickness,
                motion: None,
            });
        }
    }
    let [x0, x1, y0, y1] = inset(width, height);
    let clear = thickness * 0.5 + DEFAULT_ROBOT_RADIUS + END_MARGIN;
    Plan {
        map,
        ends: Ends {
            starts: [x0, xs[0] - clear, y0, y1],
            goals: [xs[partitions - 1] + clear, x1, y0, y1],
            min_distance: 0.0,
        },
    }
}

/// The side of an office grid's cells, in metres (the resolution SLAM maps are often saved at).
const OFFICE_CELL: Real = 0.1;

/// An 8 x 6 m office as an occupancy grid of [`OFFICE_CELL`] cells, its blocked cells merged
/// into wall boxes.
fn office(level: Real, rng: &mut Pcg64) -> Plan {
    let (cols, rows) = (80u32, 60u32);
    let (width, height) = (cols as Real * OFFICE_CELL, rows as Real * OFFICE_CELL);
    let half = 0.5 * (1.4 - 0.4 * level);
    let (wall, door) = (0.2, 0.9);
    let mid = 0.5 * height;
    let per_side = 2 + (2.0 * level).round() as usize;
    let desks = (1.0 + 2.0 * level).round() as usize;
    // Rectangles of blocked space, [x0, x1, y0, y1] in metres.
    let mut blocked: Vec<[Real; 4]> = Vec::new();
    for (side, y0, y1) in [(0, 0.0, mid - half - wall), (1, mid + half + wall, height)] {
        let wall_y = if side == 0 {
            [mid - half - wall, mid - half]
        } else {
            [mid + half, mid + half + wall]
        };
        let room = width / per_side as Real;
        for k in 0..per_side {
            let (rx0, rx1) = (k as Real * room, (k + 1) as Real * room);
            if k > 0 {
                blocked.push([rx0 - wall * 0.5, rx0 + wall * 0.5, y0, y1]);
            }
            let d = rng.random_range(rx0 + 0.3 + door * 0.5..rx1 - 0.3 - door * 0.5);
            blocked.push([rx0, d - door * 0.5, wall_y[0], wall_y[1]]);
            blocked.push([d + door * 0.5, rx1, wall_y[0], wall_y[1]]);
            let door_y = if side == 0 { y1 } else { y0 };
            for _ in 0..desks {
                let (w, h) = (rng.random_range(0.4..1.0), rng.random_range(0.4..0.6));
                let cx = rng.random_range(rx0 + 0.1 + w * 0.5..rx1 - 0.1 - w * 0.5);
                let cy = rng.random_range(y0 + 0.1 + h * 0.5..y1 - 0.1 - h * 0.5);
                // Keep the door's approach open.
                if (cx - d).abs() < door && (cy - door_y).abs() < 1.0 + h * 0.5 {
                    continue;
                }
                blocked.push([cx - w * 0.5, cx + w * 0.5, cy - h * 0.5, cy + h * 0.5]);
            }
        }
    }
    let cells: Vec<bool> = (0..rows)
        .flat_map(|row| (0..cols).map(move |col| (col, row)))
        .map(|(col, row)| {
            let x = (col as Real + 0.5) * OFFICE_CELL;
            let y = (rows - 1 - row) as Real * OFFICE_CELL + 0.5 * OFFICE_CELL;
            blocked
                .iter()
                .any(|b| (b[0]..b[1]).contains(&x) && (b[2]..b[3]).contains(&y))
        })
        .collect();
    let grid = Grid::from_cells(
        PathBuf::from("office grid"),
        (cols, rows),
        OFFICE_CELL,
        cells,
    );
    let mut map = empty_map(width, height);
    map.obstacles = grid.wall_obstacles();
    let whole = inset(width, height);
    Plan {
        map,
        ends: Ends {
            starts: whole,
            goals: whole,
            min_distance: 3.5,
        },
    }
}

/// Draws the room's [`STARTS`] starts and [`GOALS`] goals in their boxes: each clear of every
/// obstacle by [`END_MARGIN`], starts apart, goals at least `min_distance` from every start and
/// a metre from each other, and every goal reachable from every start. False if some did not
/// fit in [`END_TRIES`] draws.
fn place_ends(map: &mut Map, nav: &NavGrid, rng: &mut Pcg64, ends: &Ends) -> bool {
    let r = DEFAULT_ROBOT_RADIUS;
    let mut draw = |b: [Real; 4], ok: &dyn Fn(Real, Real) -> bool| -> Option<(Real, Real)> {
        if b[0] >= b[1] || b[2] >= b[3] {
            return None;
        }
        (0..END_TRIES).find_map(|_| {
            let (x, y) = (rng.random_range(b[0]..b[1]), rng.random_range(b[2]..b[3]));
            let clear = nav.is_free(x, y)
                && overlapping_start(&map.obstacles, Pose2::new(x, y, 0.0), r + END_MARGIN)
                    .is_none();
            (clear && ok(x, y)).then_some((x, y))
        })
    };
    let mut starts: Vec<(Real, Real)> = Vec::new();
    for _ in 0..STARTS {
        let apart = 2.0 * r + START_CLEARANCE + 0.5;
        let ok = |x: Real, y: Real| {
            starts.iter().all(|s| (s.0 - x).hypot(s.1 - y) >= apart)
                && starts.first().is_none_or(|&s| nav.reachable(s, (x, y)))
        };
        let Some(s) = draw(ends.starts, &ok) else {
            return false;
        };
        starts.push(s);
    }
    let mut goals: Vec<(Real, Real)> = Vec::new();
    for _ in 0..GOALS {
        let ok = |x: Real, y: Real| {
            starts
                .iter()
                .all(|s| (s.0 - x).hypot(s.1 - y) >= ends.min_distance)
                && goals.iter().all(|g| (g.0 - x).hypot(g.1 - y) >= 1.0)
                && starts.iter().all(|&s| nav.reachable(s, (x, y)))
        };
        let Some(g) = draw(ends.goals, &ok) else {
            return false;
        };
        goals.push(g);
    }
    let mut poses: Vec<Pose2> = Vec::with_capacity(STARTS);
    for &(x, y) in &starts {
        poses.push(Pose2::new(
            x,
            y,
            rng.random_range(-std::f32::consts::PI..std::f32::consts::PI),
        ));
    }
    map.start = poses[0];
    map.starts = poses;
    map.goals = goals.into_iter().map(|(x, y)| Goal { x, y }).collect();
    true
}
