//! The standard benchmark times what it says it times.

use silo::study::bench::{self, BenchOptions};

/// Regression: the rest phase was timed from the first quiet step of the
/// settling, and the fill starts at rest, so it timed grains in free fall
/// (0 contacts, 292 candidate pairs) and reported 1.5e8 grain-steps/s for a
/// "settled pile". A settled pile of 630 grains touches at more than one
/// contact per grain; so does a steady discharge.
#[test]
fn bench_rest_phase_is_a_settled_pile_not_the_falling_fill() {
    let report = bench::run(&BenchOptions {
        steps: 10,
        warmup: 10,
        rest_steps: 10,
        series_avalanches: 0,
        config: BenchOptions::standard_silo(),
    })
    .unwrap();
    assert_eq!(report.grains, 630);
    assert!(
        report.rest_contacts > report.grains as usize,
        "rest phase timed on {} contacts",
        report.rest_contacts
    );
    assert!(report.discharge_contacts > report.grains as usize / 2);
}
