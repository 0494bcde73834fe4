//! `rlnn.FrameRenderer` and `rlnn.write_gif`: frames drawn by the core's renderer as numpy
//! arrays, and GIFs of them.

use std::path::PathBuf;

use numpy::ndarray::Array3;
use numpy::{PyArray3, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rlnn_core::render::{FrameRenderer, GifWriter, RobotView};
use rlnn_core::world::Pose2;

use crate::errors::{CoreResultExt, argument_error, guarded};
use crate::maps::resolve_map;

/// Draws frames of one map: the arena, its obstacles (moving ones in blue), and robots with
/// their sensor rays (red where a sensor sees something) and trails.
///
/// `map` is a built-in name, a path or an `rlnn.Map`; robots have `robot_radius` metres and
/// sensors at `sensor_angles_deg` reaching `sensor_range` metres. Frames are `width` pixels wide
/// and as high as the arena (walls included) makes them.
#[pyclass(module = "rlnn", name = "FrameRenderer")]
pub struct PyFrameRenderer {
    inner: FrameRenderer,
}

#[pymethods]
impl PyFrameRenderer {
    #[new]
    #[pyo3(signature = (map, robot_radius, sensor_angles_deg, sensor_range, width = 480))]
    fn new(
        map: &Bound<'_, PyAny>,
        robot_radius: f32,
        sensor_angles_deg: Vec<f32>,
        sensor_range: f32,
        width: u32,
    ) -> PyResult<Self> {
        let map = resolve_map(map)?;
        guarded(|| {
            let inner =
                FrameRenderer::new(&map, robot_radius, &sensor_angles_deg, sensor_range, width)
                    .or_raise()?;
            Ok(PyFrameRenderer { inner })
        })
    }

    /// A frame: uint8 `(height, width, 3)`. Robot `k` at `poses[k]` (x, y, theta) with its rays
    /// to `distances[k]` (metres from the body, one per sensor) and its trail `trails[k]`
    /// (`(x, y)` points, oldest first; a NaN point breaks the line); each moving obstacle moved
    /// by its row of `mover_offsets` (`(movers, 2)` metres from where the map places it:
    /// `Env.mover_positions() - Env.mover_origins`; None: where the map places them).
    #[pyo3(signature = (poses, distances, trails = Vec::new(), mover_offsets = None))]
    fn draw<'py>(
        &mut self,
        py: Python<'py>,
        poses: Vec<[f32; 3]>,
        distances: Vec<Vec<f32>>,
        trails: Vec<Vec<[f32; 2]>>,
        mover_offsets: Option<Vec<[f32; 2]>>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if distances.len() != poses.len() || trails.len() > poses.len() {
            return Err(argument_error(format!(
                "one row of distances per pose ({} poses, {} rows of distances) and at most one trail per pose (got {})",
                poses.len(),
                distances.len(),
                trails.len()
            )));
        }
        let robots: Vec<RobotView<'_>> = poses
            .iter()
            .zip(&distances)
            .enumerate()
            .map(|(k, (&[x, y, theta], d))| RobotView {
                pose: Pose2::new(x, y, theta),
                distances: d,
                trail: trails.get(k).map_or(&[], Vec::as_slice),
            })
            .collect();
        let offsets = mover_offsets.unwrap_or_default();
        let (w, h) = (self.inner.width() as usize, self.inner.height() as usize);
        let rgb = guarded(|| {
            self.inner.draw(&robots, &offsets).or_raise()?;
            Ok(self.inner.rgb())
        })?;
        let array = Array3::from_shape_vec((h, w, 3), rgb).expect("a frame is h x w x 3");
        Ok(PyArray3::from_owned_array(py, array))
    }

    /// Frame width in pixels.
    #[getter]
    fn width(&self) -> u32 {
        self.inner.width()
    }

    /// Frame height in pixels.
    #[getter]
    fn height(&self) -> u32 {
        self.inner.height()
    }

    fn __repr__(&self) -> String {
        format!(
            "FrameRenderer({} x {})",
            self.inner.width(),
            self.inner.height()
        )
    }
}

/// Write `frames` (uint8 `(height, width, 3)` arrays, all one size, as `FrameRenderer.draw`
/// gives them) to `path` as a GIF that loops forever, at `fps` frames per second. Returns
/// `path`. The GIF is written whole or not at all: a refused frame leaves `path` as it was.
#[pyfunction]
#[pyo3(signature = (path, frames, fps = 15.0))]
pub fn write_gif(
    path: PathBuf,
    frames: Vec<PyReadonlyArray3<'_, u8>>,
    fps: f64,
) -> PyResult<PathBuf> {
    let Some(first) = frames.first() else {
        return Err(argument_error("write_gif needs at least one frame"));
    };
    let shape = first.shape().to_vec();
    if shape[2] != 3 {
        return Err(argument_error(format!(
            "frames must be uint8 (height, width, 3) arrays, got shape {shape:?}"
        )));
    }
    let mut gif =
        guarded(|| GifWriter::create(&path, shape[1] as u32, shape[0] as u32, fps).or_raise())?;
    for (i, frame) in frames.iter().enumerate() {
        // An early return drops `gif` unfinished, which removes its temp file.
        if frame.shape() != shape.as_slice() {
            return Err(argument_error(format!(
                "frames[{i}] has shape {:?}, frames[0] {shape:?}: every frame must be one size",
                frame.shape()
            )));
        }
        let rgb = frame.as_slice().map_err(|_| {
            argument_error(format!(
                "frames[{i}] must be C-contiguous (pass numpy.ascontiguousarray(...))"
            ))
        });
        rgb.and_then(|rgb| guarded(|| gif.add_frame(rgb).or_raise()))?;
    }
    guarded(|| gif.save().or_raise())?;
    Ok(path)
}
