//! One results schema: the simulator's `summary.json` and `silo analyze`
//! compute every statistic of a series with the same estimators, so they
//! give the same numbers for the same series, to the bit.

use silo::config::Config;
use silo::series::{self, RunOptions};
use silo_analysis::{input, stats};

#[test]
fn summary_json_and_the_analysis_give_the_same_numbers_for_the_same_series() {
    let mut cfg = Config {
        seed: 11,
        avalanches: 30,
        replicas: 2,
        ..Config::default()
    };
    cfg.silo.width = 8.0;
    cfg.silo.grains = 60;
    cfg.silo.outlet = 2.5;
    cfg.protocol.clog_window = 3000;
    let sweep = tempfile::tempdir().unwrap();
    let out = sweep.path().join("D2.5_G1");
    std::fs::create_dir(&out).unwrap();
    series::run_series(&cfg, &out, &RunOptions::quiet(2)).unwrap();

    // What the simulator wrote, read back from the file (serde_json parses
    // floats correctly rounded with its `float_roundtrip` feature, which
    // silo-results turns on: without it the last bit may differ).
    let text = std::fs::read_to_string(out.join(series::SUMMARY_FILE)).unwrap();
    let written: series::Summary = serde_json::from_str(&text).unwrap();
    let s = &written.stats;
    // What the analysis recomputes from avalanches.csv.
    let mut warnings = vec![];
    let data = input::load_sweep(sweep.path(), false, &mut warnings).unwrap();
    assert_eq!(data.len(), 1, "{warnings:?}");
    let a = stats::compute_series(&data[0], false, 1);
    assert_eq!(a.n as u64, s.avalanches);
    assert!(s.avalanches == 30 && s.mean_size > 1.0);
    assert_eq!(a.mean_size, Some(s.mean_size));
    assert_eq!(a.mean_size_sem, Some(s.mean_size_sem));
    assert_eq!(a.flow_rate_per_tau, s.flow_rate_per_tau);
    assert_eq!(a.flow_rate_per_s, s.flow_rate_per_s);
    assert!(s.flow_rate_per_s.is_some_and(|q| q > 0.0));
    assert_eq!(a.kinetic_energy_mm2_s2, s.kinetic_energy_mm2_s2);
    assert_eq!(a.rotational_energy_mm2_s2, s.rotational_energy_mm2_s2);
    assert_eq!(a.pile_energy_mm2_s2, s.pile_energy_mm2_s2);
    assert_eq!(a.arch_not_found as u64, s.arches_not_found);
    let (ga, gs) = (a.geometric.unwrap(), s.exponential.clone().unwrap());
    assert_eq!(ga, gs, "the exponential-law check, bins and all");
}
