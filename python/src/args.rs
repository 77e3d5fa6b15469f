//! The flags of each command, parsed by clap as the `silo` binary parses
//! them: the Python layer turns its keyword arguments into `--flag=value`
//! strings, so a bad value gets the CLI's own message. The configuration
//! flags are the CLI's own type ([`Overrides`], [`PlanArgs`]), and so are
//! `silo analyze`'s ([`AnalyzeArgs`] wraps them); the others
//! mirror `src/cli/*.rs` (names, types, defaults and value names, which
//! appear in the messages); the checks the CLI makes on them are its own
//! (`silo::cli::checks`); `python/tests/test_errors.py` compares the
//! messages against the binary.

use anyhow::Result;
use clap::Parser;
use silo::cli::Overrides;
use silo::study::{number_list, PlanArgs};
use std::path::PathBuf;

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
    #[command(flatten)]
    pub cli: silo::cli::analyze::AnalyzeArgs,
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

// The checks of `src/cli/checks.rs`, the CLI's own.
pub use silo::cli::checks::{
    check_panels, check_parent, check_px, check_stall_after, check_threads,
};

/// `silo run`'s check of `--checkpoint-every` (`src/cli/run.rs`), in its words.
pub fn check_checkpoint_every(v: f64) -> Result<()> {
    anyhow::ensure!(
        v > 0.0 && v.is_finite(),
        "invalid --checkpoint-every {v}: must be a number of seconds > 0"
    );
    Ok(())
}
