//! The results tables of docs/gravity.md and docs/sensitivity.md are what
//! their commands print from the series in git, byte for byte. Each table
//! sits between markers that name its command (`<!-- table: ... -->`); this
//! test analyses every campaign folder they read into a temporary folder
//! (the finished series only, figures off), and has `scripts/doc-tables.py
//! --check` compare. A series committed, or a table edited, without
//! `scripts/doc-tables.py` fails here. A `runs/<folder>/analysis-unpooled`
//! is that folder analysed with its variants against the first baseline
//! alone (`--no-pool-replicates`). The tables of the probes
//! (`<!-- probe: ... -->`, simulations of minutes) are checked only with
//! `SILO_DOC_PROBES=1`.

mod common;

use common::copy_tree;
use silo_analysis::{analyze, AnalysisOptions};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The `runs/` folders whose analysis a marked table reads: each
/// `runs/<folder>/analysis` (or `analysis-unpooled`, then `true`) in a
/// marker's command.
fn folders(doc: &str) -> Vec<(String, bool)> {
    let mut found = Vec::new();
    for line in doc.lines() {
        let line = line.trim_start();
        let Some(command) = line
            .strip_prefix("<!-- table: ")
            .or_else(|| line.strip_prefix("<!-- rows: "))
            .or_else(|| line.strip_prefix("<!-- probe: "))
        else {
            continue;
        };
        for word in command.split_whitespace() {
            let Some(rest) = word.strip_prefix("runs/") else {
                continue;
            };
            if let Some((name, tail)) = rest.split_once('/') {
                let Some(kind) = tail.split('/').next() else {
                    continue;
                };
                let unpooled = match kind {
                    "analysis" => false,
                    "analysis-unpooled" => true,
                    _ => continue,
                };
                let folder = (name.to_string(), unpooled);
                if !found.contains(&folder) {
                    found.push(folder);
                }
            }
        }
    }
    found
}

#[test]
fn the_docs_results_tables_are_what_their_commands_print_from_the_series_in_git() {
    let root = root();
    let mut names = Vec::new();
    for doc in ["docs/gravity.md", "docs/sensitivity.md"] {
        let text = fs::read_to_string(root.join(doc)).unwrap();
        let found = folders(&text);
        assert!(!found.is_empty(), "{doc} has no marked table");
        for name in found {
            if !names.contains(&name) {
                names.push(name);
            }
        }
    }
    // The tables must not hang on the campaigns still growing.
    for growing in ["paper", "numerics"] {
        assert!(
            !names.iter().any(|(n, _)| n == growing),
            "a table of gravity.md or sensitivity.md reads runs/{growing}, which a campaign extends"
        );
    }
    let tmp = tempfile::tempdir().unwrap();
    for (name, unpooled) in &names {
        let from = root.join("runs").join(name);
        assert!(
            from.is_dir(),
            "runs/{name} is missing from the checkout: the docs' tables read it"
        );
        let opts = AnalysisOptions {
            figures: false,
            pool_replicates: !unpooled,
            ..AnalysisOptions::default()
        };
        let to = tmp.path().join(if *unpooled {
            format!("{name}.unpooled")
        } else {
            name.clone()
        });
        copy_tree(&from, &to);
        analyze(&to, &opts).unwrap_or_else(|e| panic!("runs/{name} does not analyse: {e}"));
    }
    let out = Command::new("python3")
        .arg(root.join("scripts/doc-tables.py"))
        .arg("--check")
        .arg("--analysed")
        .arg(tmp.path())
        .current_dir(&root)
        .output()
        .expect("python3 runs scripts/doc-tables.py");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
