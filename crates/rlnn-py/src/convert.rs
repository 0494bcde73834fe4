//! Plain Python data (dicts, lists, numbers, strings) to and from `serde_json::Value`: the road
//! from a Python config dict to the core's serde structs, and from the core's obstacles and
//! configs back to dicts.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::errors::{CoreError, one_line};
use rlnn_core::Error;

/// A Python value as JSON. Accepts dicts with string keys, lists, tuples, numpy arrays (through
/// `tolist()`), bools, ints, floats (and anything with `__float__`, such as numpy scalars),
/// strings, `os.PathLike` and `None`; `at` is the dotted path for messages.
pub fn to_json(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(v) = obj.extract::<i64>() {
            return Ok(Value::from(v));
        }
        if let Ok(v) = obj.extract::<u64>() {
            return Ok(Value::from(v));
        }
        return Err(PyTypeError::new_err(format!(
            "{at}: integer {obj} does not fit in 64 bits"
        )));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return float(f.value(), at);
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{}: keys must be strings, got {}",
                    if at.is_empty() { "config" } else { at },
                    k.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                ))
            })?;
            let path = if at.is_empty() {
                one_line(&key)
            } else {
                format!("{at}.{}", one_line(&key))
            };
            map.insert(key, to_json(&v, &path)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            items.push(to_json(&item?, &format!("{at}[{i}]"))?);
        }
        return Ok(Value::Array(items));
    }
    if obj.hasattr("tolist")? && obj.hasattr("dtype")? {
        // numpy arrays and scalars: their Python equivalents.
        return to_json(&obj.call_method0("tolist")?, at);
    }
    if obj.hasattr("__fspath__")? {
        return Ok(Value::String(obj.call_method0("__fspath__")?.extract()?));
    }
    if obj.hasattr("__float__")? {
        return float(obj.call_method0("__float__")?.extract()?, at);
    }
    Err(PyTypeError::new_err(format!(
        "{at}: cannot use a value of type {} in a config (use dicts, lists, numbers, strings, bools)",
        obj.get_type().name()?
    )))
}

fn float(v: f64, at: &str) -> PyResult<Value> {
    serde_json::Number::from_f64(v)
        .map(Value::Number)
        .ok_or_else(|| CoreError(Error::config(at, format!("must be finite, got {v}"))).into())
}

/// JSON as plain Python data.
pub fn to_py<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64(), n.as_f64()) {
            (Some(i), _, _) => i.into_pyobject(py)?.into_any(),
            (_, Some(u), _) => u.into_pyobject(py)?.into_any(),
            (_, _, Some(f)) => PyFloat::new(py, f).into_any(),
            _ => py.None().into_bound(py),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, to_py(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

/// Any serialisable core value as plain Python data.
///
/// Through JSON text rather than `serde_json::to_value`: the text writes each `f32` in its
/// shortest form (0.95, not 0.949999988079071), which still parses back to the same `f32`.
pub fn serialize_to_py<'py, T: Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let fail = |e: serde_json::Error| CoreError(Error::InvalidArgument(e.to_string()));
    let text = serde_json::to_string(value).map_err(fail)?;
    let json: Value = serde_json::from_str(&text).map_err(fail)?;
    to_py(py, &json)
}

/// A core serde struct from a Python dict; schema errors (an unknown key, a wrong type) raise
/// `rlnn.ParseError` naming `source_name`.
pub fn from_py<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, source_name: &str) -> PyResult<T> {
    let json = to_json(obj, "")?;
    rlnn_core::input::from_json(json).map_err(|message| {
        CoreError(Error::Parse {
            source_name: source_name.to_string(),
            message,
        })
        .into()
    })
}
