//! The crate reads top-down: `lib.rs` is its face (modules and re-exports
//! only), and each module imports only the modules below it in `FLOORS`,
//! so no module imports from the one that drives it. A `crate::` path that
//! points up a floor fails here with its file and line.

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

/// The top-level modules a line names through `crate::` (every first
/// segment of a `crate::{a, b::c}` group too).
fn crate_paths(line: &str) -> Vec<String> {
    let word = |s: &str| -> String {
        s.trim()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = vec![];
    let mut rest = line;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        match rest.strip_prefix('{') {
            Some(group) => {
                let end = group.find('}').unwrap_or(group.len());
                out.extend(group[..end].split(',').map(word));
            }
            None => out.push(word(rest)),
        }
    }
    out.retain(|w| !w.is_empty());
    out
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
        for (n, line) in std::fs::read_to_string(f).unwrap().lines().enumerate() {
            for m in crate_paths(line) {
                match FLOORS.iter().position(|x| *x == m) {
                    Some(k) if k <= floor => {}
                    _ => up.push(format!(
                        "{}:{}: {top} names crate::{m}",
                        rel.display(),
                        n + 1
                    )),
                }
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
