//! Rows of a core serde struct (`EpochMetrics`, `TrajectoryPoint`) as Python data: one dict per
//! row, or numpy columns. Field names, their order and their dtypes come from the struct's serde
//! form, so no column list is written twice: each field keeps the type the core serialises it
//! as (an `f32` becomes float32, a count int64, a flag bool).

use std::fmt;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Serialize;
use serde::ser::{self, Impossible, SerializeStruct};

use crate::errors::CoreError;
use rlnn_core::Error;

/// One serialised value, kept in the type it was serialised as.
#[derive(Clone, Debug, PartialEq)]
enum Scalar {
    Int(i64),
    F32(f32),
    F64(f64),
    Bool(bool),
    Str(String),
    Struct(Vec<(&'static str, Scalar)>),
}

#[derive(Debug)]
struct Unsupported(String);

impl fmt::Display for Unsupported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Unsupported {}

impl ser::Error for Unsupported {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Unsupported(msg.to_string())
    }
}

fn unsupported<T>(what: &str) -> Result<T, Unsupported> {
    Err(Unsupported(format!(
        "a {what} field has no column form (only numbers, bools, strings and unit enums)"
    )))
}

/// Serialises a struct of scalar fields (or one scalar) into a [`Scalar`].
struct ToScalar;

/// The fields of a struct being serialised.
struct Fields(Vec<(&'static str, Scalar)>);

impl SerializeStruct for Fields {
    type Ok = Scalar;
    type Error = Unsupported;

    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Unsupported> {
        self.0.push((key, value.serialize(ToScalar)?));
        Ok(())
    }

    fn end(self) -> Result<Scalar, Unsupported> {
        Ok(Scalar::Struct(self.0))
    }
}

/// The integer serializers that widen to an int64 column without loss (u64 may not fit: it
/// has its own).
macro_rules! int_columns {
    ($($method:ident: $int:ty),*) => {
        $(fn $method(self, v: $int) -> Result<Scalar, Unsupported> {
            Ok(Scalar::Int(v.into()))
        })*
    };
}

impl ser::Serializer for ToScalar {
    type Ok = Scalar;
    type Error = Unsupported;
    type SerializeSeq = Impossible<Scalar, Unsupported>;
    type SerializeTuple = Impossible<Scalar, Unsupported>;
    type SerializeTupleStruct = Impossible<Scalar, Unsupported>;
    type SerializeTupleVariant = Impossible<Scalar, Unsupported>;
    type SerializeMap = Impossible<Scalar, Unsupported>;
    type SerializeStruct = Fields;
    type SerializeStructVariant = Impossible<Scalar, Unsupported>;

    fn serialize_bool(self, v: bool) -> Result<Scalar, Unsupported> {
        Ok(Scalar::Bool(v))
    }
    int_columns!(serialize_i8: i8, serialize_i16: i16, serialize_i32: i32, serialize_i64: i64);
    int_columns!(serialize_u8: u8, serialize_u16: u16, serialize_u32: u32);
    fn serialize_u64(self, v: u64) -> Result<Scalar, Unsupported> {
        i64::try_from(v)
            .map(Scalar::Int)
            .map_err(|_| Unsupported(format!("{v} does not fit an int64 column")))
    }
    fn serialize_f32(self, v: f32) -> Result<Scalar, Unsupported> {
        Ok(Scalar::F32(v))
    }
    fn serialize_f64(self, v: f64) -> Result<Scalar, Unsupported> {
        Ok(Scalar::F64(v))
    }
    fn serialize_char(self, v: char) -> Result<Scalar, Unsupported> {
        Ok(Scalar::Str(v.to_string()))
    }
    fn serialize_str(self, v: &str) -> Result<Scalar, Unsupported> {
        Ok(Scalar::Str(v.to_string()))
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<Scalar, Unsupported> {
        Ok(Scalar::Str(variant.to_string()))
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<Scalar, Unsupported> {
        value.serialize(self)
    }
    fn serialize_struct(self, _: &'static str, len: usize) -> Result<Fields, Unsupported> {
        Ok(Fields(Vec::with_capacity(len)))
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<Scalar, Unsupported> {
        unsupported("bytes")
    }
    fn serialize_none(self) -> Result<Scalar, Unsupported> {
        unsupported("optional")
    }
    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<Scalar, Unsupported> {
        unsupported("optional")
    }
    fn serialize_unit(self) -> Result<Scalar, Unsupported> {
        unsupported("unit")
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<Scalar, Unsupported> {
        unsupported("unit")
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<Scalar, Unsupported> {
        unsupported("enum")
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, Unsupported> {
        unsupported("list")
    }
    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, Unsupported> {
        unsupported("tuple")
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, Unsupported> {
        unsupported("tuple")
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Unsupported> {
        unsupported("enum")
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Unsupported> {
        unsupported("map")
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Unsupported> {
        unsupported("enum")
    }
}

fn failure(e: Unsupported) -> PyErr {
    CoreError(Error::InvalidArgument(e.0)).into()
}

/// The fields of `row`, in declaration order.
fn fields<T: Serialize>(row: &T) -> PyResult<Vec<(&'static str, Scalar)>> {
    match row.serialize(ToScalar).map_err(failure)? {
        Scalar::Struct(fields) => Ok(fields),
        _ => Err(failure(Unsupported("rows must be structs".into()))),
    }
}

fn scalar_to_py<'py>(py: Python<'py>, value: Scalar) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Scalar::Int(v) => v.into_pyobject(py)?.into_any(),
        Scalar::F32(v) => v.into_pyobject(py)?.into_any(),
        Scalar::F64(v) => v.into_pyobject(py)?.into_any(),
        Scalar::Bool(v) => v.into_pyobject(py)?.to_owned().into_any(),
        Scalar::Str(v) => v.into_pyobject(py)?.into_any(),
        Scalar::Struct(_) => return Err(failure(Unsupported("a nested struct".into()))),
    })
}

/// One row as a dict of Python scalars, in the struct's field order (floats hold the exact
/// value of the core's `f32`).
pub fn row_dict<'py, T: Serialize>(py: Python<'py>, row: &T) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, value) in fields(row)? {
        d.set_item(name, scalar_to_py(py, value)?)?;
    }
    Ok(d)
}

/// A column being built, of the dtype of its field.
enum Column {
    Int(Vec<i64>),
    F32(Vec<f32>),
    F64(Vec<f64>),
    Bool(Vec<bool>),
    Str(Vec<String>),
}

impl Column {
    fn of(template: &Scalar, rows: usize) -> PyResult<Column> {
        Ok(match template {
            Scalar::Int(_) => Column::Int(Vec::with_capacity(rows)),
            Scalar::F32(_) => Column::F32(Vec::with_capacity(rows)),
            Scalar::F64(_) => Column::F64(Vec::with_capacity(rows)),
            Scalar::Bool(_) => Column::Bool(Vec::with_capacity(rows)),
            Scalar::Str(_) => Column::Str(Vec::with_capacity(rows)),
            Scalar::Struct(_) => return Err(failure(Unsupported("a nested struct".into()))),
        })
    }

    fn push(&mut self, name: &str, value: Scalar) -> PyResult<()> {
        match (self, value) {
            (Column::Int(c), Scalar::Int(v)) => c.push(v),
            (Column::F32(c), Scalar::F32(v)) => c.push(v),
            (Column::F64(c), Scalar::F64(v)) => c.push(v),
            (Column::Bool(c), Scalar::Bool(v)) => c.push(v),
            (Column::Str(c), Scalar::Str(v)) => c.push(v),
            _ => {
                return Err(failure(Unsupported(format!(
                    "field `{name}` changes type from row to row"
                ))));
            }
        }
        Ok(())
    }

    fn into_py(self, py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        Ok(match self {
            Column::Int(c) => PyArray1::from_vec(py, c).into_any(),
            Column::F32(c) => PyArray1::from_vec(py, c).into_any(),
            Column::F64(c) => PyArray1::from_vec(py, c).into_any(),
            Column::Bool(c) => PyArray1::from_vec(py, c).into_any(),
            Column::Str(c) => PyList::new(py, c)?.into_any(),
        })
    }
}

/// `rows` as a dict of numpy columns in the struct's field order: int64 for whole numbers,
/// float32 for `f32`, float64 for `f64`, bool for flags (strings as a list). The names and
/// dtypes come from `T::default()`, so no rows still give every column, empty.
pub fn columns<'py, T: Serialize + Default>(
    py: Python<'py>,
    rows: &[T],
) -> PyResult<Bound<'py, PyDict>> {
    let schema = fields(&T::default())?;
    let mut built = schema
        .iter()
        .map(|(name, template)| Ok((*name, Column::of(template, rows.len())?)))
        .collect::<PyResult<Vec<_>>>()?;
    for row in rows {
        let values = fields(row)?;
        if values.len() != built.len() {
            return Err(failure(Unsupported("rows differ in their fields".into())));
        }
        for ((name, column), (_, value)) in built.iter_mut().zip(values) {
            column.push(name, value)?;
        }
    }
    let d = PyDict::new(py);
    for (name, column) in built {
        d.set_item(name, column.into_py(py)?)?;
    }
    Ok(d)
}
