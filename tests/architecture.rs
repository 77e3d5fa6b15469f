//! The layers of `docs/architecture.md`, enforced: a module may import only
//! the layers below it (the CLI aside), and only the pictures and the CLI
//! may use the renderer. A new `use crate::...` that points upward fails
//! here with the file and the line.

use std::path::{Path, PathBuf};

/// Each layer and the layers (besides itself) it may import, bottom first.
const LAYERS: [(&str, &[&str]); 7] = [
    ("engine", &[]),
    ("silo", &["engine"]),
    ("config", &["engine", "silo"]),
    ("series", &["engine", "silo", "config"]),
    ("pictures", &["engine", "silo", "config", "series"]),
    ("study", &["engine", "silo", "config", "series"]),
    (
        "cli",
        &["engine", "silo", "config", "series", "pictures", "study"],
    ),
];

/// Layers that may use `silo_render`.
const RENDERING: [&str; 2] = ["pictures", "cli"];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The layer of a file under `src/`: its top folder or file stem.
fn layer_of(rel: &Path) -> String {
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

/// The top-level modules a line names through `crate::`.
fn crate_paths(line: &str) -> Vec<String> {
    let mut out = vec![];
    let mut rest = line;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // `crate::{a, b::c}`: every first segment in the group.
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let name: String = item
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                out.push(name);
            }
        } else {
            out.push(
                rest.chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect(),
            );
        }
    }
    out
}

#[test]
fn no_layer_imports_one_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = vec![];
    rust_files(&src, &mut files);
    let names: Vec<&str> = LAYERS.iter().map(|l| l.0).collect();
    let mut wrong = vec![];
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let layer = layer_of(rel);
        let Some(&(_, allowed)) = LAYERS.iter().find(|l| l.0 == layer) else {
            // lib.rs and main.rs: the crate root.
            assert!(
                ["lib", "main"].contains(&layer.as_str()),
                "{} is in no layer: add it to LAYERS and docs/architecture.md",
                rel.display()
            );
            continue;
        };
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            if line.trim_start().starts_with("//") {
                continue;
            }
            for target in crate_paths(line) {
                let ok = target == layer
                    || allowed.contains(&target.as_str())
                    || !names.contains(&target.as_str());
                if !ok {
                    wrong.push(format!(
                        "{}:{}: {layer} imports {target}",
                        rel.display(),
                        n + 1
                    ));
                }
            }
            if line.contains("silo_render") && !RENDERING.contains(&layer.as_str()) {
                wrong.push(format!(
                    "{}:{}: {layer} uses the renderer",
                    rel.display(),
                    n + 1
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the layers:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_import_scanner_sees_grouped_and_plain_paths() {
    assert_eq!(
        crate_paths("use crate::series::protocol::Replica;"),
        ["series"]
    );
    assert_eq!(
        crate_paths("use crate::{config::Config, engine};"),
        ["config", "engine"]
    );
    assert!(crate_paths("use super::x;").is_empty());
}
