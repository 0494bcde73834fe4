//! Maps from occupancy-grid images (issue 15): a ROS `map_server` YAML and its PGM or PNG image,
//! read into the arena (the image's extent) and walls (boxes merged from runs of blocked cells).
//!
//! Cells are read as `map_server` reads them: the occupancy of a cell of grey value `v` is
//! `(255 - v) / 255` (`v / 255` with `negate: 1`); above `occupied_thresh` it is occupied, below
//! `free_thresh` free, and in between unknown. Occupied and unknown cells are both walls: a robot
//! should not drive where the map does not know it can. The map frame puts the image's lower-left
//! corner at (0, 0); the YAML's `origin` is kept to report, and moves nothing.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::arena::MAX_ARENA_SIDE;
use super::grid_image::{self, GreyImage, ImageError};
use super::obstacle::Obstacle;
use crate::{Error, Real, Result};

/// The most cells along either side of a grid image (16384: a 268 M-cell grid is far past any
/// SLAM map of a building at 5 cm).
pub const MAX_GRID_SIDE: u32 = 16_384;

/// The most wall boxes a grid may merge into, counted from the image before any is built: each
/// becomes an obstacle and a rapier collider, and a speckled image (noise, an unfiltered scan)
/// merges into about one box per two blocked cells. Clean SLAM maps of whole floors stay far
/// below it (docs/maps.md).
pub const MAX_GRID_WALL_BOXES: usize = 250_000;

/// The `[grid]` table of a map file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSource {
    /// The `map_server` YAML, relative to the map file.
    pub yaml: String,
}

/// What a map read from a grid keeps of it, to report (`rlnn map check`).
#[derive(Clone, Debug, PartialEq)]
pub struct GridInfo {
    /// The image the YAML names, as resolved.
    pub image: PathBuf,
    /// Cells across and down.
    pub width: u32,
    /// Cells down.
    pub height: u32,
    /// Metres per cell.
    pub resolution: Real,
    /// The YAML's `origin`: where ROS puts the image's lower-left corner, `[x, y, yaw]`.
    pub origin: [f64; 3],
    /// Cells that are free (the rest are walls).
    pub free_cells: u64,
    /// The index of the first wall box in the map's obstacles (those before are the file's own).
    pub first_wall: usize,
    /// Wall boxes made from the grid.
    pub walls: usize,
}

impl GridInfo {
    /// The free area in square metres.
    pub fn free_area(&self) -> Real {
        (self.free_cells as f64 * (self.resolution as f64).powi(2)) as Real
    }
}

/// An axis-aligned box of blocked cells, in metres in the map frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WallBox {
    /// Centre `[x, y]`.
    pub center: [Real; 2],
    /// Half width and half height.
    pub half_extents: [Real; 2],
}

/// `map_server`'s YAML.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapYaml {
    image: String,
    resolution: f64,
    origin: [f64; 3],
    #[serde(default)]
    negate: u8,
    occupied_thresh: f64,
    free_thresh: f64,
    #[serde(default)]
    mode: Mode,
}

#[derive(Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum Mode {
    #[default]
    Trinary,
    Scale,
    Raw,
}

impl MapYaml {
    /// The YAML text's values, checked; an error says what is wrong with which key.
    fn parse(text: &str) -> std::result::Result<MapYaml, String> {
        let yaml: MapYaml =
            serde_yaml_ng::from_str(text).map_err(|e| format!("not a map_server YAML: {e}"))?;
        if yaml.image.trim().is_empty() {
            return Err("`image` must name the grid's PGM or PNG file, got an empty string".into());
        }
        if !(yaml.resolution.is_finite() && yaml.resolution > 0.0) {
            return Err(format!(
                "`resolution` must be a positive number of metres per cell, got {}",
                yaml.resolution
            ));
        }
        if let Some(v) = yaml.origin.iter().find(|v| !v.is_finite()) {
            return Err(format!("`origin` must be finite, got {v}"));
        }
        for (key, v) in [
            ("occupied_thresh", yaml.occupied_thresh),
            ("free_thresh", yaml.free_thresh),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("`{key}` must be in [0, 1], got {v}"));
            }
        }
        if yaml.free_thresh > yaml.occupied_thresh {
            return Err(format!(
                "`free_thresh` ({}) must not exceed `occupied_thresh` ({})",
                yaml.free_thresh, yaml.occupied_thresh
            ));
        }
        if yaml.negate > 1 {
            return Err(format!("`negate` must be 0 or 1, got {}", yaml.negate));
        }
        if yaml.mode == Mode::Raw {
            return Err(
                "`mode: raw` (cell values as occupancy percentages) is not read; use trinary or scale"
                    .into(),
            );
        }
        Ok(yaml)
    }
}

/// An error in the grid file `path`.
fn bad(path: &Path, message: String) -> Error {
    Error::InvalidMap {
        source_name: path.display().to_string(),
        location: "grid".into(),
        message,
    }
}

/// A grid read and decoded: which cells are walls, row 0 at the top of the image.
pub(crate) struct Grid {
    pub(crate) info: GridInfo,
    blocked: Vec<bool>,
    /// The YAML's resolution as written (`info` has it as [`Real`]).
    metres_per_cell: f64,
}

/// Where a map's grid files are read from: a folder on disk, or the files embedded beside the
/// built-in maps (by file name).
#[derive(Clone, Copy)]
pub(crate) enum GridFiles<'a> {
    /// Paths relative to this folder.
    Disk(&'a Path),
    /// Files compiled into the binary.
    Embedded(&'static [(&'static str, &'static [u8])]),
}

impl GridFiles<'_> {
    fn embedded(
        files: &'static [(&'static str, &'static [u8])],
        path: &Path,
    ) -> Result<&'static [u8]> {
        let name = path.to_string_lossy();
        files
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, bytes)| *bytes)
            .ok_or_else(|| Error::InvalidMap {
                source_name: name.to_string(),
                location: "grid".into(),
                message: "no such file among the built-in maps' files".into(),
            })
    }
}

impl Grid {
    /// Reads the YAML at `yaml` (relative to `base`), then its image; errors name the file at
    /// fault, in one line.
    pub(crate) fn load(source: &GridSource, files: GridFiles<'_>) -> Result<Grid> {
        let (yaml_path, text) = match files {
            GridFiles::Disk(base) => {
                let path = base.join(&source.yaml);
                let text = crate::input::read_text(&path)?;
                (path, text)
            }
            GridFiles::Embedded(table) => {
                let path = PathBuf::from(&source.yaml);
                let bytes = GridFiles::embedded(table, &path)?;
                (path, String::from_utf8_lossy(bytes).into_owned())
            }
        };
        let yaml = MapYaml::parse(&text).map_err(|m| bad(&yaml_path, m))?;
        let image_path = yaml_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&yaml.image);
        let grey = match files {
            GridFiles::Disk(_) => read_grey(&image_path)?,
            GridFiles::Embedded(table) => {
                let bytes = GridFiles::embedded(table, &image_path)?;
                decode_grey(std::io::Cursor::new(bytes), &image_path)?
            }
        };
        Grid::of_image(&yaml, grey, image_path)
    }

    /// The grid of a decoded image read as `yaml` says.
    fn of_image(yaml: &MapYaml, grey: GreyImage, image_path: PathBuf) -> Result<Grid> {
        let (width, height) = (grey.width, grey.height);
        for (side, cells) in [("width", width), ("height", height)] {
            let metres = cells as f64 * yaml.resolution;
            if metres > MAX_ARENA_SIDE as f64 {
                return Err(bad(
                    &image_path,
                    format!(
                        "the grid's {side} is {metres} m ({cells} cells of {} m), more than the {MAX_ARENA_SIDE} m an arena may have",
                        yaml.resolution
                    ),
                ));
            }
        }
        let blocked: Vec<bool> = grey
            .cells
            .iter()
            .map(|&v| {
                let v = v as f64 / 255.0;
                let occupancy = if yaml.negate == 1 { v } else { 1.0 - v };
                // Free only below the free threshold; occupied and unknown cells are walls.
                occupancy >= yaml.free_thresh
            })
            .collect();
        let free_cells = blocked.iter().filter(|b| !**b).count() as u64;
        Ok(Grid {
            info: GridInfo {
                image: image_path,
                width,
                height,
                resolution: yaml.resolution as Real,
                origin: yaml.origin,
                free_cells,
                first_wall: 0,
                walls: 0,
            },
            blocked,
            metres_per_cell: yaml.resolution,
        })
    }

    /// A grid of `width x height` cells of `resolution` metres drawn in memory, blocked where
    /// `blocked` is true (row-major, row 0 at the top, as an image's), named `image` in reports.
    pub(crate) fn from_cells(
        image: PathBuf,
        (width, height): (u32, u32),
        resolution: Real,
        blocked: Vec<bool>,
    ) -> Grid {
        debug_assert_eq!(blocked.len(), width as usize * height as usize);
        let free_cells = blocked.iter().filter(|b| !**b).count() as u64;
        Grid {
            info: GridInfo {
                image,
                width,
                height,
                resolution,
                origin: [0.0; 3],
                free_cells,
                first_wall: 0,
                walls: 0,
            },
            blocked,
            metres_per_cell: resolution as f64,
        }
    }

    /// The arena's size in metres: the image's extent.
    pub(crate) fn extent(&self) -> (Real, Real) {
        let r = self.info.resolution;
        (self.info.width as Real * r, self.info.height as Real * r)
    }

    /// Whether the cell holding the point `(x, y)` (map frame) is a wall; outside the image,
    /// true.
    pub(crate) fn blocked_at(&self, x: Real, y: Real) -> bool {
        let r = self.info.resolution;
        let (col, row_up) = ((x / r).floor(), (y / r).floor());
        if col < 0.0 || row_up < 0.0 {
            return true;
        }
        let (col, row_up) = (col as u64, row_up as u64);
        if col >= self.info.width as u64 || row_up >= self.info.height as u64 {
            return true;
        }
        let row = self.info.height as u64 - 1 - row_up;
        self.blocked[(row * self.info.width as u64 + col) as usize]
    }

    /// The blocked cells as axis-aligned boxes: runs of blocked cells along each row, a run
    /// merged with the same run of the rows below it. Every blocked cell is in exactly one box.
    fn wall_boxes(&self) -> Vec<WallBox> {
        let h = self.info.height as usize;
        let r = self.info.resolution;
        let mut boxes = Vec::new();
        self.merge_runs(|c0, c1, row0, row_end| {
            // Rows row0..row_end from the top: y from (h - row_end) * r to (h - row0) * r.
            let (x0, x1) = (c0 as Real * r, c1 as Real * r);
            let (y0, y1) = ((h - row_end) as Real * r, (h - row0) as Real * r);
            boxes.push(WallBox {
                center: [(x0 + x1) * 0.5, (y0 + y1) * 0.5],
                half_extents: [(x1 - x0) * 0.5, (y1 - y0) * 0.5],
            });
        });
        boxes
    }

    /// The walls as obstacles: each of [`Grid::wall_boxes`] a fixed, unrotated box.
    pub(crate) fn wall_obstacles(&self) -> Vec<Obstacle> {
        self.wall_boxes()
            .into_iter()
            .map(|b| Obstacle::Box {
                center: b.center,
                half_extents: b.half_extents,
                angle: 0.0,
                motion: None,
            })
            .collect()
    }

    /// How many boxes [`Grid::wall_boxes`] makes, counted without making them (the merge keeps
    /// only one row of runs).
    pub(crate) fn wall_box_count(&self) -> usize {
        let mut count = 0;
        self.merge_runs(|_, _, _, _| count += 1);
        count
    }

    /// The merge of [`Grid::wall_boxes`]: `close(first column, end column, first row, end row)`
    /// for every box, rows counted from the top.
    fn merge_runs(&self, mut close: impl FnMut(usize, usize, usize, usize)) {
        let (w, h) = (self.info.width as usize, self.info.height as usize);
        // Open boxes, by first column: (first column, end column, first row).
        let mut open: Vec<(usize, usize, usize)> = Vec::new();
        let mut runs = Vec::new();
        for row in 0..=h {
            runs.clear();
            if row < h {
                let cells = &self.blocked[row * w..(row + 1) * w];
                let mut c = 0;
                while c < w {
                    if cells[c] {
                        let start = c;
                        while c < w && cells[c] {
                            c += 1;
                        }
                        runs.push((start, c));
                    } else {
                        c += 1;
                    }
                }
            }
            // Both lists are sorted by first column and disjoint, so one pass pairs them: a box
            // whose span does not continue in this row ends above it, a run no box continues
            // starts one.
            let mut next = Vec::with_capacity(runs.len());
            let mut i = 0;
            for &(c0, c1) in &runs {
                while i < open.len() && open[i].0 < c0 {
                    let (a, b, row0) = open[i];
                    close(a, b, row0, row);
                    i += 1;
                }
                match open.get(i) {
                    Some(&(a, b, row0)) if (a, b) == (c0, c1) => {
                        next.push((a, b, row0));
                        i += 1;
                    }
                    Some(&(a, b, row0)) if a == c0 => {
                        close(a, b, row0, row);
                        next.push((c0, c1, row));
                        i += 1;
                    }
                    _ => next.push((c0, c1, row)),
                }
            }
            for &(a, b, row0) in &open[i..] {
                close(a, b, row0, row);
            }
            open = next;
        }
    }

    /// The free cell farthest from every wall cell and from the image's edge, as the centre of
    /// that cell in the map frame, with its clearance in metres (from the centre to the nearest
    /// wall cell's side or the edge); `None` if no cell is free.
    ///
    /// Distances are a 3-4 chamfer transform (two passes over the cells, within 6% of the
    /// Euclidean distance): cheap at any grid size, and exact enough to choose a start, which
    /// the map's validation then checks against the robot's disc. Ties go to the cell nearest
    /// the image's centre, then to the first in the image's row order (top row first).
    pub(crate) fn most_open_cell(&self) -> Option<([Real; 2], Real)> {
        let (w, h) = (self.info.width as usize, self.info.height as usize);
        // Chamfer units: 3 a cell across, 4 a cell diagonally; the largest possible value (half
        // of a 16384-cell side, times 3) fits in u16.
        let mut dist: Vec<u16> = self
            .blocked
            .iter()
            .map(|&b| if b { 0 } else { u16::MAX })
            .collect();
        // Outside the image counts as a wall cell, 0 away.
        let at = |dist: &[u16], row: isize, col: isize| -> u16 {
            if row < 0 || col < 0 || row >= h as isize || col >= w as isize {
                0
            } else {
                dist[row as usize * w + col as usize]
            }
        };
        for row in 0..h as isize {
            for col in 0..w as isize {
                let i = row as usize * w + col as usize;
                if dist[i] == 0 {
                    continue;
                }
                let d = [
                    at(&dist, row - 1, col - 1).saturating_add(4),
                    at(&dist, row - 1, col).saturating_add(3),
                    at(&dist, row - 1, col + 1).saturating_add(4),
                    at(&dist, row, col - 1).saturating_add(3),
                ];
                dist[i] = d.into_iter().fold(dist[i], u16::min);
            }
        }
        for row in (0..h as isize).rev() {
            for col in (0..w as isize).rev() {
                let i = row as usize * w + col as usize;
                if dist[i] == 0 {
                    continue;
                }
                let d = [
                    at(&dist, row + 1, col + 1).saturating_add(4),
                    at(&dist, row + 1, col).saturating_add(3),
                    at(&dist, row + 1, col - 1).saturating_add(4),
                    at(&dist, row, col + 1).saturating_add(3),
                ];
                dist[i] = d.into_iter().fold(dist[i], u16::min);
            }
        }
        // Largest distance, then smallest squared distance to the centre (in half cells), then
        // the first index.
        let off_centre = |i: usize| {
            let (row, col) = ((i / w) as i64, (i % w) as i64);
            let (dx, dy) = (2 * col + 1 - w as i64, 2 * row + 1 - h as i64);
            dx * dx + dy * dy
        };
        let best = (0..dist.len())
            .filter(|&i| dist[i] > 0)
            .min_by_key(|&i| (std::cmp::Reverse(dist[i]), off_centre(i), i))?;
        let r = self.info.resolution;
        let (row, col) = (best / w, best % w);
        // In f64, so that a start at a round position prints as one.
        let at_centre = |cells: usize| ((cells as f64 + 0.5) * self.metres_per_cell) as Real;
        let centre = [at_centre(col), at_centre(h - 1 - row)];
        // From a cell centre to the nearest wall cell's side: the centres' distance less half a
        // cell.
        let clearance = (dist[best] as Real / 3.0 - 0.5) * r;
        Some((centre, clearance))
    }
}

/// The image at `path` as 8-bit grey, its size checked against [`MAX_GRID_SIDE`] before any
/// pixel is decoded.
fn read_grey(path: &Path) -> Result<GreyImage> {
    let unreadable = |e: std::io::Error| Error::InvalidMap {
        source_name: path.display().to_string(),
        location: "image".into(),
        message: format!("cannot read the grid's image: {e}"),
    };
    crate::input::refuse_irregular(path).map_err(|e| match e {
        Error::Io { source, .. } => unreadable(source),
        e => e,
    })?;
    let file = std::fs::File::open(path).map_err(unreadable)?;
    decode_grey(std::io::BufReader::new(file), path)
}

/// [`read_grey`]'s decoding, of an image from a file or from memory.
fn decode_grey<R: std::io::BufRead + std::io::Seek>(reader: R, path: &Path) -> Result<GreyImage> {
    grid_image::read_grey(reader).map_err(|e| Error::InvalidMap {
        source_name: path.display().to_string(),
        location: "image".into(),
        message: match e {
            ImageError::Io(e) => format!("cannot read the grid's image: {e}"),
            ImageError::Invalid(message) => message,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of `w x h` cells, blocked where `blocked` says (row-major from the top).
    fn grid(w: u32, h: u32, blocked: Vec<bool>) -> Grid {
        Grid {
            info: GridInfo {
                image: PathBuf::from("test.pgm"),
                width: w,
                height: h,
                resolution: 0.1,
                origin: [0.0; 3],
                free_cells: blocked.iter().filter(|b| !**b).count() as u64,
                first_wall: 0,
                walls: 0,
            },
            blocked,
            metres_per_cell: 0.1,
        }
    }

    #[test]
    fn the_wall_box_count_the_cap_is_checked_against_is_the_number_of_boxes_built() {
        let mut state = 7u64;
        for (w, h) in [(1, 1), (13, 1), (1, 9), (37, 23), (64, 64)] {
            let blocked = (0..w * h)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (state >> 62) != 0
                })
                .collect();
            let grid = grid(w, h, blocked);
            assert_eq!(grid.wall_box_count(), grid.wall_boxes().len(), "{w} x {h}");
        }
    }
}
