//! Configuration keys given from Python as dotted names (`"silo.grains"`,
//! `"contact.damping"`) with Python values, set by the library's setter
//! (`silo::study::keys::with_keys`), so that the keys, types and defaults
//! are those of `config.toml` and nothing is listed here.

use anyhow::{bail, Result};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyString};
pub use silo::study::keys::KeyValue;

/// One key and its value.
pub type Key = (String, KeyValue);

/// The Python value `v` given for `key`: `None` is the key's default.
pub fn from_py(key: &str, v: &Bound<'_, PyAny>) -> Result<KeyValue> {
    if v.is_none() {
        return Ok(KeyValue::Default);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(KeyValue::Typed(toml::Value::Boolean(b.is_true())));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(KeyValue::Text(s.to_string()));
    }
    if v.is_instance_of::<PyInt>() || (!v.is_instance_of::<PyFloat>() && v.hasattr("__index__")?) {
        return match v.extract::<i64>() {
            Ok(i) => Ok(KeyValue::Typed(toml::Value::Integer(i))),
            Err(_) => bail!(
                "invalid `{key}` = {v}: TOML integers are signed 64-bit (-9223372036854775808 to 9223372036854775807)"
            ),
        };
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(KeyValue::Typed(toml::Value::Float(f)));
    }
    let kind = v
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    bail!("invalid `{key}`: a value is a number, a bool, a string or None, not {kind}")
}
