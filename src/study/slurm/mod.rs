//! A sweep run on a SLURM cluster as a job array: one array task per series.
//!
//! ```text
//! DIR/sweep.toml              the plan (as for a local sweep)
//! DIR/sweep.sbatch            the job array: task i runs `silo sweep-task DIR --index i`
//! DIR/slurm.toml              the #SBATCH options used (a later `--slurm` starts from them)
//! DIR/logs/task-<i>.out       the output of every attempt of task i (appended)
//! DIR/tasks/task-<i>.state    the last attempt of task i: running, done or failed, job, host
//! DIR/tasks/locks/<series>.lock  held (flock) while an attempt of a task runs its series
//! DIR/tasks/jobs.txt          the job ids submitted by `--submit`
//! DIR/series/...              the results, exactly as a local sweep writes them
//! ```
//!
//! Task `i` runs the `i`-th series of
//! [`SweepPlan::series`](crate::study::SweepPlan::series) through the local
//! sweep's own runner ([`run_series_at`](crate::study::run_series_at)): into
//! its `.partial` folder, renamed when finished, so its results are byte for
//! byte those of a local sweep and `silo analyze DIR` reads it as one. A
//! finished series is skipped, and what an interrupted attempt left is
//! removed and redone, so the array can be resubmitted after a failure, a
//! time limit or a cancel: only the unfinished series run again. Replicas of
//! a series are not split across tasks: one task runs a whole series (on
//! `--cpus-per-task` threads).
//!
//! - `options.rs`: the `#SBATCH` options ([`SlurmOptions`]), one type for the
//!   flags, the grid's `[slurm]` table and `slurm.toml`;
//! - `script.rs`: `sweep.sbatch` and the folders it needs ([`write_job`]);
//! - `submit.rs`: `sbatch` of the unfinished tasks ([`submit`]);
//! - `queue.rs`: what `squeue` says of the sweep's jobs;
//! - `task.rs`: one task ([`run_task`]) and its state file ([`TaskRecord`],
//!   its [`Attempt`]).

mod options;
mod queue;
mod script;
mod submit;
mod task;

pub use options::{SlurmOptions, DEFAULT_JOB_NAME, DEFAULT_THROTTLE};
pub(crate) use queue::{queued_tasks, squeue_state};
pub use script::{sbatch_script, write_job, Job};
pub use submit::{array_spec, submit, Submitted};
pub(crate) use task::{
    clear_record, failure_note, hostname, read_record, record_local_failure, unix_now,
};
pub use task::{log_path, run_task, Attempt, TaskOutcome, TaskRecord};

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
