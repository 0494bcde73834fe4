//! Animations written to a file: [`AnimationWriter`], [`Mp4Writer`] and [`open_animation`].
//!
//! MP4 goes through `ffmpeg`: no well-kept pure-Rust H.264 encoder exists (the `openh264` crate
//! builds Cisco's C++ encoder, rav1e's AV1 is slow to build and to play back), and ffmpeg is
//! what anyone who watches MP4s already has. Frames reach it as raw RGB on its standard input.

use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use super::gif::GifWriter;
use crate::output::PendingFile;
use crate::{Error, Result};

/// Somewhere frames go, one at a time, then finished.
pub trait AnimationWriter {
    /// Append a frame: `height x width x 3` RGB bytes.
    fn add_frame(&mut self, rgb: &[u8]) -> Result<()>;
    /// Frames written so far.
    fn frames(&self) -> usize;
    /// Complete the file.
    fn finish(self: Box<Self>) -> Result<()>;
}

impl AnimationWriter for GifWriter<BufWriter<PendingFile>> {
    fn add_frame(&mut self, rgb: &[u8]) -> Result<()> {
        GifWriter::add_frame(self, rgb)
    }
    fn frames(&self) -> usize {
        GifWriter::frames(self)
    }
    fn finish(self: Box<Self>) -> Result<()> {
        GifWriter::save(*self)
    }
}

/// An animation file at `path` chosen by its extension: `.gif` ([`GifWriter`]) or `.mp4`
/// ([`Mp4Writer`]). Every argument is checked before anything is created, and the frames go to
/// a temp file beside `path` that [`AnimationWriter::finish`] moves over it: an error or a stop
/// before then leaves `path` as it was.
pub fn open_animation(
    path: &Path,
    width: u32,
    height: u32,
    fps: f64,
) -> Result<Box<dyn AnimationWriter>> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("gif") => Ok(Box::new(GifWriter::create(path, width, height, fps)?)),
        Some("mp4") => Ok(Box::new(Mp4Writer::create(path, width, height, fps)?)),
        _ => Err(Error::InvalidArgument(format!(
            "{}: an animation is written as .gif or .mp4, by the file's extension",
            crate::one_line(&path.display().to_string())
        ))),
    }
}

/// Writes RGB frames as an H.264 MP4 through an `ffmpeg` on `PATH`, into a temp file beside
/// the target that [`AnimationWriter::finish`] moves over it once ffmpeg has succeeded.
pub struct Mp4Writer {
    child: Child,
    stdin: Option<ChildStdin>,
    path: PathBuf,
    file: Option<PendingFile>,
    frame_bytes: usize,
    frames: usize,
}

impl Mp4Writer {
    /// Start `ffmpeg` writing `path`, an MP4 of `width x height` frames at `fps`.
    pub fn create(path: &Path, width: u32, height: u32, fps: f64) -> Result<Mp4Writer> {
        if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
            return Err(Error::InvalidArgument(format!(
                "frames per second must be above 0 and at most 1000, got {fps}"
            )));
        }
        let mut file = PendingFile::create(path)?;
        // ffmpeg opens the temp file by its name, and syncing it reopens it.
        file.release();
        let mut child = Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
            .args(["-video_size", &format!("{width}x{height}")])
            .args(["-framerate", &fps.to_string(), "-i", "-"])
            // yuv420p, which every player reads, needs even sides.
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p"])
            // The temp file's name has no `.mp4` to choose the container by.
            .args(["-movflags", "+faststart", "-f", "mp4"])
            .arg(file.temp_path())
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::NotFound => Error::InvalidArgument(format!(
                    "{}: writing an MP4 needs ffmpeg, and none is on PATH; install ffmpeg or write a .gif",
                    crate::one_line(&path.display().to_string())
                )),
                _ => Error::io("ffmpeg", e),
            })?;
        let stdin = child.stdin.take();
        Ok(Mp4Writer {
            child,
            stdin,
            path: path.to_path_buf(),
            file: Some(file),
            frame_bytes: width as usize * height as usize * 3,
            frames: 0,
        })
    }

    /// ffmpeg's exit, as an error naming the file and ffmpeg's own last line.
    fn failed(&mut self) -> Error {
        self.stdin = None;
        let mut text = String::new();
        if let Some(mut err) = self.child.stderr.take() {
            let _ = err.read_to_string(&mut text);
        }
        let status = self.child.wait().map(|s| s.to_string()).unwrap_or_default();
        let last = text
            .lines()
            .rev()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("");
        Error::bad_file(
            &self.path,
            format!("ffmpeg failed ({status}): {}", crate::one_line(last.trim())),
        )
    }
}

impl AnimationWriter for Mp4Writer {
    fn add_frame(&mut self, rgb: &[u8]) -> Result<()> {
        if rgb.len() != self.frame_bytes {
            return Err(Error::InvalidArgument(format!(
                "a frame of this video is {} bytes, got {}",
                self.frame_bytes,
                rgb.len()
            )));
        }
        let written = match self.stdin.as_mut() {
            Some(stdin) => stdin.write_all(rgb),
            None => Err(std::io::ErrorKind::BrokenPipe.into()),
        };
        if written.is_err() {
            return Err(self.failed());
        }
        self.frames += 1;
        Ok(())
    }

    fn frames(&self) -> usize {
        self.frames
    }

    fn finish(mut self: Box<Self>) -> Result<()> {
        // Closing its input tells ffmpeg the last frame has come.
        self.stdin = None;
        let status = self.child.wait().map_err(|e| Error::io("ffmpeg", e))?;
        if !status.success() {
            return Err(self.failed());
        }
        let file = self.file.take().expect("taken only here");
        if file.is_empty()? {
            return Err(Error::bad_file(
                &self.path,
                "ffmpeg exited successfully but wrote nothing; the file is left as it was",
            ));
        }
        file.commit()
    }
}

impl Drop for Mp4Writer {
    /// A writer dropped unfinished (an error, a stop) ends its ffmpeg before the temp file
    /// goes, so that ffmpeg writes no file after it.
    fn drop(&mut self) {
        self.stdin = None;
        if self.file.is_some() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
        self.file = None;
    }
}
