//! numpy at the boundary: every array that comes in is checked for dtype, shape and layout, and
//! a mismatch raises `rlnn.ArgumentError` (a `ValueError`) naming what was expected and got.

use numpy::{
    PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray,
    PyUntypedArrayMethods, dtype,
};
use pyo3::exceptions::{PyOverflowError, PyTypeError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

use crate::errors::argument_error;
use rlnn_core::env::ActionSpace;

/// "a float64 array of shape (3, 8)", "a list", ...: what a caller passed, for messages.
pub fn describe(obj: &Bound<'_, PyAny>) -> String {
    match obj.cast::<PyUntypedArray>() {
        Ok(a) => {
            let shape: Vec<String> = a.shape().iter().map(|d| d.to_string()).collect();
            let shape = if shape.len() == 1 {
                format!("({},)", shape[0])
            } else {
                format!("({})", shape.join(", "))
            };
            let layout = if a.is_c_contiguous() {
                ""
            } else {
                "non-contiguous "
            };
            format!("a {layout}{} array of shape {shape}", a.dtype())
        }
        Err(_) => format!(
            "a {}",
            obj.get_type()
                .name()
                .map_or_else(|_| "?".to_string(), |n| n.to_string())
        ),
    }
}

fn expect<'py>(obj: &Bound<'py, PyAny>, what: &str, want: &str) -> PyErr {
    argument_error(format!("{what} must be {want}, got {}", describe(obj)))
}

/// A C-contiguous float32 array of any shape, read-only.
pub fn f32_array<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    want: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f32>> {
    let untyped = obj
        .cast::<PyUntypedArray>()
        .map_err(|_| expect(obj, what, want))?;
    if !untyped.dtype().is_equiv_to(&dtype::<f32>(obj.py())) {
        return Err(expect(obj, what, want));
    }
    if !untyped.is_c_contiguous() {
        return Err(argument_error(format!(
            "{what} must be C-contiguous, got {} (pass numpy.ascontiguousarray(...))",
            describe(obj)
        )));
    }
    let array = obj
        .cast::<PyArrayDyn<f32>>()
        .map_err(|_| expect(obj, what, want))?;
    Ok(array.readonly())
}

/// A 1-D C-contiguous array of `n` integers (int64 or int32), copied out.
fn ints(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<i64>> {
    let want = format!("an int64 or int32 array of shape ({n},)");
    let untyped = obj
        .cast::<PyUntypedArray>()
        .map_err(|_| expect(obj, what, &want))?;
    if untyped.ndim() != 1 || untyped.shape()[0] != n {
        return Err(expect(obj, what, &want));
    }
    if !untyped.is_c_contiguous() {
        return Err(argument_error(format!(
            "{what} must be C-contiguous, got {} (pass numpy.ascontiguousarray(...))",
            describe(obj)
        )));
    }
    let py = obj.py();
    let dt = untyped.dtype();
    if dt.is_equiv_to(&dtype::<i64>(py)) {
        let a = obj
            .cast::<numpy::PyArray1<i64>>()
            .map_err(|_| expect(obj, what, &want))?
            .readonly();
        Ok(a.as_slice().map_err(|_| expect(obj, what, &want))?.to_vec())
    } else if dt.is_equiv_to(&dtype::<i32>(py)) {
        let a = obj
            .cast::<numpy::PyArray1<i32>>()
            .map_err(|_| expect(obj, what, &want))?
            .readonly();
        Ok(a.as_slice()
            .map_err(|_| expect(obj, what, &want))?
            .iter()
            .map(|&v| v as i64)
            .collect())
    } else {
        Err(expect(obj, what, &want))
    }
}

/// A Python int (or numpy integer, or a 0-d integer array: anything with `__index__`) as a `T`:
/// a count, an index, a seed. A bool or a non-integer (a float, a string, a 1-element array)
/// raises `TypeError` naming `what`; an int outside `T`'s range, however large, raises what
/// `out_of_range` makes of the value's decimal text (so each caller picks the class and words:
/// `ArgumentError` for arguments, `ConfigError` for config keys). Without this, PyO3's own
/// extraction raised `OverflowError` ("can't convert negative int to unsigned"), which names
/// neither the argument nor the range and is no `ValueError`.
pub fn integer<T: TryFrom<i128>>(
    obj: &Bound<'_, PyAny>,
    what: &str,
    out_of_range: impl FnOnce(String) -> PyErr,
) -> PyResult<T> {
    let not_an_int = || {
        let got = match obj.cast::<PyUntypedArray>() {
            Ok(_) => describe(obj),
            Err(_) => format!(
                "{} ({})",
                obj.repr()
                    .map_or_else(|_| "?".to_string(), |r| r.to_string()),
                describe(obj)
            ),
        };
        PyTypeError::new_err(format!("{what} must be an int, got {got}"))
    };
    if obj.is_instance_of::<PyBool>() {
        return Err(not_an_int());
    }
    match obj.extract::<i128>() {
        Ok(v) => T::try_from(v).map_err(|_| out_of_range(v.to_string())),
        Err(e) if e.is_instance_of::<PyOverflowError>(obj.py()) => Err(out_of_range(
            obj.str()
                .map_or_else(|_| "?".to_string(), |s| s.to_string()),
        )),
        Err(_) => Err(not_an_int()),
    }
}

/// One action from a Python int (or numpy integer), range-checked against `space`: a bool or a
/// float is a `TypeError` (`step(1.7)` is a bug, not action 1), an int out of range
/// `rlnn.ArgumentError`.
pub fn action(obj: &Bound<'_, PyAny>, space: &ActionSpace) -> PyResult<usize> {
    named_action(obj, "action", space.len(), space.names())
}

/// [`action`] among `count` actions named `names`, its messages naming the action `what`
/// (`"robot_3's action"`).
pub fn named_action(
    obj: &Bound<'_, PyAny>,
    what: &str,
    count: usize,
    names: &[String],
) -> PyResult<usize> {
    // The common case first and cheaply: this runs once per `Env.step`.
    if !obj.is_instance_of::<PyBool>()
        && let Ok(v) = obj.extract::<i64>()
    {
        return named_action_index(v, what, count, names);
    }
    let v: i64 = integer(obj, what, |v| out_of_range_action(what, &v, count, names))?;
    named_action_index(v, what, count, names)
}

fn out_of_range_action(what: &str, value: &str, count: usize, names: &[String]) -> PyErr {
    let last = count.saturating_sub(1);
    argument_error(if names.len() == count {
        format!(
            "{what} {value} is out of range: actions are 0..={last} ({})",
            names.join(", ")
        )
    } else {
        format!("{what} {value} is out of range: actions are 0..={last}")
    })
}

fn named_action_index(value: i64, what: &str, count: usize, names: &[String]) -> PyResult<usize> {
    if (0..count as i64).contains(&value) {
        Ok(value as usize)
    } else {
        Err(out_of_range_action(what, &value.to_string(), count, names))
    }
}

/// `n` action indices, one per world, each range-checked against `space` (the message names
/// the world).
pub fn actions(obj: &Bound<'_, PyAny>, n: usize, space: &ActionSpace) -> PyResult<Vec<usize>> {
    let values = ints(obj, "actions", n)?;
    let count = space.len() as i64;
    values
        .iter()
        .enumerate()
        .map(|(i, &a)| {
            if (0..count).contains(&a) {
                Ok(a as usize)
            } else {
                Err(argument_error(format!(
                    "actions[{i}] = {a} is out of range: actions are 0..={}",
                    count - 1
                )))
            }
        })
        .collect()
}

/// One continuous action: a float array of shape `(2,)` (float32 or float64) or a list or
/// tuple of two numbers. Its values are the core's to check (clipped; NaN refused).
pub fn continuous_action(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f32; 2]> {
    let want = "two numbers: a float array of shape (2,), or a list of 2 floats";
    if let Ok(untyped) = obj.cast::<PyUntypedArray>() {
        let kind = untyped.dtype().kind();
        if untyped.shape() != [2] || kind != b'f' {
            return Err(expect(obj, what, want));
        }
        let a =
            untyped.call_method1(intern!(obj.py(), "astype"), (intern!(obj.py(), "float32"),))?;
        let a = a
            .cast::<numpy::PyArray1<f32>>()
            .map_err(|_| expect(obj, what, want))?
            .readonly();
        let v = a.as_array();
        return Ok([v[0], v[1]]);
    }
    if obj.is_instance_of::<PyString>() {
        return Err(expect(obj, what, want));
    }
    let values: Vec<f64> = obj.extract().map_err(|_| expect(obj, what, want))?;
    match values.as_slice() {
        [a, b] => Ok([*a as f32, *b as f32]),
        _ => Err(expect(obj, what, want)),
    }
}

/// `n` continuous actions, one per world: a C-contiguous float32 array of shape `(n, 2)`.
pub fn continuous_actions(obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<[f32; 2]>> {
    let want = format!("a float32 array of shape ({n}, 2)");
    let array = f32_array(obj, "actions", &want)?;
    if array.shape() != [n, 2] {
        return Err(expect(obj, "actions", &want));
    }
    let flat = array
        .as_slice()
        .map_err(|_| expect(obj, "actions", &want))?;
    Ok(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
}

/// A boolean mask over `n` worlds.
pub fn mask(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<bool>> {
    let want = format!("a bool array of shape ({n},)");
    let untyped = obj
        .cast::<PyUntypedArray>()
        .map_err(|_| expect(obj, what, &want))?;
    if untyped.ndim() != 1
        || untyped.shape()[0] != n
        || !untyped.dtype().is_equiv_to(&dtype::<bool>(obj.py()))
    {
        return Err(expect(obj, what, &want));
    }
    if !untyped.is_c_contiguous() {
        return Err(argument_error(format!(
            "{what} must be C-contiguous, got {} (pass numpy.ascontiguousarray(...))",
            describe(obj)
        )));
    }
    let a = obj
        .cast::<numpy::PyArray1<bool>>()
        .map_err(|_| expect(obj, what, &want))?
        .readonly();
    Ok(a.as_slice().map_err(|_| expect(obj, what, &want))?.to_vec())
}
