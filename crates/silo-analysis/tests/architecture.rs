//! The crate reads top-down: `lib.rs` is its face (modules and re-exports
//! only), and each module imports only the modules below it in `FLOORS`,
//! so no module imports from the one that drives it. A path (through
//! `crate::` or `super::`) that points up a floor fails here with its file
//! and line.

#[path = "../../../tests/common/imports.rs"]
mod imports;

use std::path::{Path, PathBuf};

/// The modules from the bottom up; a module may name only those before it.
const FLOORS: [&str; 15] = [
    "fit",
    "collapse",
    "plot",
    "table",
    "input",
    "options",
    "stats",
    "study",
    "sensitivity",
    "findings",
    "claims",
    "tables",
    "figures",
    "report",
    "analyze",
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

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

#[test]
fn every_module_imports_only_the_floors_below_it() {
    let mut files = vec![];
    rust_files(&src(), &mut files);
    let mut seen = vec![];
    let mut up = vec![];
    for f in &files {
        let rel = f.strip_prefix(src()).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let top = top.trim_end_matches(".rs");
        if top == "lib" {
            continue;
        }
        let floor = FLOORS
            .iter()
            .position(|m| *m == top)
            .unwrap_or_else(|| panic!("{}: a module FLOORS does not place", rel.display()));
        seen.push(top.to_string());
        // `sensitivity/compare.rs` is the module `sensitivity::compare`.
        let module: Vec<String> = rel
            .with_extension("")
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .filter(|c| c != "mod")
            .collect();
        let module: Vec<&str> = module.iter().map(String::as_str).collect();
        let text = std::fs::read_to_string(f).unwrap();
        for (n, m) in imports::named_modules(&module, &text) {
            match FLOORS.iter().position(|x| *x == m) {
                Some(k) if k <= floor => {}
                _ => up.push(format!("{}:{n}: {top} names crate::{m}", rel.display())),
            }
        }
    }
    assert!(up.is_empty(), "imports up a floor:\n{}", up.join("\n"));
    for m in FLOORS {
        assert!(seen.iter().any(|s| s == m), "{m}: in FLOORS, not in src/");
    }
}

#[test]
fn lib_rs_is_the_crates_face_only() {
    let text = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    for (n, line) in text.lines().enumerate() {
        let l = line.trim();
        assert!(
            l.is_empty()
                || l.starts_with("//")
                || l.starts_with("pub mod ")
                || l.starts_with("mod ")
                || l.starts_with("pub use "),
            "lib.rs:{}: {l:?}: lib.rs holds modules and re-exports only",
            n + 1
        );
    }
}
