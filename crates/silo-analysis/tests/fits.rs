//! Cross-series estimators (docs/model.md §6) on synthetic data with a known answer.

mod common;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silo_analysis::collapse::{collapse_score, Grid};
use silo_analysis::fit::{exp_law, power_law, weighted_linear};
use silo_analysis::stats::{mean_sem, SeriesResult};
use silo_analysis::study::{self, arch_breaking};
use silo_analysis::AnalysisOptions;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// A standard normal deviate (Box-Muller).
fn normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn point(d: f64, g: f64, mean: f64, sem: f64) -> SeriesResult {
    SeriesResult {
        outlet: d,
        gravity: g,
        n: 1000,
        mean_size: Some(mean),
        mean_size_sem: Some(sem),
        mean_size_error: Some(sem),
        ..Default::default()
    }
}

#[test]
fn straight_line_hand_case() {
    // (0,0), (1,1), (2,3) unweighted: b = 1.5, a = -1/6, chi2 = 1/6,
    // s^2 = chi2/1, var b = s^2/2, var a = s^2 (1/3 + 1/2).
    let f = weighted_linear(&[0.0, 1.0, 2.0], &[0.0, 1.0, 3.0], None, true).unwrap();
    assert!(close(f.b, 1.5, 1e-12) && close(f.a, -1.0 / 6.0, 1e-12));
    assert!(close(f.chi2, 1.0 / 6.0, 1e-12));
    assert!(close(f.sigma_b.unwrap(), (1.0f64 / 12.0).sqrt(), 1e-12));
    assert!(close(f.sigma_a.unwrap(), (5.0f64 / 36.0).sqrt(), 1e-12));
    assert!(close(f.cov_ab.unwrap(), -1.0 / 12.0, 1e-12));
    // Weighted with absolute errors: var b = 1/sum(w (x - xm)^2).
    let f = weighted_linear(
        &[0.0, 1.0, 2.0],
        &[0.0, 1.0, 3.0],
        Some(&[1.0, 0.5, 1.0]),
        false,
    )
    .unwrap();
    // w = 1, 4, 1; xm = 1; sxx = 2.
    assert!(close(f.sigma_b.unwrap(), (0.5f64).sqrt(), 1e-12));
    assert!(!f.scaled);
    assert!(weighted_linear(&[1.0], &[1.0], None, true).is_none());
    assert!(
        weighted_linear(&[2.0, 2.0], &[1.0, 3.0], None, true).is_none(),
        "all x equal: no line"
    );
    let two = weighted_linear(&[1.0, 2.0], &[1.0, 3.0], None, true).unwrap();
    assert_eq!(two.sigma_b, None, "two points, no error bars: no error");
}

/// A fit that scatters less than its error bars (chi2/dof < 1, as two
/// degrees of freedom give by chance a third of the time) keeps the bars'
/// errors; one that scatters more is scaled up by the Birge ratio.
#[test]
fn the_birge_ratio_scales_fit_errors_up_only() {
    let x = [0.0, 1.0, 2.0, 3.0];
    let sig = [0.1; 4];
    let bars = weighted_linear(&x, &[1.0, 2.0, 3.0, 4.0], Some(&sig), false).unwrap();
    // On the line exactly: chi2 = 0.
    let tight = weighted_linear(&x, &[1.0, 2.0, 3.0, 4.0], Some(&sig), true).unwrap();
    assert!(tight.chi2 < 1e-20);
    assert!(close(tight.sigma_b.unwrap(), bars.sigma_b.unwrap(), 1e-12));
    assert!(close(tight.sigma_a.unwrap(), bars.sigma_a.unwrap(), 1e-12));
    assert!(!tight.scaled);
    // Scattered by 3 bars: the errors grow by sqrt(chi2/dof).
    let y = [1.0, 2.3, 2.7, 4.0];
    let loose = weighted_linear(&x, &y, Some(&sig), true).unwrap();
    let ratio = (loose.chi2 / 2.0).sqrt();
    assert!(ratio > 1.5, "{ratio}");
    assert!(close(
        loose.sigma_b.unwrap(),
        ratio * bars.sigma_b.unwrap(),
        1e-12
    ));
    assert!(loose.scaled);
}

#[test]
fn weighted_fit_errors_are_calibrated() {
    // Pulls (b_fit - b)/sigma_b over many noisy data sets have unit spread.
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let x: Vec<f64> = (0..8).map(|i| i as f64 * 0.4).collect();
    let sig: Vec<f64> = x.iter().map(|x| 0.05 + 0.03 * x).collect();
    let (mut pa, mut pb) = (Vec::new(), Vec::new());
    for _ in 0..2000 {
        let y: Vec<f64> = x
            .iter()
            .zip(&sig)
            .map(|(x, s)| 2.0 - 0.7 * x + s * normal(&mut rng))
            .collect();
        let f = weighted_linear(&x, &y, Some(&sig), false).unwrap();
        pa.push((f.a - 2.0) / f.sigma_a.unwrap());
        pb.push((f.b + 0.7) / f.sigma_b.unwrap());
    }
    for p in [pa, pb] {
        let (m, _) = mean_sem(&p).unwrap();
        let sd = (p.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (p.len() - 1) as f64).sqrt();
        assert!(
            m.abs() < 0.1 && close(sd, 1.0, 0.06),
            "pull mean {m}, sd {sd}"
        );
    }
}

#[test]
fn limit_size_from_exact_exponential_in_sqrt_gamma() {
    // ln<s> = a + b Gamma^0.5 exactly, 5 % errors.
    let (a, b) = (3.0, 0.8);
    let gs: [f64; 6] = [0.001, 0.01, 0.1, 1.0, 3.0, 10.0];
    let series: Vec<SeriesResult> = gs
        .iter()
        .map(|&g| {
            let m = (a + b * g.sqrt()).exp();
            let mut s = point(3.0, g, m, 0.05 * m);
            s.flow_rate_per_s = Some(10.0 * g.sqrt());
            s
        })
        .collect();
    let limits = study::limit_sizes(&series, &AnalysisOptions::default());
    assert_eq!(limits.len(), 1);
    let l = &limits[0];
    let f = l.fit_gamma.unwrap();
    assert!(close(f.a, a, 1e-9) && close(f.b, b, 1e-9), "{f:?}");
    assert!(close(l.s0.unwrap(), a.exp(), 1e-6));
    // Q is proportional to Gamma^0.5 here, so the Q -> 0 extrapolation agrees.
    assert!(close(l.s0_flow.unwrap(), a.exp(), 1e-6));
    assert_eq!(l.methods_differ, Some(false));
}

#[test]
fn limit_size_from_geometric_samples() {
    // Samples of geometric laws with <s> = s0 exp(b Gamma^0.5): the fitted
    // <s0> lies within 3 of its standard errors of the truth.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (s0, b) = (20.0, 0.5);
    let series: Vec<SeriesResult> = [0.001f64, 0.01, 0.1, 1.0, 3.0, 10.0]
        .iter()
        .map(|&g| {
            let sizes: Vec<f64> = (0..1000)
                .map(|_| common::geometric(&mut rng, s0 * (b * g.sqrt()).exp()) as f64)
                .collect();
            let (m, e) = mean_sem(&sizes).unwrap();
            point(3.0, g, m, e.unwrap())
        })
        .collect();
    let l = &study::limit_sizes(&series, &AnalysisOptions::default())[0];
    let (v, e) = (l.s0.unwrap(), l.s0_err.unwrap());
    assert!(close(v, s0, 3.0 * e), "<s0> = {v} ± {e}");
    assert!(e < 0.1 * s0, "error {e} too large for 6000 avalanches");
    let f = l.fit_gamma.unwrap();
    assert!(
        close(f.b, b, 3.0 * f.sigma_b.unwrap()),
        "b = {} ± {:?}",
        f.b,
        f.sigma_b
    );
}

#[test]
fn limit_methods_that_disagree_are_flagged() {
    // <s> linear in Gamma^0.5 but Q ~ Gamma: the two extrapolations differ.
    let series: Vec<SeriesResult> = [0.1f64, 1.0, 3.0, 10.0]
        .iter()
        .map(|&g| {
            let m = (2.0 + g.sqrt()).exp();
            let mut s = point(3.0, g, m, 0.01 * m);
            s.flow_rate_per_s = Some(g);
            s
        })
        .collect();
    let l = &study::limit_sizes(&series, &AnalysisOptions::default())[0];
    assert_eq!(l.methods_differ, Some(true));
    assert!(l.warnings.iter().any(|w| w.contains("differ")));
}

#[test]
fn k1_k2_from_exact_and_noisy_data() {
    let (k1, k2) = (1.5, 0.3);
    let ds = [2.5, 3.0, 3.5, 4.0, 4.5, 5.0];
    let x: Vec<f64> = ds.iter().map(|d| d * d).collect();
    let y: Vec<f64> = x.iter().map(|x| k1 * (k2 * x).exp()).collect();
    let e: Vec<f64> = y.iter().map(|y| 0.03 * y).collect();
    let law = exp_law(&x, &y, Some(&e), true).unwrap();
    assert!(close(law.prefactor, k1, 1e-9) && close(law.rate, k2, 1e-12));

    // Through the study: per-gravity fits on noisy means.
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let series: Vec<SeriesResult> = ds
        .iter()
        .map(|&d| {
            let m = k1 * (k2 * d * d).exp();
            point(d, 0.1, m * (1.0 + 0.03 * normal(&mut rng)), 0.03 * m)
        })
        .collect();
    let k = study::k_fits(&series, &[], &AnalysisOptions::default());
    let law = k.per_gravity[0].law.unwrap();
    assert!(
        close(law.rate, k2, 3.0 * law.rate_err.unwrap()),
        "k2 = {} ± {:?}",
        law.rate,
        law.rate_err
    );
    assert!(
        close(law.prefactor, k1, 3.0 * law.prefactor_err.unwrap()),
        "k1 = {} ± {:?}",
        law.prefactor,
        law.prefactor_err
    );
    assert!(
        k.s0.law.is_none() && !k.s0.warnings.is_empty(),
        "no <s0>: no p fit, with a warning"
    );
}

#[test]
fn power_law_exponents() {
    let x = [0.001, 0.01, 0.1, 1.0, 10.0];
    let y: Vec<f64> = x.iter().map(|x: &f64| 7.0 * x.powf(0.5)).collect();
    let l = power_law(&x, &y, None, true).unwrap();
    assert!(close(l.exponent, 0.5, 1e-12) && close(l.prefactor, 7.0, 1e-9));
    assert!(l.exponent_err.unwrap() < 1e-9);

    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let x: Vec<f64> = (1..=10).map(|i| i as f64 * 0.4).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|x| 3.0 * x.powf(1.5) * (0.02 * normal(&mut rng)).exp())
        .collect();
    let e: Vec<f64> = y.iter().map(|y| 0.02 * y).collect();
    let l = power_law(&x, &y, Some(&e), false).unwrap();
    let err = l.exponent_err.unwrap();
    assert!(
        close(l.exponent, 1.5, 3.0 * err) && err < 0.05,
        "n = {} ± {err}",
        l.exponent
    );
}

#[test]
fn scalings_recover_beverloo_exponents() {
    let mut series = Vec::new();
    for d in [2.5, 3.0, 4.0, 5.0] {
        for g in [0.01f64, 0.1, 1.0, 10.0] {
            let q = 40.0 * g.sqrt() * (d - 1.0f64).powf(1.5);
            let mut s = point(d, g, 10.0, 1.0);
            s.flow_rate_per_s = Some(q);
            s.flow_rate_per_s_error = Some(0.01 * q);
            s.kinetic_energy_mm2_s2 = Some(q * q);
            s.kinetic_energy_mm2_s2_error = Some(0.02 * q * q);
            series.push(s);
        }
    }
    let fits = study::scalings(&series, &AnalysisOptions::default());
    let get = |rel: &str, group: &str| {
        fits.iter()
            .find(|f| f.relation == rel && f.group == group)
            .unwrap()
            .law
            .unwrap()
    };
    assert!(close(get("Q vs Gamma", "D=3").exponent, 0.5, 1e-9));
    assert!(close(get("Q vs D-1", "Γ=0.1").exponent, 1.5, 1e-9));
    assert!(close(get("E_k vs Gamma", "D=4").exponent, 1.0, 1e-9));
    assert!(close(get("E_k vs D-1", "Γ=10").exponent, 3.0, 1e-9));
    assert!(close(get("E_k vs Q", "all").exponent, 2.0, 1e-9));
}

#[test]
fn arch_breaking_hand_cases() {
    // (9 - 4)/(9 + 1) = 0.5; errors: 1 * 5/100 and 0.5/10 in quadrature.
    let (pb, e) = arch_breaking(9.0, Some(1.0), 4.0, Some(0.5));
    assert!(close(pb, 0.5, 1e-15));
    assert!(close(
        e.unwrap(),
        (0.05f64 * 0.05 + 0.05 * 0.05).sqrt(),
        1e-15
    ));
    // <s> below <s0>: negative, as it is.
    let (pb, _) = arch_breaking(3.0, Some(0.2), 4.0, None);
    assert!(close(pb, -0.25, 1e-15));
    assert_eq!(arch_breaking(3.0, None, 4.0, None).1, None);
}

#[test]
fn arch_breaking_inverts_the_model() {
    // n_s = (1-p0)(1-pb)[p0 + (1-p0) pb]^s is geometric with mean <s>.
    for (s, s0) in [(10.0, 4.0), (1000.0, 30.0), (5.5, 5.0)] {
        let (pb, _) = arch_breaking(s, None, s0, None);
        let p0 = s0 / (s0 + 1.0);
        let q = p0 + (1.0 - p0) * pb;
        assert!(
            close(q / (1.0 - q), s, 1e-9 * s),
            "model mean {} vs {s}",
            q / (1.0 - q)
        );
    }
}

#[test]
fn negative_p_b_is_kept_and_flagged() {
    let mut series = vec![point(3.0, 0.01, 3.0, 0.1), point(3.0, 1.0, 9.0, 0.1)];
    let limits = vec![study::LimitSize {
        outlet: 3.0,
        fit_gamma: None,
        points_gamma: 0,
        s0_gamma: Some(4.0),
        s0_gamma_err: Some(0.5),
        fit_flow: None,
        points_flow: 0,
        s0_flow: None,
        s0_flow_err: None,
        methods_differ: None,
        s0: Some(4.0),
        s0_err: Some(0.5),
        warnings: vec![],
    }];
    study::apply_limits(&mut series, &limits);
    assert!(close(series[0].p_b.unwrap(), -0.25, 1e-15), "not clamped");
    assert!(
        series[0]
            .warnings
            .iter()
            .any(|w| w.contains("p_b") && w.contains("< 0")),
        "{:?}",
        series[0].warnings
    );
    assert!(close(series[1].p_b.unwrap(), 0.5, 1e-15));
    assert!(series[1].warnings.is_empty());
    assert!(close(series[0].p0.unwrap(), 0.8, 1e-15));
    assert!(close(series[0].p0_err.unwrap(), 0.5 / 25.0, 1e-15));
}

#[test]
fn grids_are_exact() {
    let g = Grid::new(0.0, 4.0, 0.05).values();
    assert_eq!(g.len(), 81);
    assert_eq!(g[3], 0.15);
    assert_eq!(*g.last().unwrap(), 4.0);
    assert_eq!(Grid::new(0.0, 2.0, 0.025).values().len(), 81);
}

#[test]
fn collapse_score_hand_case_and_insufficient_bins() {
    // x = 1, 2 (bin 0 of 2), 3.9, 4 (bin 1 of 2, log-spaced over [1, 4]).
    let s = collapse_score(&[1.0, 1.9, 3.9, 4.0], &[1.0, 2.0, 5.0, 8.0], 2, 2);
    assert_eq!(s.filled_bins, 2);
    assert!(close(s.score.unwrap(), (1.0 + 3.0) / 2.0, 1e-12));
    // A constant trial variable puts everything in one bin: "insufficient",
    // never a trivial score.
    let s = collapse_score(&[2.0; 6], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 8, 3);
    assert_eq!(s.score, None);
    assert!(s.filled_bins <= 1);
    // Bins with a single point are dropped.
    let s = collapse_score(&[1.0, 10.0, 100.0], &[1.0, 2.0, 3.0], 3, 1);
    assert_eq!((s.score, s.filled_bins), (None, 0));
}

/// A family that collapses exactly at (alpha, beta) = (0.5, 1.5):
/// <s>/<s0> = f(Gamma^0.5 D^1.5).
///
/// The binned score of §6.3 is coarse: even an exact collapse scores the
/// spread of f across a bin's width, which can beat a slight misalignment
/// when few points fill the bins. A dense gravity grid (40 values) and a
/// slowly varying f make the true exponents the strict minimum.
fn collapsing_family() -> Vec<SeriesResult> {
    let mut out = Vec::new();
    for d in [2.5, 3.0, 3.5, 4.0, 4.5, 5.0] {
        for i in 0..40 {
            let g = 10f64.powf(-3.0 + 4.0 * i as f64 / 39.0);
            let x = g.sqrt() * d * d.sqrt();
            let y = 1.0 + x.ln_1p();
            let mut s = point(d, g, 7.0 * y, 0.1);
            s.s0 = Some(7.0);
            s.kinetic_energy_mm2_s2 = Some(100.0 * x * x);
            out.push(s);
        }
    }
    out
}

#[test]
fn collapse_scan_finds_the_exponents_of_an_exact_collapse() {
    let opts = AnalysisOptions::default();
    let c = study::collapse_scans(&collapsing_family(), &opts);
    let (beta, _) = c.beta_scan.best.unwrap();
    assert!(close(beta, 1.5, 1e-9), "beta = {beta}");
    assert!(c.beta_scan.interior_minimum);
    assert_eq!(c.beta_scan.minima, vec![(1.5, 1.5)], "one minimum, no tie");
    let (alpha, _) = c.alpha_scan_best_beta.as_ref().unwrap().best.unwrap();
    assert!(close(alpha, 0.5, 1e-9), "alpha = {alpha}");
    let (alpha15, _) = c.alpha_scan_beverloo.best.unwrap();
    assert!(close(alpha15, 0.5, 1e-9));
    // Strictly lower than the neighbouring grid values.
    let sc = |scan: &silo_analysis::collapse::Scan, v: f64| {
        let i = scan.grid.iter().position(|g| close(*g, v, 1e-9)).unwrap();
        scan.scores[i].score.unwrap()
    };
    assert!(
        sc(&c.beta_scan, 1.5) < sc(&c.beta_scan, 1.45)
            && sc(&c.beta_scan, 1.5) < sc(&c.beta_scan, 1.55)
    );
    // At alpha = beta = 0 the trial variable is constant: no score.
    assert_eq!(c.alpha_scan_beverloo.grid[0], 0.0);
    assert!(c
        .beta_scan
        .scores
        .iter()
        .all(|s| s.score.is_none() || s.filled_bins >= 3));
    // E_k^gamma: log bins over its own range do not depend on gamma > 0.
    assert!(c.energy_scan.flat && !c.energy_scan.interior_minimum);
    assert_eq!(
        c.energy_scan.scores[0].score, None,
        "gamma = 0: constant variable"
    );
}
