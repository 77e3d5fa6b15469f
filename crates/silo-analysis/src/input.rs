//! Reading a sweep directory: finding the series folders and parsing their
//! `summary.json` and `avalanches.csv`.
//!
//! The analysis never trusts the simulator's own summary statistics: every
//! number is recomputed from `avalanches.csv`. `summary.json` only supplies
//! the series' parameters (`outlet`, `gravity`) and values to cross-check.

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

/// `tau = sqrt(d/g)` in seconds for `d = 1 mm`, `g = 9.81 m/s^2` (MODEL.md §1).
/// Used only when `avalanches.csv` lacks `duration_s`.
pub const TAU_SECONDS: f64 = 0.010_096_375_546_923_3;

/// Largest `size` read from `avalanches.csv`: 2^53, the last integer every
/// size below which is exact in the number it is parsed as.
pub const MAX_SIZE: f64 = 9_007_199_254_740_992.0;

/// How deep below the sweep directory a series folder may sit.
pub const MAX_DEPTH: usize = 3;

/// The fields of `summary.json` the analysis uses. Everything but `outlet`
/// and `gravity` is optional; unknown fields are ignored.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Summary {
    pub outlet: Option<f64>,
    pub gravity: Option<f64>,
    pub avalanches: Option<f64>,
    pub mean_size: Option<f64>,
    pub mean_size_sem: Option<f64>,
    pub flow_rate_per_s: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    pub e_rest: Option<f64>,
}

/// One row of `avalanches.csv`. Optional columns (or empty cells) are `None`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Avalanche {
    pub replica: Option<i64>,
    pub index: Option<i64>,
    pub size: u64,
    pub transient: bool,
    pub arch_found: Option<bool>,
    pub duration_tau: Option<f64>,
    pub duration_s: Option<f64>,
    pub kinetic_energy: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    pub rotational_energy_mm2_s2: Option<f64>,
    pub pile_energy_mm2_s2: Option<f64>,
}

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
        p.join("summary.json").is_file() && p.join("avalanches.csv").is_file()
    }
    fn walk(p: &Path, depth: usize, root: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
        let mut entries: Vec<PathBuf> = fs::read_dir(p)
            .with_context(|| format!("cannot list {}", p.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_dir())
            .collect();
        entries.sort();
        for e in entries {
            if depth == 1 && e == root.join("analysis") {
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
        bail!("sweep directory {} does not exist", dir.display());
    }
    let mut out = Vec::new();
    walk(dir, 1, dir, &mut out)?;
    Ok(out)
}

/// Parses `summary.json`.
pub fn read_summary(path: &Path) -> Result<Summary> {
    let text =
        fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text)
        .with_context(|| format!("{} is not a valid summary object", path.display()))
}

fn parse_bool(s: &str) -> Option<bool> {
    match s.trim().to_ascii_lowercase().as_str() {
        "true" | "1" | "yes" => Some(true),
        "false" | "0" | "no" => Some(false),
        _ => None,
    }
}

/// Parses `avalanches.csv` by header name, so extra or reordered columns are
/// fine. `size` and `transient` are required; the rest may be missing or
/// empty.
pub fn read_avalanches(path: &Path) -> Result<Vec<Avalanche>> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(true)
        .from_path(path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    let headers = rdr.headers()?.clone();
    let col: HashMap<&str, usize> = headers.iter().enumerate().map(|(i, h)| (h, i)).collect();
    let need = |name: &str| -> Result<usize> {
        col.get(name)
            .copied()
            .ok_or_else(|| anyhow!("{}: missing column `{name}`", path.display()))
    };
    let c_size = need("size")?;
    let c_transient = need("transient")?;
    let opt = |name: &str| col.get(name).copied();
    let (c_rep, c_idx, c_arch) = (opt("replica"), opt("index"), opt("arch_found"));
    let (c_dt, c_ds) = (opt("duration_tau"), opt("duration_s"));
    let (c_ek, c_ekmm) = (opt("kinetic_energy"), opt("kinetic_energy_mm2_s2"));
    let (c_rot, c_pile) = (opt("rotational_energy_mm2_s2"), opt("pile_energy_mm2_s2"));

    let mut rows = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2; // header is line 1
        let rec = rec.with_context(|| format!("{}: line {line}", path.display()))?;
        let field = |c: Option<usize>| {
            c.and_then(|c| rec.get(c))
                .map(str::trim)
                .filter(|s| !s.is_empty())
        };
        let num = |c: Option<usize>, name: &str| -> Result<Option<f64>> {
            match field(c) {
                None => Ok(None),
                Some(s) => {
                    let v: f64 = s.parse().map_err(|_| {
                        anyhow!(
                            "{}: line {line}: `{name}` = {s:?} is not a number",
                            path.display()
                        )
                    })?;
                    // "NaN"/"inf" cells are treated like empty ones.
                    Ok(v.is_finite().then_some(v))
                }
            }
        };
        let size_txt = field(Some(c_size))
            .ok_or_else(|| anyhow!("{}: line {line}: empty `size`", path.display()))?;
        // Accept "12" and "12.0": some writers print integers as floats.
        let size_f: f64 = size_txt.parse().map_err(|_| {
            anyhow!(
                "{}: line {line}: `size` = {size_txt:?} is not a number",
                path.display()
            )
        })?;
        if size_f > MAX_SIZE {
            bail!(
                "{}: line {line}: `size` = {size_txt:?} is beyond any avalanche (above 2^53 grains, where sizes are no longer exact)",
                path.display()
            );
        }
        if !(size_f >= 0.0 && size_f.fract() == 0.0) {
            bail!(
                "{}: line {line}: `size` = {size_txt:?} is not a non-negative integer",
                path.display()
            );
        }
        let transient_txt = field(Some(c_transient)).unwrap_or("");
        let transient = parse_bool(transient_txt).ok_or_else(|| {
            anyhow!(
                "{}: line {line}: `transient` = {transient_txt:?} is not true/false",
                path.display()
            )
        })?;
        let mut a = Avalanche {
            replica: num(c_rep, "replica")?.map(|v| v as i64),
            index: num(c_idx, "index")?.map(|v| v as i64),
            size: size_f as u64,
            transient,
            arch_found: field(c_arch).and_then(parse_bool),
            duration_tau: num(c_dt, "duration_tau")?,
            duration_s: num(c_ds, "duration_s")?,
            kinetic_energy: num(c_ek, "kinetic_energy")?,
            kinetic_energy_mm2_s2: num(c_ekmm, "kinetic_energy_mm2_s2")?,
            rotational_energy_mm2_s2: num(c_rot, "rotational_energy_mm2_s2")?,
            pile_energy_mm2_s2: num(c_pile, "pile_energy_mm2_s2")?,
        };
        if a.duration_s.is_none() {
            a.duration_s = a.duration_tau.map(|t| t * TAU_SECONDS);
        }
        rows.push(a);
    }
    Ok(rows)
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
