//! Reading the files rlnn is given, with limits: a map or config path that names `/dev/zero`, a
//! pipe, a folder or a huge file ends in an error naming it, not in a read that fills memory or
//! waits forever for a writer.

use std::io::Read;
use std::path::Path;

use crate::{Error, Result};

/// The largest map or config file read: 16 MiB. A generated map of 1,000 obstacles (the
/// generator's cap) is about 200 kB, so no real file comes near it.
pub const MAX_TEXT_FILE: u64 = 16 << 20;

/// The text of a map, config or sweep-spec file: a regular file of at most [`MAX_TEXT_FILE`]
/// bytes. Anything else (a FIFO, whose open blocks until a writer comes, a device such as
/// `/dev/zero`, a folder, or a larger file) is an error naming the path.
pub fn read_text(path: &Path) -> Result<String> {
    // Checked before opening: opening a FIFO for reading waits for a writer, possibly forever.
    refuse_irregular(path)?;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::new();
    file.take(MAX_TEXT_FILE + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > MAX_TEXT_FILE {
        return Err(Error::Parse {
            source_name: path.display().to_string(),
            message: format!(
                "larger than {} MiB: not a map or config file",
                MAX_TEXT_FILE >> 20
            ),
        });
    }
    String::from_utf8(bytes).map_err(|_| Error::Parse {
        source_name: path.display().to_string(),
        message: "not UTF-8 text: not a map or config file".to_string(),
    })
}

/// A TOML syntax or type error as a one-line [`Error::Parse`] naming `source_name`: the toml
/// crate's message spans several lines (a source excerpt with a caret).
pub(crate) fn toml_error(error: &toml::de::Error, source_name: &str) -> Error {
    Error::Parse {
        source_name: source_name.to_string(),
        message: error
            .to_string()
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('|'))
            .collect::<Vec<_>>()
            .join(" ")
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" "),
    }
}

/// The bytes of a file rlnn wrote (a checkpoint, a model): a regular file, since a device such
/// as `/dev/zero` would be read without end.
pub fn read_binary(path: &Path) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(Error::bad_file(path, NOT_REGULAR));
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

const NOT_REGULAR: &str = "not a regular file (a folder, device or pipe)";

/// An [`Error::Io`] (a folder given as a config was one before this check) unless `path`, after
/// symlinks, is a regular file.
pub(crate) fn refuse_irregular(path: &Path) -> Result<()> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_file() {
        Ok(())
    } else {
        let kind = std::io::ErrorKind::InvalidInput;
        Err(Error::io(path, std::io::Error::new(kind, NOT_REGULAR)))
    }
}

/// A value of `T` from a JSON value (a config dict from Python, a sweep trial), or the error as
/// one line naming the dotted key it is at (`rlnn.gamma: invalid type: ...`), as TOML errors name
/// their line.
pub fn from_json<T: serde::de::DeserializeOwned>(
    value: serde_json::Value,
) -> std::result::Result<T, String> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        match path.as_str() {
            "" | "." => e.into_inner().to_string(),
            _ => format!("{path}: {}", e.into_inner()),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endless_and_empty_inputs() {
        let zero = Path::new("/dev/zero");
        if zero.exists() {
            for e in [read_text(zero), read_binary(zero).map(|_| String::new())] {
                let e = e.unwrap_err().to_string();
                assert!(
                    e.contains("/dev/zero") && e.contains("not a regular file"),
                    "{e}"
                );
            }
        }
        if Path::new("/dev/null").exists() {
            let e = read_text(Path::new("/dev/null")).unwrap_err().to_string();
            assert!(e.contains("not a regular file"), "{e}");
        }
        let e = read_text(Path::new("/")).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }

    #[test]
    fn a_file_over_the_limit_is_refused_naming_it() {
        let path = std::env::temp_dir().join(format!("rlnn-big-{}.toml", std::process::id()));
        std::fs::write(&path, vec![b'#'; MAX_TEXT_FILE as usize + 1]).unwrap();
        let e = read_text(&path).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(
            e.contains("rlnn-big-") && e.contains("larger than 16 MiB"),
            "{e}"
        );
    }
}
