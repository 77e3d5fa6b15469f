//! The study's tables in git (`runs/paper/analysis/`, docs/results.md) are
//! what `silo analyze runs/paper` makes of the series in git, byte for byte.
//! A finished series committed without `scripts/results.sh` fails here.

mod common;

use common::copy_tree;
use silo_analysis::{analyze, AnalysisOptions};
use std::fs;
use std::path::{Path, PathBuf};

fn study_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../runs/paper")
}

/// The tables of an analysis folder: every CSV, JSON and Markdown file, by
/// name (figures and the HTML report are not tables; `analysis.json`, out of
/// git, also counts the unfinished series).
fn tables(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.ends_with(".csv") || n.ends_with(".json") || n.ends_with(".md"))
        .filter(|n| n != "analysis.json")
        .collect();
    names.sort();
    names
}

#[test]
fn the_study_tables_in_git_are_regenerated_byte_for_byte_from_its_series() {
    let study = study_dir();
    let committed = study.join("analysis");
    let series = study.join("series");
    assert!(
        committed.is_dir() && series.is_dir(),
        "runs/paper holds no series or no analysis: the study's results are missing from the checkout"
    );
    let tmp = tempfile::tempdir().unwrap();
    copy_tree(&series, &tmp.path().join("series"));
    let opts = AnalysisOptions {
        figures: false,
        ..AnalysisOptions::default()
    };
    analyze(tmp.path(), &opts).expect("the study's series analyse");
    let fresh = tmp.path().join("analysis");
    let (want, got) = (tables(&committed), tables(&fresh));
    assert!(!want.is_empty(), "no table in {}", committed.display());
    assert_eq!(
        want, got,
        "the tables in git and those the analysis writes differ in name: run scripts/results.sh"
    );
    for name in &want {
        let (a, b) = (
            fs::read(committed.join(name)).unwrap(),
            fs::read(fresh.join(name)).unwrap(),
        );
        assert!(
            a == b,
            "runs/paper/analysis/{name} is not what `silo analyze runs/paper` writes: run scripts/results.sh and commit what it changes"
        );
    }
    let doc = fs::read_to_string(study.join("../../docs/results.md")).unwrap();
    let md = fs::read_to_string(fresh.join("tables.md")).unwrap();
    assert!(
        doc.contains(&format!("<!-- tables.md -->\n\n{md}\n<!-- /tables.md -->")),
        "docs/results.md does not hold the study's tables.md: run scripts/results.sh"
    );
}
