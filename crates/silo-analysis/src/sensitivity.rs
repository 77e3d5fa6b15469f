//! Sensitivity of variants (the open choices of docs/model.md §9): each
//! variant of a sweep compared with its baseline, point by point and fit by
//! fit, with honest errors.
//!
//! A sweep with variants keeps each variant's series in
//! `DIR/series/<variant>/D3_G0.1/`, where `<variant>` is `baseline` or the
//! variant's difference from the base, `key=value` pairs joined by commas.
//! Each variant is analysed on its own (never pooled with another in a fit);
//! this module then takes, per variant,
//! - each series' `<s>` ± sem, `Q` and `E_k` with their errors;
//! - per `D` with at least two `Gamma`, the slope `b` of `ln <s> = a + b
//!   Gamma^0.5` and `<s0> = exp(a)` (the weighted fit of docs/model.md §6.1);
//! - per `Gamma` with at least two `D`, the exponents of `Q` and `E_k`
//!   against `D - 1` (§6.6);
//!
//! and their differences from the baseline's at the same `D` (and `Gamma`),
//! each with its standard error (the two errors in quadrature: variant and
//! baseline are independent runs) and its size in standard errors `z`. A
//! variant "moves" a quantity only when `|z| > 3`; otherwise the row says how
//! many avalanches per series would bring the difference it shows to 3
//! standard errors, assuming errors shrink as `1/sqrt(n)`.
//!
//! The comparison itself is in `sensitivity/compare.rs`; its table, figure
//! and terminal summary are in `sensitivity/output.rs`; the check that the
//! baseline's own draw is not what every comparison sees (a sign test
//! across the variants at each point) is `sensitivity/baseline_check.rs`.
//! With replicates of the baseline, the baseline compared with is their
//! pool, and each replicate is compared with the others
//! (`sensitivity/replicates.rs`). Variants that differ only in the value
//! of one numeric key (the pile's height at three values, with and without
//! frictional walls) are also set side by side against that value
//! (`sensitivity/levels.rs`).

mod baseline_check;
mod compare;
mod levels;
mod output;
pub mod replicates;

pub use baseline_check::{baseline_checks, sign_test_p, MIN_VARIANTS, SUSPECT_P};
pub use compare::{avalanches_to_resolve, compare_variants, compare_variants_with, OwnReference};
pub use levels::{level_curves, levels_figures, levels_table, LevelCurve, LevelPoint, MIN_LEVELS};
pub use output::{
    baseline_lines, figure, moves_line, pooled_line, summary, table, CHANCE_BEYOND_3SE,
};

use crate::stats::{SeriesResult, SettledPile};
use crate::study::{distinct, same, LimitSize, ScalingFit};
use serde::{Deserialize, Serialize};

/// A difference "moves" a quantity beyond this many standard errors.
pub const MOVES_SE: f64 = 3.0;

/// Name of the variant that changes nothing (as `silo sweep` writes it).
pub use silo_results::layout::BASELINE_VARIANT as BASELINE;

/// The quantities compared.
pub const QUANTITIES: [&str; 7] = [
    "<s>",
    "Q",
    "E_k",
    "slope",
    "<s0>",
    "Q exponent",
    "E_k exponent",
];

/// The keys and values a variant's name sets: `a=1,b.c=x` gives
/// `[("a", "1"), ("b.c", "x")]`. A comma not followed by a `key=` belongs to
/// the previous value (values such as arrays may hold commas). A name
/// without `=` (e.g. `baseline`) sets nothing.
pub fn settings(name: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    for part in name.split(',') {
        match part.split_once('=') {
            Some((k, v)) if !k.is_empty() && !k.contains(['[', '"', ' ']) => {
                out.push((k.to_string(), v.to_string()))
            }
            _ => match out.last_mut() {
                Some(last) => {
                    last.1.push(',');
                    last.1.push_str(part);
                }
                None => return Vec::new(),
            },
        }
    }
    out
}

/// The factor (keys joined by " + ") and level (values joined by ", ") of a
/// variant; the baseline's factor is "baseline" and its level "".
pub fn factor_level(name: &str) -> (String, String) {
    let s = settings(name);
    if s.is_empty() {
        return (name.to_string(), String::new());
    }
    let keys: Vec<&str> = s.iter().map(|p| p.0.as_str()).collect();
    let values: Vec<&str> = s.iter().map(|p| p.1.as_str()).collect();
    (keys.join(" + "), values.join(", "))
}

/// One series of a variant, as compared.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PointStats {
    pub outlet: f64,
    pub gravity: f64,
    pub path: String,
    pub n: usize,
    pub mean_size: Option<f64>,
    pub mean_size_error: Option<f64>,
    pub flow_rate_per_s: Option<f64>,
    pub flow_rate_per_s_error: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    pub kinetic_energy_mm2_s2_error: Option<f64>,
    /// Its cost (`summary.json`'s wall time), to plan confirmation runs.
    #[serde(default)]
    pub wall_seconds: Option<f64>,
    /// The settled pile before its outlet opened.
    #[serde(flatten)]
    pub pile: SettledPile,
    /// Not finished yet (read with `--partial`): interim numbers.
    #[serde(default)]
    pub unfinished: bool,
}

/// `ln <s> = a + b Gamma^0.5` at one outlet (§6.1).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SlopeFit {
    pub outlet: f64,
    pub points: usize,
    /// Mean avalanches per series of the fit.
    pub n_mean: f64,
    pub slope: f64,
    pub slope_err: Option<f64>,
    pub ln_s0: f64,
    pub ln_s0_err: Option<f64>,
    pub s0: f64,
    pub s0_err: Option<f64>,
    pub chi2_red: Option<f64>,
    /// A series of the fit is not finished yet: interim.
    #[serde(default)]
    pub unfinished: bool,
}

/// An exponent of `Q` or `E_k` against `D - 1` at one gravity (§6.6).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExponentFit {
    /// "Q" or "E_k".
    pub quantity: String,
    pub gravity: f64,
    pub points: usize,
    pub n_mean: f64,
    pub exponent: f64,
    pub exponent_err: Option<f64>,
    /// A series of the fit is not finished yet: interim.
    #[serde(default)]
    pub unfinished: bool,
}

/// Everything compared of one variant.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VariantResult {
    pub name: String,
    pub factor: String,
    pub level: String,
    /// Its own full analysis, relative to `DIR/analysis/` ("." for the
    /// baseline's, which is the top-level one).
    pub report_dir: String,
    pub series: Vec<PointStats>,
    pub slopes: Vec<SlopeFit>,
    pub exponents: Vec<ExponentFit>,
}

/// How two values are compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// `difference = ln(variant) - ln(baseline)` (`<s>`, `<s0>`).
    Log,
    /// `difference = variant - baseline`.
    Linear,
}

/// What a row says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The baseline's own value (no difference).
    Baseline,
    /// `|z| > 3`.
    Moves,
    /// `|z| <= 3`: `avalanches_to_resolve` says what would resolve it.
    WithinNoise,
    /// The baseline has no value here.
    NoBaseline,
    /// A value or an error is missing on either side.
    NoError,
}

impl Verdict {
    pub fn as_str(&self) -> &'static str {
        match self {
            Verdict::Baseline => "baseline",
            Verdict::Moves => "moves",
            Verdict::WithinNoise => "within noise",
            Verdict::NoBaseline => "no baseline",
            Verdict::NoError => "no error",
        }
    }
}

/// One row of `sensitivity.csv`: one quantity of one variant at one point
/// (`outlet` and `gravity` for series, `outlet` for the slope and `<s0>`,
/// `gravity` for the exponents).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Comparison {
    pub variant: String,
    pub factor: String,
    pub level: String,
    /// What the variant is compared with: the baseline's name, or for a
    /// replicate of the baseline, the pool of the other replicates (empty
    /// in the baseline's own rows).
    #[serde(default)]
    pub reference: String,
    pub quantity: String,
    pub outlet: Option<f64>,
    pub gravity: Option<f64>,
    /// Avalanches per series (for a fit: the mean over its series).
    pub n: Option<f64>,
    pub value: Option<f64>,
    pub err: Option<f64>,
    pub baseline_n: Option<f64>,
    pub baseline_value: Option<f64>,
    pub baseline_err: Option<f64>,
    pub scale: Scale,
    pub difference: Option<f64>,
    pub difference_err: Option<f64>,
    /// `difference / difference_err`.
    pub z: Option<f64>,
    /// `value / baseline_value - 1`.
    pub relative_change: Option<f64>,
    pub verdict: Verdict,
    /// Avalanches per series (variant and baseline alike) at which the
    /// difference shown would reach 3 standard errors; only when it does
    /// not yet.
    pub avalanches_to_resolve: Option<f64>,
    /// Fewer avalanches per series than `min_avalanches` on either side:
    /// the errors themselves are uncertain.
    pub few_avalanches: bool,
    /// A series on either side is not finished yet (`--partial`): the row
    /// is interim.
    #[serde(default)]
    pub unfinished: bool,
    pub note: String,
}

/// The comparison of a sweep's variants with its baseline.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sensitivity {
    pub baseline: String,
    /// The runs pooled into the baseline (`replicate=1` is its own folder,
    /// `replicate=k` the variants `silo sweep --replicates` adds); empty
    /// when the baseline is its own folder alone.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pooled: Vec<String>,
    /// Whether the baseline has any series.
    pub baseline_found: bool,
    pub moves_threshold_se: f64,
    /// Every variant, the baseline first when there is one.
    pub variants: Vec<VariantResult>,
    pub rows: Vec<Comparison>,
    /// Per quantity and point: do the variants fall on one side of the
    /// baseline more often than chance allows (the baseline's own draw off)?
    #[serde(default)]
    pub baseline_checks: Vec<BaselineCheck>,
    /// The numeric keys' responses (`sensitivity/levels.rs`): variants
    /// that differ only in one key's value, side by side.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub levels: Vec<LevelCurve>,
    pub warnings: Vec<String>,
}

/// The signs of every variant's difference from the baseline at one point,
/// for one quantity (`sensitivity/baseline_check.rs`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BaselineCheck {
    pub quantity: String,
    pub outlet: Option<f64>,
    pub gravity: Option<f64>,
    /// Variants compared here with a non-zero difference.
    pub variants: usize,
    pub above: usize,
    pub below: usize,
    /// Two-sided exact sign test.
    pub sign_test_p: f64,
    /// Median over the variants of `value / baseline_value - 1`.
    pub median_relative_change: Option<f64>,
    /// `sign_test_p` below [`SUSPECT_P`].
    pub suspect: bool,
}

/// The numbers of one variant that are compared, taken from its own
/// analysis: its series, their limit sizes and their scaling fits (the
/// report's `series`, `limits` and `scalings`).
pub fn variant_result(
    name: &str,
    report_dir: &str,
    series: &[SeriesResult],
    limits: &[LimitSize],
    scalings: &[ScalingFit],
) -> VariantResult {
    let (factor, level) = factor_level(name);
    let all = series;
    let series: Vec<PointStats> = all
        .iter()
        .map(|s| PointStats {
            outlet: s.outlet,
            gravity: s.gravity,
            path: s.path.clone(),
            n: s.n,
            mean_size: s.mean_size,
            mean_size_error: s.mean_size_error,
            flow_rate_per_s: s.flow_rate_per_s,
            flow_rate_per_s_error: s.flow_rate_per_s_error,
            kinetic_energy_mm2_s2: s.kinetic_energy_mm2_s2,
            kinetic_energy_mm2_s2_error: s.kinetic_energy_mm2_s2_error,
            wall_seconds: s.wall_seconds,
            pile: s.pile,
            unfinished: s.unfinished.is_some(),
        })
        .collect();
    let unfinished =
        |keep: &dyn Fn(&PointStats) -> bool| series.iter().any(|p| keep(p) && p.unfinished);
    // Mean avalanches of the series a fit can use (positive value and error).
    let n_mean = |keep: &dyn Fn(&PointStats) -> bool| {
        let n: Vec<f64> = series
            .iter()
            .filter(|p| keep(p))
            .map(|p| p.n as f64)
            .collect();
        if n.is_empty() {
            0.0
        } else {
            n.iter().sum::<f64>() / n.len() as f64
        }
    };
    let positive =
        |v: Option<f64>, e: Option<f64>| v.is_some_and(|v| v > 0.0) && e.is_some_and(|e| e > 0.0);
    let slopes = limits
        .iter()
        .filter_map(|l| {
            let f = l.fit_gamma?;
            Some(SlopeFit {
                outlet: l.outlet,
                points: l.points_gamma,
                n_mean: n_mean(&|p| {
                    same(p.outlet, l.outlet) && positive(p.mean_size, p.mean_size_error)
                }),
                slope: f.b,
                slope_err: f.sigma_b,
                ln_s0: f.a,
                ln_s0_err: f.sigma_a,
                s0: f.a.exp(),
                s0_err: f.sigma_a.map(|e| e * f.a.exp()),
                chi2_red: f.chi2_red(),
                unfinished: unfinished(&|p| same(p.outlet, l.outlet)),
            })
        })
        .collect();
    let mut exponents = Vec::new();
    for (quantity, relation) in [("Q", "Q vs D-1"), ("E_k", "E_k vs D-1")] {
        for g in distinct(all.iter().map(|s| s.gravity)) {
            let group = format!("Γ={g}");
            let Some(law) = scalings
                .iter()
                .find(|s| s.relation == relation && s.group == group)
                .and_then(|s| s.law.map(|l| (s.points, l)))
            else {
                continue;
            };
            let keep = |p: &PointStats| {
                same(p.gravity, g)
                    && p.outlet > 1.0
                    && if quantity == "Q" {
                        positive(p.flow_rate_per_s, p.flow_rate_per_s_error)
                    } else {
                        positive(p.kinetic_energy_mm2_s2, p.kinetic_energy_mm2_s2_error)
                    }
            };
            exponents.push(ExponentFit {
                quantity: quantity.into(),
                gravity: g,
                points: law.0,
                n_mean: n_mean(&keep),
                exponent: law.1.exponent,
                exponent_err: law.1.exponent_err,
                unfinished: unfinished(&keep),
            });
        }
    }
    VariantResult {
        name: name.to_string(),
        factor,
        level,
        report_dir: report_dir.to_string(),
        series,
        slopes,
        exponents,
    }
}
