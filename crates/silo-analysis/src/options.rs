//! The options of the analysis and the methods they make, stated in words
//! in every report (docs/model.md §6: the statistics of a series, the
//! fits, the collapse scans).

use crate::collapse::Grid;
use serde::{Deserialize, Serialize};

// The name of the variant that changes nothing (as `silo sweep` writes it).
use silo_results::layout::BASELINE_VARIANT as BASELINE;

/// Which extrapolation gives the `<s0>(D)` used downstream (p0, p_b,
/// normalised curves). Both are always computed and reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitMethod {
    /// `ln <s>` linear in `Gamma^0.5`, extrapolated to `Gamma -> 0` (the study's).
    Gravity,
    /// `ln <s>` linear in `Q`, extrapolated to `Q -> 0`.
    FlowRate,
}

/// Options of the analysis; `Default` gives the documented choices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AnalysisOptions {
    /// Use the transient (first) avalanche of each replica too.
    pub include_transients: bool,
    /// Series with fewer avalanches are flagged as sparse.
    pub min_avalanches: usize,
    /// Leave sparse series out of the cross-series fits and scans (by
    /// default they are used, with a warning).
    pub exclude_sparse_from_fits: bool,
    pub limit_method: LimitMethod,
    /// Multiply fit errors by the Birge ratio `sqrt(chi2/dof)` where it
    /// exceeds 1 (dof >= 1); otherwise errors follow from the data's error
    /// bars alone.
    pub scale_fit_errors: bool,
    /// Log-spaced bins over the range of the trial variable (§6.3).
    pub collapse_bins: usize,
    /// Fewer filled bins (>= 2 points) make a score "insufficient".
    pub collapse_min_filled_bins: usize,
    pub beta_grid: Grid,
    pub alpha_grid: Grid,
    /// Exponent of `E_k` in the energy collapse scan.
    pub energy_gamma_grid: Grid,
    /// Write the SVG and PNG figures (tables and report are always written).
    pub figures: bool,
    /// In a sweep with variants, the variant the others are compared with.
    #[serde(skip_serializing_if = "is_default_baseline")]
    pub baseline: String,
    /// In a sweep with replicates of the baseline (variants `replicate=k`),
    /// compare every variant with the pool of the baseline and its
    /// replicates, and each replicate with the others
    /// (`sensitivity::replicates`); otherwise with the baseline's folder
    /// alone.
    pub pool_replicates: bool,
    /// Include the unfinished series (a sweep's `*.partial` folders, a run
    /// in progress) with the avalanches their replicas have recorded so
    /// far: an interim analysis. Their results are marked unfinished.
    #[serde(default)]
    pub unfinished: bool,
    /// How messages name the baseline as the caller gave it, before its
    /// name: `--baseline ` (the CLI, the default) or `baseline=` (Python).
    #[serde(skip)]
    pub baseline_given_as: &'static str,
}

fn is_default_baseline(b: &str) -> bool {
    b == BASELINE
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            include_transients: false,
            min_avalanches: 20,
            exclude_sparse_from_fits: false,
            limit_method: LimitMethod::Gravity,
            scale_fit_errors: true,
            collapse_bins: 8,
            collapse_min_filled_bins: 3,
            beta_grid: Grid::new(0.0, 4.0, 0.05),
            alpha_grid: Grid::new(0.0, 2.0, 0.025),
            energy_gamma_grid: Grid::new(0.0, 2.0, 0.025),
            figures: true,
            baseline: BASELINE.into(),
            pool_replicates: true,
            unfinished: false,
            baseline_given_as: "--baseline ",
        }
    }
}

/// The methodological choices, stated in the report.
pub fn methods(opts: &AnalysisOptions) -> Vec<String> {
    let g = |g: &Grid| format!("{} to {} step {}", g.start, g.stop, g.step);
    vec![
        format!(
            "Statistics use {} avalanches; series with fewer than {} are flagged{}.",
            if opts.include_transients { "all" } else { "non-transient" },
            opts.min_avalanches,
            if opts.exclude_sparse_from_fits { " and left out of the fits" } else { " but used in the fits" }
        ),
        if opts.unfinished {
            "Unfinished series (*.partial folders) are included with the avalanches recorded so far: \
             their results are interim, and marked so."
                .into()
        } else {
            "Only finished series are used (a series folder with summary.json).".into()
        },
        "<s> error: standard error of the mean (sample standard deviation / sqrt(n)).".into(),
        "Q = sum(s-1)/sum(T) over avalanches with s >= 2; E_k = sum(E T)/sum(T) over avalanches with T > 0. \
         Their errors: delta-method (linearised) standard error of a ratio of sums over independent avalanches, \
         Var R = n/(n-1) sum((x_i - R y_i)^2)/(sum y)^2 (no bootstrap)."
            .into(),
        "Exponential-law check: p = <s>/(<s>+1); chi-square over size bins merged from s = 0 until each expects >= 5, \
         the tail past the point where fewer than 10 are expected forming one open bin; dof = bins - 2; \
         plus the Kolmogorov distance max|F_emp - (1 - p^(s+1))|."
            .into(),
        format!(
            "Fits are weighted least squares of straight lines with weights (sigma_y/y)^-2 on ln y; fit errors {}. \
             Errors on x are neglected.",
            if opts.scale_fit_errors {
                "are scaled by the Birge ratio sqrt(chi2/dof) where it exceeds 1 (dof >= 1)"
            } else {
                "follow from the data's error bars alone"
            }
        ),
        format!(
            "<s0>(D): ln<s> = a + b Γ^0.5 extrapolated to Γ -> 0, and ln<s> = c + d Q extrapolated to Q -> 0 (Q in grains/s); \
             the one used downstream is the {} fit. <s0> = exp(a), error exp(a) sigma_a.",
            match opts.limit_method {
                LimitMethod::Gravity => "Γ",
                LimitMethod::FlowRate => "Q",
            }
        ),
        "p_b = (<s> - <s0>)/(<s> + 1), first-order error propagation with <s> and <s0> taken as independent; \
         negative values are kept and flagged."
            .into(),
        format!(
            "Collapse: {} log-spaced bins over the range of the trial variable, mean |Δ(<s>/<s0>)| over all pairs in a bin, \
             bins with < 2 points dropped, mean over bins; at least {} filled bins required (else 'insufficient', never 0). \
             Grids: β {}, α {}, γ (of E_k) {}.",
            opts.collapse_bins,
            opts.collapse_min_filled_bins,
            g(&opts.beta_grid),
            g(&opts.alpha_grid),
            g(&opts.energy_gamma_grid)
        ),
        "The E_k^γ scan: with one variable, log-spaced bins over its own range put each point in the same bin for \
         every γ > 0, so that score cannot depend on γ; a flat scan is reported as having no minimum."
            .into(),
        "k1, k2 (and p1, p2): weighted fit of ln<s> (ln<s0>) vs D^2. Power laws: weighted fit of ln y vs ln x.".into(),
    ]
}
