//! The estimators of a series (docs/model.md §5), one set for the simulator's
//! `summary.json` and for `silo analyze`: the mean size and its standard
//! error, ratio estimators (the flow rate `Q`, duration-weighted energies)
//! with their errors, the size histogram and the test of the exponential law.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::collections::BTreeMap;

/// Minimum expected count of a chi-square bin (the usual rule of thumb).
pub const MIN_EXPECTED: f64 = 5.0;

/// Mean and standard error (sample standard deviation / sqrt(n)).
/// `None` for no data; the error is `None` for a single value.
pub fn mean_sem(values: &[f64]) -> Option<(f64, Option<f64>)> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return Some((mean, None));
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    Some((mean, Some((var / n as f64).sqrt())))
}

/// A ratio of sums `R = sum(x) / sum(y)` with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ratio {
    pub value: f64,
    pub err: Option<f64>,
    /// Number of terms in the sums.
    pub n: usize,
}

/// `sum(x)/sum(y)` with the delta-method (linearisation) standard error of a
/// ratio estimator over independent pairs:
/// `Var R = n/(n-1) * sum((x_i - R y_i)^2) / (sum y)^2`.
/// This is what a bootstrap over avalanches converges to for large n, but is
/// deterministic and free. `None` when `sum(y) <= 0`.
pub fn ratio_estimate(x: &[f64], y: &[f64]) -> Option<Ratio> {
    assert_eq!(x.len(), y.len());
    let n = x.len();
    let sy: f64 = y.iter().sum();
    if n == 0 || sy <= 0.0 {
        return None;
    }
    let r = x.iter().sum::<f64>() / sy;
    let err = (n >= 2).then(|| {
        let ss: f64 = x.iter().zip(y).map(|(x, y)| (x - r * y).powi(2)).sum();
        (n as f64 / (n - 1) as f64 * ss).sqrt() / sy
    });
    Some(Ratio { value: r, err, n })
}

/// Flow rate `Q = sum(s - 1) / sum(T)` over the avalanches with `s >= 2`
/// (docs/model.md §5): the first grain of an avalanche starts the clock, so an
/// avalanche of `s` grains has `s - 1` passages in its duration.
pub fn flow_rate(sizes: &[u64], durations: &[Option<f64>]) -> Option<Ratio> {
    let (x, y): (Vec<f64>, Vec<f64>) = sizes
        .iter()
        .zip(durations)
        .filter(|(s, _)| **s >= 2)
        .filter_map(|(s, t)| t.map(|t| ((*s - 1) as f64, t)))
        .unzip();
    ratio_estimate(&x, &y)
}

/// Duration-weighted mean of a per-avalanche time average, over avalanches
/// with `T > 0` and a value: `sum(E T) / sum(T)`.
pub fn duration_weighted_mean(values: &[Option<f64>], durations: &[Option<f64>]) -> Option<Ratio> {
    let (x, y): (Vec<f64>, Vec<f64>) = values
        .iter()
        .zip(durations)
        .filter_map(|(e, t)| match (e, t) {
            (Some(e), Some(t)) if *t > 0.0 => Some((e * t, *t)),
            _ => None,
        })
        .unzip();
    ratio_estimate(&x, &y)
}

/// `n(s)`: the number of avalanches of each size (sizes that occur only).
pub fn histogram(sizes: &[u64]) -> Vec<(u64, u64)> {
    let mut m = BTreeMap::new();
    for s in sizes {
        *m.entry(*s).or_insert(0u64) += 1;
    }
    m.into_iter().collect()
}

/// Largest avalanche size the geometric check walks up to; a series with a
/// larger one gets no check (it is reported as not computable).
pub const MAX_CHECKED_SIZE: u64 = 100_000_000;

/// One bin of the chi-square test: sizes `lo..=hi` (`hi = None`: and above).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChiBin {
    pub lo: u64,
    pub hi: Option<u64>,
    pub observed: u64,
    pub expected: f64,
}

/// Test of the exponential (geometric) law `n(s) = p^s (1 - p)` with
/// `p = <s>/(<s> + 1)` (its maximum-likelihood value).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeometricCheck {
    pub p: f64,
    pub chi2: Option<f64>,
    /// Bins minus 2 (normalisation and the fitted `p`).
    pub dof: Option<usize>,
    pub p_value: Option<f64>,
    pub bins: Vec<ChiBin>,
    /// `max_s |F_emp(s) - (1 - p^(s+1))|`.
    pub ks_distance: f64,
}

/// Chi-square and Kolmogorov distance of `sizes` from the geometric law.
///
/// Binning: sizes are taken in order from 0 and a bin is closed as soon as
/// its expected count reaches 5; once the expected count of the whole
/// remaining tail falls below 10 it becomes the last, open-ended bin (merged
/// into the previous one if it still holds less than 5). The chi-square is
/// reported only with at least one degree of freedom.
pub fn geometric_check(sizes: &[u64]) -> Option<GeometricCheck> {
    if sizes.is_empty() {
        return None;
    }
    let n = sizes.len() as f64;
    let mean = sizes.iter().map(|&s| s as f64).sum::<f64>() / n;
    // Both loops below walk the sizes one by one up to about the largest
    // (or the mean times ln n): bounded so that one absurd size in a file
    // cannot make them run for ever. No real series comes near.
    if sizes.iter().any(|&s| s > MAX_CHECKED_SIZE)
        || mean.is_nan()
        || mean > MAX_CHECKED_SIZE as f64
    {
        return None;
    }
    let p = mean / (mean + 1.0);
    let hist = histogram(sizes);
    let count = |s: u64| {
        hist.binary_search_by_key(&s, |h| h.0)
            .map(|i| hist[i].1)
            .unwrap_or(0)
    };
    let count_from = |s: u64| hist.iter().filter(|h| h.0 >= s).map(|h| h.1).sum::<u64>();

    let mut bins: Vec<ChiBin> = Vec::new();
    let (mut lo, mut obs, mut exp) = (0u64, 0u64, 0.0f64);
    let mut s = 0u64;
    let mut ps = 1.0f64; // p^s
    loop {
        let tail = n * ps; // expected number with size >= s
        if tail < 2.0 * MIN_EXPECTED {
            bins.push(ChiBin {
                lo,
                hi: None,
                observed: obs + count_from(s),
                expected: exp + tail,
            });
            break;
        }
        obs += count(s);
        exp += tail * (1.0 - p);
        if exp >= MIN_EXPECTED {
            bins.push(ChiBin {
                lo,
                hi: Some(s),
                observed: obs,
                expected: exp,
            });
            lo = s + 1;
            obs = 0;
            exp = 0.0;
        }
        s += 1;
        ps *= p;
    }
    while bins.len() >= 2 && bins[bins.len() - 1].expected < MIN_EXPECTED {
        let last = bins.pop().expect("len >= 2");
        let prev = bins.last_mut().expect("len >= 1");
        prev.hi = last.hi;
        prev.observed += last.observed;
        prev.expected += last.expected;
    }
    let dof = bins.len().checked_sub(2).filter(|d| *d >= 1);
    let chi2 = dof.map(|_| {
        bins.iter()
            .map(|b| (b.observed as f64 - b.expected).powi(2) / b.expected)
            .sum::<f64>()
    });
    let p_value = match (chi2, dof) {
        (Some(c), Some(d)) => ChiSquared::new(d as f64).ok().map(|dist| dist.sf(c)),
        _ => None,
    };

    // Both CDFs are step functions on the integers, and beyond the largest
    // size the gap only shrinks, so checking s = 0..=max is enough.
    let mut ks = 0.0f64;
    let mut below = 0u64;
    let mut ps1 = p; // p^(s+1)
    let max_s = hist.last().map(|h| h.0).unwrap_or(0);
    let mut it = hist.iter().peekable();
    for s in 0..=max_s {
        while let Some(h) = it.peek() {
            if h.0 <= s {
                below += h.1;
                it.next();
            } else {
                break;
            }
        }
        ks = ks.max((below as f64 / n - (1.0 - ps1)).abs());
        ps1 *= p;
    }
    Some(GeometricCheck {
        p,
        chi2,
        dof,
        p_value,
        bins,
        ks_distance: ks,
    })
}
