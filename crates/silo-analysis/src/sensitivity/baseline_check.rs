//! Is the baseline's own draw off? Every comparison at one point shares the
//! baseline's value there, hence its error: if that one draw is low, every
//! variant looks higher, each by less than 3 standard errors but all in the
//! same direction. The per-row `z` cannot see this; counting signs across
//! the variants can.

use super::{BaselineCheck, Comparison, Verdict};
use crate::study::same_at;

/// Fewest variants at a point for the sign test to be reported (with 4 the
/// smallest two-sided p is 0.125: nothing could ever be flagged below).
pub const MIN_VARIANTS: usize = 5;

/// Two-sided p below which a point's signs are flagged.
pub const SUSPECT_P: f64 = 0.05;

/// Two-sided exact sign test: the probability, if each variant were as
/// likely above as below the baseline, of a split at least as uneven as
/// `above : below`.
pub fn sign_test_p(above: usize, below: usize) -> f64 {
    let m = above + below;
    let k = above.max(below);
    // P(X >= k) for X ~ Binomial(m, 1/2), summed in logs (m may be large).
    let ln_choose = |m: usize, j: usize| -> f64 {
        (1..=j)
            .map(|i| ((m - j + i) as f64).ln() - (i as f64).ln())
            .sum()
    };
    let tail: f64 = (k..=m)
        .map(|j| (ln_choose(m, j) - m as f64 * std::f64::consts::LN_2).exp())
        .sum();
    (2.0 * tail).min(1.0)
}

/// One check per quantity and point compared by at least [`MIN_VARIANTS`]
/// variants (rows that are the baseline's own, or lack an error, are not
/// counted; a variant that moves the quantity is counted like the others:
/// one real effect cannot make a lopsided split on its own).
pub fn baseline_checks(rows: &[Comparison]) -> Vec<BaselineCheck> {
    let counted: Vec<&Comparison> = rows
        .iter()
        .filter(|r| matches!(r.verdict, Verdict::Moves | Verdict::WithinNoise))
        .collect();
    let at = |a: &Comparison, b: &Comparison| {
        a.quantity == b.quantity && same_at(a.outlet, b.outlet) && same_at(a.gravity, b.gravity)
    };
    let mut checks = Vec::new();
    for (i, r) in counted.iter().enumerate() {
        if counted[..i].iter().any(|o| at(o, r)) {
            continue; // this point's check is made at its first row
        }
        let group: Vec<&&Comparison> = counted.iter().filter(|o| at(o, r)).collect();
        let d: Vec<f64> = group.iter().filter_map(|o| o.difference).collect();
        let above = d.iter().filter(|&&x| x > 0.0).count();
        let below = d.iter().filter(|&&x| x < 0.0).count();
        if above + below < MIN_VARIANTS {
            continue;
        }
        let p = sign_test_p(above, below);
        let mut rel: Vec<f64> = group.iter().filter_map(|o| o.relative_change).collect();
        rel.sort_by(f64::total_cmp);
        let h = rel.len() / 2;
        let median = match rel.len() {
            0 => None,
            n if n % 2 == 1 => Some(rel[h]),
            _ => Some(0.5 * (rel[h - 1] + rel[h])),
        };
        checks.push(BaselineCheck {
            quantity: r.quantity.clone(),
            outlet: r.outlet,
            gravity: r.gravity,
            variants: above + below,
            above,
            below,
            sign_test_p: p,
            median_relative_change: median,
            suspect: p < SUSPECT_P,
        });
    }
    checks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_test_matches_the_binomial() {
        // 7 of 7 one way: 2 / 2^7.
        assert!((sign_test_p(7, 0) - 2.0 / 128.0).abs() < 1e-12);
        assert!((sign_test_p(0, 7) - 2.0 / 128.0).abs() < 1e-12);
        // 6 of 7: 2 (1 + 7) / 128.
        assert!((sign_test_p(6, 1) - 16.0 / 128.0).abs() < 1e-12);
        // An even split is no evidence at all.
        assert_eq!(sign_test_p(5, 5), 1.0);
        // 14 of 14: 2 / 16384.
        assert!((sign_test_p(14, 0) - 2.0 / 16384.0).abs() < 1e-15);
        // Large counts stay finite and sensible.
        let p = sign_test_p(600, 400);
        assert!(p > 0.0 && p < 1e-9, "{p}");
    }
}
