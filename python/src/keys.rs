//! Configuration keys given from Python as dotted names (`"silo.grains"`,
//! `"contact.damping"`) with Python values, set on a [`Config`] through its
//! TOML form, so that the keys, types and defaults are those of
//! `config.toml` and nothing is listed here.

use anyhow::{bail, Result};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyString};
use silo::config::Config;

/// A value given for a key.
#[derive(Clone, Debug)]
pub enum Value {
    /// `None`: the key's default (for `numerics.dt` and the other scheduled
    /// keys, the schedule).
    Default,
    /// A typed value (bool, int, float).
    Typed(toml::Value),
    /// A string: kept as a string for a key that holds one, otherwise read
    /// as the CLI reads a value typed after `--vary KEY=` (`"30"`, `"1e-8"`).
    Text(String),
}

/// One key and its value.
pub type Key = (String, Value);

/// The Python value `v` given for `key`.
pub fn from_py(key: &str, v: &Bound<'_, PyAny>) -> Result<Value> {
    if v.is_none() {
        return Ok(Value::Default);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Typed(toml::Value::Boolean(b.is_true())));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Value::Text(s.to_string()));
    }
    if v.is_instance_of::<PyInt>() || (!v.is_instance_of::<PyFloat>() && v.hasattr("__index__")?) {
        return match v.extract::<i64>() {
            Ok(i) => Ok(Value::Typed(toml::Value::Integer(i))),
            Err(_) => bail!(
                "invalid `{key}` = {v}: TOML integers are signed 64-bit (-9223372036854775808 to 9223372036854775807)"
            ),
        };
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(Value::Typed(toml::Value::Float(f)));
    }
    let kind = v
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    bail!("invalid `{key}`: a value is a number, a bool, a string or None, not {kind}")
}

/// The default of the dotted `key` among every key of a configuration, or
/// the CLI's refusal of it (the words of `silo sweep --vary`).
fn known<'a>(every: &'a toml::Value, key: &str) -> Result<&'a toml::Value> {
    let mut k = every;
    for p in key.split('.') {
        k = match k.as_table().and_then(|t| t.get(p)) {
            Some(k) => k,
            None => bail!(
                "unknown configuration key `{key}` (see the config.toml a run writes for every key)"
            ),
        };
    }
    if k.is_table() {
        bail!("`{key}` is a table, not a configuration key: name one of its keys (`{key}.<name>`)");
    }
    Ok(k)
}

/// `cfg` with `keys` set, in order (a later one wins). Each key is checked
/// as it is set, so that a value of the wrong type is named by its key.
pub fn apply(cfg: &Config, keys: &[Key]) -> Result<Config> {
    let every = Config::every_key();
    let mut value = toml::Value::try_from(cfg)?;
    for (key, v) in keys {
        let default = known(&every, key)?;
        let v = match v {
            Value::Default => None,
            Value::Text(s) if default.is_str() => Some(toml::Value::String(s.clone())),
            Value::Text(s) => Some(silo::study::parse_value(s)),
            Value::Typed(t) => Some(t.clone()),
        };
        // An integer for a real-valued key is that real (`silo.width = 30`).
        let v = match (default, v) {
            (toml::Value::Float(_), Some(toml::Value::Integer(i))) => {
                Some(toml::Value::Float(i as f64))
            }
            (_, v) => v,
        };
        let shown = v.as_ref().map_or("None".to_string(), |v| v.to_string());
        set(&mut value, key, v);
        if let Err(e) = value.clone().try_into::<Config>() {
            bail!("invalid `{key}` = {shown}: {}", e.message());
        }
    }
    Ok(value.try_into::<Config>()?)
}

/// Set (or, with `None`, remove) the dotted `key` of the table `value`.
fn set(value: &mut toml::Value, key: &str, v: Option<toml::Value>) {
    let path: Vec<&str> = key.split('.').collect();
    let Some(mut t) = value.as_table_mut() else {
        return;
    };
    for p in &path[..path.len() - 1] {
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let Some(inner) = entry.as_table_mut() else {
            return;
        };
        t = inner;
    }
    let last = path[path.len() - 1].to_string();
    match v {
        Some(v) => {
            t.insert(last, v);
        }
        None => {
            t.remove(&last);
        }
    }
}

/// Keys a sweep sets per series: they cannot be set on its base.
pub const PER_SERIES_KEYS: [&str; 4] = ["seed", "avalanches", "silo.outlet", "protocol.gravity"];
