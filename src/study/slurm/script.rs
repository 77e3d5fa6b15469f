//! The job script `DIR/sweep.sbatch` and the folder it runs in.

use super::{SlurmOptions, DEFAULT_JOB_NAME, LOGS_DIR, OPTIONS_FILE, SBATCH_FILE, TASKS_DIR};
use crate::study::{prepare_dir, write_atomic, SweepPlan};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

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
    let warnings = prepare_dir(plan, dir)?;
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
    write_atomic(&previous_file, text.as_bytes())?;
    let script = dir.join(SBATCH_FILE);
    let exe = exe
        .canonicalize()
        .with_context(|| format!("cannot resolve the silo binary {}", exe.display()))?;
    write_atomic(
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

#[cfg(test)]
mod tests {
    #[test]
    fn shell_quoting_survives_spaces_and_quotes() {
        assert_eq!(super::sh_quote("/a b/it's"), r"'/a b/it'\''s'");
    }
}
