//! [`NavGrid`]: a map's static free space for one robot radius, as an occupancy grid, and the
//! shortest collision-free paths through it (a goal's reachability, SPL's shortest path).

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use pathfinding::directed::astar::astar;
use pathfinding::directed::dijkstra::dijkstra_all;
use rapier2d::parry::bounding_volume::BoundingVolume;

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

/// A path's way points.
type Path = Vec<(Real, Real)>;

/// The grid's steps (columns, rows) and their costs: 10,000 per cell side, rounded down (integer
/// costs, for the search's `Ord`). With the knight's moves beside the 8 neighbours, a grid
/// path is at most 2.7% longer than the straight line it follows (8 neighbours alone: 8.2%), so
/// the search seldom takes the wrong side of an obstacle when the two are near equal.
const STEPS: [(i64, i64, u64); 16] = [
    (1, 0, 10_000),
    (-1, 0, 10_000),
    (0, 1, 10_000),
    (0, -1, 10_000),
    (1, 1, 14_142),
    (1, -1, 14_142),
    (-1, 1, 14_142),
    (-1, -1, 14_142),
    (2, 1, 22_360),
    (2, -1, 22_360),
    (-2, 1, 22_360),
    (-2, -1, 22_360),
    (1, 2, 22_360),
    (1, -2, 22_360),
    (-1, 2, 22_360),
    (-1, -2, 22_360),
];

/// The A* heuristic's cost per cell side of straight-line distance: below every step's cost
/// per cell side (14,142 / sqrt 2 and 22,360 / sqrt 5 are above 9,999), so it never
/// overestimates.
const HEURISTIC: f64 = 9_999.0;

/// Corner cutting stops when a pass shortens the path by less than this fraction of its length,
/// or after [`MAX_PASSES`] passes; each cut's bisection halves its interval [`BISECTIONS`] times.
const TIGHT: Real = 5e-4;
const MAX_PASSES: usize = 8;
const BISECTIONS: usize = 8;

/// The gap a path's inner segments keep from walls and obstacles, in metres. parry's overlap
/// test of a capsule grazing a polygon flips within a millimetre (a paper-map segment overlapped
/// at margins 0 and 1 mm and not at 0.1 mm); corner cutting puts way points on grazing
/// segments, and the segments from them must still clear the obstacle.
const CLEARANCE: Real = 1e-3;

/// The most paths a grid keeps found.
const PATH_CACHE: usize = 4096;

/// The cells around an off-grid point searched for one to join it to: two rings.
const SNAP_RINGS: i64 = 2;

/// The most grids a process keeps for reuse ([`NavGrid::shared`]): more than the navigation
/// suite's 60 rooms, so that a run over all of them builds each once. The oldest goes first.
const SHARED_GRIDS: usize = 64;

/// A kept grid's map (as JSON, every float in its exact shortest form) and robot radius bits.
type SharedKey = (Vec<u8>, u32);

/// One map's static free space for one robot radius: which points the robot's disc may be
/// centred on, which of them join, and the shortest collision-free path between two of them.
///
/// **Grid.** Square cells of [`NAV_CELL`] metres (coarser past [`MAX_NAV_CELLS`], see
/// [`NavGrid::cell_size`]) cover the arena from its lower-left corner. A cell is free iff the
/// robot's disc centred on the cell's centre, grown so that the disc swept along any grid step
/// stays inside the two ends' discs (by 6.2 mm for the paper's robot on 5 cm cells), overlaps
/// no wall and no static obstacle, tested with the world's own parry query
/// ([`World::disc_overlaps_static`]): every step of a grid path is then collision-free. Moving
/// obstacles are ignored: they pass, and a path around where one starts would not be the
/// shortest.
///
/// **Search.** Free cells join their 8 neighbours and their 8 knight's-move cells, each step
/// only through free cells (no corner cutting). Connected components are labelled once, so
/// [`NavGrid::reachable`] is two look-ups; paths are searched with `pathfinding`'s A*
/// (straight-line heuristic), or read from a Dijkstra field kept for each of the map's listed
/// goals. Found paths are kept, by their end points.
///
/// **Tightening.** The grid path is string-pulled (from each way point, straight to the
/// farthest later one the disc can sweep to, keeping 1 mm clear of everything: the swept
/// disc's capsule overlaps nothing, [`World::robot_sweep_hits_static`]), then drawn taut by
/// cutting its corners while those sweeps allow. A point joins the grid at the nearest free cell centre within two cells that
/// it reaches the same way (a free point with none is unreachable); two points that see each
/// other are joined by one straight segment.
///
/// **Error bound.** Every segment of a returned path is collision-free (a grid step, or a
/// clear sweep), so the length is never below the true shortest path's. A passage less than
/// the growth wider than the robot is closed to the grid. Measured
/// (`tests/nav_grid.rs`, `docs/maps.md`): exact for a straight line in an empty room, and
/// within 1.1% of the analytic length (two tangents and an arc) around one round obstacle
/// (7,987 pairs around discs of 0.3 to 2 m; mean 0.005%). The bound comes from the grid's
/// choice of side when the two ways round an obstacle are within 2.7% of each other, the most
/// a 16-connected grid path exceeds the straight line it follows.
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
    /// The paths found, by their end points' bits: an epoch's episodes often repeat a start and
    /// a goal. Emptied when [`PATH_CACHE`] are kept.
    paths: Mutex<HashMap<[u32; 4], Option<Path>>>,
    /// How many paths were searched (asked for and not found in `paths`).
    searches: AtomicU64,
}

impl NavGrid {
    /// The free space of `map` for a robot disc of `robot_radius` metres.
    ///
    /// Costs one overlap query per cell (25,600 on the 8 m paper map) and a flood fill.
    pub fn new(map: &Map, robot_radius: Real) -> Result<NavGrid> {
        NavGrid::check(map, robot_radius)?;
        Ok(NavGrid::build(map, robot_radius))
    }

    /// A grid can be built for `map` and `robot_radius`.
    fn check(map: &Map, robot_radius: Real) -> Result<()> {
        if !(robot_radius.is_finite() && robot_radius > 0.0) {
            return Err(Error::InvalidArgument(format!(
                "robot_radius must be a positive number of metres, got {robot_radius}"
            )));
        }
        map.check_shapes(robot_radius)
            .map_err(|fault| fault.in_map(&map.name))
    }

    /// [`NavGrid::new`], or the grid of an equal map and radius built before in this process:
    /// a run over many rooms meets each again every few epochs, and building a grid costs an
    /// overlap query per cell near an obstacle. A grid's answers depend on its map and radius
    /// alone (what it keeps are answers found), so sharing one changes no result.
    pub fn shared(map: &Map, robot_radius: Real) -> Result<Arc<NavGrid>> {
        NavGrid::check(map, robot_radius)?;
        Ok(NavGrid::shared_built(map, robot_radius))
    }

    /// [`NavGrid::shared`] for a map whose arena and shapes are already checked.
    pub(super) fn shared_built(map: &Map, robot_radius: Real) -> Arc<NavGrid> {
        static KEPT: Mutex<Vec<(SharedKey, Arc<NavGrid>)>> = Mutex::new(Vec::new());
        let lock = || KEPT.lock().unwrap_or_else(|e| e.into_inner());
        let Ok(json) = serde_json::to_vec(map) else {
            return Arc::new(NavGrid::build(map, robot_radius));
        };
        let key = (json, robot_radius.to_bits());
        if let Some((_, grid)) = lock().iter().find(|(k, _)| *k == key) {
            return Arc::clone(grid);
        }
        // Built outside the lock, so that threads building other maps' grids do not wait.
        let grid = Arc::new(NavGrid::build(map, robot_radius));
        let mut kept = lock();
        if kept.len() >= SHARED_GRIDS {
            kept.remove(0);
        }
        kept.push((key, Arc::clone(&grid)));
        grid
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
        // Cells test a slightly larger disc, so that the robot's disc swept along any grid step
        // (at most a knight's move, sqrt 5 cells) stays inside the two cells' discs: every
        // point of that sweep is within sqrt(r^2 + (L / 2)^2) of one end.
        let step = 5.0f32.sqrt() * cell;
        let cell_radius = (robot_radius * robot_radius + 0.25 * step * step).sqrt();
        let near = cells_near_statics(&world, cell, (cols, rows), cell_radius);
        let mut labels = vec![0u32; cols as usize * rows as usize];
        for r in 0..rows {
            for c in 0..cols {
                let [x, y] = centre(cell, (c, r));
                let i = (r * cols + c) as usize;
                let inside = x <= width && y <= height;
                if inside && !(near[i] && world.disc_overlaps_static([x, y], cell_radius)) {
                    labels[i] = u32::MAX;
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
            paths: Mutex::new(HashMap::new()),
            searches: AtomicU64::new(0),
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

    /// How many shortest paths this grid has searched, not counting those it had kept: what
    /// tells a caller whether reading something cost a search.
    pub fn searches(&self) -> u64 {
        self.searches.load(Ordering::Relaxed)
    }

    /// The robot radius this free space is for.
    pub fn robot_radius(&self) -> Real {
        self.radius
    }

    /// The robot's disc centred at (x, y) overlaps no wall or static obstacle (and lies in the
    /// arena), by the exact test, not the grid's.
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
        if self.touches_nothing(from, to) {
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
        let key = [from.0, from.1, to.0, to.1].map(Real::to_bits);
        let lock = || self.paths.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(path) = lock().get(&key) {
            return path.clone();
        }
        self.searches.fetch_add(1, Ordering::Relaxed);
        let path = self.search(from, to);
        let mut paths = lock();
        if paths.len() >= PATH_CACHE {
            paths.clear();
        }
        paths.insert(key, path.clone());
        path
    }

    /// [`NavGrid::shortest_path`], searched.
    fn search(&self, from: (Real, Real), to: (Real, Real)) -> Option<Vec<(Real, Real)>> {
        let (from, to) = ([from.0, from.1], [to.0, to.1]);
        if !(self.is_free(from[0], from[1]) && self.is_free(to[0], to[1])) {
            return None;
        }
        if self.touches_nothing(from, to) {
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
        let path = self.tighten(self.pull(&points));
        Some(path.into_iter().map(|[x, y]| (x, y)).collect())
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
            let dx = c.abs_diff(b.0) as f64;
            let dy = r.abs_diff(b.1) as f64;
            (HEURISTIC * dx.hypot(dy)) as u64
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

    /// Corner cutting: each way point `v` between `p` and `q` is replaced by the two points
    /// `v + s (p - v)` and `v + s (q - v)` of the largest `s` (by bisection) whose joining
    /// segment the disc sweeps clear, pass after pass, until a pass shortens the path by less
    /// than [`TIGHT`] of its length. A string-pulled grid path keeps its way points on the grid
    /// path, which may bulge away from an obstacle among the grid's many equal-cost paths;
    /// cutting its corners draws it taut around the obstacle. Every new segment is the swept one
    /// or part of a segment already clear.
    fn tighten(&self, mut path: Vec<[Real; 2]>) -> Vec<[Real; 2]> {
        for _ in 0..MAX_PASSES {
            if path.len() < 3 {
                break;
            }
            let before = polyline_length(&path);
            let mut cut = Vec::with_capacity(path.len() * 2);
            cut.push(path[0]);
            for i in 1..path.len() - 1 {
                let (p, v, q) = (
                    *cut.last().expect("starts with the start"),
                    path[i],
                    path[i + 1],
                );
                let along =
                    |s: Real, to: [Real; 2]| [v[0] + s * (to[0] - v[0]), v[1] + s * (to[1] - v[1])];
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    if self.sees(along(mid, p), along(mid, q)) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                if lo > 0.0 {
                    cut.push(along(lo, p));
                    cut.push(along(lo, q));
                } else {
                    cut.push(v);
                }
            }
            cut.push(path[path.len() - 1]);
            let cut = self.pull(&cut);
            let after = polyline_length(&cut);
            let done = after > before * (1.0 - TIGHT);
            if after < before {
                path = cut;
            }
            if done {
                break;
            }
        }
        path
    }

    /// The disc goes straight from `a` to `b` keeping [`CLEARANCE`] from everything static.
    fn sees(&self, a: [Real; 2], b: [Real; 2]) -> bool {
        !self.world.robot_sweep_hits_static(a, b, CLEARANCE)
    }

    /// The disc goes straight from `a` to `b` touching nothing static: for the segments from a
    /// query's own end points, which may touch a wall (a start or goal a robot radius from it).
    fn touches_nothing(&self, a: [Real; 2], b: [Real; 2]) -> bool {
        !self.world.robot_sweep_hits_static(a, b, 0.0)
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
            .find(|&cell| self.touches_nothing(p, centre(self.cell, cell)))
    }

    /// Label each component of free cells (joined by [`NavGrid::steps`]) 1, 2, ..., in the order
    /// of their first cells, by a flood fill over the label array (a hashed visited set,
    /// `pathfinding`'s `bfs_reach`, made this most of a room's load time). It floods the four
    /// side neighbours only: each of `steps`' diagonal and knight's moves requires the cells
    /// beside it free, which join its ends by side steps too, so the components are the same.
    fn label_components(&mut self) {
        let mut next = 0;
        let mut stack: Vec<Cell> = Vec::new();
        for r in 0..self.rows {
            for c in 0..self.cols {
                let first = self.index((c, r));
                if self.labels[first] != u32::MAX {
                    continue;
                }
                next += 1;
                self.labels[first] = next;
                stack.push((c, r));
                while let Some((c, r)) = stack.pop() {
                    for (dc, dr) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                        let Some(n) = self.cell_at(c as i64 + dc, r as i64 + dr) else {
                            continue;
                        };
                        let i = self.index(n);
                        if self.labels[i] == u32::MAX {
                            self.labels[i] = next;
                            stack.push(n);
                        }
                    }
                }
            }
        }
    }

    /// The free cells one step from `cell`, with each step's cost: the 8 neighbours and the 8
    /// knight's moves, each through free cells only (the cells the segment between the two
    /// centres crosses).
    fn steps(&self, (c, r): Cell) -> impl Iterator<Item = (Cell, u64)> + '_ {
        let free = move |dc: i64, dr: i64| {
            self.cell_at(c as i64 + dc, r as i64 + dr)
                .filter(|&n| self.label(n) != 0)
        };
        STEPS.iter().filter_map(move |&(dc, dr, cost)| {
            let to = free(dc, dr)?;
            match (dc.abs(), dr.abs()) {
                (1, 1) => {
                    free(dc, 0)?;
                    free(0, dr)?;
                }
                (2, 1) => {
                    free(dc.signum(), 0)?;
                    free(dc.signum(), dr)?;
                }
                (1, 2) => {
                    free(0, dr.signum())?;
                    free(dc, dr.signum())?;
                }
                _ => {}
            }
            Some((to, cost))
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

/// For each cell of a `cols` x `rows` grid of square cells of side `side`, whether its centre
/// may lie in a wall's or static obstacle's bounding box grown by `radius` (a cell wider on
/// every side, for rounding): a disc of `radius` there can touch nothing unless it does, so
/// the others need no overlap query.
fn cells_near_statics(
    world: &World,
    side: Real,
    (cols, rows): (u32, u32),
    radius: Real,
) -> Vec<bool> {
    let mut near = vec![false; cols as usize * rows as usize];
    // The cells whose centres, at (k + 0.5) * side, may fall in [lo, hi].
    let span = |lo: Real, hi: Real, n: u32| {
        let first = ((lo / side - 0.5).floor() as i64 - 1).max(0);
        let last = ((hi / side - 0.5).ceil() as i64 + 1).min(i64::from(n) - 1);
        first..=last
    };
    for aabb in world.static_aabbs() {
        let grown = aabb.loosened(radius);
        for r in span(grown.mins.y, grown.maxs.y, rows) {
            for c in span(grown.mins.x, grown.maxs.x, cols) {
                near[r as usize * cols as usize + c as usize] = true;
            }
        }
    }
    near
}

/// The length of the segments joining `points`.
fn polyline_length(points: &[[Real; 2]]) -> Real {
    points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// The centre of `cell` on a grid of `side`-metre cells.
fn centre(side: Real, (c, r): Cell) -> [Real; 2] {
    [(c as Real + 0.5) * side, (r as Real + 0.5) * side]
}
