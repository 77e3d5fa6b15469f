//! Reading sweep directories and result files.

mod common;

use silo_analysis::input::{find_series_dirs, load_sweep, read_avalanches, read_summary};
use std::fs;
use std::path::Path;

fn series_at(dir: &Path) {
    fs::create_dir_all(dir).unwrap();
    fs::write(dir.join("summary.json"), common::summary_json(3.0, 0.1, 1)).unwrap();
    fs::write(dir.join("avalanches.csv"), format!("{}\n", common::HEADER)).unwrap();
}

#[test]
fn finds_series_up_to_three_levels_and_skips_analysis() {
    let t = tempfile::tempdir().unwrap();
    let root = t.path();
    series_at(&root.join("a"));
    series_at(&root.join("b/c"));
    series_at(&root.join("d/e/f"));
    series_at(&root.join("g/h/i/j")); // too deep
    series_at(&root.join("analysis")); // our own output folder
    fs::create_dir_all(root.join("k")).unwrap();
    fs::write(root.join("k/summary.json"), "{}").unwrap(); // no avalanches.csv
    let found: Vec<String> = find_series_dirs(root)
        .unwrap()
        .iter()
        .map(|p| p.strip_prefix(root).unwrap().display().to_string())
        .collect();
    assert_eq!(found, vec!["a", "b/c", "d/e/f"]);
    assert!(find_series_dirs(&root.join("missing")).is_err());
}

#[test]
fn reads_avalanches_by_header_name() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("avalanches.csv");
    // Reordered columns, an extra column, empty optional cells, a float size.
    fs::write(
        &p,
        "extra,size,transient,duration_s,duration_tau,kinetic_energy_mm2_s2,flow_rate_per_s,arch_found\n\
         x,12.0,True,0.5,49.5,100.5,22,false\n\
         y,0,false,0,0,,,\n\
         z,1,false,,,NaN,,true\n",
    )
    .unwrap();
    let rows = read_avalanches(&p).unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(
        (rows[0].size, rows[0].transient, rows[0].arch_found),
        (12, true, Some(false))
    );
    assert_eq!(rows[0].duration_s, Some(0.5));
    assert_eq!(rows[0].kinetic_energy_mm2_s2, Some(100.5));
    assert_eq!(rows[1].kinetic_energy_mm2_s2, None, "empty cell");
    assert_eq!(
        rows[2].kinetic_energy_mm2_s2, None,
        "NaN is treated as missing"
    );
    assert_eq!(rows[2].duration_s, None);
    assert_eq!(rows[2].replica, None, "optional column absent");
}

#[test]
fn duration_in_seconds_is_derived_from_tau_when_missing() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("avalanches.csv");
    fs::write(&p, "size,transient,duration_tau\n5,false,100\n").unwrap();
    let rows = read_avalanches(&p).unwrap();
    assert!((rows[0].duration_s.unwrap() - 100.0 * common::TAU_S).abs() < 1e-9);
}

#[test]
fn bad_files_give_clear_errors() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("avalanches.csv");
    fs::write(&p, "transient,duration_s\nfalse,1\n").unwrap();
    let e = format!("{:#}", read_avalanches(&p).unwrap_err());
    assert!(e.contains("size"), "{e}");
    fs::write(&p, "size,transient\n3,false\nabc,false\n").unwrap();
    let e = format!("{:#}", read_avalanches(&p).unwrap_err());
    assert!(e.contains("line 3") && e.contains("abc"), "{e}");
    fs::write(&p, "size,transient\n3,maybe\n").unwrap();
    assert!(read_avalanches(&p).is_err());
    fs::write(&p, "size,transient\n-3,false\n").unwrap();
    assert!(read_avalanches(&p).is_err());
}

#[test]
fn summary_fields_are_optional_and_unknown_ones_ignored() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("summary.json");
    fs::write(
        &p,
        r#"{"outlet": 2.5, "gravity": 0.003, "something_new": {"a": 1}}"#,
    )
    .unwrap();
    let s = read_summary(&p).unwrap();
    assert_eq!(
        (s.outlet, s.gravity, s.mean_size),
        (Some(2.5), Some(0.003), None)
    );
}

#[test]
fn unusable_series_is_skipped_with_a_warning() {
    let t = tempfile::tempdir().unwrap();
    let root = t.path();
    series_at(&root.join("good"));
    let bad = root.join("bad");
    fs::create_dir_all(&bad).unwrap();
    fs::write(bad.join("summary.json"), r#"{"outlet": 3}"#).unwrap();
    fs::write(bad.join("avalanches.csv"), "size,transient\n1,false\n").unwrap();
    let mut w = Vec::new();
    let data = load_sweep(root, &mut w).unwrap();
    assert_eq!(data.len(), 1);
    assert_eq!(data[0].rel_path, Path::new("good"));
    assert!(
        w.len() == 1 && w[0].contains("bad") && w[0].contains("gravity"),
        "{w:?}"
    );
}
