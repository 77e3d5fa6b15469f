//! The golden series: a fixed small series whose `avalanches.csv` is pinned
//! byte for byte. Any change to the engine, the silo, the protocol or the
//! records that moves one bit of a trajectory fails here; such a change must
//! be deliberate, bump the version and empty `SAME_TRAJECTORIES` in
//! `src/series/checkpoint.rs` (checkpoints of the old one are then refused)
//! and re-pin the file with
//! `silo run --config tests/golden/tiny.toml --out DIR && cp DIR/avalanches.csv tests/golden/`.

mod common;

use std::path::Path;
use std::process::Command;

/// FNV-1a 64: a short fingerprint to quote in notes and failure messages.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn run_golden(isa: &str) -> Vec<u8> {
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    let text = std::fs::read_to_string(golden.join("tiny.toml")).unwrap();
    std::fs::write(&cfg, format!("{text}\n[numerics]\nisa = \"{isa}\"\n")).unwrap();
    let out = dir.path().join("run");
    let status = common::output_within(
        Command::new(env!("CARGO_BIN_EXE_silo"))
            .args(["run", "--quiet", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&out),
        common::WAIT,
        "the golden series",
    );
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    std::fs::read(out.join("avalanches.csv")).unwrap()
}

#[test]
fn golden_series_avalanches_are_byte_identical_to_the_pinned_file() {
    let pinned =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/avalanches.csv"))
            .unwrap();
    for isa in ["auto", "portable"] {
        let got = run_golden(isa);
        assert!(
            got == pinned,
            "isa = {isa}: avalanches.csv has FNV-1a {:016x}, the pinned file {:016x}\n--- got\n{}",
            fnv1a(&got),
            fnv1a(&pinned),
            String::from_utf8_lossy(&got)
        );
    }
}
