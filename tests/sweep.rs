//! `silo sweep` as a library: folders, resuming, reproducibility, refusals.
//! Tiny silos (width 8, 60 grains, short clog window, 2 avalanches) keep each
//! series to about a second; one 2 x 2 sweep is shared by the tests that
//! only read it (they work on copies when they change anything).

mod common;

use common::{copy_of, snapshot, summary_sans_timing, tiny_plan as plan};
use silo::config::Config;
use silo::series::{self, RunOptions};
use silo::study::{run_sweep, SweepOptions, SweepPlan};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn opts(jobs: usize) -> SweepOptions {
    SweepOptions {
        jobs,
        progress: false,
        ..SweepOptions::default()
    }
}

/// The shared sweep (jobs = 2), run once per test binary into the target's
/// temporary folder (a static is never dropped, so a `TempDir` would leak).
fn shared() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep_shared");
        if dir.exists() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
        let report = run_sweep(&plan(), &dir, &opts(2)).unwrap();
        assert_eq!((report.run, report.skipped), (4, 0), "{}", report.table());
        dir
    })
}

fn contents(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    snapshot(dir)
        .into_iter()
        .map(|(k, (b, _))| (k, b))
        .collect()
}

const FOLDERS: [(&str, f64, f64); 4] = [
    ("series/D2.5_G0.5", 2.5, 0.5),
    ("series/D2.5_G1", 2.5, 1.0),
    ("series/D2.75_G0.5", 2.75, 0.5),
    ("series/D2.75_G1", 2.75, 1.0),
];

#[test]
fn a_two_by_two_sweep_writes_four_complete_series() {
    let dir = shared();
    assert!(dir.join("sweep.toml").is_file());
    let mut found: Vec<String> = std::fs::read_dir(dir.join("series"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    found.sort();
    assert_eq!(found, ["D2.5_G0.5", "D2.5_G1", "D2.75_G0.5", "D2.75_G1"]);
    for (folder, d, g) in FOLDERS {
        let f = dir.join(folder);
        let cfg = Config::from_file(&f.join("config.toml")).unwrap();
        assert_eq!(
            (cfg.silo.outlet, cfg.protocol.gravity, cfg.avalanches),
            (d, g, 2)
        );
        assert_eq!(
            cfg.numerics.dt,
            Some(silo::config::scheduled_dt(g)),
            "dt follows the schedule"
        );
        let s = summary_sans_timing(&f.join("summary.json"));
        assert_eq!(
            (s["outlet"].as_f64(), s["gravity"].as_f64()),
            (Some(d), Some(g)),
            "{folder}"
        );
        assert_eq!(s["avalanches"].as_u64(), Some(2), "{folder}");
        let csv = std::fs::read_to_string(f.join("avalanches.csv")).unwrap();
        assert!(csv.starts_with("replica,index,size,"));
        assert_eq!(
            csv.lines().count(),
            1 + 3,
            "header, the transient and 2 avalanches: {csv}"
        );
    }
}

#[test]
fn re_running_the_same_sweep_skips_everything_and_touches_nothing() {
    let (_tmp, dir) = copy_of(shared());
    let before = snapshot(&dir);
    let report = run_sweep(&plan(), &dir, &opts(2)).unwrap();
    assert_eq!(
        (report.run, report.skipped, report.grain_steps),
        (0, 4, 0),
        "{}",
        report.table()
    );
    assert!(report.table().contains("skipped"));
    assert_eq!(snapshot(&dir), before, "files or mtimes changed");
}

#[test]
fn a_series_re_run_alone_from_its_config_is_identical() {
    let dir = shared();
    let folder = dir.join("series/D2.75_G0.5");
    let cfg = Config::from_file(&folder.join("config.toml")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions::quiet(1);
    series::run_series(&cfg, out.path(), &opts).unwrap();
    for f in ["avalanches.csv", "config.toml"] {
        assert_eq!(
            std::fs::read(out.path().join(f)).unwrap(),
            std::fs::read(folder.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn one_job_and_two_jobs_give_identical_results() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let report = run_sweep(&plan(), &dir, &opts(1)).unwrap();
    assert_eq!(report.run, 4);
    let (one, two) = (contents(&dir), contents(shared()));
    assert_eq!(
        one.keys().collect::<Vec<_>>(),
        two.keys().collect::<Vec<_>>()
    );
    for (rel, bytes) in &one {
        if rel.ends_with("provenance.json") {
            // When and how it ran (timestamps, command line), not what it found.
            continue;
        }
        if rel.ends_with("summary.json") {
            assert_eq!(
                summary_sans_timing(&dir.join(rel)),
                summary_sans_timing(&shared().join(rel)),
                "{rel:?}"
            );
        } else {
            assert!(
                *bytes == two[rel],
                "{rel:?} differs between jobs = 1 and jobs = 2"
            );
        }
    }
}

#[test]
fn a_different_grid_in_the_same_folder_is_refused() {
    let (_tmp, dir) = copy_of(shared());
    let before = snapshot(&dir);
    let mut other = plan();
    other.gravities = vec![0.5, 2.0];
    let e = format!("{:#}", run_sweep(&other, &dir, &opts(2)).unwrap_err());
    assert!(
        e.contains("different sweep") && e.contains("gravities"),
        "{e}"
    );
    let mut other = plan();
    other.base.silo.grains = 70;
    let e = format!("{:#}", run_sweep(&other, &dir, &opts(2)).unwrap_err());
    assert!(
        e.contains("different sweep") && e.contains("base.silo.grains"),
        "{e}"
    );
    assert_eq!(snapshot(&dir), before);
}

#[test]
fn an_invalid_grid_is_refused_naming_the_parameter_before_any_folder_exists() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let mut p = plan();
    p.outlets = vec![3.0, -1.0];
    let e = format!("{:#}", run_sweep(&p, &dir, &opts(2)).unwrap_err());
    assert!(e.contains("silo.outlet") && e.contains("D = -1"), "{e}");
    let mut p = plan();
    p.gravities = vec![0.0, 1.0];
    let e = format!("{:#}", run_sweep(&p, &dir, &opts(2)).unwrap_err());
    assert!(
        e.contains("protocol.gravity") && e.contains("Gamma = 0"),
        "{e}"
    );
    let mut p = plan();
    p.gravities = vec![];
    let e = format!("{:#}", run_sweep(&p, &dir, &opts(2)).unwrap_err());
    assert!(e.contains("gravities"), "{e}");
    let unknown = SweepOptions {
        start_first: vec!["silo.grains=315".into()],
        ..opts(2)
    };
    let e = format!("{:#}", run_sweep(&plan(), &dir, &unknown).unwrap_err());
    assert!(e.contains("--start-first silo.grains=315"), "{e}");
    assert!(!dir.exists(), "a folder was created for an invalid grid");
}

#[test]
fn an_unfinished_series_is_redone_and_finished_ones_are_untouched() {
    let (_tmp, dir) = copy_of(shared());
    // One series lost its summary; another was interrupted while in its temporary folder.
    std::fs::remove_file(dir.join("series/D2.5_G1/summary.json")).unwrap();
    std::fs::rename(
        dir.join("series/D2.75_G1"),
        dir.join("series/D2.75_G1.partial"),
    )
    .unwrap();
    let before = snapshot(&dir);
    let report = run_sweep(&plan(), &dir, &opts(2)).unwrap();
    assert_eq!((report.run, report.skipped), (2, 2), "{}", report.table());
    let after = snapshot(&dir);
    for (rel, v) in &before {
        if rel.starts_with("series/D2.5_G0.5")
            || rel.starts_with("series/D2.75_G0.5")
            || rel == Path::new("sweep.toml")
        {
            assert_eq!(
                after.get(rel),
                Some(v),
                "{rel:?} of a finished series changed"
            );
        }
    }
    assert!(!dir.join("series/D2.75_G1.partial").exists());
    let redone = ["series/D2.5_G1", "series/D2.75_G1"];
    for f in redone {
        assert_eq!(
            std::fs::read(dir.join(f).join("avalanches.csv")).unwrap(),
            std::fs::read(shared().join(f).join("avalanches.csv")).unwrap()
        );
    }
    assert_eq!(
        contents(&dir).keys().collect::<Vec<_>>(),
        contents(shared()).keys().collect::<Vec<_>>()
    );
}

#[test]
fn a_grid_file_and_sweep_toml_give_the_same_plan() {
    let grid = "outlets = [2.5, 2.75]\ngravities = [0.5, 1]\navalanches = 2\nseed = 11\njobs = 2\n\
                [base.silo]\nwidth = 8\ngrains = 60\n[base.protocol]\nclog_window = 3000\n";
    let (p, jobs) = SweepPlan::from_toml_str(grid).unwrap();
    assert_eq!((&p, jobs), (&plan(), Some(2)));
    let (back, _) = SweepPlan::from_toml_file(&shared().join("sweep.toml")).unwrap();
    assert_eq!(back.series().unwrap(), plan().series().unwrap());
    let e = format!(
        "{:#}",
        SweepPlan::from_toml_str("outlets = [3]\ngravities = [1]\n[base]\nsed = 1\n").unwrap_err()
    );
    assert!(e.contains("sed"), "{e}");
}

#[test]
fn an_interrupted_series_continues_from_its_checkpoints() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let (_tmp, dir) = copy_of(shared());
    let spec = plan().series().unwrap().remove(0);
    let folder = dir.join(&spec.folder);
    std::fs::remove_dir_all(&folder).unwrap();
    // The series as a killed task leaves it: stopped early, checkpointed.
    let partial = PathBuf::from(format!(
        "{}{}",
        folder.display(),
        silo::study::PARTIAL_SUFFIX
    ));
    std::fs::create_dir_all(&partial).unwrap();
    let stop = RunOptions {
        interrupt: Some(Arc::new(AtomicBool::new(true))),
        ..RunOptions::quiet(1)
    };
    let err = series::run_series(&spec.config, &partial, &stop)
        .err()
        .unwrap();
    assert!(err.downcast_ref::<series::Interrupted>().is_some(), "{err}");
    assert!(partial.join("checkpoint/replica-000.bin").is_file());

    let report = run_sweep(&plan(), &dir, &opts(1)).unwrap();
    assert_eq!((report.run, report.skipped), (1, 3));
    assert!(!partial.exists());
    assert_eq!(
        std::fs::read(folder.join("avalanches.csv")).unwrap(),
        std::fs::read(shared().join(&spec.folder).join("avalanches.csv")).unwrap()
    );
    // Two runs wrote it: the interrupted one and the one that continued.
    let runs: Vec<serde_json::Value> =
        serde_json::from_slice(&std::fs::read(folder.join("provenance.json")).unwrap()).unwrap();
    assert_eq!(runs.len(), 2, "continued, not started over");
}

/// In `dir`, a copy of the shared sweep: its fastest series (started last
/// when the slowest go first) interrupted at its start, checkpointed in its
/// `.partial` folder, and its slowest not begun. Returns the two.
fn one_interrupted_one_not_begun(dir: &Path) -> (silo::study::SeriesSpec, silo::study::SeriesSpec) {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let specs = plan().series().unwrap();
    let spec = |folder: &str| specs.iter().find(|s| s.folder == folder).unwrap().clone();
    let (resumed, fresh) = (spec("series/D2.5_G1"), spec("series/D2.75_G0.5"));
    for s in [&resumed, &fresh] {
        std::fs::remove_dir_all(dir.join(&s.folder)).unwrap();
    }
    let partial = dir.join(format!("{}{}", resumed.folder, silo::study::PARTIAL_SUFFIX));
    std::fs::create_dir_all(&partial).unwrap();
    let stop = RunOptions {
        interrupt: Some(Arc::new(AtomicBool::new(true))),
        ..RunOptions::quiet(1)
    };
    assert!(series::run_series(&resumed.config, &partial, &stop).is_err());
    (resumed, fresh)
}

/// Regression: a resumed sweep started new series first (slowest first)
/// while the interrupted ones, whose checkpoints hold work already paid
/// for, waited behind them; now they are continued before any new one.
#[test]
fn an_interrupted_series_is_continued_before_new_ones_start() {
    let (_tmp, dir) = copy_of(shared());
    let (resumed, fresh) = one_interrupted_one_not_begun(&dir);
    let (resumed, fresh) = (&resumed, &fresh);

    let report = run_sweep(&plan(), &dir, &opts(1)).unwrap();
    assert_eq!((report.run, report.skipped), (2, 2));
    let finished = |s: &silo::study::SeriesSpec| {
        std::fs::metadata(dir.join(&s.folder).join("summary.json"))
            .unwrap()
            .modified()
            .unwrap()
    };
    assert!(
        finished(resumed) < finished(fresh),
        "the new series ran before the interrupted one was continued"
    );
}

#[test]
fn a_held_series_is_left_untouched_and_a_later_run_finishes_it_identically() {
    let (_tmp, dir) = copy_of(shared());
    let (resumed, fresh) = one_interrupted_one_not_begun(&dir);
    let before = snapshot(&dir);

    // A point and one series as `silo sweep status` names it; a finished
    // series named by a hold is only skipped.
    let hold = SweepOptions {
        hold: vec![
            "D2.5_G1".into(),
            "series/D2.75_G0.5".into(),
            "D2.5_G0.5".into(),
        ],
        ..opts(2)
    };
    let report = run_sweep(&plan(), &dir, &hold).unwrap();
    assert_eq!(
        (report.run, report.skipped, report.held),
        (0, 2, 2),
        "{}",
        report.table()
    );
    assert!(report.table().contains("2 held"), "{}", report.table());
    // Besides the marks that tell `silo sweep status` of the hold.
    let mut after = snapshot(&dir);
    after.retain(|p, _| !p.starts_with("tasks/holds"));
    assert_eq!(after, before, "a held series' files changed");
    let before = snapshot(&dir);

    let both = SweepOptions {
        start_first: vec!["D2.5_G1".into()],
        ..hold.clone()
    };
    let e = format!("{:#}", run_sweep(&plan(), &dir, &both).unwrap_err());
    assert!(e.contains("both --start-first and --hold"), "{e}");
    let unknown = SweepOptions {
        hold: vec!["D9_G1".into()],
        ..opts(2)
    };
    let e = format!("{:#}", run_sweep(&plan(), &dir, &unknown).unwrap_err());
    assert!(
        e.contains("--hold D9_G1") && e.contains("no such series"),
        "{e}"
    );
    assert_eq!(snapshot(&dir), before, "a refused sweep changed files");

    let report = run_sweep(&plan(), &dir, &opts(2)).unwrap();
    assert_eq!((report.run, report.held), (2, 0), "{}", report.table());
    for s in [&resumed, &fresh] {
        assert_eq!(
            std::fs::read(dir.join(&s.folder).join("avalanches.csv")).unwrap(),
            std::fs::read(shared().join(&s.folder).join("avalanches.csv")).unwrap(),
            "{}: holding it changed its results",
            s.folder
        );
    }
}

/// Regression: `silo sweep status` said of a series held back by a running
/// sweep that no sweep held it ("interrupted ... running the sweep again
/// continues it"); it now says a running sweep holds it, and no longer once
/// that sweep has ended.
#[test]
fn status_tells_a_series_held_by_a_running_sweep() {
    let (_tmp, dir) = copy_of(shared());
    let (resumed, fresh) = one_interrupted_one_not_begun(&dir);
    let index = |folder: &str| {
        plan()
            .series()
            .unwrap()
            .iter()
            .position(|s| s.folder == folder)
    };
    let (held_at, fresh_at) = (
        index(&resumed.folder).unwrap(),
        index(&fresh.folder).unwrap(),
    );
    let held = |st: &silo::study::Status, i: usize| {
        matches!(
            st.series[i].state,
            silo::study::TaskState::ToDo { held: true, .. }
        )
    };
    let hold = SweepOptions {
        hold: vec![resumed.folder.clone()],
        ..opts(1)
    };
    let run = {
        let dir = dir.clone();
        std::thread::spawn(move || run_sweep(&plan(), &dir, &hold))
    };
    let mut seen = None;
    while !run.is_finished() {
        let st = silo::study::status(&dir).unwrap();
        if held(&st, held_at) {
            assert!(
                !held(&st, fresh_at),
                "the series the sweep runs is not held"
            );
            seen = Some(st.table());
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let report = run.join().unwrap().unwrap();
    assert_eq!((report.run, report.held), (1, 1), "{}", report.table());
    let table = seen.expect("the held series was never shown held while the sweep ran");
    assert!(
        table.contains("held back by a running sweep (--hold)"),
        "{table}"
    );
    let after = silo::study::status(&dir).unwrap();
    assert!(!held(&after, held_at), "still held after the sweep ended");
    assert!(
        after
            .table()
            .contains("interrupted (no sweep holds its lock)"),
        "{}",
        after.table()
    );
}

/// Runs [`plan`] into `dir` with one job, raising the interrupt flag (as
/// SIGINT would) as soon as a series is under way (a `.partial` folder
/// exists); returns the sweep's error.
fn interrupted_once_a_series_is_under_way(dir: &Path) -> String {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let flag = Arc::new(AtomicBool::new(false));
    // The raiser gives up (and the test fails) if the sweep ends, or no
    // series is under way within the time limit, before it sees one.
    let ended = Arc::new(AtomicBool::new(false));
    let raiser = {
        let (flag, ended, dir) = (Arc::clone(&flag), Arc::clone(&ended), dir.to_path_buf());
        std::thread::spawn(move || {
            let started = std::time::Instant::now();
            while !std::fs::read_dir(dir.join("series")).is_ok_and(|mut d| {
                d.any(|e| {
                    e.unwrap()
                        .file_name()
                        .to_string_lossy()
                        .ends_with(".partial")
                })
            }) {
                if ended.load(Ordering::Relaxed) || started.elapsed() > common::WAIT {
                    return false;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            flag.store(true, Ordering::Relaxed);
            true
        })
    };
    let stopping = SweepOptions {
        interrupt: Some(Arc::clone(&flag)),
        ..opts(1)
    };
    let ran = run_sweep(&plan(), dir, &stopping);
    ended.store(true, Ordering::Relaxed);
    assert!(
        raiser.join().unwrap(),
        "the sweep ended, or {:?} passed, before a series was seen under way (a .partial folder)",
        common::WAIT
    );
    format!(
        "{:#}",
        ran.expect_err("the sweep ended without being interrupted")
    )
}

#[test]
fn a_signal_checkpoints_the_running_series_and_a_rerun_finishes_them_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let err = interrupted_once_a_series_is_under_way(&dir);
    assert!(
        err.contains("interrupted") && err.contains("run the same sweep again"),
        "{err}"
    );
    let partials: Vec<PathBuf> = std::fs::read_dir(dir.join("series"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".partial"))
        .collect();
    assert_eq!(partials.len(), 1, "one series was running: {partials:?}");
    assert!(partials[0].join("checkpoint/replica-000.bin").is_file());
    // `silo sweep status` reads the time its checkpoint has spent.
    let st = silo::study::status(&dir).unwrap();
    let spent: Vec<_> = st
        .series
        .iter()
        .filter_map(|s| match &s.state {
            silo::study::TaskState::ToDo {
                partial: Some(p), ..
            } => Some(p.wall_seconds),
            _ => None,
        })
        .collect();
    assert!(
        matches!(spent[..], [Some(w)] if w > 0.0),
        "the interrupted series' time spent: {spent:?}"
    );
    // What is left, costed on the finished sweep: every unfinished series,
    // the interrupted one less what its checkpoints hold.
    let cost = silo::study::cost::plan_cost(
        &plan(),
        &silo::study::cost::CostOptions {
            targets: silo::study::cost::Targets::parse(&[]).unwrap(),
            results: shared().to_path_buf(),
            rate: None,
            spread: None,
        },
    )
    .unwrap();
    let left = st.left(&cost);
    let unfinished: Vec<_> = st
        .series
        .iter()
        .zip(&cost.points)
        .filter(|(s, _)| !matches!(s.state, silo::study::TaskState::Done { .. }))
        .map(|(_, p)| p.core_hours.unwrap())
        .collect();
    assert_eq!(left.series, unfinished.len(), "{left:?}");
    assert!(
        left.core_hours > 0.0 && left.core_hours <= unfinished.iter().sum::<f64>(),
        "{left:?} against {unfinished:?}"
    );
    let report = run_sweep(&plan(), &dir, &opts(2)).unwrap();
    assert_eq!(report.run + report.skipped, 4);
    for (folder, _, _) in FOLDERS {
        assert_eq!(
            std::fs::read(dir.join(folder).join("avalanches.csv")).unwrap(),
            std::fs::read(shared().join(folder).join("avalanches.csv")).unwrap(),
            "{folder}"
        );
    }
}

/// In `dir`, a copy of the finished [`plan`], removes two series, D = 2.5
/// and D = 2.75 at Gamma = 1, and takes the first one's lock as another
/// sweep running it would. Returns the plan's series, the two indices (held,
/// free) and the lock, held until dropped.
fn two_unfinished_one_held_by_another_sweep(
    dir: &Path,
) -> (Vec<silo::study::SeriesSpec>, [usize; 2], std::fs::File) {
    let specs = plan().series().unwrap();
    let index = |folder: &str| specs.iter().position(|s| s.folder == folder).unwrap();
    let (held, free) = (index("series/D2.5_G1"), index("series/D2.75_G1"));
    for i in [held, free] {
        std::fs::remove_dir_all(dir.join(&specs[i].folder)).unwrap();
    }
    let lock = dir.join(format!("tasks/locks/{}.lock", specs[held].folder));
    std::fs::create_dir_all(lock.parent().unwrap()).unwrap();
    let other_sweep = std::fs::File::create(lock).unwrap();
    other_sweep.lock().unwrap();
    (specs, [held, free], other_sweep)
}

/// Regression: two sweeps on one folder ran the same series at once (twice
/// the CPU, both writing its `.partial` folder; the second failed at the
/// rename, and its preparation could remove the first's fresh `.partial`).
/// Now a series whose lock another process holds is left to it, untouched,
/// the others run, the sweep says so and fails, and `silo sweep status`
/// shows the series running.
#[test]
fn a_series_another_sweep_is_running_is_left_to_it_untouched_while_the_rest_run() {
    let (_tmp, dir) = copy_of(shared());
    let (specs, [held, free], other_sweep) = two_unfinished_one_held_by_another_sweep(&dir);
    let partial = dir.join(format!(
        "{}{}",
        specs[held].folder,
        silo::study::PARTIAL_SUFFIX
    ));
    std::fs::create_dir_all(&partial).unwrap();
    std::fs::write(partial.join("being-written"), "by the other sweep").unwrap();

    let e = format!("{:#}", run_sweep(&plan(), &dir, &opts(2)).unwrap_err());
    assert!(
        e.contains("series/D2.5_G1") && e.contains("another sweep is running it"),
        "{e}"
    );
    // Counted as left to the other sweep, not as failed.
    assert!(
        e.contains("1 of 4 series not finished here: 1 left to another sweep that holds its lock")
            && e.contains("1 busy, 0 failed")
            && !e.contains("FAILED"),
        "{e}"
    );
    assert!(
        partial.join("being-written").is_file(),
        "the other sweep's folder was touched"
    );
    assert!(dir.join(&specs[free].folder).join("summary.json").is_file());
    let st = silo::study::status(&dir).unwrap();
    assert!(
        matches!(
            st.series[held].state,
            silo::study::TaskState::Running { .. }
        ),
        "{:?}",
        st.series[held].state
    );

    drop(other_sweep);
    let report = run_sweep(&plan(), &dir, &opts(2)).unwrap();
    assert_eq!((report.run, report.skipped), (1, 3), "{}", report.table());
    for i in [held, free] {
        let f = &specs[i].folder;
        assert_eq!(
            std::fs::read(dir.join(f).join("avalanches.csv")).unwrap(),
            std::fs::read(shared().join(f).join("avalanches.csv")).unwrap(),
            "{f}"
        );
    }
}

/// Regression: a local sweep's failed series showed in `silo sweep status`
/// as a series to do, "interrupted: running the sweep again continues it",
/// though running it again fails the same way. Now it shows as failed,
/// with the error, unless a new attempt holds its lock.
#[test]
fn a_series_that_failed_in_a_local_sweep_shows_as_failed_with_its_error() {
    use silo::study::TaskState;
    // Grains so soft for their weight (kappa = 300) that the fill overlaps
    // them beyond 0.1 d: the state check stops the series at step 35 000.
    let mut soft = plan();
    (soft.outlets, soft.gravities) = (vec![2.5], vec![1.0]);
    let c = &mut soft.base.contact;
    (c.kn, c.kt, c.gamma_n, c.gamma_t) = (300.0, 85.7, 16.4, 11.0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("soft");
    let e = format!("{:#}", run_sweep(&soft, &dir, &opts(1)).unwrap_err());
    assert!(
        e.contains("series/D2.5_G1") && e.contains("too soft"),
        "{e}"
    );
    let state = || silo::study::status(&dir).unwrap().series[0].state.clone();
    match state() {
        TaskState::Failed { why, .. } => {
            assert!(
                why.contains("overlaps") && why.contains("too soft"),
                "{why}"
            )
        }
        s => panic!("{s:?}"),
    }
    let st = silo::study::status(&dir).unwrap().table();
    assert!(
        st.contains("0 done, 0 running, 1 failed, 0 to do") && st.contains("FAILED"),
        "{st}"
    );
    // Another sweep holding its lock is a new attempt: running.
    let lock = dir.join("tasks/locks/series/D2.5_G1.lock");
    let other_sweep = std::fs::File::create(lock).unwrap();
    other_sweep.lock().unwrap();
    assert!(
        matches!(state(), TaskState::Running { .. }),
        "{:?}",
        state()
    );
    // On another machine, or a fresh clone, `tasks/` is gone: the note in
    // the series' own folder (which travels with it) still says why.
    drop(other_sweep);
    let note = dir.join("series/D2.5_G1.partial/failure.txt");
    assert!(std::fs::read_to_string(&note).unwrap().contains("too soft"));
    std::fs::remove_dir_all(dir.join("tasks")).unwrap();
    match state() {
        TaskState::Failed { why, .. } => assert!(why.contains("too soft"), "{why}"),
        s => panic!("{s:?}"),
    }
}

/// A new attempt at a series supersedes the record of the last one, which
/// failed: interrupted, the series is to do again; finished, done.
#[test]
fn a_new_attempt_supersedes_the_record_of_a_failed_one() {
    use silo::study::TaskState;
    let (_tmp, dir) = copy_of(shared());
    let specs = plan().series().unwrap();
    let i = specs
        .iter()
        .position(|s| s.folder == "series/D2.75_G1")
        .unwrap();
    std::fs::remove_dir_all(dir.join(&specs[i].folder)).unwrap();
    std::fs::write(
        dir.join(format!("tasks/task-{i}.state")),
        "state = \"failed\"\nseries = \"series/D2.75_G1\"\nhost = \"n1\"\npid = 7\n\
         started = 100\nended = 160\nerror = \"boom\"\n",
    )
    .unwrap();
    let state = || silo::study::status(&dir).unwrap().series[i].state.clone();
    assert!(matches!(state(), TaskState::Failed { .. }), "{:?}", state());
    interrupted_once_a_series_is_under_way(&dir);
    assert!(matches!(state(), TaskState::ToDo { .. }), "{:?}", state());
    run_sweep(&plan(), &dir, &opts(2)).unwrap();
    assert!(matches!(state(), TaskState::Done { .. }), "{:?}", state());
}

/// Regression: an interrupted sweep counted a series left to another sweep
/// (its lock held) among the finished ones, and counted every series that
/// failed among the checkpointed. Each is now counted once, in its own
/// place.
#[test]
fn an_interrupted_sweep_counts_a_series_left_to_another_sweep_apart() {
    let (_tmp, dir) = copy_of(shared());
    let (_, _, _other_sweep) = two_unfinished_one_held_by_another_sweep(&dir);

    let err = interrupted_once_a_series_is_under_way(&dir);
    assert!(
        err.contains("1 running series checkpointed")
            && err.contains("(2 finished in all; 1 left to another sweep that holds its lock)"),
        "{err}"
    );
}

/// [`plan`] on one point, with two varied keys and one multi-key variant.
fn variant_plan() -> SweepPlan {
    let (_, v) = silo::study::parse_vary("protocol.removal=nearest").unwrap();
    let mut p = plan();
    p.outlets = vec![2.5];
    p.gravities = vec![1.0];
    p.vary.insert("protocol.removal".into(), v);
    p.vary.insert(
        "silo.wall_friction".into(),
        vec![silo::study::parse_value("0.5")],
    );
    p.variants
        .push(silo::study::parse_variant("silo.width=9 silo.grains=70").unwrap());
    p
}

#[test]
fn a_variant_sweep_runs_each_variant_into_its_own_folder_with_the_same_seeds() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("variants");
    let report = run_sweep(&variant_plan(), &dir, &opts(2)).unwrap();
    assert_eq!(report.run, 4, "{}", report.table());
    let names = [
        "baseline",
        "protocol.removal=nearest",
        "silo.wall_friction=0.5",
        "silo.grains=70,silo.width=9.0",
    ];
    let mut seeds = vec![];
    for name in names {
        let f = dir.join("series").join(name).join("D2.5_G1");
        let cfg = Config::from_file(&f.join("config.toml")).unwrap();
        seeds.push(cfg.seed);
        assert!(f.join("summary.json").is_file(), "{name}");
        match name {
            "protocol.removal=nearest" => {
                assert_eq!(cfg.protocol.removal, silo::silo::arch::Removal::Nearest)
            }
            "silo.wall_friction=0.5" => assert_eq!(cfg.silo.wall_friction, 0.5),
            "silo.grains=70,silo.width=9.0" => {
                assert_eq!((cfg.silo.grains, cfg.silo.width), (70, 9.0))
            }
            _ => assert_eq!(cfg, plan().series().unwrap()[1].config),
        }
    }
    assert!(
        seeds.iter().all(|&s| s == seeds[0]),
        "same (D, Gamma), same seed"
    );
    // The baseline is the flat sweep's series, bit for bit.
    assert_eq!(
        std::fs::read(dir.join("series/baseline/D2.5_G1/avalanches.csv")).unwrap(),
        std::fs::read(shared().join("series/D2.5_G1/avalanches.csv")).unwrap()
    );
    // sweep.toml resumes it: nothing to do; another set of variants is refused.
    let (back, _) = SweepPlan::from_toml_file(&dir.join("sweep.toml")).unwrap();
    assert_eq!(back, variant_plan());
    let again = run_sweep(&back, &dir, &opts(2)).unwrap();
    assert_eq!((again.run, again.skipped), (0, 4));
    let mut other = variant_plan();
    other.vary.remove("silo.wall_friction");
    let err = format!("{:#}", run_sweep(&other, &dir, &opts(1)).unwrap_err());
    assert!(
        err.contains("different sweep") && err.contains("vary"),
        "{err}"
    );
}

/// The variant plan without its wall-friction variant (3 series), run to
/// the end in `tmp/name`, then `more` (which adds one series) run in the
/// same folder: the added series runs and every file of the others is kept.
/// Returns the folder and the snapshot of its series after.
fn extend_a_finished_sweep(
    tmp: &Path,
    name: &str,
    more: &SweepPlan,
) -> (PathBuf, BTreeMap<PathBuf, (Vec<u8>, std::time::SystemTime)>) {
    let dir = tmp.join(name);
    let mut first = variant_plan();
    first.vary.remove("silo.wall_friction");
    assert_eq!(run_sweep(&first, &dir, &opts(2)).unwrap().run, 3);
    let before = snapshot(&dir.join("series"));
    let report = run_sweep(more, &dir, &opts(2)).unwrap();
    assert_eq!((report.run, report.skipped), (1, 3), "{}", report.table());
    let after = snapshot(&dir.join("series"));
    for (path, old) in &before {
        assert_eq!(after.get(path), Some(old), "{} changed", path.display());
    }
    (dir, after)
}

#[test]
fn a_plan_that_only_adds_variants_extends_the_sweep_and_keeps_its_series() {
    let tmp = tempfile::tempdir().unwrap();
    // One more varied key: its series runs, the others are kept as they are.
    let (dir, after) = extend_a_finished_sweep(tmp.path(), "extended", &variant_plan());
    assert!(dir
        .join("series/silo.wall_friction=0.5/D2.5_G1/summary.json")
        .is_file());
    let (back, _) = SweepPlan::from_toml_file(&dir.join("sweep.toml")).unwrap();
    assert_eq!(back, variant_plan(), "sweep.toml is the extended plan");
    // A plan that changes a kept series is still another sweep.
    let mut other = variant_plan();
    other.avalanches += 1;
    let err = format!("{:#}", run_sweep(&other, &dir, &opts(1)).unwrap_err());
    assert!(
        err.contains("different sweep") && err.contains("avalanches"),
        "{err}"
    );
    assert_eq!(snapshot(&dir.join("series")), after);
}

/// A replicate of the baseline added to a finished sweep runs on its own,
/// keeps every finished series, and draws avalanches of its own.
#[test]
fn replicates_of_the_baseline_extend_the_sweep_with_their_own_draws() {
    let tmp = tempfile::tempdir().unwrap();
    let mut more = variant_plan();
    more.vary.remove("silo.wall_friction");
    more.replicates = 2;
    let (dir, _) = extend_a_finished_sweep(tmp.path(), "replicated", &more);
    let series = dir.join("series");
    let read =
        |v: &str| std::fs::read_to_string(series.join(v).join("D2.5_G1/avalanches.csv")).unwrap();
    assert_ne!(
        read("replicate=2"),
        read("baseline"),
        "a replicate draws afresh"
    );
    let config = |v: &str| Config::from_file(&series.join(v).join("D2.5_G1/config.toml")).unwrap();
    let (mut r, b) = (config("replicate=2"), config("baseline"));
    assert_ne!(r.seed, b.seed);
    r.seed = b.seed;
    assert_eq!(r, b, "the replicate is the baseline's configuration");
    let (back, _) = SweepPlan::from_toml_file(&dir.join("sweep.toml")).unwrap();
    assert_eq!(back.replicates, 2);
}

#[test]
fn keys_a_config_toml_leaves_out_at_their_default_can_be_varied() {
    let mut p = plan();
    for (key, value) in [
        ("numerics.dt_scale", "0.5"),
        ("protocol.avalanche_max_tau", "5000"),
    ] {
        p.vary
            .insert(key.into(), vec![silo::study::parse_value(value)]);
    }
    let series = p.series().unwrap();
    let of = |variant: &str, gravity: f64| {
        series
            .iter()
            .find(|s| s.variant == variant && s.gravity == gravity && s.outlet == 2.5)
            .unwrap()
            .config
            .clone()
    };
    for gravity in [0.5, 1.0] {
        let (base, half) = (
            of("baseline", gravity),
            of("numerics.dt_scale=0.5", gravity),
        );
        assert_eq!(half.dt(), 0.5 * base.dt(), "Gamma = {gravity}");
        assert_eq!(
            of("protocol.avalanche_max_tau=5000.0", gravity).avalanche_max_tau(),
            5000.0
        );
    }
}

#[test]
fn variants_name_their_keys_and_refuse_what_cannot_be_varied() {
    let mut p = variant_plan();
    assert_eq!(p.variants().unwrap().len(), 4);
    p.design = silo::study::Design::Full;
    // 2 x 2 products of (base, value) for the two keys, then the variant.
    let names: Vec<String> = p.variants().unwrap().into_iter().map(|v| v.name).collect();
    assert_eq!(
        names,
        [
            "baseline",
            "silo.wall_friction=0.5",
            "protocol.removal=nearest",
            "protocol.removal=nearest,silo.wall_friction=0.5",
            "silo.grains=70,silo.width=9.0",
        ]
    );
    for (arg, named) in [
        ("silo.widht=30", "unknown configuration key `silo.widht`"),
        ("silo.outlet=4", "`silo.outlet` is set per series"),
        ("silo=3", "`silo` is a table"),
        ("silo.grains=many", "silo.grains"),
        ("protocol.removal=keystone/x", "path separator"),
    ] {
        let mut p = plan();
        let (k, v) = silo::study::parse_vary(arg).unwrap();
        p.vary.insert(k, v);
        let err = format!("{:#}", p.validate().unwrap_err());
        assert!(err.contains(named), "{arg}: {err}");
    }
    assert!(silo::study::parse_vary("contact.damping").is_err());
    assert!(silo::study::parse_vary("contact.damping=").is_err());
    assert!(silo::study::parse_variant("silo.width=30 silo.width=31").is_err());
}

/// Regression: a variant equal to the base (a listed value that is the
/// default) or to an earlier variant was dropped in silence, so a user who
/// listed it could believe it measured a difference. It still runs once,
/// under the earlier name, and the plan's warnings say so.
#[test]
fn a_variant_equal_to_the_base_or_to_an_earlier_one_runs_once_and_is_warned_of() {
    let mut p = plan();
    let (k, v) = silo::study::parse_vary("contact.damping=direct,reduced_mass").unwrap();
    p.vary.insert(k, v);
    p.variants
        .push(silo::study::parse_variant("contact.damping=reduced_mass").unwrap());
    let names: Vec<String> = p.variants().unwrap().into_iter().map(|v| v.name).collect();
    assert_eq!(names, ["baseline", "contact.damping=reduced_mass"]);
    let warnings = p.validate().unwrap();
    let merged: Vec<&String> = warnings
        .iter()
        .filter(|w| w.contains("runs once"))
        .collect();
    assert_eq!(merged.len(), 2, "{warnings:?}");
    assert!(
        merged[0].contains("contact.damping=direct is the base configuration itself"),
        "{}",
        merged[0]
    );
    assert!(
        merged[1].contains("as the variant contact.damping=reduced_mass, listed before it"),
        "{}",
        merged[1]
    );
    // A plan whose variants all differ warns of nothing of the kind.
    assert!(!variant_plan()
        .validate()
        .unwrap()
        .iter()
        .any(|w| w.contains("runs once")));
}

/// A point excluded from the grid is not run; lifting the exclusion later
/// extends the sweep in place: the excluded series runs, the others are
/// kept, and every series is the full grid's, bit for bit.
#[test]
fn an_excluded_point_is_left_out_and_lifting_the_exclusion_extends_the_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("excluded");
    let mut partial = plan();
    partial.exclude = vec![[2.75, 0.5]];
    let report = run_sweep(&partial, &dir, &opts(2)).unwrap();
    assert_eq!(report.run, 3, "{}", report.table());
    assert!(!dir.join("series/D2.75_G0.5").exists());
    assert!(!dir.join("series/D2.75_G0.5.partial").exists());
    let before = snapshot(&dir.join("series"));
    let report = run_sweep(&plan(), &dir, &opts(2)).unwrap();
    assert_eq!((report.run, report.skipped), (1, 3), "{}", report.table());
    let after = snapshot(&dir.join("series"));
    for (path, old) in &before {
        assert_eq!(after.get(path), Some(old), "{} changed", path.display());
    }
    for (folder, _, _) in FOLDERS {
        assert_eq!(
            std::fs::read(dir.join(folder).join("avalanches.csv")).unwrap(),
            std::fs::read(shared().join(folder).join("avalanches.csv")).unwrap(),
            "{folder}"
        );
    }
    let (back, _) = SweepPlan::from_toml_file(&dir.join("sweep.toml")).unwrap();
    assert!(back.exclude.is_empty(), "sweep.toml is the full plan now");
}

/// `silo analyze --partial` reads a series still running as the sweep
/// leaves it (its `config.toml`, its replicas' logs growing row by row),
/// under its finished name, and marks it interim; without the flag the
/// series is only counted.
#[test]
fn analyze_partial_reads_a_running_series_so_far_and_marks_it_interim() {
    let (_tmp, dir) = copy_of(shared());
    let folder = dir.join("series/D2.5_G1");
    let partial = dir.join(format!("series/D2.5_G1{}", silo::study::PARTIAL_SUFFIX));
    std::fs::rename(&folder, &partial).unwrap();
    for f in ["summary.json", "avalanches.csv"] {
        std::fs::remove_file(partial.join(f)).unwrap();
    }
    // The log as it stood while its last avalanche was being written.
    let log = partial.join("replicas/replica-000.csv");
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines.len(),
        4,
        "header, the transient, 2 avalanches: {text}"
    );
    std::fs::write(
        &log,
        format!(
            "{}\n{}\n{}\n{}",
            lines[0],
            lines[1],
            lines[2],
            &lines[3][..9]
        ),
    )
    .unwrap();
    let first_size: f64 = lines[2].split(',').nth(2).unwrap().parse().unwrap();

    let analyze = |partial: bool| {
        let out = common::output_within(
            common::silo()
                .args(["analyze", "--no-figures"])
                .arg(&dir)
                .args(partial.then_some("--partial")),
            common::WAIT,
            "silo analyze",
        );
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(
            out.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let analysis: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("analysis/analysis.json")).unwrap())
                .unwrap();
        let series = std::fs::read_to_string(dir.join("analysis/series.csv")).unwrap();
        (stdout, analysis["warnings"].to_string(), series)
    };

    let (stdout, warnings, series) = analyze(false);
    assert!(!series.contains("series/D2.5_G1,"), "{series}");
    let at = |stdout: &str, d: &str, g: &str| -> Vec<String> {
        stdout
            .lines()
            .filter(|l| l.split_whitespace().take(2).eq([d, g]))
            .map(String::from)
            .collect()
    };
    assert!(at(&stdout, "2.5", "1").is_empty(), "{stdout}");
    assert_eq!(at(&stdout, "2.5", "0.5").len(), 1, "{stdout}");
    assert!(
        warnings.contains(
            "1 unfinished series (*.partial folders) not analysed (--partial includes them)"
        ),
        "{warnings}"
    );

    let (stdout, warnings, series) = analyze(true);
    let lines = at(&stdout, "2.5", "1");
    let [line] = &lines[..] else {
        panic!("no line for D = 2.5, Gamma = 1: {stdout}")
    };
    assert_eq!(line.split_whitespace().nth(2), Some("1/2"), "{line}");
    assert!(
        warnings.contains("included: their results are interim"),
        "{warnings}"
    );
    assert!(
        warnings.contains("unfinished: 1 of 2 avalanches recorded so far"),
        "{warnings}"
    );
    let mut rows = csv::Reader::from_reader(series.as_bytes());
    let header = rows.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let all: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
    let row = all
        .iter()
        .find(|r| &r[col("path")] == "series/D2.5_G1")
        .unwrap_or_else(|| panic!("{series}"));
    assert_eq!(&row[col("planned_avalanches")], "2");
    assert_eq!(row[col("mean_size")].parse::<f64>().unwrap(), first_size);
    let finished: Vec<_> = all
        .iter()
        .filter(|r| r[col("planned_avalanches")].is_empty())
        .collect();
    assert_eq!(finished.len(), 3, "the others are finished: {series}");
    // The contact at each series' gravity, from its summary.json; none yet
    // for the series still running.
    for r in finished {
        let summary: serde_json::Value = serde_json::from_slice(
            &std::fs::read(dir.join(&r[col("path")]).join("summary.json")).unwrap(),
        )
        .unwrap();
        let gravity: f64 = r[col("gravity")].parse().unwrap();
        let softness: f64 = r[col("softness")].parse().unwrap();
        assert_eq!(softness, summary["contact"]["softness"].as_f64().unwrap());
        assert!(
            (softness * gravity - 1e5).abs() < 1e-6,
            "{softness} at {gravity}"
        );
        let e: f64 = r[col("restitution")].parse().unwrap();
        assert!((e - 0.0583).abs() < 1e-4, "{e}");
    }
    assert!(row[col("softness")].is_empty() && row[col("restitution")].is_empty());
}

/// Every campaign grid in `studies/` is a valid plan: a bad key there
/// would otherwise surface only when its campaign starts.
#[test]
fn every_study_grid_is_a_valid_plan() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut grids: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    grids.sort();
    assert!(grids.len() >= 5, "{grids:?}");
    let mut plans = BTreeMap::new();
    for g in &grids {
        let (plan, _) = SweepPlan::from_toml_file(g).unwrap();
        plan.validate()
            .unwrap_or_else(|e| panic!("{}: {e:#}", g.display()));
        assert!(!plan.series().unwrap().is_empty(), "{}", g.display());
        plans.insert(g.file_stem().unwrap().to_string_lossy().to_string(), plan);
    }
    // The gravity campaign at D = 3.5 is the D = 3 campaign's, at the
    // other outlet, for some of its variants.
    let (d3, d35) = (
        &plans["sensitivity-gravity"],
        &plans["sensitivity-gravity-d35"],
    );
    assert_eq!(
        (&d3.outlets[..], &d35.outlets[..]),
        (&[3.0][..], &[3.5][..])
    );
    assert_eq!(d3.gravities, d35.gravities);
    assert_eq!((d3.avalanches, d3.seed), (d35.avalanches, d35.seed));
    assert_eq!(d3.base, d35.base);
    assert!(d35.vary.is_empty());
    assert!(
        !d35.variants.is_empty() && d35.variants.iter().all(|v| d3.variants.contains(v)),
        "{:?}",
        d35.variants
    );
}

/// A sweep with fewer series than jobs gives each series the spare cores;
/// its replicas then run on several threads, to the same bytes.
#[test]
fn a_lone_series_on_spare_cores_gives_the_bytes_of_one_core() {
    let mut p = plan();
    p.outlets = vec![2.5];
    p.gravities = vec![1.0];
    p.base.replicas = 2;
    p.avalanches = 4;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let report = run_sweep(&p, &dir, &opts(4)).unwrap();
    assert_eq!(report.run, 1, "{}", report.table());
    let folder = dir.join("series/D2.5_G1");
    let cfg = Config::from_file(&folder.join("config.toml")).unwrap();
    assert_eq!(cfg.replicas, 2);
    let alone = tempfile::tempdir().unwrap();
    series::run_series(&cfg, alone.path(), &RunOptions::quiet(1)).unwrap();
    for f in ["avalanches.csv", "config.toml"] {
        assert!(
            std::fs::read(alone.path().join(f)).unwrap() == std::fs::read(folder.join(f)).unwrap(),
            "{f} differs between 4 cores and 1"
        );
    }
}

/// An output that does nothing: its maker notes on which thread of the
/// pool each replica starts.
struct Nothing;

impl series::outputs::Output for Nothing {
    fn frequency(&self) -> series::outputs::Frequency {
        series::outputs::Frequency {
            steps: None,
            avalanches: false,
            seconds: None,
        }
    }
    fn write(
        &mut self,
        _: &series::protocol::Replica,
        _: Option<&series::protocol::Event>,
    ) -> anyhow::Result<()> {
        Ok(())
    }
}

/// A series of the small silo at D = 2.5: `avalanches` over `replicas` fills.
fn small_series(avalanches: u64, replicas: u32, seed: u64) -> Config {
    let mut c = common::small_silo(2.5, 60);
    (c.avalanches, c.replicas, c.seed) = (avalanches, replicas, seed);
    c
}

/// A sweep runs the replicas of all its series in flight on one pool, a
/// thread a core. Two series on two threads: the long one's four replicas
/// run on both threads, not on the one its series would have had alone,
/// and give the same bytes as on one thread of their own.
#[test]
fn series_in_flight_share_the_cores_replica_by_replica() {
    use std::sync::{Arc, Mutex};
    let tmp = tempfile::tempdir().unwrap();
    let (short, long) = (small_series(1, 1, 3), small_series(16, 4, 5));
    let (a, b, alone) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("alone"),
    );
    for d in [&a, &b, &alone] {
        std::fs::create_dir_all(d).unwrap();
    }
    let pool = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap(),
    );
    let shared = RunOptions {
        pool: Some(pool),
        ..RunOptions::quiet(1)
    };
    let threads = Mutex::new(std::collections::BTreeSet::new());
    let note = |_: &Path, _: &series::protocol::Replica| {
        threads
            .lock()
            .unwrap()
            .insert(rayon::current_thread_index());
        Ok(Box::new(Nothing) as Box<dyn series::outputs::Output>)
    };
    std::thread::scope(|s| {
        s.spawn(|| series::run_series(&short, &a, &shared).unwrap());
        s.spawn(|| series::run_series_with(&long, &b, &shared, &|| {}, &[&note]).unwrap());
    });
    let threads = threads.into_inner().unwrap();
    assert_eq!(
        threads.len(),
        2,
        "the long series' replicas ran on {threads:?}"
    );
    series::run_series(&long, &alone, &RunOptions::quiet(1)).unwrap();
    assert_eq!(
        std::fs::read(b.join("avalanches.csv")).unwrap(),
        std::fs::read(alone.join("avalanches.csv")).unwrap()
    );
}

/// Regression: with the fills of a series run as a parallel iterator on the
/// shared pool, a thread waiting for the other half of its series took the
/// replicas of another and held its own series' end (summary, rename, the
/// next series) until that other series ended. A short series of two fills,
/// both under way, then a long one of one fill: the short one ends first.
#[test]
fn a_series_ends_with_its_fills_though_another_shares_the_pool() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::{Arc, Condvar, Mutex};
    let tmp = tempfile::tempdir().unwrap();
    let (short, long) = (small_series(2, 2, 3), small_series(30, 1, 5));
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for d in [&a, &b] {
        std::fs::create_dir_all(d).unwrap();
    }
    let shared = RunOptions {
        pool: Some(Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .build()
                .unwrap(),
        )),
        ..RunOptions::quiet(1)
    };
    // The short series' fills that have started, and a wake-up for them.
    let started = (Mutex::new(0), Condvar::new());
    let note = |_: &Path, _: &series::protocol::Replica| {
        *started.0.lock().unwrap() += 1;
        started.1.notify_all();
        Ok(Box::new(Nothing) as Box<dyn series::outputs::Output>)
    };
    let ended = AtomicUsize::new(0);
    let (short_rank, long_rank) = std::thread::scope(|s| {
        let first = s.spawn(|| {
            series::run_series_with(&short, &a, &shared, &|| {}, &[&note]).unwrap();
            ended.fetch_add(1, Ordering::SeqCst)
        });
        let mut n = started.0.lock().unwrap();
        while *n < 2 {
            n = started.1.wait(n).unwrap();
        }
        drop(n);
        let second = s.spawn(|| {
            series::run_series(&long, &b, &shared).unwrap();
            ended.fetch_add(1, Ordering::SeqCst)
        });
        (first.join().unwrap(), second.join().unwrap())
    });
    assert_eq!(
        (short_rank, long_rank),
        (0, 1),
        "the short series ended after the long one"
    );
    // What each cost is its fills' running time, not its wall time: the
    // short one's two fills ran at once, the long one's fill waited for
    // a thread.
    let times = |dir: &Path| {
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
        (
            s["core_seconds"].as_f64().unwrap(),
            s["wall_seconds"].as_f64().unwrap(),
        )
    };
    let (core, wall) = times(&a);
    assert!(core > wall, "two fills at once: {core} core-s in {wall} s");
    let (core, wall) = times(&b);
    assert!(core < wall, "a fill that waited: {core} core-s in {wall} s");
}

/// Regression: two series of a sweep, started together on its shared
/// pool, raced to queue their fills, so that the sweep's order (the
/// interrupted series first, `--start-first`) held for the series but not
/// for their fills. In their turns, the series second in the queue, though
/// it starts first, queues its fills after the first one's: on one thread
/// the first's two fills run, then the second's.
#[test]
fn series_queue_their_fills_in_the_sweeps_order() {
    use silo::series::turns::Turns;
    use std::sync::{Arc, Mutex};
    let tmp = tempfile::tempdir().unwrap();
    let (first, second) = (small_series(2, 2, 3), small_series(2, 2, 5));
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for d in [&a, &b] {
        std::fs::create_dir_all(d).unwrap();
    }
    let pool = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap(),
    );
    let turns = Arc::new(Turns::default());
    let in_turn = |position: usize| RunOptions {
        pool: Some(pool.clone()),
        turn: Some(Arc::new(turns.turn(position))),
        ..RunOptions::quiet(1)
    };
    let (opts_a, opts_b) = (in_turn(0), in_turn(1));
    let started = Mutex::new(vec![]);
    let note = |name: &'static str| {
        let started = &started;
        move |_: &Path, _: &series::protocol::Replica| {
            started.lock().unwrap().push(name);
            Ok(Box::new(Nothing) as Box<dyn series::outputs::Output>)
        }
    };
    let (note_a, note_b) = (note("first"), note("second"));
    std::thread::scope(|s| {
        s.spawn(|| series::run_series_with(&second, &b, &opts_b, &|| {}, &[&note_b]).unwrap());
        // Long enough for the second to queue its fills, were it not to wait.
        std::thread::sleep(std::time::Duration::from_millis(300));
        s.spawn(|| series::run_series_with(&first, &a, &opts_a, &|| {}, &[&note_a]).unwrap());
    });
    assert_eq!(
        started.into_inner().unwrap(),
        ["first", "first", "second", "second"]
    );
}

/// A series tells of each fill as it queues it, and lets go when the fill
/// takes a core: so `silo sweep status` can tell a series whose fills wait
/// behind those of earlier series. In its turn (the second), on one thread,
/// both fills wait until the first turn passes; then the first fill starts
/// with the second still waiting, and the second with none.
#[test]
fn a_series_marks_its_fills_as_waiting_until_each_takes_a_core() {
    use silo::series::turns::Turns;
    use silo::series::OnQueued;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::{Arc, Mutex};
    struct Mark(Arc<AtomicUsize>);
    impl Drop for Mark {
        fn drop(&mut self) {
            self.0.fetch_sub(1, Ordering::SeqCst);
        }
    }
    let tmp = tempfile::tempdir().unwrap();
    let config = small_series(2, 2, 3);
    let waiting = Arc::new(AtomicUsize::new(0));
    let turns = Arc::new(Turns::default());
    let first_turn = turns.turn(0);
    let opts = RunOptions {
        pool: Some(Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap(),
        )),
        turn: Some(Arc::new(turns.turn(1))),
        on_queued: Some(OnQueued(Arc::new({
            let waiting = waiting.clone();
            move |_| {
                waiting.fetch_add(1, Ordering::SeqCst);
                Box::new(Mark(waiting.clone())) as Box<dyn Send>
            }
        }))),
        ..RunOptions::quiet(1)
    };
    let at_start = Mutex::new(vec![]);
    let note = |_: &Path, _: &series::protocol::Replica| {
        at_start
            .lock()
            .unwrap()
            .push(waiting.load(Ordering::SeqCst));
        Ok(Box::new(Nothing) as Box<dyn series::outputs::Output>)
    };
    std::thread::scope(|s| {
        s.spawn(|| series::run_series_with(&config, tmp.path(), &opts, &|| {}, &[&note]).unwrap());
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
        while waiting.load(Ordering::SeqCst) < 2 {
            assert!(std::time::Instant::now() < deadline, "never queued");
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        // Before its turn, neither fill has started.
        std::thread::sleep(std::time::Duration::from_millis(200));
        assert!(at_start.lock().unwrap().is_empty());
        drop(first_turn);
    });
    assert_eq!(at_start.into_inner().unwrap(), [1, 0]);
    assert_eq!(
        waiting.load(Ordering::SeqCst),
        0,
        "a mark outlived its fill"
    );
}

/// Regression: `silo sweep status` showed a series in flight as running
/// though its fills all waited for a core behind earlier series'. On one
/// core, a series of four fills runs one and queues three: status says
/// they wait while the first runs.
#[test]
fn sweep_status_tells_the_fills_that_wait_for_a_core() {
    use silo::study::TaskState;
    let mut one = plan();
    (one.outlets, one.gravities, one.avalanches) = (vec![2.5], vec![1.0], 12);
    one.base.replicas = 4;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("one");
    let waiting_seen = std::thread::scope(|s| {
        let sweep = s.spawn(|| run_sweep(&one, &dir, &opts(1)).unwrap());
        let mut seen = 0;
        while !sweep.is_finished() {
            if let Ok(st) = silo::study::status(&dir) {
                if let TaskState::Running { waiting, .. } = st.series[0].state {
                    seen = seen.max(waiting);
                }
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        seen
    });
    assert!(
        (3..=4).contains(&waiting_seen),
        "one fill runs on the one core, three wait: {waiting_seen} seen"
    );
    let st = silo::study::status(&dir).unwrap();
    assert!(matches!(st.series[0].state, TaskState::Done { .. }));
}
