//! What `squeue` says of the jobs of a sweep.

use super::{JOBS_FILE, TASKS_DIR};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// `squeue`'s state of a job or array task, when squeue can tell.
pub(crate) fn squeue_state(job: &str) -> Option<String> {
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
pub(crate) fn queued_tasks(dir: &Path) -> BTreeMap<usize, String> {
    let mut out = BTreeMap::new();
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
