//! Weighted least squares for straight lines, and the laws of the study that
//! reduce to straight lines after taking logarithms.

use serde::{Deserialize, Serialize};

/// Result of fitting `y = a + b x`.
///
/// Errors come from the covariance `(X^T W X)^-1` with `W = 1/sigma^2`
/// ("absolute" errors, set by the data's own uncertainties). When
/// `scaled` is true they were multiplied by `sqrt(chi2/dof)`, the Birge
/// ratio, which accounts for scatter beyond the error bars; with error bars
/// it only scales up (the Particle Data Group's rule), never below the
/// bars' own errors. Without data uncertainties (unit weights) the scaling
/// is always applied, since nothing else sets the scale; then two points
/// give no error at all.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearFit {
    pub a: f64,
    pub b: f64,
    pub sigma_a: Option<f64>,
    pub sigma_b: Option<f64>,
    pub cov_ab: Option<f64>,
    /// Weighted sum of squared residuals (with unit weights: plain sum).
    pub chi2: f64,
    pub dof: usize,
    pub n: usize,
    pub scaled: bool,
}

impl LinearFit {
    pub fn predict(&self, x: f64) -> f64 {
        self.a + self.b * x
    }

    /// Reduced chi-square, when there is at least one degree of freedom.
    pub fn chi2_red(&self) -> Option<f64> {
        (self.dof > 0).then(|| self.chi2 / self.dof as f64)
    }
}

/// Fits `y = a + b x` by (weighted) least squares.
///
/// `sigma`, if given, holds the standard error of each `y`; every one must be
/// finite and positive (the caller filters points). Returns `None` with
/// fewer than two points or when all `x` coincide, so callers can warn.
pub fn weighted_linear(
    x: &[f64],
    y: &[f64],
    sigma: Option<&[f64]>,
    scale_by_chi2: bool,
) -> Option<LinearFit> {
    let n = x.len();
    assert_eq!(n, y.len(), "x and y differ in length");
    if let Some(s) = sigma {
        assert_eq!(n, s.len(), "x and sigma differ in length");
        assert!(
            s.iter().all(|v| v.is_finite() && *v > 0.0),
            "sigma must be finite and > 0"
        );
    }
    if n < 2 {
        return None;
    }
    let w: Vec<f64> = match sigma {
        Some(s) => s.iter().map(|v| 1.0 / (v * v)).collect(),
        None => vec![1.0; n],
    };
    let sw: f64 = w.iter().sum();
    // Centre x first: the normal equations stay well conditioned.
    let xm = w.iter().zip(x).map(|(w, x)| w * x).sum::<f64>() / sw;
    let ym = w.iter().zip(y).map(|(w, y)| w * y).sum::<f64>() / sw;
    let sxx: f64 = w.iter().zip(x).map(|(w, x)| w * (x - xm) * (x - xm)).sum();
    let spread = x.iter().fold(0.0f64, |m, v| m.max((v - xm).abs()));
    if sxx <= 0.0 || spread <= 1e-12 * xm.abs().max(1e-300) {
        return None;
    }
    let sxy: f64 = w
        .iter()
        .zip(x)
        .zip(y)
        .map(|((w, x), y)| w * (x - xm) * (y - ym))
        .sum();
    let b = sxy / sxx;
    let a = ym - b * xm;
    let chi2: f64 = w
        .iter()
        .zip(x)
        .zip(y)
        .map(|((w, x), y)| w * (y - a - b * x).powi(2))
        .sum();
    let dof = n - 2;
    let var_b = 1.0 / sxx;
    let var_a = 1.0 / sw + xm * xm * var_b;
    let cov = -xm * var_b;
    // With error bars the Birge ratio only scales errors up (the Particle
    // Data Group's rule): a fit that scatters less than its bars, as a
    // 2-dof fit often does by chance, keeps the bars' errors.
    let factor = match (sigma.is_some(), scale_by_chi2, dof > 0) {
        (true, false, _) | (true, true, false) => Some(1.0),
        (true, true, true) => Some((chi2 / dof as f64).max(1.0)),
        (false, _, true) => Some(chi2 / dof as f64),
        (false, _, false) => None,
    };
    let scaled = factor.is_some_and(|f| f != 1.0) || (sigma.is_none() && dof > 0);
    Some(LinearFit {
        a,
        b,
        sigma_a: factor.map(|f| (var_a * f).sqrt()),
        sigma_b: factor.map(|f| (var_b * f).sqrt()),
        cov_ab: factor.map(|f| cov * f),
        chi2,
        dof,
        n,
        scaled,
    })
}

/// `y = A x^n`, fitted as `ln y = ln A + n ln x`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLaw {
    pub exponent: f64,
    pub exponent_err: Option<f64>,
    pub prefactor: f64,
    pub prefactor_err: Option<f64>,
    pub line: LinearFit,
}

impl PowerLaw {
    pub fn eval(&self, x: f64) -> f64 {
        self.prefactor * x.powf(self.exponent)
    }
}

/// Fits a power law by log-log weighted least squares. The weight of a point
/// is `(sigma_y / y)^-2`, the variance of `ln y` to first order; errors on
/// `x` are neglected. Points with `x <= 0`, `y <= 0` or (when `sigma_y` is
/// given) a non-positive error are the caller's to remove.
pub fn power_law(
    x: &[f64],
    y: &[f64],
    sigma_y: Option<&[f64]>,
    scale_by_chi2: bool,
) -> Option<PowerLaw> {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let (line, prefactor, prefactor_err) = fit_ln_y(&lx, y, sigma_y, scale_by_chi2)?;
    Some(PowerLaw {
        exponent: line.b,
        exponent_err: line.sigma_b,
        prefactor,
        prefactor_err,
        line,
    })
}

/// The weighted fit `ln y = a + b x`, weights `(sigma_y / y)^-2` (the
/// variance of `ln y` to first order), with the prefactor `exp(a)` and its
/// error `exp(a) sigma_a`.
fn fit_ln_y(
    x: &[f64],
    y: &[f64],
    sigma_y: Option<&[f64]>,
    scale_by_chi2: bool,
) -> Option<(LinearFit, f64, Option<f64>)> {
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let ls: Option<Vec<f64>> = sigma_y.map(|s| s.iter().zip(y).map(|(s, y)| s / y).collect());
    let line = weighted_linear(x, &ly, ls.as_deref(), scale_by_chi2)?;
    let prefactor = line.a.exp();
    Some((line, prefactor, line.sigma_a.map(|s| prefactor * s)))
}

/// `y = c exp(k x)`, fitted as `ln y = ln c + k x`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExpLaw {
    pub prefactor: f64,
    pub prefactor_err: Option<f64>,
    pub rate: f64,
    pub rate_err: Option<f64>,
    pub line: LinearFit,
}

impl ExpLaw {
    pub fn eval(&self, x: f64) -> f64 {
        self.prefactor * (self.rate * x).exp()
    }
}

/// Fits an exponential law by weighted least squares on `ln y`, weights
/// `(sigma_y/y)^-2`; `sigma_c = c sigma_ln_c` to first order.
pub fn exp_law(
    x: &[f64],
    y: &[f64],
    sigma_y: Option<&[f64]>,
    scale_by_chi2: bool,
) -> Option<ExpLaw> {
    let (line, prefactor, prefactor_err) = fit_ln_y(x, y, sigma_y, scale_by_chi2)?;
    Some(ExpLaw {
        prefactor,
        prefactor_err,
        rate: line.b,
        rate_err: line.sigma_b,
        line,
    })
}
