//! One task of the job array (`silo sweep-task DIR --index I`): the
//! series of that index run under a lock, with a state file telling
//! `silo sweep status` where its last attempt stands.

use super::{LOGS_DIR, TASKS_DIR};
use crate::study::lock;
use crate::study::plan::PARTIAL_SUFFIX;
use crate::study::{run_series_at, write_atomic, Outcome, SweepPlan, PLAN_FILE, SUMMARY_FILE};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

/// Where the last attempt of a task stands, as its state file spells it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Attempt {
    /// Started and not ended (or killed before it could say so).
    Running,
    /// Its series is finished.
    Done,
    /// It ended with an error (the record's `error`).
    Failed,
}

/// The last attempt of a task, as written to `tasks/task-<i>.state`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskRecord {
    /// `running`, `done` or `failed`.
    pub state: Attempt,
    /// The series' folder.
    pub series: String,
    pub host: String,
    pub pid: u32,
    /// `<array job id>_<task id>` under SLURM.
    pub job: Option<String>,
    /// Unix seconds.
    pub started: u64,
    pub ended: Option<u64>,
    /// Why it failed.
    pub error: Option<String>,
}

pub(crate) fn unix_now() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

pub(crate) fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .ok()
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

fn state_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(TASKS_DIR).join(format!("task-{index}.state"))
}

/// The log of task `index` under SLURM.
pub fn log_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(LOGS_DIR).join(format!("task-{index}.out"))
}

fn write_record(dir: &Path, index: usize, r: &TaskRecord) -> Result<()> {
    let text = toml::to_string(r).expect("a record always serialises");
    write_atomic(&state_path(dir, index), text.as_bytes())?;
    // A failure is also noted in the series' own folder, which travels with
    // its checkpoints (into git, to another machine) while `tasks/` stays.
    let note = failure_note(dir, &r.series);
    match (&r.state, &r.error) {
        (Attempt::Failed, Some(why)) if note.parent().is_some_and(Path::is_dir) => {
            write_atomic(&note, format!("{why}\n").as_bytes())
        }
        _ => remove_if_there(&note),
    }
}

/// The note of the last failure of the series `folder`, in its unfinished
/// folder: the error, as `silo sweep status` gives it.
pub(crate) fn failure_note(dir: &Path, folder: &str) -> PathBuf {
    dir.join(format!("{folder}{PARTIAL_SUFFIX}"))
        .join(FAILURE_NOTE)
}

/// The file name of [`failure_note`].
const FAILURE_NOTE: &str = "failure.txt";

fn remove_if_there(note: &Path) -> Result<()> {
    match std::fs::remove_file(note) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("cannot remove {}", note.display()))
        }
        _ => Ok(()),
    }
}

pub(crate) fn read_record(dir: &Path, index: usize) -> Option<TaskRecord> {
    let text = std::fs::read_to_string(state_path(dir, index)).ok()?;
    toml::from_str(&text).ok()
}

/// A local sweep's attempt at series `index` (`folder`), begun at unix
/// time `started`, failed with `error`: recorded as a task's failure is, so
/// that `silo sweep status` says it failed, and why, instead of taking its
/// `.partial` folder for an interrupted run that a rerun would continue.
pub(crate) fn record_local_failure(
    dir: &Path,
    index: usize,
    folder: &str,
    started: u64,
    error: &str,
) -> Result<()> {
    let tasks = dir.join(TASKS_DIR);
    std::fs::create_dir_all(&tasks)
        .with_context(|| format!("cannot create {}", tasks.display()))?;
    let record = TaskRecord {
        state: Attempt::Failed,
        series: folder.to_string(),
        host: hostname(),
        pid: std::process::id(),
        job: None,
        started,
        ended: Some(unix_now()),
        error: Some(error.to_string()),
    };
    write_record(dir, index, &record)
}

/// A local sweep's new attempt at series `index` (`folder`) supersedes the
/// record of the last one (a failure, or a task's), whatever becomes of it.
pub(crate) fn clear_record(dir: &Path, index: usize, folder: &str) -> Result<()> {
    remove_if_there(&state_path(dir, index))?;
    remove_if_there(&failure_note(dir, folder))
}

/// What one task did.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskOutcome {
    /// Ran its series to the end now.
    Ran,
    /// Its series was already finished.
    Skipped,
    /// Another attempt of the same task holds its lock (running now): nothing done.
    Busy,
}

/// The SLURM job of this process: `<array job id>_<task id>` in an array.
fn slurm_job() -> Option<String> {
    match (
        std::env::var("SLURM_ARRAY_JOB_ID"),
        std::env::var("SLURM_ARRAY_TASK_ID"),
    ) {
        (Ok(j), Ok(t)) => Some(format!("{j}_{t}")),
        _ => std::env::var("SLURM_JOB_ID").ok(),
    }
}

/// Take the lock of task `index` (held until the returned file is dropped).
/// `None` when another attempt, or a local sweep, holds it. `who` names the
/// attempt in the log.
fn lock_task(dir: &Path, folder: &str, who: &str) -> Result<Option<lock::SeriesLock>> {
    let lock = lock::take(dir, folder, &format!("silo sweep-task: {who}"))?;
    if lock.is_none() {
        println!(
            "silo sweep-task: {who}: another attempt of this task is running (its lock {} is held): nothing to do",
            lock::lock_path(dir, folder).display()
        );
    }
    Ok(lock)
}

/// Run task `index` of the sweep in `dir` (the `silo sweep-task` of the job
/// script): the `index`-th series of `DIR/sweep.toml`, on `threads` threads,
/// with a lock so that two attempts never run it at once, and a state file
/// for `silo sweep status`. Writes one line per step to stdout (the log).
pub fn run_task(dir: &Path, index: usize, threads: usize) -> Result<TaskOutcome> {
    let dir = &dir
        .canonicalize()
        .with_context(|| format!("sweep folder {} not found", dir.display()))?;
    let (plan, _) = SweepPlan::from_toml_file(&dir.join(PLAN_FILE))?;
    let specs = plan.series()?;
    let Some(spec) = specs.get(index) else {
        bail!(
            "task index {index} is out of range: {} has {} series (0 to {})",
            dir.join(PLAN_FILE).display(),
            specs.len(),
            specs.len().saturating_sub(1)
        );
    };
    let tasks = dir.join(TASKS_DIR);
    std::fs::create_dir_all(&tasks)
        .with_context(|| format!("cannot create {}", tasks.display()))?;
    let job = slurm_job();
    let host = hostname();
    let who = format!(
        "task {index} ({}){} on {host}, pid {}",
        spec.folder,
        job.as_ref().map_or(String::new(), |j| format!(", job {j}")),
        std::process::id()
    );
    let Some(_lock) = lock_task(dir, &spec.folder, &who)? else {
        return Ok(TaskOutcome::Busy);
    };
    // A finished series is only checked (its config against the plan's):
    // its record, which tells where it ran, is left as it is.
    if dir.join(&spec.folder).join(SUMMARY_FILE).is_file() {
        if let Ok(Outcome::Skipped) = run_series_at(&plan, dir, index, threads) {
            println!("silo sweep-task: {who}: already finished: skipped");
            return Ok(TaskOutcome::Skipped);
        }
    }
    let record = TaskRecord {
        state: Attempt::Running,
        series: spec.folder.clone(),
        host,
        pid: std::process::id(),
        job,
        started: unix_now(),
        ended: None,
        error: None,
    };
    run_recorded(&plan, dir, index, threads, record, &who)
}

/// Run the series of task `index` with its state file: `record` (running)
/// first, then done or failed with the error.
fn run_recorded(
    plan: &SweepPlan,
    dir: &Path,
    index: usize,
    threads: usize,
    mut record: TaskRecord,
    who: &str,
) -> Result<TaskOutcome> {
    let started = Instant::now();
    println!(
        "silo sweep-task: {who}: started at unix time {}",
        record.started
    );
    write_record(dir, index, &record)?;
    let result = run_series_at(plan, dir, index, threads);
    record.ended = Some(unix_now());
    match result {
        Ok(outcome) => {
            record.state = Attempt::Done;
            write_record(dir, index, &record)?;
            Ok(match outcome {
                Outcome::Skipped => {
                    println!("silo sweep-task: {who}: already finished: skipped");
                    TaskOutcome::Skipped
                }
                _ => {
                    println!(
                        "silo sweep-task: {who}: finished {} in {:.1} s",
                        record.series,
                        started.elapsed().as_secs_f64()
                    );
                    TaskOutcome::Ran
                }
            })
        }
        Err(e) => {
            record.state = Attempt::Failed;
            record.error = Some(format!("{e:#}"));
            write_record(dir, index, &record)?;
            println!("silo sweep-task: {who}: FAILED: {e:#}");
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_state_file_keeps_its_spelling_on_disk() {
        let text = "state = \"failed\"\nseries = \"series/D3_G1\"\nhost = \"n1\"\npid = 7\n\
                    job = \"12_0\"\nstarted = 100\nended = 160\nerror = \"boom\"\n";
        let r: TaskRecord = toml::from_str(text).unwrap();
        assert_eq!(r.state, Attempt::Failed);
        assert_eq!(toml::to_string(&r).unwrap(), text);
        for (a, word) in [
            (Attempt::Running, "running"),
            (Attempt::Done, "done"),
            (Attempt::Failed, "failed"),
        ] {
            let r = TaskRecord {
                state: a,
                ..r.clone()
            };
            let text = toml::to_string(&r).unwrap();
            assert!(text.starts_with(&format!("state = \"{word}\"\n")), "{text}");
        }
    }
}
