//! Statistics of one series (MODEL.md §5) from its avalanche records.

use crate::protocol::{lab, Avalanche};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The test of the exponential law `n(s) = p^s (1 - p)`, `p = <s>/(<s> + 1)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExponentialCheck {
    pub p: f64,
    /// Pearson chi-square over bins merged until each expects >= 5 avalanches
    /// (the last bin is the tail `s >= s_max`).
    pub chi2: Option<f64>,
    /// Degrees of freedom: bins - 2 (normalisation and the fitted `p`).
    pub dof: Option<u32>,
    pub p_value: Option<f64>,
    /// Largest distance between the empirical and the geometric CDF.
    pub ks_distance: f64,
}

/// Per-series results, written to `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesStats {
    /// Avalanches counted in the statistics.
    pub avalanches: u64,
    pub mean_size: f64,
    /// Standard error of the mean size (sample standard deviation / sqrt(n)).
    pub mean_size_sem: f64,
    /// `Q = sum(s - 1) / sum(T)` over avalanches with `s >= 2`.
    pub flow_rate_per_tau: Option<f64>,
    pub flow_rate_per_s: Option<f64>,
    /// Duration-weighted mean of the avalanches' kinetic energies, m g d and mm^2/s^2.
    pub kinetic_energy: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    pub rotational_energy_mm2_s2: Option<f64>,
    pub pile_energy_mm2_s2: Option<f64>,
    pub zero_avalanches: u64,
    pub arches_not_found: u64,
    pub exponential: Option<ExponentialCheck>,
}

fn weighted(rows: &[&Avalanche], f: impl Fn(&Avalanche) -> Option<f64>) -> Option<f64> {
    let (mut sum, mut w) = (0.0, 0.0);
    for a in rows {
        if let Some(v) = f(a) {
            sum += v * a.duration_tau;
            w += a.duration_tau;
        }
    }
    (w > 0.0).then(|| sum / w)
}

impl SeriesStats {
    /// Statistics over the avalanches that count (transients excluded unless
    /// `include_transient`).
    pub fn of(records: &[Avalanche], include_transient: bool) -> Self {
        let rows: Vec<&Avalanche> = records
            .iter()
            .filter(|a| include_transient || !a.transient)
            .collect();
        let n = rows.len() as f64;
        let sizes: Vec<f64> = rows.iter().map(|a| a.size as f64).collect();
        let mean = if rows.is_empty() {
            f64::NAN
        } else {
            sizes.iter().sum::<f64>() / n
        };
        let var = if rows.len() > 1 {
            sizes.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            f64::NAN
        };
        let flowing: Vec<&&Avalanche> = rows.iter().filter(|a| a.size >= 2).collect();
        let passed: f64 = flowing.iter().map(|a| (a.size - 1) as f64).sum();
        let time: f64 = flowing.iter().map(|a| a.duration_tau).sum();
        let q = (time > 0.0).then(|| passed / time);
        let ke = weighted(&rows, |a| a.kinetic_energy);
        Self {
            avalanches: rows.len() as u64,
            mean_size: mean,
            mean_size_sem: (var / n).sqrt(),
            flow_rate_per_tau: q,
            flow_rate_per_s: q.map(|q| q / lab::TAU_S),
            kinetic_energy: ke,
            kinetic_energy_mm2_s2: ke.map(|e| e * lab::ENERGY_MM2_S2),
            rotational_energy_mm2_s2: weighted(&rows, |a| a.rotational_energy_mm2_s2),
            pile_energy_mm2_s2: weighted(&rows, |a| a.pile_energy_mm2_s2),
            zero_avalanches: rows.iter().filter(|a| a.size == 0).count() as u64,
            arches_not_found: rows.iter().filter(|a| !a.arch_found).count() as u64,
            exponential: (!rows.is_empty())
                .then(|| exponential_check(&rows.iter().map(|a| a.size).collect::<Vec<_>>())),
        }
    }
}

/// Compare the sizes with the geometric law of the same mean.
pub fn exponential_check(sizes: &[u64]) -> ExponentialCheck {
    let n = sizes.len() as f64;
    let mean = sizes.iter().sum::<u64>() as f64 / n;
    let p = mean / (mean + 1.0);
    let smax = *sizes.iter().max().unwrap_or(&0);
    let mut counts = vec![0u64; smax as usize + 1];
    for &s in sizes {
        counts[s as usize] += 1;
    }
    // KS distance: geometric CDF F(s) = 1 - p^(s+1).
    let mut cum = 0.0;
    let mut ks: f64 = 0.0;
    for (s, &c) in counts.iter().enumerate() {
        cum += c as f64;
        ks = ks.max((cum / n - (1.0 - p.powi(s as i32 + 1))).abs());
    }
    // Chi-square: consecutive sizes merged until each bin expects >= 5; the
    // last bin takes the whole tail.
    let mut bins: Vec<(f64, f64)> = vec![];
    let (mut obs, mut exp) = (0.0, 0.0);
    for (s, &c) in counts.iter().enumerate() {
        obs += c as f64;
        exp += n * p.powi(s as i32) * (1.0 - p);
        if exp >= 5.0 {
            bins.push((obs, exp));
            (obs, exp) = (0.0, 0.0);
        }
    }
    // The tail beyond the largest size, and any leftover, join the last bin.
    let tail = n * p.powi(smax as i32 + 1);
    match bins.last_mut() {
        Some(last) => {
            last.0 += obs;
            last.1 += exp + tail;
        }
        None => bins.push((obs, exp + tail)),
    }
    let (chi2, dof, p_value) = if bins.len() >= 3 {
        let chi2: f64 = bins.iter().map(|(o, e)| (o - e).powi(2) / e).sum();
        let dof = bins.len() as u32 - 2;
        let pv = ChiSquared::new(dof as f64).map(|d| 1.0 - d.cdf(chi2)).ok();
        (Some(chi2), Some(dof), pv)
    } else {
        (None, None, None)
    };
    ExponentialCheck {
        p,
        chi2,
        dof,
        p_value,
        ks_distance: ks,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn geometric_samples_pass_the_check_and_give_back_p() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let p = 0.9;
        let sizes: Vec<u64> = (0..4000)
            .map(|_| {
                let mut s = 0;
                while rng.gen::<f64>() < p {
                    s += 1;
                }
                s
            })
            .collect();
        let c = exponential_check(&sizes);
        assert!((c.p - p).abs() < 0.01, "p = {}", c.p);
        assert!(c.p_value.unwrap() > 0.001, "{c:?}");
        assert!(c.ks_distance < 0.03);
        // A constant size is far from exponential.
        let c = exponential_check(&vec![10; 400]);
        assert!(c.p_value.unwrap() < 1e-6, "{c:?}");
    }
}
