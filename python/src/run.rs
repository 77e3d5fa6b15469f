//! `silo.run` and `silo.configuration`: `silo run`'s steps
//! (`silo::cli::run`: the plan, the folder, the options and the picture
//! outputs), with the dotted keys and Python's progress and Ctrl-C.

use crate::args::{parse, Keywords};
use crate::keys::Key;
use crate::watch::watched;
use crate::{call_warn, runtime_error, value_error};
use pyo3::prelude::*;
use silo::cli::checks::Spelling;
use silo::cli::run::{self as cli, Planned, RunArgs};
use silo::config::Config;
use silo::series;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// The arguments of `silo.run`, parsed as `silo run`'s flags.
fn args(kw: &Keywords<'_>) -> PyResult<RunArgs> {
    let mut args: RunArgs = parse(kw)?;
    args.spelling = Spelling::Keyword;
    Ok(args)
}

/// The configuration a run would use and its warnings, writing nothing.
pub fn configuration(kw: &Keywords<'_>, keys: &[Key]) -> PyResult<(Config, Vec<String>)> {
    let p = cli::plan(&args(kw)?, keys).map_err(value_error)?;
    Ok((p.cfg.resolved(), p.warnings))
}

/// Avalanches that count already recorded in the checkpoints of `out`.
fn checkpointed(out: &Path, cfg: &Config) -> u64 {
    let cfg = cfg.resolved();
    (0..cfg.replicas)
        .filter_map(|k| series::checkpoint::load(out, &cfg, k).ok().flatten())
        .map(|l| {
            l.state
                .records
                .iter()
                .filter(|a| cfg.protocol.include_transient || !a.transient)
                .count() as u64
        })
        .sum()
}

/// Run a series as `silo run` would with the keyword arguments `kw`, plus
/// `keys`. `progress(done, total)` is called on this thread whenever an
/// avalanche is counted; `warn(message)` for each warning of the
/// configuration. Returns the folder.
pub fn run(
    py: Python<'_>,
    kw: &Keywords<'_>,
    keys: &[Key],
    progress: Option<&Bound<'_, PyAny>>,
    warn: Option<&Bound<'_, PyAny>>,
    native_bar: bool,
) -> PyResult<String> {
    let args = args(kw)?;
    let Planned { cfg, out, warnings } = cli::plan(&args, keys).map_err(value_error)?;
    call_warn(warn, &warnings)?;
    cli::prepare(&args, &out).map_err(value_error)?;

    let interrupt = Arc::new(AtomicBool::new(false));
    let opts = cli::options(&args, native_bar, Arc::clone(&interrupt));
    let pictures = cli::pictures(&args);
    let pictures: Vec<&series::outputs::MakeOutput> = pictures.iter().map(|m| &**m).collect();

    let total = cfg.avalanches;
    let counted = AtomicU64::new(if opts.resume {
        checkpointed(&out, &cfg)
    } else {
        0
    });
    let mut shown = None;
    let poll = || -> PyResult<()> {
        let done = counted.load(Ordering::Relaxed).min(total);
        if let Some(cb) = progress {
            if shown != Some(done) {
                shown = Some(done);
                cb.call1((done, total))?;
            }
        }
        Ok(())
    };
    let w = watched(py, &interrupt, poll, || {
        series::run_series_with(
            &cfg,
            &out,
            &opts,
            &|| {
                counted.fetch_add(1, Ordering::Relaxed);
            },
            &pictures,
        )
    });
    let shown_out = out.display().to_string();
    let result = w.outcome(py, |result| match result {
            Ok(_) => format!("interrupted, but the series had finished: results in {shown_out}"),
            Err(_) => format!(
                "interrupted: checkpoint written in {shown_out}; continue with: silo.run(resume='{shown_out}')"
            ),
        })?;
    match result {
        Ok(_) => Ok(shown_out),
        Err(e) if e.downcast_ref::<series::Stalled>().is_some() => {
            Err(runtime_error(anyhow::anyhow!(
            "{e}\ncheckpoints are in {shown_out}; continue with: silo.run(resume='{shown_out}')"
        )))
        }
        Err(e) => Err(runtime_error(e)),
    }
}
