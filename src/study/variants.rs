//! Variants of a sweep's base configuration: `--vary KEY=V1,V2`,
//! `--variant 'KEY=V KEY2=V2'`, the grid's `[vary]` and `[[variant]]`, the
//! design that combines them (one factor at a time, or the full product)
//! and the variants' names.

use super::keys::{flatten, known, named_differences, set, typed_as, value_name, PER_SERIES_KEYS};
use super::plan::SweepPlan;
use crate::config::Config;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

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

/// Name of the variant that changes nothing (`silo_results::layout`, where
/// the analysis reads it too).
pub use silo_results::layout::BASELINE_VARIANT as BASELINE;

/// One configuration of a sweep's base, with its name.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// [`BASELINE`], or its difference from the base: `key=value` pairs in
    /// key order, joined by commas.
    pub name: String,
    /// The base with the variant's keys set.
    pub config: Config,
    /// Which run of this configuration: 1, or `k` for the baseline's
    /// replicate `replicate=k` (its series seeds are mixed with `k`).
    pub replicate: u32,
}

/// The name of the baseline's replicate `k` (`k >= 2`).
pub use silo_results::layout::replicate_variant as replicate_name;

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

/// Settings of dotted keys: `(key, value)` pairs.
type KeySet = Vec<(String, toml::Value)>;

/// `value` typed for the dotted `key`, checked against the defaults `every`:
/// unknown keys, keys the grid sets per series, tables and values naming a
/// folder are refused by name; an integer typed for a real-valued key
/// (`silo.width=30`) is that real.
fn checked_value(every: &toml::Value, key: &str, value: &toml::Value) -> Result<toml::Value> {
    if PER_SERIES_KEYS.contains(&key) {
        bail!("`{key}` is set per series by the grid (outlets, gravities, avalanches, seed): it cannot be varied");
    }
    let v = typed_as(known(every, key)?, value.clone());
    if let toml::Value::String(s) = &v {
        if s.contains('/') || s.contains('\\') {
            bail!("`{key}` = {s:?}: a value may not contain a path separator (it names a folder)");
        }
    }
    Ok(v)
}

/// `base` with the dotted keys of `set_keys` replaced (see [`checked_value`]).
fn apply(base: &Config, set_keys: &[(String, toml::Value)]) -> Result<Config> {
    let every = Config::every_key();
    let mut value = toml::Value::try_from(base).expect("a config serialises");
    for (key, v) in set_keys {
        set(&mut value, key, Some(checked_value(&every, key, v)?));
    }
    value
        .try_into::<Config>()
        .map_err(|e| anyhow::anyhow!("{}", e.message()))
}

/// The name of the variant `config` of `base`: [`BASELINE`] or its
/// differences, `key=value` joined by commas.
fn variant_name(base: &toml::Value, config: &Config) -> String {
    let mut diffs = vec![];
    let value = toml::Value::try_from(config).expect("a config serialises");
    named_differences(base, &value, &mut diffs);
    if diffs.is_empty() {
        BASELINE.to_string()
    } else {
        diffs.join(",")
    }
}

impl SweepPlan {
    /// The key sets of the variants, the empty one (the baseline) first:
    /// under [`Design::Ofat`] each value of each `vary` key alone, under
    /// [`Design::Full`] the product of every key's values with the base's;
    /// then each `[[variant]]`.
    fn key_sets(&self) -> Result<Vec<KeySet>> {
        let mut sets: Vec<KeySet> = vec![vec![]];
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
        Ok(sets)
    }

    /// The variants of the base, baseline first (see
    /// `SweepPlan::key_sets`). Variants that come out equal to an earlier
    /// one are dropped (`SweepPlan::variants_and_merged` says which).
    pub fn variants(&self) -> Result<Vec<Variant>> {
        Ok(self.variants_and_merged()?.0)
    }

    /// The variants, and one line for each listed variant that comes out
    /// equal to an earlier one (a value that is the base's own, or a key set
    /// listed twice), so runs once under the earlier one's name: a sweep
    /// warns of it, since the user may believe it measures a difference.
    pub(super) fn variants_and_merged(&self) -> Result<(Vec<Variant>, Vec<String>)> {
        let base = toml::Value::try_from(&self.base).expect("a config serialises");
        let (mut out, mut merged): (Vec<Variant>, Vec<String>) = (vec![], vec![]);
        for set in self.key_sets()? {
            let keys: Vec<String> = set
                .iter()
                .map(|(k, v)| format!("{k}={}", value_name(v)))
                .collect();
            let keys = keys.join(" ");
            let config =
                apply(&self.base, &set).with_context(|| format!("invalid variant {keys}"))?;
            match out.iter().find(|v| v.config == config) {
                Some(earlier) if earlier.name == BASELINE => merged.push(format!(
                    "the variant {keys} is the base configuration itself: it runs once, as the baseline"
                )),
                Some(earlier) => merged.push(format!(
                    "the variant {keys} is the same configuration as the variant {}, listed before it: it runs once",
                    earlier.name
                )),
                None => out.push(Variant {
                    name: variant_name(&base, &config),
                    config,
                    replicate: 1,
                }),
            }
        }
        // The baseline's replicates: its configuration, other seeds; after
        // the variants, so that adding replicates to a plan only adds series.
        out.extend((2..=self.replicates).map(|k| Variant {
            name: replicate_name(k),
            config: self.base.clone(),
            replicate: k,
        }));
        Ok((out, merged))
    }

    /// The plan's name of the variant that `name` describes: `name` itself
    /// if the plan has a variant so named, else the name the plan's own rule
    /// (`variant_name`) gives the base with `name`'s `key=value` settings
    /// applied, so that key order and the spelling of numbers do not matter
    /// (`silo.width=30,silo.grains=1050` is `silo.grains=1050,silo.width=30.0`).
    /// `None` when the plan has no such variant or `name` sets no valid keys.
    pub fn variant_named(&self, name: &str) -> Result<Option<String>> {
        let variants = self.variants()?;
        if variants.iter().any(|v| v.name == name) {
            return Ok(Some(name.to_string()));
        }
        let mut set = KeySet::new();
        for item in name.split(',') {
            let Some((key, value)) = item.split_once('=') else {
                return Ok(None);
            };
            set.push((key.trim().to_string(), parse_value(value.trim())));
        }
        let Ok(config) = apply(&self.base, &set) else {
            return Ok(None);
        };
        let base = toml::Value::try_from(&self.base).expect("a config serialises");
        let canonical = variant_name(&base, &config);
        // Only a variant of replicate 1 is named by its settings: a
        // replicate's configuration is the baseline's.
        Ok(variants
            .into_iter()
            .find(|v| v.replicate == 1 && v.name == canonical)
            .map(|v| v.name))
    }
}
