//! `summary.json`: the parameters, statistics and cost of one finished
//! series. [`Summary`] is what the simulator writes; [`Brief`] is the lenient
//! view of the fields that readers use (a folder may come from another
//! version or program); both spell the fields the same, which a test checks.

use crate::avalanche::Avalanche;
use crate::estimators::{
    duration_weighted_mean, flow_rate, geometric_check, mean_sem, GeometricCheck,
};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub silo_version: String,
    pub git_commit: String,
    pub outlet: f64,
    pub gravity: f64,
    pub grains: u32,
    pub width: f64,
    pub seed: u64,
    pub replicas: u32,
    pub dt: f64,
    /// `E_rest` (m g d).
    pub e_rest: f64,
    /// Kinetic energy measured when each replica's outlet opened (m g d).
    pub opening_kinetic_energy: Vec<f64>,
    /// Each replica's mean kinetic energy over the quiet window that opened
    /// its outlet (m g d): the clog threshold under `rest_energy = "opening"`.
    pub opening_mean_kinetic_energy: Vec<f64>,
    /// The threshold each replica's clogs were detected against (m g d).
    pub clog_threshold: Vec<f64>,
    /// Pressure on the closed outlet of each replica's settled pile: the
    /// vertical load on the plug over the outlet's free span (m g / d).
    pub outlet_pressure: Vec<f64>,
    /// Mean pressure on the bottom of each settled pile: the load on base
    /// and plug over the width (m g / d).
    pub bottom_pressure: Vec<f64>,
    /// The weight of the grains over the width, `N Gamma / W` (m g / d): the
    /// bottom pressure if the walls carry nothing.
    pub weight_per_width: f64,
    pub clog_window_steps: u64,
    pub clog_window_tau: f64,
    /// The contact law in force at this series' gravity (absent in series
    /// written before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactAtGravity>,
    pub transients_excluded: bool,
    #[serde(flatten)]
    pub stats: SeriesStats,
    /// Every avalanche recorded, transients included.
    pub avalanches_recorded: u64,
    pub grains_passed: u64,
    pub simulated_tau: f64,
    pub grain_steps: u64,
    pub wall_seconds: f64,
    pub grain_steps_per_second: f64,
    /// The replicas' running times summed (each runs on one thread at a
    /// time), over every run of the series: its cost in core-seconds,
    /// whatever it shared its cores with. Absent in series written before
    /// it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub core_seconds: Option<f64>,
}

/// The contact constants a series ran with, resolved at its gravity by the
/// reading `contact.scaling` makes of them (docs/gravity.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactAtGravity {
    /// `contact.scaling`: which constants are in units of the actual gravity.
    pub scaling: String,
    /// Normal and tangential stiffness (m g / d, reference `g`).
    pub kn: f64,
    pub kt: f64,
    /// Normal and tangential damping (m sqrt(g/d), reference `g`), before
    /// any reduced mass.
    pub gamma_n: f64,
    pub gamma_t: f64,
    /// The softness `kappa = k_n d / (m Gamma g)`.
    pub softness: f64,
    /// Head-on restitution and contact time (tau) of two grains, and of a
    /// grain against a fixed grain or a wall; `null` where over-damped.
    pub restitution_grain_grain: Option<f64>,
    pub contact_time_grain_grain: Option<f64>,
    pub restitution_grain_wall: Option<f64>,
    pub contact_time_grain_wall: Option<f64>,
    /// The two-grain contact is over-damped (no rebound, no contact time).
    pub over_damped: bool,
    /// The time that bounds the step (tau): the two-grain contact time, or
    /// where over-damped pi over the fast relaxation rate.
    pub step_time: f64,
}

/// The statistics of a series, as `summary.json` gives them (docs/model.md §5).
/// `NaN` (written `null`) where a quantity is not defined.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesStats {
    /// Avalanches counted in the statistics.
    pub avalanches: u64,
    pub mean_size: f64,
    /// Standard error of the mean size (sample standard deviation / sqrt(n)).
    pub mean_size_sem: f64,
    /// `Q = sum(s - 1) / sum(T)` over avalanches with `s >= 2`, per tau and
    /// per second (from `duration_s`).
    pub flow_rate_per_tau: Option<f64>,
    pub flow_rate_per_s: Option<f64>,
    /// Duration-weighted mean of the avalanches' kinetic energies, m g d
    /// (weights in tau) and mm^2/s^2 (weights in seconds).
    pub kinetic_energy: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    pub rotational_energy_mm2_s2: Option<f64>,
    pub pile_energy_mm2_s2: Option<f64>,
    pub zero_avalanches: u64,
    pub arches_not_found: u64,
    /// The test of the exponential law `n(s) = p^s (1 - p)`.
    pub exponential: Option<GeometricCheck>,
}

impl SeriesStats {
    /// Statistics over the avalanches that count (transients excluded unless
    /// `include_transient`), with the estimators the analysis uses.
    pub fn of(records: &[Avalanche], include_transient: bool) -> Self {
        let rows: Vec<&Avalanche> = records
            .iter()
            .filter(|a| include_transient || !a.transient)
            .collect();
        let column =
            |f: fn(&Avalanche) -> Option<f64>| rows.iter().map(|a| f(a)).collect::<Vec<_>>();
        let sizes: Vec<u64> = rows.iter().map(|a| a.size).collect();
        let sizes_f: Vec<f64> = sizes.iter().map(|&s| s as f64).collect();
        let tau = column(|a| Some(a.duration_tau));
        let seconds = column(|a| Some(a.duration_s));
        let ms = mean_sem(&sizes_f);
        let value = |r: Option<crate::estimators::Ratio>| r.map(|r| r.value);
        let weighted_s =
            |f: fn(&Avalanche) -> Option<f64>| value(duration_weighted_mean(&column(f), &seconds));
        Self {
            avalanches: rows.len() as u64,
            mean_size: ms.map_or(f64::NAN, |m| m.0),
            mean_size_sem: ms.and_then(|m| m.1).unwrap_or(f64::NAN),
            flow_rate_per_tau: value(flow_rate(&sizes, &tau)),
            flow_rate_per_s: value(flow_rate(&sizes, &seconds)),
            kinetic_energy: value(duration_weighted_mean(&column(|a| a.kinetic_energy), &tau)),
            kinetic_energy_mm2_s2: weighted_s(|a| a.kinetic_energy_mm2_s2),
            rotational_energy_mm2_s2: weighted_s(|a| a.rotational_energy_mm2_s2),
            pile_energy_mm2_s2: weighted_s(|a| a.pile_energy_mm2_s2),
            zero_avalanches: rows.iter().filter(|a| a.size == 0).count() as u64,
            arches_not_found: rows.iter().filter(|a| !a.arch_found).count() as u64,
            exponential: geometric_check(&sizes),
        }
    }
}

/// The fields of `summary.json` that readers use, each `None` where the file
/// lacks it (another version's or program's) or holds `null`; unknown
/// fields are ignored.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Brief {
    pub outlet: Option<f64>,
    pub gravity: Option<f64>,
    pub avalanches: Option<u64>,
    pub mean_size: Option<f64>,
    pub mean_size_sem: Option<f64>,
    pub flow_rate_per_s: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    pub e_rest: Option<f64>,
    /// The threshold each replica's clogs were detected against (m g d).
    pub clog_threshold: Option<Vec<f64>>,
    pub grain_steps: Option<u64>,
    pub wall_seconds: Option<f64>,
    pub core_seconds: Option<f64>,
    /// What the cost model of `silo sweep --plan` is fitted to: the
    /// simulated time (tau), the avalanches recorded (transients
    /// included), the grains that passed, and the series' grains, step and
    /// clog window.
    pub simulated_tau: Option<f64>,
    pub avalanches_recorded: Option<u64>,
    pub grains_passed: Option<u64>,
    pub grains: Option<u64>,
    pub replicas: Option<u64>,
    pub dt: Option<f64>,
    pub clog_window_steps: Option<u64>,
    /// Each replica's settled pile before its outlet opened: the pressure
    /// on the closed outlet and the mean pressure on the bottom (m g / d).
    pub outlet_pressure: Option<Vec<f64>>,
    pub bottom_pressure: Option<Vec<f64>>,
    /// The pile's weight per width (m g / d): the bottom pressure walls
    /// that carry nothing leave.
    pub weight_per_width: Option<f64>,
    /// The contact law at the series' gravity (the part readers use).
    pub contact: Option<BriefContact>,
}

/// The fields of `summary.json`'s `contact` object that readers use (see
/// [`ContactAtGravity`]), each `None` where absent or `null`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BriefContact {
    /// `kappa = k_n d / (m Gamma g)`.
    pub softness: Option<f64>,
    /// Head-on, two grains; `None` where over-damped.
    pub restitution_grain_grain: Option<f64>,
}

impl Brief {
    /// Parse a `summary.json` file: a JSON object with named fields.
    /// Anything else is refused, naming the file (serde would otherwise read
    /// the struct's fields from an array by position: `[1, 2, 3]` as outlet
    /// 1, gravity 2).
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let value: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{} is not valid JSON", path.display()))?;
        let kind = match &value {
            serde_json::Value::Object(_) => None,
            serde_json::Value::Array(_) => Some("an array"),
            serde_json::Value::String(_) => Some("a string"),
            serde_json::Value::Number(_) => Some("a number"),
            serde_json::Value::Bool(_) => Some("a boolean"),
            serde_json::Value::Null => Some("null"),
        };
        if let Some(kind) = kind {
            anyhow::bail!(
                "{} is not a summary: it holds {kind}, not an object with named fields",
                path.display()
            );
        }
        serde_json::from_value(value)
            .with_context(|| format!("{} is not a valid summary object", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(v: &serde_json::Value) -> Vec<String> {
        v.as_object().unwrap().keys().cloned().collect()
    }

    #[test]
    fn the_brief_reads_fields_the_summary_writes() {
        let s = Summary {
            silo_version: String::new(),
            git_commit: String::new(),
            outlet: 3.0,
            gravity: 1.0,
            grains: 1,
            width: 1.0,
            seed: 1,
            replicas: 1,
            dt: 1.0,
            e_rest: 1.0,
            opening_kinetic_energy: vec![],
            opening_mean_kinetic_energy: vec![],
            clog_threshold: vec![],
            outlet_pressure: vec![],
            bottom_pressure: vec![],
            weight_per_width: 1.0,
            clog_window_steps: 1,
            clog_window_tau: 1.0,
            contact: Some(ContactAtGravity {
                scaling: "reference".into(),
                kn: 1e5,
                kt: 1e4,
                gamma_n: 300.0,
                gamma_t: 200.0,
                softness: 1e5,
                restitution_grain_grain: Some(0.058),
                contact_time_grain_grain: Some(0.01),
                restitution_grain_wall: Some(0.18),
                contact_time_grain_wall: Some(0.01),
                over_damped: false,
                step_time: 0.01,
            }),
            transients_excluded: true,
            stats: SeriesStats::of(&[], false),
            avalanches_recorded: 0,
            grains_passed: 0,
            simulated_tau: 0.0,
            grain_steps: 0,
            wall_seconds: 0.0,
            grain_steps_per_second: 0.0,
            core_seconds: Some(0.0),
        };
        let json = serde_json::to_value(&s).unwrap();
        let written = keys(&json);
        for k in keys(&serde_json::to_value(Brief::default()).unwrap()) {
            assert!(written.contains(&k), "summary.json has no field {k}");
        }
        let contact = keys(&json["contact"]);
        for k in keys(&serde_json::to_value(BriefContact::default()).unwrap()) {
            assert!(
                contact.contains(&k),
                "summary.json's contact has no field {k}"
            );
        }
        let back: Brief = serde_json::from_value(json).unwrap();
        assert_eq!(back.contact.and_then(|c| c.softness), Some(1e5));
    }

    #[test]
    fn the_statistics_of_no_avalanche_are_undefined_not_zero() {
        let s = SeriesStats::of(&[], false);
        assert_eq!(s.avalanches, 0);
        assert!(s.mean_size.is_nan() && s.mean_size_sem.is_nan());
        assert_eq!(s.flow_rate_per_tau, None);
        assert_eq!(s.exponential, None);
    }
}
