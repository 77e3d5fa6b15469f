//! Submitting the unfinished tasks of a job array with `sbatch`.

use super::{SlurmOptions, JOBS_FILE, OPTIONS_FILE, SBATCH_FILE, TASKS_DIR};
use crate::study::status::{status, TaskState};
use crate::study::write_atomic;
use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::Command;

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
    let indices = unsubmitted(dir)?;
    if indices.is_empty() {
        return Ok(None);
    }
    let array = format!("--array={}%{}", array_spec(&indices), options.throttle());
    let job_id = sbatch(&array, &script)?;
    let jobs = dir.join(TASKS_DIR).join(JOBS_FILE);
    let mut text = std::fs::read_to_string(&jobs).unwrap_or_default();
    text.push_str(&format!("{job_id}\n"));
    write_atomic(&jobs, text.as_bytes())?;
    Ok(Some(Submitted { job_id, indices }))
}

/// The tasks of the sweep in `dir` to submit: failed, or to do and not queued.
fn unsubmitted(dir: &Path) -> Result<Vec<usize>> {
    Ok(status(dir)?
        .series
        .iter()
        .filter(|s| match &s.state {
            TaskState::Done { .. } | TaskState::Running { .. } => false,
            TaskState::ToDo { queued, .. } => queued.is_none(),
            TaskState::Failed { .. } => true,
        })
        .map(|s| s.index)
        .collect())
}

/// `sbatch --parsable ARRAY SCRIPT`: the job id it prints.
fn sbatch(array: &str, script: &Path) -> Result<String> {
    let out = match Command::new("sbatch")
        .arg("--parsable")
        .arg(array)
        .arg(script)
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
    Ok(stdout
        .lines()
        .next()
        .and_then(|l| l.split(';').next())
        .map(str::trim)
        .filter(|id| !id.is_empty() && id.chars().all(|c| c.is_ascii_digit()))
        .with_context(|| format!("sbatch printed no job id: {stdout:?}"))?
        .to_string())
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
}
