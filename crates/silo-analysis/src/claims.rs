//! The study's claims (docs/model.md §6, §7), each tested on the fits of an
//! [`AnalysisReport`]: the claim, the fitted number with its error, and
//! whether it holds.
//!
//! The rules, one per kind of claim:
//! - a law's shape (`ln <s>` linear in `Gamma^0.5`, `<s> = k1 exp(k2 D^2)`)
//!   holds where the chi-square of its fits, summed over groups, gives
//!   p >= [`P_SHAPE`];
//! - an exponent holds where the weighted mean of its groups' exponents is
//!   within [`Z_EXPONENT`] errors of the expected one (the error scaled by
//!   the groups' Birge ratio where it exceeds 1);
//! - a trend (a slope that grows with `D`, `p_b` with `Gamma` or `D`)
//!   holds where its slope is positive by [`Z_TREND`] errors, fails where
//!   it is negative by as much, and is unresolved between;
//! - `n(s)` exponential holds where no more series reject the geometric law
//!   at p < 0.01 than chance allows (binomial, 1 %, at 3 sigma).

use crate::findings::AnalysisReport;
use crate::fit::{weighted_linear, LinearFit};
use crate::study::same;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The p-value below which a law's shape fails.
pub const P_SHAPE: f64 = 0.01;
/// Standard errors within which an exponent agrees with its prediction.
pub const Z_EXPONENT: f64 = 3.0;
/// Standard errors that resolve a trend's sign.
pub const Z_TREND: f64 = 2.0;

/// Whether a claim holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Holds,
    Fails,
    /// The data neither confirm nor refute it.
    Unresolved,
    /// Too few series to test it.
    Untested,
}

impl Verdict {
    pub fn as_str(&self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Fails => "fails",
            Verdict::Unresolved => "unresolved",
            Verdict::Untested => "untested",
        }
    }
}

/// One claim of the study, tested.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Claim {
    pub claim: String,
    /// The fitted number the verdict rests on, and its error.
    pub value: Option<f64>,
    pub error: Option<f64>,
    /// What is expected of it ("> 0", "= 0.5", "p >= 0.01").
    pub expected: String,
    pub verdict: Verdict,
    /// How it was tested, with the numbers.
    pub detail: String,
}

fn untested(claim: &str, expected: &str, why: &str) -> Claim {
    Claim {
        claim: claim.into(),
        value: None,
        error: None,
        expected: expected.into(),
        verdict: Verdict::Untested,
        detail: why.into(),
    }
}

/// Every claim of the study, in the order of docs/results.md's table.
pub fn claims(r: &AnalysisReport) -> Vec<Claim> {
    let mut out = Vec::new();
    let gamma_fits: Vec<(f64, &LinearFit)> = r
        .limits
        .iter()
        .filter_map(|l| l.fit_gamma.as_ref().map(|f| (l.outlet, f)))
        .collect();
    out.push(shape(
        "ln <s> is linear in Gamma^0.5 (every D)",
        gamma_fits.iter().map(|(_, f)| *f),
    ));
    // The slope b of each outlet against D.
    let slopes: Vec<(f64, f64, f64)> = gamma_fits
        .iter()
        .filter_map(|(d, f)| Some((*d, f.b, f.sigma_b.filter(|e| *e > 0.0)?)))
        .collect();
    out.push(trend(
        "the slope of ln <s> on Gamma^0.5 grows with D",
        "d slope / dD",
        &slopes,
    ));
    out.push(finite_limit(r));
    out.push(shape(
        "<s> = k1 exp(k2 D^2) at each Gamma",
        r.k_fits
            .per_gravity
            .iter()
            .filter_map(|f| f.law.as_ref().map(|l| &l.line)),
    ));
    let k2: Vec<(f64, f64)> = r
        .k_fits
        .per_gravity
        .iter()
        .filter_map(|f| f.law.as_ref())
        .filter_map(|l| Some((l.rate, l.rate_err.filter(|e| *e > 0.0)?)))
        .collect();
    out.push(positive("k2 > 0 at each Gamma (<s> grows with D)", &k2));
    out.push(match r.k_fits.s0.law.as_ref() {
        Some(l) => {
            let mut c = shape("<s0> = p1 exp(p2 D^2)", std::iter::once(&l.line));
            if c.verdict == Verdict::Holds && l.rate <= 0.0 {
                c.verdict = Verdict::Fails;
                c.detail += "; but p2 <= 0";
            }
            c.value = Some(l.rate);
            c.error = l.rate_err;
            c.expected = format!("{} (p2 the number)", c.expected);
            c
        }
        None => untested(
            "<s0> = p1 exp(p2 D^2)",
            "p >= 0.01",
            "no fit of <s0> against D",
        ),
    });
    for (claim, relation, expected) in [
        ("Q ∝ Gamma^0.5", "Q vs Gamma", 0.5),
        ("Q ∝ (D - 1)^1.5", "Q vs D-1", 1.5),
        ("E_k ∝ Gamma", "E_k vs Gamma", 1.0),
        ("E_k ∝ (D - 1)^3", "E_k vs D-1", 3.0),
    ] {
        let exps = group_exponents(r, |s| s.relation == relation);
        out.push(exponent(claim, expected, &exps));
    }
    let all_q = group_exponents(r, |s| s.relation == "E_k vs Q" && s.group == "all");
    out.push(exponent("E_k ∝ Q^2 (all series)", 2.0, &all_q));
    out.push(p_b_trend(r, "p_b grows with Gamma (at each D)", true));
    out.push(p_b_trend(r, "p_b grows with D (at each Gamma)", false));
    out.push(exponential(r));
    out
}

/// A law's shape: the chi-square of `fits`, summed.
fn shape<'a>(claim: &str, fits: impl Iterator<Item = &'a LinearFit>) -> Claim {
    let (chi2, dof, groups) = fits
        .filter(|f| f.dof > 0)
        .fold((0.0, 0usize, 0usize), |(c, d, g), f| {
            (c + f.chi2, d + f.dof, g + 1)
        });
    let expected = format!("p >= {P_SHAPE}");
    if dof == 0 {
        return untested(
            claim,
            &expected,
            "no fit with a degree of freedom (3 points or more)",
        );
    }
    let p = ChiSquared::new(dof as f64).map_or(f64::NAN, |c| c.sf(chi2));
    Claim {
        claim: claim.into(),
        value: Some(p),
        error: None,
        expected,
        verdict: if p >= P_SHAPE {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
        detail: format!("chi-square {chi2:.1} over {dof} dof in {groups} fits, p = {p:.3}"),
    }
}

/// The weighted mean of `(value, error)`, with its error scaled by the
/// Birge ratio where it exceeds 1, and that ratio.
fn weighted_mean(v: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    if v.is_empty() {
        return None;
    }
    let w: f64 = v.iter().map(|(_, e)| 1.0 / (e * e)).sum();
    let mean = v.iter().map(|(x, e)| x / (e * e)).sum::<f64>() / w;
    let birge = if v.len() > 1 {
        let chi2: f64 = v.iter().map(|(x, e)| ((x - mean) / e).powi(2)).sum();
        (chi2 / (v.len() - 1) as f64).sqrt()
    } else {
        1.0
    };
    Some((mean, birge.max(1.0) / w.sqrt(), birge))
}

/// The exponent of each group's power law that has an error, with the
/// group's name.
fn group_exponents(
    r: &AnalysisReport,
    keep: impl Fn(&crate::study::ScalingFit) -> bool,
) -> Vec<(String, f64, f64)> {
    r.scalings
        .iter()
        .filter(|s| keep(s))
        .filter_map(|s| {
            let l = s.law.as_ref()?;
            Some((
                s.group.clone(),
                l.exponent,
                l.exponent_err.filter(|e| *e > 0.0)?,
            ))
        })
        .collect()
}

/// The group whose exponent weighs most in the weighted mean, and its share
/// of the weight: a mean that one precise group carries says so.
fn heaviest(groups: &[(String, f64, f64)]) -> Option<(&str, f64)> {
    let w = |e: f64| 1.0 / (e * e);
    let total: f64 = groups.iter().map(|g| w(g.2)).sum();
    let top = groups.iter().max_by(|a, b| w(a.2).total_cmp(&w(b.2)))?;
    Some((&top.0, w(top.2) / total))
}

fn exponent(claim: &str, expected: f64, groups: &[(String, f64, f64)]) -> Claim {
    let want = format!("= {expected}");
    let exps: Vec<(f64, f64)> = groups.iter().map(|g| (g.1, g.2)).collect();
    let Some((mean, err, birge)) = weighted_mean(&exps) else {
        return untested(claim, &want, "no power-law fit with an error");
    };
    let z = (mean - expected) / err;
    let weight = match heaviest(groups) {
        Some((group, share)) if groups.len() > 1 => {
            format!(
                "; the heaviest, {group}: {:.0} % of the weight",
                100.0 * share
            )
        }
        _ => String::new(),
    };
    Claim {
        claim: claim.into(),
        value: Some(mean),
        error: Some(err),
        expected: want,
        verdict: if z.abs() < Z_EXPONENT {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
        detail: format!(
            "weighted mean of {} fits ({:+.1} sigma from {expected}; Birge ratio {birge:.2}{weight})",
            exps.len(),
            z
        ),
    }
}

fn positive(claim: &str, v: &[(f64, f64)]) -> Claim {
    let Some((mean, err, birge)) = weighted_mean(v) else {
        return untested(claim, "> 0", "no fit with an error");
    };
    let below = v.iter().filter(|(x, e)| x + Z_TREND * e < 0.0).count();
    let mut c = sign(claim, "> 0", mean, err);
    if below > 0 {
        c.verdict = Verdict::Fails;
    }
    c.detail = format!(
        "weighted mean of {} fits, Birge ratio {birge:.2}; {below} of them below 0 by {Z_TREND} errors",
        v.len()
    );
    c
}

/// A value's sign, resolved at [`Z_TREND`] errors.
fn sign(claim: &str, expected: &str, value: f64, err: f64) -> Claim {
    let z = value / err;
    Claim {
        claim: claim.into(),
        value: Some(value),
        error: Some(err),
        expected: expected.into(),
        verdict: if z >= Z_TREND {
            Verdict::Holds
        } else if z <= -Z_TREND {
            Verdict::Fails
        } else {
            Verdict::Unresolved
        },
        detail: format!("{z:+.1} sigma from 0"),
    }
}

/// The slope of `(x, y, err)` against `x`, by weighted least squares.
fn trend(claim: &str, what: &str, points: &[(f64, f64, f64)]) -> Claim {
    if points.len() < 2 {
        return untested(claim, "> 0", "fewer than 2 points");
    }
    let x: Vec<f64> = points.iter().map(|p| p.0).collect();
    let y: Vec<f64> = points.iter().map(|p| p.1).collect();
    let e: Vec<f64> = points.iter().map(|p| p.2).collect();
    match weighted_linear(&x, &y, Some(&e), points.len() > 2) {
        Some(f) if f.sigma_b.is_some_and(|s| s > 0.0) => {
            let mut c = sign(claim, "> 0", f.b, f.sigma_b.unwrap_or(f64::NAN));
            c.detail = format!("{what} over {} points: {}", points.len(), c.detail);
            c
        }
        _ => untested(claim, "> 0", "no fit"),
    }
}

fn finite_limit(r: &AnalysisReport) -> Claim {
    let claim = "a finite <s0> at every D";
    let limits: Vec<(f64, f64, f64)> = r
        .limits
        .iter()
        .filter_map(|l| Some((l.outlet, l.s0?, l.s0_err?)))
        .collect();
    if limits.is_empty() {
        return untested(claim, "<s0> > 0", "no limit size");
    }
    // The worst-determined outlet carries the verdict.
    let (d, s0, err) = limits
        .iter()
        .copied()
        .min_by(|a, b| (a.1 / a.2).total_cmp(&(b.1 / b.2)))
        .expect("not empty");
    let mut c = sign(claim, "<s0> > 0", s0, err);
    c.detail = format!(
        "{} outlets; the least sure, D = {d}: <s0> = {s0:.3} ± {err:.3} ({})",
        limits.len(),
        c.detail
    );
    c
}

/// `p_b` against `ln Gamma` at each outlet (`by_gravity`), or against `D`
/// at each gravity: the groups' slopes, combined.
fn p_b_trend(r: &AnalysisReport, claim: &str, by_gravity: bool) -> Claim {
    let key = |s: &crate::stats::SeriesResult| if by_gravity { s.outlet } else { s.gravity };
    let mut groups: Vec<f64> = r.series.iter().map(key).collect();
    groups.sort_by(f64::total_cmp);
    groups.dedup_by(|a, b| same(*a, *b));
    let slopes: Vec<(f64, f64)> = groups
        .iter()
        .filter_map(|&g| {
            let pts: Vec<(f64, f64, f64)> = r
                .series
                .iter()
                .filter(|s| same(key(s), g))
                .filter_map(|s| {
                    let x = if by_gravity { s.gravity.ln() } else { s.outlet };
                    Some((x, s.p_b?, s.p_b_err.filter(|e| *e > 0.0)?))
                })
                .collect();
            if pts.len() < 2 {
                return None;
            }
            let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
            let e: Vec<f64> = pts.iter().map(|p| p.2).collect();
            let f = weighted_linear(&x, &y, Some(&e), pts.len() > 2)?;
            Some((f.b, f.sigma_b.filter(|s| *s > 0.0)?))
        })
        .collect();
    let Some((mean, err, birge)) = weighted_mean(&slopes) else {
        return untested(claim, "> 0", "no group with 2 points of p_b");
    };
    let mut c = sign(claim, "> 0", mean, err);
    c.detail = format!(
        "slope of p_b on {}, weighted over {} groups (Birge ratio {birge:.2}): {}",
        if by_gravity { "ln Gamma" } else { "D" },
        slopes.len(),
        c.detail
    );
    c
}

fn exponential(r: &AnalysisReport) -> Claim {
    let claim = "n(s) is exponential (every series)";
    let p: Vec<f64> = r
        .series
        .iter()
        .filter_map(|s| s.geometric.as_ref()?.p_value)
        .collect();
    if p.is_empty() {
        return untested(claim, "p >= 0.01", "no series with a chi-square of the law");
    }
    let n = p.len() as f64;
    let rejected = p.iter().filter(|&&p| p < 0.01).count();
    let allowed = (0.01 * n + 3.0 * (0.01 * 0.99 * n).sqrt()).floor().max(1.0) as usize;
    Claim {
        claim: claim.into(),
        value: Some(rejected as f64),
        error: None,
        expected: format!("at most {allowed} of {} reject at p < 0.01", p.len()),
        verdict: if rejected <= allowed {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
        detail: format!(
            "{rejected} of {} series reject the geometric law at p < 0.01",
            p.len()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn group(name: &str, exponent: f64, error: f64) -> (String, f64, f64) {
        (name.to_string(), exponent, error)
    }

    #[test]
    fn an_exponent_claim_names_the_group_that_carries_its_mean() {
        // Weights 1/e^2: 100, 100 and 1600, so D=5 carries 1600/1800.
        let groups = [
            group("D=3", 0.52, 0.1),
            group("D=4", 0.53, 0.1),
            group("D=5", 0.5, 0.025),
        ];
        let c = exponent("Q ∝ Gamma^0.5", 0.5, &groups);
        assert!(
            c.detail.contains("the heaviest, D=5: 89 % of the weight"),
            "{}",
            c.detail
        );
        // One group: no share to tell.
        let c = exponent("E_k ∝ Q^2 (all series)", 2.0, &groups[..1]);
        assert!(!c.detail.contains("heaviest"), "{}", c.detail);
    }
}
