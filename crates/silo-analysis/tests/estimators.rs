//! Per-series estimators (docs/model.md §5) on data with a known answer.

mod common;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silo_analysis::input::{Avalanche, SeriesData, Summary};
use silo_analysis::stats::{
    compute_series, duration_weighted_mean, flow_rate, geometric_check, histogram, mean_sem,
    ratio_estimate,
};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn geometric_sample_gives_back_mean_and_p() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let p = 0.9; // <s> = p/(1-p) = 9
    let n = 20_000;
    let sizes: Vec<u64> = (0..n)
        .map(|_| common::geometric(&mut rng, p / (1.0 - p)))
        .collect();
    let f: Vec<f64> = sizes.iter().map(|&s| s as f64).collect();
    let (mean, sem) = mean_sem(&f).unwrap();
    let sem = sem.unwrap();
    // Theory: sd = sqrt(p)/(1-p).
    let sem_true = p.sqrt() / (1.0 - p) / (n as f64).sqrt();
    assert!(
        close(sem, sem_true, 0.05 * sem_true),
        "sem {sem} vs {sem_true}"
    );
    assert!(close(mean, 9.0, 4.0 * sem_true), "mean {mean}");
    let g = geometric_check(&sizes).unwrap();
    assert!(close(g.p, mean / (mean + 1.0), 1e-12));
    assert!(close(g.p, p, 0.004), "p = {}", g.p);
    let pv = g.p_value.expect("enough bins for a chi-square");
    assert!(
        pv > 1e-3,
        "a true geometric sample must not be rejected: p-value {pv}"
    );
    assert!(g.ks_distance < 0.015, "KS distance {}", g.ks_distance);
}

#[test]
fn chi_square_bins_are_consistent() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let sizes: Vec<u64> = (0..3000)
        .map(|_| common::geometric(&mut rng, 30.0))
        .collect();
    let g = geometric_check(&sizes).unwrap();
    let n = sizes.len() as f64;
    assert!(
        g.bins.iter().all(|b| b.expected >= 5.0),
        "every bin expects >= 5"
    );
    assert!(close(
        g.bins.iter().map(|b| b.expected).sum::<f64>(),
        n,
        1e-6 * n
    ));
    assert_eq!(
        g.bins.iter().map(|b| b.observed).sum::<u64>(),
        sizes.len() as u64
    );
    assert_eq!(g.dof, Some(g.bins.len() - 2));
    assert_eq!(g.bins[0].lo, 0);
    assert_eq!(
        g.bins.last().unwrap().hi,
        None,
        "the last bin is open-ended"
    );
    for w in g.bins.windows(2) {
        assert_eq!(w[0].hi.unwrap() + 1, w[1].lo, "bins are contiguous");
    }
}

#[test]
fn chi_square_rejects_a_non_geometric_law() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let sizes: Vec<u64> = (0..2000).map(|_| rng.gen_range(4..=6)).collect();
    let g = geometric_check(&sizes).unwrap();
    assert!(g.p_value.unwrap() < 1e-6, "p-value {:?}", g.p_value);
    assert!(g.ks_distance > 0.2, "KS {}", g.ks_distance);
}

#[test]
fn degenerate_samples_give_no_chi_square_and_no_panic() {
    let g = geometric_check(&[0; 50]).unwrap();
    assert_eq!(g.p, 0.0);
    assert_eq!(g.chi2, None);
    assert_eq!(g.ks_distance, 0.0);
    let g = geometric_check(&[3, 1, 2]).unwrap();
    assert_eq!(g.chi2, None, "three avalanches cannot fill two bins");
    assert!(geometric_check(&[]).is_none());
}

#[test]
fn ks_distance_hand_case() {
    // <s> = 1 so p = 1/2, F_geo(0) = 1/2, F_geo(1) = 3/4, F_geo(2) = 7/8.
    // Sample {0, 2}: F_emp(0) = 1/2, F_emp(1) = 1/2, F_emp(2) = 1: max gap 1/4 at s = 1.
    let g = geometric_check(&[0, 2]).unwrap();
    assert!(close(g.p, 0.5, 1e-15));
    assert!(close(g.ks_distance, 0.25, 1e-12), "{}", g.ks_distance);
}

#[test]
fn mean_and_sem_hand_case() {
    let (m, e) = mean_sem(&[1.0, 2.0, 3.0, 4.0]).unwrap();
    assert_eq!(m, 2.5);
    // sample sd = sqrt(5/3), sem = sd / 2
    assert!(close(e.unwrap(), (5.0f64 / 3.0).sqrt() / 2.0, 1e-12));
    assert_eq!(mean_sem(&[7.0]), Some((7.0, None)));
    assert_eq!(mean_sem(&[]), None);
}

#[test]
fn flow_rate_uses_s_minus_one_over_avalanches_with_s_at_least_two() {
    // s = 0 and s = 1 are left out; (3-1 + 11-1) / (1 + 4) = 2.4.
    let q = flow_rate(
        &[0, 1, 3, 11],
        &[Some(0.0), Some(0.0), Some(1.0), Some(4.0)],
    )
    .unwrap();
    assert!(close(q.value, 2.4, 1e-12));
    assert_eq!(q.n, 2);
    assert!(
        flow_rate(&[0, 1, 1], &[Some(0.0); 3]).is_none(),
        "no avalanche with s >= 2"
    );
}

#[test]
fn duration_weighted_energy_hand_case() {
    // (10*1 + 20*3) / (1 + 3); the T = 0 and empty rows are left out.
    let e = duration_weighted_mean(
        &[Some(10.0), Some(20.0), Some(999.0), None],
        &[Some(1.0), Some(3.0), Some(0.0), Some(2.0)],
    )
    .unwrap();
    assert!(close(e.value, 17.5, 1e-12));
    assert_eq!(e.n, 2);
}

#[test]
fn ratio_error_matches_the_spread_of_replicates() {
    // The delta-method error of Q must match the scatter of Q over
    // independent replicates of a series.
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (reps, n, q_true) = (400, 200, 50.0);
    let mut qs = Vec::new();
    let mut errs = Vec::new();
    for _ in 0..reps {
        let sizes: Vec<u64> = (0..n).map(|_| common::geometric(&mut rng, 20.0)).collect();
        let t: Vec<Option<f64>> = sizes
            .iter()
            .map(|&s| Some(s.saturating_sub(1) as f64 / q_true * rng.gen_range(0.5..1.5)))
            .collect();
        let q = flow_rate(&sizes, &t).unwrap();
        qs.push(q.value);
        errs.push(q.err.unwrap());
    }
    let (mq, sq) = mean_sem(&qs).unwrap();
    let spread = sq.unwrap() * (reps as f64).sqrt();
    let mean_err = errs.iter().sum::<f64>() / reps as f64;
    assert!(
        close(mean_err, spread, 0.12 * spread),
        "delta-method error {mean_err} vs spread {spread}"
    );
    assert!(close(mq, q_true, 0.03 * q_true), "mean Q {mq}");
    // A ratio with one term has no error.
    assert_eq!(ratio_estimate(&[1.0], &[2.0]).unwrap().err, None);
}

#[test]
fn histogram_counts_each_size() {
    assert_eq!(histogram(&[3, 0, 3, 1, 0, 3]), vec![(0, 2), (1, 1), (3, 3)]);
}

fn row(size: u64, transient: bool, dur: f64, ek: Option<f64>) -> Avalanche {
    Avalanche {
        size,
        transient,
        duration_tau: Some(dur / common::TAU_S),
        duration_s: Some(dur),
        kinetic_energy_mm2_s2: ek,
        ..Default::default()
    }
}

fn series(rows: Vec<Avalanche>) -> SeriesData {
    SeriesData {
        rel_path: "x".into(),
        outlet: 3.0,
        gravity: 1.0,
        summary: Summary::default(),
        avalanches: rows,
        unfinished: None,
    }
}

#[test]
fn series_statistics_leave_out_transients_by_default() {
    let data = series(vec![
        row(100, true, 10.0, Some(1.0)),
        row(3, false, 1.0, Some(10.0)),
        row(5, false, 3.0, Some(20.0)),
        row(0, false, 0.0, None),
    ]);
    let s = compute_series(&data, false, 2);
    assert_eq!(s.n, 3);
    assert_eq!(s.n_transient_excluded, 1);
    assert!(close(s.mean_size.unwrap(), 8.0 / 3.0, 1e-12));
    assert!(close(s.flow_rate_per_s.unwrap(), 6.0 / 4.0, 1e-12));
    assert!(close(s.kinetic_energy_mm2_s2.unwrap(), 70.0 / 4.0, 1e-12));
    // Q per tau: the same passages over durations in tau.
    assert!(close(
        s.flow_rate_per_tau.unwrap(),
        6.0 / 4.0 * common::TAU_S,
        1e-12
    ));
    let all = compute_series(&data, true, 2);
    assert_eq!(all.n, 4);
    assert!(close(all.mean_size.unwrap(), 27.0, 1e-12));
}

/// A row of replica `replica`, index `index`, that clogged `rest` tau
/// after its last passage (`None`: no grain passed).
fn rest_row(replica: i64, index: i64, transient: bool, rest: Option<f64>) -> Avalanche {
    Avalanche {
        replica: Some(replica),
        index: Some(index),
        size: rest.map_or(0, |_| 5),
        transient,
        last_passage_tau: rest.map(|_| 50.0),
        clog_tau: Some(50.0 + rest.unwrap_or(1.0)),
        ..Default::default()
    }
}

#[test]
fn the_rest_time_is_the_mean_over_the_avalanches_with_a_passage() {
    let mut data = series(vec![
        rest_row(0, 0, true, Some(100.0)),
        rest_row(0, 1, false, Some(2.0)),
        rest_row(0, 2, false, Some(4.0)),
        rest_row(1, 1, false, Some(6.0)),
        rest_row(1, 2, false, None),
    ]);
    data.summary.clog_threshold = Some(vec![1e-3, 3e-3]);
    let s = compute_series(&data, false, 1);
    // The transient and the avalanche without a passage are left out.
    assert!(close(s.rest_tau.unwrap(), 4.0, 1e-12), "{:?}", s.rest_tau);
    let sem = 2.0 / 3f64.sqrt();
    assert!(
        close(s.rest_tau_sem.unwrap(), sem, 1e-12),
        "{:?}",
        s.rest_tau_sem
    );
    // The two fills (3 against 6, residual spread sqrt(2)) disagree by
    // more than their scatter: the error across fills is larger.
    assert!(
        s.rest_tau_error.unwrap() > 1.2 * sem,
        "{:?}",
        s.rest_tau_error
    );
    assert!(close(s.clog_threshold.unwrap(), 2e-3, 1e-15));
    // With one fill the error is the standard error.
    let one = compute_series(&series(data.avalanches[..3].to_vec()), false, 1);
    assert!(close(one.rest_tau.unwrap(), 3.0, 1e-12));
    assert_eq!(one.rest_tau_error, one.rest_tau_sem);
    assert_eq!(one.clog_threshold, None);
}

#[test]
fn sparse_series_is_flagged() {
    let data = series(vec![
        row(3, false, 1.0, Some(1.0)),
        row(4, false, 1.0, Some(1.0)),
        row(2, false, 1.0, Some(1.0)),
    ]);
    let s = compute_series(&data, false, 20);
    assert!(
        s.warnings.iter().any(|w| w.contains("only 3 avalanches")),
        "{:?}",
        s.warnings
    );
    let empty = compute_series(&series(vec![row(5, true, 1.0, None)]), false, 20);
    assert_eq!(empty.n, 0);
    assert_eq!(empty.mean_size, None);
    assert!(empty.warnings.iter().any(|w| w.contains("no avalanches")));
}

#[test]
fn energy_falls_back_on_the_mgd_column() {
    let mut r = row(3, false, 2.0, None);
    r.kinetic_energy = Some(2.0);
    let s = compute_series(&series(vec![r]), false, 1);
    assert!(close(s.kinetic_energy_mm2_s2.unwrap(), 2.0 * 9810.0, 1e-9));
}

/// Rows of replica `replica` with indices from 1 (after the transient).
fn replica_rows(replica: i64, sizes: &[u64]) -> Vec<Avalanche> {
    sizes
        .iter()
        .zip(1..)
        .map(|(&s, i)| Avalanche {
            replica: Some(replica),
            index: Some(i),
            ..row(s, false, 1.0, Some(1.0))
        })
        .collect()
}

#[test]
fn successive_sizes_are_correlated_only_within_a_replica_and_warned_of_when_they_are() {
    // Independent geometric sizes: r about -1/n, within 1/sqrt(n).
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let sizes: Vec<u64> = (0..400)
        .map(|_| common::geometric(&mut rng, 30.0))
        .collect();
    let s = compute_series(&series(replica_rows(0, &sizes)), false, 2);
    let r = s.size_lag1_correlation.unwrap();
    assert!(r.abs() < 3.0 / 399f64.sqrt(), "{r}");
    assert!(
        !s.warnings.iter().any(|w| w.contains("correlated")),
        "{:?}",
        s.warnings
    );

    // Runs of equal sizes (5 small, 5 large, ...): strongly correlated.
    let runs: Vec<u64> = (0..100)
        .map(|i| if (i / 5) % 2 == 0 { 2 } else { 60 })
        .collect();
    let s = compute_series(&series(replica_rows(0, &runs)), false, 2);
    // 80 of the 99 pairs share a size, 19 cross: r = (80 - 19) / 99.
    assert!(close(s.size_lag1_correlation.unwrap(), 61.0 / 99.0, 1e-12));
    assert!(s
        .warnings
        .iter()
        .any(|w| w.contains("successive avalanche sizes are correlated")));

    // Alternating sizes: r = -1 exactly.
    let alternating: Vec<u64> = (0..50).map(|i| if i % 2 == 0 { 2 } else { 60 }).collect();
    let s = compute_series(&series(replica_rows(0, &alternating)), false, 2);
    assert!(close(s.size_lag1_correlation.unwrap(), -1.0, 1e-12));

    // The same sizes split into replicas of one avalanche each: no pair at
    // all, so nothing is said.
    let singles: Vec<Avalanche> = (0..50)
        .flat_map(|k| replica_rows(k, &alternating[k as usize..=k as usize]))
        .collect();
    assert_eq!(
        compute_series(&series(singles), false, 2).size_lag1_correlation,
        None
    );

    // Two runs pooled, one after the other: their junction (2 then 2) is
    // not a pair. The four pairs within them give r = -1; with the
    // junction it would be -0.7.
    let mut pooled = replica_rows(0, &[2, 60, 2]);
    pooled.extend(replica_rows(0, &[2, 60, 2]));
    let s = compute_series(&series(pooled), false, 2);
    assert!(
        close(s.size_lag1_correlation.unwrap(), -1.0, 1e-12),
        "{s:?}"
    );
}

/// Rows of replica `replica` (indices from 1) with geometric sizes of mean
/// `mean` and energies about `ek` (a 10 % uniform spread), 1 s each.
fn fill_rows(rng: &mut ChaCha8Rng, replica: i64, n: usize, mean: f64, ek: f64) -> Vec<Avalanche> {
    let sizes: Vec<u64> = (0..n).map(|_| common::geometric(rng, mean)).collect();
    let mut rows = replica_rows(replica, &sizes);
    for r in &mut rows {
        r.kinetic_energy_mm2_s2 = Some(ek * rng.gen_range(0.9..1.1));
    }
    rows
}

#[test]
fn fills_that_disagree_beyond_their_errors_are_warned_of() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let disagree = |s: &silo_analysis::stats::SeriesResult, what: &str| {
        s.warnings
            .iter()
            .any(|w| w.contains(&format!("fills disagree in {what}")))
    };

    // One fill: nothing to compare.
    let one = compute_series(&series(fill_rows(&mut rng, 0, 200, 30.0, 2e4)), false, 2);
    assert_eq!(one.fills, 1);
    assert_eq!((one.fills_size_p, one.fills_energy_p), (None, None));

    // Two replicas of the same physics agree.
    let mut rows = fill_rows(&mut rng, 0, 200, 30.0, 2e4);
    rows.extend(fill_rows(&mut rng, 1, 200, 30.0, 2e4));
    let same = compute_series(&series(rows), false, 2);
    assert_eq!(same.fills, 2);
    assert!(same.fills_size_p.unwrap() > 1e-3 && same.fills_energy_p.unwrap() > 1e-3);
    assert!(
        !disagree(&same, "<s>") && !disagree(&same, "E_k"),
        "{:?}",
        same.warnings
    );

    // A fill whose energy stays 15 % low: about 20 errors apart.
    let mut rows = fill_rows(&mut rng, 0, 200, 30.0, 2e4);
    rows.extend(fill_rows(&mut rng, 1, 200, 30.0, 1.7e4));
    let low = compute_series(&series(rows), false, 2);
    assert!(low.fills_energy_p.unwrap() < 1e-6, "{low:?}");
    assert!(
        disagree(&low, "E_k") && !disagree(&low, "<s>"),
        "{:?}",
        low.warnings
    );

    // Two runs pooled one after the other (both replica 0, indices from 1
    // again) are two fills; here their sizes differ, 20 against 60.
    let mut rows = fill_rows(&mut rng, 0, 200, 20.0, 2e4);
    rows.extend(fill_rows(&mut rng, 0, 200, 60.0, 2e4));
    let pooled = compute_series(&series(rows), false, 2);
    assert_eq!(pooled.fills, 2);
    assert!(
        disagree(&pooled, "<s>") && !disagree(&pooled, "E_k"),
        "{:?}",
        pooled.warnings
    );

    // Short fills are compared too: their errors come from the scatter
    // pooled over all fills. 50 replicas of 4 avalanches, half of them of
    // mean 2 and half of mean 80, disagree.
    let rows: Vec<Avalanche> = (0..50)
        .flat_map(|k| fill_rows(&mut rng, k, 4, if k % 2 == 0 { 2.0 } else { 80.0 }, 2e4))
        .collect();
    let short = compute_series(&series(rows), false, 2);
    assert_eq!(short.fills, 50);
    assert!(short.fills_size_p.unwrap() < 1e-3, "{short:?}");
    assert!(short.fills_size_scale.unwrap() > 1.2, "{short:?}");
}

#[test]
fn identical_fills_give_the_pooled_standard_error() {
    // Four replicas with the very same avalanches: no spread between them,
    // so every error across fills is the standard error within them.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let one = fill_rows(&mut rng, 0, 60, 30.0, 2e4);
    let rows: Vec<Avalanche> = (0..4)
        .flat_map(|k| {
            one.iter().map(move |a| Avalanche {
                replica: Some(k),
                ..a.clone()
            })
        })
        .collect();
    let s = compute_series(&series(rows), false, 2);
    assert_eq!(s.fills, 4);
    assert_eq!(s.fills_size_scale, Some(1.0));
    assert_eq!(s.mean_size_error, s.mean_size_sem);
    assert_eq!(s.flow_rate_per_s_error, s.flow_rate_per_s_err);
    assert_eq!(s.kinetic_energy_mm2_s2_error, s.kinetic_energy_mm2_s2_err);
    assert!(s.mean_size_error.unwrap() > 0.0);

    // One fill: nothing to measure between fills, the pooled error stands.
    let s = compute_series(&series(one), false, 2);
    assert_eq!((s.fills, s.fills_size_scale), (1, Some(1.0)));
    assert_eq!(s.mean_size_error, s.mean_size_sem);
}

#[test]
fn errors_across_fills_cover_fills_that_differ() {
    // Each series: 4 fills of 50 avalanches; fill i's mean size is
    // 30 (1 + 0.3 z_i), z_i standard normal, so the fills differ by about
    // 9 grains where the avalanches' scatter gives a fill's mean about 4.
    // Over many series, the pooled mean falls within 2 errors across fills
    // of 30 about as often as Student's t with 3 degrees of freedom says
    // (86 %); the standard error within fills covers it far less often.
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let normal = |rng: &mut ChaCha8Rng| {
        let (u1, u2): (f64, f64) = (1.0 - rng.gen::<f64>(), rng.gen());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let (trials, mut within, mut across) = (400, 0, 0);
    let (mut var_across, mut var_within) = (0.0, 0.0);
    for _ in 0..trials {
        let rows: Vec<Avalanche> = (0..4)
            .flat_map(|k| {
                let mean = (30.0 * (1.0 + 0.3 * normal(&mut rng))).max(1.0);
                fill_rows(&mut rng, k, 50, mean, 2e4)
            })
            .collect();
        let s = compute_series(&series(rows), false, 2);
        let (m, sem, err) = (
            s.mean_size.unwrap(),
            s.mean_size_sem.unwrap(),
            s.mean_size_error.unwrap(),
        );
        assert!(err >= sem);
        within += usize::from((m - 30.0).abs() < 2.0 * sem);
        across += usize::from((m - 30.0).abs() < 2.0 * err);
        var_across += err * err;
        var_within += sem * sem;
    }
    let (within, across) = (within as f64 / trials as f64, across as f64 / trials as f64);
    assert!(
        across > 0.8,
        "covered {across} of the time, within fills {within}"
    );
    assert!(within < 0.65, "within fills covered {within} of the time");
    // In the mean, the variance across fills is the random-effects one:
    // sigma^2 / 200 + tau^2 / 4, with sigma^2 = 30 * 31 (geometric) and
    // tau = 9: 4.7 + 20.3 = 25 (the Birge floor of 1 adds a little).
    let var_across = var_across / trials as f64;
    assert!((20.0..32.0).contains(&var_across), "{var_across}");
    assert!(var_within / (trials as f64) < 6.0);
}
