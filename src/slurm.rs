//! A sweep run on a SLURM cluster as a job array: one array task per series.
//!
//! ```text
//! DIR/sweep.toml              the plan (as for a local sweep)
//! DIR/sweep.sbatch            the job array: task i runs `silo sweep-task DIR --index i`
//! DIR/slurm.toml              the #SBATCH options used (a later `--slurm` starts from them)
//! DIR/logs/task-<i>.out       the output of every attempt of task i (appended)
//! DIR/tasks/task-<i>.state    the last attempt of task i: running, done or failed, job, host
//! DIR/tasks/task-<i>.lock     held (flock) while an attempt of task i runs
//! DIR/tasks/jobs.txt          the job ids submitted by `--submit`
//! DIR/series/...              the results, exactly as a local sweep writes them
//! ```
//!
//! Task `i` runs the `i`-th series of [`SweepPlan::series`] through the
//! local sweep's own runner ([`sweep::run_series_at`]): into its `.partial`
//! folder, renamed when finished, so its results are byte for byte those of
//! a local sweep and `silo analyze DIR` reads it as one. A finished series is
//! skipped, and what an interrupted attempt left is removed and redone, so
//! the array can be resubmitted after a failure, a time limit or a cancel:
//! only the unfinished series run again. Replicas of a series are not split
//! across tasks: one task runs a whole series (on `--cpus-per-task` threads).

use crate::series;
use crate::sweep::{self, Outcome, SweepPlan, PLAN_FILE};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// The job script.
pub const SBATCH_FILE: &str = "sweep.sbatch";
/// The `#SBATCH` options of the job script.
pub const OPTIONS_FILE: &str = "slurm.toml";
/// Folder of the tasks' logs.
pub const LOGS_DIR: &str = "logs";
/// Folder of the tasks' state and lock files.
pub const TASKS_DIR: &str = "tasks";
/// The job ids submitted, one a line (inside [`TASKS_DIR`]).
pub const JOBS_FILE: &str = "jobs.txt";
/// Tasks at once when no throttle is given.
pub const DEFAULT_THROTTLE: u32 = 100;
/// Job name when none is given.
pub const DEFAULT_JOB_NAME: &str = "silo-sweep";

/// The `#SBATCH` options of a sweep's job array. Unset ones are left to the
/// cluster's defaults. In a grid file they form the `[slurm]` table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmOptions {
    /// `--job-name` [default: silo-sweep].
    pub job_name: Option<String>,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time`, the limit of each task (e.g. `2:00:00`, `1-00:00:00`).
    pub time: Option<String>,
    /// `--mem`, per task (e.g. `2G`).
    pub mem: Option<String>,
    /// `--cpus-per-task`; the task runs its series' replicas on as many threads.
    pub cpus_per_task: Option<u32>,
    /// `--account`.
    pub account: Option<String>,
    /// At most this many tasks at once (`--array=0-N%M`) [default: 100].
    pub throttle: Option<u32>,
    /// Any other `#SBATCH` options, verbatim (e.g. `--qos=long`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extra: Vec<String>,
}

impl SlurmOptions {
    /// These options, with every option set in `over` replaced by its value
    /// there (and `over`'s extra options added).
    pub fn overlaid(&self, over: &SlurmOptions) -> SlurmOptions {
        fn pick<T: Clone>(a: &Option<T>, b: &Option<T>) -> Option<T> {
            b.clone().or_else(|| a.clone())
        }
        let mut extra = self.extra.clone();
        for e in &over.extra {
            if !extra.contains(e) {
                extra.push(e.clone());
            }
        }
        SlurmOptions {
            job_name: pick(&self.job_name, &over.job_name),
            partition: pick(&self.partition, &over.partition),
            time: pick(&self.time, &over.time),
            mem: pick(&self.mem, &over.mem),
            cpus_per_task: pick(&self.cpus_per_task, &over.cpus_per_task),
            account: pick(&self.account, &over.account),
            throttle: pick(&self.throttle, &over.throttle),
            extra,
        }
    }

    /// The tasks at once.
    pub fn throttle(&self) -> u32 {
        self.throttle.unwrap_or(DEFAULT_THROTTLE)
    }

    /// Refuse what would break the job script (sbatch checks the rest).
    pub fn validate(&self) -> Result<()> {
        let texts = [
            ("job_name", &self.job_name),
            ("partition", &self.partition),
            ("time", &self.time),
            ("mem", &self.mem),
            ("account", &self.account),
        ];
        for (key, v) in texts {
            if let Some(v) = v {
                if v.trim().is_empty() || v.chars().any(|c| c.is_whitespace() || c.is_control()) {
                    bail!("invalid SLURM option {key} = {v:?}: it must be one word");
                }
            }
        }
        for e in &self.extra {
            if !e.starts_with('-') || e.chars().any(|c| c == '\n' || c == '\r') {
                bail!(
                    "invalid extra sbatch option {e:?}: one option on one line, starting with '-'"
                );
            }
        }
        if self.cpus_per_task == Some(0) {
            bail!("invalid SLURM option cpus_per_task = 0: at least 1");
        }
        if self.throttle == Some(0) {
            bail!("invalid SLURM option throttle = 0: at least 1 task at once");
        }
        Ok(())
    }

    fn from_toml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        toml::from_str(&text).with_context(|| format!("malformed {}", path.display()))
    }
}

/// The command-line flags of `silo sweep` for SLURM.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SlurmFlags {
    /// Run nothing here: write DIR/sweep.sbatch, a SLURM job array with one task per series.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm (implied): also submit the unfinished series with sbatch and print the job id.
    #[arg(long)]
    pub submit: bool,
    /// SLURM partition (#SBATCH --partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each task (#SBATCH --time), e.g. 2:00:00.
    #[arg(long)]
    pub time: Option<String>,
    /// Memory of each task (#SBATCH --mem), e.g. 2G.
    #[arg(long)]
    pub mem: Option<String>,
    /// CPUs of each task (#SBATCH --cpus-per-task): threads for the series' replicas.
    #[arg(long)]
    pub cpus_per_task: Option<u32>,
    /// SLURM account (#SBATCH --account).
    #[arg(long)]
    pub account: Option<String>,
    /// At most M tasks at once (#SBATCH --array=0-N%M) [default: 100].
    #[arg(long, value_name = "M")]
    pub throttle: Option<u32>,
    /// Job name (#SBATCH --job-name) [default: silo-sweep].
    #[arg(long)]
    pub job_name: Option<String>,
    /// Any other #SBATCH option, verbatim (repeatable), e.g. --sbatch-option=--qos=long.
    #[arg(long, value_name = "OPTION", allow_hyphen_values = true)]
    pub sbatch_option: Vec<String>,
}

impl SlurmFlags {
    /// Whether the sweep goes to SLURM.
    pub fn enabled(&self) -> bool {
        self.slurm || self.submit
    }

    /// The options set by flags.
    pub fn options(&self) -> SlurmOptions {
        SlurmOptions {
            job_name: self.job_name.clone(),
            partition: self.partition.clone(),
            time: self.time.clone(),
            mem: self.mem.clone(),
            cpus_per_task: self.cpus_per_task,
            account: self.account.clone(),
            throttle: self.throttle,
            extra: self.sbatch_option.clone(),
        }
    }
}

/// Read a grid file that may hold a `[slurm]` table: the plan, its `jobs`,
/// and the SLURM options (default when there is no table).
pub fn read_grid(path: &Path) -> Result<(SweepPlan, Option<usize>, SlurmOptions)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read grid {}", path.display()))?;
    let mut table: toml::Table = toml::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}", e.message()))
        .with_context(|| format!("malformed grid {}", path.display()))?;
    let options = match table.remove("slurm") {
        Some(v) => v
            .try_into::<SlurmOptions>()
            .map_err(|e| anyhow::anyhow!("{}", e.message()))
            .with_context(|| format!("malformed [slurm] table in {}", path.display()))?,
        None => SlurmOptions::default(),
    };
    let rest = toml::to_string(&table).expect("a TOML table always serialises");
    let (plan, jobs) = SweepPlan::from_toml_str(&rest)
        .with_context(|| format!("malformed grid {}", path.display()))?;
    Ok((plan, jobs, options))
}

/// A job array written into a sweep folder.
#[derive(Clone, Debug)]
pub struct Job {
    /// The sweep folder (absolute).
    pub dir: PathBuf,
    /// `DIR/sweep.sbatch`.
    pub script: PathBuf,
    /// Array tasks: one per series.
    pub tasks: usize,
    /// The options written.
    pub options: SlurmOptions,
    /// The plan's warnings.
    pub warnings: Vec<String>,
}

/// Single-quote `s` for the shell.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The text of `sweep.sbatch` for `tasks` series in `dir` (absolute), run by
/// the `silo` binary `exe`.
pub fn sbatch_script(dir: &Path, exe: &Path, tasks: usize, o: &SlurmOptions) -> String {
    let mut s = String::from("#!/bin/bash\n");
    let mut opt = |line: String| s.push_str(&format!("#SBATCH {line}\n"));
    opt(format!(
        "--job-name={}",
        o.job_name.as_deref().unwrap_or(DEFAULT_JOB_NAME)
    ));
    opt(format!(
        "--array=0-{}%{}",
        tasks.saturating_sub(1),
        o.throttle()
    ));
    opt(format!(
        "--output={}/task-%a.out",
        dir.join(LOGS_DIR).display()
    ));
    opt("--open-mode=append".into());
    opt(format!("--chdir={}", dir.display()));
    opt("--ntasks=1".into());
    if let Some(v) = &o.partition {
        opt(format!("--partition={v}"));
    }
    if let Some(v) = &o.time {
        opt(format!("--time={v}"));
    }
    if let Some(v) = &o.mem {
        opt(format!("--mem={v}"));
    }
    if let Some(v) = o.cpus_per_task {
        opt(format!("--cpus-per-task={v}"));
    }
    if let Some(v) = &o.account {
        opt(format!("--account={v}"));
    }
    for e in &o.extra {
        opt(e.clone());
    }
    s.push_str(&format!(
        "\n# Written by silo {}: task i runs series i of sweep.toml into series/, skipping it if\n\
         # finished. Resubmitting (`sbatch {}`, or `silo sweep --grid sweep.toml --out . --slurm --submit`,\n\
         # which submits only the unfinished) redoes only what is unfinished. `silo sweep status .`\n\
         # tells what is done, running, failed and to do.\n",
        env!("CARGO_PKG_VERSION"),
        SBATCH_FILE
    ));
    s.push_str(&format!(
        "exec {} sweep-task {} --index \"$SLURM_ARRAY_TASK_ID\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
        sh_quote(&exe.display().to_string()),
        sh_quote(&dir.display().to_string())
    ));
    s
}

/// Write the job array of `plan` into `dir`: check the plan and the folder
/// as a local sweep does (a folder holding another plan is refused), then
/// write `sweep.toml`, `slurm.toml` (the options: those of an earlier
/// `--slurm` into `dir`, overlaid by `options`) and `sweep.sbatch`, which
/// runs the `silo` binary `exe`. Nothing is run or submitted.
pub fn write_job(plan: &SweepPlan, dir: &Path, options: &SlurmOptions, exe: &Path) -> Result<Job> {
    // The options asked for now, before anything is written.
    options.validate()?;
    let warnings = sweep::prepare_dir(plan, dir)?;
    let dir = dir
        .canonicalize()
        .with_context(|| format!("cannot resolve {}", dir.display()))?;
    let previous_file = dir.join(OPTIONS_FILE);
    let previous = if previous_file.is_file() {
        SlurmOptions::from_toml_file(&previous_file)?
    } else {
        SlurmOptions::default()
    };
    let options = previous.overlaid(options);
    options.validate()?;
    let tasks = plan.series()?.len();
    for sub in [LOGS_DIR, TASKS_DIR] {
        let p = dir.join(sub);
        std::fs::create_dir_all(&p).with_context(|| format!("cannot create {}", p.display()))?;
    }
    let text = format!(
        "# The #SBATCH options of sweep.sbatch: a later `silo sweep --slurm` into this folder starts from them.\n{}",
        toml::to_string_pretty(&options).expect("options always serialise")
    );
    silo_results::io::write_atomic(&previous_file, text.as_bytes())?;
    let script = dir.join(SBATCH_FILE);
    let exe = exe
        .canonicalize()
        .with_context(|| format!("cannot resolve the silo binary {}", exe.display()))?;
    silo_results::io::write_atomic(
        &script,
        sbatch_script(&dir, &exe, tasks, &options).as_bytes(),
    )?;
    Ok(Job {
        dir,
        script,
        tasks,
        options,
        warnings,
    })
}

/// The SLURM array spec of `indices` (sorted): `0-3,5,7-8`.
pub fn array_spec(indices: &[usize]) -> String {
    let mut parts: Vec<String> = vec![];
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// A submitted job array.
#[derive(Clone, Debug)]
pub struct Submitted {
    /// The job id sbatch gave.
    pub job_id: String,
    /// The tasks (series indices) submitted.
    pub indices: Vec<usize>,
}

/// Submit with `sbatch` the tasks of the job in `dir` whose series are
/// neither finished, nor running, nor queued. `None` when there is nothing
/// left to run.
pub fn submit(dir: &Path) -> Result<Option<Submitted>> {
    let script = dir.join(SBATCH_FILE);
    if !script.is_file() {
        bail!(
            "{} not found: write the job first with `silo sweep ... --out {} --slurm`",
            script.display(),
            dir.display()
        );
    }
    let options = SlurmOptions::from_toml_file(&dir.join(OPTIONS_FILE))?;
    let st = status(dir)?;
    let indices: Vec<usize> = st
        .series
        .iter()
        .filter(|s| match &s.state {
            TaskState::Done { .. } | TaskState::Running { .. } => false,
            TaskState::ToDo { queued, .. } => queued.is_none(),
            TaskState::Failed { .. } => true,
        })
        .map(|s| s.index)
        .collect();
    if indices.is_empty() {
        return Ok(None);
    }
    let array = format!("--array={}%{}", array_spec(&indices), options.throttle());
    let out = match Command::new("sbatch")
        .arg("--parsable")
        .arg(&array)
        .arg(&script)
        .output()
    {
        Ok(o) => o,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
            "sbatch not found on PATH: install SLURM's client commands (or run on a machine that has them), \
             or drop --submit and submit {} yourself",
            script.display()
        ),
        Err(e) => return Err(e).context("cannot run sbatch"),
    };
    if !out.status.success() {
        bail!(
            "sbatch {array} {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let job_id = stdout
        .lines()
        .next()
        .and_then(|l| l.split(';').next())
        .map(str::trim)
        .filter(|id| !id.is_empty() && id.chars().all(|c| c.is_ascii_digit()))
        .with_context(|| format!("sbatch printed no job id: {stdout:?}"))?
        .to_string();
    let jobs = dir.join(TASKS_DIR).join(JOBS_FILE);
    let mut text = std::fs::read_to_string(&jobs).unwrap_or_default();
    text.push_str(&format!("{job_id}\n"));
    silo_results::io::write_atomic(&jobs, text.as_bytes())?;
    Ok(Some(Submitted { job_id, indices }))
}

/// The last attempt of a task, as written to `tasks/task-<i>.state`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskRecord {
    /// `running`, `done` or `failed`.
    pub state: String,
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

fn unix_now() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

fn hostname() -> String {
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

fn lock_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(TASKS_DIR).join(format!("task-{index}.lock"))
}

/// The log of task `index` under SLURM.
pub fn log_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(LOGS_DIR).join(format!("task-{index}.out"))
}

fn write_record(dir: &Path, index: usize, r: &TaskRecord) -> Result<()> {
    let text = toml::to_string(r).expect("a record always serialises");
    silo_results::io::write_atomic(&state_path(dir, index), text.as_bytes())
}

fn read_record(dir: &Path, index: usize) -> Option<TaskRecord> {
    let text = std::fs::read_to_string(state_path(dir, index)).ok()?;
    toml::from_str(&text).ok()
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
    let job = match (
        std::env::var("SLURM_ARRAY_JOB_ID"),
        std::env::var("SLURM_ARRAY_TASK_ID"),
    ) {
        (Ok(j), Ok(t)) => Some(format!("{j}_{t}")),
        _ => std::env::var("SLURM_JOB_ID").ok(),
    };
    let host = hostname();
    let who = format!(
        "task {index} ({}){} on {host}, pid {}",
        spec.folder,
        job.as_ref().map_or(String::new(), |j| format!(", job {j}")),
        std::process::id()
    );

    let lock_file = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(lock_path(dir, index))
        .with_context(|| format!("cannot open {}", lock_path(dir, index).display()))?;
    // `silo sweep status` takes the lock for an instant to test it: retry a little.
    let deadline = Instant::now() + Duration::from_secs(3);
    loop {
        match lock_file.try_lock() {
            Ok(()) => break,
            Err(TryLockError::WouldBlock) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(50))
            }
            Err(TryLockError::WouldBlock) => {
                println!(
                    "silo sweep-task: {who}: another attempt of this task is running (its lock {} is held): nothing to do",
                    lock_path(dir, index).display()
                );
                return Ok(TaskOutcome::Busy);
            }
            Err(TryLockError::Error(e)) => {
                println!(
                    "silo sweep-task: {who}: warning: cannot lock {} ({e}): going on without the lock",
                    lock_path(dir, index).display()
                );
                break;
            }
        }
    }

    // A finished series is only checked (its config against the plan's):
    // its record, which tells where it ran, is left as it is.
    if dir.join(&spec.folder).join(series::SUMMARY_FILE).is_file() {
        if let Ok(Outcome::Skipped) = sweep::run_series_at(&plan, dir, index, threads) {
            println!("silo sweep-task: {who}: already finished: skipped");
            return Ok(TaskOutcome::Skipped);
        }
    }
    let started = Instant::now();
    let mut record = TaskRecord {
        state: "running".into(),
        series: spec.folder.clone(),
        host,
        pid: std::process::id(),
        job,
        started: unix_now(),
        ended: None,
        error: None,
    };
    println!(
        "silo sweep-task: {who}: started at unix time {}",
        record.started
    );
    write_record(dir, index, &record)?;
    let result = sweep::run_series_at(&plan, dir, index, threads);
    record.ended = Some(unix_now());
    match result {
        Ok(outcome) => {
            record.state = "done".into();
            write_record(dir, index, &record)?;
            Ok(match outcome {
                Outcome::Skipped => {
                    println!("silo sweep-task: {who}: already finished: skipped");
                    TaskOutcome::Skipped
                }
                _ => {
                    println!(
                        "silo sweep-task: {who}: finished {} in {:.1} s",
                        spec.folder,
                        started.elapsed().as_secs_f64()
                    );
                    TaskOutcome::Ran
                }
            })
        }
        Err(e) => {
            record.state = "failed".into();
            record.error = Some(format!("{e:#}"));
            write_record(dir, index, &record)?;
            println!("silo sweep-task: {who}: FAILED: {e:#}");
            Err(e)
        }
    }
}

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
        let on = |job: &Option<String>, host: &Option<String>| -> String {
            let mut d = vec![];
            if let Some(j) = job {
                d.push(format!("job {j}"));
            }
            if let Some(h) = host {
                d.push(format!("on {h}"));
            }
            d.join(" ")
        };
        let now = unix_now();
        for r in &self.series {
            let (state, detail) = match &r.state {
                TaskState::Done { job, host } => ("done", on(job, host)),
                TaskState::Running { job, host, since } => (
                    "running",
                    format!(
                        "{} for {} s",
                        on(job, &Some(host.clone())),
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
                            "{}{} is there: a local sweep is running it or was interrupted",
                            r.folder,
                            sweep::PARTIAL_SUFFIX
                        ),
                        (None, false) => String::new(),
                    },
                ),
            };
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

/// `squeue`'s state of a job or array task, when squeue can tell.
fn squeue_state(job: &str) -> Option<String> {
    let out = Command::new("squeue")
        .args(["-h", "-t", "all", "-o", "%T", "-j", job])
        .output()
        .ok()?;
    if !out.status.success() {
        // A job squeue no longer knows is long finished.
        let err = String::from_utf8_lossy(&out.stderr);
        return err.contains("Invalid job id").then(|| "GONE".to_string());
    }
    Some(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .next()
            .unwrap_or("GONE")
            .trim()
            .to_string(),
    )
}

/// The array tasks pending in the jobs submitted into `dir`: task index -> job id.
fn queued_tasks(dir: &Path) -> std::collections::BTreeMap<usize, String> {
    let mut out = std::collections::BTreeMap::new();
    let Ok(text) = std::fs::read_to_string(dir.join(TASKS_DIR).join(JOBS_FILE)) else {
        return out;
    };
    // The last few submissions are enough: older ones are finished.
    let jobs: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    for job in jobs.iter().rev().take(8) {
        let Ok(o) = Command::new("squeue")
            .args(["-h", "-r", "-t", "PENDING", "-o", "%K", "-j", job])
            .output()
        else {
            return out;
        };
        for line in String::from_utf8_lossy(&o.stdout).lines() {
            if let Ok(k) = line.trim().parse::<usize>() {
                out.entry(k).or_insert_with(|| job.to_string());
            }
        }
    }
    out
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
        let record = read_record(&dir, index);
        let log = Some(log_path(&dir, index)).filter(|l| l.is_file());
        let partial = dir.join(format!("{}{}", spec.folder, sweep::PARTIAL_SUFFIX));
        let state = if dir.join(&spec.folder).join(series::SUMMARY_FILE).is_file() {
            TaskState::Done {
                job: record.as_ref().and_then(|r| r.job.clone()),
                host: record.as_ref().map(|r| r.host.clone()),
            }
        } else {
            match record {
                Some(r) if r.state == "running" && still_running(&dir, index, &r) => {
                    TaskState::Running {
                        job: r.job,
                        host: r.host,
                        since: r.started,
                    }
                }
                _ if queued.contains_key(&index) => TaskState::ToDo {
                    queued: queued.get(&index).cloned(),
                    partial: partial.exists(),
                },
                Some(r) if r.state == "running" => TaskState::Failed {
                    why: format!(
                        "interrupted (cancelled, over its time limit or memory, or its node failed){}, started on {}",
                        r.job.as_ref().map_or(String::new(), |j| format!(" in job {j}")),
                        r.host
                    ),
                    job: r.job,
                    log,
                },
                Some(r) if r.state == "failed" => TaskState::Failed {
                    why: r.error.unwrap_or_else(|| "failed".into()),
                    job: r.job,
                    log,
                },
                // "done" without a summary: the series was moved away since.
                _ => TaskState::ToDo {
                    queued: queued.get(&index).cloned(),
                    partial: partial.exists(),
                },
            }
        };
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

/// The arguments of `silo sweep-task` (run by the job script).
#[derive(clap::Args, Clone, Debug)]
pub struct TaskArgs {
    /// The sweep folder (holding sweep.toml).
    pub dir: PathBuf,
    /// The task: the series' index in the plan ($SLURM_ARRAY_TASK_ID).
    #[arg(long)]
    pub index: usize,
    /// Threads for the series' replicas (results do not depend on it).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
}

/// `silo sweep-task DIR --index I`.
pub fn task_main(a: &TaskArgs) -> Result<()> {
    run_task(&a.dir, a.index, a.threads).map(|_| ())
}

/// The arguments of `silo sweep status`.
#[derive(clap::Args, Clone, Debug)]
pub struct StatusArgs {
    /// The sweep folder.
    pub dir: PathBuf,
}

/// `silo sweep status DIR`.
pub fn status_main(a: &StatusArgs) -> Result<()> {
    print!("{}", status(&a.dir)?.table());
    Ok(())
}

/// `silo sweep ... --slurm [--submit]`: write the job array of `plan` into
/// `out` with the options of `grid` (a grid file's `[slurm]` table)
/// overlaid by the flags, and submit it if asked. The job runs this binary.
/// (The plan's warnings are the caller's to print.)
pub fn sweep_main(
    plan: &SweepPlan,
    out: &Path,
    grid: &SlurmOptions,
    flags: &SlurmFlags,
) -> Result<()> {
    let exe = std::env::current_exe().context("cannot find the silo binary's path")?;
    let job = write_job(plan, out, &grid.overlaid(&flags.options()), &exe)?;
    println!(
        "wrote {} ({} tasks, at most {} at once) and {}",
        job.script.display(),
        job.tasks,
        job.options.throttle(),
        job.dir.join(PLAN_FILE).display()
    );
    if !flags.submit {
        println!(
            "submit with: sbatch {}   (or add --submit); follow with: silo sweep status {}",
            job.script.display(),
            job.dir.display()
        );
        return Ok(());
    }
    match submit(&job.dir)? {
        None => println!(
            "nothing to submit: every series is finished, running or queued (silo sweep status {})",
            job.dir.display()
        ),
        Some(s) => {
            println!(
                "submitted job {} ({} of {} tasks: {}); follow with: silo sweep status {}",
                s.job_id,
                s.indices.len(),
                job.tasks,
                array_spec(&s.indices),
                job.dir.display()
            );
            println!("job id: {}", s.job_id);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs_compress_runs() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[0, 2, 3, 5, 7, 8, 9]), "0,2-3,5,7-9");
        assert_eq!(array_spec(&[4]), "4");
        assert_eq!(array_spec(&[]), "");
    }

    #[test]
    fn options_overlay_and_validate() {
        let a = SlurmOptions {
            partition: Some("short".into()),
            time: Some("1:00:00".into()),
            extra: vec!["--qos=low".into()],
            ..Default::default()
        };
        let b = SlurmOptions {
            time: Some("2:00:00".into()),
            throttle: Some(4),
            extra: vec!["--nice=10".into()],
            ..Default::default()
        };
        let c = a.overlaid(&b);
        assert_eq!(c.partition.as_deref(), Some("short"));
        assert_eq!(c.time.as_deref(), Some("2:00:00"));
        assert_eq!(c.throttle(), 4);
        assert_eq!(c.extra, ["--qos=low", "--nice=10"]);
        assert!(c.validate().is_ok());
        let bad = SlurmOptions {
            partition: Some("a b".into()),
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        let bad = SlurmOptions {
            throttle: Some(0),
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        assert_eq!(sh_quote("/a b/it's"), r"'/a b/it'\''s'");
    }
}
