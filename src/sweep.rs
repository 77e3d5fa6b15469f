//! A sweep: one clogging series for every `(D, Gamma)` of a grid, run in
//! parallel into one folder, resumable.
//!
//! ```text
//! DIR/sweep.toml              the plan (a valid grid file: it resumes the sweep)
//! DIR/series/D3_G0.1/         one finished series: config.toml, avalanches.csv, summary.json
//! DIR/series/D3_G0.1.partial/ a series being run (renamed when finished)
//! ```
//!
//! A plan with variants (`--vary`, `--variant`, `[vary]`, `[[variant]]`)
//! runs every `(D, Gamma)` once per variant of the base configuration, each
//! into `DIR/series/<variant>/D3_G0.1/`, where `<variant>` is `baseline` or
//! the variant's difference from the base (`contact.damping=reduced_mass`,
//! `silo.grains=1050,silo.width=30`). The same `(D, Gamma)` has the same seed
//! in every variant, so variants start from the same random fill wherever
//! the varied key does not change the fill.
//!
//! A series is written into `<name>.partial` and renamed to `<name>` when
//! `summary.json` is written, so a folder `series/<name>` holding
//! `summary.json` is always complete. A later run of the same plan skips the
//! finished series and redoes the others from scratch; a different plan in
//! the same folder is refused.
//!
//! Each series gets its own seed (see [`series_seed`]) and runs
//! single-threaded with its replicas from its config, so its results depend
//! on nothing but its `config.toml`: not on the order series run in, nor on
//! the number of jobs, and `silo run --config series/<name>/config.toml`
//! repeats it exactly.

use crate::config::Config;
use crate::series::{self, RunOptions, CONFIG_FILE, SUMMARY_FILE};
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// The plan of a sweep, as written to `DIR/sweep.toml`.
pub const PLAN_FILE: &str = "sweep.toml";
/// Folder of the series inside the sweep folder.
pub const SERIES_DIR: &str = "series";
/// Suffix of the folder a series is written into until it is finished.
pub const PARTIAL_SUFFIX: &str = ".partial";

/// The grid of a sweep and the configuration shared by its series.
///
/// In `base`, the keys `seed`, `avalanches`, `silo.outlet` and
/// `protocol.gravity` are replaced per series (so a run's `config.toml` can
/// serve as a base); every other key applies to all series. Leave
/// `numerics.dt` and `protocol.settle_max_tau` unset to let them follow
/// each series' gravity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepPlan {
    /// Outlet widths `D` (grain diameters).
    pub outlets: Vec<f64>,
    /// Gravities `Gamma` (units of g).
    pub gravities: Vec<f64>,
    /// Avalanches per series.
    #[serde(default = "default_avalanches")]
    pub avalanches: u64,
    /// Seed of the sweep; each series derives its own from it.
    #[serde(default = "default_seed")]
    pub seed: u64,
    #[serde(default)]
    pub base: Config,
    /// Dotted configuration keys to vary, each with its values.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub vary: BTreeMap<String, Vec<toml::Value>>,
    /// Variants that set several keys at once (tables of dotted keys).
    #[serde(default, rename = "variant", skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<toml::Table>,
    /// How `vary` combines its keys.
    #[serde(default)]
    pub design: Design,
}

impl Default for SweepPlan {
    /// An empty grid on the default configuration.
    fn default() -> Self {
        Self {
            outlets: vec![],
            gravities: vec![],
            avalanches: default_avalanches(),
            seed: default_seed(),
            base: Config::default(),
            vary: BTreeMap::new(),
            variants: vec![],
            design: Design::Ofat,
        }
    }
}

/// How the values of `vary` are combined into variants.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// One factor at a time: the baseline, plus each value of each key alone.
    #[default]
    Ofat,
    /// The full product of every key's values, the base's value included.
    Full,
}

/// Name of the variant that changes nothing.
pub const BASELINE: &str = "baseline";

/// Keys set per series by the grid: a variant may not set them.
const PER_SERIES_KEYS: [&str; 4] = ["seed", "avalanches", "silo.outlet", "protocol.gravity"];

/// One configuration of a sweep's base, with its name.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// [`BASELINE`], or its difference from the base: `key=value` pairs in
    /// key order, joined by commas.
    pub name: String,
    /// The base with the variant's keys set.
    pub config: Config,
}

/// A TOML value as it appears in a variant's name: strings bare, floats in
/// Rust's shortest round-tripping form.
fn value_name(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f:?}"),
        other => other.to_string(),
    }
}

/// Parse one value typed on the command line: a TOML value (`30`, `1e-8`,
/// `true`, `"text"`) or, failing that, a bare string (`reduced_mass`).
pub fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

/// `KEY=V1,V2,...` of `--vary`.
pub fn parse_vary(arg: &str) -> Result<(String, Vec<toml::Value>)> {
    let Some((key, values)) = arg.split_once('=') else {
        bail!("--vary {arg:?}: expected KEY=V1,V2,... (e.g. contact.damping=reduced_mass)");
    };
    let values: Vec<toml::Value> = values
        .split(',')
        .filter(|v| !v.trim().is_empty())
        .map(|v| parse_value(v.trim()))
        .collect();
    if values.is_empty() {
        bail!("--vary {arg:?}: no value given for `{key}`");
    }
    Ok((key.trim().to_string(), values))
}

/// `KEY=V KEY2=V2 ...` of `--variant`.
pub fn parse_variant(arg: &str) -> Result<toml::Table> {
    let mut t = toml::Table::new();
    for item in arg.split_whitespace() {
        let Some((key, value)) = item.split_once('=') else {
            bail!("--variant {arg:?}: expected KEY=VALUE pairs separated by spaces, got {item:?}");
        };
        if t.insert(key.to_string(), parse_value(value)).is_some() {
            bail!("--variant {arg:?} sets `{key}` twice");
        }
    }
    if t.is_empty() {
        bail!("--variant {arg:?}: no KEY=VALUE given");
    }
    Ok(t)
}

/// Flatten a table of (possibly nested) keys into dotted keys.
fn flatten(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(t, &key, out),
            v => out.push((key, v.clone())),
        }
    }
}

/// `base` with the dotted keys of `sets` replaced. Unknown keys, keys the
/// grid sets per series, and values of the wrong type are refused by name.
fn apply(base: &Config, sets: &[(String, toml::Value)]) -> Result<Config> {
    let known = toml::Value::try_from(Config::default().resolved()).expect("a config serialises");
    let mut value = toml::Value::try_from(base).expect("a config serialises");
    for (key, v) in sets {
        if PER_SERIES_KEYS.contains(&key.as_str()) {
            bail!("`{key}` is set per series by the grid (outlets, gravities, avalanches, seed): it cannot be varied");
        }
        let path: Vec<&str> = key.split('.').collect();
        let mut k = &known;
        for p in &path {
            k = match k.as_table().and_then(|t| t.get(*p)) {
                Some(k) => k,
                None => bail!("unknown configuration key `{key}` (see the config.toml a run writes for every key)"),
            };
        }
        if k.is_table() {
            bail!("`{key}` is a table, not a configuration key: name one of its keys (`{key}.<name>`)");
        }
        // An integer typed for a real-valued key (`silo.width=30`) is that real.
        let v = match (k, v) {
            (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(*i as f64),
            _ => v.clone(),
        };
        if let toml::Value::String(s) = &v {
            if s.contains('/') || s.contains('\\') {
                bail!(
                    "`{key}` = {s:?}: a value may not contain a path separator (it names a folder)"
                );
            }
        }
        let mut t = value.as_table_mut().expect("a config is a table");
        for p in &path[..path.len() - 1] {
            t = t
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .expect("known keys have tables where the defaults do");
        }
        t.insert(path[path.len() - 1].to_string(), v);
    }
    value
        .try_into::<Config>()
        .map_err(|e| anyhow::anyhow!("{}", e.message()))
}

fn default_avalanches() -> u64 {
    Config::default().avalanches
}

fn default_seed() -> u64 {
    Config::default().seed
}

/// A grid file: the plan and, optionally, `jobs` (which changes no result,
/// so it is not part of the plan).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GridFile {
    outlets: Vec<f64>,
    gravities: Vec<f64>,
    #[serde(default = "default_avalanches")]
    avalanches: u64,
    #[serde(default = "default_seed")]
    seed: u64,
    #[serde(default)]
    base: Config,
    #[serde(default)]
    vary: BTreeMap<String, Vec<toml::Value>>,
    #[serde(default)]
    variant: Vec<toml::Table>,
    #[serde(default)]
    design: Design,
    jobs: Option<usize>,
}

/// One series of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesSpec {
    /// Name of its variant ([`BASELINE`] in a plan without variants).
    pub variant: String,
    /// Outlet width `D`.
    pub outlet: f64,
    /// Gravity `Gamma`.
    pub gravity: f64,
    /// Folder relative to the sweep folder, e.g. `series/D3_G0.1`.
    pub folder: String,
    /// The complete, resolved configuration: exactly the `config.toml` the
    /// series writes.
    pub config: Config,
}

/// The seed of the series `(D, Gamma)` of a sweep with seed `seed`.
///
/// SplitMix64 finalisers chained over the sweep seed, then the IEEE bits of
/// `D`, then those of `Gamma`: deterministic on every machine, independent of
/// the grid's other values and of its order, and different for neighbouring
/// values. The top bit is dropped because TOML integers are signed 64-bit,
/// and the seed must be written to `config.toml`.
pub fn series_seed(seed: u64, outlet: f64, gravity: f64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    mix(mix(mix(seed) ^ outlet.to_bits()) ^ gravity.to_bits()) >> 1
}

/// The folder of the series `(D, Gamma)`: Rust's shortest `{}` form of each
/// number, which round-trips, so distinct values give distinct names.
pub fn series_folder(outlet: f64, gravity: f64) -> String {
    format!("{SERIES_DIR}/D{outlet}_G{gravity}")
}

impl SweepPlan {
    /// Read a grid file: the plan, and its `jobs` if it sets one. Unknown
    /// keys (in the grid or in `[base]`) are errors.
    pub fn from_toml_file(path: &Path) -> Result<(Self, Option<usize>)> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read grid {}", path.display()))?;
        Self::from_toml_str(&text).with_context(|| format!("malformed grid {}", path.display()))
    }

    /// [`SweepPlan::from_toml_file`] on text.
    pub fn from_toml_str(text: &str) -> Result<(Self, Option<usize>)> {
        let g: GridFile = toml::from_str(text).map_err(|e| anyhow::anyhow!("{}", e.message()))?;
        let plan = Self {
            outlets: g.outlets,
            gravities: g.gravities,
            avalanches: g.avalanches,
            seed: g.seed,
            base: g.base,
            vary: g.vary,
            variants: g.variant,
            design: g.design,
        };
        Ok((plan, g.jobs))
    }

    /// Check the grid and every series' configuration, so that a bad `D` or
    /// `Gamma` is named before anything runs. Returns the configurations'
    /// warnings, each once.
    pub fn validate(&self) -> Result<Vec<String>> {
        for (key, values) in [("outlets", &self.outlets), ("gravities", &self.gravities)] {
            if values.is_empty() {
                bail!("invalid grid: `{key}` is empty: at least one value is needed");
            }
            for (i, v) in values.iter().enumerate() {
                if !v.is_finite() {
                    bail!("invalid grid: `{key}[{i}]` = {v} is not a finite number");
                }
                if values[..i].iter().any(|w| w.to_bits() == v.to_bits()) {
                    bail!("invalid grid: `{key}` lists {v} twice");
                }
            }
        }
        if self.seed > i64::MAX as u64 {
            bail!(
                "invalid grid: `seed` = {} is above {} (TOML integers are signed 64-bit)",
                self.seed,
                i64::MAX
            );
        }
        let mut warnings: Vec<String> = vec![];
        for spec in self.series()? {
            let w = spec.config.validate().with_context(|| {
                format!(
                    "invalid grid: the series outlet D = {}, gravity Gamma = {} ({}) is rejected",
                    spec.outlet, spec.gravity, spec.folder
                )
            })?;
            for w in w {
                if !warnings.contains(&w) {
                    warnings.push(w);
                }
            }
        }
        if let Some(dt) = self.base.numerics.dt {
            warnings.push(format!(
                "the base fixes numerics.dt = {dt} for every gravity instead of following the schedule"
            ));
        }
        Ok(warnings)
    }

    /// Whether the plan has variants (and so a folder level for them).
    pub fn has_variants(&self) -> bool {
        !self.vary.is_empty() || !self.variants.is_empty()
    }

    /// The variants of the base, baseline first: under [`Design::Ofat`] each
    /// value of each `vary` key alone, under [`Design::Full`] the product of
    /// every key's values with the base's; then each `[[variant]]`. Variants
    /// that come out equal to an earlier one are dropped.
    pub fn variants(&self) -> Result<Vec<Variant>> {
        let mut sets: Vec<Vec<(String, toml::Value)>> = vec![vec![]];
        for (key, values) in &self.vary {
            if values.is_empty() {
                bail!("invalid grid: `vary.{key}` lists no value");
            }
            let one = |v: &toml::Value| vec![(key.clone(), v.clone())];
            match self.design {
                Design::Ofat => sets.extend(values.iter().map(one)),
                Design::Full => {
                    let mut next = vec![];
                    for set in &sets {
                        next.push(set.clone());
                        for v in values {
                            let mut s = set.clone();
                            s.extend(one(v));
                            next.push(s);
                        }
                    }
                    sets = next;
                }
            }
        }
        for table in &self.variants {
            let mut set = vec![];
            flatten(table, "", &mut set);
            if set.is_empty() {
                bail!("invalid grid: a [[variant]] sets no key");
            }
            sets.push(set);
        }
        let base = toml::Value::try_from(&self.base).expect("a config serialises");
        let mut out: Vec<Variant> = vec![];
        for set in sets {
            let config = apply(&self.base, &set).with_context(|| {
                let keys: Vec<String> = set
                    .iter()
                    .map(|(k, v)| format!("{k}={}", value_name(v)))
                    .collect();
                format!("invalid variant {}", keys.join(" "))
            })?;
            let mut diffs = vec![];
            let value = toml::Value::try_from(&config).expect("a config serialises");
            named_differences(&base, &value, &mut diffs);
            let name = if diffs.is_empty() {
                BASELINE.to_string()
            } else {
                diffs.join(",")
            };
            if !out.iter().any(|v| v.config == config) {
                out.push(Variant { name, config });
            }
        }
        Ok(out)
    }

    /// The series: variants outer (baseline first), then outlets, then gravities.
    pub fn series(&self) -> Result<Vec<SeriesSpec>> {
        let nested = self.has_variants();
        let mut out = vec![];
        for variant in self.variants()? {
            for &outlet in &self.outlets {
                for &gravity in &self.gravities {
                    let mut c = variant.config.clone();
                    c.silo.outlet = outlet;
                    c.protocol.gravity = gravity;
                    c.avalanches = self.avalanches;
                    c.seed = series_seed(self.seed, outlet, gravity);
                    let folder = if nested {
                        format!("{SERIES_DIR}/{}/D{outlet}_G{gravity}", variant.name)
                    } else {
                        series_folder(outlet, gravity)
                    };
                    out.push(SeriesSpec {
                        variant: variant.name.clone(),
                        outlet,
                        gravity,
                        folder,
                        config: c.resolved(),
                    });
                }
            }
        }
        Ok(out)
    }

    /// The plan as written to `sweep.toml`: the base keys replaced per series
    /// are left out, so that two plans differing only there are equal.
    fn written(&self) -> Written<'_> {
        let mut base = toml::Value::try_from(&self.base).expect("a config always serialises");
        if let Some(t) = base.as_table_mut() {
            t.remove("seed");
            t.remove("avalanches");
            for (table, key) in [("silo", "outlet"), ("protocol", "gravity")] {
                if let Some(t) = t.get_mut(table).and_then(|t| t.as_table_mut()) {
                    t.remove(key);
                }
            }
        }
        Written {
            outlets: &self.outlets,
            gravities: &self.gravities,
            avalanches: self.avalanches,
            seed: self.seed,
            design: self.has_variants().then_some(self.design),
            vary: &self.vary,
            base,
            variant: &self.variants,
        }
    }

    /// [`SweepPlan::written`] as a TOML value, to compare plans key by key.
    fn to_value(&self) -> toml::Value {
        toml::Value::try_from(self.written()).expect("a plan always serialises")
    }

    /// The text of `sweep.toml`.
    pub fn to_toml(&self) -> String {
        format!(
            "# silo sweep plan: `silo sweep --grid sweep.toml --out <this folder>` resumes the sweep.\n{}",
            toml::to_string_pretty(&self.written()).expect("a plan always serialises")
        )
    }
}

/// The plan's keys in the order of [`SweepPlan`], for a readable `sweep.toml`.
#[derive(Serialize)]
struct Written<'a> {
    outlets: &'a [f64],
    gravities: &'a [f64],
    avalanches: u64,
    seed: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    design: Option<Design>,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    vary: &'a BTreeMap<String, Vec<toml::Value>>,
    base: toml::Value,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    variant: &'a [toml::Table],
}

/// A dotted key whose value differs between two TOML values, with both
/// values (`None`: absent on that side).
type Change<'a> = (String, Option<&'a toml::Value>, Option<&'a toml::Value>);

/// Every dotted key whose value differs between `a` and `b`, in key order.
fn changes<'a>(a: &'a toml::Value, b: &'a toml::Value, key: &str, out: &mut Vec<Change<'a>>) {
    match (a.as_table(), b.as_table()) {
        (Some(ta), Some(tb)) => {
            let mut keys: Vec<&String> = ta.keys().chain(tb.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let sub = if key.is_empty() {
                    k.clone()
                } else {
                    format!("{key}.{k}")
                };
                match (ta.get(k), tb.get(k)) {
                    (Some(x), Some(y)) => changes(x, y, &sub, out),
                    (x, y) => out.push((sub, x, y)),
                }
            }
        }
        _ if a != b => out.push((key.to_string(), Some(a), Some(b))),
        _ => {}
    }
}

/// `key=value` (the value in `b`) for each key where `b` differs from `a`.
fn named_differences(a: &toml::Value, b: &toml::Value, out: &mut Vec<String>) {
    let mut c = vec![];
    changes(a, b, "", &mut c);
    out.extend(
        c.into_iter()
            .filter_map(|(k, _, y)| y.map(|y| format!("{k}={}", value_name(y)))),
    );
}

/// Keys (dotted) whose values differ between `a` and `b`, with both values.
fn differences(a: &toml::Value, b: &toml::Value, out: &mut Vec<String>) {
    let mut c = vec![];
    changes(a, b, "", &mut c);
    out.extend(
        c.into_iter()
            .map(|(k, x, y)| format!("{k}: {} there, {} now", show(x), show(y))),
    );
}

fn show(v: Option<&toml::Value>) -> String {
    v.map_or("unset".into(), |v| v.to_string())
}

/// How to run a sweep (what does not change its results).
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Series run at once (0: one per core).
    pub jobs: usize,
    /// Draw a progress bar when stderr is a terminal.
    pub progress: bool,
    /// Start the series in plan order (variant by variant) instead of the
    /// slowest first: a campaign that spans sessions then finishes whole
    /// variants early. Changes no result.
    pub in_plan_order: bool,
    /// Set by a signal handler: every running series checkpoints and stops,
    /// no new one starts; running the sweep again continues them.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// [`RunOptions::stall_after_s`] of every series.
    pub stall_after_s: Option<f64>,
}

/// What became of one series.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Run now.
    Ran,
    /// Already finished with the expected configuration.
    Skipped,
    /// Failed now (the message); its `.partial` folder is left for inspection.
    Failed(String),
}

/// One row of the report.
#[derive(Clone, Debug)]
pub struct SeriesReport {
    pub outlet: f64,
    pub gravity: f64,
    pub folder: String,
    pub outcome: Outcome,
    /// From its `summary.json`, when it has one.
    pub avalanches: Option<u64>,
    pub mean_size: Option<f64>,
    pub mean_size_sem: Option<f64>,
    pub grain_steps: Option<u64>,
    pub wall_seconds: Option<f64>,
}

/// What a sweep did.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Every series, in plan order.
    pub series: Vec<SeriesReport>,
    /// Series run now.
    pub run: usize,
    /// Series already finished.
    pub skipped: usize,
    pub wall_seconds: f64,
    /// Grain-steps simulated now (skipped series not counted).
    pub grain_steps: u64,
    /// Warnings of the plan's configurations.
    pub warnings: Vec<String>,
}

impl SweepReport {
    /// A readable table for the terminal: one row per series and a total.
    pub fn table(&self) -> String {
        let opt = |v: Option<String>| v.unwrap_or_else(|| "—".into());
        let mut s = format!(
            "  {:<24} {:>6} {:>8} {:>8} {:>10} {:>20} {:>12} {:>9}\n",
            "series", "D", "Gamma", "status", "avalanches", "<s>", "grain-steps", "wall s"
        );
        for r in &self.series {
            let status = match &r.outcome {
                Outcome::Ran => "ran",
                Outcome::Skipped => "skipped",
                Outcome::Failed(_) => "FAILED",
            };
            let size = match (r.mean_size, r.mean_size_sem) {
                (Some(m), Some(e)) => Some(format!("{m:.3} ± {e:.3}")),
                (Some(m), None) => Some(format!("{m:.3}")),
                _ => None,
            };
            s += &format!(
                "  {:<24} {:>6} {:>8} {:>8} {:>10} {:>20} {:>12} {:>9}\n",
                r.folder,
                r.outlet,
                r.gravity,
                status,
                opt(r.avalanches.map(|a| a.to_string())),
                opt(size),
                opt(r.grain_steps.map(|g| format!("{:.3e}", g as f64))),
                opt(r.wall_seconds.map(|w| format!("{w:.1}"))),
            );
        }
        let failed = self.series.len() - self.run - self.skipped;
        s += &format!(
            "  {} series: {} run, {} skipped, {} failed; {:.3e} grain-steps in {:.1} s\n",
            self.series.len(),
            self.run,
            self.skipped,
            failed,
            self.grain_steps as f64,
            self.wall_seconds
        );
        for r in &self.series {
            if let Outcome::Failed(why) = &r.outcome {
                s += &format!("  {} failed: {why}\n", r.folder);
            }
        }
        s
    }
}

/// The fields of `summary.json` the report shows (read leniently: a skipped
/// series' summary may come from another version).
#[derive(Deserialize)]
struct Brief {
    avalanches: Option<u64>,
    mean_size: Option<f64>,
    mean_size_sem: Option<f64>,
    grain_steps: Option<u64>,
    wall_seconds: Option<f64>,
}

fn read_brief(folder: &Path) -> Option<Brief> {
    let text = std::fs::read_to_string(folder.join(SUMMARY_FILE)).ok()?;
    serde_json::from_str(&text).ok()
}

/// A rough cost of a series, to start the slow ones first (longest-first
/// balances the jobs best): avalanches grow fast with `D`, and time per
/// grain and steps per tau grow as gravity falls. Only the order depends on it.
fn estimated_cost(spec: &SeriesSpec) -> f64 {
    let d = spec.outlet;
    d * d / (spec.gravity.sqrt() * spec.config.dt())
}

/// Where a series stands in the sweep folder.
enum State {
    Finished,
    ToRun,
}

/// Whether the series in `folder` is finished with `expected`, after
/// removing what an unfinished one left. A finished series is never removed:
/// one whose `config.toml` is not the expected one is refused.
fn prepare_series(folder: &Path, partial: &Path, expected: &Config) -> Result<State> {
    // An interrupted run of this very series continues from its checkpoints
    // (run_one checks them); anything else in `.partial` is started over.
    if partial.exists() && !resumable(partial, expected) {
        std::fs::remove_dir_all(partial).with_context(|| {
            format!("cannot remove the unfinished series {}", partial.display())
        })?;
    }
    if !folder.exists() {
        return Ok(State::ToRun);
    }
    if folder.join(SUMMARY_FILE).is_file() {
        let cfg = Config::from_file(&folder.join(CONFIG_FILE)).with_context(|| {
            format!(
                "{} holds a finished series without a readable config",
                folder.display()
            )
        })?;
        if cfg == *expected {
            return Ok(State::Finished);
        }
        bail!(
            "{} holds a finished series whose {CONFIG_FILE} is not the one this sweep expects: move it away to re-run it",
            folder.display()
        );
    }
    // Unfinished (no summary): remove only what a series writes.
    for name in series::SERIES_FILES {
        for f in [folder.join(name), folder.join(name).with_extension("tmp")] {
            if f.exists() {
                std::fs::remove_file(&f)
                    .with_context(|| format!("cannot remove {}", f.display()))?;
            }
        }
    }
    for name in series::SERIES_DIRS {
        let d = folder.join(name);
        if d.is_dir() {
            std::fs::remove_dir_all(&d)
                .with_context(|| format!("cannot remove {}", d.display()))?;
        }
    }
    std::fs::remove_dir(folder).with_context(|| {
        format!(
            "{} holds an unfinished series and other files: move them away to re-run it",
            folder.display()
        )
    })?;
    Ok(State::ToRun)
}

/// Check `dir` against the plan: create it and write `sweep.toml` if it is
/// new; refuse a folder that holds another plan or is not a sweep.
fn prepare_sweep_dir(plan: &SweepPlan, dir: &Path) -> Result<()> {
    let plan_file = dir.join(PLAN_FILE);
    if plan_file.is_file() {
        let (existing, _) = SweepPlan::from_toml_file(&plan_file)?;
        let mut diffs = vec![];
        differences(&existing.to_value(), &plan.to_value(), &mut diffs);
        if !diffs.is_empty() {
            bail!(
                "{} holds a different sweep (see {}): {}. Use another output folder, or resume that sweep with --grid {}",
                dir.display(),
                plan_file.display(),
                diffs.join("; "),
                plan_file.display()
            );
        }
    } else {
        if dir.exists() {
            if !dir.is_dir() {
                bail!("output {} exists and is not a directory", dir.display());
            }
            let non_empty = std::fs::read_dir(dir)
                .with_context(|| format!("cannot read {}", dir.display()))?
                .next()
                .is_some();
            if non_empty {
                bail!(
                    "output directory {} is not empty and holds no {PLAN_FILE}: it is not a sweep; choose another folder",
                    dir.display()
                );
            }
        }
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        silo_results::io::write_atomic(&plan_file, plan.to_toml().as_bytes())?;
    }
    let series_dir = dir.join(SERIES_DIR);
    std::fs::create_dir_all(&series_dir)
        .with_context(|| format!("cannot create {}", series_dir.display()))?;
    Ok(())
}

/// Run the sweep `plan` into `dir`: validate everything, then run every
/// series not yet finished, `opts.jobs` at a time, slow ones first. A series
/// that fails does not stop the others; the sweep then returns an error
/// naming it (re-running resumes).
pub fn run_sweep(plan: &SweepPlan, dir: &Path, opts: &SweepOptions) -> Result<SweepReport> {
    let started = Instant::now();
    let warnings = plan.validate()?;
    prepare_sweep_dir(plan, dir)?;

    let specs = plan.series()?;
    let paths = |s: &SeriesSpec| -> (PathBuf, PathBuf) {
        let folder = dir.join(&s.folder);
        let partial = dir.join(format!("{}{PARTIAL_SUFFIX}", s.folder));
        (folder, partial)
    };
    // Classify every series before running any, so a refusal costs nothing.
    let mut outcomes: Vec<Option<Outcome>> = vec![None; specs.len()];
    let mut todo = vec![];
    for (i, s) in specs.iter().enumerate() {
        let (folder, partial) = paths(s);
        match prepare_series(&folder, &partial, &s.config)? {
            State::Finished => outcomes[i] = Some(Outcome::Skipped),
            State::ToRun => todo.push(i),
        }
    }
    if !opts.in_plan_order {
        todo.sort_by(|&a, &b| {
            estimated_cost(&specs[b])
                .total_cmp(&estimated_cost(&specs[a]))
                .then(a.cmp(&b))
        });
    }

    let jobs = match opts.jobs {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        j => j,
    }
    .min(todo.len())
    .max(1);
    let total_avalanches: u64 = todo.iter().map(|&i| specs[i].config.avalanches).sum();
    let bar = if opts.progress && std::io::stderr().is_terminal() && !todo.is_empty() {
        ProgressBar::with_draw_target(Some(total_avalanches), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} avalanches  {msg}  (ETA {eta})",
        )
        .expect("valid template"),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(250));
    let done = AtomicUsize::new(specs.len() - todo.len());
    let series_msg = |done: usize| format!("{done}/{} series done", specs.len());
    bar.set_message(series_msg(done.load(Ordering::Relaxed)));

    // A shared queue in cost order: each job takes the next series when free.
    let next = AtomicUsize::new(0);
    let interrupted = || {
        opts.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    };
    let results: Mutex<Vec<(usize, Result<u64>)>> = Mutex::new(vec![]);
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                while let Some(&i) = todo.get(next.fetch_add(1, Ordering::Relaxed)) {
                    if interrupted() {
                        break;
                    }
                    let (folder, partial) = paths(&specs[i]);
                    let r = guarded(|| {
                        run_one(
                            &specs[i].config,
                            &folder,
                            &partial,
                            1,
                            opts.interrupt.clone(),
                            opts.stall_after_s,
                            &|| bar.inc(1),
                        )
                    });
                    let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                    bar.set_message(series_msg(d));
                    results.lock().expect("no job panicked").push((i, r));
                }
            });
        }
    });
    bar.finish_and_clear();
    if interrupted() {
        let results = results.into_inner().expect("no job panicked");
        let stopped = results.iter().filter(|(_, r)| r.is_err()).count();
        bail!(
            "interrupted: {stopped} running series checkpointed in their .partial folders; run the same sweep again to continue ({} finished in all)",
            specs.len() - todo.len() + results.len() - stopped
        );
    }

    let mut grain_steps = 0;
    for (i, r) in results.into_inner().expect("no job panicked") {
        outcomes[i] = Some(match r {
            Ok(g) => {
                grain_steps += g;
                Outcome::Ran
            }
            Err(e) => Outcome::Failed(format!("{e:#}")),
        });
    }
    let series: Vec<SeriesReport> = specs
        .iter()
        .zip(outcomes)
        .map(|(s, outcome)| {
            let brief = read_brief(&dir.join(&s.folder));
            SeriesReport {
                outlet: s.outlet,
                gravity: s.gravity,
                folder: s.folder.clone(),
                outcome: outcome.expect("every series classified or run"),
                avalanches: brief.as_ref().and_then(|b| b.avalanches),
                mean_size: brief.as_ref().and_then(|b| b.mean_size),
                mean_size_sem: brief.as_ref().and_then(|b| b.mean_size_sem),
                grain_steps: brief.as_ref().and_then(|b| b.grain_steps),
                wall_seconds: brief.as_ref().and_then(|b| b.wall_seconds),
            }
        })
        .collect();
    let count = |o: Outcome| series.iter().filter(|r| r.outcome == o).count();
    let report = SweepReport {
        run: count(Outcome::Ran),
        skipped: count(Outcome::Skipped),
        series,
        wall_seconds: started.elapsed().as_secs_f64(),
        grain_steps,
        warnings,
    };
    let failed: Vec<String> = report
        .series
        .iter()
        .filter_map(|r| match &r.outcome {
            Outcome::Failed(why) => Some(format!("{}: {why}", r.folder)),
            _ => None,
        })
        .collect();
    if !failed.is_empty() {
        bail!(
            "{} of {} series failed (the finished ones are kept; re-running the sweep retries the others):\n{}\n{}",
            failed.len(),
            report.series.len(),
            failed.join("\n"),
            report.table()
        );
    }
    Ok(report)
}

/// Validate `plan` and create or check its sweep folder `dir` (writing
/// `sweep.toml` if new), exactly as [`run_sweep`] does before running
/// anything: a folder holding another plan is refused. Returns the plan's
/// warnings.
pub fn prepare_dir(plan: &SweepPlan, dir: &Path) -> Result<Vec<String>> {
    let warnings = plan.validate()?;
    prepare_sweep_dir(plan, dir)?;
    Ok(warnings)
}

/// Run only the series `index` (in the order of [`SweepPlan::series`]) of
/// `plan` into the sweep folder `dir`, as [`run_sweep`] runs each: skipped if
/// finished, otherwise what an unfinished attempt left is removed and the
/// series is run into its `.partial` folder, renamed when finished. Its
/// results are those of a local sweep for any `threads` (>= 1). The caller
/// makes sure no other process runs the same series at the same time.
pub fn run_series_at(
    plan: &SweepPlan,
    dir: &Path,
    index: usize,
    threads: usize,
) -> Result<Outcome> {
    let specs = plan.series()?;
    let Some(spec) = specs.get(index) else {
        bail!(
            "series index {index} is out of range: the plan has {} series (0 to {})",
            specs.len(),
            specs.len().saturating_sub(1)
        );
    };
    let folder = dir.join(&spec.folder);
    let partial = dir.join(format!("{}{PARTIAL_SUFFIX}", spec.folder));
    match prepare_series(&folder, &partial, &spec.config)? {
        State::Finished => Ok(Outcome::Skipped),
        State::ToRun => {
            guarded(|| {
                run_one(
                    &spec.config,
                    &folder,
                    &partial,
                    threads.max(1),
                    None,
                    None,
                    &|| {},
                )
            })?;
            Ok(Outcome::Ran)
        }
    }
}

/// Run `f`, turning a panic (a bug) into an error that carries its message,
/// so that one failing series is recorded as failed and the others go on.
fn guarded<T>(f: impl FnOnce() -> Result<T>) -> Result<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|p| {
        Err(anyhow::anyhow!(
            "internal error (a bug in silo, please report it): {}",
            crate::panic_message(p.as_ref())
        ))
    })
}

/// Whether `partial` holds an interrupted run of `cfg` whose checkpoints
/// this `silo` can continue (same configuration, same version): then the
/// series goes on from them instead of starting over, with the same result.
fn resumable(partial: &Path, cfg: &Config) -> bool {
    let resolved = cfg.resolved();
    let same_config = Config::from_file(&partial.join(CONFIG_FILE)).is_ok_and(|c| c == resolved);
    same_config
        && partial.join("checkpoint").is_dir()
        && (0..resolved.replicas).all(|k| {
            match crate::series::checkpoint::load(partial, &resolved, k) {
                Ok(_) => true,
                Err(e) => {
                    eprintln!(
                        "warning: {e:#}; the series {} runs again from its start",
                        partial.display()
                    );
                    false
                }
            }
        })
}

/// Run one series into `partial` (continuing its checkpoints if it was
/// interrupted), then rename it to `folder`. Returns its grain-steps.
fn run_one(
    cfg: &Config,
    folder: &Path,
    partial: &Path,
    threads: usize,
    interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    stall_after_s: Option<f64>,
    on_avalanche: &(dyn Fn() + Sync),
) -> Result<u64> {
    let resume = partial.exists() && resumable(partial, cfg);
    if !resume && partial.exists() {
        std::fs::remove_dir_all(partial).with_context(|| {
            format!("cannot remove the unfinished series {}", partial.display())
        })?;
    }
    std::fs::create_dir_all(partial)
        .with_context(|| format!("cannot create {}", partial.display()))?;
    let opts = RunOptions {
        resume,
        interrupt,
        stall_after_s,
        ..RunOptions::quiet(threads)
    };
    let result = series::run_series_observed(cfg, partial, &opts, on_avalanche)?;
    std::fs::rename(partial, folder).with_context(|| {
        format!(
            "cannot rename {} to {}",
            partial.display(),
            folder.display()
        )
    })?;
    Ok(result.summary.grain_steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> SweepPlan {
        SweepPlan {
            outlets: vec![2.5, 3.0],
            gravities: vec![0.1, 1.0],
            avalanches: 10,
            seed: 7,
            base: Config::default(),
            ..SweepPlan::default()
        }
    }

    #[test]
    fn names_seeds_and_schedule() {
        let s = plan().series().unwrap();
        let names: Vec<&str> = s.iter().map(|s| s.folder.as_str()).collect();
        assert_eq!(
            names,
            [
                "series/D2.5_G0.1",
                "series/D2.5_G1",
                "series/D3_G0.1",
                "series/D3_G1"
            ]
        );
        let mut seeds: Vec<u64> = s.iter().map(|s| s.config.seed).collect();
        seeds.sort();
        seeds.dedup();
        assert_eq!(seeds.len(), 4);
        assert!(seeds.iter().all(|&x| x <= i64::MAX as u64));
        assert_eq!(s[0].config.seed, series_seed(7, 2.5, 0.1));
        assert_ne!(series_seed(7, 2.5, 0.1), series_seed(8, 2.5, 0.1));
        assert_eq!(
            s[3].config.numerics.dt,
            Some(crate::config::scheduled_dt(1.0))
        );
        assert_eq!(s[3].config.avalanches, 10);
    }

    #[test]
    fn plan_round_trips_and_differences_are_named() {
        let p = plan();
        let (back, jobs) = SweepPlan::from_toml_str(&p.to_toml()).unwrap();
        assert_eq!(back, p);
        assert_eq!(jobs, None);
        let mut q = p.clone();
        q.gravities = vec![0.1, 0.5];
        q.base.silo.grains = 100;
        let mut d = vec![];
        differences(&p.to_value(), &q.to_value(), &mut d);
        assert_eq!(d.len(), 2, "{d:?}");
        assert!(
            d[0].starts_with("base.silo.grains") && d[1].starts_with("gravities"),
            "{d:?}"
        );
        // The keys replaced per series are not part of the plan.
        let mut r = p.clone();
        r.base.silo.outlet = 4.0;
        r.base.seed = 99;
        let mut d = vec![];
        differences(&p.to_value(), &r.to_value(), &mut d);
        assert!(d.is_empty(), "{d:?}");
    }

    #[test]
    fn a_panicking_series_becomes_an_error_with_its_message() {
        let e = guarded::<()>(|| panic!("boom at the series boundary")).unwrap_err();
        let e = format!("{e:#}");
        assert!(
            e.contains("internal error") && e.contains("boom at the series boundary"),
            "{e}"
        );
        assert_eq!(guarded(|| Ok(3)).unwrap(), 3);
    }

    #[test]
    fn grid_file_takes_jobs_and_rejects_unknown_keys() {
        let (p, jobs) = SweepPlan::from_toml_str(
            "outlets = [3]\ngravities = [1]\njobs = 2\n[base.silo]\ngrains = 80\n",
        )
        .unwrap();
        assert_eq!(
            (p.avalanches, p.seed, p.base.silo.grains, jobs),
            (20, 1, 80, Some(2))
        );
        let e = SweepPlan::from_toml_str("outlets = [3]\ngravities = [1]\nfoo = 1\n").unwrap_err();
        assert!(format!("{e:#}").contains("foo"), "{e:#}");
    }
}
