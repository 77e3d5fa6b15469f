//! `silo sweep --slurm`: the job script, `silo sweep-task`, `silo sweep
//! status`, and, on a real SLURM, an array submitted, waited for, cancelled
//! part way and resubmitted. Results are compared byte for byte with the same
//! sweep run locally (tiny silos, as in tests/sweep.rs: about a second a series).
//!
//! The real-SLURM tests need `sbatch` and a cluster that answers `sinfo`
//! (`scripts/slurm-cluster.sh up`, then `export SLURM_CONF=...` as it says).
//! Without one they print a note and pass, unless `SILO_SLURM=1` (set by
//! `.ci/run`), where they fail instead.

mod common;

use common::{
    copy_of, output_within, s, snapshot, summary_sans_timing, tiny_plan as plan, try_output_within,
    wait_within, WAIT,
};
use silo::study::slurm::{self, SlurmOptions};
use silo::study::TaskState;
use silo::study::{run_sweep, SweepOptions, SweepPlan};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

const SILO: &str = env!("CARGO_BIN_EXE_silo");

/// [`plan`] (`tiny_plan`) as a grid file, with a `[slurm]` table.
const GRID: &str = "outlets = [2.5, 2.75]\ngravities = [0.5, 1]\navalanches = 2\nseed = 11\n\
                    [base.silo]\nwidth = 8\ngrains = 60\n[base.protocol]\nclog_window = 3000\n\
                    [slurm]\njob_name = \"silo-test\"\nthrottle = 2\n";

const FOLDERS: [&str; 4] = [
    "series/D2.5_G0.5",
    "series/D2.5_G1",
    "series/D2.75_G0.5",
    "series/D2.75_G1",
];

/// The same sweep run locally (`run_sweep`, as `silo sweep` does), once per test binary.
fn local() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("slurm_local_sweep");
        if dir.exists() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
        let opts = SweepOptions {
            jobs: 2,
            progress: false,
            ..SweepOptions::default()
        };
        let report = run_sweep(&plan(), &dir, &opts).unwrap();
        assert_eq!(report.run, 4, "{}", report.table());
        dir
    })
}

fn silo(args: &[&str]) -> Output {
    output_within(
        Command::new(SILO).args(args),
        WAIT,
        &format!("silo {args:?}"),
    )
}

/// A short external command (SLURM's, the shell's) to its end, at most a
/// minute; `Err` if it is not installed.
fn external(cmd: &mut Command) -> std::io::Result<Output> {
    let what = format!("{cmd:?}");
    try_output_within(cmd, Duration::from_secs(60), &what)
}

fn text(o: &Output) -> String {
    format!(
        "status {}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn ok(args: &[&str]) -> String {
    let o = silo(args);
    assert!(o.status.success(), "silo {args:?} failed: {}", text(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn write_grid(dir: &Path) -> PathBuf {
    let g = dir.join("grid.toml");
    std::fs::write(&g, GRID).unwrap();
    g
}

/// The series of `dir` are those of the local sweep: the same folders and
/// files, `avalanches.csv` and `config.toml` byte for byte, `summary.json`
/// but for its timings.
fn assert_same_as_local(dir: &Path) {
    let names = |d: &Path| -> Vec<PathBuf> { snapshot(&d.join("series")).into_keys().collect() };
    assert_eq!(names(dir), names(local()), "the series' files differ");
    for f in FOLDERS {
        for name in ["avalanches.csv", "config.toml"] {
            assert!(
                std::fs::read(dir.join(f).join(name)).unwrap()
                    == std::fs::read(local().join(f).join(name)).unwrap(),
                "{f}/{name} differs from the local sweep's"
            );
        }
        assert_eq!(
            summary_sans_timing(&dir.join(f).join("summary.json")),
            summary_sans_timing(&local().join(f).join("summary.json")),
            "{f}/summary.json"
        );
    }
}

/// `silo analyze --no-figures` on `dir` gives the tables it gives on the local sweep.
fn assert_analysis_as_local(dir: &Path) {
    static LOCAL: OnceLock<BTreeMap<PathBuf, Vec<u8>>> = OnceLock::new();
    let tables = |d: &Path| -> BTreeMap<PathBuf, Vec<u8>> {
        ok(&["analyze", s(d), "--no-figures"]);
        snapshot(&d.join("analysis"))
            .into_iter()
            .filter(|(p, _)| p.extension().is_some_and(|e| e == "csv"))
            .map(|(p, (b, _))| (p, b))
            .collect()
    };
    let local_tables = LOCAL.get_or_init(|| {
        let (_tmp, copy) = copy_of(local());
        tables(&copy)
    });
    let here = tables(dir);
    assert!(!here.is_empty());
    assert_eq!(
        here.keys().collect::<Vec<_>>(),
        local_tables.keys().collect::<Vec<_>>()
    );
    for (p, b) in &here {
        assert!(
            *b == local_tables[p],
            "analysis/{p:?} differs from the local sweep's"
        );
    }
}

fn state_of(dir: &Path) -> Vec<TaskState> {
    silo::study::status(dir)
        .unwrap()
        .series
        .into_iter()
        .map(|s| s.state)
        .collect()
}

#[test]
fn the_job_script_has_the_array_throttle_log_and_options() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let options = SlurmOptions {
        partition: Some("short".into()),
        time: Some("0:10:00".into()),
        mem: Some("1G".into()),
        cpus_per_task: Some(2),
        account: Some("lab".into()),
        throttle: Some(3),
        extra: vec!["--qos=low".into()],
        ..Default::default()
    };
    let job = slurm::write_job(&plan(), &dir, &options, Path::new(SILO)).unwrap();
    let abs = dir.canonicalize().unwrap();
    assert_eq!((job.tasks, &job.dir), (4, &abs));
    let script = std::fs::read_to_string(abs.join("sweep.sbatch")).unwrap();
    let lines: Vec<&str> = script
        .lines()
        .filter(|l| l.starts_with("#SBATCH "))
        .collect();
    let logs = abs.join("logs");
    for want in [
        "--job-name=silo-sweep".to_string(),
        "--array=0-3%3".into(),
        format!("--output={}/task-%a.out", logs.display()),
        "--open-mode=append".into(),
        format!("--chdir={}", abs.display()),
        "--partition=short".into(),
        "--time=0:10:00".into(),
        "--mem=1G".into(),
        "--cpus-per-task=2".into(),
        "--account=lab".into(),
        "--qos=low".into(),
    ] {
        assert!(
            lines.contains(&format!("#SBATCH {want}").as_str()),
            "no `#SBATCH {want}` in:\n{script}"
        );
    }
    let exe = Path::new(SILO).canonicalize().unwrap();
    let last = script.lines().last().unwrap();
    assert_eq!(
        last,
        format!(
            "exec '{}' sweep-task '{}' --index \"$SLURM_ARRAY_TASK_ID\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"",
            exe.display(),
            abs.display()
        )
    );
    let bash = external(Command::new("bash").arg("-n").arg(abs.join("sweep.sbatch"))).unwrap();
    assert!(bash.status.success(), "the script is not valid bash");
    // The plan is written, the folders exist, nothing ran.
    let (back, _) = SweepPlan::from_toml_file(&abs.join("sweep.toml")).unwrap();
    assert_eq!(back.series().unwrap(), plan().series().unwrap());
    assert!(logs.is_dir() && abs.join("tasks").is_dir());
    assert_eq!(std::fs::read_dir(abs.join("series")).unwrap().count(), 0);

    // A later --slurm into the folder keeps the earlier options it does not set.
    let job = slurm::write_job(
        &plan(),
        &dir,
        &SlurmOptions {
            throttle: Some(1),
            time: Some("1:00:00".into()),
            ..Default::default()
        },
        Path::new(SILO),
    )
    .unwrap();
    assert_eq!(job.options.partition.as_deref(), Some("short"));
    let script = std::fs::read_to_string(abs.join("sweep.sbatch")).unwrap();
    assert!(
        script.contains("#SBATCH --array=0-3%1\n") && script.contains("#SBATCH --time=1:00:00\n")
    );

    // Another plan in the same folder is refused, as for a local sweep.
    let mut other = plan();
    other.avalanches = 3;
    let e = format!(
        "{:#}",
        slurm::write_job(&other, &dir, &options, Path::new(SILO)).unwrap_err()
    );
    assert!(
        e.contains("different sweep") && e.contains("avalanches"),
        "{e}"
    );
    // Options that would break the script are refused.
    let bad = SlurmOptions {
        partition: Some("a\n#SBATCH --x".into()),
        ..Default::default()
    };
    assert!(slurm::write_job(&plan(), &dir, &bad, Path::new(SILO)).is_err());
}

#[test]
fn the_cli_writes_the_job_from_the_grid_slurm_table_and_flags_and_runs_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = write_grid(tmp.path());
    let dir = tmp.path().join("sweep");
    let out = sweep_grid(&grid, &dir, &["--slurm", "--time", "5:00", "--mem", "500M"]);
    assert!(
        out.contains("sweep.sbatch") && out.contains("sbatch "),
        "{out}"
    );
    let script = std::fs::read_to_string(dir.join("sweep.sbatch")).unwrap();
    for want in [
        "--job-name=silo-test",
        "--array=0-3%2",
        "--time=5:00",
        "--mem=500M",
    ] {
        assert!(
            script.contains(&format!("#SBATCH {want}\n")),
            "{want}:\n{script}"
        );
    }
    assert!(!script.contains("--partition"), "{script}");
    assert_eq!(std::fs::read_dir(dir.join("series")).unwrap().count(), 0);
    // The plan written is the grid's (without its [slurm] table).
    let (back, _) = SweepPlan::from_toml_file(&dir.join("sweep.toml")).unwrap();
    assert_eq!(back, plan());
    // A bad [slurm] key is named.
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, format!("{GRID}partiton = \"x\"\n")).unwrap();
    let o = silo(&[
        "sweep",
        "--grid",
        s(&bad),
        "--out",
        s(&tmp.path().join("b")),
        "--slurm",
    ]);
    assert!(
        !o.status.success() && text(&o).contains("partiton"),
        "{}",
        text(&o)
    );
}

#[test]
fn submit_without_sbatch_says_to_install_slurm_or_drop_submit() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = write_grid(tmp.path());
    let dir = tmp.path().join("sweep");
    let empty = tmp.path().join("bin");
    std::fs::create_dir(&empty).unwrap();
    let o = output_within(
        Command::new(SILO)
            .args(["sweep", "--grid", s(&grid), "--out", s(&dir), "--submit"])
            .env("PATH", &empty),
        WAIT,
        "silo sweep --submit without sbatch",
    );
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("sbatch not found")
            && t.contains("install SLURM")
            && t.contains("drop --submit"),
        "{t}"
    );
    assert!(
        dir.join("sweep.sbatch").is_file(),
        "the job is written all the same"
    );
}

#[test]
fn sweep_tasks_run_by_hand_equal_the_local_sweep_and_are_idempotent() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = write_grid(tmp.path());
    let dir = tmp.path().join("sweep");
    sweep_grid(&grid, &dir, &["--slurm"]);
    // Any order, any threads: the results are the local sweep's.
    for (i, threads) in [(3, "1"), (0, "2"), (2, "1"), (1, "1")] {
        let out = ok(&[
            "sweep-task",
            s(&dir),
            "--index",
            &i.to_string(),
            "--threads",
            threads,
        ]);
        assert!(
            out.contains(&format!("task {i} ")) && out.contains("finished"),
            "{out}"
        );
    }
    assert_same_as_local(&dir);
    assert!(state_of(&dir)
        .iter()
        .all(|s| matches!(s, TaskState::Done { .. })));
    let status = ok(&["sweep", "status", s(&dir)]);
    assert!(
        status.contains("4 series: 4 done, 0 running, 0 failed, 0 to do"),
        "{status}"
    );
    assert_analysis_as_local(&dir);

    // Again: skipped, nothing touched.
    let before = snapshot(&dir.join("series"));
    let out = ok(&["sweep-task", s(&dir), "--index", "1"]);
    assert!(out.contains("already finished: skipped"), "{out}");
    assert_eq!(snapshot(&dir.join("series")), before);

    let o = silo(&["sweep-task", s(&dir), "--index", "4"]);
    assert!(
        !o.status.success() && text(&o).contains("out of range"),
        "{}",
        text(&o)
    );
}

/// Run `silo sweep-task DIR --index i` in the background (output to its log,
/// as under SLURM), and return it once it has recorded that it runs, stopped
/// (SIGSTOP) so that it is caught part way.
fn start_stopped_task(dir: &Path, i: usize) -> std::process::Child {
    let log = std::fs::File::create(dir.join(format!("logs/task-{i}.out"))).unwrap();
    let mut child = Command::new(SILO)
        .args(["sweep-task", s(dir), "--index", &i.to_string()])
        .stdout(Stdio::from(log))
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let state = dir.join(format!("tasks/task-{i}.state"));
    let t0 = Instant::now();
    while !std::fs::read_to_string(&state).is_ok_and(|s| s.contains("running")) {
        let why = match child.try_wait().unwrap() {
            Some(status) => Some(format!("ended ({status})")),
            None if t0.elapsed() > Duration::from_secs(30) => {
                Some("did not start within 30 s".into())
            }
            None => None,
        };
        if let Some(why) = why {
            let _ = child.kill();
            let _ = child.wait();
            panic!("task {i} {why} before it was seen running");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let stop = external(Command::new("kill").args(["-STOP", &child.id().to_string()])).unwrap();
    assert!(stop.status.success());
    child
}

#[test]
fn status_tells_done_running_failed_and_to_do_and_a_killed_task_is_redone() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = write_grid(tmp.path());
    let dir = tmp.path().join("sweep");
    sweep_grid(&grid, &dir, &["--slurm"]);
    let st = ok(&["sweep", "status", s(&dir)]);
    assert!(
        st.contains("4 series: 0 done, 0 running, 0 failed, 4 to do"),
        "{st}"
    );

    ok(&["sweep-task", s(&dir), "--index", "0"]);
    // Task 1 caught running, then killed part way (as by scancel or a time limit).
    let mut running = start_stopped_task(&dir, 1);
    let states = state_of(&dir);
    assert!(matches!(states[0], TaskState::Done { .. }), "{states:?}");
    assert!(matches!(states[1], TaskState::Running { .. }), "{states:?}");
    assert!(matches!(states[2], TaskState::ToDo { .. }), "{states:?}");
    let st = ok(&["sweep", "status", s(&dir)]);
    assert!(
        st.contains("4 series: 1 done, 1 running, 0 failed, 2 to do"),
        "{st}"
    );
    running.kill().unwrap();
    wait_within(&mut running, WAIT, "the killed task 1");
    assert!(
        dir.join("series/D2.5_G1.partial").is_dir(),
        "killed part way"
    );
    // Task 3 fails: its folder holds a file that is not a series'.
    std::fs::create_dir_all(dir.join("series/D2.75_G1")).unwrap();
    std::fs::write(dir.join("series/D2.75_G1/notes.txt"), "mine").unwrap();
    let o = silo(&["sweep-task", s(&dir), "--index", "3"]);
    assert!(!o.status.success(), "{}", text(&o));

    let states = state_of(&dir);
    match &states[1] {
        TaskState::Failed { why, log, .. } => {
            assert!(why.contains("interrupted"), "{why}");
            assert_eq!(
                log.as_deref(),
                Some(
                    dir.canonicalize()
                        .unwrap()
                        .join("logs/task-1.out")
                        .as_path()
                )
            );
        }
        s => panic!("task 1: {s:?}"),
    }
    match &states[3] {
        TaskState::Failed { why, .. } => assert!(why.contains("other files"), "{why}"),
        s => panic!("task 3: {s:?}"),
    }
    assert!(matches!(
        states[2],
        TaskState::ToDo {
            queued: None,
            partial: None,
            held: false
        }
    ));
    let st = ok(&["sweep", "status", s(&dir)]);
    assert!(
        st.contains("4 series: 1 done, 0 running, 2 failed, 1 to do"),
        "{st}"
    );
    assert!(
        st.contains("logs/task-1.out") && st.contains("--slurm --submit"),
        "{st}"
    );

    // The next attempts redo the interrupted one from scratch and finish the rest.
    std::fs::remove_dir_all(dir.join("series/D2.75_G1")).unwrap();
    for i in [1, 2, 3] {
        ok(&["sweep-task", s(&dir), "--index", &i.to_string()]);
    }
    assert!(!dir.join("series/D2.5_G1.partial").exists());
    assert_same_as_local(&dir);
    let st = ok(&["sweep", "status", s(&dir)]);
    assert!(st.contains("4 done, 0 running, 0 failed, 0 to do"), "{st}");

    // A local sweep's folder reads too.
    assert!(silo::study::status(local()).unwrap().all_done());
}

// ---------------------------------------------------------------- real SLURM

/// Whether a SLURM cluster answers; with `SILO_SLURM=1` it must.
fn cluster() -> bool {
    let required = std::env::var("SILO_SLURM").is_ok_and(|v| v == "1");
    let sbatch = external(Command::new("sbatch").arg("--version"));
    let sinfo = external(Command::new("sinfo").args(["-h", "-o", "%a"]));
    let why = match (&sbatch, &sinfo) {
        (Err(_), _) => "sbatch is not installed".to_string(),
        (_, Ok(o)) if o.status.success() && String::from_utf8_lossy(&o.stdout).contains("up") => {
            return true
        }
        (_, Ok(o)) => format!(
            "sinfo finds no cluster: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        (_, Err(e)) => format!("cannot run sinfo: {e}"),
    };
    if required {
        panic!("SILO_SLURM=1 but {why}");
    }
    eprintln!(
        "note: real-SLURM test skipped: {why} (scripts/slurm-cluster.sh up, export SLURM_CONF as it says; SILO_SLURM=1 makes this a failure)"
    );
    false
}

/// One real-SLURM test at a time: they share the cluster's CPUs.
fn cluster_lock() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

fn job_id(stdout: &str) -> String {
    stdout
        .lines()
        .find_map(|l| l.strip_prefix("job id: "))
        .unwrap_or_else(|| panic!("no job id printed: {stdout}"))
        .trim()
        .to_string()
}

/// Wait until SLURM no longer lists `job` as pending or running.
fn wait_for(job: &str, limit: Duration) {
    let t0 = Instant::now();
    loop {
        let o = external(Command::new("squeue").args(["-h", "-j", job, "-o", "%i %T"])).unwrap();
        if o.status.success() && o.stdout.iter().all(|b| b.is_ascii_whitespace()) {
            return;
        }
        if t0.elapsed() > limit {
            let _ = external(Command::new("scancel").arg(job));
            panic!(
                "job {job} still there after {limit:?}: {}",
                String::from_utf8_lossy(&o.stdout)
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// On a real cluster (else `None`: the test is skipped): the cluster to
/// this test alone, the local sweep made, and in a fresh folder a grid file
/// and the sweep folder to submit it into.
fn cluster_sweep() -> Option<(
    std::sync::MutexGuard<'static, ()>,
    tempfile::TempDir,
    PathBuf,
    PathBuf,
)> {
    if !cluster() {
        return None;
    }
    let one = cluster_lock();
    local();
    let tmp = tempfile::tempdir().unwrap();
    let grid = write_grid(tmp.path());
    let dir = tmp.path().join("sweep");
    Some((one, tmp, grid, dir))
}

/// `silo sweep --grid GRID --out DIR ARGS...`, which must succeed: its stdout.
fn sweep_grid(grid: &Path, dir: &Path, args: &[&str]) -> String {
    let mut all = vec!["sweep", "--grid", s(grid), "--out", s(dir)];
    all.extend(args);
    ok(&all)
}

/// `silo sweep --grid DIR/sweep.toml --out DIR --submit`: its stdout.
fn resubmit(dir: &Path) -> String {
    sweep_grid(&dir.join("sweep.toml"), dir, &["--submit"])
}

fn logs(dir: &Path) -> Vec<String> {
    (0..4)
        .map(|i| {
            std::fs::read_to_string(dir.join(format!("logs/task-{i}.out"))).unwrap_or_default()
        })
        .collect()
}

#[test]
fn slurm_array_submitted_and_waited_for_is_all_done_and_equals_the_local_sweep() {
    let Some((_one, _tmp, grid, dir)) = cluster_sweep() else {
        return;
    };
    let t0 = Instant::now();
    let out = sweep_grid(&grid, &dir, &["--submit"]);
    let job = job_id(&out);
    wait_for(&job, Duration::from_secs(180));
    eprintln!(
        "slurm: job {job} (4 tasks, 2 at once) submitted and finished in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    let st = ok(&["sweep", "status", s(&dir)]);
    assert!(
        st.contains("4 series: 4 done, 0 running, 0 failed, 0 to do"),
        "{st}\nlogs: {:?}",
        logs(&dir)
    );
    for (i, l) in logs(&dir).iter().enumerate() {
        assert!(
            l.contains(&format!("job {job}_{i} on")) && l.contains("finished"),
            "task {i}: {l}"
        );
    }
    assert_same_as_local(&dir);
    assert_analysis_as_local(&dir);
    // Submitting again has nothing to do.
    let out = resubmit(&dir);
    assert!(out.contains("nothing to submit"), "{out}");
}

#[test]
fn slurm_array_cancelled_part_way_and_resubmitted_redoes_only_the_unfinished() {
    let Some((_one, _tmp, grid, dir)) = cluster_sweep() else {
        return;
    };
    // One task at a time, cancelled once the first is done and the second runs.
    let out = sweep_grid(&grid, &dir, &["--submit", "--throttle", "1"]);
    let first = job_id(&out);
    let t0 = Instant::now();
    loop {
        let st = silo::study::status(&dir).unwrap();
        let (done, running, _, _) = st.counts();
        if done >= 1 && running >= 1 {
            break;
        }
        assert!(done < 4, "the array finished before it could be cancelled");
        assert!(t0.elapsed() < Duration::from_secs(120), "{}", st.table());
        std::thread::sleep(Duration::from_millis(20));
    }
    let c = external(Command::new("scancel").arg(&first)).unwrap();
    assert!(c.status.success());
    wait_for(&first, Duration::from_secs(60));
    let st = silo::study::status(&dir).unwrap();
    let (done, running, failed, todo) = st.counts();
    eprintln!(
        "slurm: job {first} cancelled after {:.1} s:\n{}",
        t0.elapsed().as_secs_f64(),
        st.table()
    );
    assert!(
        done < 4 && running == 0 && failed + todo == 4 - done,
        "{}",
        st.table()
    );
    assert!(
        failed >= 1,
        "the running task was not seen interrupted:\n{}",
        st.table()
    );
    for r in &st.series {
        if let TaskState::Failed { why, log, .. } = &r.state {
            assert!(why.contains("interrupted"), "{why}");
            assert!(log.as_ref().is_some_and(|l| l.is_file()), "{:?}", r);
        }
    }

    // Resubmit: only the unfinished are submitted, and they finish.
    let out = resubmit(&dir);
    let second = job_id(&out);
    assert!(out.contains(&format!("{} of 4 tasks", 4 - done)), "{out}");
    wait_for(&second, Duration::from_secs(180));
    let st = ok(&["sweep", "status", s(&dir)]);
    assert!(st.contains("4 done, 0 running, 0 failed, 0 to do"), "{st}");
    eprintln!(
        "slurm: job {second} resubmitted and finished; total {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert_same_as_local(&dir);
    assert_analysis_as_local(&dir);
    // No series was computed twice to completion; the interrupted ones were started twice.
    for (i, l) in logs(&dir).iter().enumerate() {
        assert_eq!(l.matches(": finished ").count(), 1, "task {i}: {l}");
        let attempts = l.matches(": started at").count();
        let (in_first, in_second) = (
            l.contains(&format!("job {first}_{i} on")),
            l.contains(&format!("job {second}_{i} on")),
        );
        match attempts {
            1 => assert!(in_first != in_second, "task {i}: {l}"),
            2 => assert!(in_first && in_second, "task {i}: {l}"),
            _ => panic!("task {i} ran {attempts} times: {l}"),
        }
    }
}
