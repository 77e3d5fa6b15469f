//! `silo analyze DIR`: the across-series analysis of a sweep.

use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The flags of `silo analyze` (the Python package parses the same).
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// The sweep directory (series folders are found below it).
    #[arg(value_name = "DIR")]
    pub path: PathBuf,
    /// Count each replica's first (transient) avalanche.
    #[arg(long)]
    pub include_transients: bool,
    /// Series with fewer avalanches are flagged as sparse.
    #[arg(long, default_value_t = 20)]
    pub min_avalanches: usize,
    /// Tables only, no figures.
    #[arg(long)]
    pub no_figures: bool,
    /// In a sweep with variants, the variant the others are compared with.
    #[arg(long, default_value = "baseline")]
    pub baseline: String,
    /// Compare the variants with the baseline's folder alone, not with the
    /// pool of the baseline and its replicates (`replicate=k` variants).
    #[arg(long)]
    pub no_pool_replicates: bool,
    /// Include the unfinished series (a sweep's `*.partial` folders, a run
    /// in progress) with the avalanches recorded so far: an interim
    /// analysis, safe while they run. Their results are marked unfinished.
    #[arg(long)]
    pub partial: bool,
}

impl AnalyzeArgs {
    /// The analysis the flags ask for.
    pub fn options(&self) -> silo_analysis::AnalysisOptions {
        silo_analysis::AnalysisOptions {
            include_transients: self.include_transients,
            min_avalanches: self.min_avalanches,
            figures: !self.no_figures,
            baseline: self.baseline.clone(),
            pool_replicates: !self.no_pool_replicates,
            unfinished: self.partial,
            ..Default::default()
        }
    }
}

/// Analyse; Ctrl-C (or SIGTERM) stops between two steps of the analysis
/// with exit status 130 and what it left written; a second one ends it at once.
pub fn main(a: AnalyzeArgs) -> Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // The shutdown first: it exits only once the flag is raised, that
        // is on the second signal, the first having raised it.
        signal_hook::flag::register_conditional_shutdown(signal, 130, Arc::clone(&stop))
            .and_then(|_| signal_hook::flag::register(signal, Arc::clone(&stop)))
            .context("cannot install signal handlers")?;
    }
    let report = match silo_analysis::analyze_until(&a.path, &a.options(), &stop) {
        Ok(report) => report,
        Err(e) => match e.downcast_ref::<silo_analysis::Interrupted>() {
            Some(stopped) => {
                eprintln!(
                    "{stopped}; run `silo analyze {}` again for the whole analysis",
                    a.path.display()
                );
                std::process::exit(130);
            }
            None => return Err(e),
        },
    };
    print!("{}", report.summary_table());
    println!("report: {}", a.path.join("analysis/report.html").display());
    Ok(())
}
