//! The crate's one error type: every fallible call returns [`Result`].

use std::path::PathBuf;

/// Everything that can go wrong in rlnn-core, with what the user needs to fix it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A map or config file is not valid TOML, or does not match the schema.
    #[error("{source_name}: {message}")]
    Parse {
        /// The file (or `<string>` / built-in map name) being parsed.
        source_name: String,
        /// The parser's message, with line and column where known.
        message: String,
    },
    /// A map parsed but describes an impossible world.
    #[error("{source_name}: {location}: {message}")]
    InvalidMap {
        /// The file (or built-in map name).
        source_name: String,
        /// Where in the map: `start`, `arena`, `obstacles[3] (circle)`, ...
        location: String,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A configuration value is out of its valid range.
    #[error("{}invalid config: {key}: {message}", source_prefix(.source_name))]
    InvalidConfig {
        /// The config file the value came from, when it came from one.
        source_name: Option<String>,
        /// The dotted key, e.g. `rlnn.optimizer.learning_rate`.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A sweep spec is invalid: an unknown key, an empty list, a wrong type, a bad distribution,
    /// or a trial whose config is out of range.
    #[error("{source_name}: invalid sweep spec: {key}: {message}")]
    InvalidSweep {
        /// The spec file, or `sweep spec` for data given from Python.
        source_name: String,
        /// The spec's key at fault: `params.rlnn.optimizer.learning_rate`, `seeds`, ...
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// An argument given at run time is invalid (an action index, an array shape, ...).
    #[error("{0}")]
    InvalidArgument(String),
    /// No built-in map has this name.
    #[error(
        "unknown map `{name}` (built-in maps: {known}); give a built-in name, a path to a .toml file or a map_server .yaml"
    )]
    UnknownMap {
        /// The name asked for.
        name: String,
        /// The built-in names, comma-separated.
        known: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A model, checkpoint or run folder is unreadable, corrupted, or does not fit.
    #[error("{}: {message}", path.display())]
    BadFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Training produced non-finite weights or Q-values.
    #[error("training diverged at epoch {epoch}: {message}")]
    Diverged {
        /// The 1-based epoch in which it happened.
        epoch: usize,
        /// What became non-finite and the likely cause.
        message: String,
    },
    /// The caller asked the run to stop (Ctrl-C, a progress callback); the last checkpoint stands.
    #[error("interrupted after epoch {epoch}")]
    Interrupted {
        /// The last completed epoch.
        epoch: usize,
    },
}

/// The one shape of a `validate` check: an [`Error::InvalidConfig`] for `key` if `bad`, its
/// `message` built only then.
pub(crate) fn refuse_if<M: Into<String>>(
    bad: bool,
    key: impl Into<String>,
    message: impl FnOnce() -> M,
) -> Result<()> {
    if bad {
        return Err(Error::config(key, message()));
    }
    Ok(())
}

impl Error {
    /// An [`Error::InvalidConfig`] for `key`.
    pub fn config(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidConfig {
            source_name: None,
            key: key.into(),
            message: message.into(),
        }
    }

    /// The same error, naming `source_name` as the config file it came from (config errors
    /// only; others already name their file).
    pub fn in_source(self, source_name: &str) -> Self {
        match self {
            Error::InvalidConfig { key, message, .. } => Error::InvalidConfig {
                source_name: Some(source_name.to_string()),
                key,
                message,
            },
            other => other,
        }
    }

    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// An [`Error::BadFile`] for `path`.
    pub fn bad_file(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::BadFile {
            path: path.into(),
            message: message.into(),
        }
    }
}

fn source_prefix(source_name: &Option<String>) -> String {
    source_name
        .as_ref()
        .map_or_else(String::new, |s| format!("{s}: "))
}

/// What is wrong with one part of a map, before the map's name is known: the location
/// (`start`, `obstacles[3] (circle)`, `motion.speed`, ...) and the message.
#[derive(Debug)]
pub(crate) struct MapFault {
    pub(crate) location: String,
    pub(crate) message: String,
}

impl MapFault {
    pub(crate) fn new(location: impl Into<String>, message: impl Into<String>) -> MapFault {
        MapFault {
            location: location.into(),
            message: message.into(),
        }
    }

    /// The fault as the crate's error, in the map `source_name`.
    pub(crate) fn in_map(self, source_name: &str) -> Error {
        Error::InvalidMap {
            source_name: source_name.to_string(),
            location: self.location,
            message: self.message,
        }
    }
}

/// `Result` with the crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `text` with control characters escaped (a newline as `\n`): messages echo keys, names, paths
/// and arguments the caller gave, and an error message is one line whatever they hold.
pub fn one_line(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}
