//! The comparison of each variant with the baseline: differences, their
//! standard errors, `z`, the verdict and the avalanches that would resolve
//! a difference within noise.

use super::{
    Comparison, ExponentFit, PointStats, Scale, Sensitivity, SlopeFit, VariantResult, Verdict,
    MOVES_SE,
};
use crate::study::{fmt_point, same};

/// A variant compared with a reference of its own instead of the baseline:
/// a replicate of the baseline against the pool of the others.
#[derive(Debug, Clone)]
pub struct OwnReference {
    /// The variant so compared.
    pub variant: String,
    /// What the reference is, in words (e.g. `replicate=2 + replicate=3`).
    pub label: String,
    /// The reference's numbers.
    pub result: VariantResult,
}

/// A value with its error and avalanches per series, on one side.
#[derive(Debug, Clone, Copy, Default)]
struct Side {
    value: Option<f64>,
    err: Option<f64>,
    n: Option<f64>,
    /// From a series not finished yet (or a fit over one).
    unfinished: bool,
}

/// `9 (e1² n1 + e2² n2) / Δ²`: with errors `e ∝ 1/sqrt(n)`, the avalanches
/// per series (both sides alike) at which `|Δ|` is 3 combined errors.
pub fn avalanches_to_resolve(diff: f64, e1: f64, n1: f64, e2: f64, n2: f64) -> Option<f64> {
    let need = MOVES_SE * MOVES_SE * (e1 * e1 * n1 + e2 * e2 * n2) / (diff * diff);
    (need.is_finite() && need > 0.0).then(|| need.ceil())
}

/// What one row compares: a quantity at a point (`outlet` and `gravity` for
/// a series, `outlet` for the slope and `<s0>`, `gravity` for the
/// exponents), on a scale.
#[derive(Debug, Clone)]
struct At {
    quantity: String,
    outlet: Option<f64>,
    gravity: Option<f64>,
    scale: Scale,
}

impl At {
    fn new(quantity: &str, outlet: Option<f64>, gravity: Option<f64>, scale: Scale) -> Self {
        At {
            quantity: quantity.into(),
            outlet,
            gravity,
            scale,
        }
    }
}

/// One row: the variant's side against the baseline's (`None`: no
/// baseline value at this point), flagged when either side has fewer than
/// `min_avalanches` avalanches per series.
fn compare(
    v: &VariantResult,
    reference: &str,
    at: &At,
    mine: Side,
    base: Option<Side>,
    is_baseline: bool,
    min_avalanches: usize,
) -> Comparison {
    let mut row = compare_values(v, at, mine, base, is_baseline);
    if !is_baseline {
        row.reference = reference.to_string();
    }
    row.unfinished = mine.unfinished || (!is_baseline && base.is_some_and(|b| b.unfinished));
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

/// The difference, its error, `z` and the verdict of one row.
fn compare_values(
    v: &VariantResult,
    at: &At,
    mine: Side,
    base: Option<Side>,
    is_baseline: bool,
) -> Comparison {
    let scale = at.scale;
    let mut row = Comparison {
        variant: v.name.clone(),
        factor: v.factor.clone(),
        level: v.level.clone(),
        reference: String::new(),
        quantity: at.quantity.clone(),
        outlet: at.outlet,
        gravity: at.gravity,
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
        unfinished: false,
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

/// What is compared of one series: `<s>` (on the log scale), `Q` and `E_k`.
fn point_sides(p: &PointStats) -> Vec<(At, Side)> {
    let (d, g) = (Some(p.outlet), Some(p.gravity));
    let side = |value, err| Side {
        value,
        err,
        n: Some(p.n as f64),
        unfinished: p.unfinished,
    };
    vec![
        (
            At::new("<s>", d, g, Scale::Log),
            side(p.mean_size, p.mean_size_error),
        ),
        (
            At::new("Q", d, g, Scale::Linear),
            side(p.flow_rate_per_s, p.flow_rate_per_s_error),
        ),
        (
            At::new("E_k", d, g, Scale::Linear),
            side(p.kinetic_energy_mm2_s2, p.kinetic_energy_mm2_s2_error),
        ),
    ]
}

/// What is compared of one outlet's fit: its slope and `<s0>` (on the log scale).
fn slope_sides(f: &SlopeFit) -> Vec<(At, Side)> {
    let d = Some(f.outlet);
    let side = |value, err| Side {
        value: Some(value),
        err,
        n: Some(f.n_mean),
        unfinished: f.unfinished,
    };
    vec![
        (
            At::new("slope", d, None, Scale::Linear),
            side(f.slope, f.slope_err),
        ),
        (At::new("<s0>", d, None, Scale::Log), side(f.s0, f.s0_err)),
    ]
}

/// What is compared of one gravity's exponent fit: the exponent.
fn exponent_sides(f: &ExponentFit) -> Vec<(At, Side)> {
    let at = At::new(
        &format!("{} exponent", f.quantity),
        None,
        Some(f.gravity),
        Scale::Linear,
    );
    let side = Side {
        value: Some(f.exponent),
        err: f.exponent_err,
        n: Some(f.n_mean),
        unfinished: f.unfinished,
    };
    vec![(at, side)]
}

/// Whether two series are at the same `(D, Gamma)`.
fn same_point(a: &PointStats, b: &PointStats) -> bool {
    same(a.outlet, b.outlet) && same(a.gravity, b.gravity)
}

/// Compares every variant with the one named `baseline`. `variants` holds
/// each variant's result, in the order to report them.
/// Rows with fewer than `min_avalanches` avalanches per series (on either
/// side) are flagged.
pub fn compare_variants(
    baseline: &str,
    variants: Vec<VariantResult>,
    min_avalanches: usize,
) -> Sensitivity {
    compare_variants_with(baseline, variants, Vec::new(), min_avalanches)
}

/// [`compare_variants`], where each variant named in `own` is compared with
/// its own reference instead (its rows say which, and they are left out of
/// the baseline check, which is about the baseline's draw).
pub fn compare_variants_with(
    baseline: &str,
    mut variants: Vec<VariantResult>,
    own: Vec<OwnReference>,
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
    let default_base = base;
    for v in &variants {
        let is_base = v.name == baseline;
        let mine = own.iter().find(|o| o.variant == v.name);
        let (base, reference) = match mine {
            Some(o) => (Some(o.result.clone()), o.label.as_str()),
            None => (default_base.clone(), baseline),
        };
        // Every row of `mine`, against the same row of `theirs` (the baseline's).
        let mut push = |mine: Vec<(At, Side)>, theirs: Option<Vec<(At, Side)>>| {
            for (k, (at, side)) in mine.iter().enumerate() {
                let base_side = theirs.as_ref().map(|b| b[k].1);
                rows.push(compare(
                    v,
                    reference,
                    at,
                    *side,
                    base_side,
                    is_base,
                    min_avalanches,
                ));
            }
        };
        for (i, p) in v.series.iter().enumerate() {
            if let Some(first) = v.series[..i].iter().find(|q| same_point(q, p)) {
                warnings.push(format!(
                    "sensitivity: {}: two series at {}; only the first ({}) is compared",
                    v.name,
                    fmt_point(Some(p.outlet), Some(p.gravity)),
                    first.path
                ));
                continue;
            }
            let bp = base
                .as_ref()
                .and_then(|b| b.series.iter().find(|q| same_point(q, p)));
            if !is_base && bp.is_none() && baseline_found {
                warnings.push(format!(
                    "sensitivity: {}: the baseline has no series at {}: not compared there",
                    v.name,
                    fmt_point(Some(p.outlet), Some(p.gravity))
                ));
            }
            push(point_sides(p), bp.map(point_sides));
        }
        if let (false, Some(b)) = (is_base, base.as_ref()) {
            for p in &b.series {
                if !v.series.iter().any(|q| same_point(q, p)) {
                    warnings.push(format!(
                        "sensitivity: {}: no finished series at {} where {reference} has one",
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
            push(slope_sides(f), bf.map(slope_sides));
        }
        for f in &v.exponents {
            let bf = base.as_ref().and_then(|b| {
                b.exponents
                    .iter()
                    .find(|g| g.quantity == f.quantity && same(g.gravity, f.gravity))
            });
            push(exponent_sides(f), bf.map(exponent_sides));
        }
    }
    let shared: Vec<Comparison> = rows
        .iter()
        .filter(|r| !own.iter().any(|o| o.variant == r.variant))
        .cloned()
        .collect();
    Sensitivity {
        baseline: baseline.to_string(),
        pooled: Vec::new(),
        baseline_found,
        moves_threshold_se: MOVES_SE,
        variants,
        baseline_checks: super::baseline_checks(&shared),
        rows,
        levels: Vec::new(),
        warnings,
    }
}
