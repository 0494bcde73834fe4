//! [`GifWriter`]: frames as a looping GIF.
//!
//! Every frame is mapped onto one fixed palette: the colours frames are made of (exact) and a
//! 6 x 6 x 6 colour cube for the anti-aliased edges between them. A fixed palette is fast (one
//! table look-up a pixel, where NeuQuant trains a network a frame), deterministic, and keeps a
//! colour from shifting between frames. Each frame after the first stores only the rectangle
//! that changed.

use std::borrow::Cow;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::style;
use crate::output::PendingFile;
use crate::{Error, Result};

/// Palette look-ups are by the top 5 bits of each channel: 32768 entries.
const LUT_BITS: u32 = 5;

/// Writes RGB frames (as [`super::FrameRenderer::rgb`] gives them) as a GIF that loops forever.
pub struct GifWriter<W: Write> {
    encoder: gif::Encoder<W>,
    /// The file written, for errors.
    path: PathBuf,
    lut: Vec<u8>,
    width: u16,
    height: u16,
    /// Centiseconds a frame.
    delay: u16,
    previous: Vec<u8>,
    current: Vec<u8>,
    frames: usize,
}

impl GifWriter<BufWriter<PendingFile>> {
    /// A GIF at `path` of `width x height` frames shown at `fps` frames per second. Every
    /// argument is checked before anything is created; the frames go to a temp file beside
    /// `path`, which [`GifWriter::save`] moves over it, so `path` is never a partial GIF.
    pub fn create(path: &Path, width: u32, height: u32, fps: f64) -> Result<Self> {
        check_settings(width, height, fps)?;
        let file = PendingFile::create(path)?;
        GifWriter::new(BufWriter::new(file), path, width, height, fps)
    }

    /// Write the trailer and move the finished GIF over its target.
    pub fn save(self) -> Result<()> {
        let path = self.path.clone();
        let file = self
            .finish()?
            .into_inner()
            .map_err(|e| Error::io(&path, e.into_error()))?;
        file.commit()
    }
}

impl<W: Write> GifWriter<W> {
    /// A GIF written to `writer` (named `path` in errors).
    pub fn new(writer: W, path: &Path, width: u32, height: u32, fps: f64) -> Result<Self> {
        let (w, h) = check_settings(width, height, fps)?;
        let palette = palette();
        let flat: Vec<u8> = palette.iter().flatten().copied().collect();
        let mut encoder = gif::Encoder::new(writer, w, h, &flat).map_err(|e| encoding(path, e))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| encoding(path, e))?;
        Ok(GifWriter {
            encoder,
            path: path.to_path_buf(),
            lut: lookup_table(&palette),
            width: w,
            height: h,
            delay: (100.0 / fps).round() as u16,
            previous: Vec::new(),
            current: Vec::new(),
            frames: 0,
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Append a frame: `height x width x 3` RGB bytes.
    pub fn add_frame(&mut self, rgb: &[u8]) -> Result<()> {
        let (w, h) = (self.width as usize, self.height as usize);
        if rgb.len() != w * h * 3 {
            return Err(Error::InvalidArgument(format!(
                "a frame of this GIF is {w} x {h} x 3 = {} bytes, got {}",
                w * h * 3,
                rgb.len()
            )));
        }
        let shift = 8 - LUT_BITS;
        self.current.clear();
        self.current.extend(rgb.chunks_exact(3).map(|p| {
            let key = ((p[0] as usize >> shift) << (2 * LUT_BITS))
                | ((p[1] as usize >> shift) << LUT_BITS)
                | (p[2] as usize >> shift);
            self.lut[key]
        }));
        // The rectangle that differs from the previous frame (all of the first).
        let (mut x0, mut y0, mut x1, mut y1) = (0, 0, w, h);
        if self.previous.len() == self.current.len() {
            let rows: Vec<usize> = (0..h)
                .filter(|&y| self.current[y * w..(y + 1) * w] != self.previous[y * w..(y + 1) * w])
                .collect();
            match (rows.first(), rows.last()) {
                (Some(&first), Some(&last)) => {
                    (y0, y1) = (first, last + 1);
                    (x0, x1) = (w, 0);
                    for y in y0..y1 {
                        let (now, then) = (
                            &self.current[y * w..(y + 1) * w],
                            &self.previous[y * w..(y + 1) * w],
                        );
                        if let Some(a) = (0..w).find(|&x| now[x] != then[x]) {
                            let b = (0..w).rev().find(|&x| now[x] != then[x]).expect("a is one");
                            (x0, x1) = (x0.min(a), x1.max(b + 1));
                        }
                    }
                }
                // Nothing changed: one unchanged pixel holds the frame's time.
                _ => (x0, y0, x1, y1) = (0, 0, 1, 1),
            }
        }
        let buffer: Vec<u8> = (y0..y1)
            .flat_map(|y| self.current[y * w + x0..y * w + x1].iter().copied())
            .collect();
        let frame = gif::Frame {
            delay: self.delay,
            dispose: gif::DisposalMethod::Keep,
            left: x0 as u16,
            top: y0 as u16,
            width: (x1 - x0) as u16,
            height: (y1 - y0) as u16,
            buffer: Cow::Owned(buffer),
            ..gif::Frame::default()
        };
        self.encoder
            .write_frame(&frame)
            .map_err(|e| encoding(&self.path, e))?;
        std::mem::swap(&mut self.previous, &mut self.current);
        self.frames += 1;
        Ok(())
    }

    /// Write the GIF's trailer and flush; the writer back.
    pub fn finish(self) -> Result<W> {
        let path = self.path;
        let mut writer = self.encoder.into_inner().map_err(|e| encoding(&path, e))?;
        writer.flush().map_err(|e| Error::io(&path, e))?;
        Ok(writer)
    }
}

/// The frame size as a GIF holds it, if `width x height` at `fps` is a GIF at all.
fn check_settings(width: u32, height: u32, fps: f64) -> Result<(u16, u16)> {
    let (Ok(w), Ok(h)) = (u16::try_from(width), u16::try_from(height)) else {
        return Err(Error::InvalidArgument(format!(
            "a GIF is at most 65535 pixels a side, got {width} x {height}"
        )));
    };
    if !(fps.is_finite() && (1.0..=100.0).contains(&fps)) {
        return Err(Error::InvalidArgument(format!(
            "frames per second must be 1 to 100 (a GIF counts time in hundredths of a second), got {fps}"
        )));
    }
    Ok((w, h))
}

fn encoding(path: &Path, e: gif::EncodingError) -> Error {
    match e {
        gif::EncodingError::Io(e) => Error::io(path, e),
        other => Error::bad_file(path, format!("cannot encode the GIF: {other}")),
    }
}

/// The frames' colours, then a 6 x 6 x 6 cube, then black up to the 256 entries a GIF holds.
fn palette() -> Vec<[u8; 3]> {
    let mut out = style::solid_colours();
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                out.push([r * 51, g * 51, b * 51]);
            }
        }
    }
    assert!(out.len() <= 256, "{} palette colours", out.len());
    out.resize(256, [0; 3]);
    out
}

/// For each 5-bit-per-channel colour, the palette's nearest entry to its cell's centre (the
/// first of equals, so the frames' own colours win over the cube's).
fn lookup_table(palette: &[[u8; 3]]) -> Vec<u8> {
    let cells = 1usize << LUT_BITS;
    let centre = |v: usize| ((v << (8 - LUT_BITS)) + (1 << (7 - LUT_BITS))) as i32;
    let mut lut = Vec::with_capacity(cells * cells * cells);
    for r in 0..cells {
        for g in 0..cells {
            for b in 0..cells {
                let (r, g, b) = (centre(r), centre(g), centre(b));
                let nearest = palette
                    .iter()
                    .enumerate()
                    .min_by_key(|(_, p)| {
                        let d = |a: u8, b: i32| (a as i32 - b).pow(2);
                        d(p[0], r) + d(p[1], g) + d(p[2], b)
                    })
                    .map(|(i, _)| i as u8)
                    .expect("a palette has colours");
                lut.push(nearest);
            }
        }
    }
    lut
}
