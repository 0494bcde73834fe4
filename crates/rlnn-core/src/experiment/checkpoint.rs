//! Checkpoints: the whole trainer state in one file, written atomically, read back exactly.
//!
//! File layout: the 8-byte magic `RLNNCKPT`, a little-endian `u32` format version, a `u64`
//! payload length, a `u64` FNV-1a checksum of the payload, then the payload: the resolved config
//! as TOML text and the [`TrainerState`], encoded with postcard (binary serde: floats are stored
//! as their exact bits, so a resumed run continues bit-identically).

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::config::ExperimentConfig;
use super::runner::TrainerState;
use crate::{Error, Result};

const MAGIC: &[u8; 8] = b"RLNNCKPT";
const VERSION: u32 = 1;
const HEADER_LEN: usize = 8 + 4 + 8 + 8;

#[derive(Serialize, Deserialize)]
struct Payload {
    config_toml: String,
    state: TrainerState,
}

/// FNV-1a 64: a cheap checksum that catches truncation and flipped bytes.
fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Write `bytes` to `path` so that a crash at any moment leaves either the old file or the new
/// one, never a torn one: temp file in the same folder, fsync, rename, fsync the folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp"));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)?;
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    result.map_err(|e: std::io::Error| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// Save the trainer's config and state to `path`, atomically.
pub fn save_checkpoint(path: &Path, config: &ExperimentConfig, state: &TrainerState) -> Result<()> {
    let payload = Payload {
        config_toml: config.to_toml_string(),
        state: state.clone(),
    };
    let body = postcard::to_stdvec(&payload)
        .map_err(|e| Error::bad_file(path, format!("cannot encode checkpoint: {e}")))?;
    let mut bytes = Vec::with_capacity(HEADER_LEN + body.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&(body.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&checksum(&body).to_le_bytes());
    bytes.extend_from_slice(&body);
    write_atomic(path, &bytes)
}

/// Read a checkpoint: its config and trainer state. Every kind of damage is an error naming
/// the file; nothing is half-loaded.
pub fn load_checkpoint(path: &Path) -> Result<(ExperimentConfig, TrainerState)> {
    let bytes = crate::input::read_binary(path)?;
    let bad = |m: &str| Error::bad_file(path, m.to_string());
    if bytes.len() < HEADER_LEN || &bytes[..8] != MAGIC {
        return Err(bad("not an rlnn checkpoint (bad magic bytes)"));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != VERSION {
        return Err(Error::bad_file(
            path,
            format!("checkpoint format version {version}, this build reads {VERSION}"),
        ));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let sum = u64::from_le_bytes(bytes[20..28].try_into().expect("8 bytes"));
    let body = &bytes[HEADER_LEN..];
    if body.len() as u64 != len {
        return Err(Error::bad_file(
            path,
            format!(
                "truncated checkpoint: {} of {len} payload bytes",
                body.len()
            ),
        ));
    }
    if checksum(body) != sum {
        return Err(bad("corrupted checkpoint: checksum mismatch"));
    }
    let payload: Payload = postcard::from_bytes(body)
        .map_err(|e| Error::bad_file(path, format!("undecodable checkpoint: {e}")))?;
    let config = ExperimentConfig::from_toml_str(
        &payload.config_toml,
        &format!("{} (embedded config)", path.display()),
    )?;
    Ok((config, payload.state))
}
