//! Python's keyword arguments made into the flags of a `silo` command and
//! parsed by the CLI's own clap types (`silo::cli::run::RunArgs`, ...), so
//! that names, types and defaults are the CLI's and nothing is listed here.
//! An argument left `None` gives no flag: the CLI's default holds. A value
//! clap refuses is named as the user passed it (`avalanches=-5`), with the
//! rule it breaks.

use anyhow::anyhow;
use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{ArgAction, Args, Command, FromArgMatches};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};
use silo::cli::Overrides;
use silo::config::{Config, ConfigError};
use std::any::TypeId;

/// The keyword arguments of a call, by name, in order.
pub type Keywords<'py> = Vec<(String, Bound<'py, PyAny>)>;

/// One argument given: its flag and how the user wrote it.
struct Given {
    /// The flag's long name (`checkpoint-every`), or a positional's id.
    long: String,
    /// `name=repr(value)`, as the user passed it.
    shown: String,
    /// The text handed to clap.
    text: String,
}

/// Parse the keyword arguments `kw` as the flags of `T`. Errors are
/// `ValueError`s (bad input), or a `TypeError` for a name the command
/// does not know (a bug of the package).
pub fn parse<T: Args + FromArgMatches>(kw: &Keywords<'_>) -> PyResult<T> {
    let mut cmd = T::augment_args(Command::new("silo").no_binary_name(true));
    // Built, so that its arguments are complete (their number of values,
    // their rendering in messages).
    cmd.build();
    let (mut argv, mut positional, mut given) = (vec![], vec![], vec![]);
    for (name, v) in kw {
        if v.is_none() {
            continue;
        }
        let long = name.replace('_', "-");
        let Some(arg) = cmd
            .get_arguments()
            .find(|a| a.get_long() == Some(&long) || (a.is_positional() && a.get_id() == name))
        else {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "unexpected argument {name}"
            )));
        };
        let shown = format!("{name}={}", v.repr()?);
        let is_list = arg.get_value_parser().type_id() == TypeId::of::<Vec<f64>>();
        let text = match arg.get_action() {
            ArgAction::SetTrue | ArgAction::SetFalse => {
                if v.is_truthy()? {
                    argv.push(format!("--{long}"));
                }
                continue;
            }
            ArgAction::Append => {
                for item in items(v)? {
                    argv.push(format!("--{long}={}", text(&item)?));
                }
                continue;
            }
            _ if is_list => {
                let items = items(v)?;
                if items.is_empty() {
                    return Err(crate::value_error(anyhow!(
                        "invalid {shown}: at least one value is needed"
                    )));
                }
                let texts: Vec<String> = items.iter().map(text).collect::<PyResult<_>>()?;
                texts.join(",")
            }
            _ => text(v)?,
        };
        if arg.is_positional() {
            positional.push(text.clone());
        } else {
            argv.push(format!("--{long}={text}"));
        }
        given.push(Given { long, shown, text });
    }
    // Positional values last, after `--`, so that one starting with `-`
    // is not read as a flag.
    if !positional.is_empty() {
        argv.push("--".into());
        argv.extend(positional);
    }
    let refused = |e: clap::Error| crate::value_error(refusal(&cmd, &e, &given));
    let m = cmd.clone().try_get_matches_from(&argv).map_err(refused)?;
    T::from_arg_matches(&m).map_err(refused)
}

/// The items of a list argument: a string is one item (`"3,x"`), so is a
/// value that is not iterable.
fn items<'py>(v: &Bound<'py, PyAny>) -> PyResult<Vec<Bound<'py, PyAny>>> {
    if v.is_instance_of::<PyString>() {
        return Ok(vec![v.clone()]);
    }
    match v.try_iter() {
        Ok(it) => it.collect(),
        Err(_) => Ok(vec![v.clone()]),
    }
}

/// A value as a flag takes it: a string as it is, a path by its
/// `os.fspath`, a bool as TOML writes it, anything else by `str()`.
fn text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(s.to_string());
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(b.is_true().to_string());
    }
    if v.hasattr("__fspath__")? {
        let p = v.py().import("os")?.call_method1("fspath", (v,))?;
        return p.str().map(|s| s.to_string());
    }
    v.str().map(|s| s.to_string())
}

/// clap's refusal of an argument, in the words the user passed it.
fn refusal(cmd: &Command, e: &clap::Error, given: &[Given]) -> anyhow::Error {
    let first_line = || {
        let text = e.to_string();
        let line = text.lines().next().unwrap_or_default().to_string();
        anyhow!("{}", line.strip_prefix("error: ").unwrap_or(&line))
    };
    let Some(ContextValue::String(rendered)) = e.get(ContextKind::InvalidArg) else {
        return first_line();
    };
    let Some(arg) = cmd.get_arguments().find(|a| a.to_string() == *rendered) else {
        return first_line();
    };
    let Some(g) = given
        .iter()
        .find(|g| arg.get_long() == Some(&g.long) || arg.get_id() == g.long.as_str())
    else {
        return first_line();
    };
    let rule = match (e.kind(), e.get(ContextKind::ValidValue)) {
        (ErrorKind::InvalidValue, Some(ContextValue::Strings(valid))) => {
            format!("must be one of {}", valid.join(", "))
        }
        (ErrorKind::ValueValidation, _) => rule(arg, g, e),
        _ => return first_line(),
    };
    anyhow!("invalid {}: {rule}", g.shown)
}

/// The rule a value broke, by the argument's type: for a flag that sets a
/// configuration key, the key's own range where the value is a whole
/// number beyond the flag's type (`avalanches=-5`: at least one
/// avalanche).
fn rule(arg: &clap::Arg, g: &Given, e: &clap::Error) -> String {
    let parser = arg.get_value_parser().type_id();
    let clap_reason = || {
        std::error::Error::source(e)
            .map(|s| s.to_string())
            .unwrap_or_else(|| e.kind().to_string())
    };
    let whole = |max: u128| -> String {
        let fits = g.text.parse::<u128>().is_ok_and(|v| v <= max);
        if fits {
            // The value has the type: a range of the flag refused it.
            return clap_reason();
        }
        if let Some(why) = key_rule(&g.long, &g.text, max) {
            return why;
        }
        format!("must be a whole number from 0 to {max}")
    };
    if parser == TypeId::of::<u64>() {
        whole(u64::MAX.into())
    } else if parser == TypeId::of::<u32>() {
        whole(u32::MAX.into())
    } else if parser == TypeId::of::<usize>() {
        whole(usize::MAX as u128)
    } else if parser == TypeId::of::<f64>() {
        "must be a number".into()
    } else if parser == TypeId::of::<Vec<f64>>() {
        "must be numbers, comma-separated".into()
    } else {
        clap_reason()
    }
}

/// For the configuration flag `--long` given the whole number `text` that
/// its type cannot hold: the refusal of the nearest value it can hold
/// (below 0: 0; above `max`: `max`) by the configuration's check of its
/// key, when that refuses it too.
fn key_rule(long: &str, text: &str, max: u128) -> Option<String> {
    let key = Overrides::key(long)?;
    let v: i128 = text.trim().parse().ok()?;
    let nearest = if v < 0 { 0 } else { max };
    let cmd = Overrides::augment_args(Command::new("silo").no_binary_name(true));
    let m = cmd
        .try_get_matches_from([format!("--{long}={nearest}")])
        .ok()?;
    let mut cfg = Config::default();
    Overrides::from_arg_matches(&m).ok()?.apply(&mut cfg);
    match cfg.validate() {
        Err(ConfigError::Invalid { key: k, why, .. }) if k == key => Some(why),
        _ => None,
    }
}
