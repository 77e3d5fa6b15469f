//! Helpers shared by the integration tests that run the `silo` binary
//! (each test file uses some of them).
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

/// A series of a few seconds: two replicas of a small silo.
pub const TINY: &str = "avalanches = 14\nreplicas = 2\n[silo]\nwidth = 8.0\ngrains = 60\noutlet = 2.5\n[protocol]\nclog_window = 3000\n";

/// The small silo of the library-level tests: 8 wide, `grains` grains over
/// an outlet of `outlet`, a clog window of 3000 steps (the physics of a clog
/// needs no 630 grains).
pub fn small_silo(outlet: f64, grains: u32) -> silo::config::Config {
    let mut c = silo::config::Config::default();
    c.silo.width = 8.0;
    c.silo.outlet = outlet;
    c.silo.grains = grains;
    c.protocol.clog_window = 3000;
    c
}

/// What a panic, an abort or a backtrace prints: never in silo's output.
pub const PANIC_SIGNS: [&str; 5] = [
    "panicked",
    "stack backtrace",
    "RUST_BACKTRACE",
    "internal error",
    "memory allocation",
];

/// A sweep of four tiny series (about a second each): D = 2.5, 2.75 x
/// Gamma = 0.5, 1, two avalanches each, seed 11.
pub fn tiny_plan() -> silo::study::SweepPlan {
    let mut base = silo::config::Config::default();
    base.silo.width = 8.0;
    base.silo.grains = 60;
    base.protocol.clog_window = 3000;
    silo::study::SweepPlan {
        outlets: vec![2.5, 2.75],
        gravities: vec![0.5, 1.0],
        avalanches: 2,
        seed: 11,
        base,
        ..silo::study::SweepPlan::default()
    }
}

/// The `silo` binary under test.
pub fn silo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_silo"))
}

/// The longest a test waits for a `silo` command, or for a file a running
/// one writes, before it fails: every run of the tests takes seconds.
pub const WAIT: Duration = Duration::from_secs(300);

/// Waits for `child` to exit, at most `limit`: past it the child is killed
/// and the test fails, naming `what`.
pub fn wait_within(child: &mut Child, limit: Duration, what: &str) -> ExitStatus {
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} hung: still running after {limit:?}, killed");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The output of a started `child` (its piped stdout and stderr read as it
/// writes them, so a full pipe cannot block it), waiting at most `limit`:
/// past it the child is killed and the test fails, naming `what`.
pub fn finish_within(mut child: Child, limit: Duration, what: &str) -> Output {
    fn drain<R: Read + Send + 'static>(pipe: Option<R>) -> std::thread::JoinHandle<Vec<u8>> {
        std::thread::spawn(move || {
            let mut bytes = vec![];
            if let Some(mut p) = pipe {
                let _ = p.read_to_end(&mut bytes);
            }
            bytes
        })
    }
    let (stdout, stderr) = (drain(child.stdout.take()), drain(child.stderr.take()));
    let status = wait_within(&mut child, limit, what);
    Output {
        status,
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    }
}

/// `cmd` run to its end with its output captured (stdin closed), at most
/// `limit`: past it the command is killed and the test fails, naming
/// `what`. `Err` if it cannot be started (not installed).
pub fn try_output_within(
    cmd: &mut Command,
    limit: Duration,
    what: &str,
) -> std::io::Result<Output> {
    let child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    Ok(finish_within(child, limit, what))
}

/// [`try_output_within`] of a command that must start.
pub fn output_within(cmd: &mut Command, limit: Duration, what: &str) -> Output {
    try_output_within(cmd, limit, what).unwrap_or_else(|e| panic!("{what}: cannot start: {e}"))
}

/// Asks `until` every `poll` until it holds, at most `limit`: past it the
/// test fails, saying what it waited for (`what`).
pub fn poll_until(limit: Duration, poll: Duration, what: &str, mut until: impl FnMut() -> bool) {
    let started = Instant::now();
    while !until() {
        assert!(
            started.elapsed() <= limit,
            "waited {limit:?} for {what} in vain"
        );
        std::thread::sleep(poll);
    }
}

/// `silo args` to the end (at most [`WAIT`]): whether it succeeded, and its stderr.
pub fn finish<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> (bool, String) {
    let what = format!(
        "silo {:?}",
        args.iter()
            .map(|a| a.as_ref().to_owned())
            .collect::<Vec<_>>()
    );
    let out = output_within(silo().args(args), WAIT, &what);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// [`TINY`] written to `dir/tiny.toml`.
pub fn tiny_config(dir: &Path) -> PathBuf {
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    cfg
}

/// `run --quiet --config CFG --out OUT`, then `extra`.
pub fn run_args(cfg: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = ["run", "--quiet", "--config", s(cfg), "--out", s(out)]
        .iter()
        .map(|a| a.to_string())
        .collect();
    args.extend(extra.iter().map(|a| a.to_string()));
    args
}

/// A path as the `&str` a command line takes.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Start `silo run` of `cfg` into `out` and kill it once `until()` holds
/// (asked every `poll`). The test fails, the run killed, if the run ends
/// before (there is nothing left to kill part way) or if `until()` does
/// not hold within [`WAIT`].
pub fn kill_run_when(cfg: &Path, out: &Path, poll: Duration, until: impl Fn() -> bool) {
    let mut child = silo()
        .args(run_args(cfg, out, &[]))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !until() {
        if let Some(status) = child.try_wait().unwrap() {
            // It may have held just before the end.
            assert!(
                until(),
                "silo run of {} ended ({status}) before it could be killed part way",
                cfg.display()
            );
            return;
        }
        if started.elapsed() > WAIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "silo run of {} into {}: what it was to be killed at did not happen within {WAIT:?}, killed",
                cfg.display(),
                out.display()
            );
        }
        std::thread::sleep(poll);
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

/// A run of [`TINY`] in `dir/killed`, killed once it has a checkpoint:
/// `(folder, checkpoint path)`.
pub fn killed_run(dir: &Path) -> (PathBuf, PathBuf) {
    std::fs::create_dir_all(dir).unwrap();
    let cfg = tiny_config(dir);
    let run = dir.join("killed");
    let ck = run.join("checkpoint/replica-000.bin");
    kill_run_when(&cfg, &run, Duration::from_millis(5), || ck.exists());
    (run, ck)
}

/// `run/avalanches.csv` is byte for byte that of the uninterrupted `full`.
pub fn assert_same_avalanches(run: &Path, full: &Path) {
    assert_eq!(
        std::fs::read(run.join("avalanches.csv")).unwrap(),
        std::fs::read(full.join("avalanches.csv")).unwrap()
    );
}

/// One file of `tests/bad_configs/`: a rejected configuration and the
/// message its refusal must contain.
pub struct BadConfig {
    pub path: PathBuf,
    pub text: String,
    /// The first line's `# expect: MSG`: what `silo run` says, and every
    /// subcommand unless the file names its own.
    pub expect: String,
    /// `# expect for SUBCOMMAND: MSG` lines: where another subcommand's
    /// refusal names another key first (the sweep's avalanches against the
    /// replicas, ...).
    pub expect_for: BTreeMap<String, String>,
}

impl BadConfig {
    /// The message `subcommand`'s refusal must contain (never empty).
    pub fn expect(&self, subcommand: &str) -> &str {
        self.expect_for
            .get(subcommand)
            .unwrap_or(&self.expect)
            .as_str()
    }
}

/// Every file of `tests/bad_configs/` in name order, with its text and
/// the messages it expects (`# expect: ...` on its first line, perhaps
/// `# expect for SUBCOMMAND: ...` lines after it). An empty expectation
/// (which any message contains) fails.
pub fn bad_configs() -> Vec<BadConfig> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_configs");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|f| {
            let text = std::fs::read_to_string(&f).unwrap();
            let expect = text
                .lines()
                .next()
                .unwrap_or("")
                .strip_prefix("# expect: ")
                .unwrap_or_else(|| panic!("{}: first line: # expect: ...", f.display()))
                .trim()
                .to_string();
            assert!(!expect.is_empty(), "{}: an empty # expect:", f.display());
            let mut expect_for = BTreeMap::new();
            for line in text.lines().skip(1) {
                let Some(rest) = line.strip_prefix("# expect for ") else {
                    continue;
                };
                let (cmd, msg) = rest.split_once(": ").unwrap_or_else(|| {
                    panic!("{}: {line:?}: # expect for SUBCOMMAND: MSG", f.display())
                });
                assert!(
                    ["sweep", "snapshot", "movie"].contains(&cmd) && !msg.trim().is_empty(),
                    "{}: {line:?}: a subcommand that reads a configuration, and a message",
                    f.display()
                );
                expect_for.insert(cmd.to_string(), msg.trim().to_string());
            }
            BadConfig {
                path: f,
                text,
                expect,
                expect_for,
            }
        })
        .collect()
}

/// Every file below `dir`: relative path -> (bytes, mtime).
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, (Vec<u8>, SystemTime)> {
    fn walk(root: &Path, p: &Path, out: &mut BTreeMap<PathBuf, (Vec<u8>, SystemTime)>) {
        for e in std::fs::read_dir(p).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let mtime = std::fs::metadata(&p).unwrap().modified().unwrap();
                out.insert(
                    p.strip_prefix(root).unwrap().into(),
                    (std::fs::read(&p).unwrap(), mtime),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// A copy of `src` in a fresh temporary folder, as `TMP/sweep`.
pub fn copy_of(src: &Path) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let dst = tmp.path().join("sweep");
    for (rel, (bytes, _)) in snapshot(src) {
        let p = dst.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
    (tmp, dst)
}

/// `summary.json` without what depends on the machine's speed.
pub fn summary_sans_timing(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let m = v.as_object_mut().unwrap();
    m.remove("wall_seconds");
    m.remove("grain_steps_per_second");
    m.remove("core_seconds");
    v
}

/// Every value of an enumeration of the configuration, with the name serde
/// gives it: read from its refusal of a name it does not know ("unknown
/// variant `?`, expected one of `a`, `b`" or "expected `a` or `b`"), so a
/// value added later is listed without a list kept by hand.
pub fn every_variant<T: serde::de::DeserializeOwned>() -> Vec<(String, T)> {
    let err = serde_json::from_str::<T>("\"?\"")
        .err()
        .expect("`?` is not a value")
        .to_string();
    let (_, expected) = err
        .split_once("unknown variant `?`, expected ")
        .unwrap_or_else(|| panic!("not an enumeration's refusal: {err}"));
    let names: Vec<String> = expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(String::from)
        .collect();
    assert!(names.len() >= 2, "{err}");
    names
        .into_iter()
        .map(|n| {
            let v = serde_json::from_str::<T>(&format!("\"{n}\"")).unwrap();
            (n, v)
        })
        .collect()
}
