//! `silo.sweep`: `silo sweep` run here (`silo::cli::sweep`: the grid and
//! its checks, the options), with the dotted keys on its base, then
//! `study::run_sweep`.

use crate::args::{parse, Keywords};
use crate::keys::Key;
use crate::watch::watched;
use crate::{call_warn, runtime_error, value_error};
use pyo3::prelude::*;
use silo::cli::checks::Spelling;
use silo::cli::sweep::{self as cli, SweepArgs};
use silo::study::{self, Outcome};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Run the sweep; `progress(done, total)` counts finished series. Returns
/// the report as JSON text.
pub fn sweep(
    py: Python<'_>,
    kw: &Keywords<'_>,
    keys: &[Key],
    progress: Option<&Bound<'_, PyAny>>,
    warn: Option<&Bound<'_, PyAny>>,
    native_bar: bool,
) -> PyResult<String> {
    let mut args: SweepArgs = parse(kw)?;
    args.spelling = Spelling::Keyword;
    let out = args
        .out
        .clone()
        .ok_or_else(|| value_error(anyhow::anyhow!("a sweep needs an output folder (out)")))?;
    let (grid, warnings) = cli::grid(&args, keys).map_err(value_error)?;
    call_warn(warn, &warnings)?;
    let plan = grid.plan;
    let specs = plan.series().map_err(value_error)?;
    // The folder checked (and made) before any work, so that a refusal of
    // it is bad input; `run_sweep` checks it again, finding it ready.
    study::prepare_dir(&plan, &out).map_err(value_error)?;
    let interrupt = Arc::new(AtomicBool::new(false));
    let opts = cli::options(&args, native_bar, Arc::clone(&interrupt));
    let total = specs.len();
    let finished = |dir: &Path| {
        specs
            .iter()
            .filter(|s| silo_results::layout::is_finished_series(&dir.join(&s.folder)))
            .count()
    };
    let mut shown = None;
    let poll = || -> PyResult<()> {
        if let Some(cb) = progress {
            let done = finished(&out);
            if shown != Some(done) {
                shown = Some(done);
                cb.call1((done, total))?;
            }
        }
        Ok(())
    };
    let w = watched(py, &interrupt, poll, || {
        study::run_sweep(&plan, &out, &opts)
    });
    let result = w.outcome(py, |result| match result {
        Ok(_) => format!(
            "interrupted, but the sweep had finished: results in {}",
            out.display()
        ),
        Err(e) => format!("{e:#}"),
    })?;
    let report = result.map_err(runtime_error)?;
    let series: Vec<serde_json::Value> = report
        .series
        .iter()
        .zip(&specs)
        .map(|(r, s)| {
            let (outcome, message) = match &r.outcome {
                Outcome::Ran => ("ran", None),
                Outcome::Skipped => ("skipped", None),
                Outcome::Failed(m) => ("failed", Some(m.clone())),
                Outcome::Busy(m) => ("busy", Some(m.clone())),
                Outcome::Held => ("held", None),
            };
            serde_json::json!({
                "variant": s.variant,
                "outlet": r.outlet,
                "gravity": r.gravity,
                "folder": r.folder,
                "outcome": outcome,
                "message": message,
                "avalanches": r.avalanches,
                "mean_size": r.mean_size,
                "mean_size_sem": r.mean_size_sem,
                "grain_steps": r.grain_steps,
                "wall_seconds": r.wall_seconds,
            })
        })
        .collect();
    let json = serde_json::json!({
        "path": out.display().to_string(),
        "series": series,
        "run": report.run,
        "skipped": report.skipped,
        "held": report.held,
        "wall_seconds": report.wall_seconds,
        "grain_steps": report.grain_steps,
        "warnings": report.warnings,
        "table": report.table(),
    });
    Ok(json.to_string())
}
