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
    let data = load_sweep(root, false, &mut w).unwrap();
    assert_eq!(data.len(), 1);
    assert_eq!(data[0].rel_path, Path::new("good"));
    assert!(
        w.len() == 1 && w[0].contains("bad") && w[0].contains("gravity"),
        "{w:?}"
    );
}

/// An unfinished series as a sweep leaves it: `config.toml` and the
/// replicas' logs, the last row of one still being written.
fn unfinished_at(dir: &Path, rows: [&str; 2]) {
    fs::create_dir_all(dir.join("replicas")).unwrap();
    fs::write(
        dir.join("config.toml"),
        "seed = 1\navalanches = 200\nreplicas = 2\n[silo]\noutlet = 3.0\n[protocol]\ngravity = 10.0\n",
    )
    .unwrap();
    for (k, r) in rows.iter().enumerate() {
        fs::write(
            dir.join(format!("replicas/replica-00{k}.csv")),
            format!("size,transient\n{r}"),
        )
        .unwrap();
    }
}

#[test]
fn unfinished_series_are_read_only_when_asked_with_their_plan_and_finished_name() {
    let t = tempfile::tempdir().unwrap();
    let root = t.path();
    series_at(&root.join("series/baseline/D3_G0.1"));
    let partial = root.join("series/baseline/D3_G10.partial");
    // Replica 0: one whole row, then a torn one (no newline yet).
    unfinished_at(&partial, ["7,false\n12,fal", "3,true\n5,false\n"]);
    let mut w = vec![];
    let finished = load_sweep(root, false, &mut w).unwrap();
    assert_eq!(finished.len(), 1, "{w:?}");
    assert!(finished[0].unfinished.is_none());

    let all = load_sweep(root, true, &mut w).unwrap();
    assert_eq!(all.len(), 2, "{w:?}");
    let u = &all[1];
    assert_eq!(u.rel_path, Path::new("series/baseline/D3_G10"));
    assert_eq!((u.outlet, u.gravity, u.unfinished), (3.0, 10.0, Some(200)));
    let sizes: Vec<(u64, bool)> = u.avalanches.iter().map(|a| (a.size, a.transient)).collect();
    assert_eq!(
        sizes,
        [(7, false), (3, true), (5, false)],
        "replica order, the torn row left out"
    );

    // Finished meanwhile: the finished folder is read, its .partial twin not.
    series_at(&root.join("series/baseline/D3_G10"));
    let both = load_sweep(root, true, &mut w).unwrap();
    assert_eq!(both.len(), 2);
    assert!(both.iter().all(|s| s.unfinished.is_none()));

    // A `silo run` folder in progress: read under its own name.
    unfinished_at(&root.join("run-7"), ["4,false\n", "6,false\n"]);
    let with_run = load_sweep(root, true, &mut w).unwrap();
    let run = with_run.iter().find(|s| s.rel_path == Path::new("run-7"));
    assert_eq!(run.map(|r| r.avalanches.len()), Some(2), "{w:?}");
    fs::remove_dir_all(root.join("run-7")).unwrap();

    // A config.toml without the series' gravity: skipped, named.
    fs::remove_dir_all(root.join("series/baseline/D3_G10")).unwrap();
    fs::write(
        partial.join("config.toml"),
        "avalanches = 200\n[silo]\noutlet = 3.0\n",
    )
    .unwrap();
    let mut w = vec![];
    assert_eq!(load_sweep(root, true, &mut w).unwrap().len(), 1);
    assert!(
        w.iter()
            .any(|w| w.contains("D3_G10.partial") && w.contains("protocol.gravity")),
        "{w:?}"
    );
}
