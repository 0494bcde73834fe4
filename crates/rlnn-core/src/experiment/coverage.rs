//! Coverage: the share of the map's free cells the robot's centre visited. It tells wandering
//! (high) from circling in one spot (low), which the reward alone cannot.

use crate::world::{Pose2, World};
use crate::{Real, Result, refuse_if};

/// A grid over the arena marking the cells where the robot's whole body fits (free) and those
/// its centre has visited since the last [`CoverageGrid::clear`].
#[derive(Clone, Debug)]
pub struct CoverageGrid {
    cell: Real,
    cols: usize,
    rows: usize,
    free: Vec<bool>,
    free_count: usize,
    visited: Vec<bool>,
    visited_count: usize,
}

impl CoverageGrid {
    /// The most cells a grid may have: 2^24, 16 MB per bit map; the paper map at the default
    /// 0.25 m cells has 1,024.
    pub const MAX_CELLS: usize = 1 << 24;

    /// The most cells of all robots' grids together (cells times robots): with several robots
    /// each keeps its own grid of the epoch. 2^26 cells, two bytes each, is 128 MB; it holds
    /// 8 robots at the full [`CoverageGrid::MAX_CELLS`] or 100 in a 200 m arena at 0.25 m cells.
    pub const MAX_CELLS_ALL_ROBOTS: usize = 1 << 26;

    /// The default cell size: half the robot's diameter (paper robot: 0.25 m).
    pub fn default_cell(robot_diameter: Real) -> Real {
        robot_diameter * 0.5
    }

    /// The grid for `world`'s map, with square cells of `cell` metres. A cell is free when the
    /// robot's body, centred in it, overlaps no wall and no static obstacle (movers come and go). A grid of more than
    /// [`CoverageGrid::MAX_CELLS`] cells (a tiny `coverage_cell` or a huge arena) is an error.
    pub fn new(world: &World, width: Real, height: Real, cell: Real) -> Result<CoverageGrid> {
        let (cols, rows) = Self::shape(width, height, cell);
        refuse_if(
            !(cell > 0.0 && cols * rows <= Self::MAX_CELLS as Real),
            "coverage_cell",
            || {
                format!(
                    "a {width} x {height} m arena in cells of {cell} m needs {cols} x {rows} cells, \
                     more than {}; use larger cells",
                    Self::MAX_CELLS
                )
            },
        )?;
        let (cols, rows) = (cols as usize, rows as usize);
        let mut free = vec![false; cols * rows];
        for r in 0..rows {
            for c in 0..cols {
                let centre = Pose2::new((c as Real + 0.5) * cell, (r as Real + 0.5) * cell, 0.0);
                free[r * cols + c] =
                    centre.x < width && centre.y < height && !world.robot_overlaps_static(centre);
            }
        }
        let free_count = free.iter().filter(|f| **f).count();
        Ok(CoverageGrid {
            cell,
            cols,
            rows,
            free,
            free_count,
            visited: vec![false; cols * rows],
            visited_count: 0,
        })
    }

    /// Columns and rows of a `width` x `height` m arena in cells of `cell` m, as floats so that
    /// a size too large to allocate is still a number to compare.
    fn shape(width: Real, height: Real, cell: Real) -> (Real, Real) {
        (
            (width / cell).ceil().max(1.0),
            (height / cell).ceil().max(1.0),
        )
    }

    /// Refuse `robots` grids of a `width` x `height` m arena in cells of `cell` m that together
    /// exceed [`CoverageGrid::MAX_CELLS_ALL_ROBOTS`], from the numbers alone, before any world
    /// or grid is built. One robot keeps only the run's grid, which [`CoverageGrid::new`] caps.
    pub fn check_robots(width: Real, height: Real, cell: Real, robots: usize) -> Result<()> {
        let (cols, rows) = Self::shape(width, height, cell);
        let total = f64::from(cols) * f64::from(rows) * robots as f64;
        refuse_if(
            robots > 1 && (total > Self::MAX_CELLS_ALL_ROBOTS as f64 || total.is_nan()),
            "env.robots",
            || {
                format!(
                    "{robots} robots each keep a coverage grid of {cols} x {rows} cells (a {width} \
                     x {height} m arena in cells of {cell} m), {total} cells in all, more than {}; \
                     use fewer robots or a larger coverage_cell",
                    Self::MAX_CELLS_ALL_ROBOTS
                )
            },
        )
    }

    /// Mark the cell under `pose` visited.
    pub fn visit(&mut self, pose: Pose2) {
        if pose.x < 0.0 || pose.y < 0.0 {
            return;
        }
        let (c, r) = ((pose.x / self.cell) as usize, (pose.y / self.cell) as usize);
        if c < self.cols && r < self.rows {
            let i = r * self.cols + c;
            if self.free[i] && !self.visited[i] {
                self.visited[i] = true;
                self.visited_count += 1;
            }
        }
    }

    /// Visited free cells over all free cells, in [0, 1].
    pub fn coverage(&self) -> Real {
        if self.free_count == 0 {
            0.0
        } else {
            self.visited_count as Real / self.free_count as Real
        }
    }

    /// Number of free cells.
    pub fn free_cells(&self) -> usize {
        self.free_count
    }

    /// Cell size in metres.
    pub fn cell(&self) -> Real {
        self.cell
    }

    /// Forget the visits (at the start of an epoch).
    pub fn clear(&mut self) {
        self.visited.iter_mut().for_each(|v| *v = false);
        self.visited_count = 0;
    }
}
