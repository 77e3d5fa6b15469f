//! Statistics of one series (docs/model.md §5), recomputed from its avalanches.

//!
//! The estimators themselves are those of `silo_results::estimators`, the
//! ones the simulator's `summary.json` uses, so both give the same numbers.

use crate::input::{Avalanche, SeriesData};
use serde::{Deserialize, Serialize};
pub use silo_results::estimators::*;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

/// 1 m g d (m = 1, g = 9.81 m/s^2, d = 1 mm) in mm^2/s^2.
pub const MGD_IN_MM2_S2: f64 = silo_results::units::ENERGY_MM2_S2;

/// Everything the analysis knows about one series. Quantities that cannot
/// be computed are `None` (empty cells / null), with a reason in `warnings`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct SeriesResult {
    /// Folder, relative to the sweep directory.
    pub path: String,
    pub outlet: f64,
    pub gravity: f64,
    /// The softness `k_n d / (m Gamma g)` and the two-grain restitution at
    /// this gravity, from `summary.json` (`None` for a series written
    /// before they were recorded, one still running, or an over-damped
    /// contact's restitution). Series of equal softness and restitution
    /// are the same physics, whatever their gravity (docs/gravity.md).
    #[serde(default)]
    pub softness: Option<f64>,
    #[serde(default)]
    pub restitution: Option<f64>,
    /// Avalanches in the statistics.
    pub n: usize,
    /// Rows of avalanches.csv, and transients among them left out.
    pub n_rows: usize,
    pub n_transient_excluded: usize,
    pub mean_size: Option<f64>,
    /// The standard error within the fills: the avalanches' spread over
    /// the square root of their number, as if all were independent.
    pub mean_size_sem: Option<f64>,
    /// The error used by every fit and comparison: `mean_size_sem` times
    /// the fills' Birge ratio where it exceeds 1 (docs/analysis.md,
    /// "Errors across fills"), so it includes the spread between fills.
    #[serde(default)]
    pub mean_size_error: Option<f64>,
    /// The lag-1 correlation of successive avalanches' sizes within a
    /// replica. The standard error assumes independent avalanches: about 0
    /// (within `1 / sqrt(pairs)`) says they are.
    #[serde(default)]
    pub size_lag1_correlation: Option<f64>,
    /// The fills the avalanches come from: replicas, and the runs of a
    /// pooled series.
    #[serde(default)]
    pub fills: usize,
    /// How well the fills' `<s>` and E_k agree: the p-value of
    /// [`fill_spread`] (`None` with one fill). A small p says a fill's
    /// state lasts through its avalanches, so the standard error within
    /// the fills, which treats them as independent, is too small.
    #[serde(default)]
    pub fills_size_p: Option<f64>,
    /// As `fills_size_p`, for E_k.
    #[serde(default)]
    pub fills_energy_p: Option<f64>,
    /// The factors on the within-fill errors of `<s>`, Q and E_k: each
    /// the Birge ratio of the fills where it exceeds 1, else 1 (also with
    /// one fill, where no spread between fills can be measured).
    #[serde(default)]
    pub fills_size_scale: Option<f64>,
    #[serde(default)]
    pub fills_flow_scale: Option<f64>,
    #[serde(default)]
    pub fills_energy_scale: Option<f64>,
    /// Avalanches with s >= 2 (those that define Q).
    pub n_flowing: usize,
    pub flow_rate_per_s: Option<f64>,
    /// Within the fills (the ratio estimator over all avalanches).
    pub flow_rate_per_s_err: Option<f64>,
    /// Across the fills: `flow_rate_per_s_err` times `fills_flow_scale`.
    #[serde(default)]
    pub flow_rate_per_s_error: Option<f64>,
    pub flow_rate_per_tau: Option<f64>,
    pub flow_rate_per_tau_err: Option<f64>,
    #[serde(default)]
    pub flow_rate_per_tau_error: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    /// Within the fills.
    pub kinetic_energy_mm2_s2_err: Option<f64>,
    /// Across the fills: `kinetic_energy_mm2_s2_err` times `fills_energy_scale`.
    #[serde(default)]
    pub kinetic_energy_mm2_s2_error: Option<f64>,
    pub rotational_energy_mm2_s2: Option<f64>,
    pub pile_energy_mm2_s2: Option<f64>,
    /// Avalanches whose unclogging found no arch (fallback removal).
    pub arch_not_found: usize,
    /// The mean number of grains of the arch that stopped an avalanche,
    /// over those whose arch was found, with its standard error within
    /// and across fills.
    #[serde(default)]
    pub arch_grains: Option<f64>,
    #[serde(default)]
    pub arch_grains_sem: Option<f64>,
    #[serde(default)]
    pub arch_grains_error: Option<f64>,
    /// The pile's mean rest after an avalanche's last passage, up to the
    /// clog's detection (the quiet window included), tau: over the
    /// avalanches with a passage, with its standard error within and
    /// across fills.
    #[serde(default)]
    pub rest_tau: Option<f64>,
    #[serde(default)]
    pub rest_tau_sem: Option<f64>,
    #[serde(default)]
    pub rest_tau_error: Option<f64>,
    /// The kinetic energy its clogs were detected against (m g d), the
    /// mean over its replicas (`summary.json`'s `clog_threshold`).
    #[serde(default)]
    pub clog_threshold: Option<f64>,
    pub geometric: Option<GeometricCheck>,
    /// Filled in by the cross-series analysis (limit size of this D).
    pub s0: Option<f64>,
    pub s0_err: Option<f64>,
    pub p0: Option<f64>,
    pub p0_err: Option<f64>,
    pub p_b: Option<f64>,
    pub p_b_err: Option<f64>,
    pub histogram: Vec<(u64, u64)>,
    /// What the series cost, as its `summary.json` records it (summed over
    /// the runs of a pooled baseline); `None` where the file lacks it.
    #[serde(default)]
    pub grain_steps: Option<u64>,
    #[serde(default)]
    pub wall_seconds: Option<f64>,
    /// The settled pile before the outlet opened.
    #[serde(flatten)]
    pub pile: SettledPile,
    /// `Some(planned avalanches)` for a series not finished yet (read with
    /// `--partial`): its numbers are interim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unfinished: Option<u64>,
    pub warnings: Vec<String>,
}

/// A series' settled pile before its outlet opened, the means over its
/// replicas (`summary.json`), all in m g / d: the pressure on the closed
/// outlet and on the bottom, and the weight per width. With walls that
/// carry part of the weight (Janssen), the bottom pressure falls below the
/// weight per width; before any flow their friction is hardly mobilised,
/// and its sign is the fill's, so frictional walls may even hold the fill
/// down (bottom above the weight).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SettledPile {
    pub outlet_pressure: Option<f64>,
    pub bottom_pressure: Option<f64>,
    pub weight_per_width: Option<f64>,
}

impl SeriesResult {
    /// A short label such as "D=3 Γ=0.1" for warnings.
    pub fn label(&self) -> String {
        format!("D={} Γ={}", self.outlet, self.gravity)
    }
}

/// Computes the statistics of one series.
pub fn compute_series(
    data: &SeriesData,
    include_transients: bool,
    min_avalanches: usize,
) -> SeriesResult {
    let used: Vec<_> = data
        .avalanches
        .iter()
        .filter(|a| include_transients || !a.transient)
        .collect();
    let n_transient = data.avalanches.iter().filter(|a| a.transient).count();
    let mut warnings = Vec::new();

    let sizes: Vec<u64> = used.iter().map(|a| a.size).collect();
    let sizes_f: Vec<f64> = sizes.iter().map(|&s| s as f64).collect();
    let ms = mean_sem(&sizes_f);
    let correlation = ms.and_then(|(mean, _)| lag_one_correlation(&used, &sizes_f, mean));
    let durations: Vec<Option<f64>> = used.iter().map(|a| a.duration_s).collect();
    let durations_tau: Vec<Option<f64>> = used.iter().map(|a| a.duration_tau).collect();
    let q = flow_rate(&sizes, &durations);
    let q_tau = flow_rate(&sizes, &durations_tau);
    // Prefer the lab-unit column; fall back on converting the m g d one.
    let ek: Vec<Option<f64>> = used
        .iter()
        .map(|a| {
            a.kinetic_energy_mm2_s2
                .or(a.kinetic_energy.map(|e| e * MGD_IN_MM2_S2))
        })
        .collect();
    let ek_stat = duration_weighted_mean(&ek, &durations);
    let rot: Vec<Option<f64>> = used.iter().map(|a| a.rotational_energy_mm2_s2).collect();
    let pile: Vec<Option<f64>> = used.iter().map(|a| a.pile_energy_mm2_s2).collect();
    let fill_ranges = fills(&used);
    // Each estimator as a ratio of sums over its terms (x, y), one per
    // avalanche that enters it: the mean size is sum(s) / sum(1).
    let size_terms: Vec<Option<(f64, f64)>> = sizes_f.iter().map(|&s| Some((s, 1.0))).collect();
    let flow_terms = |d: &[Option<f64>]| -> Vec<Option<(f64, f64)>> {
        sizes
            .iter()
            .zip(d)
            .map(|(&s, t)| {
                (s >= 2)
                    .then_some(*t)
                    .flatten()
                    .map(|t| ((s - 1) as f64, t))
            })
            .collect()
    };
    let energy_terms: Vec<Option<(f64, f64)>> = ek
        .iter()
        .zip(&durations)
        .map(|(e, t)| match (e, t) {
            (Some(e), Some(t)) if *t > 0.0 => Some((e * t, *t)),
            _ => None,
        })
        .collect();
    let fills_size = fill_spread(&size_terms, &fill_ranges);
    let fills_flow = fill_spread(&flow_terms(&durations), &fill_ranges);
    let fills_flow_tau = fill_spread(&flow_terms(&durations_tau), &fill_ranges);
    let fills_energy = fill_spread(&energy_terms, &fill_ranges);
    let arch_terms: Vec<Option<(f64, f64)>> = used
        .iter()
        .map(|a| match (a.arch_found, a.arch_grains) {
            (Some(false), _) | (_, None) => None,
            (_, Some(g)) => Some((g, 1.0)),
        })
        .collect();
    let arches: Vec<f64> = arch_terms.iter().flatten().map(|t| t.0).collect();
    let arch = mean_sem(&arches);
    let fills_arch = fill_spread(&arch_terms, &fill_ranges);
    let rest_terms: Vec<Option<(f64, f64)>> = used
        .iter()
        .map(|a| a.rest_tau().map(|r| (r, 1.0)))
        .collect();
    let rests: Vec<f64> = rest_terms.iter().flatten().map(|t| t.0).collect();
    let rest = mean_sem(&rests);
    let fills_rest = fill_spread(&rest_terms, &fill_ranges);
    let scale = |f: Option<FillSpread>| f.map_or(1.0, |f| f.scale());
    let across = |err: Option<f64>, f: Option<FillSpread>| err.map(|e| e * scale(f));
    let n_flowing = sizes.iter().filter(|&&s| s >= 2).count();
    let arch_not_found = used.iter().filter(|a| a.arch_found == Some(false)).count();
    let geometric = geometric_check(&sizes);

    let n = used.len();
    if n == 0 {
        warnings.push("no avalanches in the statistics".to_string());
    } else if n < min_avalanches {
        warnings.push(format!(
            "only {n} avalanches (< {min_avalanches}): statistics unreliable"
        ));
    }
    if n == 1 {
        warnings.push("a single avalanche: no standard error".into());
    }
    if n > 0 && q.is_none() {
        warnings.push("no avalanche with s >= 2 and a duration > 0: Q undefined".into());
    }
    if n > 0 && ek_stat.is_none() {
        warnings
            .push("no avalanche with a duration > 0 and a kinetic energy: E_k undefined".into());
    }
    if let Some((m, _)) = ms {
        if m == 0.0 {
            warnings.push("all avalanches have size 0: <s> = 0, no logarithm".into());
        }
    }
    if geometric.as_ref().is_some_and(|g| g.chi2.is_none()) {
        warnings
            .push("too few populated bins for the chi-square test of the exponential law".into());
    }
    if let Some(c) = correlation.filter(|c| c.r > 3.0 / (c.pairs as f64).sqrt()) {
        warnings.push(format!(
            "successive avalanche sizes are correlated (lag-1 r = {:.3} over {} pairs, beyond 3/sqrt(pairs) \
             = {:.3}): the standard errors, which assume independent avalanches, are too small",
            c.r,
            c.pairs,
            3.0 / (c.pairs as f64).sqrt()
        ));
    }
    for (what, a) in [("<s>", fills_size), ("E_k", fills_energy)] {
        if let Some(a) = a.filter(|a| a.p < FILLS_DISAGREE_P) {
            warnings.push(format!(
                "its {} fills disagree in {what} beyond their errors (chi-square {:.1} over {} dof, p = {:.1e}): \
                 a fill's state lasts through its avalanches, so the standard error, which treats them as \
                 independent, is too small",
                fill_ranges.len(),
                a.chi2,
                a.dof,
                a.p
            ));
        }
    }
    if arch_not_found > 0 {
        warnings.push(format!(
            "{arch_not_found} avalanches ended with no arch found (fallback unclogging)"
        ));
    }
    if let Some(planned) = data.unfinished {
        warnings.push(format!(
            "unfinished: {n} of {planned} avalanches recorded so far (interim)"
        ));
    }
    // Cross-check the simulator's own summary: a mismatch points at a bug
    // on one side, or a different treatment of transients.
    if let (Some(sm), Some((m, _))) = (data.summary.mean_size, ms) {
        if !include_transients && (sm - m).abs() > 1e-6 * m.abs().max(1.0) {
            warnings.push(format!(
                "summary.json mean_size = {sm} differs from {m} recomputed from avalanches.csv"
            ));
        }
    }

    SeriesResult {
        path: data.rel_path.display().to_string(),
        outlet: data.outlet,
        gravity: data.gravity,
        softness: data.summary.contact.and_then(|c| c.softness),
        restitution: data.summary.contact.and_then(|c| c.restitution_grain_grain),
        n,
        n_rows: data.avalanches.len(),
        n_transient_excluded: if include_transients { 0 } else { n_transient },
        mean_size: ms.map(|m| m.0),
        mean_size_sem: ms.and_then(|m| m.1),
        mean_size_error: across(ms.and_then(|m| m.1), fills_size),
        size_lag1_correlation: correlation.map(|c| c.r),
        fills: fill_ranges.len(),
        fills_size_p: fills_size.map(|a| a.p),
        fills_energy_p: fills_energy.map(|a| a.p),
        fills_size_scale: ms.map(|_| scale(fills_size)),
        fills_flow_scale: q.map(|_| scale(fills_flow)),
        fills_energy_scale: ek_stat.map(|_| scale(fills_energy)),
        n_flowing,
        flow_rate_per_s: q.map(|r| r.value),
        flow_rate_per_s_err: q.and_then(|r| r.err),
        flow_rate_per_s_error: across(q.and_then(|r| r.err), fills_flow),
        flow_rate_per_tau: q_tau.map(|r| r.value),
        flow_rate_per_tau_err: q_tau.and_then(|r| r.err),
        flow_rate_per_tau_error: across(q_tau.and_then(|r| r.err), fills_flow_tau),
        kinetic_energy_mm2_s2: ek_stat.map(|r| r.value),
        kinetic_energy_mm2_s2_err: ek_stat.and_then(|r| r.err),
        kinetic_energy_mm2_s2_error: across(ek_stat.and_then(|r| r.err), fills_energy),
        rotational_energy_mm2_s2: duration_weighted_mean(&rot, &durations).map(|r| r.value),
        pile_energy_mm2_s2: duration_weighted_mean(&pile, &durations).map(|r| r.value),
        arch_not_found,
        arch_grains: arch.map(|a| a.0),
        arch_grains_sem: arch.and_then(|a| a.1),
        arch_grains_error: across(arch.and_then(|a| a.1), fills_arch),
        rest_tau: rest.map(|r| r.0),
        rest_tau_sem: rest.and_then(|r| r.1),
        rest_tau_error: across(rest.and_then(|r| r.1), fills_rest),
        clog_threshold: replica_mean(data.summary.clog_threshold.as_deref()),
        geometric,
        s0: None,
        s0_err: None,
        p0: None,
        p0_err: None,
        p_b: None,
        p_b_err: None,
        histogram: histogram(&sizes),
        grain_steps: data.summary.grain_steps,
        wall_seconds: data.summary.wall_seconds,
        pile: SettledPile {
            outlet_pressure: replica_mean(data.summary.outlet_pressure.as_deref()),
            bottom_pressure: replica_mean(data.summary.bottom_pressure.as_deref()),
            weight_per_width: data.summary.weight_per_width,
        },
        unfinished: data.unfinished,
        warnings,
    }
}

/// Below this p-value the fills of a series are warned of as disagreeing
/// (about 3.3 standard errors for two fills).
pub const FILLS_DISAGREE_P: f64 = 1e-3;

/// The fills that `used` comes from, as ranges of it: a new one begins
/// where the replica changes or the index does not grow (the next run of a
/// pooled series, whose indices start again). Rows without an index count
/// by their replica alone.
fn fills(used: &[&Avalanche]) -> Vec<std::ops::Range<usize>> {
    let mut out: Vec<std::ops::Range<usize>> = Vec::new();
    for i in 0..used.len() {
        let same_fill = i > 0
            && used[i - 1].replica == used[i].replica
            && match (used[i - 1].index, used[i].index) {
                (Some(a), Some(b)) => b > a,
                _ => true,
            };
        match out.last_mut() {
            Some(r) if same_fill => r.end = i + 1,
            _ => out.push(i..i + 1),
        }
    }
    out
}

/// How the fills of a series spread about their common value, for one
/// ratio estimator `R = sum(x) / sum(y)` (docs/analysis.md, "Errors across
/// fills").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FillSpread {
    /// The chi-square of the fills' `R_i` about their weighted mean.
    pub chi2: f64,
    /// Fills minus one.
    pub dof: usize,
    /// The p-value of `chi2 / dof` in the F distribution with `dof` and
    /// `terms - fills` degrees of freedom (the variance is estimated).
    pub p: f64,
    /// `sqrt(chi2 / dof)`: about 1 when the fills differ by their
    /// avalanches' scatter alone.
    pub birge: f64,
}

impl FillSpread {
    /// The factor on the pooled standard error: the Birge ratio where it
    /// exceeds 1, else 1. Its square is then, in expectation, the
    /// random-effects variance over the pooled one: with k fills of n
    /// terms, `1 + n tau^2 / sigma^2`, so the error is
    /// `sqrt(sigma^2 / (k n) + tau^2 / k)`.
    pub fn scale(&self) -> f64 {
        self.birge.max(1.0)
    }
}

/// The spread of the fills `fills` (ranges of `terms`) of the ratio
/// estimator whose terms are `terms` (`None`: the avalanche does not enter
/// it). Each fill's `R_i` has the variance `n_i sigma^2 / (sum_i y)^2`,
/// with the residual variance `sigma^2` of `x - R_i y` pooled over all
/// fills (the one-way analysis of variance; for the mean size, whose
/// `y = 1`, exactly its F test). A pooled variance needs no fill long
/// enough for an error of its own. `None` with fewer than two fills that
/// have terms, no residual degree of freedom, or no residual scatter.
pub fn fill_spread(
    terms: &[Option<(f64, f64)>],
    fills: &[std::ops::Range<usize>],
) -> Option<FillSpread> {
    let mut per_fill: Vec<(f64, f64)> = Vec::new(); // (R_i, sum_i y / sqrt(n_i))
    let (mut residual, mut n_terms) = (0.0, 0usize);
    for r in fills {
        let t: Vec<(f64, f64)> = terms.get(r.clone())?.iter().flatten().copied().collect();
        let sy: f64 = t.iter().map(|p| p.1).sum();
        if t.is_empty() || sy.is_nan() || sy <= 0.0 {
            continue;
        }
        let ratio = t.iter().map(|p| p.0).sum::<f64>() / sy;
        residual += t.iter().map(|&(x, y)| (x - ratio * y).powi(2)).sum::<f64>();
        n_terms += t.len();
        per_fill.push((ratio, sy / (t.len() as f64).sqrt()));
    }
    let k = per_fill.len();
    if k < 2 || n_terms <= k {
        return None;
    }
    let sigma2 = residual / (n_terms - k) as f64;
    if !(sigma2 > 0.0 && sigma2.is_finite()) {
        return None;
    }
    // Weight 1 / Var R_i = (sum_i y)^2 / (n_i sigma^2).
    let weights: Vec<f64> = per_fill.iter().map(|&(_, w)| w * w / sigma2).collect();
    let total: f64 = weights.iter().sum();
    let mean = per_fill
        .iter()
        .zip(&weights)
        .map(|(f, w)| f.0 * w)
        .sum::<f64>()
        / total;
    let chi2: f64 = per_fill
        .iter()
        .zip(&weights)
        .map(|(f, w)| (f.0 - mean).powi(2) * w)
        .sum();
    let dof = k - 1;
    let ratio = chi2 / dof as f64;
    let p = FisherSnedecor::new(dof as f64, (n_terms - k) as f64)
        .ok()?
        .sf(ratio);
    Some(FillSpread {
        chi2,
        dof,
        p,
        birge: ratio.sqrt(),
    })
}

/// A lag-1 correlation and the number of pairs it is over.
#[derive(Debug, Clone, Copy)]
struct Correlation {
    r: f64,
    pairs: usize,
}

/// The lag-1 correlation of the sizes of successive avalanches: pairs are
/// avalanches of one replica with consecutive indices (so a pooled series
/// never pairs two runs), deviations from `mean`, the mean of all `sizes`
/// (those of `used`). With independent avalanches it is about `-1/n`, with
/// a spread of `1/sqrt(pairs)`. `None` with fewer than 3 pairs or sizes all
/// equal.
fn lag_one_correlation(used: &[&Avalanche], sizes: &[f64], mean: f64) -> Option<Correlation> {
    let variance = sizes.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / sizes.len() as f64;
    let successive = |a: &Avalanche, b: &Avalanche| {
        a.replica == b.replica && matches!((a.index, b.index), (Some(i), Some(j)) if j == i + 1)
    };
    let (sum, pairs) = (1..used.len())
        .filter(|&i| successive(used[i - 1], used[i]))
        .fold((0.0, 0usize), |(sum, pairs), i| {
            (sum + (sizes[i - 1] - mean) * (sizes[i] - mean), pairs + 1)
        });
    (pairs >= 3 && variance > 0.0).then(|| Correlation {
        r: sum / pairs as f64 / variance,
        pairs,
    })
}

/// The mean of one value per replica; `None` for none, or for any that is
/// not finite (a summary from elsewhere).
fn replica_mean(values: Option<&[f64]>) -> Option<f64> {
    let v = values.filter(|v| !v.is_empty() && v.iter().all(|x| x.is_finite()))?;
    Some(v.iter().sum::<f64>() / v.len() as f64)
}
