//! Bad input: each gives a clear message naming the problem, a non-zero exit,
//! and leaves existing results alone.

mod common;

use common::{bad_configs, finish as silo, run_args};

/// Every file in `tests/bad_configs/` is rejected with the message its first
/// line names (`# expect: ...`), before anything is written.
#[test]
fn every_rejected_configuration_says_why() {
    let files = bad_configs();
    assert!(files.len() >= 20);
    let tmp = tempfile::tempdir().unwrap();
    for bad in files {
        let (f, expect) = (&bad.path, bad.expect("run"));
        let out = tmp.path().join(f.file_stem().unwrap());
        let (ok, err) = silo(&run_args(f, &out, &[]));
        assert!(!ok, "{} was accepted", f.display());
        assert!(
            err.contains(expect),
            "{}: expected {expect:?} in {err:?}",
            f.display()
        );
        assert!(err.starts_with("error: "), "{err}");
        assert!(
            !out.exists(),
            "{}: nothing is written for a rejected configuration",
            f.display()
        );
    }
}

#[test]
fn bad_flags_name_the_parameter() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let out = out.to_str().unwrap();
    for (args, expect) in [
        (vec!["--outlet", "-2"], "silo.outlet"),
        (vec!["--outlet", "0.5"], "silo.outlet"),
        (vec!["--outlet", "20"], "too wide"),
        (vec!["--gravity", "0"], "protocol.gravity"),
        (vec!["--gravity", "-3"], "protocol.gravity"),
        (vec!["--gravity", "NaN"], "protocol.gravity"),
        (vec!["--gravity", "inf"], "protocol.gravity"),
        (vec!["--avalanches", "0"], "avalanches"),
        (vec!["--grains", "0"], "silo.grains"),
        (vec!["--dt", "0.005"], "t_c"),
        (
            vec!["--config", "/nonexistent/silo.toml"],
            "cannot read config /nonexistent/silo.toml",
        ),
    ] {
        let mut all = vec!["run", "--quiet", "--out", out];
        all.extend(args.iter());
        let (ok, err) = silo(&all);
        assert!(!ok, "{args:?} was accepted");
        assert!(
            err.contains(expect),
            "{args:?}: expected {expect:?} in {err:?}"
        );
        // Regression: a missing config file's OS error was printed twice
        // ("...: No such file or directory (os error 2): No such file ...").
        let parts: Vec<&str> = err.trim().split(": ").collect();
        assert!(
            parts.windows(2).all(|w| w[0] != w[1]),
            "{args:?}: a cause is printed twice in {err:?}"
        );
    }
}

#[test]
fn output_problems_are_refused_without_touching_results() {
    let tmp = tempfile::tempdir().unwrap();
    // A directory that already holds results.
    let full = tmp.path().join("results");
    std::fs::create_dir(&full).unwrap();
    std::fs::write(full.join("avalanches.csv"), "precious").unwrap();
    let (ok, err) = silo(&["run", "--quiet", "--out", full.to_str().unwrap()]);
    assert!(
        !ok && err.contains("not empty") && err.contains("--overwrite"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(full.join("avalanches.csv")).unwrap(),
        "precious"
    );
    // A missing parent directory.
    let orphan = tmp.path().join("missing/deeper/out");
    let (ok, err) = silo(&["run", "--quiet", "--out", orphan.to_str().unwrap()]);
    assert!(!ok && err.contains("does not exist"), "{err}");
    // A path under a regular file.
    let file = tmp.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let (ok, err) = silo(&["run", "--quiet", "--out", file.to_str().unwrap()]);
    assert!(!ok && err.contains("not a directory"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

#[test]
fn a_large_time_step_is_accepted_with_a_warning_that_gives_t_c() {
    // Above t_c/50 but below t_c/9: allowed (the study's 10 delta), warned.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let (ok, err) = silo(&[
        "run",
        "--quiet",
        "--dt",
        "5e-4",
        "--grains",
        "30",
        "--width",
        "6",
        "--outlet",
        "2.5",
        "--avalanches",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("warning: numerics.dt") && err.contains("t_c"),
        "{err}"
    );
    assert!(ok, "{err}");
}

/// A `summary.json` is an object with named fields: an array (which serde
/// would read field by field, `[1, 2, 3]` as D = 1, Gamma = 2), or any
/// other JSON value, is refused naming the file, and no analysis is claimed.
#[test]
fn a_summary_that_is_not_an_object_is_refused_naming_the_file() {
    for (text, kind) in [
        ("[1, 2, 3]", "an array"),
        ("[3.0, 1.0]", "an array"),
        ("null", "null"),
        ("3", "a number"),
        ("\"D3_G1\"", "a string"),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let series = tmp.path().join("series/D3_G1");
        std::fs::create_dir_all(&series).unwrap();
        std::fs::write(series.join("summary.json"), text).unwrap();
        std::fs::write(
            series.join("avalanches.csv"),
            "size,transient\n10,false\n12,false\n",
        )
        .unwrap();
        let (ok, err) = silo(&["analyze", tmp.path().to_str().unwrap()]);
        assert!(!ok, "{text}: analysed: {err}");
        let file = series.join("summary.json");
        assert!(
            err.contains(&format!(
                "{} is not a summary: it holds {kind}",
                file.display()
            )),
            "{text}: {err}"
        );
        assert!(err.contains("no usable series"), "{text}: {err}");
        assert!(!tmp.path().join("analysis/report.html").exists(), "{text}");
    }
}
