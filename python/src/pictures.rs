//! `silo.analyze` (`silo::cli::analyze`) and `silo.snapshot`
//! (`silo::cli::snapshot`: its panels, checks and pictures), on a thread of
//! their own so that Ctrl-C stops them.

use crate::args::{parse, Keywords};
use crate::keys::Key;
use crate::watch::watched;
use crate::{call_warn, interrupted, runtime_error, value_error};
use anyhow::Result;
use pyo3::prelude::*;
use silo::cli::analyze::AnalyzeArgs;
use silo::cli::checks::Spelling;
use silo::cli::snapshot::{self as cli, SnapshotArgs};
use std::sync::atomic::AtomicBool;

/// Analyse the folder as `silo analyze` does. Returns `analysis.json`'s
/// report as JSON text and the terminal table. Ctrl-C stops it between
/// two of its steps.
pub fn analyze(py: Python<'_>, kw: &Keywords<'_>) -> PyResult<(String, String)> {
    let a: AnalyzeArgs = parse(kw)?;
    let opts = silo_analysis::AnalysisOptions {
        baseline_given_as: "baseline=",
        ..a.options()
    };
    let stop = AtomicBool::new(false);
    let w = watched(
        py,
        &stop,
        || Ok(()),
        || silo_analysis::analyze_until(&a.path, &opts, &stop),
    );
    let folder = a.path.join("analysis");
    let report = w
        .outcome(py, |result| match result {
            Ok(_) => format!(
                "interrupted, but the analysis had finished: results in {}",
                folder.display()
            ),
            Err(e) => match e.downcast_ref::<silo_analysis::Interrupted>() {
                Some(i) if i.written => format!(
                    "interrupted: {} holds part of this analysis (each file whole, the others an earlier analysis' or absent); silo.analyze again writes it all",
                    folder.display()
                ),
                _ => "interrupted: nothing written".into(),
            },
        })?
        .map_err(value_error)?;
    let json = serde_json::to_string(&report).map_err(|e| runtime_error(e.into()))?;
    Ok((json, report.summary_table()))
}

/// Snapshots of clogged silos side by side, as `silo snapshot` writes
/// them (`STEM.png`, `STEM.svg`, `STEM.json`). Returns the PNG's and the
/// SVG's paths.
pub fn snapshot(
    py: Python<'_>,
    kw: &Keywords<'_>,
    keys: &[Key],
    warn: Option<&Bound<'_, PyAny>>,
) -> PyResult<(String, String)> {
    let mut a: SnapshotArgs = parse(kw)?;
    a.spelling = Spelling::Keyword;
    let (cfgs, warnings) = cli::panels(&a, keys).map_err(value_error)?;
    call_warn(warn, &warnings)?;
    let stop = AtomicBool::new(false);
    let w = watched(
        py,
        &stop,
        || Ok(()),
        || -> Result<Option<_>> {
            let mut frames = vec![];
            for c in &cfgs {
                match silo::pictures::first_clog(c, &stop)? {
                    Some(f) => frames.push(f),
                    None => return Ok(None),
                }
            }
            cli::write(&a, &frames).map(Some)
        },
    );
    let result = w.outcome(py, |_| "interrupted: no snapshot written".into())?;
    match result.map_err(runtime_error)? {
        Some((png, svg)) => Ok((png.display().to_string(), svg.display().to_string())),
        None => Err(interrupted("interrupted: no snapshot written".into())),
    }
}
