//! What the probes (`clog_loads`, `energy_split`) share: their exit status,
//! their count arguments and how they read a series' configuration. A
//! folder without `main.rs`, so cargo does not take it for an example.

use anyhow::{Context, Result};
use silo::config::Config;
use std::path::Path;
use std::process::ExitCode;

/// `main`'s end: an error is printed with its causes, and the exit status
/// says whether the probe did what it was asked.
pub fn exit(result: Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// The argument `what` read as a positive integer.
pub fn positive(what: &str, s: &str) -> Result<u64> {
    s.parse()
        .ok()
        .filter(|&n: &u64| n > 0)
        .with_context(|| format!("{what} must be a positive integer, not {s:?}"))
}

/// The configuration in `path`, validated (as `silo run` would refuse it),
/// its warnings on stderr.
pub fn config(path: &str) -> Result<Config> {
    let cfg = Config::from_file(Path::new(path))?;
    for w in cfg.validate()? {
        eprintln!("warning: {w}");
    }
    Ok(cfg)
}
