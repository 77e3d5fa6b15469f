//! Dotted configuration keys of TOML values: flattening a table, and the
//! keys where two values differ (for variant names and for the message that
//! refuses another plan in a sweep folder).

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
