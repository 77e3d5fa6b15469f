//! Records the git commit `silo` is built from, for the provenance of results.
//!
//! The commit gets `-dirty` when the files the binary is built from (the
//! `SOURCES` below) differ from it, untracked new files among them included.
//! The script reruns when those files change or when `HEAD` moves (a commit,
//! a checkout, a reset), and at nothing else: it asks git with
//! `--no-optional-locks`, so its own `git status` never rewrites
//! `.git/index`, and it does not watch the index (staging a change neither
//! makes nor unmakes a dirty build), so a fresh clone builds once.
use std::path::Path;
use std::process::Command;

/// What the binary is built from, relative to the package root.
const SOURCES: [&str; 5] = ["src", "crates", "build.rs", "Cargo.toml", "Cargo.lock"];

/// Runs git without taking the index lock, its trimmed standard output if it
/// succeeds.
fn git(args: &[&str]) -> Option<String> {
    Command::new("git")
        .arg("--no-optional-locks")
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    for source in SOURCES {
        println!("cargo:rerun-if-changed={source}");
    }
    let Some(commit) = git(&["rev-parse", "--short=12", "HEAD"]) else {
        // Not built from a git checkout (a source archive): no commit to
        // record and no git file to watch (a missing one would rerun the
        // script at every build).
        println!("cargo:rustc-env=SILO_GIT_COMMIT=unknown");
        return;
    };
    let mut status = vec!["status", "--porcelain", "--untracked-files=normal", "--"];
    status.extend(SOURCES);
    let dirty = git(&status).is_some_and(|out| !out.is_empty());
    let suffix = if dirty { "-dirty" } else { "" };
    println!("cargo:rustc-env=SILO_GIT_COMMIT={commit}{suffix}");

    // HEAD moves by rewriting `HEAD` (a detached head, a checkout), the
    // branch's loose ref, or `packed-refs`. The loose ref may not exist yet
    // (a fresh clone packs its refs): its folder is watched, so its creation
    // is seen. Only paths that exist are named.
    let mut watched = vec![git(&["rev-parse", "--git-path", "HEAD"])];
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        if let Some(loose) = git(&["rev-parse", "--git-path", &branch]) {
            watched.push(Path::new(&loose).parent().map(|p| p.display().to_string()));
        }
    }
    watched.push(git(&["rev-parse", "--git-path", "packed-refs"]));
    for path in watched.into_iter().flatten() {
        if Path::new(&path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    }
}
