//! What the analysis found: [`AnalysisReport`], for one set of series (a
//! flat sweep, or one variant of a sweep with variants), as `analysis.json`
//! holds it and the tables, figures and `report.html` show it.

use crate::collapse;
use crate::options::AnalysisOptions;
use crate::sensitivity::Sensitivity;
use crate::stats::SeriesResult;
use crate::study::{self, CollapseResults, KFits, LimitSize, ScalingFit};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Everything the analysis found; also written as `analysis.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AnalysisReport {
    pub sweep_dir: PathBuf,
    pub output_dir: PathBuf,
    pub options: AnalysisOptions,
    /// The methodological choices, in words (also in the HTML report).
    pub methods: Vec<String>,
    /// One entry per series, sorted by (D, Gamma).
    pub series: Vec<SeriesResult>,
    /// One entry per outlet.
    pub limits: Vec<LimitSize>,
    pub collapse: CollapseResults,
    pub k_fits: KFits,
    pub scalings: Vec<ScalingFit>,
    /// Every warning, each prefixed with what it concerns.
    pub warnings: Vec<String>,
    /// Files written, relative to `output_dir`.
    pub files: Vec<String>,
    /// The variant this report covers; `None` for a sweep without variants.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    /// In the top-level report of a sweep with variants: every other
    /// variant's own analysis.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variant_reports: Vec<VariantLink>,
    /// In the top-level report of a sweep with variants: every variant
    /// compared with the baseline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<Sensitivity>,
}

/// Where a variant's own analysis is.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VariantLink {
    pub name: String,
    /// Relative to the top-level `analysis/`.
    pub dir: String,
    pub series: usize,
    pub warnings: usize,
}

impl AnalysisReport {
    /// The series with this outlet and gravity.
    pub fn series_at(&self, outlet: f64, gravity: f64) -> Option<&SeriesResult> {
        self.series
            .iter()
            .find(|s| study::same(s.outlet, outlet) && study::same(s.gravity, gravity))
    }

    /// The limit size of this outlet.
    pub fn limit(&self, outlet: f64) -> Option<&LimitSize> {
        self.limits.iter().find(|l| study::same(l.outlet, outlet))
    }

    /// The minimising `(alpha, beta)` of the collapse scans: beta from the
    /// scan at alpha = 0.5, alpha from the scan at that beta.
    pub fn best_exponents(&self) -> (Option<f64>, Option<f64>) {
        let beta = self.collapse.beta_scan.best.map(|b| b.0);
        let alpha = self
            .collapse
            .alpha_scan_best_beta
            .as_ref()
            .and_then(|s| s.best.map(|b| b.0));
        (alpha, beta)
    }

    /// Every collapse scan, in the order of §6.3.
    pub fn scans(&self) -> Vec<&collapse::Scan> {
        let c = &self.collapse;
        [
            Some(&c.beta_scan),
            c.alpha_scan_best_beta.as_ref(),
            Some(&c.alpha_scan_beverloo),
            Some(&c.energy_scan),
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}
