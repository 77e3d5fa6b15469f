//! `silo sweep --plan`: the cost model against the measured cost of the
//! series in `runs/`, the avalanches a target error needs, and a plan that
//! runs nothing and writes nothing.

mod common;

use common::{output_within, silo, snapshot, WAIT};
use silo::study::cost::{
    avalanches_needed, plan_cost, read_measured, CostModel, CostOptions, Targets,
};
use silo::study::Grid;
use std::path::Path;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_cost_model_fits_every_series_in_runs_within_a_factor_of_1_5() {
    // The model the plan of the study uses: fitted to the finished series
    // of the study's physics (the default one) in the repository.
    let measured = read_measured(&repo().join("runs")).unwrap();
    let default = silo::config::Config::default();
    let study: Vec<_> = measured
        .iter()
        .filter(|m| {
            let c = &m.config;
            c.contact == default.contact
                && c.silo.grains == default.silo.grains
                && c.silo.width == default.silo.width
                && c.silo.wall_friction == default.silo.wall_friction
                && c.silo.outlet_convention == default.silo.outlet_convention
                && c.silo.base_spacing == default.silo.base_spacing
                && c.silo.reinjection == default.silo.reinjection
                && c.protocol.rest_energy_per_grain == default.protocol.rest_energy_per_grain
        })
        .collect();
    assert!(
        study.len() >= 20,
        "{} series of the study's physics",
        study.len()
    );
    let model = CostModel::fit(&study).expect("a model");
    assert!(model.per_fall > 0.0 && model.per_avalanche > 0.0 && model.per_grain > 0.0);
    for m in &study {
        let ratio = model.grain_steps_of(m) / m.grain_steps as f64;
        assert!(
            (1.0 / 1.5..1.5).contains(&ratio),
            "{}: the model gives {ratio:.2} times its grain-steps",
            m.path.display()
        );
    }
    // And the plan's fit is that one: the study's grid picks the same series.
    let grid = Grid::read(&repo().join("studies/paper.toml")).unwrap();
    let opts = CostOptions {
        targets: Targets::parse(&["0.1".into()]).unwrap(),
        results: repo().join("runs"),
        rate: None,
        spread: None,
    };
    let plan = plan_cost(&grid.plan, &opts).unwrap();
    let fitted = plan.model.unwrap();
    assert_eq!(fitted.series, study.len());
    assert_eq!(plan.points.len(), 36);
    assert!(plan
        .points
        .iter()
        .all(|p| p.core_hours.is_some_and(|h| h > 0.0)));
}

#[test]
fn a_target_error_asks_for_the_avalanches_of_a_geometric_law_over_fills() {
    // No spread between fills: (1 + 1/<s>) / E^2 avalanches, in 4 fills.
    assert_eq!(avalanches_needed(30.0, 0.1, 0.0), (104, 4));
    // A spread of 10 % with 4 fills takes a quarter of a 10 % budget.
    let (n, k) = avalanches_needed(30.0, 0.1, 0.1);
    assert_eq!(k, 4);
    assert_eq!(n, 140); // ceil(1.0333 / 0.0075) = 138, a multiple of 4
                        // A spread as large as the target needs more fills: 2 r^2 / E^2.
    let (n, k) = avalanches_needed(30.0, 0.05, 0.1);
    assert_eq!(k, 8);
    assert_eq!(n % 8, 0);
    // The error the plan promises holds: (1 + 1/s)/n + r^2/k <= E^2.
    for (s, e, r) in [
        (5.0, 0.1, 0.05),
        (3000.0, 0.15, 0.07),
        (20_000.0, 0.25, 0.2),
    ] {
        let (n, k) = avalanches_needed(s, e, r);
        let err2 = (1.0 + 1.0 / s) / n as f64 + r * r / k as f64;
        assert!(err2 <= e * e * (1.0 + 1e-12), "{s} {e} {r}: {n} in {k}");
    }
}

/// `silo sweep --plan --grid studies/paper.toml ARGS` (with `--runs` the
/// repository's `runs/` unless ARGS give one), run in the empty folder
/// `cwd`: whether it succeeded, its stdout and stderr.
fn plan(cwd: &Path, args: &[&str]) -> (bool, String, String) {
    let mut cmd = silo();
    cmd.current_dir(cwd)
        .args(["sweep", "--plan", "--grid"])
        .arg(repo().join("studies/paper.toml"));
    if !args.contains(&"--runs") {
        cmd.arg("--runs").arg(repo().join("runs"));
    }
    let out = output_within(cmd.args(args), WAIT, &format!("silo sweep --plan {args:?}"));
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.success(), text(&out.stdout), text(&out.stderr))
}

fn rows(stdout: &str) -> Vec<&str> {
    stdout
        .lines()
        .filter(|l| l.starts_with("series/D"))
        .collect()
}

#[test]
fn the_plan_prints_the_study_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let before = snapshot(&repo().join("studies"));
    let args = [
        "--target-error",
        "0.1",
        "--target-error",
        "5:0.25",
        "--jobs",
        "2",
    ];
    let (ok, stdout, stderr) = plan(tmp.path(), &args);
    assert!(ok, "{stderr}");
    assert_eq!(rows(&stdout).len(), 36);
    for needed in [
        "core-hours",
        "--jobs 2",
        "SLURM: an array of 36 tasks",
        "cost model (",
    ] {
        assert!(stdout.contains(needed), "no {needed:?} in\n{stdout}");
    }
    // D = 5 at 25 %, the others at 10 %.
    let d5 = rows(&stdout)
        .into_iter()
        .find(|l| l.starts_with("series/D5_G1 "))
        .unwrap();
    assert!(d5.contains(" 0.25 "), "{d5}");
    assert!(
        std::fs::read_dir(tmp.path()).unwrap().next().is_none(),
        "it wrote a file"
    );
    assert_eq!(snapshot(&repo().join("studies")), before);
}

#[test]
fn without_a_target_the_plan_costs_the_grid_as_it_is() {
    // The source's 1000 avalanches a point, on a 64-core node.
    let tmp = tempfile::tempdir().unwrap();
    let (ok, stdout, stderr) = plan(tmp.path(), &["--avalanches", "1000", "--jobs", "64"]);
    assert!(ok, "{stderr}");
    let rows = rows(&stdout);
    assert_eq!(rows.len(), 36);
    assert!(
        rows.iter()
            .all(|r| r.contains(" grid ") && r.contains(" 1000 ")),
        "{stdout}"
    );
    assert!(stdout.contains("--jobs 64"), "{stdout}");
}

#[test]
fn a_plan_refuses_what_it_cannot_cost() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["--target-error", "0"], "above 0 and below 1"),
        (&["--target-error", "1.5"], "above 0 and below 1"),
        (&["--target-error", "x:0.1"], "is not a number"),
        (
            &["--target-error", "0.1", "--runs", "no/such/folder"],
            "no results folder",
        ),
        (&["--slurm"], "runs nothing"),
    ];
    for (extra, why) in cases {
        let (ok, _, stderr) = plan(tmp.path(), extra);
        assert!(!ok, "{extra:?} succeeded");
        assert!(stderr.contains(why), "{extra:?}: {stderr}");
    }
    // The plan's flags need --plan.
    let out = output_within(
        silo()
            .args(["sweep", "--grid"])
            .arg(repo().join("studies/paper.toml"))
            .args(["--out", "x", "--target-error", "0.1"]),
        WAIT,
        "silo sweep --target-error without --plan",
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--plan"));
}

/// The README's text between `<!-- NAME -->` and `<!-- /NAME -->`.
fn readme_block(name: &str) -> String {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let (start, end) = (format!("<!-- {name} -->\n"), format!("<!-- /{name} -->"));
    let i = readme
        .find(&start)
        .unwrap_or_else(|| panic!("README.md has no {start:?}"))
        + start.len();
    let j = readme[i..].find(&end).expect("the block's end") + i;
    readme[i..j].to_string()
}

/// A folder holding the finished series of `runs/` that git holds (their summaries and configurations), as a clean clone
/// has them: the README's plan must not depend on series run here and
/// left out of git, such as `silo run`'s default one. Without git (an
/// exported tree), the repository itself.
fn series_in_git() -> (Option<tempfile::TempDir>, std::path::PathBuf) {
    let listed = std::process::Command::new("git")
        .args(["ls-files", "-z", "--", "runs"])
        .current_dir(repo())
        .output();
    let Some(listed) = listed.ok().filter(|o| o.status.success()) else {
        return (None, repo().to_path_buf());
    };
    let tmp = tempfile::tempdir().unwrap();
    for file in listed.stdout.split(|&b| b == 0) {
        let file = std::str::from_utf8(file).unwrap();
        let Some(dir) = file.strip_suffix("/summary.json") else {
            continue;
        };
        std::fs::create_dir_all(tmp.path().join(dir)).unwrap();
        for name in ["summary.json", "config.toml"] {
            let from = repo().join(dir).join(name);
            std::fs::copy(&from, tmp.path().join(dir).join(name))
                .unwrap_or_else(|e| panic!("{}: {e}", from.display()));
        }
    }
    let path = tmp.path().to_path_buf();
    (Some(tmp), path)
}

#[test]
fn the_readme_plan_of_the_study_is_that_of_the_series_in_git() {
    let (_scratch, here) = series_in_git();
    let stale = "run scripts/results.sh and commit what it changes";
    let targets = [
        "--target-error",
        "0.1",
        "--target-error",
        "4.5:0.15",
        "--target-error",
        "5:0.25",
    ];
    let (ok, out, err) = plan(
        &here,
        &[&["--jobs", "2", "--runs", "runs"], &targets[..]].concat(),
    );
    assert!(ok, "{err}");
    let printed: Vec<&str> = out.lines().collect();
    let block = readme_block("plan");
    let shown: Vec<&str> = block
        .lines()
        .filter(|l| !l.starts_with("```") && *l != "...")
        .collect();
    assert!(shown.len() > 10, "{block}");
    for line in &shown {
        assert!(
            printed.contains(line),
            "README.md's plan shows {line:?}, which the plan no longer prints: {stale}\n{out}"
        );
    }
    for total in printed
        .iter()
        .filter(|l| !l.is_empty() && !l.starts_with("series"))
    {
        assert!(
            shown.contains(total),
            "README.md's plan lacks {total:?}: {stale}"
        );
    }
    // The study at 1000 avalanches a point.
    let (ok, out, err) = plan(
        &here,
        &["--avalanches", "1000", "--jobs", "64", "--runs", "runs"],
    );
    assert!(ok, "{err}");
    let hours = |folder: &str| -> f64 {
        let row = rows(&out)
            .into_iter()
            .find(|r| r.split_whitespace().next() == Some(folder))
            .unwrap_or_else(|| panic!("no {folder} in\n{out}"));
        row.split_whitespace().last().unwrap().parse().unwrap()
    };
    let total: f64 = out
        .lines()
        .find_map(|l| l.strip_prefix("total: 36 series, "))
        .and_then(|l| l.strip_suffix(" core-hours"))
        .expect("the total")
        .parse()
        .unwrap();
    let text = readme_block("plan-1000");
    let a = hours("series/D5_G0.001");
    for said in [
        format!("{total:.0} core-hours"),
        format!("({a:.0} core-hours)"),
        format!("({:.0})", hours("series/D5_G0.01")),
        format!("{:.0} hours", a / 4.0),
    ] {
        assert!(
            text.contains(&said),
            "README.md's 1000-avalanche plan lacks {said:?}: {stale}\n{text}"
        );
    }
}
