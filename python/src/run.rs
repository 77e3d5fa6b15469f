//! `silo.run`: `silo run` step for step (`src/cli/run.rs`): the
//! configuration (file or defaults, then the dotted keys, then the flags),
//! its validation and the flags' checks before anything is written, the
//! folder, then `series::run_series_with` with the same outputs.

use crate::args::{check_checkpoint_every, check_stall_after, check_threads, parse, RunArgs};
use crate::keys::{self, Key};
use crate::watch::watched;
use crate::{call_warn, runtime_error, value_error};
use anyhow::{Context, Result};
use pyo3::prelude::*;
use silo::config::Config;
use silo::series::{self, RunOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// The configuration of a new run: the file's (or the defaults), with the
/// dotted keys, then the flags applied; and its folder.
pub fn fresh(args: &RunArgs, keys: &[Key]) -> Result<(Config, PathBuf)> {
    let mut cfg = match &args.config {
        Some(p) => Config::from_file(p)?,
        None => Config::default(),
    };
    if !keys.is_empty() {
        cfg = keys::apply(&cfg, keys)?;
    }
    args.overrides.apply(&mut cfg);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| series::fresh_run_dir(&cfg));
    Ok((cfg, out))
}

/// The configuration and folder of a resumed run: its own `config.toml`;
/// any parameter given with `resume` is refused.
fn resumed(args: &RunArgs, keys: &[Key], dir: &Path) -> Result<(Config, PathBuf)> {
    let with_parameters =
        args.overrides.any() || args.config.is_some() || args.out.is_some() || !keys.is_empty();
    let cfg = silo::cli::checks::resume_config(dir, with_parameters)?;
    Ok((cfg, dir.to_path_buf()))
}

/// The configuration a run would use and its warnings, writing nothing.
pub fn configuration(argv: &[String], keys: &[Key]) -> Result<(Config, Vec<String>)> {
    let args: RunArgs = parse(argv)?;
    let (cfg, _) = match &args.resume {
        Some(dir) => resumed(&args, keys, dir)?,
        None => fresh(&args, keys)?,
    };
    let warnings = cfg.validate()?;
    Ok((cfg.resolved(), warnings))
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

/// Run a series as `silo run` with the flags `argv` would, plus `keys`.
/// `progress(done, total)` is called on this thread whenever an avalanche
/// is counted; `warn(message)` for each warning of the configuration.
/// Returns the folder.
pub fn run(
    py: Python<'_>,
    argv: &[String],
    keys: &[Key],
    progress: Option<&Bound<'_, PyAny>>,
    warn: Option<&Bound<'_, PyAny>>,
    native_bar: bool,
) -> PyResult<String> {
    let args: RunArgs = parse(argv).map_err(value_error)?;
    let (cfg, out) = match &args.resume {
        Some(dir) => resumed(&args, keys, dir),
        None => fresh(&args, keys),
    }
    .map_err(value_error)?;
    let warnings = cfg.validate().map_err(|e| value_error(e.into()))?;
    call_warn(warn, &warnings)?;
    prepare(&args, &out).map_err(value_error)?;

    let interrupt = Arc::new(AtomicBool::new(false));
    let opts = RunOptions {
        progress: native_bar,
        threads: args.threads,
        resume: args.resume.is_some(),
        checkpoint_every_s: args.checkpoint_every,
        interrupt: Some(Arc::clone(&interrupt)),
        stall_after_s: args.stall_after,
    };
    let vtk = args.vtk_every.map(silo::pictures::VtkFrames::every);
    let snapshots = args.snapshots.then(silo::pictures::ClogSnapshots::maker);
    let pictures: Vec<&series::outputs::MakeOutput> =
        vtk.iter().chain(&snapshots).map(|m| &**m).collect();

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

/// The checks of the flags that are not configuration keys, then the
/// folder made ready, as `silo run` does them.
fn prepare(args: &RunArgs, out: &Path) -> Result<()> {
    check_checkpoint_every(args.checkpoint_every)?;
    check_stall_after(args.stall_after)?;
    check_threads("--threads", args.threads)?;
    if let Some(dir) = &args.resume {
        if series::has_results(dir) {
            anyhow::bail!(
                "{} holds a finished series (summary.json exists): nothing to resume",
                dir.display()
            );
        }
    } else {
        if args.out.is_none() {
            std::fs::create_dir_all("runs").context("cannot create ./runs")?;
        }
        series::prepare_out_dir(out, args.overwrite)?;
    }
    Ok(())
}
