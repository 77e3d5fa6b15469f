//! `silo._native`, the Rust half of the Python package `silo`: each
//! function takes the Python call's keyword arguments as `(name, value)`
//! pairs, parses them as the flags of the CLI's own clap types (`args`:
//! `None` gives the CLI's default) and dotted configuration keys, and calls
//! the library functions the `silo` binary calls (`silo::cli::run`, ...),
//! so that results are the same bytes. It holds no physics and no copy of
//! a CLI step. Long work runs on a thread of its own while the GIL is
//! released (`watch`); Ctrl-C stops it and raises `KeyboardInterrupt`.
//!
//! Errors: bad input (anything refused before work starts) is a
//! `ValueError` naming the argument as the user passed it, a failure while
//! running a `RuntimeError`.

mod args;
mod keys;
mod pictures;
mod run;
mod sweep;
mod watch;

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// Bad input: the CLI's message (its error chain, as `error: {e:#}`).
pub(crate) fn value_error(e: anyhow::Error) -> PyErr {
    PyValueError::new_err(format!("{e:#}"))
}

/// A failure while running.
pub(crate) fn runtime_error(e: anyhow::Error) -> PyErr {
    PyRuntimeError::new_err(format!("{e:#}"))
}

/// A `KeyboardInterrupt` that says what was kept.
pub(crate) fn interrupted(message: String) -> PyErr {
    PyKeyboardInterrupt::new_err(message)
}

/// Hand each warning to `warn` (Python's `warnings.warn`, through the
/// package); an exception from it (warnings as errors) stops before
/// anything is written.
pub(crate) fn call_warn(warn: Option<&Bound<'_, PyAny>>, warnings: &[String]) -> PyResult<()> {
    if let Some(w) = warn {
        for m in warnings {
            w.call1((m,))?;
        }
    }
    Ok(())
}

/// The keys given from Python, in order.
fn keys_of(keys: Vec<(String, Bound<'_, PyAny>)>) -> PyResult<Vec<keys::Key>> {
    keys.into_iter()
        .map(|(k, v)| {
            let v = keys::from_py(&k, &v).map_err(value_error)?;
            Ok((k, v))
        })
        .collect()
}

/// Run one series as `silo run` would with the arguments `args`, with the
/// dotted `keys` set on the configuration before the flags; returns its
/// folder.
#[pyfunction]
#[pyo3(name = "run", signature = (args, keys, progress=None, warn=None, native_bar=false))]
fn py_run(
    py: Python<'_>,
    args: args::Keywords<'_>,
    keys: Vec<(String, Bound<'_, PyAny>)>,
    progress: Option<Bound<'_, PyAny>>,
    warn: Option<Bound<'_, PyAny>>,
    native_bar: bool,
) -> PyResult<String> {
    let keys = keys_of(keys)?;
    run::run(
        py,
        &args,
        &keys,
        progress.as_ref(),
        warn.as_ref(),
        native_bar,
    )
}

/// The resolved configuration `silo run` (with `keys`) would use with the
/// arguments `args`, as TOML text, and its warnings; nothing is written.
#[pyfunction]
fn configuration(
    args: args::Keywords<'_>,
    keys: Vec<(String, Bound<'_, PyAny>)>,
) -> PyResult<(String, Vec<String>)> {
    let keys = keys_of(keys)?;
    let (cfg, warnings) = run::configuration(&args, &keys)?;
    Ok((cfg.to_toml(), warnings))
}

/// Run a sweep as `silo sweep` would with the arguments `args`, with
/// `keys` set on its base; returns its report as JSON text.
#[pyfunction]
#[pyo3(name = "sweep", signature = (args, keys, progress=None, warn=None, native_bar=false))]
fn py_sweep(
    py: Python<'_>,
    args: args::Keywords<'_>,
    keys: Vec<(String, Bound<'_, PyAny>)>,
    progress: Option<Bound<'_, PyAny>>,
    warn: Option<Bound<'_, PyAny>>,
    native_bar: bool,
) -> PyResult<String> {
    let keys = keys_of(keys)?;
    sweep::sweep(
        py,
        &args,
        &keys,
        progress.as_ref(),
        warn.as_ref(),
        native_bar,
    )
}

/// Analyse as `silo analyze` would with the arguments `args`; returns the
/// report as JSON text and the terminal table.
#[pyfunction]
fn analyze(py: Python<'_>, args: args::Keywords<'_>) -> PyResult<(String, String)> {
    pictures::analyze(py, &args)
}

/// Snapshots as `silo snapshot` would with the arguments `args` (with
/// `keys` on the base configuration); returns the PNG's and the SVG's
/// paths.
#[pyfunction]
#[pyo3(signature = (args, keys, warn=None))]
fn snapshot(
    py: Python<'_>,
    args: args::Keywords<'_>,
    keys: Vec<(String, Bound<'_, PyAny>)>,
    warn: Option<Bound<'_, PyAny>>,
) -> PyResult<(String, String)> {
    let keys = keys_of(keys)?;
    pictures::snapshot(py, &args, &keys, warn.as_ref())
}

/// Where the sweep in `path` stands, as `silo sweep status` says it, with
/// what is left (the cost model fitted to `runs`, default the folder's
/// parent); returns JSON text.
#[pyfunction]
#[pyo3(signature = (path, runs=None))]
fn status(path: std::path::PathBuf, runs: Option<std::path::PathBuf>) -> PyResult<String> {
    use silo::cli::checks::Spelling;
    use silo::study::TaskState;
    let (st, left) = silo::cli::sweep::status_and_left(&path, runs.as_deref(), Spelling::Keyword)
        .map_err(value_error)?;
    let series: Vec<serde_json::Value> = st
        .series
        .iter()
        .map(|s| {
            let (state, detail) = s.state_and_detail_now();
            let (partial, held, waiting) = match &s.state {
                TaskState::Running {
                    partial, waiting, ..
                } => (partial.as_ref(), false, *waiting),
                TaskState::ToDo { partial, held, .. } => (partial.as_ref(), *held, 0),
                _ => (None, false, 0),
            };
            serde_json::json!({
                "task": s.index,
                "folder": s.folder,
                "outlet": s.outlet,
                "gravity": s.gravity,
                "state": state,
                "held": held,
                "waiting": waiting,
                "avalanches": s.avalanches,
                "replicas": s.replicas,
                "recorded": match s.state {
                    TaskState::Done { .. } => Some(s.avalanches),
                    _ => partial.map(|p| p.recorded),
                },
                "wall_seconds": partial.and_then(|p| p.wall_seconds),
                "detail": detail,
            })
        })
        .collect();
    let mut table = st.table();
    if let Some(l) = &left {
        table += &l.line();
    }
    let left = left.map(|l| {
        serde_json::json!({
            "core_hours": l.core_hours,
            "series": l.series,
            "uncosted": l.uncosted,
            "costliest": l.longest.as_ref().map(|x| &x.0),
            "costliest_core_hours": l.longest.as_ref().map(|x| x.1),
            "fitted": l.fitted,
            "results": l.results,
            "cores": l.cores,
            "wall_hours": l.cores.map(|c| l.wall_hours(c)),
        })
    });
    Ok(serde_json::json!({
        "path": st.dir,
        "series": series,
        "table": table,
        "left": left,
    })
    .to_string())
}

/// The terminal table of a `summary.json` (its text), as `silo run`
/// prints it; `None` when the text is not a summary of this version.
#[pyfunction]
fn summary_table(text: &str) -> Option<String> {
    serde_json::from_str::<silo::series::Summary>(text)
        .ok()
        .map(|s| silo::series::summary_table(&s))
}

/// The columns of `avalanches.csv` in order, each with its pandas dtype
/// (`int64`, `float64` or `bool`), read off the record's serialisation.
#[pyfunction]
fn avalanche_columns() -> Vec<(String, &'static str)> {
    let record = serde_json::to_value(silo_results::Avalanche::default()).unwrap_or_default();
    silo_results::avalanche::columns()
        .into_iter()
        .map(|c| {
            let dtype = match record.get(&c) {
                Some(serde_json::Value::Bool(_)) => "bool",
                Some(serde_json::Value::Number(n)) if !n.is_f64() => "int64",
                _ => "float64",
            };
            (c, dtype)
        })
        .collect()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(py_run, m)?)?;
    m.add_function(wrap_pyfunction!(configuration, m)?)?;
    m.add_function(wrap_pyfunction!(py_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(snapshot, m)?)?;
    m.add_function(wrap_pyfunction!(status, m)?)?;
    m.add_function(wrap_pyfunction!(summary_table, m)?)?;
    m.add_function(wrap_pyfunction!(avalanche_columns, m)?)?;
    m.add("__version__", silo::series::PROVENANCE.version)?;
    m.add("git_commit", silo::series::PROVENANCE.commit)?;
    Ok(())
}
