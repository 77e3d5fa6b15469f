//! The plan of a sweep: its grid of `(D, Gamma)`, the base configuration
//! shared by its series, its variants; with one set of defaults
//! ([`SweepPlan::default`], also those of a grid file's missing keys), read
//! from and written to `DIR/sweep.toml`, and unrolled into series
//! ([`SweepPlan::series`]).

use super::variants::{Design, Variant};
use crate::config::Config;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The plan of a sweep, as written to `DIR/sweep.toml`.
pub const PLAN_FILE: &str = "sweep.toml";
/// Folder of the series inside the sweep folder.
pub const SERIES_DIR: &str = "series";
/// Suffix of the folder a series is written into until it is finished.
pub use silo_results::layout::PARTIAL_SUFFIX;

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
    /// Independent runs of the baseline: 1 is the baseline alone; each
    /// further one is a variant `replicate=k` with the base's configuration
    /// and seeds of its own, which measures the baseline's own scatter.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub replicates: u32,
    /// Points `[D, Gamma]` of the grid left out (in every variant): a grid
    /// that is not a full product, e.g. a second outlet at one gravity only.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exclude: Vec<[f64; 2]>,
    /// Avalanches of the series at some outlets, `[D, N]`, in place of
    /// `avalanches` (in every variant): the error a point needs differs by
    /// outlet, and so does an avalanche's cost (`silo sweep --plan`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub avalanches_at: Vec<[f64; 2]>,
}

fn one() -> u32 {
    1
}

fn is_one(k: &u32) -> bool {
    *k == 1
}

/// Most replicates of the baseline a plan may ask for.
pub const MAX_REPLICATES: u32 = 100;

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
            replicates: 1,
            exclude: vec![],
            avalanches_at: vec![],
        }
    }
}

/// Avalanches per series unless the grid file or `--avalanches` says
/// otherwise: those of a run (`silo run`), 20.
fn default_avalanches() -> u64 {
    Config::default().avalanches
}

/// The sweep's seed unless the grid file or `--seed` says otherwise: that
/// of a run, 1.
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
    #[serde(default = "one")]
    replicates: u32,
    #[serde(default)]
    exclude: Vec<[f64; 2]>,
    #[serde(default)]
    avalanches_at: Vec<[f64; 2]>,
    jobs: Option<usize>,
}

/// One series of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesSpec {
    /// Name of its variant ([`BASELINE`](crate::study::BASELINE) in a plan without variants).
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

/// The seed of the series `(D, Gamma)` of a sweep with seed `seed` (see
/// `series::seeds`).
pub use crate::series::seeds::{replicate_seed, series_seed};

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
            replicates: g.replicates,
            exclude: g.exclude,
            avalanches_at: g.avalanches_at,
        };
        Ok((plan, g.jobs))
    }

    /// Check the grid and every series' configuration, so that a bad `D` or
    /// `Gamma` is named before anything runs. Returns the configurations'
    /// warnings, each once.
    pub fn validate(&self) -> Result<Vec<String>> {
        self.check_grid()?;
        let (variants, merged) = self.variants_and_merged()?;
        let mut warnings: Vec<String> = vec![];
        for spec in self.series_of(&variants) {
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
        warnings.extend(merged);
        if let Some(dt) = self.base.numerics.dt {
            warnings.push(format!(
                "the base fixes numerics.dt = {dt} for every gravity instead of following the schedule"
            ));
        }
        Ok(warnings)
    }

    /// The grid's own values: outlets and gravities given, finite, each
    /// once; a seed TOML can hold.
    fn check_grid(&self) -> Result<()> {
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
        for (i, &[d, g]) in self.exclude.iter().enumerate() {
            let on_grid = self.outlets.iter().any(|&o| o.to_bits() == d.to_bits())
                && self.gravities.iter().any(|&v| v.to_bits() == g.to_bits());
            if !on_grid {
                bail!(
                    "invalid grid: `exclude[{i}]` = [{d}, {g}] is no point of the grid (outlets {:?} x gravities {:?})",
                    self.outlets,
                    self.gravities
                );
            }
            if self.exclude[..i].contains(&[d, g]) {
                bail!("invalid grid: `exclude` lists [{d}, {g}] twice");
            }
        }
        for (i, &[d, n]) in self.avalanches_at.iter().enumerate() {
            if !self.outlets.iter().any(|&o| o.to_bits() == d.to_bits()) {
                bail!(
                    "invalid grid: `avalanches_at[{i}]` = [{d}, {n}]: {d} is no outlet of the grid ({:?})",
                    self.outlets
                );
            }
            if !(n >= 1.0 && n.fract() == 0.0 && n <= u32::MAX as f64) {
                bail!("invalid grid: `avalanches_at[{i}]` = [{d}, {n}]: the avalanches must be a whole number, at least 1");
            }
            if self.avalanches_at[..i]
                .iter()
                .any(|a| a[0].to_bits() == d.to_bits())
            {
                bail!("invalid grid: `avalanches_at` gives the outlet {d} twice");
            }
        }
        if self.exclude.len() >= self.outlets.len() * self.gravities.len() {
            bail!("invalid grid: `exclude` leaves out every point of the grid: nothing to run");
        }
        if !(1..=MAX_REPLICATES).contains(&self.replicates) {
            bail!(
                "invalid grid: `replicates` = {}: between 1 (the baseline alone) and {MAX_REPLICATES}",
                self.replicates
            );
        }
        if self.seed > i64::MAX as u64 {
            bail!(
                "invalid grid: `seed` = {} is above {} (TOML integers are signed 64-bit)",
                self.seed,
                i64::MAX
            );
        }
        Ok(())
    }

    /// Whether the plan has variants (and so a folder level for them).
    pub fn has_variants(&self) -> bool {
        !self.vary.is_empty() || !self.variants.is_empty() || self.replicates > 1
    }

    /// The avalanches of a series at `outlet`: `avalanches_at`'s, else
    /// `avalanches`.
    pub fn avalanches_of(&self, outlet: f64) -> u64 {
        self.avalanches_at
            .iter()
            .find(|a| a[0].to_bits() == outlet.to_bits())
            .map_or(self.avalanches, |a| a[1] as u64)
    }

    /// Whether the point `(D, Gamma)` is left out of the grid.
    pub fn excludes(&self, outlet: f64, gravity: f64) -> bool {
        self.exclude
            .iter()
            .any(|&[d, g]| d.to_bits() == outlet.to_bits() && g.to_bits() == gravity.to_bits())
    }

    /// The series: variants outer (baseline first), then outlets, then
    /// gravities, less the points excluded.
    pub fn series(&self) -> Result<Vec<SeriesSpec>> {
        Ok(self.series_of(&self.variants()?))
    }

    /// The series of `variants` (the plan's own, from
    /// [`SweepPlan::variants`]), in the order of [`SweepPlan::series`].
    fn series_of(&self, variants: &[Variant]) -> Vec<SeriesSpec> {
        let nested = self.has_variants();
        let mut out = vec![];
        for variant in variants {
            for &outlet in &self.outlets {
                for &gravity in &self.gravities {
                    if self.excludes(outlet, gravity) {
                        continue;
                    }
                    let mut c = variant.config.clone();
                    c.silo.outlet = outlet;
                    c.protocol.gravity = gravity;
                    c.avalanches = self.avalanches_of(outlet);
                    c.seed =
                        replicate_seed(series_seed(self.seed, outlet, gravity), variant.replicate);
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
        out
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
            replicates: self.replicates,
            exclude: &self.exclude,
            avalanches_at: &self.avalanches_at,
            vary: &self.vary,
            base,
            variant: &self.variants,
        }
    }

    /// [`SweepPlan::written`] as a TOML value, to compare plans key by key.
    pub(crate) fn to_value(&self) -> toml::Value {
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
    #[serde(skip_serializing_if = "is_one")]
    replicates: u32,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    exclude: &'a [[f64; 2]],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    avalanches_at: &'a [[f64; 2]],
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    vary: &'a BTreeMap<String, Vec<toml::Value>>,
    base: toml::Value,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    variant: &'a [toml::Table],
}

#[cfg(test)]
mod tests {
    use super::super::keys::differences;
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
    fn avalanches_at_an_outlet_replace_the_grids_there_and_nothing_else() {
        let mut p = plan();
        let full = p.series().unwrap();
        p.avalanches_at = vec![[3.0, 4.0]];
        p.validate().unwrap();
        for (x, f) in p.series().unwrap().iter().zip(&full) {
            if x.outlet == 3.0 {
                assert_eq!(x.config.avalanches, 4);
                assert_eq!(x.config.seed, f.config.seed);
            } else {
                assert_eq!(x, f, "the other outlets are unchanged");
            }
        }
        let (back, _) = SweepPlan::from_toml_str(&p.to_toml()).unwrap();
        assert_eq!(back, p);
        assert!(!plan().to_toml().contains("avalanches_at"));
        for (bad, why) in [
            (vec![[4.0, 4.0]], "no outlet of the grid"),
            (vec![[3.0, 2.5]], "whole number"),
            (vec![[3.0, 0.0]], "whole number"),
            (vec![[3.0, 4.0], [3.0, 5.0]], "twice"),
        ] {
            let mut q = plan();
            q.avalanches_at = bad;
            let e = format!("{:#}", q.validate().unwrap_err());
            assert!(e.contains("avalanches_at") && e.contains(why), "{e}");
        }
    }

    #[test]
    fn excluded_points_are_left_out_of_every_variant_and_the_rest_keep_their_seeds() {
        let mut p = plan();
        p.replicates = 2;
        let full = p.series().unwrap();
        p.exclude = vec![[2.5, 0.1]];
        let s = p.series().unwrap();
        assert_eq!(s.len(), 6, "3 points for the baseline and its replicate");
        assert!(s.iter().all(|x| !x.folder.ends_with("D2.5_G0.1")));
        for x in &s {
            let same = full.iter().find(|f| f.folder == x.folder).unwrap();
            assert_eq!(same, x, "a kept series is unchanged");
        }
        let (back, _) = SweepPlan::from_toml_str(&p.to_toml()).unwrap();
        assert_eq!(back, p);
        assert!(p.to_toml().contains("exclude"));
        assert!(!plan().to_toml().contains("exclude"));
        p.validate().unwrap();

        let refused = |exclude: Vec<[f64; 2]>| {
            let mut q = plan();
            q.exclude = exclude;
            format!("{:#}", q.validate().unwrap_err())
        };
        let e = refused(vec![[3.5, 0.1]]);
        assert!(
            e.contains("exclude[0]") && e.contains("no point of the grid"),
            "{e}"
        );
        let e = refused(vec![[3.0, 1.0], [3.0, 1.0]]);
        assert!(e.contains("twice"), "{e}");
        let e = refused(vec![[2.5, 0.1], [2.5, 1.0], [3.0, 0.1], [3.0, 1.0]]);
        assert!(e.contains("every point"), "{e}");
    }

    #[test]
    fn replicates_are_the_base_with_seeds_of_their_own() {
        let mut p = plan();
        p.replicates = 3;
        let s = p.series().unwrap();
        assert_eq!(
            s.len(),
            12,
            "the baseline and two replicates, 4 points each"
        );
        let at = |variant: &str, outlet: f64, gravity: f64| {
            s.iter()
                .find(|x| x.variant == variant && x.outlet == outlet && x.gravity == gravity)
                .unwrap()
                .clone()
        };
        for (d, g) in [(2.5, 0.1), (3.0, 1.0)] {
            let base = at("baseline", d, g);
            assert_eq!(base.folder, format!("series/baseline/D{d}_G{g}"));
            assert_eq!(
                base.config.seed,
                series_seed(7, d, g),
                "replicate 1 is the baseline"
            );
            let mut seeds = vec![base.config.seed];
            for k in [2, 3] {
                let r = at(&format!("replicate={k}"), d, g);
                assert_eq!(r.folder, format!("series/replicate={k}/D{d}_G{g}"));
                assert!(r.config.seed < 1 << 63);
                seeds.push(r.config.seed);
                let mut same = r.config.clone();
                same.seed = base.config.seed;
                assert_eq!(
                    same, base.config,
                    "a replicate differs from the baseline only in its seed"
                );
            }
            seeds.sort();
            seeds.dedup();
            assert_eq!(seeds.len(), 3, "independent seeds");
        }
        // Written to sweep.toml and read back; left out when 1.
        let (back, _) = SweepPlan::from_toml_str(&p.to_toml()).unwrap();
        assert_eq!(back.replicates, 3);
        assert!(!plan().to_toml().contains("replicates"));
        // 0 and absurd counts are refused by name.
        for bad in [0, MAX_REPLICATES + 1] {
            p.replicates = bad;
            let e = format!("{:#}", p.validate().unwrap_err());
            assert!(e.contains("`replicates`"), "{e}");
        }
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
