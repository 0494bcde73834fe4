//! TensorBoard event files, written without TensorFlow: one scalar per metric per epoch, tagged
//! `rlnn/collisions`, `rlnn/reward`, `rlnn/coverage`, `rlnn/td_loss` and `rlnn/temperature`.
//!
//! An event file (`events.out.tfevents.<seconds>.rlnn.<pid>.<n>`) is a sequence of TFRecords:
//! the payload's length as a little-endian u64, its masked CRC32C, the payload, the payload's
//! masked CRC32C. Each payload is an `Event` protobuf (tensorflow/core/util/event.proto): first
//! one naming the file version, then one per epoch whose `Summary` holds the scalars as
//! `simple_value`s at `step` = the epoch. The messages are the few fields of those files this
//! needs, with their field numbers, encoded by prost; the CRC is the crc32c crate's.
//!
//! Before its first epoch a file records a `SessionLog` START at that epoch's step. TensorBoard
//! takes a START after the first of a run as a restart and drops the run's earlier events at
//! that step and later, so a run resumed from a checkpoint older than its last event shows the
//! epochs it trains again once, not twice.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use prost::Message;

use super::metrics::EpochMetrics;
use super::runner::{EpochReport, Observer};
use crate::{Error, Result};

#[derive(Clone, PartialEq, Message)]
struct Event {
    #[prost(double, tag = "1")]
    wall_time: f64,
    #[prost(int64, tag = "2")]
    step: i64,
    #[prost(string, optional, tag = "3")]
    file_version: Option<String>,
    #[prost(message, optional, tag = "5")]
    summary: Option<Summary>,
    #[prost(message, optional, tag = "7")]
    session_log: Option<SessionLog>,
}

#[derive(Clone, PartialEq, Message)]
struct SessionLog {
    /// `SessionLog.SessionStatus`: START is 1.
    #[prost(int32, tag = "1")]
    status: i32,
}

const SESSION_START: i32 = 1;

#[derive(Clone, PartialEq, Message)]
struct Summary {
    #[prost(message, repeated, tag = "1")]
    value: Vec<SummaryValue>,
}

#[derive(Clone, PartialEq, Message)]
struct SummaryValue {
    #[prost(string, tag = "1")]
    tag: String,
    #[prost(float, optional, tag = "2")]
    simple_value: Option<f32>,
}

/// The CRC of TFRecord framing: CRC32C, rotated right by 15 bits, plus a constant.
fn masked_crc(bytes: &[u8]) -> u32 {
    crc32c::crc32c(bytes)
        .rotate_right(15)
        .wrapping_add(0xa282_ead8)
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Create the event folder `dir` (and its parents) unless it exists; one that is a file is
/// refused as such (creating it said only "File exists").
pub(crate) fn make_events_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::InvalidArgument(format!(
            "{}: the TensorBoard folder is a file; choose a folder",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))
}

/// Tells apart the files one process opens within one second.
static FILES: AtomicUsize = AtomicUsize::new(0);

/// An open event file.
pub struct EventWriter {
    file: BufWriter<File>,
    path: PathBuf,
    /// Whether the session's START is written (before the first epoch).
    started: bool,
}

impl EventWriter {
    /// A new event file in `dir` (created if missing), its file-version record written.
    pub fn create(dir: &Path) -> Result<EventWriter> {
        make_events_dir(dir)?;
        let wall_time = now();
        let path = dir.join(format!(
            "events.out.tfevents.{}.rlnn.{}.{}",
            wall_time as u64,
            std::process::id(),
            FILES.fetch_add(1, Ordering::Relaxed)
        ));
        let file = File::create(&path).map_err(|e| Error::io(&path, e))?;
        let mut writer = EventWriter {
            file: BufWriter::new(file),
            path,
            started: false,
        };
        writer.record(&Event {
            wall_time,
            step: 0,
            file_version: Some("brain.Event:2".into()),
            ..Event::default()
        })?;
        Ok(writer)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn record(&mut self, event: &Event) -> Result<()> {
        let payload = event.encode_to_vec();
        let length = (payload.len() as u64).to_le_bytes();
        let io = |e| Error::io(&self.path, e);
        self.file.write_all(&length).map_err(io)?;
        self.file
            .write_all(&masked_crc(&length).to_le_bytes())
            .map_err(io)?;
        self.file.write_all(&payload).map_err(io)?;
        self.file
            .write_all(&masked_crc(&payload).to_le_bytes())
            .map_err(io)?;
        // Flushed record by record, so TensorBoard shows a run while it trains.
        self.file.flush().map_err(io)
    }

    /// The epoch's scalars, at step = its 1-based epoch; the first epoch of this file starts
    /// the session at its step (see the module docs).
    pub fn epoch(&mut self, m: &EpochMetrics) -> Result<()> {
        if !self.started {
            self.record(&Event {
                wall_time: now(),
                step: m.epoch as i64,
                session_log: Some(SessionLog {
                    status: SESSION_START,
                }),
                ..Event::default()
            })?;
            self.started = true;
        }
        let scalars = [
            ("rlnn/collisions", m.collisions as f32),
            ("rlnn/reward", m.reward),
            ("rlnn/coverage", m.coverage),
            ("rlnn/td_loss", m.mean_td_loss),
            ("rlnn/temperature", m.temperature),
        ];
        self.record(&Event {
            wall_time: now(),
            step: m.epoch as i64,
            summary: Some(Summary {
                value: scalars
                    .iter()
                    .map(|(tag, v)| SummaryValue {
                        tag: tag.to_string(),
                        simple_value: Some(*v),
                    })
                    .collect(),
            }),
            ..Event::default()
        })
    }
}

/// An observer that writes each epoch to an event file, then hands the report on to `inner`. A
/// failed write stops the run at that epoch boundary; [`TensorBoard::finish`] returns it.
pub struct TensorBoard<'a> {
    /// None: no event file, every report goes straight to `inner` ([`TensorBoard::optional`]).
    writer: Option<EventWriter>,
    inner: &'a mut dyn Observer,
    failed: Option<Error>,
}

impl<'a> TensorBoard<'a> {
    /// Event files in `dir` for the epochs `inner` watches.
    pub fn new(dir: &Path, inner: &'a mut dyn Observer) -> Result<TensorBoard<'a>> {
        TensorBoard::optional(Some(dir), inner)
    }

    /// [`TensorBoard::new`] when `dir` is given, else a plain pass-through to `inner` (so a
    /// caller with an optional event folder has one code path).
    pub fn optional(dir: Option<&Path>, inner: &'a mut dyn Observer) -> Result<TensorBoard<'a>> {
        Ok(TensorBoard {
            writer: dir.map(EventWriter::create).transpose()?,
            inner,
            failed: None,
        })
    }

    /// The write error that stopped the run, if one did.
    pub fn finish(self) -> Result<()> {
        self.failed.map_or(Ok(()), Err)
    }

    /// Run `work` watched by `inner`, and by an event file in `dir` when one is given (opened
    /// before `work` starts): the one way the CLI, the bindings and the sweeps write a run's
    /// events. A failed event write stopped the run, so it is the result, before `work`'s own.
    pub fn watch<T>(
        dir: Option<&Path>,
        inner: &'a mut dyn Observer,
        work: impl FnOnce(&mut dyn Observer) -> Result<T>,
    ) -> Result<T> {
        let mut board = TensorBoard::optional(dir, inner)?;
        let result = work(&mut board);
        board.finish().and(result)
    }
}

impl Observer for TensorBoard<'_> {
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> ControlFlow<()> {
        if let Some(Err(e)) = self.writer.as_mut().map(|w| w.epoch(report.metrics)) {
            self.failed = Some(e);
            let _ = self.inner.epoch_done(report);
            return ControlFlow::Break(());
        }
        self.inner.epoch_done(report)
    }
}
