//! Long runs that survive anything: SIGKILL at arbitrary moments, SIGTERM,
//! a torn log line, a full disk, a checkpoint of another version, and a
//! broken integration.

mod common;

use common::{
    assert_same_avalanches, finish, finish_within, kill_run_when, output_within, run_args, silo,
    tiny_config, wait_within, WAIT,
};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn spawn<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Child {
    silo()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The uninterrupted run of the tiny series, into `dir/full`.
/// A run to be interrupted beside an uninterrupted reference of the tiny
/// configuration: the folder they share, the reference, the run's folder
/// `name`, the configuration file.
struct Beside {
    tmp: tempfile::TempDir,
    full: std::path::PathBuf,
    run: std::path::PathBuf,
    cfg: std::path::PathBuf,
}

fn beside_reference(name: &str) -> Beside {
    let tmp = tempfile::tempdir().unwrap();
    let full = reference(tmp.path());
    let (run, cfg) = (tmp.path().join(name), tmp.path().join("tiny.toml"));
    Beside {
        tmp,
        full,
        run,
        cfg,
    }
}

fn reference(dir: &Path) -> std::path::PathBuf {
    let full = dir.join("full");
    let (ok, err) = finish(&run_args(&tiny_config(dir), &full, &[]));
    assert!(ok, "{err}");
    full
}

/// `summary.json` without the fields that measure the machine, not the physics.
fn physics_of_summary(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for k in [
        "wall_seconds",
        "grain_steps_per_second",
        "core_seconds",
        "git_commit",
    ] {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

#[test]
fn killed_at_random_moments_and_resumed_gives_the_uninterrupted_results() {
    let Beside {
        tmp: _tmp,
        full,
        run,
        cfg,
    } = beside_reference("killed");
    let mut child = spawn(&run_args(&cfg, &run, &["--checkpoint-every", "0.05"]));
    // Pseudo-random delays from a fixed seed (an LCG): 100-350 ms.
    let mut seed: u64 = 2026;
    let mut delay = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        Duration::from_millis(100 + (seed >> 33) % 250)
    };
    let mut kills = 0;
    let mut killed_when_complete = false;
    let started = std::time::Instant::now();
    loop {
        std::thread::sleep(delay());
        if child.try_wait().unwrap().is_some() {
            break; // finished before this kill
        }
        if started.elapsed() > WAIT {
            child.kill().unwrap();
            wait_within(&mut child, WAIT, "the killed run");
            panic!("not finished after {kills} kills and {WAIT:?}");
        }
        child.kill().unwrap(); // SIGKILL
        wait_within(&mut child, WAIT, "the killed run");
        kills += 1;
        if run.join("summary.json").is_file() {
            // Killed after the results were complete (summary.json is written
            // last): there is nothing to resume, and `--resume` says so.
            killed_when_complete = true;
            break;
        }
        child = spawn(&[
            "run",
            "--quiet",
            "--checkpoint-every",
            "0.05",
            "--resume",
            run.to_str().unwrap(),
        ]);
    }
    if !killed_when_complete {
        assert!(wait_within(&mut child, WAIT, "the last resumed run").success());
    }
    assert!(
        kills >= 5,
        "only {kills} kills landed before the run finished"
    );
    assert_eq!(
        std::fs::read(run.join("avalanches.csv")).unwrap(),
        std::fs::read(full.join("avalanches.csv")).unwrap(),
        "avalanches.csv after {kills} kills"
    );
    assert_eq!(physics_of_summary(&run), physics_of_summary(&full));
}

#[test]
fn sigterm_checkpoints_and_says_how_to_resume() {
    let Beside {
        tmp: _tmp,
        full,
        run,
        cfg,
    } = beside_reference("terminated");
    let child = spawn(&run_args(&cfg, &run, &[]));
    std::thread::sleep(Duration::from_millis(400));
    let kill = output_within(
        Command::new("kill").args(["-TERM", &child.id().to_string()]),
        WAIT,
        "kill -TERM",
    );
    assert!(kill.status.success());
    let out = finish_within(child, WAIT, "the run after SIGTERM");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains(&format!("silo run --resume {}", run.display())),
        "{err}"
    );
    assert!(
        !run.join("summary.json").exists(),
        "an interrupted run claims nothing complete"
    );
    assert!(run.join("checkpoint/replica-000.bin").exists());
    let (ok, err) = finish(&["run", "--quiet", "--resume", run.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(
        !run.join("checkpoint").exists(),
        "a finished series drops its checkpoints"
    );
    assert_same_avalanches(&run, &full);
}

#[test]
fn a_torn_log_line_is_repaired_on_resume() {
    let Beside {
        tmp: _tmp,
        full,
        run,
        cfg,
    } = beside_reference("torn");
    // Wait (4 s at most) for some avalanches in replica 0's log, then kill.
    let log = run.join("replicas/replica-000.csv");
    let polls = std::cell::Cell::new(0);
    kill_run_when(&cfg, &run, Duration::from_millis(20), || {
        polls.set(polls.get() + 1);
        polls.get() > 200 || std::fs::read_to_string(&log).is_ok_and(|t| t.lines().count() >= 3)
    });
    let mut text = std::fs::read(&log).unwrap();
    text.extend_from_slice(b"0,99,12,false,tr"); // killed halfway through a row
    std::fs::write(&log, text).unwrap();
    let (ok, err) = finish(&["run", "--quiet", "--resume", run.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(
        err.contains("repaired its avalanche log (torn last line: true"),
        "{err}"
    );
    assert_same_avalanches(&run, &full);
    // The per-replica logs hold exactly the final records.
    let pooled = std::fs::read_to_string(run.join("avalanches.csv")).unwrap();
    let r0 = std::fs::read_to_string(&log).unwrap();
    assert!(r0.lines().skip(1).all(|l| pooled.contains(l)));
}

#[test]
fn a_full_disk_gives_a_clear_error_and_no_file_that_claims_completion() {
    let tmp = tempfile::tempdir().unwrap();
    let full = reference(tmp.path());
    // The results go to a full device: the temporary file of summary.json is /dev/full.
    std::fs::remove_file(full.join("summary.json")).unwrap();
    std::os::unix::fs::symlink("/dev/full", full.join("summary.tmp")).unwrap();
    let (ok, err) = finish(&["run", "--quiet", "--resume", full.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("cannot write")
            && err.contains("summary.json")
            && err.contains("No space left"),
        "{err}"
    );
    assert!(!full.join("summary.json").exists());
    // A checkpoint that cannot be written stops the run at once, and names it.
    let cfg = tmp.path().join("tiny.toml");
    let run = tmp.path().join("nospace");
    std::fs::create_dir_all(run.join("checkpoint")).unwrap();
    std::os::unix::fs::symlink("/dev/full", run.join("checkpoint/replica-000.tmp")).unwrap();
    let (ok, err) = finish(&run_args(&cfg, &run, &["--overwrite"]));
    assert!(!ok);
    assert!(
        err.contains("replica-000.bin") && err.contains("No space left"),
        "{err}"
    );
    assert!(!run.join("summary.json").exists() && !run.join("avalanches.csv").exists());
}

#[test]
fn a_checkpoint_of_another_version_or_configuration_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    reference(tmp.path());
    // A run killed once it has a checkpoint (a finished run removes its own).
    let full = tmp.path().join("killed");
    let cfg = tmp.path().join("tiny.toml");
    let ck = full.join("checkpoint/replica-000.bin");
    kill_run_when(&cfg, &full, Duration::from_millis(10), || ck.exists());
    let good = std::fs::read(&ck).unwrap();
    let mut other = good.clone();
    other[..4].copy_from_slice(&999u32.to_le_bytes()); // the format number leads the file
    std::fs::write(&ck, &other).unwrap();
    let (ok, err) = finish(&["run", "--quiet", "--resume", full.to_str().unwrap()]);
    assert!(
        !ok && err.contains("cannot be resumed by this version") && err.contains("format 999"),
        "{err}"
    );
    // Another configuration beside the checkpoint.
    std::fs::write(&ck, &good).unwrap();
    let cfg = std::fs::read_to_string(full.join("config.toml")).unwrap();
    std::fs::write(
        full.join("config.toml"),
        cfg.replace("mu = 0.5", "mu = 0.4"),
    )
    .unwrap();
    let (ok, err) = finish(&["run", "--quiet", "--resume", full.to_str().unwrap()]);
    assert!(!ok && err.contains("another configuration"), "{err}");
    // Nothing to resume in a finished run.
    let done = tmp.path().join("done");
    let (ok, _) = finish(&run_args(&tmp.path().join("tiny.toml"), &done, &[]));
    assert!(ok);
    let (ok, err) = finish(&["run", "--quiet", "--resume", done.to_str().unwrap()]);
    assert!(!ok && err.contains("nothing to resume"), "{err}");
}

#[test]
fn numerical_guards_name_the_step_the_grain_and_the_quantity() {
    use silo::config::Config;
    use silo::series::protocol::Replica;
    let mut cfg = Config::default();
    cfg.silo.width = 8.0;
    cfg.silo.grains = 40;
    let mut r = Replica::new(&cfg, 0, 1).unwrap();
    for _ in 0..10 {
        r.advance().unwrap();
    }
    assert!(r.check_sanity().is_ok());
    let mut bad = Replica::restore(&cfg, r.state.clone());
    bad.state.silo.world.vel[7][1] = f64::NAN;
    let e = bad.check_sanity().unwrap_err().to_string();
    assert!(
        e.contains("step 10")
            && e.contains("grain 7")
            && e.contains("v_y")
            && e.contains("not a finite"),
        "{e}"
    );
    let mut bad = Replica::restore(&cfg, r.state.clone());
    bad.state.silo.world.pos[3] = [-2.0, 5.0];
    let e = bad.check_sanity().unwrap_err().to_string();
    assert!(
        e.contains("grain 3") && e.contains("outside the side walls"),
        "{e}"
    );
    let mut bad = Replica::restore(&cfg, r.state.clone());
    let p = bad.state.silo.world.pos[0];
    bad.state.silo.world.pos[1] = [p[0] + 0.5, p[1]];
    bad.state.silo.world.rebuild_requested = true;
    bad.state
        .silo
        .world
        .refresh_neighbours(&bad.silo.params, &mut bad.silo.scratch);
    let deepest = bad.silo.deepest_overlap(&bad.state.silo).unwrap();
    assert!((deepest.depth - 0.5).abs() < 1e-12, "{deepest:?}");
    let e = bad.check_sanity().unwrap_err().to_string();
    // The depth, the limit, the softness at this gravity and the remedy.
    assert!(
        e.contains("step 10")
            && e.contains("by 0.5000 d, beyond 0.1 d")
            && e.contains("softness k_n d / (m Gamma g) = 100000")
            && e.contains("contact.kn"),
        "{e}"
    );
    let mut soft = cfg.clone();
    soft.protocol.gravity = 4.0;
    let bad = Replica::restore(&soft, bad.state.clone());
    let e = bad.check_sanity().unwrap_err().to_string();
    assert!(e.contains("= 25000"), "{e}");
    // The protocol stops on it: a NaN met at the next check is an error, not a record.
    let mut bad = Replica::restore(&cfg, r.state.clone());
    bad.state.silo.world.pos[5][0] = f64::INFINITY;
    let err = (0..2000)
        .find_map(|_| bad.advance().err())
        .expect("the guard fires");
    assert!(err.to_string().contains("numerical failure"), "{err}");
    assert!(bad.state.records.is_empty());
}
