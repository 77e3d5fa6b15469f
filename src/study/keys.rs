//! Dotted configuration keys of TOML values: setting them on a
//! configuration, flattening a table, and the keys where two values differ
//! (for variant names and for the message that refuses another plan in a
//! sweep folder).

use crate::config::Config;
use anyhow::{bail, Result};

/// Keys a sweep sets per series from its grid: a variant or a sweep's base
/// may not set them.
pub const PER_SERIES_KEYS: [&str; 4] = ["seed", "avalanches", "silo.outlet", "protocol.gravity"];

/// A value given for a dotted key.
#[derive(Clone, Debug, PartialEq)]
pub enum KeyValue {
    /// The key's default (for `numerics.dt` and the other scheduled keys,
    /// the schedule).
    Default,
    /// A typed value.
    Typed(toml::Value),
    /// Text: kept as a string for a key that holds one, otherwise read as
    /// a value typed after `--vary KEY=` (`"30"`, `"1e-8"`).
    Text(String),
}

/// The default of the dotted `key` among `every` (`Config::every_key()`),
/// or the refusal that names it.
pub fn known<'a>(every: &'a toml::Value, key: &str) -> Result<&'a toml::Value> {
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

/// `v` as a key whose default is `default` holds it: an integer for a
/// real-valued key is that real (`silo.width = 30`).
pub fn typed_as(default: &toml::Value, v: toml::Value) -> toml::Value {
    match (default, v) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (_, v) => v,
    }
}

/// Set (or, with `None`, remove) the dotted `key` of the table `value`,
/// creating its tables.
pub fn set(value: &mut toml::Value, key: &str, v: Option<toml::Value>) {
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
        Some(v) => t.insert(last, v),
        None => t.remove(&last),
    };
}

/// `cfg` with the dotted `keys` set, in order (a later one wins). Each is
/// checked as it is set, so that a value of the wrong type is named by its
/// key.
pub fn with_keys(cfg: &Config, keys: &[(String, KeyValue)]) -> Result<Config> {
    if keys.is_empty() {
        return Ok(cfg.clone());
    }
    let every = Config::every_key();
    let mut value = toml::Value::try_from(cfg)?;
    for (key, v) in keys {
        let default = known(&every, key)?;
        let v = match v {
            KeyValue::Default => None,
            KeyValue::Text(s) if default.is_str() => Some(toml::Value::String(s.clone())),
            KeyValue::Text(s) => Some(super::parse_value(s)),
            KeyValue::Typed(t) => Some(t.clone()),
        }
        .map(|v| typed_as(default, v));
        let shown = v.as_ref().map_or("None".to_string(), |v| v.to_string());
        set(&mut value, key, v);
        if let Err(e) = value.clone().try_into::<Config>() {
            bail!("invalid `{key}` = {shown}: {}", e.message());
        }
    }
    Ok(value.try_into::<Config>()?)
}

/// A TOML value as it appears in a variant's name: strings bare, floats in
/// Rust's shortest round-tripping form.
pub(crate) fn value_name(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f:?}"),
        other => other.to_string(),
    }
}

/// Flatten a table of (possibly nested) keys into dotted keys.
pub(crate) fn flatten(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(t, &key, out),
            v => out.push((key, v.clone())),
        }
    }
}

/// A dotted key whose value differs between two TOML values, with both
/// values (`None`: absent on that side).
type Change<'a> = (String, Option<&'a toml::Value>, Option<&'a toml::Value>);

/// Every dotted key whose value differs between `a` and `b`, in key order.
fn changes<'a>(a: &'a toml::Value, b: &'a toml::Value, key: &str, out: &mut Vec<Change<'a>>) {
    match (a.as_table(), b.as_table()) {
        (Some(ta), Some(tb)) => {
            let mut keys: Vec<&String> = ta.keys().chain(tb.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let sub = if key.is_empty() {
                    k.clone()
                } else {
                    format!("{key}.{k}")
                };
                match (ta.get(k), tb.get(k)) {
                    (Some(x), Some(y)) => changes(x, y, &sub, out),
                    (x, y) => out.push((sub, x, y)),
                }
            }
        }
        _ if a != b => out.push((key.to_string(), Some(a), Some(b))),
        _ => {}
    }
}

/// `key=value` (the value in `b`) for each key where `b` differs from `a`.
pub(crate) fn named_differences(a: &toml::Value, b: &toml::Value, out: &mut Vec<String>) {
    let mut c = vec![];
    changes(a, b, "", &mut c);
    out.extend(
        c.into_iter()
            .filter_map(|(k, _, y)| y.map(|y| format!("{k}={}", value_name(y)))),
    );
}

/// Keys (dotted) whose values differ between `a` and `b`, with both values.
pub(crate) fn differences(a: &toml::Value, b: &toml::Value, out: &mut Vec<String>) {
    let mut c = vec![];
    changes(a, b, "", &mut c);
    out.extend(
        c.into_iter()
            .map(|(k, x, y)| format!("{k}: {} there, {} now", show(x), show(y))),
    );
}

fn show(v: Option<&toml::Value>) -> String {
    v.map_or("unset".into(), |v| v.to_string())
}
