//! `silo analyze DIR`: the across-series analysis of a sweep.

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct AnalyzeArgs {
    /// The sweep directory (series folders are found below it).
    dir: PathBuf,
    /// Count each replica's first (transient) avalanche.
    #[arg(long)]
    include_transients: bool,
    /// Series with fewer avalanches are flagged as sparse.
    #[arg(long, default_value_t = 20)]
    min_avalanches: usize,
    /// Tables only, no figures.
    #[arg(long)]
    no_figures: bool,
    /// In a sweep with variants, the variant the others are compared with.
    #[arg(long, default_value = "baseline")]
    baseline: String,
    /// Compare the variants with the baseline's folder alone, not with the
    /// pool of the baseline and its replicates (`replicate=k` variants).
    #[arg(long)]
    no_pool_replicates: bool,
}

pub fn main(a: AnalyzeArgs) -> Result<()> {
    let opts = silo_analysis::AnalysisOptions {
        include_transients: a.include_transients,
        min_avalanches: a.min_avalanches,
        figures: !a.no_figures,
        baseline: a.baseline,
        pool_replicates: !a.no_pool_replicates,
        ..Default::default()
    };
    let report = silo_analysis::analyze(&a.dir, &opts)?;
    print!("{}", report.summary_table());
    println!("report: {}", a.dir.join("analysis/report.html").display());
    Ok(())
}
