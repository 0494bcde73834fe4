//! The run folder's CSV files (`metrics.csv`, `robots.csv`, `timing.csv`, `trajectories.csv`)
//! through serde and the csv crate: a row type's serde form names and orders the columns, so
//! its header, writer and parser are the one struct definition.
//!
//! The files keep the form they have always had, which is not the csv crate's own: floats in
//! Rust's shortest round-trip `Display` form (`0.00001`, `1`; the csv crate writes `1e-5`,
//! `1.0`) and flags as `1` and `0`. [`CsvForm`] gives a row that form on its way to the csv
//! writer; the reader parses both forms (flags through [`flag`]).

use std::fmt;
use std::path::Path;

use serde::de::{self, DeserializeOwned, Visitor};
use serde::ser::{self, Serialize, Serializer};
use serde::{Deserialize, Deserializer};

use crate::{Error, Result};

/// The header of `T`'s rows: its serde field names (flattened through nested structs and
/// tuples, as the csv crate does), comma-separated.
pub(crate) fn csv_header<T: Serialize + Default>() -> String {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer
        .serialize(CsvForm(&T::default()))
        .expect("a row type of scalar fields serialises");
    let text = String::from_utf8(writer.into_inner().expect("writes to memory")).expect("utf-8");
    text.lines().next().unwrap_or_default().to_string()
}

/// `rows` as CSV text: the header of `T`, then one line per row.
pub(crate) fn csv_text<'a, T: Serialize + Default + 'a>(
    rows: impl IntoIterator<Item = &'a T>,
) -> String {
    let mut out = csv_header::<T>();
    out.push('\n');
    let mut writer = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(out.into_bytes());
    for row in rows {
        writer
            .serialize(CsvForm(row))
            .expect("a row type of scalar fields serialises");
    }
    String::from_utf8(writer.into_inner().expect("writes to memory")).expect("utf-8")
}

/// One row of `T` from the CSV line `line` (no header, no line break); `None` if it is not one
/// (a field that does not parse, too few or too many fields).
pub(crate) fn csv_row_of<T: DeserializeOwned + Serialize + Default>(line: &str) -> Option<T> {
    let columns = csv_header::<T>().split(',').count();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .trim(csv::Trim::All)
        .from_reader(line.as_bytes());
    let record = reader.records().next()?.ok()?;
    (record.len() == columns)
        .then(|| record.deserialize(None).ok())
        .flatten()
}

/// The rows of the CSV file `path`, whose first line must be `T`'s header; a bad header or row
/// is an error naming the file and the line. Blank lines are skipped.
pub(crate) fn read_csv<T: DeserializeOwned + Serialize + Default>(path: &Path) -> Result<Vec<T>> {
    let text = crate::input::read_text(path)?;
    let header = csv_header::<T>();
    let columns = header.split(',').count();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut records = reader.records();
    let bad_header = || Error::bad_file(path, format!("line 1: expected the header `{header}`"));
    match records.next() {
        Some(Ok(first)) if first.iter().eq(header.split(',')) => {}
        _ => return Err(bad_header()),
    }
    let mut rows = Vec::new();
    for record in records {
        let bad_row = |line: u64, text: &str| {
            Error::bad_file(
                path,
                format!(
                    "line {line}: not a row of `{header}`: {}",
                    crate::one_line(text)
                ),
            )
        };
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            bad_row(line, &e.to_string())
        })?;
        if record.iter().all(str::is_empty) {
            continue;
        }
        let line = record.position().map_or(0, |p| p.line());
        let row = (record.len() == columns)
            .then(|| record.deserialize(None).ok())
            .flatten()
            .ok_or_else(|| bad_row(line, &record.iter().collect::<Vec<_>>().join(",")))?;
        rows.push(row);
    }
    Ok(rows)
}

/// A flag field of a row that a CSV file stores as `1` or `0`: reads those, and `true` and
/// `false`, from text formats; binary ones (checkpoints) read it as the plain bool it is.
pub(crate) fn flag<'de, D: Deserializer<'de>>(
    deserializer: D,
) -> std::result::Result<bool, D::Error> {
    if !deserializer.is_human_readable() {
        return bool::deserialize(deserializer);
    }
    struct Flag;
    impl Visitor<'_> for Flag {
        type Value = bool;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a flag: 1, 0, true or false")
        }
        fn visit_bool<E: de::Error>(self, v: bool) -> std::result::Result<bool, E> {
            Ok(v)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<bool, E> {
            match v {
                0 => Ok(false),
                1 => Ok(true),
                _ => Err(E::invalid_value(de::Unexpected::Unsigned(v), &self)),
            }
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<bool, E> {
            u64::try_from(v)
                .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
                .and_then(|v| self.visit_u64(v))
        }
    }
    deserializer.deserialize_any(Flag)
}

/// A value serialised in the files' form: floats through `Display`, flags as `1` and `0`,
/// everything else as its own serde form. Structs, tuples and sequences pass the form on to
/// their fields.
struct CsvForm<'a, T: ?Sized>(&'a T);

impl<T: Serialize + ?Sized> Serialize for CsvForm<'_, T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize(FormSerializer(serializer))
    }
}

/// Serializer methods that hand their value to `S` unchanged.
macro_rules! pass_through {
    ($($method:ident : $ty:ty),* $(,)?) => {$(
        fn $method(self, v: $ty) -> std::result::Result<S::Ok, S::Error> {
            self.0.$method(v)
        }
    )*};
}

/// The serializer behind [`CsvForm`]: `S` with floats and flags rewritten.
struct FormSerializer<S>(S);

/// A compound serializer of `S` whose elements keep the form.
struct Form<S>(S);

impl<S: Serializer> Serializer for FormSerializer<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    type SerializeSeq = Form<S::SerializeSeq>;
    type SerializeTuple = Form<S::SerializeTuple>;
    type SerializeTupleStruct = Form<S::SerializeTupleStruct>;
    type SerializeTupleVariant = S::SerializeTupleVariant;
    type SerializeMap = S::SerializeMap;
    type SerializeStruct = Form<S::SerializeStruct>;
    type SerializeStructVariant = S::SerializeStructVariant;

    fn serialize_bool(self, v: bool) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_u8(u8::from(v))
    }
    fn serialize_f32(self, v: f32) -> std::result::Result<S::Ok, S::Error> {
        self.0.collect_str(&v)
    }
    fn serialize_f64(self, v: f64) -> std::result::Result<S::Ok, S::Error> {
        self.0.collect_str(&v)
    }
    pass_through!(
        serialize_i8: i8,
        serialize_i16: i16,
        serialize_i32: i32,
        serialize_i64: i64,
        serialize_u8: u8,
        serialize_u16: u16,
        serialize_u32: u32,
        serialize_u64: u64,
        serialize_char: char,
        serialize_str: &str,
        serialize_bytes: &[u8],
    );
    fn serialize_none(self) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_none()
    }
    fn serialize_some<T: Serialize + ?Sized>(
        self,
        value: &T,
    ) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_some(&CsvForm(value))
    }
    fn serialize_unit(self) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_unit()
    }
    fn serialize_unit_struct(self, name: &'static str) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_unit_struct(name)
    }
    fn serialize_unit_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
    ) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_unit_variant(name, index, variant)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        value: &T,
    ) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_newtype_struct(name, &CsvForm(value))
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        value: &T,
    ) -> std::result::Result<S::Ok, S::Error> {
        self.0
            .serialize_newtype_variant(name, index, variant, &CsvForm(value))
    }
    fn serialize_seq(
        self,
        len: Option<usize>,
    ) -> std::result::Result<Self::SerializeSeq, S::Error> {
        self.0.serialize_seq(len).map(Form)
    }
    fn serialize_tuple(self, len: usize) -> std::result::Result<Self::SerializeTuple, S::Error> {
        self.0.serialize_tuple(len).map(Form)
    }
    fn serialize_tuple_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> std::result::Result<Self::SerializeTupleStruct, S::Error> {
        self.0.serialize_tuple_struct(name, len).map(Form)
    }
    fn serialize_tuple_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> std::result::Result<Self::SerializeTupleVariant, S::Error> {
        self.0.serialize_tuple_variant(name, index, variant, len)
    }
    fn serialize_map(
        self,
        len: Option<usize>,
    ) -> std::result::Result<Self::SerializeMap, S::Error> {
        self.0.serialize_map(len)
    }
    fn serialize_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> std::result::Result<Self::SerializeStruct, S::Error> {
        self.0.serialize_struct(name, len).map(Form)
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> std::result::Result<Self::SerializeStructVariant, S::Error> {
        self.0.serialize_struct_variant(name, index, variant, len)
    }
    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

/// `Form<S>` for the compound serializers whose elements come without keys: each element keeps
/// the form on its way to `S`.
macro_rules! forward_elements {
    ($($trait:ident :: $method:ident),* $(,)?) => {$(
        impl<S: ser::$trait> ser::$trait for Form<S> {
            type Ok = S::Ok;
            type Error = S::Error;
            fn $method<T: Serialize + ?Sized>(
                &mut self,
                value: &T,
            ) -> std::result::Result<(), S::Error> {
                self.0.$method(&CsvForm(value))
            }
            fn end(self) -> std::result::Result<S::Ok, S::Error> {
                self.0.end()
            }
        }
    )*};
}

forward_elements!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
);

impl<S: ser::SerializeStruct> ser::SerializeStruct for Form<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> std::result::Result<(), S::Error> {
        self.0.serialize_field(key, &CsvForm(value))
    }
    fn skip_field(&mut self, key: &'static str) -> std::result::Result<(), S::Error> {
        self.0.skip_field(key)
    }
    fn end(self) -> std::result::Result<S::Ok, S::Error> {
        self.0.end()
    }
}
