//! `silo sweep-task DIR --index I`: one task of a sweep's SLURM job array
//! (the command of `DIR/sweep.sbatch`; hidden from `--help`).

use crate::study::slurm::run_task;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// The arguments of `silo sweep-task` (run by the job script).
#[derive(Args, Clone, Debug)]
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

pub fn main(a: TaskArgs) -> Result<()> {
    run_task(&a.dir, a.index, a.threads).map(|_| ())
}
