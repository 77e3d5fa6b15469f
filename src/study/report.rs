//! What a local sweep did: one row per series and a table for the terminal.

use super::plan::SeriesSpec;
use super::SUMMARY_FILE;
use silo_results::summary::Brief;
use std::path::Path;

/// What became of one series.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Run now.
    Ran,
    /// Already finished with the expected configuration.
    Skipped,
    /// Failed now (the message); its `.partial` folder is left for inspection.
    Failed(String),
    /// Not run here: another sweep holds its lock (the message names it).
    /// Not a failure of the series, but not finished by this sweep either.
    Busy(String),
    /// Not run here: `--hold` left it for a later run (untouched).
    Held,
}

/// One row of the report.
#[derive(Clone, Debug)]
pub struct SeriesReport {
    pub outlet: f64,
    pub gravity: f64,
    pub folder: String,
    pub outcome: Outcome,
    /// From its `summary.json`, when it has one.
    pub avalanches: Option<u64>,
    pub mean_size: Option<f64>,
    pub mean_size_sem: Option<f64>,
    pub grain_steps: Option<u64>,
    pub wall_seconds: Option<f64>,
}

/// What a sweep did.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Every series, in plan order.
    pub series: Vec<SeriesReport>,
    /// Series run now.
    pub run: usize,
    /// Series already finished.
    pub skipped: usize,
    /// Unfinished series left for a later run (`--hold`).
    pub held: usize,
    pub wall_seconds: f64,
    /// Grain-steps simulated now (skipped series not counted).
    pub grain_steps: u64,
    /// Warnings of the plan's configurations.
    pub warnings: Vec<String>,
}

impl SeriesReport {
    /// The row of the series `spec` of the sweep in `dir`, with what its
    /// `summary.json` says.
    pub(crate) fn read(dir: &Path, spec: &SeriesSpec, outcome: Outcome) -> Self {
        let b = read_brief(&dir.join(&spec.folder)).unwrap_or_default();
        SeriesReport {
            outlet: spec.outlet,
            gravity: spec.gravity,
            folder: spec.folder.clone(),
            outcome,
            avalanches: b.avalanches,
            mean_size: b.mean_size,
            mean_size_sem: b.mean_size_sem,
            grain_steps: b.grain_steps,
            wall_seconds: b.wall_seconds,
        }
    }
}

impl SweepReport {
    /// The report of `series` (in plan order), counting those run and skipped.
    pub(crate) fn new(
        series: Vec<SeriesReport>,
        wall_seconds: f64,
        grain_steps: u64,
        warnings: Vec<String>,
    ) -> Self {
        let count = |o: Outcome| series.iter().filter(|r| r.outcome == o).count();
        SweepReport {
            run: count(Outcome::Ran),
            skipped: count(Outcome::Skipped),
            held: count(Outcome::Held),
            series,
            wall_seconds,
            grain_steps,
            warnings,
        }
    }

    /// An error naming every series this sweep did not finish, failed or
    /// left to another sweep, if any (with the table).
    pub(crate) fn check_failures(&self) -> anyhow::Result<()> {
        let (mut failed, mut busy) = (vec![], vec![]);
        for r in &self.series {
            match &r.outcome {
                Outcome::Failed(why) => failed.push(format!("{}: {why}", r.folder)),
                Outcome::Busy(why) => busy.push(format!("{}: {why}", r.folder)),
                Outcome::Ran | Outcome::Skipped | Outcome::Held => {}
            }
        }
        if failed.is_empty() && busy.is_empty() {
            return Ok(());
        }
        let mut counts = vec![];
        if !failed.is_empty() {
            counts.push(format!("{} failed", failed.len()));
        }
        if !busy.is_empty() {
            counts.push(format!(
                "{} left to another sweep that holds its lock",
                busy.len()
            ));
        }
        anyhow::bail!(
            "{} of {} series not finished here: {} (the finished ones are kept; re-running the sweep retries the others):\n{}\n{}",
            failed.len() + busy.len(),
            self.series.len(),
            counts.join(", "),
            [failed, busy].concat().join("\n"),
            self.table()
        );
    }

    /// A readable table for the terminal: one row per series and a total.
    pub fn table(&self) -> String {
        let opt = |v: Option<String>| v.unwrap_or_else(|| "—".into());
        let mut s = format!(
            "  {:<24} {:>6} {:>8} {:>8} {:>10} {:>20} {:>12} {:>9}\n",
            "series", "D", "Gamma", "status", "avalanches", "<s>", "grain-steps", "wall s"
        );
        for r in &self.series {
            let status = match &r.outcome {
                Outcome::Ran => "ran",
                Outcome::Skipped => "skipped",
                Outcome::Failed(_) => "FAILED",
                Outcome::Busy(_) => "busy",
                Outcome::Held => "held",
            };
            let size = match (r.mean_size, r.mean_size_sem) {
                (Some(m), Some(e)) => Some(format!("{m:.3} ± {e:.3}")),
                (Some(m), None) => Some(format!("{m:.3}")),
                _ => None,
            };
            s += &format!(
                "  {:<24} {:>6} {:>8} {:>8} {:>10} {:>20} {:>12} {:>9}\n",
                r.folder,
                r.outlet,
                r.gravity,
                status,
                opt(r.avalanches.map(|a| a.to_string())),
                opt(size),
                opt(r.grain_steps.map(|g| format!("{:.3e}", g as f64))),
                opt(r.wall_seconds.map(|w| format!("{w:.1}"))),
            );
        }
        let busy = self
            .series
            .iter()
            .filter(|r| matches!(r.outcome, Outcome::Busy(_)))
            .count();
        let failed = self.series.len() - self.run - self.skipped - self.held - busy;
        let held = match self.held {
            0 => String::new(),
            n => format!(", {n} held"),
        };
        s += &format!(
            "  {} series: {} run, {} skipped{held}, {} busy, {} failed; {:.3e} grain-steps in {:.1} s\n",
            self.series.len(),
            self.run,
            self.skipped,
            busy,
            failed,
            self.grain_steps as f64,
            self.wall_seconds
        );
        for r in &self.series {
            match &r.outcome {
                Outcome::Failed(why) => s += &format!("  {} failed: {why}\n", r.folder),
                Outcome::Busy(why) => s += &format!("  {} busy: {why}\n", r.folder),
                Outcome::Ran | Outcome::Skipped | Outcome::Held => {}
            }
        }
        if self.held > 0 {
            s += &format!(
                "  {} series held by --hold, untouched: run the sweep again without it to run them\n",
                self.held
            );
        }
        s
    }
}

/// The fields of `summary.json` the report shows (read leniently: a skipped
/// series' summary may come from another version).
fn read_brief(folder: &Path) -> Option<Brief> {
    Brief::read(&folder.join(SUMMARY_FILE)).ok()
}
