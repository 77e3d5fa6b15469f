//! `silo.analyze` (`src/cli/analyze.rs`) and `silo.snapshot`
//! (`src/cli/snapshot.rs`).

use crate::args::{check_panels, check_parent, check_px, parse, AnalyzeArgs, SnapshotArgs};
use crate::keys::{self, Key};
use crate::watch::watched;
use crate::{call_warn, interrupted, runtime_error, value_error};
use anyhow::Result;
use pyo3::prelude::*;
use silo::cli::Overrides;
use silo::config::Config;
use silo::series::protocol::{Event, Replica};
use silo_render::{Frame, RenderOptions};
use std::sync::atomic::{AtomicBool, Ordering};

/// Analyse the folder as `silo analyze` does, with the GIL released.
/// Returns `analysis.json`'s report as JSON text and the terminal table.
pub fn analyze(py: Python<'_>, argv: &[String]) -> PyResult<(String, String)> {
    let a = parse::<AnalyzeArgs>(argv).map_err(value_error)?.cli;
    let opts = a.options();
    let report = py
        .detach(|| silo_analysis::analyze(&a.dir, &opts))
        .map_err(value_error)?;
    let json = serde_json::to_string(&report).map_err(|e| runtime_error(e.into()))?;
    Ok((json, report.summary_table()))
}

/// The configurations of a snapshot's panels, checked as `silo snapshot`
/// checks them, with their warnings.
fn panels(a: &SnapshotArgs, keys: &[Key]) -> Result<(Vec<Config>, Vec<String>)> {
    let mut base = match &a.config {
        Some(p) => Config::from_file(p)?,
        None => Config::default(),
    };
    if !keys.is_empty() {
        base = keys::apply(&base, keys)?;
    }
    check_px(a.width_px, a.height_px)?;
    check_panels("--outlets", a.outlets.len())?;
    check_parent("--out", &a.out)?;
    let (mut cfgs, mut warnings) = (vec![], vec![]);
    for &d in &a.outlets {
        let mut c = base.clone();
        Overrides {
            outlet: Some(d),
            gravity: Some(a.gravity),
            seed: Some(a.seed),
            ..Overrides::default()
        }
        .apply(&mut c);
        warnings.extend(c.validate()?);
        cfgs.push(c);
    }
    Ok((cfgs, warnings))
}

/// `pictures::first_clog`, stopping when `interrupt` is raised: the
/// replica of `cfg` run to its first clog, that moment's frame.
fn first_clog(cfg: &Config, interrupt: &AtomicBool) -> Result<Option<Frame>> {
    let mut r = Replica::new(cfg, 0, u64::MAX)?;
    r.keep_clogs = true;
    let mut steps = 0u64;
    loop {
        if let Some(Event::Avalanche(_)) = r.advance()? {
            let c = r.last_clog.take().expect("kept at the clog");
            return Ok(Some(silo::pictures::frame_at_clog(&r, &c)));
        }
        steps += 1;
        if steps.is_multiple_of(1000) && interrupt.load(Ordering::Relaxed) {
            return Ok(None);
        }
    }
}

/// Snapshots of clogged silos side by side, as `silo snapshot` writes
/// them (`STEM.png`, `STEM.svg`, `STEM.json`). Returns the PNG's and the
/// SVG's paths.
pub fn snapshot(
    py: Python<'_>,
    argv: &[String],
    keys: &[Key],
    warn: Option<&Bound<'_, PyAny>>,
) -> PyResult<(String, String)> {
    let a: SnapshotArgs = parse(argv).map_err(value_error)?;
    let (cfgs, warnings) = panels(&a, keys).map_err(value_error)?;
    call_warn(warn, &warnings)?;
    let interrupt = AtomicBool::new(false);
    let w = watched(
        py,
        &interrupt,
        || Ok(()),
        || -> Result<Option<_>> {
            let mut frames = vec![];
            for c in &cfgs {
                match first_clog(c, &interrupt)? {
                    Some(f) => frames.push(f),
                    None => return Ok(None),
                }
            }
            let mut opts = if a.linear {
                RenderOptions::sized(a.width_px, a.height_px)
            } else {
                RenderOptions::clogged(a.width_px, a.height_px)
            };
            opts.title = Some("Clogged silos: the blocking arch in red".into());
            let (png, svg) = silo::pictures::write_snapshot(&frames, &opts, &a.out)?;
            silo::pictures::write_frames_json(&frames, &a.out.with_extension("json"))?;
            Ok(Some((png, svg)))
        },
    );
    let result = w.outcome(py, |_| "interrupted: no snapshot written".into())?;
    match result.map_err(runtime_error)? {
        Some((png, svg)) => Ok((png.display().to_string(), svg.display().to_string())),
        None => Err(interrupted("interrupted: no snapshot written".into())),
    }
}
