//! Hostile input, every subcommand: nothing a user types may panic, hang,
//! abort or report a success it did not have.
//!
//! The table runs each case in an empty working folder (so that default
//! outputs such as `./runs/` or `discharge.gif` would land there), with a
//! time limit, and asserts the exit code, that no panic or backtrace is
//! printed, that the message names the key or flag involved, and that
//! nothing was written. Every file of `tests/bad_configs/` is also fed to
//! every subcommand that takes a configuration.

mod common;

use common::{
    assert_same_avalanches, bad_configs, finish_within, killed_run, run_args, tiny_config,
    wait_within, PANIC_SIGNS, TINY, WAIT,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

struct Output {
    code: Option<i32>,
    stderr: String,
    stdout: String,
}

/// Run `silo args` in `cwd`, killed (and failed) after `limit`.
fn silo_in(cwd: &Path, args: &[String], limit: Duration) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_silo"))
        .args(args)
        .current_dir(cwd)
        .env("RUST_BACKTRACE", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = finish_within(child, limit, &format!("silo {args:?}"));
    Output {
        code: o.status.code(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
    }
}

fn no_panic(what: &str, o: &Output) {
    for bad in PANIC_SIGNS {
        assert!(
            !o.stderr.contains(bad) && !o.stdout.contains(bad),
            "{what}: {bad:?} in the output\n{}",
            o.stderr
        );
    }
    assert!(o.code.is_some(), "{what}: killed by a signal\n{}", o.stderr);
}

/// Every path below `dir`, sorted.
fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut out = vec![];
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p.clone());
            }
            out.push(p);
        }
    }
    out.sort();
    out
}

/// One hostile command: its arguments (`{IN}` is the folder of inputs,
/// `{OUT}` a path in the empty working folder), the exit code and a piece
/// of the message it must give.
struct Case {
    args: &'static str,
    code: i32,
    expect: &'static str,
}

const fn case(args: &'static str, code: i32, expect: &'static str) -> Case {
    Case { args, code, expect }
}

/// Exit code of a refused value: 1; of a flag clap cannot parse: 2.
const CASES: &[Case] = &[
    // silo run: absurd but finite values, integers that do not fit, flags.
    case("run --gravity 1e40 --out {OUT}", 1, "protocol.gravity"),
    case("run --gravity 1e-9 --out {OUT}", 1, "protocol.gravity"),
    case("run --gravity -0 --out {OUT}", 1, "protocol.gravity"),
    case("run --gravity NaN --out {OUT}", 1, "protocol.gravity"),
    case("run --width 1e300 --out {OUT}", 1, "silo.width"),
    case("run --width 1 --out {OUT}", 1, "silo.width"),
    case("run --outlet 1e300 --out {OUT}", 1, "silo.outlet"),
    case("run --outlet inf --out {OUT}", 1, "silo.outlet"),
    case("run --grains 4000000000 --out {OUT}", 1, "silo.grains"),
    case("run --grains 4294967296 --out {OUT}", 2, "--grains"),
    case("run --grains -1 --out {OUT}", 2, "'-1'"),
    case("run --seed 18446744073709551615 --out {OUT}", 1, "seed"),
    case("run --seed 9223372036854775808 --out {OUT}", 1, "seed"),
    case("run --seed -1 --out {OUT}", 2, "'-1'"),
    case(
        "run --avalanches 18446744073709551615 --out {OUT}",
        1,
        "avalanches",
    ),
    case("run --avalanches 1e3 --out {OUT}", 2, "--avalanches"),
    case("run --replicas 0 --out {OUT}", 1, "replicas"),
    case(
        "run --replicas 4000000000 --avalanches 4000000000 --out {OUT}",
        1,
        "replicas",
    ),
    case("run --dt 1e-300 --out {OUT}", 1, "numerics.dt"),
    case("run --dt 1 --out {OUT}", 1, "numerics.dt"),
    case("run --dt -1e-4 --out {OUT}", 2, "unexpected argument"),
    case("run --threads 1000000 --out {OUT}", 1, "--threads"),
    case(
        "run --checkpoint-every 0 --out {OUT}",
        1,
        "--checkpoint-every",
    ),
    case(
        "run --checkpoint-every NaN --out {OUT}",
        1,
        "--checkpoint-every",
    ),
    case(
        "run --checkpoint-every inf --out {OUT}",
        1,
        "--checkpoint-every",
    ),
    case("run --stall-after 0 --out {OUT}", 1, "--stall-after"),
    case("run --stall-after -5 --out {OUT}", 2, "unexpected argument"),
    case("run --vtk-every 0 --out {OUT}", 2, "--vtk-every"),
    case(
        "run --config {IN}/missing.toml --out {OUT}",
        1,
        "missing.toml",
    ),
    case("run --config {IN} --out {OUT}", 1, "cannot read config"),
    case(
        "run --config {IN}/binary.toml --out {OUT}",
        1,
        "binary.toml",
    ),
    case("run --out {IN}/no/such/parent/run", 1, "does not exist"),
    case("run --out {IN}/a-file", 1, "not a directory"),
    case("run --out {IN}/a-file/run", 1, "a-file is not a directory"),
    case("run --gravity 1e40", 1, "protocol.gravity"),
    case("run --resume {IN}/no-such-run", 1, "not found"),
    case("run --resume {IN}/finished", 1, "nothing to resume"),
    case(
        "run --resume {IN}/finished --gravity 2",
        1,
        "takes no parameters",
    ),
    case(
        "run --resume {IN}/finished --out {OUT}",
        1,
        "takes no parameters",
    ),
    case("run --resume {IN}/bad-config-run", 1, "protocol.gravity"),
    case(
        "run --snapshots --vtk-every 1 --gravity 1e40 --out {OUT}",
        1,
        "protocol.gravity",
    ),
    case("run --no-such-flag", 2, "--no-such-flag"),
    // silo sweep: the grid, the flags, SLURM, status.
    case(
        "sweep --outlets 3 --gravities 1e40 --out {OUT}",
        1,
        "protocol.gravity",
    ),
    case(
        "sweep --outlets 3 --gravities 1,1e40 --slurm --out {OUT}",
        1,
        "protocol.gravity",
    ),
    case(
        "sweep --outlets 1e300 --gravities 1 --out {OUT}",
        1,
        "silo.outlet",
    ),
    case(
        "sweep --outlets NaN --gravities 1 --out {OUT}",
        1,
        "outlets",
    ),
    case("sweep --outlets 3,3 --gravities 1 --out {OUT}", 1, "twice"),
    case(
        "sweep --outlets , --gravities 1 --out {OUT}",
        2,
        "--outlets",
    ),
    case("sweep --outlets 3 --out {OUT}", 1, "gravities"),
    case(
        "sweep --outlets 3 --gravities 1 --avalanches 18446744073709551615 --out {OUT}",
        1,
        "avalanches",
    ),
    case(
        "sweep --outlets 3 --gravities 1 --seed 18446744073709551615 --out {OUT}",
        1,
        "seed",
    ),
    case(
        "sweep --outlets 3 --gravities 1 --jobs 1000000 --out {OUT}",
        1,
        "--jobs",
    ),
    case(
        "sweep --outlets 3 --gravities 1 --stall-after 0 --out {OUT}",
        1,
        "--stall-after",
    ),
    case(
        "sweep --outlets 3 --gravities 1 --config {IN}/missing.toml --out {OUT}",
        1,
        "missing.toml",
    ),
    case(
        "sweep --grid {IN}/missing.toml --out {OUT}",
        1,
        "missing.toml",
    ),
    case(
        "sweep --grid {IN}/grid-1e40.toml --out {OUT}",
        1,
        "protocol.gravity",
    ),
    case(
        "sweep --grid {IN}/grid-1e40.toml --slurm --out {OUT}",
        1,
        "protocol.gravity",
    ),
    case(
        "sweep --outlets 3 --gravities 1 --slurm --throttle 0 --out {OUT}",
        1,
        "throttle",
    ),
    case(
        "sweep --outlets 3 --gravities 1 --slurm --cpus-per-task 0 --out {OUT}",
        1,
        "cpus_per_task",
    ),
    case(
        "sweep --outlets 3 --gravities 1 --slurm --time '1 day' --out {OUT}",
        1,
        "time",
    ),
    case("sweep --outlets 3 --gravities 1 --vary silo.width=1e300 --out {OUT}", 1, "silo.width"),
    case("sweep --outlets 3 --gravities 1 --vary silo.wall_friction=1e300 --out {OUT}", 1, "silo.wall_friction"),
    case("sweep --outlets 3 --gravities 1 --vary no.such_key=1 --out {OUT}", 1, "no.such_key"),
    case("sweep --outlets 3 --gravities 1 --vary contact.damping=../../x --out {OUT}", 1, "contact.damping"),
    case("sweep --outlets 3 --gravities 1 --vary silo.width= --out {OUT}", 1, "silo.width"),
    case("sweep --outlets 3 --gravities 1 --variant 'silo.grains=4000000000 silo.width=30' --out {OUT}", 1, "silo.grains"),
    case("sweep --outlets 3 --gravities 1 --variant nonsense --out {OUT}", 1, "nonsense"),
    case("sweep --outlets 3 --gravities 1 --start-first replicate=2 --out {OUT}", 1, "no such variant"),
    case("sweep --outlets 3 --gravities 1 --slurm --start-first baseline --out {OUT}", 1, "--start-first"),
    case("sweep --outlets 3 --gravities 1 --slurm --hold D3_G1 --out {OUT}", 1, "--hold"),
    case("sweep --outlets 3 --gravities 1 --hold D4_G1 --out {OUT}", 1, "no such series"),
    case("sweep --outlets 3 --gravities 1 --hold D3_G1 --start-first D3 --out {OUT}", 1, "--start-first D3"),
    case("sweep --outlets 3 --gravities 1 --hold D3_G1 --start-first D3_G1 --out {OUT}", 1, "both --start-first and --hold"),
    case("sweep --outlets 3 --gravities 1 --slurm --in-plan-order --out {OUT}", 1, "--in-plan-order"),
    case("sweep --outlets 3 --gravities 1 --exclude 4:1 --out {OUT}", 1, "no point of the grid"),
    case("sweep --outlets 3 --gravities 1 --exclude 3:1 --out {OUT}", 1, "every point"),
    case("sweep --outlets 3 --gravities 1 --exclude 3 --out {OUT}", 2, "D:GAMMA"),
    case(
        "sweep --outlets 3 --gravities 1 --out {IN}/a-file",
        1,
        "not a directory",
    ),
    case(
        "sweep --outlets 3 --gravities 1 --out {IN}/finished",
        1,
        "not a sweep",
    ),
    case("sweep status {IN}/no-such-sweep", 1, "no-such-sweep"),
    case(
        "sweep status {IN}/empty --runs {IN}/no-such-runs",
        1,
        "--runs",
    ),
    case(
        "sweep-task {IN}/no-such-sweep --index 0",
        1,
        "no-such-sweep",
    ),
    // silo analyze.
    case("analyze {IN}/no-such-sweep", 1, "does not exist"),
    case("analyze {IN}/a-file", 1, "is not a directory"),
    case("analyze {IN}/empty", 1, "no usable series"),
    case("analyze {IN}/absurd-size-sweep", 1, "beyond any avalanche"),
    case(
        "analyze {IN}/empty --min-avalanches -1",
        2,
        "unexpected argument",
    ),
    // silo snapshot.
    case("snapshot --gravity 1e40 --out {OUT}", 1, "protocol.gravity"),
    case("snapshot --outlets 1e300 --out {OUT}", 1, "silo.outlet"),
    case(
        "snapshot --seed 18446744073709551615 --out {OUT}",
        1,
        "seed",
    ),
    case("snapshot --width-px 0 --out {OUT}", 1, "--width-px"),
    case(
        "snapshot --width-px 4000000000 --out {OUT}",
        1,
        "--width-px",
    ),
    case(
        "snapshot --height-px 4000000000 --out {OUT}",
        1,
        "--height-px",
    ),
    case(
        "snapshot --out {IN}/no/such/folder/fig",
        1,
        "does not exist",
    ),
    case("snapshot --out {IN}/empty", 1, "folder"),
    case(
        "snapshot --config {IN}/missing.toml --out {OUT}",
        1,
        "missing.toml",
    ),
    case("snapshot --gravity 1e40", 1, "protocol.gravity"),
    // silo movie.
    case("movie --gravities 1e40 --out {OUT}", 1, "protocol.gravity"),
    case(
        "movie --gravities 1,1e-300 --out {OUT}",
        1,
        "protocol.gravity",
    ),
    case("movie --outlet 1e300 --out {OUT}", 1, "silo.outlet"),
    case("movie --fps 0 --out {OUT}", 1, "--fps"),
    case("movie --fps NaN --out {OUT}", 1, "--fps"),
    case("movie --fps 1e300 --out {OUT}", 1, "--fps"),
    case("movie --duration 1e300 --out {OUT}", 1, "--duration"),
    case("movie --duration inf --out {OUT}", 1, "--duration"),
    case("movie --duration 0 --out {OUT}", 1, "--duration"),
    case("movie --frame-tau 1e-300 --out {OUT}", 1, "--frame-tau"),
    case("movie --frame-tau 0 --out {OUT}", 1, "--frame-tau"),
    case("movie --width-px 100000 --out {OUT}", 1, "--width-px"),
    case("movie --height-px 1 --out {OUT}", 1, "--height-px"),
    case("movie --out {IN}/no/such/folder/m.gif", 1, "does not exist"),
    case("movie --out {IN}/a-file/m.gif", 1, "a-file is not a directory"),
    case(
        "movie --mp4 {IN}/no/such/folder/m.mp4 --out {OUT}",
        1,
        "--mp4",
    ),
    case("movie --gravities 1e40", 1, "protocol.gravity"),
    // silo bench.
    case("bench --steps 0", 1, "--steps"),
    case("bench --steps 18446744073709551615", 1, "--steps"),
    case("bench --rest-steps 18446744073709551615", 1, "--rest-steps"),
    case("bench --warmup 18446744073709551615", 1, "--warmup"),
    case(
        "bench --series-avalanches 18446744073709551615",
        1,
        "--series-avalanches",
    ),
    case("bench --gravity 1e40", 1, "protocol.gravity"),
    case("bench --outlet 1e300", 1, "silo.outlet"),
    case("bench --dt 1", 1, "numerics.dt"),
    case("bench --dt 1e-300", 1, "numerics.dt"),
    case("bench --skin 5", 1, "numerics.skin"),
    case("bench --seed 18446744073709551615", 1, "seed"),
    case("bench --isa avx512", 2, "--isa"),
];

/// The inputs the cases refer to, in `dir`.
fn inputs(dir: &Path) {
    std::fs::write(dir.join("a-file"), "x").unwrap();
    std::fs::write(dir.join("binary.toml"), [0xff, 0xfe, 0x00, 0x01]).unwrap();
    std::fs::create_dir(dir.join("empty")).unwrap();
    std::fs::write(
        dir.join("grid-1e40.toml"),
        "outlets = [3]\ngravities = [1, 1e40]\n",
    )
    .unwrap();
    // A finished run (a summary beside its config).
    let fin = dir.join("finished");
    std::fs::create_dir(&fin).unwrap();
    std::fs::write(fin.join("config.toml"), TINY).unwrap();
    std::fs::write(fin.join("summary.json"), "{}").unwrap();
    // An unfinished run whose config.toml was edited to a bad value.
    let bad = dir.join("bad-config-run");
    std::fs::create_dir(&bad).unwrap();
    std::fs::write(bad.join("config.toml"), "[protocol]\ngravity = 1e40\n").unwrap();
    // A sweep whose only series claims an avalanche of 1e300 grains.
    let s = dir.join("absurd-size-sweep/series/D3_G1");
    std::fs::create_dir_all(&s).unwrap();
    std::fs::write(s.join("summary.json"), r#"{"outlet": 3, "gravity": 1}"#).unwrap();
    std::fs::write(
        s.join("avalanches.csv"),
        "size,transient\n10,false\n1e300,false\n",
    )
    .unwrap();
}

fn expand(args: &str, input: &Path, out: &Path) -> Vec<String> {
    // Split on spaces, keeping '...' together.
    let mut words = vec![];
    let mut quoted = false;
    let mut w = String::new();
    for c in args.chars() {
        match c {
            '\'' => quoted = !quoted,
            ' ' if !quoted => words.push(std::mem::take(&mut w)),
            c => w.push(c),
        }
    }
    words.push(w);
    words
        .into_iter()
        .map(|w| {
            w.replace("{IN}", input.to_str().unwrap())
                .replace("{OUT}", out.to_str().unwrap())
        })
        .collect()
}

/// Run one refused command in an empty working folder and check all of it.
fn refused(what: &str, args: &[String], code: i32, expect: &str, input: &Path) {
    assert!(
        !expect.trim().is_empty(),
        "{what}: an empty expectation, which every message contains"
    );
    let before = listing(input);
    let work = tempfile::tempdir().unwrap();
    let o = silo_in(work.path(), args, Duration::from_secs(60));
    no_panic(what, &o);
    assert_eq!(o.code, Some(code), "{what}: exit code\n{}", o.stderr);
    assert!(
        o.stderr.contains(expect),
        "{what}: expected {expect:?} in\n{}",
        o.stderr
    );
    assert!(
        o.stderr.lines().any(|l| l.starts_with("error")),
        "{what}: no error line\n{}",
        o.stderr
    );
    // No cause printed twice, as a missing config's OS error once was.
    for l in o.stderr.lines().filter(|l| l.starts_with("error")) {
        let parts: Vec<&str> = l.split(": ").collect();
        assert!(
            parts.windows(2).all(|w| w[0] != w[1]),
            "{what}: a cause is printed twice in\n{l}"
        );
    }
    assert!(
        listing(work.path()).is_empty(),
        "{what}: wrote {:?}",
        listing(work.path())
    );
    assert_eq!(listing(input), before, "{what}: changed its inputs");
}

#[test]
fn every_hostile_command_is_refused_cleanly_and_writes_nothing() {
    let input = tempfile::tempdir().unwrap();
    inputs(input.path());
    // Every case runs; the failures are reported together.
    let failures: Vec<String> = CASES
        .iter()
        .filter_map(|c| {
            let args = expand(c.args, input.path(), Path::new("out"));
            std::panic::catch_unwind(|| refused(c.args, &args, c.code, c.expect, input.path()))
                .err()
                .map(|e| {
                    e.downcast_ref::<String>()
                        .cloned()
                        .unwrap_or_else(|| c.args.to_string())
                })
        })
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        CASES.len(),
        failures.join("\n----\n")
    );
    assert!(CASES.len() >= 100, "{} cases", CASES.len());
}

/// Every rejected configuration of `tests/bad_configs/`, through every
/// subcommand that reads a configuration.
#[test]
fn every_rejected_configuration_is_refused_by_every_subcommand() {
    let input = tempfile::tempdir().unwrap();
    for bad in bad_configs() {
        let (f, text) = (&bad.path, &bad.text);
        let p = f.to_str().unwrap().to_string();
        let commands: [&[&str]; 4] = [
            &["run", "--quiet", "--config", &p, "--out", "out"],
            &[
                "sweep",
                "--outlets",
                "2.5",
                "--gravities",
                "1",
                "--config",
                &p,
                "--out",
                "out",
            ],
            &[
                "snapshot",
                "--outlets",
                "2.5",
                "--config",
                &p,
                "--out",
                "out",
            ],
            &[
                "movie",
                "--gravities",
                "1",
                "--outlet",
                "2.5",
                "--config",
                &p,
                "--out",
                "o.gif",
            ],
        ];
        for cmd in commands {
            // The sweep replaces the outlet, gravity, seed and avalanches of
            // its base, the pictures the outlet, gravity and seed: a bad
            // value of those is the flags' to refuse (the table does).
            let sets = |k: &str| {
                text.lines()
                    .any(|l| l.trim_start().starts_with(&format!("{k} =")))
            };
            let replaced: &[&str] = match cmd[0] {
                "run" => &[],
                "sweep" => &["outlet", "gravity", "seed", "avalanches"],
                _ => &["outlet", "gravity", "seed"],
            };
            if replaced.iter().any(|k| sets(k)) {
                continue;
            }
            let args: Vec<String> = cmd.iter().map(|s| s.to_string()).collect();
            let what = format!("{} {}", cmd[0], f.display());
            // Combinations of values may be refused by another key first
            // (replicas against the sweep's avalanches, ...): the file says
            // so in a `# expect for SUBCOMMAND:` line.
            refused(&what, &args, 1, bad.expect(cmd[0]), input.path());
        }
    }
}

fn run_ok<S: AsRef<str>>(cwd: &Path, args: &[S]) -> Output {
    let args: Vec<String> = args.iter().map(|s| s.as_ref().to_string()).collect();
    let o = silo_in(cwd, &args, Duration::from_secs(300));
    no_panic(&format!("{args:?}"), &o);
    o
}

/// The uninterrupted run of [`TINY`] into `dir/name`: `(config, folder)`.
fn tiny_reference(dir: &Path, name: &str) -> (PathBuf, PathBuf) {
    let (cfg, out) = (tiny_config(dir), dir.join(name));
    let o = run_ok(dir, &run_args(&cfg, &out, &[]));
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    (cfg, out)
}

#[test]
fn a_damaged_checkpoint_is_refused_as_damaged_and_older_formats_resume_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    // The uninterrupted reference.
    let (_, full) = tiny_reference(tmp.path(), "full");
    let (run, ck) = killed_run(tmp.path());
    let good = std::fs::read(&ck).unwrap();
    assert_eq!(
        u32::from_le_bytes(good[..4].try_into().unwrap()),
        silo::series::checkpoint::FORMAT
    );
    // One flipped bit anywhere (the header, the config, the state, the
    // checksum) is refused as damaged, naming the file.
    for at in [
        0,
        1,
        5,
        20,
        good.len() / 3,
        good.len() / 2,
        good.len() - 9,
        good.len() - 1,
    ] {
        for bit in [0, 7] {
            let mut bad = good.clone();
            bad[at] ^= 1 << bit;
            std::fs::write(&ck, &bad).unwrap();
            let o = run_ok(
                tmp.path(),
                &["run", "--quiet", "--resume", run.to_str().unwrap()],
            );
            assert_eq!(o.code, Some(1), "byte {at} bit {bit}: {}", o.stderr);
            assert!(
                o.stderr.contains("is damaged") && o.stderr.contains(ck.to_str().unwrap()),
                "byte {at} bit {bit}: {}",
                o.stderr
            );
            assert!(!run.join("summary.json").exists());
        }
    }
    // A truncated one too.
    std::fs::write(&ck, &good[..good.len() / 2]).unwrap();
    let o = run_ok(
        tmp.path(),
        &["run", "--quiet", "--resume", run.to_str().unwrap()],
    );
    assert!(
        o.code == Some(1) && o.stderr.contains("is damaged"),
        "{}",
        o.stderr
    );
    // Format 3: the same layout without the checksum (what silo wrote
    // before checksums) is resumed, with a warning, to the same results.
    // Format 2 lacks the opening loads (`Option<BottomLoads>`, between the
    // settled top and the end's `total_passages`): both are taken after the
    // opening, so the loads are `Some` (1 + 16 bytes) before `settled_top`
    // (1 + 8) and `total_passages` (8).
    let checks = |b: &[u8], format: u32| {
        let mut old = b[..b.len() - 8].to_vec();
        old[..4].copy_from_slice(&format.to_le_bytes());
        if format == 2 {
            let n = old.len();
            assert_eq!(
                (old[n - 17], old[n - 34]),
                (1, 1),
                "Some(settled_top), Some(loads)"
            );
            old.drain(n - 34..n - 17);
        }
        old
    };
    for format in [3u32, 2] {
        let (run, ck) = killed_run(&tmp.path().join(format!("f{format}")));
        for k in 0..2 {
            let f = run.join(format!("checkpoint/replica-{k:03}.bin"));
            if f.exists() {
                std::fs::write(&f, checks(&std::fs::read(&f).unwrap(), format)).unwrap();
            }
        }
        let _ = &ck;
        let o = run_ok(
            tmp.path(),
            &["run", "--quiet", "--resume", run.to_str().unwrap()],
        );
        assert_eq!(o.code, Some(0), "format {format}: {}", o.stderr);
        assert!(
            o.stderr
                .contains(&format!("predates checksums (format {format})"))
                && o.stderr.contains("cannot be verified"),
            "{}",
            o.stderr
        );
        assert_eq!(
            std::fs::read(run.join("avalanches.csv")).unwrap(),
            std::fs::read(full.join("avalanches.csv")).unwrap(),
            "format {format}"
        );
    }
    // Format 1: a run interrupted by silo 0.2.0 (tests/fixtures/format1-run,
    // the same tiny series, its config.toml without the keys added since)
    // resumes to the bytes of an uninterrupted run of this version.
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/format1-run");
    let old = tmp.path().join("format1-run");
    for sub in ["", "checkpoint", "replicas"] {
        std::fs::create_dir_all(old.join(sub)).unwrap();
        for e in std::fs::read_dir(fixture.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                std::fs::copy(&p, old.join(sub).join(p.file_name().unwrap())).unwrap();
            }
        }
    }
    let o = run_ok(
        tmp.path(),
        &["run", "--quiet", "--resume", old.to_str().unwrap()],
    );
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(
        o.stderr.contains("predates checksums (format 1)"),
        "{}",
        o.stderr
    );
    assert_eq!(
        std::fs::read(old.join("avalanches.csv")).unwrap(),
        std::fs::read(full.join("avalanches.csv")).unwrap(),
        "a format-1 checkpoint continues bit for bit"
    );
}

#[test]
fn a_checkpoint_is_compared_by_value_so_an_added_default_key_does_not_block_it() {
    use silo::config::Config;
    let tmp = tempfile::tempdir().unwrap();
    let (run, _) = killed_run(tmp.path());
    // The config as an older silo wrote it: without a key added since
    // (it takes its default), keys in another order and format.
    let cfg = Config::from_file(&run.join("config.toml")).unwrap();
    let text = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(!text.contains("avalanche_max_tau"));
    let mut reordered: Vec<&str> = text.lines().collect();
    reordered.retain(|l| !l.starts_with("energy_every"));
    std::fs::write(run.join("config.toml"), reordered.join("\n") + "\n").unwrap();
    assert_eq!(Config::from_file(&run.join("config.toml")).unwrap(), cfg);
    let o = run_ok(
        tmp.path(),
        &["run", "--quiet", "--resume", run.to_str().unwrap()],
    );
    assert_eq!(o.code, Some(0), "{}", o.stderr);
}

#[test]
fn an_interrupted_overwrite_never_leaves_old_results_beside_the_new_config() {
    let tmp = tempfile::tempdir().unwrap();
    let (cfg, out) = tiny_reference(tmp.path(), "r");
    let old_config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    // Overwrite with another seed, and kill it as soon as its config is there.
    let mut child = Command::new(env!("CARGO_BIN_EXE_silo"))
        .args(["run", "--quiet", "--overwrite", "--seed", "99", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        let now = std::fs::read_to_string(out.join("config.toml")).unwrap_or_default();
        if !now.is_empty() && now != old_config {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the overwriting run ended ({status}) before it could be killed once its config.toml was written");
        }
        if started.elapsed() > WAIT {
            child.kill().unwrap();
            wait_within(&mut child, WAIT, "the killed overwriting run");
            panic!("the overwriting run wrote no new config.toml within {WAIT:?}, killed");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap();
    wait_within(&mut child, WAIT, "the killed overwriting run");
    for f in ["summary.json", "avalanches.csv"] {
        assert!(!out.join(f).exists(), "old {f} beside the new config.toml");
    }
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    // The analysis sees no finished series there.
    let o = run_ok(tmp.path(), &["analyze", tmp.path().to_str().unwrap()]);
    assert_eq!(o.code, Some(1), "{}", o.stderr);
}

#[test]
fn a_run_that_makes_no_progress_stops_with_its_checkpoint_and_resumes_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let (cfg, full) = tiny_reference(tmp.path(), "full");
    let run = tmp.path().join("stalled");
    let o = run_ok(
        tmp.path(),
        &run_args(&cfg, &run, &["--stall-after", "0.000001"]),
    );
    assert_eq!(o.code, Some(1), "{}", o.stderr);
    assert!(
        o.stderr.contains("no progress") && o.stderr.contains("silo run --resume"),
        "{}",
        o.stderr
    );
    assert!(run.join("checkpoint/replica-000.bin").is_file());
    assert!(!run.join("summary.json").exists());
    let o = run_ok(
        tmp.path(),
        &["run", "--quiet", "--resume", run.to_str().unwrap()],
    );
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert_same_avalanches(&run, &full);
}

#[test]
fn an_avalanche_that_never_clogs_stops_at_its_limit_in_simulated_time() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("wide.toml");
    std::fs::write(
        &cfg,
        "avalanches = 2\n[silo]\nwidth = 12.0\ngrains = 60\noutlet = 5.5\n[protocol]\nclog_window = 3000\navalanche_max_tau = 5.0\n",
    )
    .unwrap();
    let out = tmp.path().join("r");
    let o = run_ok(tmp.path(), &run_args(&cfg, &out, &[]));
    assert_eq!(o.code, Some(1), "{}", o.stderr);
    assert!(
        o.stderr.contains("protocol.avalanche_max_tau") && o.stderr.contains("has not clogged"),
        "{}",
        o.stderr
    );
    assert!(!out.join("summary.json").exists());
}

/// A run whose avalanche goes on and on says so early, on stderr, with or
/// without a progress bar: once the avalanche has let ten times the silo's
/// grains through, long before `protocol.avalanche_max_tau` stops it.
#[test]
fn an_avalanche_that_recycles_the_silo_ten_times_is_warned_of_before_its_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("wide.toml");
    std::fs::write(
        &cfg,
        "avalanches = 2\n[silo]\nwidth = 12.0\ngrains = 60\noutlet = 5.5\n[protocol]\nclog_window = 3000\navalanche_max_tau = 100.0\n",
    )
    .unwrap();
    let out = tmp.path().join("r");
    let o = run_ok(tmp.path(), &run_args(&cfg, &out, &[]));
    assert_eq!(o.code, Some(1), "{}", o.stderr);
    let warning = o
        .stderr
        .lines()
        .position(|l| {
            l.starts_with("warning: replica 0: the avalanche that started at")
                && l.contains("without clogging, 10 times the silo's 60")
                && l.contains("it may never clog")
                && l.contains("protocol.avalanche_max_tau = 1.000e2 tau")
        })
        .unwrap_or_else(|| panic!("no warning of the long avalanche:\n{}", o.stderr));
    let limit = o
        .stderr
        .lines()
        .position(|l| l.contains("has not clogged after protocol.avalanche_max_tau"))
        .unwrap_or_else(|| panic!("{}", o.stderr));
    assert!(warning < limit, "{}", o.stderr);
    assert_eq!(
        o.stderr.matches("may never clog").count(),
        1,
        "once per replica: {}",
        o.stderr
    );
    // A series that clogs as it should is not warned of.
    let (cfg, full) = (tiny_config(tmp.path()), tmp.path().join("tiny"));
    let o = run_ok(tmp.path(), &run_args(&cfg, &full, &[]));
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(!o.stderr.contains("may never clog"), "{}", o.stderr);
}

#[test]
fn the_analysis_of_an_absurd_but_exact_size_ends() {
    let tmp = tempfile::tempdir().unwrap();
    let s = tmp.path().join("series/D3_G1");
    std::fs::create_dir_all(&s).unwrap();
    std::fs::write(s.join("summary.json"), r#"{"outlet": 3, "gravity": 1}"#).unwrap();
    let mut csv = "size,transient\n".to_string();
    for k in 0..30 {
        csv += &format!("{},false\n", 10 + k);
    }
    csv += "9007199254740992,false\n";
    std::fs::write(s.join("avalanches.csv"), csv).unwrap();
    let o = run_ok(tmp.path(), &["analyze", tmp.path().to_str().unwrap()]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(tmp.path().join("analysis/report.html").is_file());
}

mod fuzz {
    use proptest::prelude::*;
    use proptest::test_runner::TestRunner;
    use silo::config::Config;
    use silo::series::protocol::{Event, ProtocolError, Replica};
    use std::cell::RefCell;
    use std::collections::BTreeMap;

    /// A TOML value of any type, weighted towards the troublesome ones;
    /// `names` are the strings some key accepts (any key may be given any).
    fn value(names: Vec<String>) -> impl Strategy<Value = String> {
        prop_oneof![
            prop::num::f64::ANY.prop_map(|v| {
                if v.is_nan() {
                    "nan".into()
                } else if v.is_infinite() {
                    if v > 0.0 {
                        "inf".into()
                    } else {
                        "-inf".into()
                    }
                } else {
                    format!("{v:e}")
                }
            }),
            (-1e3f64..1e3).prop_map(|v| format!("{v:e}")),
            (0.0f64..1.0).prop_map(|v| format!("{v:e}")),
            any::<i64>().prop_map(|v| v.to_string()),
            (0i64..1000).prop_map(|v| v.to_string()),
            prop_oneof![
                Just("true".to_string()),
                Just("false".to_string()),
                Just("[]".to_string()),
                Just("\"x\"".to_string()),
                Just("\"\"".to_string()),
            ],
            prop::sample::select(names).prop_map(|n| format!("\"{n}\"")),
        ]
    }

    /// `key = "?"` in its section.
    fn one_line(sec: &str, key: &str, value: &str) -> String {
        if sec.is_empty() {
            format!("{key} = {value}\n")
        } else {
            format!("[{sec}]\n{key} = {value}\n")
        }
    }

    /// The names a string-valued key accepts, as its refusal of a name it
    /// does not accept lists them (serde: "unknown variant `?`, expected
    /// one of `a`, `b`, `c`" or "expected `a` or `b`"); empty for a key
    /// that takes no name. So every value of every enumeration is drawn,
    /// values added later included.
    fn names_of(sec: &str, key: &str) -> Vec<String> {
        let Err(e) = Config::from_toml(&one_line(sec, key, "\"?\"")) else {
            return vec![];
        };
        let e = e.to_string();
        let Some((_, expected)) = e.split_once("unknown variant `?`, expected ") else {
            return vec![];
        };
        expected
            .split('`')
            .skip(1)
            .step_by(2)
            .filter(|n| {
                !n.is_empty()
                    && n.bytes()
                        .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
            })
            .map(String::from)
            .collect()
    }

    /// The keys the fuzz draws: those of `Config::every_key()`, as
    /// `(section, key)` (`src/config.rs` pins that it lists every key the
    /// parser knows, so that no key escapes the fuzz).
    fn every_key() -> Vec<(String, String)> {
        let mut out = vec![];
        for (k, v) in Config::every_key().as_table().expect("a table") {
            match v.as_table() {
                Some(t) => out.extend(t.keys().map(|key| (k.clone(), key.clone()))),
                None => out.push((String::new(), k.clone())),
            }
        }
        out
    }

    /// Every key whose value is a name has its names drawn: they are read
    /// from its refusal of another name, and its default is among them.
    #[test]
    fn every_named_value_of_the_configuration_is_fuzzed() {
        let every = Config::every_key();
        let mut named = 0;
        for (sec, key) in every_key() {
            let v = if sec.is_empty() {
                &every[&key]
            } else {
                &every[&sec][&key]
            };
            let Some(default) = v.as_str() else { continue };
            let names = names_of(&sec, &key);
            assert!(
                names.iter().any(|n| n == default) && names.len() >= 2,
                "{sec}.{key}: names {names:?} read from its refusal, default {default:?}"
            );
            named += 1;
        }
        assert!(named >= 8, "{named} named keys");
    }

    /// A value near a key's default (what `every_key` lists): a number
    /// scaled by up to a factor 1e4 either way, an integer too; a name
    /// among the key's own.
    fn near(default: Option<toml::Value>, names: Vec<String>) -> Option<BoxedStrategy<String>> {
        if !names.is_empty() {
            return Some(
                prop::sample::select(names)
                    .prop_map(|n| format!("\"{n}\""))
                    .boxed(),
            );
        }
        match default? {
            toml::Value::Float(v) => Some(
                (-4.0f64..4.0)
                    .prop_map(move |e| format!("{:e}", v * 10f64.powf(e)))
                    .boxed(),
            ),
            toml::Value::Integer(v) => Some(
                (-4.0f64..4.0)
                    .prop_map(move |e| format!("{}", (v as f64 * 10f64.powf(e)).round() as i64))
                    .boxed(),
            ),
            _ => None,
        }
    }

    /// Configuration texts of 1 to `entries` keys, each given any value or,
    /// half the time, one near its default (most of those accepted, so that
    /// many configurations get as far as a run). `base` lines come after
    /// the drawn ones; a drawn key replaces the base's line of that key.
    fn config_text(
        base: &'static [(&'static str, &'static str, &'static str)],
        entries: usize,
    ) -> impl Strategy<Value = String> {
        let keys = every_key();
        let every = Config::every_key();
        let names: Vec<Vec<String>> = keys.iter().map(|(s, k)| names_of(s, k)).collect();
        let mut all: Vec<String> = names.iter().flatten().cloned().collect();
        all.sort();
        all.dedup();
        let strategies: Vec<BoxedStrategy<String>> = keys
            .iter()
            .zip(names)
            .map(|((sec, key), names)| {
                let default = if sec.is_empty() {
                    every.get(key)
                } else {
                    every.get(sec).and_then(|t| t.get(key))
                };
                match near(default.cloned(), names) {
                    Some(near) => prop_oneof![value(all.clone()), near].boxed(),
                    None => value(all.clone()).boxed(),
                }
            })
            .collect();
        let entry =
            (0..keys.len()).prop_flat_map(move |k| strategies[k].clone().prop_map(move |v| (k, v)));
        prop::collection::vec(entry, 1..=entries).prop_map(move |kv| {
            let mut sections: BTreeMap<&str, Vec<(&str, String)>> = BTreeMap::new();
            let drawn = kv
                .into_iter()
                .map(|(k, v)| (keys[k].0.as_str(), keys[k].1.as_str(), v));
            let base = base.iter().map(|&(sec, key, v)| (sec, key, v.to_string()));
            for (sec, key, v) in drawn.chain(base) {
                let lines = sections.entry(sec).or_default();
                if !lines.iter().any(|(k, _)| *k == key) {
                    lines.push((key, v));
                }
            }
            // The top level ("") sorts first, before any section header.
            let mut text = String::new();
            for (sec, lines) in sections {
                if !sec.is_empty() {
                    text += &format!("[{sec}]\n");
                }
                for (key, v) in lines {
                    text += &format!("{key} = {v}\n");
                }
            }
            text
        })
    }

    /// A silo that clogs within a few hundred thousand steps: 30 grains in
    /// a silo 6 wide, a quiet window of 2000 steps.
    const TINY_SILO: &[(&str, &str, &str)] = &[
        ("silo", "width", "6.0"),
        ("silo", "grains", "30"),
        ("silo", "outlet", "2.5"),
        ("protocol", "clog_window", "2000"),
    ];

    /// Limits the fuzz found validation accepting that no run could get
    /// past (or of the same kind): each is refused, naming its key; limits
    /// that outlast the quiet window are accepted, and the run clogs.
    #[test]
    fn a_limit_shorter_than_the_quiet_window_is_refused_and_one_that_outlasts_it_clogs() {
        const SMALL: &str = "[silo]\nwidth = 8.0\ngrains = 60\n[protocol]\nclog_window = 3000\n";
        let refused = [
            // A settling limit below one step.
            (
                "[protocol]\nsettle_max_tau = 4.2771868038302884e-228\n".to_string(),
                "protocol.settle_max_tau",
            ),
            // Limits shorter than the quiet window (0.3 tau) that ends a
            // settling or an avalanche.
            (
                format!("{SMALL}settle_max_tau = 0.2\n"),
                "protocol.settle_max_tau",
            ),
            (
                format!("{SMALL}avalanche_max_tau = 0.2\n"),
                "protocol.avalanche_max_tau",
            ),
        ];
        for (text, key) in &refused {
            let e = Config::from_toml(text)
                .unwrap()
                .validate()
                .expect_err(text)
                .to_string();
            assert!(
                e.contains(key) && e.contains("shorter than the quiet window"),
                "{text}-> {e}"
            );
        }
        let text = format!("{SMALL}settle_max_tau = 40.0\navalanche_max_tau = 40.0\n");
        let cfg = Config::from_toml(&text).unwrap();
        cfg.validate().unwrap();
        let mut r = Replica::new(&cfg.resolved(), 0, 1).unwrap();
        // The limits stop the run before this many steps (dt = 1e-4).
        for _ in 0..1_000_000 {
            if let Some(Event::Avalanche(_)) = r.advance().unwrap() {
                return;
            }
        }
        panic!("no clog in 100 tau:\n{text}");
    }

    /// The steps a fuzzed run may take to its first clog: the tiny silo
    /// clogs after 250 000 at its defaults (a fill, a settling, an
    /// avalanche: about 0.3 s), and the fuzz moves most of that by less
    /// than a factor 2.
    const STEP_BUDGET: u64 = 500_000;

    /// How the fuzzed configurations fared, counted so that a fuzz that
    /// stops running them (every case refused, or too large) fails.
    #[derive(Debug, Default)]
    struct Tally {
        /// Refused by the parser or by validation.
        refused: u32,
        /// Accepted, too large to run here.
        large: u32,
        /// Accepted and run: one step.
        stepped: u32,
        /// Accepted and run: to the first clog.
        clogged: u32,
        /// Accepted and run: still settling or flowing after [`STEP_BUDGET`] steps.
        unfinished: u32,
        /// Accepted and run: stopped by a limit the configuration sets
        /// itself, or by a failure where validation warned.
        stopped: u32,
    }

    /// Cases of a fuzz, failures saved beside this file as the `proptest!`
    /// macro saves them.
    fn runner(cases: u32) -> TestRunner {
        TestRunner::new(ProptestConfig {
            cases,
            source_file: Some(file!()),
            ..ProptestConfig::default()
        })
    }

    /// Parsing and validation never panic; whatever is accepted writes a
    /// `config.toml` that reads back to itself and validates. The accepted
    /// configuration, resolved, and whether validation warned.
    fn accepted(text: &str, t: &mut Tally) -> Result<Option<(Config, bool)>, TestCaseError> {
        let Ok(cfg) = Config::from_toml(text) else {
            t.refused += 1;
            return Ok(None);
        };
        let Ok(warnings) = cfg.validate() else {
            t.refused += 1;
            return Ok(None);
        };
        let resolved = cfg.resolved();
        let written = resolved.to_toml();
        prop_assert_eq!(Config::from_toml(&written).unwrap(), resolved.clone());
        prop_assert!(
            resolved.validate().is_ok(),
            "the resolved configuration is refused:\n{}",
            written
        );
        Ok(Some((resolved, !warnings.is_empty())))
    }

    /// Whether one replica of `cfg` is cheap enough to build here.
    fn small(cfg: &Config) -> bool {
        let m = cfg.memory_estimate();
        cfg.silo.grains <= 5000 && m.fixed_grains <= 100_000 && m.total() <= 1 << 28
    }

    /// Replica 0 of an accepted configuration (`text`); a refusal is a
    /// validation bug.
    fn replica(cfg: &Config, text: &str) -> Result<Replica, TestCaseError> {
        Replica::new(cfg, 0, 1).map_err(|e| {
            TestCaseError::fail(format!(
                "validation accepts it but the replica cannot be built: {e}\n{text}"
            ))
        })
    }

    /// Runs an accepted configuration to its first clog, at most
    /// [`STEP_BUDGET`] steps, and counts how it ended. A failure is a
    /// validation bug unless the configuration's own limit
    /// (`protocol.settle_max_tau`, `protocol.avalanche_max_tau`) stopped
    /// it or validation warned.
    fn run_to_first_clog(
        cfg: &Config,
        warned: bool,
        text: &str,
        t: &mut Tally,
    ) -> Result<(), TestCaseError> {
        let mut r = replica(cfg, text)?;
        for _ in 0..STEP_BUDGET {
            let e = match r.advance() {
                Ok(Some(Event::Avalanche(_))) => {
                    t.clogged += 1;
                    return Ok(());
                }
                Ok(_) => continue,
                Err(e) => e,
            };
            let own_limit = match e {
                ProtocolError::NotSettled { .. } => cfg.protocol.settle_max_tau.is_some(),
                ProtocolError::NoClog { .. } => cfg.protocol.avalanche_max_tau.is_some(),
                _ => false,
            };
            if own_limit || warned {
                t.stopped += 1;
                return Ok(());
            }
            return Err(TestCaseError::fail(format!(
                "validation accepts it without a warning but the run fails at t = {:.3} tau: {e}\n{text}",
                r.time()
            )));
        }
        t.unfinished += 1;
        Ok(())
    }

    /// Any configuration: parsing and validation never panic, and whatever
    /// is accepted writes its `config.toml` and, if small enough to try,
    /// builds its replica and runs a step without error.
    #[test]
    fn validation_never_panics_and_what_it_accepts_runs_a_step() {
        let tally = RefCell::new(Tally::default());
        runner(1000)
            .run(&config_text(&[], 7), |text| {
                let t = &mut tally.borrow_mut();
                let Some((cfg, _)) = accepted(&text, t)? else {
                    return Ok(());
                };
                if !small(&cfg) {
                    t.large += 1;
                    return Ok(());
                }
                replica(&cfg, &text)?.advance().map_err(|e| {
                    TestCaseError::fail(format!(
                        "validation accepts it but its first step fails: {e}\n{text}"
                    ))
                })?;
                t.stepped += 1;
                Ok(())
            })
            .unwrap();
        // About 120 of the 1000 get this far.
        let t = tally.into_inner();
        assert!(t.stepped >= 50, "too few configurations ran a step: {t:?}");
    }

    /// Configurations of a tiny silo, one to three keys drawn over it:
    /// whatever validation accepts runs to its first clog, or without error
    /// to [`STEP_BUDGET`] steps (see [`run_to_first_clog`]).
    #[test]
    fn what_validation_accepts_in_a_tiny_silo_runs_to_its_first_clog() {
        let tally = RefCell::new(Tally::default());
        runner(250)
            .run(&config_text(TINY_SILO, 3), |text| {
                let t = &mut tally.borrow_mut();
                let Some((cfg, warned)) = accepted(&text, t)? else {
                    return Ok(());
                };
                if !small(&cfg) || cfg.silo.grains > 200 {
                    t.large += 1;
                    return Ok(());
                }
                run_to_first_clog(&cfg, warned, &text, t)
            })
            .unwrap();
        // About 45 of the 250 clog, 10 more are accepted.
        let t = tally.into_inner();
        assert!(
            t.clogged >= 20,
            "too few configurations ran to their first clog: {t:?}"
        );
    }
}

/// Regression: Ctrl-C killed `silo analyze` on the spot, with no word of
/// what it had written. Now it stops between two steps of the analysis,
/// exits 130 and says so.
#[test]
fn ctrl_c_stops_the_analysis_between_its_steps_and_says_what_it_left() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (_tmp, dir) = common::copy_of(&root.join("runs/sensitivity-screening"));
    // A checkout's own analysis, if any (git holds none), is not the point.
    let _ = std::fs::remove_dir_all(dir.join("analysis"));
    // Forty more variants: an analysis of seconds, long enough to interrupt.
    let variant = dir.join("series/contact.damping=reduced_mass");
    for k in 0..40 {
        // A copy in a temporary folder beside this one, moved into place.
        let (_copied, copy) = common::copy_of(&variant);
        let to = dir.join(format!("series/silo.wall_friction=0.{}", k + 40));
        std::fs::rename(copy, to).unwrap();
    }
    let args = ["analyze".to_string(), dir.display().to_string()];
    let started = Instant::now();
    let whole = silo_in(&dir, &args, WAIT);
    let whole_s = started.elapsed();
    assert_eq!(whole.code, Some(0), "{}", whole.stderr);
    assert!(
        whole_s > Duration::from_millis(500),
        "{whole_s:?}: too short to interrupt"
    );

    let child = Command::new(env!("CARGO_BIN_EXE_silo"))
        .args(&args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(whole_s.mul_f64(0.3));
    let sent = Instant::now();
    let kill = common::output_within(
        Command::new("kill").args(["-INT", &child.id().to_string()]),
        WAIT,
        "kill -INT",
    );
    assert!(kill.status.success());
    let o = finish_within(child, WAIT, "the analysis after SIGINT");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted: the analysis folder holds part of this analysis")
            || err.contains("interrupted: nothing written"),
        "{err}"
    );
    assert!(err.contains("run `silo analyze"), "{err}");
    assert!(
        sent.elapsed() < whole_s.mul_f64(0.7),
        "stopped {:?} after the signal, the whole analysis takes {whole_s:?}",
        sent.elapsed()
    );
    assert!(
        !String::from_utf8_lossy(&o.stdout).contains("report:"),
        "it claims a report"
    );
}
