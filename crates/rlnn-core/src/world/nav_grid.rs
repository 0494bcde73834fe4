//! [`NavGrid`]: a map's static free space for one robot radius, as an occupancy grid, and the
//! shortest collision-free paths through it (a goal's reachability, SPL's shortest path).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use pathfinding::directed::astar::astar;
use pathfinding::directed::bfs::bfs_reach;
use pathfinding::directed::dijkstra::dijkstra_all;

use super::map::Map;
use super::pose::Pose2;
use super::scene::World;
use crate::{Error, Real, Result};

/// The side of a grid cell in metres: a fifth of the paper's robot radius (4.2: 0.5 m across),
/// the resolution of the shipped occupancy-grid map (`office`).
pub const NAV_CELL: Real = 0.05;

/// The most cells a grid holds; a larger arena gets square cells of the side that fits it
/// (a 1000 m square arena: 0.5 m cells).
pub const MAX_NAV_CELLS: usize = 4_000_000;

/// A grid cell, by column and row.
type Cell = (u32, u32);

/// Grid step costs: an orthogonal step is 1000, a diagonal 1414 (integers, for the search's
/// `Ord` costs); a step's metres are its cost times the cell side over 1000.
const ORTHOGONAL: u64 = 1000;
const DIAGONAL: u64 = 1414;

/// The cells around an off-grid point searched for one to join it to: two rings.
const SNAP_RINGS: i64 = 2;

/// One map's static free space for one robot radius: which points the robot's disc may be
/// centred on, which of them join, and the shortest collision-free path between two of them.
///
/// **Grid.** Square cells of [`NAV_CELL`] metres (coarser past [`MAX_NAV_CELLS`], see
/// [`NavGrid::cell_size`]) cover the arena from its lower-left corner. A cell is free iff the
/// robot's disc centred on the cell's centre overlaps no wall and no static obstacle, tested
/// with the world's own parry query ([`World::robot_overlaps_static`]). Moving obstacles are
/// ignored: they pass, and a path around where one starts would not be the shortest.
///
/// **Search.** Free cells join their 8 neighbours, a diagonal step only when both cells beside
/// it are free too (no corner cutting). Connected components are labelled once, so
/// [`NavGrid::reachable`] is two look-ups; paths are searched with `pathfinding`'s A* (octile
/// heuristic), or read from a Dijkstra field kept for each of the map's listed goals.
///
/// **Tightening.** The grid path is string-pulled: from each way point, the path goes straight
/// to the farthest later way point that parry's shape cast of the disc reaches without touching
/// anything ([`World::robot_sweep_hits_static`]). A point joins the grid at the nearest free cell
/// centre within two cells that it sees the same way; two points that see each other are joined
/// by one straight segment.
///
/// **Error bound.** Every segment of a returned path but the grid's own unit steps is checked
/// collision-free, so the length is never below the true shortest path's. It is never above
/// the 8-connected grid path's (at most 8.3% over the free-space distance). Measured
/// (`tests/nav_grid.rs`): exact on a straight line in an empty room, and within 1% of the
/// analytic length (two tangents and an arc) around one round obstacle.
pub struct NavGrid {
    /// The map's static world, for the disc's overlap and sweep queries.
    world: World,
    width: Real,
    height: Real,
    radius: Real,
    cell: Real,
    cols: u32,
    rows: u32,
    /// Component label + 1 of each cell, row-major; 0: blocked.
    labels: Vec<u32>,
    /// The cells of the map's listed goals: a Dijkstra field is kept for each once asked for.
    goal_cells: Vec<Cell>,
    /// Each kept field: every reachable cell's next cell toward the field's target.
    fields: Mutex<HashMap<Cell, Arc<HashMap<Cell, Cell>>>>,
}

impl NavGrid {
    /// The free space of `map` for a robot disc of `robot_radius` metres.
    ///
    /// Costs one overlap query per cell (25,600 on the 8 m paper map) and a flood fill.
    pub fn new(map: &Map, robot_radius: Real) -> Result<NavGrid> {
        if !(robot_radius.is_finite() && robot_radius > 0.0) {
            return Err(Error::InvalidArgument(format!(
                "robot_radius must be a positive number of metres, got {robot_radius}"
            )));
        }
        map.check_shapes(robot_radius)
            .map_err(|fault| fault.in_map(&map.name))?;
        Ok(NavGrid::build(map, robot_radius))
    }

    /// [`NavGrid::new`] for a map whose arena and shapes are already checked.
    pub(super) fn build(map: &Map, robot_radius: Real) -> NavGrid {
        let (width, height) = (map.arena.width, map.arena.height);
        let mut cell = NAV_CELL;
        if (width / cell).ceil() * (height / cell).ceil() > MAX_NAV_CELLS as Real {
            cell = (width * height / MAX_NAV_CELLS as Real).sqrt() * 1.001;
        }
        let cols = ((width / cell).ceil() as u32).max(1);
        let rows = ((height / cell).ceil() as u32).max(1);
        let world = World::new(map, robot_radius);
        let mut labels = vec![0u32; cols as usize * rows as usize];
        for r in 0..rows {
            for c in 0..cols {
                let [x, y] = centre(cell, (c, r));
                let inside = x <= width && y <= height;
                if inside && !world.robot_overlaps_static(Pose2::new(x, y, 0.0)) {
                    labels[(r * cols + c) as usize] = u32::MAX;
                }
            }
        }
        let mut grid = NavGrid {
            world,
            width,
            height,
            radius: robot_radius,
            cell,
            cols,
            rows,
            labels,
            goal_cells: Vec::new(),
            fields: Mutex::new(HashMap::new()),
        };
        grid.label_components();
        grid.goal_cells = map
            .goals
            .iter()
            .filter_map(|g| grid.snap([g.x, g.y]))
            .collect();
        grid
    }

    /// The side of the grid's square cells, in metres: [`NAV_CELL`], or coarser for an arena
    /// larger than [`MAX_NAV_CELLS`] of those.
    pub fn cell_size(&self) -> Real {
        self.cell
    }

    /// The robot radius this free space is for.
    pub fn robot_radius(&self) -> Real {
        self.radius
    }

    /// The robot's disc centred at (x, y) overlaps no wall or static obstacle (and lies in the
    /// arena).
    pub fn is_free(&self, x: Real, y: Real) -> bool {
        (0.0..=self.width).contains(&x)
            && (0.0..=self.height).contains(&y)
            && !self.world.robot_overlaps_static(Pose2::new(x, y, 0.0))
    }

    /// A collision-free path for the disc joins the two points (static world).
    pub fn reachable(&self, from: (Real, Real), to: (Real, Real)) -> bool {
        let (from, to) = ([from.0, from.1], [to.0, to.1]);
        if !(self.is_free(from[0], from[1]) && self.is_free(to[0], to[1])) {
            return false;
        }
        if self.sees(from, to) {
            return true;
        }
        match (self.snap(from), self.snap(to)) {
            (Some(a), Some(b)) => self.label(a) == self.label(b),
            _ => false,
        }
    }

    /// Length in metres of the shortest collision-free path found (None: unreachable).
    pub fn shortest_path_length(&self, from: (Real, Real), to: (Real, Real)) -> Option<Real> {
        let path = self.shortest_path(from, to)?;
        Some(
            path.windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                .sum(),
        )
    }

    /// Its way points, from `from` to `to` (for rendering).
    pub fn shortest_path(&self, from: (Real, Real), to: (Real, Real)) -> Option<Vec<(Real, Real)>> {
        let (from, to) = ([from.0, from.1], [to.0, to.1]);
        if !(self.is_free(from[0], from[1]) && self.is_free(to[0], to[1])) {
            return None;
        }
        if self.sees(from, to) {
            return Some(vec![(from[0], from[1]), (to[0], to[1])]);
        }
        let (a, b) = (self.snap(from)?, self.snap(to)?);
        if self.label(a) != self.label(b) {
            return None;
        }
        let cells = self.cell_path(a, b)?;
        let mut points = Vec::with_capacity(cells.len() + 2);
        points.push(from);
        points.extend(cells.iter().map(|&c| centre(self.cell, c)));
        points.push(to);
        Some(
            self.pull(&points)
                .into_iter()
                .map(|[x, y]| (x, y))
                .collect(),
        )
    }

    /// The grid cells from `a` to `b`: from the kept field of a listed goal at `b`, else A*.
    fn cell_path(&self, a: Cell, b: Cell) -> Option<Vec<Cell>> {
        if self.goal_cells.contains(&b) {
            let field = self.field(b);
            let mut cells = vec![a];
            let mut at = a;
            while at != b {
                at = *field.get(&at)?;
                cells.push(at);
            }
            return Some(cells);
        }
        let heuristic = |&(c, r): &Cell| {
            let dx = c.abs_diff(b.0) as u64;
            let dy = r.abs_diff(b.1) as u64;
            ORTHOGONAL * dx.max(dy) + (DIAGONAL - ORTHOGONAL) * dx.min(dy)
        };
        astar(&a, |&c| self.steps(c), heuristic, |&c| c == b).map(|(cells, _)| cells)
    }

    /// The Dijkstra field toward `target`: each reachable cell's next cell on a shortest grid
    /// path to it (computed once, then kept).
    fn field(&self, target: Cell) -> Arc<HashMap<Cell, Cell>> {
        let mut fields = self.fields.lock().unwrap_or_else(|e| e.into_inner());
        fields
            .entry(target)
            .or_insert_with(|| {
                // Steps are symmetric: the parent toward the source is the next step to it.
                let parents = dijkstra_all(&target, |&c| self.steps(c));
                Arc::new(parents.into_iter().map(|(c, (p, _))| (c, p)).collect())
            })
            .clone()
    }

    /// String-pulling: the way points kept are those the disc cannot go straight past.
    fn pull(&self, points: &[[Real; 2]]) -> Vec<[Real; 2]> {
        let last = points.len() - 1;
        let mut kept = vec![points[0]];
        let mut anchor = 0;
        let mut reach = 1;
        while reach < last {
            if self.sees(points[anchor], points[reach + 1]) {
                reach += 1;
            } else {
                kept.push(points[reach]);
                anchor = reach;
                reach = anchor + 1;
            }
        }
        kept.push(points[last]);
        kept
    }

    /// The disc goes straight from `a` to `b` touching nothing static.
    fn sees(&self, a: [Real; 2], b: [Real; 2]) -> bool {
        !self.world.robot_sweep_hits_static(a, b)
    }

    /// The nearest free cell centre within [`SNAP_RINGS`] cells of the free point `p` that the
    /// disc reaches from `p` in a straight line.
    fn snap(&self, p: [Real; 2]) -> Option<Cell> {
        let (c0, r0) = (
            (p[0] / self.cell).floor() as i64,
            (p[1] / self.cell).floor() as i64,
        );
        let mut near: Vec<(Real, Cell)> = Vec::new();
        for r in r0 - SNAP_RINGS..=r0 + SNAP_RINGS {
            for c in c0 - SNAP_RINGS..=c0 + SNAP_RINGS {
                let Some(cell) = self.cell_at(c, r) else {
                    continue;
                };
                if self.label(cell) != 0 {
                    let [x, y] = centre(self.cell, cell);
                    near.push(((x - p[0]).hypot(y - p[1]), cell));
                }
            }
        }
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        near.into_iter()
            .map(|(_, cell)| cell)
            .find(|&cell| self.sees(p, centre(self.cell, cell)))
    }

    /// Label each 8-connected component of free cells 1, 2, ... (a breadth-first flood fill).
    fn label_components(&mut self) {
        let mut next = 0;
        for r in 0..self.rows {
            for c in 0..self.cols {
                if self.labels[self.index((c, r))] != u32::MAX {
                    continue;
                }
                next += 1;
                let component: Vec<Cell> =
                    bfs_reach((c, r), |&cell| self.steps(cell).map(|(n, _)| n)).collect();
                for cell in component {
                    let i = self.index(cell);
                    self.labels[i] = next;
                }
            }
        }
    }

    /// The free cells one step from `cell`, with each step's cost.
    fn steps(&self, (c, r): Cell) -> impl Iterator<Item = (Cell, u64)> + '_ {
        const AROUND: [(i64, i64); 8] = [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ];
        let free = move |dc: i64, dr: i64| {
            self.cell_at(c as i64 + dc, r as i64 + dr)
                .filter(|&n| self.label(n) != 0)
        };
        AROUND.into_iter().filter_map(move |(dc, dr)| {
            let to = free(dc, dr)?;
            if dc != 0 && dr != 0 {
                free(dc, 0)?;
                free(0, dr)?;
                Some((to, DIAGONAL))
            } else {
                Some((to, ORTHOGONAL))
            }
        })
    }

    fn cell_at(&self, c: i64, r: i64) -> Option<Cell> {
        ((0..self.cols as i64).contains(&c) && (0..self.rows as i64).contains(&r))
            .then_some((c as u32, r as u32))
    }

    fn index(&self, (c, r): Cell) -> usize {
        r as usize * self.cols as usize + c as usize
    }

    /// The cell's component label (0: blocked; during labelling, `u32::MAX`: free, unlabelled).
    fn label(&self, cell: Cell) -> u32 {
        self.labels[self.index(cell)]
    }
}

/// The centre of `cell` on a grid of `side`-metre cells.
fn centre(side: Real, (c, r): Cell) -> [Real; 2] {
    [(c as Real + 0.5) * side, (r as Real + 0.5) * side]
}
