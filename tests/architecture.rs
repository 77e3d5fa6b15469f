//! The layers of `docs/architecture.md`, enforced: a module may import only
//! the layers below it (the CLI aside), and only the pictures and the CLI
//! may use the renderer. A new `use crate::...` that points upward fails
//! here with the file and the line.

#[path = "common/imports.rs"]
mod imports;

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

/// The module of a file under `src/`: `series/protocol.rs` is
/// `series::protocol`, `series/mod.rs` is `series`.
fn module_of(rel: &Path) -> Vec<String> {
    let mut m: Vec<String> = rel
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if m.last().is_some_and(|l| l == "mod") {
        m.pop();
    }
    m
}

/// The top-level modules `text`, the file of `module`, names, by line.
fn named(module: &[&str], text: &str) -> Vec<(usize, String)> {
    imports::named_modules(module, text)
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
        let module = module_of(rel);
        let module: Vec<&str> = module.iter().map(String::as_str).collect();
        for (n, target) in named(&module, &text) {
            let ok = target == layer
                || allowed.contains(&target.as_str())
                || !names.contains(&target.as_str());
            if !ok {
                wrong.push(format!("{}:{n}: {layer} imports {target}", rel.display()));
            }
        }
        for (n, line) in text.lines().enumerate() {
            if line.trim_start().starts_with("//") {
                continue;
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
    let names = |module: &[&str], text: &str| -> Vec<String> {
        named(module, text).into_iter().map(|(_, m)| m).collect()
    };
    let series = ["series", "protocol"];
    assert_eq!(
        names(&series, "use crate::series::protocol::Replica;"),
        ["series"]
    );
    assert_eq!(
        names(&series, "use crate::{config::Config, engine};"),
        ["config", "engine"]
    );
    // `super::` climbs from the file's module: within `series`, or to the
    // crate root from a top-level module's file.
    assert_eq!(names(&series, "use super::x;"), ["series"]);
    assert_eq!(names(&series, "use super::super::cli::Args;"), ["cli"]);
    assert_eq!(names(&["series"], "use super::study::Plan;"), ["study"]);
    assert_eq!(
        names(&["engine"], "use super::{cli, silo::X};"),
        ["cli", "silo"]
    );
    // An inline module is one more level to climb.
    assert_eq!(
        names(
            &["engine"],
            "mod tests {\n    use super::super::cli;\n}\nuse super::study;"
        ),
        ["cli", "study"]
    );
    // A group over lines, nested groups, and the lines they are on.
    let grouped = "use crate::{\n    config::{Config, Schedule},\n    cli::Args,\n};";
    assert_eq!(
        named(&series, grouped),
        [(2, "config".to_string()), (3, "cli".to_string())]
    );
    // Comments and strings name nothing; `pub(super)` and `pub(crate)` are no paths.
    let words = "// crate::cli\n/* super::cli */ let s = \"crate::cli\"; let c = '{';\npub(crate) fn f() {}\npub(super) fn g() {}";
    assert!(
        names(&["engine"], words).is_empty(),
        "{:?}",
        names(&["engine"], words)
    );
    assert!(names(&["engine"], "let r = r#\"crate::cli\"#; use super::x;") == ["x"]);
}
