//! Sensitivity of variants (issue 11 §3): each variant of a sweep compared
//! with its baseline, point by point and fit by fit, with honest errors.
//!
//! A sweep with variants keeps each variant's series in
//! `DIR/series/<variant>/D3_G0.1/`, where `<variant>` is `baseline` or the
//! variant's difference from the base, `key=value` pairs joined by commas.
//! Each variant is analysed on its own (never pooled with another in a fit);
//! this module then takes, per variant,
//! - each series' `<s>` ± sem, `Q` and `E_k` with their errors;
//! - per `D` with at least two `Gamma`, the slope `b` of `ln <s> = a + b
//!   Gamma^0.5` and `<s0> = exp(a)` (the weighted fit of MODEL.md §6.1);
//! - per `Gamma` with at least two `D`, the exponents of `Q` and `E_k`
//!   against `D - 1` (§6.6);
//!
//! and their differences from the baseline's at the same `D` (and `Gamma`),
//! each with its standard error (the two errors in quadrature: variant and
//! baseline are independent runs) and its size in standard errors `z`. A
//! variant "moves" a quantity only when `|z| > 3`; otherwise the row says how
//! many avalanches per series would bring the difference it shows to 3
//! standard errors, assuming errors shrink as `1/sqrt(n)`.

use crate::figures::fmt_point;
use crate::plot::{Figure, Panel, Pt, Series};
use crate::study::{distinct, same};
use crate::tables::{Cell, Table};
use crate::AnalysisReport;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// A difference "moves" a quantity beyond this many standard errors.
pub const MOVES_SE: f64 = 3.0;

/// Name of the variant that changes nothing (as `silo sweep` writes it).
pub const BASELINE: &str = "baseline";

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
    pub mean_size_sem: Option<f64>,
    pub flow_rate_per_s: Option<f64>,
    pub flow_rate_per_s_err: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    pub kinetic_energy_mm2_s2_err: Option<f64>,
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
    pub note: String,
}

/// The comparison of a sweep's variants with its baseline.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sensitivity {
    pub baseline: String,
    /// Whether the baseline has any series.
    pub baseline_found: bool,
    pub moves_threshold_se: f64,
    /// Every variant, the baseline first when there is one.
    pub variants: Vec<VariantResult>,
    pub rows: Vec<Comparison>,
    pub warnings: Vec<String>,
}

/// The numbers of one variant that are compared, taken from its own analysis `r`.
pub fn variant_result(name: &str, report_dir: &str, r: &AnalysisReport) -> VariantResult {
    let (factor, level) = factor_level(name);
    let series: Vec<PointStats> = r
        .series
        .iter()
        .map(|s| PointStats {
            outlet: s.outlet,
            gravity: s.gravity,
            path: s.path.clone(),
            n: s.n,
            mean_size: s.mean_size,
            mean_size_sem: s.mean_size_sem,
            flow_rate_per_s: s.flow_rate_per_s,
            flow_rate_per_s_err: s.flow_rate_per_s_err,
            kinetic_energy_mm2_s2: s.kinetic_energy_mm2_s2,
            kinetic_energy_mm2_s2_err: s.kinetic_energy_mm2_s2_err,
        })
        .collect();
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
    let slopes = r
        .limits
        .iter()
        .filter_map(|l| {
            let f = l.fit_gamma?;
            Some(SlopeFit {
                outlet: l.outlet,
                points: l.points_gamma,
                n_mean: n_mean(&|p| {
                    same(p.outlet, l.outlet) && positive(p.mean_size, p.mean_size_sem)
                }),
                slope: f.b,
                slope_err: f.sigma_b,
                ln_s0: f.a,
                ln_s0_err: f.sigma_a,
                s0: f.a.exp(),
                s0_err: f.sigma_a.map(|e| e * f.a.exp()),
                chi2_red: f.chi2_red(),
            })
        })
        .collect();
    let mut exponents = Vec::new();
    for (quantity, relation) in [("Q", "Q vs D-1"), ("E_k", "E_k vs D-1")] {
        for g in distinct(r.series.iter().map(|s| s.gravity)) {
            let group = format!("Γ={g}");
            let Some(law) = r
                .scalings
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
                        positive(p.flow_rate_per_s, p.flow_rate_per_s_err)
                    } else {
                        positive(p.kinetic_energy_mm2_s2, p.kinetic_energy_mm2_s2_err)
                    }
            };
            exponents.push(ExponentFit {
                quantity: quantity.into(),
                gravity: g,
                points: law.0,
                n_mean: n_mean(&keep),
                exponent: law.1.exponent,
                exponent_err: law.1.exponent_err,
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

/// A value with its error and avalanches per series, on one side.
#[derive(Debug, Clone, Copy, Default)]
struct Side {
    value: Option<f64>,
    err: Option<f64>,
    n: Option<f64>,
}

/// `9 (e1² n1 + e2² n2) / Δ²`: with errors `e ∝ 1/sqrt(n)`, the avalanches
/// per series (both sides alike) at which `|Δ|` is 3 combined errors.
pub fn avalanches_to_resolve(diff: f64, e1: f64, n1: f64, e2: f64, n2: f64) -> Option<f64> {
    let need = MOVES_SE * MOVES_SE * (e1 * e1 * n1 + e2 * e2 * n2) / (diff * diff);
    (need.is_finite() && need > 0.0).then(|| need.ceil())
}

/// One row: the variant's side against the baseline's (`None`: no
/// baseline value at this point).
#[allow(clippy::too_many_arguments)]
fn compare(
    v: &VariantResult,
    quantity: &str,
    outlet: Option<f64>,
    gravity: Option<f64>,
    scale: Scale,
    mine: Side,
    base: Option<Side>,
    is_baseline: bool,
    min_avalanches: usize,
) -> Comparison {
    let mut row = compare_values(v, quantity, outlet, gravity, scale, mine, base, is_baseline);
    let few = |s: Option<Side>| {
        s.and_then(|s| s.n)
            .is_some_and(|n| n < min_avalanches as f64)
    };
    if few(Some(mine)) || (!is_baseline && few(base)) {
        row.few_avalanches = true;
        let msg = format!("fewer than {min_avalanches} avalanches per series: the errors themselves are uncertain");
        row.note = if row.note.is_empty() {
            msg
        } else {
            format!("{}; {msg}", row.note)
        };
    }
    row
}

#[allow(clippy::too_many_arguments)]
fn compare_values(
    v: &VariantResult,
    quantity: &str,
    outlet: Option<f64>,
    gravity: Option<f64>,
    scale: Scale,
    mine: Side,
    base: Option<Side>,
    is_baseline: bool,
) -> Comparison {
    let mut row = Comparison {
        variant: v.name.clone(),
        factor: v.factor.clone(),
        level: v.level.clone(),
        quantity: quantity.into(),
        outlet,
        gravity,
        n: mine.n,
        value: mine.value,
        err: mine.err,
        baseline_n: base.and_then(|b| b.n),
        baseline_value: base.and_then(|b| b.value),
        baseline_err: base.and_then(|b| b.err),
        scale,
        difference: None,
        difference_err: None,
        z: None,
        relative_change: None,
        verdict: Verdict::NoError,
        avalanches_to_resolve: None,
        few_avalanches: false,
        note: String::new(),
    };
    if is_baseline {
        row.verdict = Verdict::Baseline;
        (row.baseline_n, row.baseline_value, row.baseline_err) = (None, None, None);
        return row;
    }
    let Some(base) = base else {
        row.verdict = Verdict::NoBaseline;
        row.note = "the baseline has no value here".into();
        return row;
    };
    let (Some(x), Some(b)) = (mine.value, base.value) else {
        row.note = if mine.value.is_none() {
            "no value in this variant"
        } else {
            "no value in the baseline"
        }
        .into();
        return row;
    };
    // On the log scale, values are <s> or <s0> and errors their own; the
    // error of the logarithm is err/value.
    let (dx, ex, eb) = match scale {
        Scale::Linear => (x - b, mine.err, base.err),
        Scale::Log => {
            if !(x > 0.0 && b > 0.0) {
                row.note = "a value <= 0: no logarithm".into();
                return row;
            }
            (
                x.ln() - b.ln(),
                mine.err.map(|e| e / x),
                base.err.map(|e| e / b),
            )
        }
    };
    row.difference = Some(dx);
    if b != 0.0 {
        row.relative_change = Some(x / b - 1.0);
    }
    let (Some(ex), Some(eb)) = (ex.filter(|e| e.is_finite()), eb.filter(|e| e.is_finite())) else {
        row.note = "no error on one side: no size in standard errors".into();
        return row;
    };
    let se = ex.hypot(eb);
    if se <= 0.0 {
        row.note = "zero error on both sides: no size in standard errors".into();
        return row;
    }
    row.difference_err = Some(se);
    let z = dx / se;
    row.z = Some(z);
    if z.abs() > MOVES_SE {
        row.verdict = Verdict::Moves;
        return row;
    }
    row.verdict = Verdict::WithinNoise;
    match (mine.n, base.n) {
        (Some(n1), Some(n2)) if dx != 0.0 && n1 > 0.0 && n2 > 0.0 => {
            row.avalanches_to_resolve = avalanches_to_resolve(dx, ex, n1, eb, n2);
        }
        _ if dx == 0.0 => {
            row.note = "no difference at all: no number of avalanches resolves it".into()
        }
        _ => {}
    }
    row
}

fn point_sides(p: &PointStats) -> [(&'static str, Scale, Side); 3] {
    let n = Some(p.n as f64);
    [
        (
            "<s>",
            Scale::Log,
            Side {
                value: p.mean_size,
                err: p.mean_size_sem,
                n,
            },
        ),
        (
            "Q",
            Scale::Linear,
            Side {
                value: p.flow_rate_per_s,
                err: p.flow_rate_per_s_err,
                n,
            },
        ),
        (
            "E_k",
            Scale::Linear,
            Side {
                value: p.kinetic_energy_mm2_s2,
                err: p.kinetic_energy_mm2_s2_err,
                n,
            },
        ),
    ]
}

fn slope_sides(f: &SlopeFit) -> [(&'static str, Scale, Side); 2] {
    let n = Some(f.n_mean);
    [
        (
            "slope",
            Scale::Linear,
            Side {
                value: Some(f.slope),
                err: f.slope_err,
                n,
            },
        ),
        (
            "<s0>",
            Scale::Log,
            Side {
                value: Some(f.s0),
                err: f.s0_err,
                n,
            },
        ),
    ]
}

fn exponent_side(f: &ExponentFit) -> Side {
    Side {
        value: Some(f.exponent),
        err: f.exponent_err,
        n: Some(f.n_mean),
    }
}

/// Compares every variant with the one named `baseline`. `variants` holds
/// each variant's result, in the order to report them.
/// Rows with fewer than `min_avalanches` avalanches per series (on either
/// side) are flagged.
pub fn compare_variants(
    baseline: &str,
    mut variants: Vec<VariantResult>,
    min_avalanches: usize,
) -> Sensitivity {
    let mut warnings = Vec::new();
    if let Some(i) = variants.iter().position(|v| v.name == baseline) {
        let b = variants.remove(i);
        variants.insert(0, b);
    }
    let base = variants.first().filter(|v| v.name == baseline).cloned();
    let baseline_found = base.as_ref().is_some_and(|b| !b.series.is_empty());
    if !baseline_found {
        warnings.push(format!(
            "sensitivity: no finished series of the baseline `{baseline}` (series/{baseline}/): no differences"
        ));
    }
    let mut rows = Vec::new();
    for v in &variants {
        let is_base = v.name == baseline;
        for (i, p) in v.series.iter().enumerate() {
            if v.series[..i]
                .iter()
                .any(|q| same(q.outlet, p.outlet) && same(q.gravity, p.gravity))
            {
                warnings.push(format!(
                    "sensitivity: {}: two series at {}; only the first ({}) is compared",
                    v.name,
                    fmt_point(Some(p.outlet), Some(p.gravity)),
                    v.series[..i]
                        .iter()
                        .find(|q| same(q.outlet, p.outlet) && same(q.gravity, p.gravity))
                        .map(|q| q.path.as_str())
                        .unwrap_or("")
                ));
                continue;
            }
            let bp = base.as_ref().and_then(|b| {
                b.series
                    .iter()
                    .find(|q| same(q.outlet, p.outlet) && same(q.gravity, p.gravity))
            });
            if !is_base && bp.is_none() && baseline_found {
                warnings.push(format!(
                    "sensitivity: {}: the baseline has no series at {}: not compared there",
                    v.name,
                    fmt_point(Some(p.outlet), Some(p.gravity))
                ));
            }
            let bsides = bp.map(point_sides);
            for (k, (q, scale, side)) in point_sides(p).into_iter().enumerate() {
                rows.push(compare(
                    v,
                    q,
                    Some(p.outlet),
                    Some(p.gravity),
                    scale,
                    side,
                    bsides.map(|b| b[k].2),
                    is_base,
                    min_avalanches,
                ));
            }
        }
        if let (false, Some(b)) = (is_base, base.as_ref()) {
            for p in &b.series {
                if !v
                    .series
                    .iter()
                    .any(|q| same(q.outlet, p.outlet) && same(q.gravity, p.gravity))
                {
                    warnings.push(format!(
                        "sensitivity: {}: no finished series at {} where the baseline has one",
                        v.name,
                        fmt_point(Some(p.outlet), Some(p.gravity))
                    ));
                }
            }
        }
        for f in &v.slopes {
            let bf = base
                .as_ref()
                .and_then(|b| b.slopes.iter().find(|g| same(g.outlet, f.outlet)));
            let bsides = bf.map(slope_sides);
            for (k, (q, scale, side)) in slope_sides(f).into_iter().enumerate() {
                rows.push(compare(
                    v,
                    q,
                    Some(f.outlet),
                    None,
                    scale,
                    side,
                    bsides.map(|b| b[k].2),
                    is_base,
                    min_avalanches,
                ));
            }
        }
        for f in &v.exponents {
            let bf = base.as_ref().and_then(|b| {
                b.exponents
                    .iter()
                    .find(|g| g.quantity == f.quantity && same(g.gravity, f.gravity))
            });
            rows.push(compare(
                v,
                &format!("{} exponent", f.quantity),
                None,
                Some(f.gravity),
                Scale::Linear,
                exponent_side(f),
                bf.map(exponent_side),
                is_base,
                min_avalanches,
            ));
        }
    }
    Sensitivity {
        baseline: baseline.to_string(),
        baseline_found,
        moves_threshold_se: MOVES_SE,
        variants,
        rows,
        warnings,
    }
}

fn num(v: Option<f64>) -> Cell {
    Cell::Num(v)
}

/// `sensitivity.csv` / `.json`'s rows.
pub fn table(s: &Sensitivity) -> Table {
    let mut t = Table::new(
        "sensitivity",
        &[
            "variant",
            "factor",
            "level",
            "quantity",
            "outlet",
            "gravity",
            "n",
            "value",
            "err",
            "baseline_n",
            "baseline_value",
            "baseline_err",
            "compared_on",
            "difference",
            "difference_err",
            "z",
            "relative_change",
            "verdict",
            "avalanches_to_resolve",
            "few_avalanches",
            "note",
        ],
    );
    for r in &s.rows {
        t.push(vec![
            Cell::Text(r.variant.clone()),
            Cell::Text(r.factor.clone()),
            Cell::Text(r.level.clone()),
            Cell::Text(r.quantity.clone()),
            num(r.outlet),
            num(r.gravity),
            num(r.n),
            num(r.value),
            num(r.err),
            num(r.baseline_n),
            num(r.baseline_value),
            num(r.baseline_err),
            Cell::Text(
                match r.scale {
                    Scale::Log => "ln",
                    Scale::Linear => "value",
                }
                .into(),
            ),
            num(r.difference),
            num(r.difference_err),
            num(r.z),
            num(r.relative_change),
            Cell::Text(r.verdict.as_str().into()),
            num(r.avalanches_to_resolve),
            Cell::Bool(Some(r.few_avalanches)),
            Cell::Text(r.note.clone()),
        ]);
    }
    t
}

/// The rows of one variant and quantity at one point.
fn row<'a>(
    s: &'a Sensitivity,
    variant: &str,
    quantity: &str,
    outlet: Option<f64>,
    gravity: Option<f64>,
) -> Option<&'a Comparison> {
    let eq = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => same(a, b),
        (None, None) => true,
        _ => false,
    };
    s.rows.iter().find(|r| {
        r.variant == variant
            && r.quantity == quantity
            && eq(r.outlet, outlet)
            && eq(r.gravity, gravity)
    })
}

/// The figure: for each variant (one row each), (a) the change of `ln <s>`
/// at every `(D, Gamma)` and (b) the change of the slope of `ln <s>`
/// against `Gamma^0.5` at every `D`, with one-standard-error bars. Filled
/// markers: beyond 3 standard errors ("moves"); open: within noise.
pub fn figure(s: &Sensitivity) -> Figure {
    let others: Vec<&VariantResult> = s.variants.iter().filter(|v| v.name != s.baseline).collect();
    let rows = others.len();
    // Top row first: variant i sits at y = rows - 1 - i.
    let y_of = |i: usize| (rows - 1 - i) as f64;
    let ticks: Vec<(f64, String)> = others
        .iter()
        .enumerate()
        .map(|(i, v)| (y_of(i), v.name.clone()))
        .collect();
    let longest = ticks.iter().map(|t| t.1.chars().count()).max().unwrap_or(8);
    let label_area = (longest as u32 * 8 + 24).clamp(78, 420);
    let y_extent = if rows == 0 {
        vec![-0.5, 0.5]
    } else {
        vec![-0.5, rows as f64 - 0.5]
    };
    let points: Vec<(f64, f64)> = {
        let mut p: Vec<(f64, f64)> = s
            .rows
            .iter()
            .filter(|r| r.quantity == "<s>" && r.verdict != Verdict::Baseline)
            .filter_map(|r| Some((r.outlet?, r.gravity?)))
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        p.dedup_by(|a, b| same(a.0, b.0) && same(a.1, b.1));
        p
    };
    let outlets: Vec<f64> = distinct(
        s.rows
            .iter()
            .filter(|r| r.quantity == "slope" && r.verdict != Verdict::Baseline)
            .filter_map(|r| r.outlet),
    );
    // Points of one variant row spread over +-0.25 around it, the first on top.
    let offset = |k: usize, n: usize| {
        if n <= 1 {
            0.0
        } else {
            0.25 - 0.5 * k as f64 / (n - 1) as f64
        }
    };
    let panel = |caption: &str, x_label: &str, labels: bool| {
        let mut p = Panel::new(caption, x_label, "", false, false);
        p.y_ticks = ticks
            .iter()
            .map(|(y, l)| (*y, if labels { l.clone() } else { String::new() }))
            .collect();
        p.y_label_area = Some(if labels { label_area } else { 24 });
        p.y_extent = y_extent.clone();
        p.vlines.push((0.0, "baseline".into()));
        p
    };
    let mut pa = panel(
        "(a) change of ln<s> at each (D, Γ)",
        "Δ ln<s> (variant − baseline)",
        true,
    );
    pa.legend_title = "point".into();
    pa.empty_note = "no variant shares a point with the baseline".into();
    let mut pb = panel(
        "(b) change of the slope of ln<s> vs Γ^0.5",
        "Δ slope (variant − baseline)",
        false,
    );
    pb.legend_title = "outlet".into();
    pb.empty_note = "no slope: a variant and the baseline need two Γ at one D".into();
    let add = |series: &mut Series, r: Option<&Comparison>, y: f64| {
        let Some(r) = r else { return };
        let (Some(d), Some(e)) = (r.difference, r.difference_err) else {
            return;
        };
        let pt = Pt {
            x: d,
            y,
            xerr: Some(e),
            yerr: None,
        };
        if r.verdict == Verdict::Moves {
            series.points.push(pt);
        } else {
            series.open_points.push(pt);
        }
    };
    for (k, &(d, g)) in points.iter().enumerate() {
        let mut series = Series::new(fmt_point(Some(d), Some(g)), k);
        for (i, v) in others.iter().enumerate() {
            add(
                &mut series,
                row(s, &v.name, "<s>", Some(d), Some(g)),
                y_of(i) + offset(k, points.len()),
            );
        }
        pa.series.push(series);
    }
    for (k, &d) in outlets.iter().enumerate() {
        let mut series = Series::new(fmt_point(Some(d), None), k);
        for (i, v) in others.iter().enumerate() {
            add(
                &mut series,
                row(s, &v.name, "slope", Some(d), None),
                y_of(i) + offset(k, outlets.len()),
            );
        }
        pb.series.push(series);
    }
    let width = 1100 + 600 + label_area;
    let height = (160 + 40 * rows as u32).max(600);
    Figure {
        stem: "sensitivity".into(),
        title: format!("Sensitivity of ln<s> and of its gravity slope to each variant (vs {})", s.baseline),
        caption: format!(
            "One row per variant. (a) ln<s>(variant) − ln<s>(baseline) at each (D, Γ), (b) the change of the slope b of \
             ln<s> = a + b Γ^0.5 at each D; bars: one standard error (both sides in quadrature). Filled markers: the \
             variant moves the quantity (|Δ| > {MOVES_SE} standard errors); open: within noise (the table gives the \
             avalanches per series that would resolve the difference shown)."
        ),
        panels: vec![pa, pb],
        size: Some((width, height)),
    }
}

/// `z` with one decimal, two near the threshold (so that 3.04 does not
/// read as 3.0 beside "MOVES").
fn fmt_z(z: f64) -> String {
    if (z.abs() - MOVES_SE).abs() < 0.1 {
        format!("{z:+.2}σ")
    } else {
        format!("{z:+.1}σ")
    }
}

/// A compact cell: `+16% (1.3σ; n≈520)`, or `+61% (3.4σ) MOVES`.
fn cell(r: Option<&Comparison>, label: &str) -> String {
    let Some(r) = r else {
        return String::new();
    };
    let change = match (r.scale, r.relative_change, r.difference) {
        (Scale::Log, Some(c), _) => format!("{:+.0}%", 100.0 * c),
        (Scale::Linear, _, Some(d)) if label == "slope" || label.ends_with("exp") => {
            format!("{d:+.3}")
        }
        (Scale::Linear, Some(c), _) => format!("{:+.1}%", 100.0 * c),
        (_, _, Some(d)) => format!("{d:+.3}"),
        _ => "–".into(),
    };
    let tail = match (r.verdict, r.z) {
        (Verdict::Moves, Some(z)) if r.few_avalanches => {
            format!(" ({}) MOVES (few avalanches)", fmt_z(z))
        }
        (Verdict::Moves, Some(z)) => format!(" ({}) MOVES", fmt_z(z)),
        (Verdict::WithinNoise, Some(z)) => match r.avalanches_to_resolve {
            Some(n) if n >= 1e5 => format!(" ({}; n≈{n:.1e})", fmt_z(z)),
            Some(n) => format!(" ({}; n≈{n:.0})", fmt_z(z)),
            None => format!(" ({})", fmt_z(z)),
        },
        (Verdict::NoBaseline, _) => " (no baseline)".into(),
        _ => " (no error)".into(),
    };
    format!("{label} {change}{tail}")
}

/// The terminal's sensitivity table: per variant one line per `(D, Gamma)`
/// (changes of `<s>`, `Q`, `E_k`), one per `D` (slope, `<s0>`) and one per
/// `Gamma` (exponents).
pub fn summary(s: &Sensitivity) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\nSensitivity vs `{}`: change (z = change in standard errors); MOVES when |z| > {MOVES_SE}, \
         else n ≈ avalanches per series that would resolve the change shown",
        s.baseline
    );
    if !s.baseline_found {
        let _ = writeln!(out, "  no baseline series: nothing to compare");
        return out;
    }
    let w = s
        .variants
        .iter()
        .map(|v| v.name.chars().count())
        .max()
        .unwrap_or(8)
        .max(8);
    let _ = writeln!(out, "{:<w$}  {:<14} changes", "variant", "at");
    for v in s.variants.iter().filter(|v| v.name != s.baseline) {
        let mut lines: Vec<(String, Vec<String>)> = Vec::new();
        let mut line = |at: String, cells: Vec<String>, _: &mut String| {
            lines.push((at, cells.into_iter().filter(|c| !c.is_empty()).collect()));
        };
        for p in &v.series {
            let (d, g) = (Some(p.outlet), Some(p.gravity));
            line(
                fmt_point(d, g),
                vec![
                    cell(row(s, &v.name, "<s>", d, g), "<s>"),
                    cell(row(s, &v.name, "Q", d, g), "Q"),
                    cell(row(s, &v.name, "E_k", d, g), "E_k"),
                ],
                &mut out,
            );
        }
        for f in &v.slopes {
            let d = Some(f.outlet);
            line(
                fmt_point(d, None),
                vec![
                    cell(row(s, &v.name, "slope", d, None), "slope"),
                    cell(row(s, &v.name, "<s0>", d, None), "<s0>"),
                ],
                &mut out,
            );
        }
        for g in distinct(v.exponents.iter().map(|f| f.gravity)) {
            let gg = Some(g);
            line(
                fmt_point(None, gg),
                vec![
                    cell(row(s, &v.name, "Q exponent", None, gg), "Q exp"),
                    cell(row(s, &v.name, "E_k exponent", None, gg), "E_k exp"),
                ],
                &mut out,
            );
        }
        if lines.is_empty() {
            lines.push(("–".into(), vec!["no finished series".into()]));
        }
        for (i, (at, cells)) in lines.iter().enumerate() {
            let name = if i == 0 { v.name.as_str() } else { "" };
            let _ = writeln!(out, "{name:<w$}  {at:<14} {}", cells.join("   "));
        }
    }
    let _ = writeln!(out, "{}; table: sensitivity.csv", moves_line(s));
    out
}

/// Two-sided probability of `|z| > 3` for a Gaussian: 0.0027.
pub const CHANCE_BEYOND_3SE: f64 = 0.002_699_796;

/// "2 of 40 comparisons move beyond 3 standard errors (0.1 expected by
/// chance alone ...)".
pub fn moves_line(s: &Sensitivity) -> String {
    let moves = s
        .rows
        .iter()
        .filter(|r| r.verdict == Verdict::Moves)
        .count();
    let tested = s
        .rows
        .iter()
        .filter(|r| matches!(r.verdict, Verdict::Moves | Verdict::WithinNoise))
        .count();
    format!(
        "{moves} of {tested} comparisons move beyond {MOVES_SE} standard errors ({:.1} expected by chance alone \
         if no variant changed anything, Gaussian errors)",
        tested as f64 * CHANCE_BEYOND_3SE
    )
}
