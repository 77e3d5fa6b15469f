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
    /// `Some(planned avalanches)` for a series still running or stopped
    /// (a sweep's `*.partial` folder or a run in progress, read with
    /// `--partial`): its statistics are interim.
    pub unfinished: Option<u64>,
}

/// Folders at depth 1..=MAX_DEPTH below `dir` that hold both `summary.json`
/// and `avalanches.csv`, sorted so the analysis is deterministic.
/// `dir/analysis` (our own output) is skipped, and a series folder is not
/// searched further.
pub fn find_series_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    find_dirs(dir, false)
}

/// As [`find_series_dirs`], with the unfinished series (a sweep's
/// `*.partial` folders, a run in progress: see
/// `silo_results::layout::unfinished_series`) too when `unfinished`.
fn find_dirs(dir: &Path, unfinished: bool) -> Result<Vec<PathBuf>> {
    let is_series = |p: &Path| {
        silo_results::layout::is_finished_series(p)
            || (unfinished
                && silo_results::layout::unfinished_series(p)
                    .is_some_and(|f| f == p || !silo_results::layout::is_finished_series(&f)))
    };
    fn walk(
        p: &Path,
        depth: usize,
        root: &Path,
        is_series: &dyn Fn(&Path) -> bool,
        out: &mut Vec<PathBuf>,
    ) -> Result<()> {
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
                walk(&e, depth + 1, root, is_series, out)?;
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
    walk(dir, 1, dir, &is_series, &mut out)?;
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

/// Loads every series below `dir`, and with `unfinished` the series still
/// running or stopped too (see [`load_unfinished`]). A folder that cannot
/// be used (bad file, no `outlet`/`gravity`) is skipped with a warning
/// rather than aborting the whole analysis.
pub fn load_sweep(
    dir: &Path,
    unfinished: bool,
    warnings: &mut Vec<String>,
) -> Result<Vec<SeriesData>> {
    let mut out = Vec::new();
    for folder in find_dirs(dir, unfinished)? {
        let rel = folder.strip_prefix(dir).unwrap_or(&folder).to_path_buf();
        let loaded = if silo_results::layout::is_finished_series(&folder) {
            load_finished(&folder, &rel)
        } else {
            load_unfinished(&folder, &rel)
        };
        match loaded {
            Ok(s) => out.push(s),
            Err(e) => warnings.push(format!("series {} skipped: {e:#}", rel.display())),
        }
    }
    Ok(out)
}

fn checked(outlet: f64, gravity: f64) -> Result<()> {
    if !(outlet > 0.0 && gravity > 0.0) {
        bail!("outlet = {outlet} and gravity = {gravity} must be positive");
    }
    Ok(())
}

fn load_finished(folder: &Path, rel: &Path) -> Result<SeriesData> {
    let summary = read_summary(&folder.join("summary.json"))?;
    let outlet = summary
        .outlet
        .ok_or_else(|| anyhow!("summary.json has no numeric `outlet`"))?;
    let gravity = summary
        .gravity
        .ok_or_else(|| anyhow!("summary.json has no numeric `gravity`"))?;
    checked(outlet, gravity)?;
    let avalanches = read_avalanches(&folder.join("avalanches.csv"))?;
    Ok(SeriesData {
        rel_path: rel.to_path_buf(),
        outlet,
        gravity,
        summary,
        avalanches,
        unfinished: None,
    })
}

/// An unfinished series: its parameters from `config.toml` (`silo.outlet`,
/// `protocol.gravity`, the planned `avalanches`), its avalanches so far from
/// the replicas' logs (`replicas/replica-KKK.csv`, in replica order, less a
/// row still being written). It is named as it will be once finished
/// (`D3_G10` for `D3_G10.partial`), so it joins its variant and sweep.
fn load_unfinished(folder: &Path, rel: &Path) -> Result<SeriesData> {
    use silo_results::layout::{CONFIG_FILE, REPLICAS_DIR};
    let path = folder.join(CONFIG_FILE);
    let text =
        fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let config: toml::Table =
        toml::from_str(&text).with_context(|| format!("{} is not valid TOML", path.display()))?;
    let number = |table: Option<&str>, key: &str| -> Result<f64> {
        let t = match table {
            Some(t) => config.get(t).and_then(toml::Value::as_table),
            None => Some(&config),
        };
        let v = t.and_then(|t| t.get(key));
        let name = table.map_or(key.to_string(), |t| format!("{t}.{key}"));
        v.and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            .ok_or_else(|| anyhow!("{} has no numeric `{name}`", path.display()))
    };
    let outlet = number(Some("silo"), "outlet")?;
    let gravity = number(Some("protocol"), "gravity")?;
    checked(outlet, gravity)?;
    let planned = number(None, "avalanches")?;
    let mut logs: Vec<PathBuf> = fs::read_dir(folder.join(REPLICAS_DIR))
        .with_context(|| format!("cannot list {}", folder.join(REPLICAS_DIR).display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    logs.sort();
    let mut avalanches = Vec::new();
    for log in logs {
        avalanches.extend(silo_results::avalanche::read_replica_log(&log)?);
    }
    let name = silo_results::layout::finished_name(rel).unwrap_or_else(|| rel.to_path_buf());
    Ok(SeriesData {
        rel_path: name,
        outlet,
        gravity,
        summary: Summary {
            outlet: Some(outlet),
            gravity: Some(gravity),
            ..Summary::default()
        },
        avalanches,
        unfinished: Some(planned as u64),
    })
}
