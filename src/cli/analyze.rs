//! `silo analyze DIR`: the across-series analysis of a sweep.

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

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

pub fn main(a: AnalyzeArgs) -> Result<()> {
    let report = silo_analysis::analyze(&a.path, &a.options())?;
    print!("{}", report.summary_table());
    println!("report: {}", a.path.join("analysis/report.html").display());
    Ok(())
}
