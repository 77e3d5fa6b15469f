//! `silo sweep status DIR`: where every series of a sweep stands (done,
//! running, failed with the log to read, to do), for a SLURM sweep or a
//! local one.

use super::plan::{SweepPlan, PARTIAL_SUFFIX, PLAN_FILE};
use super::slurm::{
    hostname, lock_path, log_path, queued_tasks, read_record, squeue_state, unix_now, Attempt,
    TaskRecord, SBATCH_FILE,
};
use super::SUMMARY_FILE;
use anyhow::{Context, Result};
use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};

/// Where a series of a sweep stands.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskState {
    /// Its folder holds `summary.json`.
    Done {
        job: Option<String>,
        host: Option<String>,
    },
    /// An attempt is running now.
    Running {
        job: Option<String>,
        host: String,
        since: u64,
    },
    /// The last attempt failed or was interrupted (cancelled, out of time or
    /// memory, node lost); `log` is the file to read.
    Failed {
        why: String,
        job: Option<String>,
        log: Option<PathBuf>,
    },
    /// Not run yet (or a local sweep's unfinished `.partial` folder is there);
    /// `queued`: the job it waits in.
    ToDo {
        queued: Option<String>,
        partial: bool,
    },
}

/// One series in [`Status`].
#[derive(Clone, Debug)]
pub struct SeriesStatus {
    /// Its task index.
    pub index: usize,
    pub folder: String,
    pub outlet: f64,
    pub gravity: f64,
    pub state: TaskState,
}

/// `job J on HOST`, as much of it as is known.
fn job_on(job: &Option<String>, host: &Option<String>) -> String {
    let mut d = vec![];
    if let Some(j) = job {
        d.push(format!("job {j}"));
    }
    if let Some(h) = host {
        d.push(format!("on {h}"));
    }
    d.join(" ")
}

impl SeriesStatus {
    /// The state column of the table and its detail, at unix time `now`.
    fn state_and_detail(&self, now: u64) -> (&'static str, String) {
        match &self.state {
            TaskState::Done { job, host } => ("done", job_on(job, host)),
            TaskState::Running { job, host, since } => (
                "running",
                format!(
                    "{} for {} s",
                    job_on(job, &Some(host.clone())),
                    now.saturating_sub(*since)
                ),
            ),
            TaskState::Failed { why, log, .. } => (
                "FAILED",
                match log {
                    Some(l) => format!("{why}; read {}", l.display()),
                    None => why.clone(),
                },
            ),
            TaskState::ToDo { queued, partial } => (
                "to do",
                match (queued, partial) {
                    (Some(j), _) => format!("queued in job {j}"),
                    (None, true) => format!(
                        "{}{PARTIAL_SUFFIX} is there: a local sweep is running it or was interrupted",
                        self.folder
                    ),
                    (None, false) => String::new(),
                },
            ),
        }
    }
}

/// `silo sweep status DIR`.
#[derive(Clone, Debug)]
pub struct Status {
    pub dir: PathBuf,
    pub series: Vec<SeriesStatus>,
}

impl Status {
    /// `(done, running, failed, to do)`.
    pub fn counts(&self) -> (usize, usize, usize, usize) {
        let mut c = (0, 0, 0, 0);
        for s in &self.series {
            match s.state {
                TaskState::Done { .. } => c.0 += 1,
                TaskState::Running { .. } => c.1 += 1,
                TaskState::Failed { .. } => c.2 += 1,
                TaskState::ToDo { .. } => c.3 += 1,
            }
        }
        c
    }

    /// Every series finished.
    pub fn all_done(&self) -> bool {
        self.counts().0 == self.series.len()
    }

    /// A readable table for the terminal.
    pub fn table(&self) -> String {
        let (done, running, failed, todo) = self.counts();
        let mut s = format!(
            "sweep {}: {} series: {done} done, {running} running, {failed} failed, {todo} to do\n",
            self.dir.display(),
            self.series.len()
        );
        let width = self
            .series
            .iter()
            .map(|r| r.folder.len())
            .max()
            .unwrap_or(6)
            .max(6);
        s += &format!(
            "  {:>4}  {:<width$}  {:<7}  detail\n",
            "task", "series", "state"
        );
        let now = unix_now();
        for r in &self.series {
            let (state, detail) = r.state_and_detail(now);
            let line = format!(
                "  {:>4}  {:<width$}  {:<7}  {detail}",
                r.index, r.folder, state
            );
            s += line.trim_end();
            s.push('\n');
        }
        if failed + todo > 0 && self.dir.join(SBATCH_FILE).is_file() {
            s += &format!(
                "resubmit the unfinished: silo sweep --grid {} --out {} --slurm --submit\n",
                self.dir.join(PLAN_FILE).display(),
                self.dir.display()
            );
        }
        s
    }
}

/// Whether the attempt `r` of task `index` still runs: its lock is held, or
/// (where locks do not reach across nodes) squeue says its job runs.
fn still_running(dir: &Path, index: usize, r: &TaskRecord) -> bool {
    let squeue_alive = || {
        r.job.as_deref().and_then(squeue_state).map(|s| {
            matches!(
                s.as_str(),
                "RUNNING" | "COMPLETING" | "CONFIGURING" | "SUSPENDED" | "STOPPED"
            )
        })
    };
    let lock = match File::open(lock_path(dir, index)) {
        Ok(f) => f,
        Err(_) => return squeue_alive().unwrap_or(false),
    };
    match lock.try_lock_shared() {
        Err(TryLockError::WouldBlock) => true,
        Ok(()) => squeue_alive().unwrap_or(false),
        Err(TryLockError::Error(_)) => squeue_alive().unwrap_or_else(|| {
            if r.host == hostname() {
                Path::new(&format!("/proc/{}", r.pid)).exists()
            } else {
                true
            }
        }),
    }
}

/// Where every series of the sweep in `dir` stands (a local sweep's folder
/// works too).
pub fn status(dir: &Path) -> Result<Status> {
    let dir = dir
        .canonicalize()
        .with_context(|| format!("sweep folder {} not found", dir.display()))?;
    let (plan, _) = SweepPlan::from_toml_file(&dir.join(PLAN_FILE))?;
    let queued = queued_tasks(&dir);
    let mut series = vec![];
    for (index, spec) in plan.series()?.into_iter().enumerate() {
        let state = task_state(&dir, index, &spec.folder, queued.get(&index));
        series.push(SeriesStatus {
            index,
            folder: spec.folder,
            outlet: spec.outlet,
            gravity: spec.gravity,
            state,
        });
    }
    Ok(Status { dir, series })
}

/// Where the series `index` (in `folder`) of the sweep in `dir` stands:
/// finished if it has its summary; else as its task's record says, checked
/// against its lock and squeue; `queued` in the job it waits in.
fn task_state(dir: &Path, index: usize, folder: &str, queued: Option<&String>) -> TaskState {
    let record = read_record(dir, index);
    let log = Some(log_path(dir, index)).filter(|l| l.is_file());
    let to_do = || TaskState::ToDo {
        queued: queued.cloned(),
        partial: dir.join(format!("{folder}{PARTIAL_SUFFIX}")).exists(),
    };
    if dir.join(folder).join(SUMMARY_FILE).is_file() {
        return TaskState::Done {
            job: record.as_ref().and_then(|r| r.job.clone()),
            host: record.as_ref().map(|r| r.host.clone()),
        };
    }
    match record {
        Some(r) if r.state == Attempt::Running && still_running(dir, index, &r) => {
            TaskState::Running {
                job: r.job,
                host: r.host,
                since: r.started,
            }
        }
        _ if queued.is_some() => to_do(),
        Some(r) if r.state == Attempt::Running => TaskState::Failed {
            why: format!(
                "interrupted (cancelled, over its time limit or memory, or its node failed){}, started on {}",
                r.job.as_ref().map_or(String::new(), |j| format!(" in job {j}")),
                r.host
            ),
            job: r.job,
            log,
        },
        Some(r) if r.state == Attempt::Failed => TaskState::Failed {
            why: r.error.unwrap_or_else(|| "failed".into()),
            job: r.job,
            log,
        },
        // "done" without a summary: the series was moved away since.
        _ => to_do(),
    }
}
