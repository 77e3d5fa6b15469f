//! The cross-series analysis of docs/model.md §6: limit sizes, arch-breaking
//! probability, the `<s>(D)` fits, flow and energy scalings, collapse scans.

use crate::collapse::{self, Binning, Scan};
use crate::fit::{self, ExpLaw, LinearFit, PowerLaw};
use crate::options::{AnalysisOptions, LimitMethod};
use crate::stats::SeriesResult;
use serde::{Deserialize, Serialize};

/// Two parameter values are the same grid point (they come from JSON, so
/// equal values are equal floats; the tolerance only guards odd writers).
pub fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// [`same`] for a coordinate a row may lack (a fit's row has no `Gamma`,
/// an exponent's no `D`): both absent, or both present and the same.
pub fn same_at(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => same(a, b),
        (None, None) => true,
        _ => false,
    }
}

/// "D=3 Γ=0.1", "D=3" or "Γ=0.1" (as in the warnings).
pub fn fmt_point(outlet: Option<f64>, gravity: Option<f64>) -> String {
    match (outlet, gravity) {
        (Some(d), Some(g)) => format!("D={d} Γ={g}"),
        (Some(d), None) => format!("D={d}"),
        (None, Some(g)) => format!("Γ={g}"),
        (None, None) => String::new(),
    }
}

/// Sorted distinct values.
pub fn distinct(values: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.into_iter().collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| same(*a, *b));
    v
}

/// Points of one fit with positive values and errors, and the reasons some
/// series were left out.
#[derive(Default)]
struct Points {
    x: Vec<f64>,
    y: Vec<f64>,
    err: Vec<f64>,
    skipped: Vec<String>,
}

impl Points {
    /// Adds a point if `x`, `y` and `err` exist and are positive (all fits
    /// here work on logarithms of `y`, and weights need an error).
    fn push(&mut self, who: &str, x: Option<f64>, y: Option<f64>, err: Option<f64>, what: &str) {
        match (x, y, err) {
            (Some(x), Some(y), Some(e)) if y > 0.0 && e > 0.0 && x.is_finite() => {
                self.x.push(x);
                self.y.push(y);
                self.err.push(e);
            }
            (_, Some(y), _) if y <= 0.0 => self.skipped.push(format!("{who} ({what} = {y} <= 0)")),
            (_, Some(_), _) => self.skipped.push(format!("{who} (no error on {what})")),
            _ => self.skipped.push(format!("{who} (no {what})")),
        }
    }

    fn len(&self) -> usize {
        self.x.len()
    }

    /// Warnings on sparse grids and skipped points, prefixed with `context`.
    fn warnings(&self, context: &str, warnings: &mut Vec<String>) {
        if !self.skipped.is_empty() {
            warnings.push(format!("{context}: left out {}", self.skipped.join(", ")));
        }
        match self.len() {
            0 | 1 => warnings.push(format!("{context}: {} usable point(s), no fit", self.len())),
            2 => warnings.push(format!(
                "{context}: only 2 points: the line passes through both, no goodness of fit"
            )),
            _ => {}
        }
    }
}

fn usable(s: &SeriesResult, opts: &AnalysisOptions) -> bool {
    !(opts.exclude_sparse_from_fits && s.n < opts.min_avalanches)
}

/// The limit avalanche size `<s0>` of one outlet (§6.1).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LimitSize {
    pub outlet: f64,
    /// `ln <s> = a + b Gamma^0.5`, weights `(sem/<s>)^-2`.
    pub fit_gamma: Option<LinearFit>,
    pub points_gamma: usize,
    /// `<s0> = exp(a)`, error `exp(a) sigma_a`.
    pub s0_gamma: Option<f64>,
    pub s0_gamma_err: Option<f64>,
    /// `ln <s> = c + d Q` (Q in grains/s), same weights; `<s0> = exp(c)`.
    pub fit_flow: Option<LinearFit>,
    pub points_flow: usize,
    pub s0_flow: Option<f64>,
    pub s0_flow_err: Option<f64>,
    /// `|s0_gamma - s0_flow|` exceeds their combined (quadrature) error.
    pub methods_differ: Option<bool>,
    /// The value used downstream, from `AnalysisOptions::limit_method`.
    pub s0: Option<f64>,
    pub s0_err: Option<f64>,
    pub warnings: Vec<String>,
}

/// Fits `ln <s> = a + b x` (x = Gamma^0.5 or Q) weighted by `(sem/<s>)^-2`:
/// `sigma_ln<s> = sem/<s>` to first order.
pub fn fit_ln_mean(x: &[f64], mean: &[f64], sem: &[f64], scale_by_chi2: bool) -> Option<LinearFit> {
    fit::exp_law(x, mean, Some(sem), scale_by_chi2).map(|e| e.line)
}

/// `exp(a)` and its first-order error.
fn intercept_limit(f: &LinearFit) -> (f64, Option<f64>) {
    let s0 = f.a.exp();
    (s0, f.sigma_a.map(|e| s0 * e))
}

/// `<s0>(D)` for every outlet, both ways.
pub fn limit_sizes(series: &[SeriesResult], opts: &AnalysisOptions) -> Vec<LimitSize> {
    distinct(series.iter().map(|s| s.outlet))
        .into_iter()
        .map(|d| {
            let mut warnings = Vec::new();
            let mut pg = Points::default();
            let mut pq = Points::default();
            for s in series.iter().filter(|s| same(s.outlet, d) && usable(s, opts)) {
                let who = format!("Γ={}", s.gravity);
                pg.push(&who, Some(s.gravity.sqrt()), s.mean_size, s.mean_size_error, "<s>");
                pq.push(&who, s.flow_rate_per_s, s.mean_size, s.mean_size_error, "<s> or Q");
            }
            pg.warnings(&format!("D={d}: fit of ln<s> vs Γ^0.5"), &mut warnings);
            pq.warnings(&format!("D={d}: fit of ln<s> vs Q"), &mut warnings);
            let fit_gamma = fit_ln_mean(&pg.x, &pg.y, &pg.err, opts.scale_fit_errors);
            let fit_flow = fit_ln_mean(&pq.x, &pq.y, &pq.err, opts.scale_fit_errors);
            let (s0_gamma, s0_gamma_err) = fit_gamma.as_ref().map(intercept_limit).unzip();
            let (s0_flow, s0_flow_err) = fit_flow.as_ref().map(intercept_limit).unzip();
            let (s0_gamma_err, s0_flow_err) = (s0_gamma_err.flatten(), s0_flow_err.flatten());
            let methods_differ = match (s0_gamma, s0_gamma_err, s0_flow, s0_flow_err) {
                (Some(a), Some(ea), Some(b), Some(eb)) => Some((a - b).abs() > ea.hypot(eb)),
                _ => None,
            };
            if methods_differ == Some(true) {
                warnings.push(format!(
                    "D={d}: <s0> from Γ -> 0 ({:.4}) and from Q -> 0 ({:.4}) differ by more than their combined error",
                    s0_gamma.unwrap_or_default(),
                    s0_flow.unwrap_or_default()
                ));
            }
            let (s0, s0_err) = match opts.limit_method {
                LimitMethod::Gravity => (s0_gamma, s0_gamma_err),
                LimitMethod::FlowRate => (s0_flow, s0_flow_err),
            };
            if s0.is_none() {
                warnings.push(format!("D={d}: no <s0>, so no p_b or normalised <s>/<s0> for this outlet"));
            }
            LimitSize {
                outlet: d,
                fit_gamma,
                points_gamma: pg.len(),
                s0_gamma,
                s0_gamma_err,
                fit_flow,
                points_flow: pq.len(),
                s0_flow,
                s0_flow_err,
                methods_differ,
                s0,
                s0_err,
                warnings,
            }
        })
        .collect()
}

/// Arch-breaking probability (§6.5): `p_b = (<s> - <s0>)/(<s> + 1)`, with
/// first-order error propagation treating `<s>` and `<s0>` as independent:
/// `dp/d<s> = (<s0> + 1)/(<s> + 1)^2`, `dp/d<s0> = -1/(<s> + 1)`.
/// The error is `None` only if both inputs lack one.
pub fn arch_breaking(
    s: f64,
    s_err: Option<f64>,
    s0: f64,
    s0_err: Option<f64>,
) -> (f64, Option<f64>) {
    let pb = (s - s0) / (s + 1.0);
    let ds = s_err.map(|e| e * (s0 + 1.0) / (s + 1.0).powi(2));
    let ds0 = s0_err.map(|e| e / (s + 1.0));
    let err = match (ds, ds0) {
        (None, None) => None,
        (a, b) => Some(a.unwrap_or(0.0).hypot(b.unwrap_or(0.0))),
    };
    (pb, err)
}

/// Copies `<s0>` of each outlet into its series and computes `p0` and `p_b`.
/// A negative `p_b` is kept as it is, with a warning.
pub fn apply_limits(series: &mut [SeriesResult], limits: &[LimitSize]) {
    for s in series.iter_mut() {
        let s0 = limits
            .iter()
            .find(|l| same(l.outlet, s.outlet))
            .and_then(|l| l.s0.map(|v| (v, l.s0_err)));
        let Some((s0, s0_err)) = s0 else {
            s.warnings.push(
                "no <s0> for this outlet (see limit_sizes): p0, p_b and <s>/<s0> unavailable"
                    .into(),
            );
            continue;
        };
        s.s0 = Some(s0);
        s.s0_err = s0_err;
        s.p0 = Some(s0 / (s0 + 1.0));
        s.p0_err = s0_err.map(|e| e / (s0 + 1.0).powi(2));
        if let Some(m) = s.mean_size {
            let (pb, err) = arch_breaking(m, s.mean_size_error, s0, s0_err);
            if pb < 0.0 {
                let sig = err
                    .map(|e| format!(" ({:.1} sigma)", pb / e))
                    .unwrap_or_default();
                s.warnings.push(format!(
                    "p_b = {pb:.4} < 0: <s> = {m:.4} is below <s0> = {s0:.4}{sig}; kept, not clamped"
                ));
            }
            s.p_b = Some(pb);
            s.p_b_err = err;
        }
    }
}

/// One fit of `y = c exp(k D^2)` (§6.4).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DFit {
    /// The gravity of the group; `None` for the `<s0>(D)` fit.
    pub gravity: Option<f64>,
    pub points: usize,
    /// `k1`/`p1` = prefactor, `k2`/`p2` = rate.
    pub law: Option<ExpLaw>,
    pub warnings: Vec<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct KFits {
    /// `<s> = k1 exp(k2 D^2)` for each gravity.
    pub per_gravity: Vec<DFit>,
    /// `<s0> = p1 exp(p2 D^2)`.
    pub s0: DFit,
}

/// Fits `<s>` vs `D` per gravity, and `<s0>` vs `D`, by weighted least squares
/// on `ln <s>` vs `D^2` (weights `(sem/<s>)^-2`).
pub fn k_fits(series: &[SeriesResult], limits: &[LimitSize], opts: &AnalysisOptions) -> KFits {
    let per_gravity = distinct(series.iter().map(|s| s.gravity))
        .into_iter()
        .map(|g| {
            let at_g = series
                .iter()
                .filter(|s| same(s.gravity, g) && usable(s, opts))
                .map(|s| (s.outlet, s.mean_size, s.mean_size_error));
            let what = format!("Γ={g}: fit of <s> = k1 exp(k2 D^2)");
            d_squared_fit(Some(g), at_g, "<s>", &what, opts)
        })
        .collect();
    let s0_points = limits.iter().map(|l| (l.outlet, l.s0, l.s0_err));
    let s0 = d_squared_fit(
        None,
        s0_points,
        "<s0>",
        "fit of <s0> = p1 exp(p2 D^2)",
        opts,
    );
    KFits { per_gravity, s0 }
}

/// The weighted fit of `ln y` on `D^2` over points `(D, y, err of y)` of
/// the quantity `name`; `what` names the fit in the warnings about points
/// left out.
fn d_squared_fit(
    gravity: Option<f64>,
    points: impl Iterator<Item = (f64, Option<f64>, Option<f64>)>,
    name: &str,
    what: &str,
    opts: &AnalysisOptions,
) -> DFit {
    let mut p = Points::default();
    for (d, y, err) in points {
        p.push(&format!("D={d}"), Some(d * d), y, err, name);
    }
    let mut warnings = Vec::new();
    p.warnings(what, &mut warnings);
    DFit {
        gravity,
        points: p.len(),
        law: fit::exp_law(&p.x, &p.y, Some(&p.err), opts.scale_fit_errors),
        warnings,
    }
}

/// One power-law fit of §6.6.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ScalingFit {
    /// e.g. "Q vs Gamma".
    pub relation: String,
    /// e.g. "D=3" or "Γ=0.1" or "all".
    pub group: String,
    pub points: usize,
    pub law: Option<PowerLaw>,
    /// Beverloo's prediction where there is one.
    pub expected_exponent: Option<f64>,
    pub warnings: Vec<String>,
}

/// All power-law fits of §6.6, log-log, weights `(err/y)^-2`.
pub fn scalings(series: &[SeriesResult], opts: &AnalysisOptions) -> Vec<ScalingFit> {
    type Getter = fn(&SeriesResult) -> (Option<f64>, Option<f64>);
    let q: Getter = |s| (s.flow_rate_per_s, s.flow_rate_per_s_error);
    let ek: Getter = |s| (s.kinetic_energy_mm2_s2, s.kinetic_energy_mm2_s2_error);
    let gamma: fn(&SeriesResult) -> Option<f64> = |s| Some(s.gravity);
    let d1: fn(&SeriesResult) -> Option<f64> = |s| Some(s.outlet - 1.0).filter(|v| *v > 0.0);
    let qx: fn(&SeriesResult) -> Option<f64> = |s| s.flow_rate_per_s.filter(|v| *v > 0.0);

    let used: Vec<&SeriesResult> = series.iter().filter(|s| usable(s, opts)).collect();
    let outlets = distinct(used.iter().map(|s| s.outlet));
    let gravities = distinct(used.iter().map(|s| s.gravity));
    let mut out = Vec::new();
    let mut one = |relation: &str,
                   group: String,
                   members: Vec<&SeriesResult>,
                   x: fn(&SeriesResult) -> Option<f64>,
                   y: Getter,
                   expected: Option<f64>| {
        let mut p = Points::default();
        for s in members {
            let (v, e) = y(s);
            p.push(
                &s.label(),
                x(s),
                v,
                e,
                relation.split(" vs ").next().unwrap_or("y"),
            );
        }
        let mut warnings = Vec::new();
        p.warnings(&format!("{relation} ({group})"), &mut warnings);
        out.push(ScalingFit {
            relation: relation.to_string(),
            group,
            points: p.len(),
            law: fit::power_law(&p.x, &p.y, Some(&p.err), opts.scale_fit_errors),
            expected_exponent: expected,
            warnings,
        });
    };
    let by_d = |d: f64| {
        used.iter()
            .copied()
            .filter(|s| same(s.outlet, d))
            .collect::<Vec<_>>()
    };
    let by_g = |g: f64| {
        used.iter()
            .copied()
            .filter(|s| same(s.gravity, g))
            .collect::<Vec<_>>()
    };
    for &d in &outlets {
        one("Q vs Gamma", format!("D={d}"), by_d(d), gamma, q, Some(0.5));
    }
    for &g in &gravities {
        one("Q vs D-1", format!("Γ={g}"), by_g(g), d1, q, Some(1.5));
    }
    for &d in &outlets {
        one("E_k vs Gamma", format!("D={d}"), by_d(d), gamma, ek, None);
    }
    for &g in &gravities {
        one("E_k vs D-1", format!("Γ={g}"), by_g(g), d1, ek, None);
    }
    for &d in &outlets {
        one("E_k vs Q", format!("D={d}"), by_d(d), qx, ek, None);
    }
    one("E_k vs Q", "all".to_string(), used.clone(), qx, ek, None);
    out
}

/// The scans of §6.3.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CollapseResults {
    /// `Q* = Gamma^0.5 D^beta`, beta scanned.
    pub beta_scan: Scan,
    /// `Q* = Gamma^alpha D^beta_best`, alpha scanned (absent without a best beta).
    pub alpha_scan_best_beta: Option<Scan>,
    /// `Q* = Gamma^alpha D^1.5`, alpha scanned.
    pub alpha_scan_beverloo: Scan,
    /// `E_k^gamma`, gamma scanned.
    pub energy_scan: Scan,
    pub binning: Binning,
    pub warnings: Vec<String>,
}

/// Points `(Gamma, D, E_k, <s>/<s0>)` for the collapse; needs `<s0>`.
pub fn normalised_points(series: &[SeriesResult]) -> Vec<(f64, f64, Option<f64>, f64)> {
    series
        .iter()
        .filter_map(|s| match (s.mean_size, s.s0) {
            (Some(m), Some(s0)) if s0 > 0.0 => {
                Some((s.gravity, s.outlet, s.kinetic_energy_mm2_s2, m / s0))
            }
            _ => None,
        })
        .collect()
}

pub fn collapse_scans(series: &[SeriesResult], opts: &AnalysisOptions) -> CollapseResults {
    let binning = Binning {
        n_bins: opts.collapse_bins,
        min_filled: opts.collapse_min_filled_bins,
    };
    let used: Vec<SeriesResult> = series.iter().filter(|s| usable(s, opts)).cloned().collect();
    let pts = normalised_points(&used);
    let y: Vec<f64> = pts.iter().map(|p| p.3).collect();
    let lg: Vec<f64> = pts.iter().map(|p| p.0.ln()).collect();
    let ld: Vec<f64> = pts.iter().map(|p| p.1.ln()).collect();
    let mut warnings = Vec::new();
    let skipped = used.len() - pts.len();
    if skipped > 0 {
        warnings.push(format!(
            "collapse: {skipped} series without <s>/<s0> left out"
        ));
    }
    let beta_grid = opts.beta_grid.values();
    let alpha_grid = opts.alpha_grid.values();
    let beta_scan = collapse::scan(
        ("beta", "beta", "Γ^0.5 D^β"),
        &beta_grid,
        &y,
        |b, i| 0.5 * lg[i] + b * ld[i],
        binning,
    );
    let alpha_scan_best_beta = beta_scan.best.map(|(b, _)| {
        collapse::scan(
            ("alpha_best_beta", "alpha", &format!("Γ^α D^{b}")),
            &alpha_grid,
            &y,
            |a, i| a * lg[i] + b * ld[i],
            binning,
        )
    });
    let alpha_scan_beverloo = collapse::scan(
        ("alpha_beta1.5", "alpha", "Γ^α D^1.5"),
        &alpha_grid,
        &y,
        |a, i| a * lg[i] + 1.5 * ld[i],
        binning,
    );
    let (ey, le): (Vec<f64>, Vec<f64>) = pts
        .iter()
        .filter_map(|p| p.2.filter(|e| *e > 0.0).map(|e| (p.3, e.ln())))
        .unzip();
    let energy_scan = collapse::scan(
        ("energy_gamma", "gamma", "E_k^γ"),
        &opts.energy_gamma_grid.values(),
        &ey,
        |g, i| g * le[i],
        binning,
    );
    for s in [
        Some(&beta_scan),
        alpha_scan_best_beta.as_ref(),
        Some(&alpha_scan_beverloo),
        Some(&energy_scan),
    ]
    .into_iter()
    .flatten()
    {
        if s.best.is_none() {
            warnings.push(format!(
                "collapse scan of {} vs {}: no grid value fills {} bins ({} points)",
                s.symbol(),
                s.variable,
                binning.min_filled,
                s.points
            ));
        } else if !s.interior_minimum {
            warnings.push(format!(
                "collapse scan of {} vs {}: no interior minimum{}",
                s.symbol(),
                s.variable,
                if s.flat {
                    " (the score does not depend on the exponent)"
                } else {
                    " (minimum at the edge of the grid)"
                }
            ));
        } else if s.minima.len() > 1 {
            warnings.push(format!(
                "collapse scan of {} vs {}: the lowest score ties at {} = {}; the best value is the first",
                s.symbol(),
                s.variable,
                s.symbol(),
                s.minima_text()
            ));
        }
    }
    CollapseResults {
        beta_scan,
        alpha_scan_best_beta,
        alpha_scan_beverloo,
        energy_scan,
        binning,
        warnings,
    }
}
