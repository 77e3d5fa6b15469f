//! Reading a sweep directory: finding the series folders and parsing their
//! `summary.json` and `avalanches.csv`.
//!
//! The analysis never trusts the simulator's own summary statistics: every
//! number is recomputed from `avalanches.csv`. `summary.json` only supplies
//! the series' parameters (`outlet`, `gravity`) and values to cross-check.

use anyhow::{anyhow, bail, Context, Result};
use std::fs;
use std::path::{Path, PathBuf};

/// `tau` in seconds (the one of `silo_results::units`).
pub use silo_results::units::TAU_S as TAU_SECONDS;

/// Largest `size` read from `avalanches.csv`.
pub use silo_results::avalanche::MAX_SIZE;

/// How deep below the sweep directory a series folder may sit.
pub const MAX_DEPTH: usize = 3;

/// The fields of `summary.json` the analysis uses (the schema's lenient
/// view): everything but `outlet` and `gravity` is optional.
pub type Summary = silo_results::summary::Brief;

/// One row of `avalanches.csv` as the analysis reads it: the schema's
/// reader view, `None` where a file lacks a column.
pub type Avalanche = silo_results::avalanche::Row;

/// A series as read from disk.
#[derive(Debug, Clone)]
pub struct SeriesData {
    /// Folder of the series, relative to the sweep directory.
    pub rel_path: PathBuf,
    pub outlet: f64,
    pub gravity: f64,
    pub summary: Summary,
    pub avalanches: Vec<Avalanche>,
}

/// Folders at depth 1..=MAX_DEPTH below `dir` that hold both `summary.json`
/// and `avalanches.csv`, sorted so the analysis is deterministic.
/// `dir/analysis` (our own output) is skipped, and a series folder is not
/// searched further.
pub fn find_series_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    fn is_series(p: &Path) -> bool {
        silo_results::layout::is_finished_series(p)
    }
    fn walk(p: &Path, depth: usize, root: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
        let mut entries: Vec<PathBuf> = fs::read_dir(p)
            .with_context(|| format!("cannot list {}", p.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_dir())
            .collect();
        entries.sort();
        for e in entries {
            if depth == 1 && e == root.join(silo_results::layout::ANALYSIS_DIR) {
                continue;
            }
            if is_series(&e) {
                out.push(e);
            } else if depth < MAX_DEPTH {
                walk(&e, depth + 1, root, out)?;
            }
        }
        Ok(())
    }
    if !dir.is_dir() {
        let why = match dir.exists() {
            true => "is not a directory",
            false => "does not exist",
        };
        bail!("sweep directory {} {why}", dir.display());
    }
    let mut out = Vec::new();
    walk(dir, 1, dir, &mut out)?;
    Ok(out)
}

/// Parses `summary.json`.
pub fn read_summary(path: &Path) -> Result<Summary> {
    Summary::read(path)
}

/// Parses `avalanches.csv` by header name (see
/// `silo_results::avalanche::read_csv`): `size` and `transient` are
/// required, the rest may be missing or empty.
pub fn read_avalanches(path: &Path) -> Result<Vec<Avalanche>> {
    silo_results::avalanche::read_csv(path)
}

/// Loads every series below `dir`. A folder that cannot be used (bad file,
/// no `outlet`/`gravity`) is skipped with a warning rather than aborting the
/// whole analysis.
pub fn load_sweep(dir: &Path, warnings: &mut Vec<String>) -> Result<Vec<SeriesData>> {
    let mut out = Vec::new();
    for folder in find_series_dirs(dir)? {
        let rel = folder.strip_prefix(dir).unwrap_or(&folder).to_path_buf();
        let loaded = (|| -> Result<SeriesData> {
            let summary = read_summary(&folder.join("summary.json"))?;
            let outlet = summary
                .outlet
                .ok_or_else(|| anyhow!("summary.json has no numeric `outlet`"))?;
            let gravity = summary
                .gravity
                .ok_or_else(|| anyhow!("summary.json has no numeric `gravity`"))?;
            if !(outlet > 0.0 && gravity > 0.0) {
                bail!("outlet = {outlet} and gravity = {gravity} must be positive");
            }
            let avalanches = read_avalanches(&folder.join("avalanches.csv"))?;
            Ok(SeriesData {
                rel_path: rel.clone(),
                outlet,
                gravity,
                summary,
                avalanches,
            })
        })();
        match loaded {
            Ok(s) => out.push(s),
            Err(e) => warnings.push(format!("series {} skipped: {e:#}", rel.display())),
        }
    }
    Ok(out)
}
