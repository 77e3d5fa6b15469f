//! `scripts/campaign.sh record`: the finished series of a campaign go into
//! git with the checkpoints they replace taken out, the checkpoints of the
//! unfinished ones only on request, and nothing else. Run in a scratch git
//! repository holding the script, a study and a campaign folder.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `program args` in `dir`, with an identity for git's commits.
fn run(dir: &Path, program: &str, args: &[&str]) -> Output {
    Command::new(program)
        .args(args)
        .current_dir(dir)
        .env("GIT_AUTHOR_NAME", "silo")
        .env("GIT_AUTHOR_EMAIL", "silo@localhost")
        .env("GIT_COMMITTER_NAME", "silo")
        .env("GIT_COMMITTER_EMAIL", "silo@localhost")
        .output()
        .unwrap()
}

fn git(dir: &Path, args: &[&str]) -> String {
    let out = run(dir, "git", args);
    assert!(out.status.success(), "git {args:?}: {out:?}");
    String::from_utf8(out.stdout).unwrap()
}

fn record(dir: &Path, args: &[&str]) -> Output {
    let mut all = vec!["record", "demo"];
    all.extend_from_slice(args);
    run(dir, "scripts/campaign.sh", &all)
}

fn write(dir: &Path, path: &str, text: &str) {
    let p = dir.join(path);
    fs::create_dir_all(p.parent().unwrap()).unwrap();
    fs::write(p, text).unwrap();
}

/// Files of the last commit's tree under `path`.
fn committed(dir: &Path, path: &str) -> Vec<String> {
    git(dir, &["ls-tree", "-r", "--name-only", "HEAD", "--", path])
        .lines()
        .map(String::from)
        .collect()
}

/// A repository with the campaign scripts, the study `demo`, a `.gitignore`
/// like the project's, and one series' checkpoint committed.
fn scratch() -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    git(d, &["init", "-q"]);
    for script in ["campaign.sh", "campaign-binary.sh"] {
        let to = d.join("scripts").join(script);
        fs::create_dir_all(to.parent().unwrap()).unwrap();
        fs::copy(repo().join("scripts").join(script), to).unwrap();
    }
    write(d, "studies/demo.toml", "outlets = [3.0]\n");
    // What the study's results script rewrites, and a stand-in for it
    // that says it ran.
    for file in [
        "README.md",
        "docs/results.md",
        "docs/figures/paper/fig.svg",
        "runs/paper/analysis/series.csv",
    ] {
        write(d, file, "before\n");
    }
    write(
        d,
        "scripts/results.sh",
        "#!/bin/sh\necho regenerated >> README.md\n",
    );
    let mut mode = fs::metadata(d.join("scripts/results.sh"))
        .unwrap()
        .permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut mode, 0o755);
    fs::set_permissions(d.join("scripts/results.sh"), mode).unwrap();
    write(
        d,
        ".gitignore",
        "/runs/*\n!/runs/demo/\n!/runs/paper/\n*.partial/\n",
    );
    write(
        d,
        "runs/demo/series/D3_G1.partial/checkpoint/replica-000.bin",
        "old",
    );
    git(d, &["add", "."]);
    git(d, &["add", "-f", "runs/demo/series/D3_G1.partial"]);
    git(d, &["commit", "-q", "-m", "start"]);
    tmp
}

#[test]
fn record_commits_a_finished_series_in_place_of_its_checkpoints() {
    let tmp = scratch();
    let d = tmp.path();
    // The series finishes: its .partial folder becomes the series folder.
    fs::remove_dir_all(d.join("runs/demo/series/D3_G1.partial")).unwrap();
    write(d, "runs/demo/series/D3_G1/summary.json", "{}");
    write(d, "runs/demo/series/D3_G1/avalanches.csv", "size\n3\n");
    // Another runs on, and an unrelated edit waits in the work tree.
    write(
        d,
        "runs/demo/series/D4_G1.partial/checkpoint/replica-000.bin",
        "now",
    );
    // The checkpoint it is writing at this moment.
    write(
        d,
        "runs/demo/series/D4_G1.partial/checkpoint/replica-001.tmp",
        "half",
    );
    write(d, "studies/demo.toml", "outlets = [3.0, 4.0]\n");
    let out = record(d, &[]);
    assert!(out.status.success(), "{out:?}");
    assert_eq!(
        committed(d, "runs/demo"),
        [
            "runs/demo/series/D3_G1/avalanches.csv",
            "runs/demo/series/D3_G1/summary.json"
        ]
    );
    assert_eq!(
        git(d, &["log", "-1", "--format=%s"]).trim(),
        "runs/demo: D3_G1 finished; results regenerated"
    );
    assert_eq!(git(d, &["show", "HEAD:README.md"]), "before\nregenerated\n");
    assert!(committed(d, "studies/demo.toml").len() == 1);
    assert_eq!(
        git(d, &["show", "HEAD:studies/demo.toml"]),
        "outlets = [3.0]\n",
        "an unrelated edit went into the commit"
    );

    // Nothing new: no commit.
    let head = git(d, &["rev-parse", "HEAD"]);
    let out = record(d, &[]);
    assert!(out.status.success(), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("nothing to record"));
    assert_eq!(git(d, &["rev-parse", "HEAD"]), head);

    // At a stop, the unfinished series' checkpoints too.
    let out = record(d, &["--partial"]);
    assert!(out.status.success(), "{out:?}");
    assert_eq!(
        committed(d, "runs/demo/series/D4_G1.partial"),
        ["runs/demo/series/D4_G1.partial/checkpoint/replica-000.bin"]
    );
    assert_eq!(
        git(d, &["log", "-1", "--format=%s"]).trim(),
        "runs/demo: the checkpoints of 1 unfinished series"
    );
}

#[test]
fn record_refuses_to_mix_in_what_is_already_staged() {
    let tmp = scratch();
    let d = tmp.path();
    write(d, "runs/demo/series/D3_G1/summary.json", "{}");
    write(d, "notes.txt", "staged by hand\n");
    git(d, &["add", "notes.txt"]);
    let head = git(d, &["rev-parse", "HEAD"]);
    let out = record(d, &[]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("staged changes"));
    assert_eq!(git(d, &["rev-parse", "HEAD"]), head);
}

#[test]
fn record_refuses_a_campaign_that_git_ignores() {
    let tmp = scratch();
    let d = tmp.path();
    write(d, ".gitignore", "/runs/*\n*.partial/\n");
    git(d, &["commit", "-q", "-am", "ignore runs"]);
    write(d, "runs/demo/series/D3_G1/summary.json", "{}");
    let out = record(d, &[]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("ignored by .gitignore"),
        "{out:?}"
    );
}
