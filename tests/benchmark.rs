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

/// Regression: with a clog window shorter than the quiet steps the rest
/// phase waits for, the outlet could open first, and the bench then stepped
/// through the whole series looking for a settled pile. It now says why.
#[test]
fn bench_with_a_short_clog_window_stops_with_a_reason_not_a_series() {
    let mut config = BenchOptions::standard_silo();
    config.protocol.clog_window = 2;
    let result = bench::run(&BenchOptions {
        steps: 10,
        warmup: 10,
        rest_steps: 10,
        series_avalanches: 0,
        config,
    });
    // The fill starts at rest: its first two steps are quiet, which opens
    // the outlet at step 2.
    let e = format!("{:#}", result.expect_err("no settled pile to time"));
    assert!(e.contains("protocol.clog_window = 2"), "{e}");
}
