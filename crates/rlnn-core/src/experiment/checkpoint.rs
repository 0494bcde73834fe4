//! Checkpoints: the whole trainer state in one file, written atomically, read back exactly.
//!
//! File layout: the 8-byte magic `RLNNCKPT`, a little-endian `u32` format version, a `u64`
//! payload length, a `u64` checksum of the payload ([`payload_checksum`]), then the payload: the
//! resolved config as TOML text and the [`TrainerState`], encoded with postcard (binary serde:
//! floats are stored as their exact bits, so a resumed run continues bit-identically).
//!
//! Version 3 stores each learner's settings as TOML text (`toml_text`), so that a settings key
//! added later no longer changes the binary layout. Versions 1 and 2 stored them field by
//! field; their learners lack this build's keys, and they are refused with a message saying so.
//! Version 4 appends the moving obstacles' state ([`TrainerState::movers`]), the payload's last
//! field: a version-3 payload reads as a version-4 one whose movers are `None` (postcard's one
//! zero byte), so version-3 checkpoints still resume. Version 5 appends several robots' state
//! ([`TrainerState::robots`]) after it, read from older payloads as `None` in the same way.
//! Version 6 keeps each mover's leg instead of its step-by-step position (movers move in legs
//! since): a version-4 or 5 checkpoint of a map with movers is refused with a message saying so,
//! and one of a static map reads as before. Version 7 appends a goal task's state
//! ([`TrainerState::task`]); a wander run, which has none, is still written as version 6 (its
//! payload without that field's `None` byte), so its checkpoint is the bytes it always was.
//! Version 8 appends the episodes of a goal run's recorded trajectories
//! ([`GoalRunState::trajectory_goals`](super::runner::GoalRunState::trajectory_goals)), the
//! task state's last field: a version-7 payload reads with none (its empty list is one zero
//! byte). Version 9 appends each robot's episode columns of a goal run of several robots
//! ([`GoalRunState::robot_metrics`](super::runner::GoalRunState::robot_metrics)) after it; a
//! checkpoint with none (one robot) is still written as version 8, the bytes it always was.
//! Version 10 appends the tiers curriculum's state
//! ([`GoalRunState::curriculum`](super::runner::GoalRunState::curriculum)) after that; a goal
//! run without a curriculum is still written as version 9 or 8, without that field's `None`
//! byte.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::config::{ExperimentConfig, ValidConfig};
use super::runner::TrainerState;
use crate::hash::fnv1a_words;
pub use crate::output::write_atomic;
use crate::{Error, Result};

const MAGIC: &[u8; 8] = b"RLNNCKPT";
const VERSION: u32 = 10;
/// The version a checkpoint without a goal task is written as: the last before tasks.
const WANDER_VERSION: u32 = 6;
/// The version a goal run's checkpoint without a curriculum is written as: the last before
/// curricula.
const NO_CURRICULUM_VERSION: u32 = 9;
/// The version a goal run's checkpoint without a curriculum or per-robot episode columns is
/// written as: the last before them.
const ONE_GOAL_VERSION: u32 = 8;
const HEADER_LEN: usize = 8 + 4 + 8 + 8;

#[derive(Deserialize)]
struct Payload {
    config_toml: String,
    state: TrainerState,
}

/// [`Payload`] borrowing the state, so saving does not copy the replay buffer.
#[derive(Serialize)]
struct PayloadRef<'a> {
    config_toml: String,
    state: &'a TrainerState,
}

/// The checksum a checkpoint of version 2 or later's header holds for its payload: FNV-1a 64's steps over
/// the payload as little-endian `u64` words (the last one zero-padded), then over its length.
/// Not byte-wise FNV-1a as in version 1: a paper run writes ten checkpoints of 8 MB, and the
/// byte loop was a visible share of the run (docs/BENCHMARKS.md).
pub fn payload_checksum(bytes: &[u8]) -> u64 {
    fnv1a_words(bytes)
}

/// Save the trainer's config and state to `path`, atomically.
pub fn save_checkpoint(path: &Path, config: &ExperimentConfig, state: &TrainerState) -> Result<()> {
    write_atomic(path, &checkpoint_bytes(path, config, state)?)
}

/// The bytes of a checkpoint of `config` and `state` (`path` names the file in errors).
pub(super) fn checkpoint_bytes(
    path: &Path,
    config: &ExperimentConfig,
    state: &TrainerState,
) -> Result<Vec<u8>> {
    let payload = PayloadRef {
        config_toml: config.to_toml_string(),
        state,
    };
    // Encoded straight after a zeroed header, which is filled in after, into a buffer sized
    // exactly first: one file-sized buffer, not a doubling one and then a copy of it (each
    // fresh page costs a fault, and the payload is 8 MB in a paper run).
    let encode_error =
        |e: postcard::Error| Error::bad_file(path, format!("cannot encode checkpoint: {e}"));
    let size = postcard::experimental::serialized_size(&payload).map_err(encode_error)?;
    let mut bytes = Vec::with_capacity(HEADER_LEN + size);
    bytes.resize(HEADER_LEN, 0);
    let mut bytes = postcard::to_extend(&payload, bytes).map_err(encode_error)?;
    let version = match &state.task {
        None => {
            // The payload's last byte is the task's `None`, which version 6 has not.
            bytes.pop();
            WANDER_VERSION
        }
        Some(task) if task.curriculum.is_none() && task.robot_metrics.is_empty() => {
            // The payload's last two bytes are the empty list's length and the curriculum's
            // `None`, which version 8 has not.
            bytes.truncate(bytes.len() - 2);
            ONE_GOAL_VERSION
        }
        Some(task) if task.curriculum.is_none() => {
            // The payload's last byte is the curriculum's `None`, which version 9 has not.
            bytes.pop();
            NO_CURRICULUM_VERSION
        }
        Some(_) => VERSION,
    };
    let (header, body) = bytes.split_at_mut(HEADER_LEN);
    header[..8].copy_from_slice(MAGIC);
    header[8..12].copy_from_slice(&version.to_le_bytes());
    header[12..20].copy_from_slice(&(body.len() as u64).to_le_bytes());
    header[20..28].copy_from_slice(&payload_checksum(body).to_le_bytes());
    Ok(bytes)
}

/// Read a checkpoint: its config and trainer state. Every kind of damage is an error naming
/// the file; nothing is half-loaded.
pub fn load_checkpoint(path: &Path) -> Result<(ValidConfig, TrainerState)> {
    let bytes = crate::input::read_binary(path)?;
    let bad = |m: &str| Error::bad_file(path, m.to_string());
    if bytes.len() < HEADER_LEN || &bytes[..8] != MAGIC {
        return Err(bad("not an rlnn checkpoint (bad magic bytes)"));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    match version {
        3..=VERSION => {}
        1 | 2 => {
            return Err(Error::bad_file(
                path,
                format!(
                    "checkpoint format version {version} was written by an older rlnn, whose learner \
                     settings this build cannot read (it reads version {VERSION}); its metrics and \
                     model files are still usable, but the run cannot be resumed: train it again"
                ),
            ));
        }
        _ => {
            return Err(Error::bad_file(
                path,
                format!("checkpoint format version {version}, this build reads version {VERSION}"),
            ));
        }
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let sum = u64::from_le_bytes(bytes[20..28].try_into().expect("8 bytes"));
    let body = &bytes[HEADER_LEN..];
    if (body.len() as u64) < len {
        return Err(Error::bad_file(
            path,
            format!(
                "truncated checkpoint: {} of {len} payload bytes",
                body.len()
            ),
        ));
    }
    if body.len() as u64 > len {
        return Err(Error::bad_file(
            path,
            format!(
                "{} bytes after the checkpoint's end (its payload is {len} bytes): something \
                 was appended to it",
                body.len() as u64 - len
            ),
        ));
    }
    if payload_checksum(body) != sum {
        return Err(bad("corrupted checkpoint: checksum mismatch"));
    }
    if (4..6).contains(&version) {
        refuse_old_movers(path, version, body)?;
    }
    // Each field appended since (one `Option` each) reads as `None`: postcard's zero byte.
    let upgraded;
    let body = if version < VERSION {
        upgraded = [body, &vec![0u8; (VERSION - version) as usize]].concat();
        &upgraded[..]
    } else {
        body
    };
    let payload: Payload = postcard::from_bytes(body)
        .map_err(|e| Error::bad_file(path, format!("undecodable checkpoint: {e}")))?;
    let config = ExperimentConfig::from_toml_str(
        &payload.config_toml,
        &format!("{} (embedded config)", path.display()),
    )?;
    Ok((config, payload.state))
}

/// Refuse a checkpoint of format 4 or 5 (`body`, its checksum checked) whose map has movers:
/// those formats hold each mover's position and velocity of a step-by-step motion, which this
/// build no longer has.
fn refuse_old_movers(path: &Path, version: u32, body: &[u8]) -> Result<()> {
    let Ok((config_toml, _)) = postcard::take_from_bytes::<String>(body) else {
        return Ok(()); // the full decode says what is wrong
    };
    let Ok(config) = ExperimentConfig::from_toml_str(&config_toml, "embedded config") else {
        return Ok(());
    };
    let has_movers = config
        .load_map()
        .is_ok_and(|map| map.obstacles.iter().any(|o| o.motion().is_some()));
    if has_movers {
        return Err(Error::bad_file(
            path,
            format!(
                "checkpoint format version {version} holds moving obstacles as an older rlnn moved \
                 them, step by step; this build works their motion out in legs (format {VERSION}) \
                 and cannot continue them: its metrics and model files are still usable, but the \
                 run cannot be resumed: train it again"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Trainer;

    fn trained() -> (ValidConfig, TrainerState) {
        let config = ValidConfig::new(ExperimentConfig {
            epochs: 1,
            steps_per_epoch: 50,
            ..ExperimentConfig::default()
        })
        .unwrap();
        let map = config.load_map().unwrap();
        let mut trainer = Trainer::new(&config, &map).unwrap();
        trainer.run_epoch().unwrap();
        (config, trainer.snapshot().clone())
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("rlnn-checkpoint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// A goal run's checkpoint of format 7 (before its trajectories' episodes) resumes, with
    /// no episodes for the trajectories it holds.
    #[test]
    fn a_goal_checkpoint_of_format_7_reads_with_no_trajectory_episodes() {
        let mut experiment = ExperimentConfig {
            epochs: 1,
            steps_per_epoch: 50,
            ..ExperimentConfig::default()
        };
        experiment.task.kind = crate::task::TaskKind::Goal;
        experiment.task.goal.sample = true;
        experiment.rlnn.network.inputs = 11;
        let config = ValidConfig::new(experiment).unwrap();
        let map = config.load_map().unwrap();
        let mut trainer = Trainer::new(&config, &map).unwrap();
        trainer.run_epoch().unwrap();
        let mut state = trainer.snapshot().clone();
        assert!(!state.trajectories.is_empty());
        assert_eq!(
            state.task.as_ref().unwrap().trajectory_goals.len(),
            state.trajectories.len()
        );
        // Format 7's payload: this one's without the (empty) episode list, its last byte.
        state.task.as_mut().unwrap().trajectory_goals.clear();
        let path = scratch("v7.bin");
        let mut bytes = checkpoint_bytes(&path, &config, &state).unwrap();
        assert_eq!(bytes.pop(), Some(0));
        let body_len = (bytes.len() - HEADER_LEN) as u64;
        let sum = payload_checksum(&bytes[HEADER_LEN..]);
        bytes[8..12].copy_from_slice(&7u32.to_le_bytes());
        bytes[12..20].copy_from_slice(&body_len.to_le_bytes());
        bytes[20..28].copy_from_slice(&sum.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let (_, read) = load_checkpoint(&path).unwrap();
        assert_eq!(read.trajectories, state.trajectories);
        assert!(read.task.unwrap().trajectory_goals.is_empty());
    }

    #[test]
    fn checkpoints_of_older_formats_are_refused_with_a_reason() {
        let (config, state) = trained();
        let path = scratch("v2.bin");
        save_checkpoint(&path, &config, &state).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes[8..12], WANDER_VERSION.to_le_bytes());
        for old in [1u32, 2] {
            bytes[8..12].copy_from_slice(&old.to_le_bytes());
            std::fs::write(&path, &bytes).unwrap();
            let message = load_checkpoint(&path).unwrap_err().to_string();
            assert!(
                message.contains(&format!("version {old} was written by an older rlnn"))
                    && message.contains("train it again"),
                "{message}"
            );
        }
    }

    #[test]
    fn a_checkpoint_with_bytes_appended_is_refused_as_such_not_as_truncated() {
        let (config, state) = trained();
        let path = scratch("appended.bin");
        save_checkpoint(&path, &config, &state).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        let whole = bytes.len();
        bytes.extend_from_within(HEADER_LEN..);
        std::fs::write(&path, &bytes).unwrap();
        let message = load_checkpoint(&path).unwrap_err().to_string();
        assert!(
            message.contains(&format!(
                "{} bytes after the checkpoint's end",
                whole - HEADER_LEN
            )) && message.contains("appended")
                && !message.contains("truncated"),
            "{message}"
        );
        bytes.truncate(whole - 1);
        std::fs::write(&path, &bytes).unwrap();
        let message = load_checkpoint(&path).unwrap_err().to_string();
        assert!(message.contains("truncated checkpoint"), "{message}");
    }

    #[test]
    fn a_saved_checkpoint_loads_back_to_the_same_state() {
        let (config, state) = trained();
        let path = scratch("v3.bin");
        save_checkpoint(&path, &config, &state).unwrap();
        let (loaded_config, loaded) = load_checkpoint(&path).unwrap();
        assert_eq!(loaded_config, config);
        assert_eq!(
            postcard::to_stdvec(&loaded).unwrap(),
            postcard::to_stdvec(&state).unwrap()
        );
    }
}
