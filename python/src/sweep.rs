//! `silo.sweep`: `silo sweep` run here (`src/cli/sweep.rs`): the plan from
//! the grid file and the flags (plus dotted keys on its base), its checks
//! and validation, then `study::run_sweep`.

use crate::args::{check_stall_after, check_threads, parse, SweepArgs};
use crate::keys::{self, Key, PER_SERIES_KEYS};
use crate::watch::watched;
use crate::{call_warn, runtime_error, value_error};
use anyhow::{bail, Result};
use pyo3::prelude::*;
use silo::study::{self, Outcome, SweepOptions, SweepPlan};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The plan `argv` and `keys` describe, validated, with its warnings.
fn plan(args: &SweepArgs, keys: &[Key]) -> Result<(SweepPlan, Vec<String>)> {
    let mut grid = args.plan.grid()?;
    if !keys.is_empty() {
        if let Some((k, _)) = keys
            .iter()
            .find(|(k, _)| PER_SERIES_KEYS.contains(&k.as_str()))
        {
            bail!("`{k}` is set per series by the sweep (outlets, gravities, avalanches, seed): it cannot be set on its base");
        }
        grid.plan.base = keys::apply(&grid.plan.base, keys)?;
    }
    check_threads("--jobs", args.jobs)?;
    check_stall_after(args.stall_after)?;
    let warnings = grid.plan.validate()?;
    Ok((grid.plan, warnings))
}

/// Run the sweep; `progress(done, total)` counts finished series. Returns
/// the report as JSON text.
pub fn sweep(
    py: Python<'_>,
    argv: &[String],
    keys: &[Key],
    progress: Option<&Bound<'_, PyAny>>,
    warn: Option<&Bound<'_, PyAny>>,
    native_bar: bool,
) -> PyResult<String> {
    let args: SweepArgs = parse(argv).map_err(value_error)?;
    let out = args
        .out
        .clone()
        .ok_or_else(|| value_error(anyhow::anyhow!("a sweep needs an output folder (out)")))?;
    let (plan, warnings) = plan(&args, keys).map_err(value_error)?;
    call_warn(warn, &warnings)?;
    let specs = plan.series().map_err(value_error)?;
    let interrupt = Arc::new(AtomicBool::new(false));
    let opts = SweepOptions {
        jobs: args.jobs,
        progress: native_bar,
        in_plan_order: args.in_plan_order,
        start_first: args.start_first.clone(),
        interrupt: Some(Arc::clone(&interrupt)),
        stall_after_s: args.stall_after,
    };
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
        "wall_seconds": report.wall_seconds,
        "grain_steps": report.grain_steps,
        "warnings": report.warnings,
        "table": report.table(),
    });
    Ok(json.to_string())
}
