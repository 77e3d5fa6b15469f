//! The `silo` command line: one module per subcommand, each parsing its
//! flags, checking them and calling the library; nothing here computes a
//! result. `src/main.rs` only calls [`main`].

// Public: the Python package parses the same flags and runs each step
// through the same functions.
pub mod analyze;
mod bench;
pub mod checks;
mod movie;
mod overrides;
pub mod run;
pub mod snapshot;
pub mod sweep;
mod sweep_task;

pub use overrides::Overrides;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "silo",
    version,
    about = "Clogging of a 2D silo under varied gravity: simulation and analysis"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one clogging series (docs/model.md §4) and write its results.
    Run(run::RunArgs),
    /// The standard benchmark: grain-steps per second while discharging at
    /// D = 5, Gamma = 1 (630 grains, dt = 1e-4), in the rest phase, and
    /// avalanches per hour of a short D = 3 series.
    Bench(bench::BenchArgs),
    /// Run a grid of series (outlets x gravities), in parallel, resumable;
    /// or write it as a SLURM job array (--slurm, --submit); `sweep status DIR`.
    // Boxed: its many flags would make every command as large.
    Sweep(Box<sweep::SweepArgs>),
    /// Run one task of a sweep's SLURM job array (the command of DIR/sweep.sbatch).
    #[command(hide = true)]
    SweepTask(sweep_task::TaskArgs),
    /// Analyse a sweep (or any folder of series): tables, figures 2-14, the claims, report.html.
    Analyze(analyze::AnalyzeArgs),
    /// Snapshots of clogged silos side by side, arch highlighted (the study's Fig. 1).
    Snapshot(snapshot::SnapshotArgs),
    /// A movie of silos discharging side by side on one clock of simulated time.
    Movie(movie::MovieArgs),
}

impl Command {
    /// Run the subcommand.
    fn run(self) -> Result<()> {
        match self {
            Command::Run(a) => run::main(a),
            Command::Bench(a) => bench::main(a),
            Command::Sweep(a) => sweep::main(*a),
            Command::SweepTask(a) => sweep_task::main(a),
            Command::Analyze(a) => analyze::main(a),
            Command::Snapshot(a) => snapshot::main(a),
            Command::Movie(a) => movie::main(a),
        }
    }
}

/// The `silo` binary: parse the command line, run it, and exit with 1 and
/// one `error:` line on failure.
pub fn main() {
    install_panic_hook();
    if let Err(e) = Cli::parse().command.run() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

/// A panic is a bug: one line that says so (a sweep records it as the
/// series' failure and goes on); SILO_BACKTRACE=1 adds the backtrace.
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let at = info
            .location()
            .map(|l| format!(" (at {}:{})", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!(
            "error: internal error, a bug in silo (please report it): {}{at}",
            crate::panic_message(info.payload())
        );
        if std::env::var_os("SILO_BACKTRACE").is_some_and(|v| v != "0") {
            eprintln!("{}", std::backtrace::Backtrace::force_capture());
        }
    }));
}

/// A flag raised by SIGINT or SIGTERM: runs checkpoint and stop on it.
fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let interrupt = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&interrupt))
            .context("cannot install signal handlers")?;
    }
    Ok(interrupt)
}
