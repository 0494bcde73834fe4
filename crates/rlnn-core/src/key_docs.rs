//! The docs of config keys, read from the doc comments of the config structs' fields by
//! `#[derive(KeyDocs)]` (crate `rlnn-derive`): `rlnn config` prints the text rustdoc shows, and
//! no table of docs restates it. A key's doc is the first paragraph of its field's doc comment.

pub use rlnn_derive::KeyDocs;

/// A config table whose keys have docs.
pub trait KeyDocs {
    /// Every key under this table, tables within it too, dotted and in field order, with its
    /// doc; a field without a doc comment is left out. Scalars, lists and enums have no keys.
    fn key_docs() -> Vec<(String, &'static str)> {
        Vec::new()
    }
}

impl KeyDocs for f32 {}
impl KeyDocs for f64 {}
impl KeyDocs for u32 {}
impl KeyDocs for u64 {}
impl KeyDocs for usize {}
impl KeyDocs for bool {}
impl KeyDocs for String {}
impl<T> KeyDocs for Vec<T> {}
impl<T> KeyDocs for Option<T> {}
impl<T, const N: usize> KeyDocs for [T; N] {}
