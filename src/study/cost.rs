//! What a sweep will cost, before it runs (`silo sweep --plan`): a cost
//! model fitted to the finished series of a results folder, the expected
//! `<s>` of each point, and the avalanches and fills a target error needs.
//!
//! The model is in simulated time, which does not depend on the step: an
//! avalanche of `s` grains lasts
//!
//! ```text
//! T = W dt + a / sqrt(Gamma) + c + b s / (sqrt(Gamma) (D - 1)^1.5)
//! ```
//!
//! `W dt` is the clog window. `a / sqrt(Gamma)` is the part that goes as a
//! free-fall time (the flow starting and stopping, the fill). `c` is fixed
//! in tau: the pile's ringing after a clog, whose time is the contact's.
//! The last term is `s / Q`, with the flow rate of Beverloo's law. A series
//! costs `N T / dt` grain-steps per avalanche, its transient included.

use super::plan::{SeriesSpec, SweepPlan};
use crate::config::{Config, Numerics, ProtocolConfig};
use anyhow::{bail, Context, Result};
use silo_results::summary::Brief;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Deepest folder below the results folder searched for series
/// (`runs/<sweep>/series/<variant>/<point>`).
const MAX_DEPTH: usize = 4;
/// The fewest fills a point is planned with: its error includes their spread.
pub const MIN_FILLS: u32 = 4;
/// The fewest avalanches a fill is planned with.
const MIN_PER_FILL: u64 = 10;
/// The relative spread between fills assumed where the results folder has
/// no repeated series to measure it on.
pub const ASSUMED_FILL_SPREAD: f64 = 0.1;
/// A SLURM task's time limit over its predicted time.
const SLURM_MARGIN: f64 = 1.5;

/// One finished series of the results folder, as the plan reads it.
#[derive(Clone, Debug)]
pub struct Measured {
    pub path: PathBuf,
    pub config: Config,
    pub mean_size: f64,
    pub mean_size_sem: Option<f64>,
    pub avalanches: u64,
    pub avalanches_recorded: u64,
    pub grains_passed: u64,
    pub simulated_tau: f64,
    pub grain_steps: u64,
    /// What it cost, in core-seconds: its `core_seconds`, or for a series
    /// written before they were recorded, its `wall_seconds`.
    pub core_seconds: f64,
}

impl Measured {
    fn outlet(&self) -> f64 {
        self.config.silo.outlet
    }
    fn gravity(&self) -> f64 {
        self.config.protocol.gravity
    }
}

/// Every finished series below `root` (up to [`MAX_DEPTH`] levels) whose
/// `summary.json` records its cost and whose `config.toml` this version
/// reads. Series still running (`*.partial`) and analyses are skipped.
pub fn read_measured(root: &Path) -> Result<Vec<Measured>> {
    if !root.is_dir() {
        bail!(
            "no results folder {} to fit the cost model to (give one with --runs DIR)",
            root.display()
        );
    }
    let mut out = Vec::new();
    walk(root, 0, &mut out);
    out.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(out)
}

fn walk(dir: &Path, depth: usize, out: &mut Vec<Measured>) {
    if let Some(m) = read_one(dir) {
        out.push(m);
        return;
    }
    if depth >= MAX_DEPTH {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut dirs: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .filter(|p| {
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
            name.is_some_and(|n| {
                !n.ends_with(super::PARTIAL_SUFFIX) && n != "analysis" && n != "tasks"
            })
        })
        .collect();
    dirs.sort();
    for d in dirs {
        walk(&d, depth + 1, out);
    }
}

fn read_one(dir: &Path) -> Option<Measured> {
    let summary = dir.join(silo_results::layout::SUMMARY_FILE);
    let config = dir.join(silo_results::layout::CONFIG_FILE);
    if !summary.is_file() || !config.is_file() {
        return None;
    }
    let b = Brief::read(&summary).ok()?;
    let config = Config::from_file(&config).ok()?;
    let core_seconds = b.core_seconds.or(b.wall_seconds).filter(|w| *w > 0.0)?;
    Some(Measured {
        path: dir.to_path_buf(),
        mean_size: b.mean_size.filter(|s| s.is_finite())?,
        mean_size_sem: b.mean_size_sem.filter(|s| s.is_finite()),
        avalanches: b.avalanches?,
        avalanches_recorded: b.avalanches_recorded?,
        grains_passed: b.grains_passed?,
        simulated_tau: b.simulated_tau.filter(|t| *t > 0.0)?,
        grain_steps: b.grain_steps.filter(|g| *g > 0)?,
        core_seconds,
        config,
    })
}

/// The configuration with every key reset that changes neither `<s>` nor
/// the cost per simulated time, as far as measured: the seed, the counts,
/// the point, the numerics and the windows. Two series with equal physics
/// are the same model at their points.
fn physics(c: &Config) -> Config {
    let mut c = c.clone();
    c.seed = 0;
    c.avalanches = 0;
    c.replicas = 1;
    c.silo.outlet = 0.0;
    c.protocol.gravity = 1.0;
    c.numerics = Numerics::default();
    let p = ProtocolConfig::default();
    c.protocol.clog_window = p.clog_window;
    c.protocol.clog_window_time = None;
    c.protocol.settle_max_tau = None;
    c.protocol.avalanche_max_tau = None;
    c.protocol.energy_every = p.energy_every;
    c.protocol.include_transient = p.include_transient;
    c
}

/// [`physics`] with the protocol's readings that move `<s>` but not the
/// cost per simulated time reset too (the clog threshold, the removed
/// grains): the series one cost model fits. Where relocated grains go is
/// kept: grains put back at the top fall for `sqrt(2 h / Gamma)`, and at
/// `Gamma = 1e-3` that fall made a series cost 1.5 times the model's.
fn cost_physics(c: &Config) -> Config {
    let mut c = physics(c);
    let p = ProtocolConfig::default();
    c.protocol.rest_energy = p.rest_energy;
    c.protocol.removal = p.removal;
    c
}

/// The configuration less its seed and counts: series equal in it are
/// repeats of one another.
fn repeat_key(c: &Config) -> Config {
    let mut c = c.clone();
    c.seed = 0;
    c.avalanches = 0;
    c.replicas = 1;
    c
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// The cost model (module docs), fitted by least squares on the relative
/// error of each series' simulated time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostModel {
    /// `a` (tau at Gamma = 1, per avalanche).
    pub per_fall: f64,
    /// `c` (tau per avalanche).
    pub per_avalanche: f64,
    /// `b` (tau at Gamma = 1 and D - 1 = 1, per passing grain).
    pub per_grain: f64,
    /// Grain-steps per second of one core over the fitted series (their
    /// total grain-steps over their total wall time).
    pub rate: f64,
    /// Series fitted.
    pub series: usize,
}

/// `(D - 1)^1.5`, kept away from 0 for outlets of a grain or less.
fn beverloo(outlet: f64) -> f64 {
    (outlet - 1.0).max(0.5).powf(1.5)
}

impl CostModel {
    /// Fit to `series` (at least 3 of them); coefficients that come out
    /// negative are dropped (set to 0) and the rest refitted.
    pub fn fit(series: &[&Measured]) -> Option<Self> {
        if series.len() < 3 {
            return None;
        }
        // Rows: the simulated time less the clog windows, against the
        // three terms summed over the series' avalanches.
        let rows: Vec<([f64; 3], f64)> = series
            .iter()
            .map(|m| {
                let c = &m.config;
                let n = m.avalanches_recorded as f64;
                let root = c.protocol.gravity.sqrt();
                let window = n * c.window_steps() as f64 * c.dt();
                let x = [
                    n / root,
                    n,
                    m.grains_passed as f64 / (root * beverloo(c.silo.outlet)),
                ];
                (x, m.simulated_tau - window)
            })
            .collect();
        let mut active = [true; 3];
        let beta = loop {
            let beta = relative_least_squares(&rows, &active)?;
            match (0..3).find(|&j| active[j] && beta[j] < 0.0) {
                Some(j) => active[j] = false,
                None => break beta,
            }
        };
        let steps: f64 = series.iter().map(|m| m.grain_steps as f64).sum();
        let core: f64 = series.iter().map(|m| m.core_seconds).sum();
        Some(Self {
            per_fall: beta[0],
            per_avalanche: beta[1],
            per_grain: beta[2],
            rate: steps / core,
            series: series.len(),
        })
    }

    /// The simulated time of `avalanches` avalanches that pass `grains`
    /// grains in all (tau): the model of the module docs.
    fn tau(&self, c: &Config, avalanches: f64, grains: f64) -> f64 {
        let root = c.protocol.gravity.sqrt();
        let fixed = c.window_steps() as f64 * c.dt() + self.per_fall / root + self.per_avalanche;
        avalanches * fixed + self.per_grain * grains / (root * beverloo(c.silo.outlet))
    }

    /// Simulated time of one avalanche of `mean_size` grains (tau).
    pub fn tau_per_avalanche(&self, c: &Config, mean_size: f64) -> f64 {
        self.tau(c, 1.0, mean_size)
    }

    /// Grain-steps of one avalanche of `mean_size` grains.
    pub fn grain_steps_per_avalanche(&self, c: &Config, mean_size: f64) -> f64 {
        c.silo.grains as f64 * self.tau_per_avalanche(c, mean_size) / c.dt()
    }

    /// The grain-steps the model gives a finished series, from its own
    /// avalanches and passages: what the fit is judged on.
    pub fn grain_steps_of(&self, m: &Measured) -> f64 {
        let c = &m.config;
        let tau = self.tau(c, m.avalanches_recorded as f64, m.grains_passed as f64);
        c.silo.grains as f64 * tau / c.dt()
    }
}

/// `beta` minimising `sum((x . beta) / y - 1)^2` over `rows` `(x, y)`, with
/// the inactive coefficients held at 0: weighted least squares with
/// weights `1 / y^2`. `None` if singular.
fn relative_least_squares(rows: &[([f64; 3], f64)], active: &[bool; 3]) -> Option<[f64; 3]> {
    let idx: Vec<usize> = (0..3).filter(|&j| active[j]).collect();
    let weighted: Vec<(Vec<f64>, f64, f64)> = rows
        .iter()
        .filter(|(_, y)| *y > 0.0)
        .map(|(x, y)| (idx.iter().map(|&i| x[i]).collect(), *y, 1.0 / (y * y)))
        .collect();
    let fitted = weighted_least_squares(&weighted)?;
    let mut beta = [0.0; 3];
    for (&i, b) in idx.iter().zip(fitted) {
        beta[i] = b;
    }
    Some(beta)
}

/// The wall hours that `core_hours` take on `cores` cores, which a sweep
/// shares fill by fill: the core-hours over the cores, or the costliest
/// series (`longest` core-hours in `longest_fills` fills) over the cores
/// its fills can use, the longer.
pub fn wall_hours(core_hours: f64, longest: f64, longest_fills: u32, cores: usize) -> f64 {
    let cores = cores.max(1) as f64;
    let spread = cores.min(f64::from(longest_fills.max(1)));
    (core_hours / cores).max(longest / spread)
}

/// Where a point's expected `<s>` comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SizeSource {
    /// Finished series of the same physics at the point (how many).
    Series(usize),
    /// `ln <s> = a + b D^2` over the other outlets at the same gravity.
    FitAcrossOutlets,
    /// `ln <s> = a + b Gamma^0.5` over the other gravities at the same outlet.
    FitAcrossGravities,
    /// The study's form over every series of the physics: `ln <s> = a + b
    /// D^2 + (c + e D) Gamma^0.5` (`c + e D` the slope on `Gamma^0.5`,
    /// growing with `D`); `e = 0` unless two outlets at least are measured
    /// at two gravities.
    FitAcrossOutletsAndGravities,
    /// Nothing to go on: run a short pilot series first.
    Pilot,
}

impl std::fmt::Display for SizeSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SizeSource::Series(1) => write!(f, "a series"),
            SizeSource::Series(n) => write!(f, "{n} series"),
            SizeSource::FitAcrossOutlets => write!(f, "fit across D"),
            SizeSource::FitAcrossGravities => write!(f, "fit across Gamma"),
            SizeSource::FitAcrossOutletsAndGravities => write!(f, "fit across D, Gamma"),
            SizeSource::Pilot => write!(f, "pilot needed"),
        }
    }
}

/// The columns of a fit of `ln <s>` at outlet `d` and gravity `g`.
#[derive(Clone, Copy, PartialEq)]
enum Form {
    /// `1, D^2`.
    AcrossOutlets,
    /// `1, Gamma^0.5`.
    AcrossGravities,
    /// `1, D^2, Gamma^0.5`.
    Additive,
    /// `1, D^2, Gamma^0.5, D Gamma^0.5`.
    Study,
}

impl Form {
    fn columns(self, d: f64, g: f64) -> Vec<f64> {
        let r = g.sqrt();
        match self {
            Form::AcrossOutlets => vec![1.0, d * d],
            Form::AcrossGravities => vec![1.0, r],
            Form::Additive => vec![1.0, d * d, r],
            Form::Study => vec![1.0, d * d, r, d * r],
        }
    }
}

/// The expected `<s>` at `(outlet, gravity)` from `same` (series of the
/// point's physics), and where it comes from, first found of:
/// 1. the series at the point (their mean, weighted by avalanches);
/// 2. a fit across the outlets at the point's gravity, or across the
///    gravities at its outlet, where the point lies between them;
/// 3. the study's form fitted to every series (two outlets and two
///    gravities at least): outside the measured range a two-outlet line
///    at one gravity extrapolates worse than the whole grid;
/// 4. a fit at the point's gravity or outlet that extrapolates.
pub fn expected_size(outlet: f64, gravity: f64, same: &[&Measured]) -> (Option<f64>, SizeSource) {
    let here: Vec<&&Measured> = same
        .iter()
        .filter(|m| self::same(m.outlet(), outlet) && self::same(m.gravity(), gravity))
        .collect();
    if !here.is_empty() {
        let n: f64 = here.iter().map(|m| m.avalanches as f64).sum();
        let s = here
            .iter()
            .map(|m| m.mean_size * m.avalanches as f64)
            .sum::<f64>()
            / n;
        return (Some(s), SizeSource::Series(here.len()));
    }
    let positive: Vec<&&Measured> = same.iter().filter(|m| m.mean_size > 0.0).collect();
    let at_gravity: Vec<&&Measured> = positive
        .iter()
        .copied()
        .filter(|m| self::same(m.gravity(), gravity))
        .collect();
    let at_outlet: Vec<&&Measured> = positive
        .iter()
        .copied()
        .filter(|m| self::same(m.outlet(), outlet))
        .collect();
    let fit = |points: &[&&Measured], form: Form| -> Option<f64> {
        let rows: Vec<(Vec<f64>, f64, f64)> = points
            .iter()
            .map(|m| {
                (
                    form.columns(m.outlet(), m.gravity()),
                    m.mean_size.ln(),
                    m.avalanches as f64,
                )
            })
            .collect();
        let beta = weighted_least_squares(&rows)?;
        let ln = form
            .columns(outlet, gravity)
            .iter()
            .zip(&beta)
            .map(|(x, b)| x * b)
            .sum::<f64>();
        ln.exp().is_finite().then(|| ln.exp())
    };
    // The distinct values of `f` over `points`, ascending.
    let distinct = |points: &[&&Measured], f: &dyn Fn(&Measured) -> f64| {
        let mut v: Vec<f64> = points.iter().map(|m| f(m)).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| self::same(*a, *b));
        v
    };
    let outlets = distinct(&at_gravity, &|m| m.outlet());
    let gravities = distinct(&at_outlet, &|m| m.gravity());
    let between = |v: &[f64], x: f64| v.len() >= 2 && v[0] <= x && x <= v[v.len() - 1];
    let across_outlets = || {
        (outlets.len() >= 2)
            .then(|| fit(&at_gravity, Form::AcrossOutlets))
            .flatten()
            .map(|s| (Some(s), SizeSource::FitAcrossOutlets))
    };
    let across_gravities = || {
        (gravities.len() >= 2)
            .then(|| fit(&at_outlet, Form::AcrossGravities))
            .flatten()
            .map(|s| (Some(s), SizeSource::FitAcrossGravities))
    };
    let interpolated = if between(&outlets, outlet) {
        across_outlets()
    } else if between(&gravities, gravity) {
        across_gravities()
    } else {
        None
    };
    // The slope on `Gamma^0.5` varies with `D` where it is measured at two
    // outlets at least; else one slope for all.
    let sloped_outlets = distinct(&positive, &|m| m.outlet())
        .into_iter()
        .filter(|&d| {
            let at_d: Vec<&&Measured> = positive
                .iter()
                .copied()
                .filter(|m| self::same(m.outlet(), d))
                .collect();
            distinct(&at_d, &|m| m.gravity()).len() >= 2
        })
        .count();
    let whole = || {
        let study = (sloped_outlets >= 2).then(|| fit(&positive, Form::Study));
        let additive = || {
            let outlets = distinct(&positive, &|m| m.outlet()).len();
            let gravities = distinct(&positive, &|m| m.gravity()).len();
            (outlets >= 2 && gravities >= 2)
                .then(|| fit(&positive, Form::Additive))
                .flatten()
        };
        study
            .flatten()
            .or_else(additive)
            .map(|s| (Some(s), SizeSource::FitAcrossOutletsAndGravities))
    };
    interpolated
        .or_else(whole)
        .or_else(across_outlets)
        .or_else(across_gravities)
        .unwrap_or((None, SizeSource::Pilot))
}

/// Weighted least squares of `y` on the columns of `x` (rows `(x, y, w)`):
/// the normal equations, solved by Gaussian elimination with partial
/// pivoting. `None` if singular.
fn weighted_least_squares(rows: &[(Vec<f64>, f64, f64)]) -> Option<Vec<f64>> {
    let k = rows.first()?.0.len();
    if k == 0 || rows.len() < k {
        return None;
    }
    let mut a = vec![vec![0.0; k + 1]; k];
    for (x, y, w) in rows {
        for r in 0..k {
            for c in 0..k {
                a[r][c] += w * x[r] * x[c];
            }
            a[r][k] += w * x[r] * y;
        }
    }
    for col in 0..k {
        let pivot = (col..k).max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 * a[col][col].abs().max(1e-300) || a[pivot][col] == 0.0 {
            return None;
        }
        a.swap(col, pivot);
        let pivot_row = a[col].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r != col {
                let f = row[col] / pivot_row[col];
                for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= f * p;
                }
            }
        }
    }
    let beta: Vec<f64> = (0..k).map(|r| a[r][k] / a[r][r]).collect();
    beta.iter().all(|b| b.is_finite()).then_some(beta)
}

/// The relative spread between fills, `tau / <s>`, measured on the series
/// of `measured` that repeat one another (same configuration but their
/// seeds, at one point): the spread of their means beyond their standard
/// errors. `None` where no point has repeats.
pub fn fill_spread(measured: &[Measured]) -> Option<(f64, usize)> {
    let mut groups: Vec<(Config, Vec<&Measured>)> = Vec::new();
    for m in measured
        .iter()
        .filter(|m| m.mean_size > 0.0 && m.mean_size_sem.is_some())
    {
        let key = repeat_key(&m.config);
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.1.push(m),
            None => groups.push((key, vec![m])),
        }
    }
    let estimates: Vec<f64> = groups
        .iter()
        .filter(|g| g.1.len() >= 2)
        .map(|(_, g)| {
            let k = g.len() as f64;
            let mean = g.iter().map(|m| m.mean_size).sum::<f64>() / k;
            let between = g.iter().map(|m| (m.mean_size - mean).powi(2)).sum::<f64>() / (k - 1.0);
            let within = g
                .iter()
                .map(|m| m.mean_size_sem.unwrap_or(0.0).powi(2))
                .sum::<f64>()
                / k;
            (between - within) / (mean * mean)
        })
        .collect();
    if estimates.is_empty() {
        return None;
    }
    let r2 = estimates.iter().sum::<f64>() / estimates.len() as f64;
    Some((r2.max(0.0).sqrt(), estimates.len()))
}

/// The avalanches and fills that give `<s>` (expected `mean_size`) the
/// relative error `target` across fills whose means spread by `spread`
/// (relative): `(1 + 1/<s>) / n + spread^2 / k <= target^2` (a geometric
/// law's variance over its mean squared is `1 + 1/<s>`), with at least
/// [`MIN_FILLS`] fills, enough that the spread takes at most half the
/// budget, and `n` a multiple of `k`.
pub fn avalanches_needed(mean_size: f64, target: f64, spread: f64) -> (u64, u32) {
    let budget = target * target;
    let fills = ((2.0 * spread * spread / budget).ceil() as u32).max(MIN_FILLS);
    let left = budget - spread * spread / fills as f64;
    let per = (1.0 + 1.0 / mean_size.max(1e-3)) / left;
    let k = fills as u64;
    let n = (per.ceil() as u64).max(k * MIN_PER_FILL);
    (n.div_ceil(k) * k, fills)
}

/// The target errors: one for every outlet, and some for single outlets
/// (`D:E`). A point with none is costed with the grid's avalanches and
/// replicas.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Targets {
    pub all: Option<f64>,
    pub by_outlet: Vec<(f64, f64)>,
}

impl Targets {
    /// Parse the `--target-error` values: `E` or `D:E`.
    pub fn parse(values: &[String]) -> Result<Self> {
        let mut t = Targets::default();
        let check = |e: f64, v: &str| -> Result<f64> {
            if !(e.is_finite() && e > 0.0 && e < 1.0) {
                bail!("--target-error {v}: a relative error must be above 0 and below 1 (0.1 is 10 %)");
            }
            Ok(e)
        };
        for v in values {
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .with_context(|| format!("--target-error {v}: {s:?} is not a number"))
            };
            match v.split_once(':') {
                Some((d, e)) => {
                    let d = num(d)?;
                    t.by_outlet.push((d, check(num(e)?, v)?));
                }
                None => {
                    if t.all.is_some() {
                        bail!("--target-error {v}: one error for every outlet is given twice");
                    }
                    t.all = Some(check(num(v)?, v)?);
                }
            }
        }
        Ok(t)
    }

    /// The target at `outlet`, if any.
    pub fn at(&self, outlet: f64) -> Option<f64> {
        self.by_outlet
            .iter()
            .rev()
            .find(|(d, _)| same(*d, outlet))
            .map(|(_, e)| *e)
            .or(self.all)
    }
}

/// One point of the plan.
#[derive(Clone, Debug)]
pub struct PlannedPoint {
    pub folder: String,
    pub outlet: f64,
    pub gravity: f64,
    pub dt: f64,
    /// The contact's time over the step (where the contact has one).
    pub steps_per_contact: f64,
    pub mean_size: Option<f64>,
    pub source: SizeSource,
    pub grain_steps_per_avalanche: Option<f64>,
    pub core_seconds_per_avalanche: Option<f64>,
    pub target: Option<f64>,
    pub avalanches: Option<u64>,
    pub fills: Option<u32>,
    pub core_hours: Option<f64>,
}

/// The plan of a sweep's cost: its points, the model, the fill spread used.
#[derive(Clone, Debug)]
pub struct CostPlan {
    pub points: Vec<PlannedPoint>,
    pub model: Option<CostModel>,
    /// The relative spread between fills, and how many repeated points of
    /// the results folder measured it (0: assumed).
    pub spread: (f64, usize),
    pub results: PathBuf,
    pub measured: usize,
}

/// Options of the cost plan besides the sweep's plan.
#[derive(Clone, Debug)]
pub struct CostOptions {
    pub targets: Targets,
    /// The results folder whose series the model is fitted to.
    pub results: PathBuf,
    /// Grain-steps per second of one core; default: the fitted series'.
    pub rate: Option<f64>,
    /// The relative spread between fills; default: measured, or assumed.
    pub spread: Option<f64>,
}

/// The cost plan of `plan`: runs nothing and writes nothing.
pub fn plan_cost(plan: &SweepPlan, opts: &CostOptions) -> Result<CostPlan> {
    let specs = plan.series()?;
    let measured = read_measured(&opts.results)?;
    let spread = match opts.spread {
        Some(r) => (r, 0),
        None => fill_spread(&measured).unwrap_or((ASSUMED_FILL_SPREAD, 0)),
    };
    // One model per physics of cost among the planned series (usually one).
    let mut models: Vec<(Config, Option<CostModel>)> = Vec::new();
    let mut first_model = None;
    let mut points = Vec::new();
    for spec in &specs {
        let key = cost_physics(&spec.config);
        let model = match models.iter().find(|m| m.0 == key) {
            Some(m) => m.1,
            None => {
                let same: Vec<&Measured> = measured
                    .iter()
                    .filter(|m| cost_physics(&m.config) == key)
                    .collect();
                let mut model = CostModel::fit(&same);
                if let (Some(m), Some(rate)) = (model.as_mut(), opts.rate) {
                    m.rate = rate;
                }
                models.push((key, model));
                model
            }
        };
        first_model = first_model.or(model);
        points.push(plan_point(spec, &measured, model, spread.0, &opts.targets));
    }
    Ok(CostPlan {
        points,
        model: first_model,
        spread,
        results: opts.results.clone(),
        measured: measured.len(),
    })
}

fn plan_point(
    spec: &SeriesSpec,
    measured: &[Measured],
    model: Option<CostModel>,
    spread: f64,
    targets: &Targets,
) -> PlannedPoint {
    let c = &spec.config;
    let key = physics(c);
    let same: Vec<&Measured> = measured
        .iter()
        .filter(|m| physics(&m.config) == key)
        .collect();
    let (mean_size, source) = expected_size(spec.outlet, spec.gravity, &same);
    let steps = model
        .zip(mean_size)
        .map(|(m, s)| m.grain_steps_per_avalanche(c, s));
    let seconds = steps.zip(model).map(|(g, m)| g / m.rate);
    let target = targets.at(spec.outlet);
    // Without a target, the series as the grid has it.
    let need = match target {
        Some(e) => mean_size.map(|s| avalanches_needed(s, e, spread)),
        None => Some((c.avalanches, c.replicas)),
    };
    // The fills' transients are avalanches too.
    let core_hours = seconds
        .zip(need)
        .map(|(t, (n, k))| t * (n + k as u64) as f64 / 3600.0);
    PlannedPoint {
        folder: spec.folder.clone(),
        outlet: spec.outlet,
        gravity: spec.gravity,
        dt: c.dt(),
        steps_per_contact: c.step_time().value() / c.dt(),
        mean_size,
        source,
        grain_steps_per_avalanche: steps,
        core_seconds_per_avalanche: seconds,
        target,
        avalanches: need.map(|n| n.0),
        fills: need.map(|n| n.1),
        core_hours,
    }
}

/// `H:MM:SS` of `seconds`, rounded up to the minute.
fn hms(seconds: f64) -> String {
    let minutes = (seconds / 60.0).ceil().max(1.0) as u64;
    format!("{}:{:02}:00", minutes / 60, minutes % 60)
}

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map(f).unwrap_or_else(|| "-".into())
}

impl CostPlan {
    /// Total core-hours of the points that could be costed.
    pub fn core_hours(&self) -> f64 {
        self.points
            .iter()
            .filter_map(|p| p.core_hours)
            .fold(0.0, |a, b| a + b)
    }

    /// The table and the totals, as `silo sweep --plan` prints them, for
    /// `jobs` series at once here.
    pub fn table(&self, jobs: usize) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<40} {:>5} {:>7} {:>9} {:>6} {:>9} {:<20} {:>9} {:>8} {:>5} {:>10} {:>5} {:>9}",
            "series",
            "D",
            "Gamma",
            "dt",
            "t_c/dt",
            "<s>",
            "source",
            "Mgs/aval",
            "core-s",
            "E",
            "avalanches",
            "fills",
            "core-h"
        );
        for p in &self.points {
            let _ = writeln!(
                s,
                "{:<40} {:>5} {:>7} {:>9.3e} {:>6.1} {:>9} {:<20} {:>9} {:>8} {:>5} {:>10} {:>5} {:>9}",
                p.folder,
                p.outlet,
                p.gravity,
                p.dt,
                p.steps_per_contact,
                opt(p.mean_size, |v| format!("{v:.4}")),
                p.source.to_string(),
                opt(p.grain_steps_per_avalanche, |v| format!("{:.0}", v / 1e6)),
                opt(p.core_seconds_per_avalanche, |v| format!("{v:.1}")),
                opt(p.target, |v| format!("{v}")).replace('-', "grid"),
                p.avalanches.map_or("-".into(), |n| n.to_string()),
                p.fills.map_or("-".into(), |n| n.to_string()),
                opt(p.core_hours, |v| format!("{v:.2}")),
            );
        }
        let total = self.core_hours();
        let costed: Vec<&PlannedPoint> = self
            .points
            .iter()
            .filter(|p| p.core_hours.is_some())
            .collect();
        let longest = costed
            .iter()
            .filter_map(|p| p.core_hours)
            .fold(0.0, f64::max);
        let _ = writeln!(s);
        match &self.model {
            Some(m) => {
                let _ = writeln!(
                    s,
                    "cost model ({} series of {}): T = W dt + {:.3} / Gamma^0.5 + {:.3} + {:.4} s / (Gamma^0.5 (D - 1)^1.5) tau an avalanche; {:.3e} grain-steps/s a core",
                    m.series,
                    self.results.display(),
                    m.per_fall,
                    m.per_avalanche,
                    m.per_grain,
                    m.rate
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "cost model: fewer than 3 finished series of this physics under {}: run pilots first",
                    self.results.display()
                );
            }
        }
        let _ = writeln!(
            s,
            "fill spread: {:.3} of <s> between fills ({})",
            self.spread.0,
            match self.spread.1 {
                0 => "assumed, or given".to_string(),
                n => format!("measured on {n} repeated points"),
            }
        );
        let pilots = self.points.len() - costed.len();
        let _ = writeln!(
            s,
            "total: {} series, {:.1} core-hours{}",
            self.points.len(),
            total,
            if pilots > 0 {
                format!(" ({pilots} not costed: pilot or target needed)")
            } else {
                String::new()
            }
        );
        let jobs = jobs.max(1);
        let longest_fills = costed
            .iter()
            .filter(|p| p.core_hours == Some(longest))
            .find_map(|p| p.fills)
            .unwrap_or(1)
            .max(1);
        let spread = longest_fills.min(jobs as u32);
        let _ = writeln!(
            s,
            "here, --jobs {jobs}: about {:.1} wall hours (the longest series, {longest:.1} core-hours in {longest_fills} fills, on up to {spread} cores)",
            wall_hours(total, longest, longest_fills, jobs),
        );
        if let Some(fills) = costed.iter().filter_map(|p| p.fills).max() {
            let _ = writeln!(
                s,
                "SLURM: an array of {} tasks; with --cpus-per-task {fills} (one core a fill) give --time {} ({SLURM_MARGIN} x the longest task)",
                self.points.len(),
                hms(SLURM_MARGIN * longest * 3600.0 / fills as f64)
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A finished series at `(d, g)` with `<s> = s` over `n` avalanches.
    fn series(d: f64, g: f64, s: f64, n: u64) -> Measured {
        let mut config = Config::default();
        config.silo.outlet = d;
        config.protocol.gravity = g;
        Measured {
            path: PathBuf::from(format!("D{d}_G{g}")),
            config,
            mean_size: s,
            mean_size_sem: None,
            avalanches: n,
            avalanches_recorded: n,
            grains_passed: 0,
            simulated_tau: 1.0,
            grain_steps: 1,
            core_seconds: 1.0,
        }
    }

    /// The study's form: `<s0> = exp(-0.1 + 0.37 D^2)` and a slope on
    /// `Gamma^0.5` of `0.25 (D - 2.2)`, growing with `D`.
    fn law(d: f64, g: f64) -> f64 {
        (-0.1 + 0.37 * d * d + 0.25 * (d - 2.2) * g.sqrt()).exp()
    }

    fn expect(d: f64, g: f64, measured: &[Measured]) -> (Option<f64>, SizeSource) {
        let refs: Vec<&Measured> = measured.iter().collect();
        expected_size(d, g, &refs)
    }

    fn close(a: Option<f64>, b: f64) -> bool {
        a.is_some_and(|a| (a / b - 1.0).abs() < 1e-9)
    }

    #[test]
    fn the_series_at_the_point_give_their_mean_weighted_by_avalanches() {
        let m = [series(3.0, 1.0, 20.0, 30), series(3.0, 1.0, 40.0, 10)];
        let (s, source) = expect(3.0, 1.0, &m);
        assert_eq!(source, SizeSource::Series(2));
        assert!(close(s, 25.0), "{s:?}");
    }

    #[test]
    fn a_point_between_two_outlets_is_read_off_the_line_at_its_gravity() {
        // Only this gravity: the line through D = 2.5 and 4 in D^2.
        let m = [
            series(2.5, 1.0, law(2.5, 1.0), 100),
            series(4.0, 1.0, law(4.0, 1.0), 100),
        ];
        let (s, source) = expect(3.0, 1.0, &m);
        assert_eq!(source, SizeSource::FitAcrossOutlets);
        let line = (law(2.5, 1.0).ln()
            + (law(4.0, 1.0) / law(2.5, 1.0)).ln() * (9.0 - 6.25) / (16.0 - 6.25))
            .exp();
        assert!(close(s, line), "{s:?} against {line}");
    }

    /// The bias this ladder fixes: at D = 5 a line through two outlets at
    /// one gravity missed the slope's growth with D, where the grid knows it.
    #[test]
    fn beyond_the_outlets_of_its_gravity_a_point_takes_the_fit_of_the_whole_grid() {
        let mut m = vec![];
        for d in [2.5, 3.0, 3.5, 4.0] {
            for g in [0.01, 1.0, 10.0] {
                m.push(series(d, g, law(d, g), 128));
            }
        }
        // At the point's gravity, two outlets only.
        m.push(series(2.5, 3.0, law(2.5, 3.0), 128));
        m.push(series(3.0, 3.0, law(3.0, 3.0), 128));
        let truth = law(5.0, 3.0);
        let (s, source) = expect(5.0, 3.0, &m);
        assert_eq!(source, SizeSource::FitAcrossOutletsAndGravities);
        assert!(close(s, truth), "{s:?} against {truth}");
        // The two-outlet line alone misses by far more than that.
        let (line, source) = expect(5.0, 3.0, &m[12..]);
        assert_eq!(source, SizeSource::FitAcrossOutlets);
        assert!(
            line.is_some_and(|l| (l / truth - 1.0).abs() > 0.2),
            "{line:?}"
        );
    }

    #[test]
    fn with_one_gravity_only_a_point_beyond_the_outlets_is_extrapolated_along_d() {
        let m = [
            series(2.5, 1.0, law(2.5, 1.0), 100),
            series(3.0, 1.0, law(3.0, 1.0), 100),
        ];
        let (s, source) = expect(4.0, 1.0, &m);
        assert_eq!(source, SizeSource::FitAcrossOutlets);
        assert!(s.is_some_and(|s| s > law(3.0, 1.0)), "{s:?}");
    }

    #[test]
    fn one_point_elsewhere_is_not_enough_to_plan_another() {
        let m = [series(3.0, 1.0, 30.0, 100)];
        assert_eq!(expect(4.0, 3.0, &m), (None, SizeSource::Pilot));
        assert_eq!(expect(4.0, 3.0, &[]), (None, SizeSource::Pilot));
    }
}
