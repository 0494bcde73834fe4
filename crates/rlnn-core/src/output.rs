//! Writing the files rlnn makes, whole or not at all: each goes to a temp file beside its
//! target, is synced, and is renamed over the target only once complete, so a crash, a kill or
//! a full disk leaves the old file (or none), never a torn one.
//!
//! - [`write_output`], [`PendingFile::create`]: a file the user named (an export, an animation,
//!   a generated map). The target must be absent or a regular file, and not one of a run or
//!   sweep folder's own files ([`RUN_OWN_FILES`]): those are the run's to write.
//! - [`write_atomic`]: a file of a run or sweep folder, written by the run itself.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::experiment::{COMPARE_TABLE, files, sweep_files};
use crate::{Error, Result};

/// The files a run, sweep or comparison folder holds and writes itself. A user-named output of
/// one of these names, in a folder that holds any of them, is refused: `rlnn export --onnx
/// R/model.safetensors` would replace the trained model with ONNX bytes.
pub const RUN_OWN_FILES: &[&str] = &[
    files::CONFIG,
    files::METRICS,
    files::ROBOTS,
    files::TIMING,
    files::TRAJECTORIES,
    files::MODEL,
    files::CHECKPOINT,
    files::SUMMARY,
    files::PINS,
    sweep_files::TABLE,
    sweep_files::TRIAL,
    sweep_files::OUTCOME,
    COMPARE_TABLE,
];

/// Write `bytes` to the user-named `path`, whole or not at all, after [`check_output`].
pub fn write_output(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut file = PendingFile::create(path)?;
    file.write_all(bytes).map_err(|e| Error::io(path, e))?;
    file.commit()
}

/// Write `bytes` to `path`, a file of a run or sweep folder, so that a crash at any moment
/// leaves either the old file or the new one: temp file in the same folder, fsync, rename,
/// fsync the folder. `path` must be absent or a regular file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut file = PendingFile::beside(path)?;
    file.write_all(bytes).map_err(|e| Error::io(path, e))?;
    file.commit()
}

/// Refuse `path` as a user-named output unless it is absent or a regular file (after
/// symlinks), and not one of a run or sweep folder's own files ([`RUN_OWN_FILES`]). Nothing
/// is created.
pub fn check_output(path: &Path) -> Result<()> {
    check_regular(path)?;
    let name = file_name(path)?;
    if RUN_OWN_FILES.contains(&name.as_str()) {
        let dir = folder(path);
        if let Some(held) = RUN_OWN_FILES.iter().find(|f| dir.join(f).exists()) {
            return Err(refusal(
                path,
                &format!(
                    "{name} is a run's own file, and {} holds a run's or sweep's files ({held}); write the output elsewhere",
                    dir.display()
                ),
            ));
        }
    }
    Ok(())
}

/// A file on its way to `target`: written to a temp file beside it (`.NAME.tmp-PID-N`), moved
/// over the target by [`PendingFile::commit`]. Dropped uncommitted (an error, a stop), it
/// removes the temp file and leaves the target as it was.
#[derive(Debug)]
pub struct PendingFile {
    target: PathBuf,
    temp: PathBuf,
    file: Option<File>,
    committed: bool,
}

impl PendingFile {
    /// A pending file for the user-named `target`, after [`check_output`].
    pub fn create(target: &Path) -> Result<PendingFile> {
        check_output(target)?;
        PendingFile::open_temp(target)
    }

    /// A pending file for `target`, a file of a run or sweep folder (absent or regular).
    pub fn beside(target: &Path) -> Result<PendingFile> {
        check_regular(target)?;
        PendingFile::open_temp(target)
    }

    fn open_temp(target: &Path) -> Result<PendingFile> {
        // Unique per process and call, so two writers of one target never share a temp file.
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let name = file_name(target)?;
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let temp = folder(target).join(format!(".{name}.tmp-{}-{n}", std::process::id()));
        // `create_new`: never through a symlink or over a file someone else put there.
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
            .map_err(|e| Error::io(target, e))?;
        Ok(PendingFile {
            target: target.to_path_buf(),
            temp,
            file: Some(file),
            committed: false,
        })
    }

    /// The temp file, for a writer of its own (ffmpeg) to write to.
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// The file's target.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Close this handle, for a writer of its own to write the temp file by its path;
    /// [`PendingFile::commit`] reopens it to sync it.
    pub fn release(&mut self) {
        self.file = None;
    }

    /// Bytes in the temp file so far.
    pub fn len(&self) -> Result<u64> {
        std::fs::metadata(&self.temp)
            .map(|m| m.len())
            .map_err(|e| Error::io(&self.target, e))
    }

    /// Whether the temp file is still empty.
    pub fn is_empty(&self) -> Result<bool> {
        self.len().map(|n| n == 0)
    }

    /// Sync the temp file, rename it over the target and sync the folder.
    pub fn commit(mut self) -> Result<()> {
        let target = self.target.clone();
        let io = |e| Error::io(&target, e);
        let file = match self.file.take() {
            Some(file) => file,
            None => File::open(&self.temp).map_err(io)?,
        };
        file.sync_all().map_err(io)?;
        drop(file);
        // Checked again: the target may have become a folder or a pipe while this was written.
        check_regular(&self.target)?;
        std::fs::rename(&self.temp, &self.target).map_err(io)?;
        self.committed = true;
        if let Ok(dir) = File::open(folder(&self.target)) {
            let _ = dir.sync_all();
        }
        Ok(())
    }
}

impl Write for PendingFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.file.as_mut() {
            Some(file) => file.write(buf),
            None => Err(std::io::Error::other(
                "the temp file was handed to a writer",
            )),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().map_or(Ok(()), Write::flush)
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if !self.committed {
            self.file = None;
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

fn refusal(path: &Path, message: &str) -> Error {
    Error::InvalidArgument(format!(
        "{}: {message}",
        crate::one_line(&path.display().to_string())
    ))
}

/// Absent (a dangling symlink counts as absent: the rename replaces the link) or, after
/// symlinks, a regular file; a folder, FIFO or device is refused before anything is created.
fn check_regular(path: &Path) -> Result<()> {
    match std::fs::metadata(path) {
        Ok(meta) if meta.is_file() => Ok(()),
        // An I/O error, as the same refusal of an input is (`input::read_text`).
        Ok(_) => Err(Error::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a regular file (a folder, device or pipe); an output replaces only a regular file",
            ),
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(path, e)),
    }
}

fn file_name(path: &Path) -> Result<String> {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| refusal(path, "names no file to write"))
}

fn folder(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("rlnn-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_dropped_pending_file_leaves_the_old_target_and_no_temp_file() {
        let dir = scratch("dropped");
        let target = dir.join("a.gif");
        std::fs::write(&target, b"old").unwrap();
        let mut pending = PendingFile::create(&target).unwrap();
        pending.write_all(b"half of the new").unwrap();
        assert!(pending.temp_path().exists());
        drop(pending);
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert_eq!(entries(&dir), ["a.gif"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_committed_output_replaces_the_target_whole() {
        let dir = scratch("committed");
        let target = dir.join("m.onnx");
        std::fs::write(&target, b"old").unwrap();
        write_output(&target, b"new bytes").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new bytes");
        assert_eq!(entries(&dir), ["m.onnx"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_run_file_name_is_refused_only_in_a_folder_holding_a_run() {
        let dir = scratch("own");
        let fresh = dir.join("config.toml");
        // No run here: a map may be called config.toml.
        write_output(&fresh, b"a").unwrap();
        // Now the folder holds one of a run's files, so a second one is refused.
        let e = write_output(&dir.join("model.safetensors"), b"b").unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("model.safetensors is a run's own file") && e.contains("config.toml"),
            "{e}"
        );
        assert!(!dir.join("model.safetensors").exists());
        // The run's own writer may.
        write_atomic(&dir.join("model.safetensors"), b"b").unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_folder_is_refused_as_a_target_by_both_writers() {
        let dir = scratch("folder");
        let sub = dir.join("sub");
        std::fs::create_dir(&sub).unwrap();
        for e in [write_output(&sub, b"x"), write_atomic(&sub, b"x")] {
            let e = e.unwrap_err().to_string();
            assert!(e.contains("sub: not a regular file"), "{e}");
        }
        assert!(sub.is_dir());
        assert_eq!(entries(&dir), ["sub"]);
        let e = write_output(Path::new("/"), b"x").unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
