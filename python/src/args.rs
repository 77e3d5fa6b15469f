//! The flags of each command, parsed by clap as the `silo` binary parses
//! them: the Python layer turns its keyword arguments into `--flag=value`
//! strings, so a bad value gets the CLI's own message. The configuration
//! flags are the CLI's own type ([`Overrides`], [`PlanArgs`]); the others
//! mirror `src/cli/*.rs` (names, types, defaults and value names, which
//! appear in the messages), and the checks the CLI makes on them
//! (`src/cli/checks.rs`, private to the binary) are repeated here with the
//! same words; `python/tests/test_errors.py` compares both against the binary.

use anyhow::Result;
use clap::Parser;
use silo::cli::Overrides;
use silo::study::{number_list, PlanArgs};
use std::path::{Path, PathBuf};

/// `silo run`'s flags (`src/cli/run.rs`), less `--quiet` (the Python
/// layer draws the progress itself).
#[derive(Parser, Debug)]
#[command(name = "silo run", no_binary_name = true)]
pub struct RunArgs {
    #[command(flatten)]
    pub overrides: Overrides,
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long)]
    pub overwrite: bool,
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub vtk_every: Option<u64>,
    #[arg(long)]
    pub snapshots: bool,
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    pub checkpoint_every: f64,
    #[arg(long, value_name = "SECONDS")]
    pub stall_after: Option<f64>,
}

/// `silo sweep`'s flags for a sweep run here (`src/cli/sweep.rs`), less
/// `--quiet` and the SLURM ones.
#[derive(Parser, Debug)]
#[command(name = "silo sweep", no_binary_name = true)]
pub struct SweepArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    #[arg(long)]
    pub in_plan_order: bool,
    #[arg(long, value_name = "VARIANT|SERIES|POINT")]
    pub start_first: Vec<String>,
    #[arg(long, value_name = "SECONDS")]
    pub stall_after: Option<f64>,
}

/// `silo analyze`'s flags (`src/cli/analyze.rs`).
#[derive(Parser, Debug)]
#[command(name = "silo analyze", no_binary_name = true)]
pub struct AnalyzeArgs {
    pub dir: PathBuf,
    #[arg(long)]
    pub include_transients: bool,
    #[arg(long, default_value_t = 20)]
    pub min_avalanches: usize,
    #[arg(long)]
    pub no_figures: bool,
    #[arg(long, default_value = "baseline")]
    pub baseline: String,
    #[arg(long)]
    pub no_pool_replicates: bool,
}

/// `silo snapshot`'s flags (`src/cli/snapshot.rs`).
#[derive(Parser, Debug)]
#[command(name = "silo snapshot", no_binary_name = true)]
pub struct SnapshotArgs {
    #[arg(long, value_parser = number_list, default_value = "2.5,4.5")]
    pub outlets: std::vec::Vec<f64>,
    #[arg(long, default_value_t = 1.0)]
    pub gravity: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[arg(long, default_value = "fig1_clogged_silos")]
    pub out: PathBuf,
    #[arg(long, default_value_t = 1600)]
    pub width_px: u32,
    #[arg(long, default_value_t = 1300)]
    pub height_px: u32,
    #[arg(long)]
    pub linear: bool,
}

/// Parse `argv` (no program name) with `T`; the error is clap's first
/// line without its `error: ` prefix, as the CLI prints it.
pub fn parse<T: Parser>(argv: &[String]) -> Result<T> {
    T::try_parse_from(argv).map_err(|e| {
        let text = e.to_string();
        let line = text.lines().next().unwrap_or_default();
        anyhow::anyhow!("{}", line.strip_prefix("error: ").unwrap_or(line))
    })
}

// The checks of `src/cli/checks.rs`, in its words.

const MAX_THREADS: usize = 1024;
const PX_RANGE: std::ops::RangeInclusive<u32> = 16..=16384;
const MAX_PANELS: usize = 16;

pub fn check_threads(flag: &str, n: usize) -> Result<()> {
    anyhow::ensure!(
        n <= MAX_THREADS,
        "invalid {flag} {n}: must be between 0 (one per core) and {MAX_THREADS}"
    );
    Ok(())
}

pub fn check_stall_after(v: Option<f64>) -> Result<()> {
    if let Some(v) = v {
        anyhow::ensure!(
            v.is_finite() && v > 0.0,
            "invalid --stall-after {v}: must be a number of seconds > 0"
        );
    }
    Ok(())
}

pub fn check_checkpoint_every(v: f64) -> Result<()> {
    anyhow::ensure!(
        v > 0.0 && v.is_finite(),
        "invalid --checkpoint-every {v}: must be a number of seconds > 0"
    );
    Ok(())
}

pub fn check_px(width: u32, height: u32) -> Result<()> {
    for (flag, v) in [("--width-px", width), ("--height-px", height)] {
        anyhow::ensure!(
            PX_RANGE.contains(&v),
            "invalid {flag} {v}: must be between {} and {} pixels",
            PX_RANGE.start(),
            PX_RANGE.end()
        );
    }
    Ok(())
}

pub fn check_panels(flag: &str, n: usize) -> Result<()> {
    anyhow::ensure!(
        (1..=MAX_PANELS).contains(&n),
        "invalid {flag}: between 1 and {MAX_PANELS} values"
    );
    Ok(())
}

pub fn check_parent(flag: &str, path: &Path) -> Result<()> {
    let parent = silo::series::parent_folder(path);
    anyhow::ensure!(
        parent.is_dir(),
        "invalid {flag} {}: folder {} {}",
        path.display(),
        parent.display(),
        silo::series::why_not_a_directory(parent)
    );
    anyhow::ensure!(
        !path.is_dir(),
        "invalid {flag} {}: it is a folder, not a file name",
        path.display()
    );
    Ok(())
}
