//! The one mapping from the core's [`rlnn_core::Error`] to Python exceptions, and the guard that
//! turns a Rust panic into an exception instead of an abort.
//!
//! Every exception derives from `rlnn.RlnnError`; those for bad values also derive from
//! `ValueError`, those for files from `OSError` (`FileNotFoundError` for a missing file), so
//! callers can catch either the package's class or the builtin one.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::exceptions::{
    PyException, PyFileNotFoundError, PyKeyboardInterrupt, PyOSError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use rlnn_core::Error;

/// The package's exception classes, created once per interpreter.
pub struct ExceptionTypes {
    /// `RlnnError(Exception)`: the base of every error rlnn raises.
    pub rlnn: Py<PyType>,
    /// `ParseError(RlnnError, ValueError)`: a map or config that is not valid TOML, or a TOML
    /// file or dict that does not match the schema (an unknown key, a wrong type).
    pub parse: Py<PyType>,
    /// `MapError(RlnnError, ValueError)`: an impossible map, or an unknown built-in name.
    pub map: Py<PyType>,
    /// `ConfigError(RlnnError, ValueError)`: a config value out of its range, or a bad sweep spec.
    pub config: Py<PyType>,
    /// `ArgumentError(RlnnError, ValueError)`: a bad argument at run time (an action index, an
    /// array's dtype or shape, an output folder that already holds a run).
    pub argument: Py<PyType>,
    /// `FileFormatError(RlnnError, ValueError)`: a model, checkpoint or run folder that is
    /// unreadable, corrupted or does not fit.
    pub file_format: Py<PyType>,
    /// `FileError(RlnnError, OSError)`: a file that could not be read or written.
    pub file: Py<PyType>,
    /// `MissingFileError(FileError, FileNotFoundError)`: a file or folder that does not exist.
    pub missing_file: Py<PyType>,
    /// `DivergedError(RlnnError)`: training produced non-finite weights or Q-values.
    pub diverged: Py<PyType>,
}

static TYPES: PyOnceLock<ExceptionTypes> = PyOnceLock::new();

/// Docstrings of the classes, also what `help(rlnn.ConfigError)` shows.
const DOCS: &[(&str, &str)] = &[
    ("RlnnError", "Base class of every error raised by rlnn."),
    (
        "ParseError",
        "A map or config is not valid TOML, or a file or dict does not match the schema (unknown key, wrong type).",
    ),
    (
        "MapError",
        "A map describes an impossible world, or names no built-in map.",
    ),
    (
        "ConfigError",
        "A configuration value is out of its valid range, or a sweep spec is invalid; the message names the key.",
    ),
    (
        "ArgumentError",
        "An argument is invalid: an action index out of range, an array of the wrong dtype, shape or layout, an output folder that already holds a run.",
    ),
    (
        "FileFormatError",
        "A model, checkpoint or run folder is unreadable, corrupted, or does not fit.",
    ),
    (
        "FileError",
        "A file or folder could not be read or written.",
    ),
    ("MissingFileError", "A file or folder does not exist."),
    (
        "DivergedError",
        "Training produced non-finite weights or Q-values.",
    ),
];

fn new_class<'py>(
    py: Python<'py>,
    name: &str,
    bases: &[Bound<'py, PyType>],
) -> PyResult<Py<PyType>> {
    let namespace = PyDict::new(py);
    namespace.set_item("__module__", "rlnn")?;
    let doc = DOCS
        .iter()
        .find(|(n, _)| *n == name)
        .map_or("", |(_, d)| *d);
    namespace.set_item("__doc__", doc)?;
    let bases = PyTuple::new(py, bases)?;
    let class = py.get_type::<PyType>().call1((name, bases, namespace))?;
    Ok(class.cast_into::<PyType>()?.unbind())
}

fn create(py: Python<'_>) -> PyResult<ExceptionTypes> {
    let value_error = py.get_type::<PyValueError>();
    let rlnn = new_class(py, "RlnnError", &[py.get_type::<PyException>()])?;
    let base = rlnn.bind(py).clone();
    let value = |name: &str| new_class(py, name, &[base.clone(), value_error.clone()]);
    let file = new_class(py, "FileError", &[base.clone(), py.get_type::<PyOSError>()])?;
    let missing_file = new_class(
        py,
        "MissingFileError",
        &[file.bind(py).clone(), py.get_type::<PyFileNotFoundError>()],
    )?;
    Ok(ExceptionTypes {
        parse: value("ParseError")?,
        map: value("MapError")?,
        config: value("ConfigError")?,
        argument: value("ArgumentError")?,
        file_format: value("FileFormatError")?,
        diverged: new_class(py, "DivergedError", std::slice::from_ref(&base))?,
        file,
        missing_file,
        rlnn,
    })
}

/// The exception classes (created on first use).
pub fn types(py: Python<'_>) -> PyResult<&ExceptionTypes> {
    TYPES.get_or_try_init(py, || create(py))
}

/// Add every exception class to the module `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let t = types(py)?;
    for (name, class) in [
        ("RlnnError", &t.rlnn),
        ("ParseError", &t.parse),
        ("MapError", &t.map),
        ("ConfigError", &t.config),
        ("ArgumentError", &t.argument),
        ("FileFormatError", &t.file_format),
        ("FileError", &t.file),
        ("MissingFileError", &t.missing_file),
        ("DivergedError", &t.diverged),
    ] {
        m.add(name, class.clone_ref(py))?;
    }
    Ok(())
}

/// A core error on its way to Python: `?` on a core result inside a binding converts through
/// this (`.map_err(CoreError)?`, or [`CoreResultExt::or_raise`]).
pub struct CoreError(pub Error);

impl From<Error> for CoreError {
    fn from(e: Error) -> Self {
        CoreError(e)
    }
}

/// The one mapping: each variant of the core's error to its Python class, the core's message
/// (which names the file, key or value at fault) as the exception's message.
impl From<CoreError> for PyErr {
    fn from(CoreError(error): CoreError) -> PyErr {
        Python::attach(|py| {
            let types = match types(py) {
                Ok(t) => t,
                Err(e) => return e,
            };
            let message = one_line(&error.to_string());
            let class = match &error {
                Error::Parse { .. } => &types.parse,
                Error::InvalidMap { .. } | Error::UnknownMap { .. } => &types.map,
                Error::InvalidConfig { .. } | Error::InvalidSweep { .. } => &types.config,
                Error::InvalidArgument(_) => &types.argument,
                Error::BadFile { .. } => &types.file_format,
                Error::Diverged { .. } => &types.diverged,
                Error::Interrupted { .. } => return PyKeyboardInterrupt::new_err(message),
                Error::Io { path, source } => {
                    // OSError's (errno, strerror, filename) form, so `e.errno` and `e.filename`
                    // are set like those of the builtin's, and str(e) names the file.
                    let class = if source.kind() == std::io::ErrorKind::NotFound {
                        &types.missing_file
                    } else {
                        &types.file
                    };
                    let errno = source.raw_os_error().unwrap_or(
                        if source.kind() == std::io::ErrorKind::NotFound {
                            2
                        } else {
                            0
                        },
                    );
                    let text = source.to_string();
                    let strerror = match text.rfind(" (os error ") {
                        Some(i) => text[..i].to_string(),
                        None => text,
                    };
                    return PyErr::from_type(
                        class.bind(py).clone(),
                        (errno, strerror, path.display().to_string()),
                    );
                }
            };
            PyErr::from_type(class.bind(py).clone(), message)
        })
    }
}

pub use rlnn_core::one_line;

/// `?`-friendly conversion of a core result.
pub trait CoreResultExt<T> {
    /// The value, or the mapped Python exception.
    fn or_raise(self) -> PyResult<T>;
}

impl<T> CoreResultExt<T> for rlnn_core::Result<T> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(|e| CoreError(e).into())
    }
}

/// An `ArgumentError` with `message` (for checks the bindings make themselves: dtypes, shapes).
pub fn argument_error(message: impl Into<String>) -> PyErr {
    CoreError(Error::InvalidArgument(message.into())).into()
}

/// Run `f`, turning a panic into an `RlnnError` that says it is a bug, so that no input can take
/// the interpreter down. Core calls go through this (or [`detach_guarded`]).
pub fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| Err(panic_error(payload)))
}

/// Run `f` with the GIL released (long work: training, vectorised stepping), guarding against
/// panics as [`guarded`] does. `f` must not touch Python objects; a callback that needs Python
/// re-attaches with `Python::attach`.
pub fn detach_guarded<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(panic_error)
}

fn panic_error(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string());
    Python::attach(|py| match types(py) {
        Ok(t) => PyErr::from_type(
            t.rlnn.bind(py).clone(),
            format!("internal error in rlnn (a bug; please report it): {what}"),
        ),
        Err(e) => e,
    })
}
