//! Serde helpers that store a settings struct as its TOML text inside a binary format.
//!
//! Checkpoints are postcard, which lays a struct out field after field with no names: a key
//! added to a config would change the layout of every checkpoint that holds it. As TOML text
//! the settings are read by name, and a key added later takes its default.

use serde::de::{DeserializeOwned, Error as _};
use serde::ser::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Serialise `value` as a TOML string.
pub fn serialize<T: Serialize, S: Serializer>(
    value: &T,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    let text = toml::to_string(value).map_err(S::Error::custom)?;
    serializer.serialize_str(&text)
}

/// Read a value from the TOML string [`serialize`] wrote.
pub fn deserialize<'de, T: DeserializeOwned, D: Deserializer<'de>>(
    deserializer: D,
) -> std::result::Result<T, D::Error> {
    let text = String::deserialize(deserializer)?;
    toml::from_str(&text).map_err(D::Error::custom)
}
