//! silo-analysis: reads the result files of a sweep of silo-clogging series
//! and writes every table and figure of the study (MODEL.md §5–§7).
//!
//! It never runs a simulation. [`analyze`] finds the series folders below a
//! sweep directory, recomputes each series' statistics from its
//! `avalanches.csv`, performs the cross-series analysis and writes
//! `DIR/analysis/` (CSV and JSON tables, SVG and PNG figures, `report.html`).
//!
//! A sweep with variants (`DIR/series/<variant>/D3_G0.1/`) is analysed per
//! variant, never pooled: the baseline's analysis is `DIR/analysis/`, each
//! other variant's `DIR/analysis/variants/<variant>/`, and
//! [`sensitivity`] compares every variant with the baseline
//! (`DIR/analysis/sensitivity.{csv,json,svg,png}`).

pub mod collapse;
pub mod figures;
pub mod fit;
pub mod input;
pub mod plot;
pub mod report;
pub mod sensitivity;
pub mod stats;
pub mod study;
pub mod tables;

use anyhow::{anyhow, bail, Context, Result};
use collapse::Grid;
use input::SeriesData;
use sensitivity::{replicates, Sensitivity};
use serde::{Deserialize, Serialize};
use stats::SeriesResult;
use std::fs;
use std::path::{Path, PathBuf};
use study::{CollapseResults, KFits, LimitSize, ScalingFit};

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
    /// Multiply fit errors by `sqrt(chi2/dof)` when dof >= 1 (gnuplot's and
    /// scipy's default); otherwise errors follow from the data's error bars.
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
}

fn is_default_baseline(b: &str) -> bool {
    b == sensitivity::BASELINE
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
            baseline: sensitivity::BASELINE.into(),
            pool_replicates: true,
        }
    }
}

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
                "are scaled by sqrt(chi2/dof) when dof >= 1"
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

/// The variant of a series folder (relative to the sweep directory):
/// `series/<variant>/<series>`, or `<variant>/<series>` when the directory
/// analysed is itself a sweep's `series/`. `None`: not in a variant folder.
pub fn variant_of(sweep_dir: &Path, rel: &Path) -> Option<String> {
    let c: Vec<&str> = rel
        .components()
        .map(|c| c.as_os_str().to_str())
        .collect::<Option<_>>()?;
    let in_series = sweep_dir.file_name().is_some_and(|n| n == "series");
    match c.as_slice() {
        ["series", v, _] => Some(v.to_string()),
        [v, _] if in_series => Some(v.to_string()),
        _ => None,
    }
}

/// Unfinished series (`*.partial` folders) of a sweep, counted to say so.
fn count_partial(sweep_dir: &Path) -> usize {
    let list = |p: &Path| -> Vec<PathBuf> {
        fs::read_dir(p)
            .map(|r| {
                r.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.is_dir())
                    .collect()
            })
            .unwrap_or_default()
    };
    let partial = |p: &Path| p.to_str().is_some_and(|s| s.ends_with(".partial"));
    let series = sweep_dir.join("series");
    let mut n = 0;
    for e in list(&series) {
        if partial(&e) {
            n += 1;
        } else {
            n += list(&e).iter().filter(|p| partial(p)).count();
        }
    }
    n
}

/// Analyses the sweep in `sweep_dir` and writes `sweep_dir/analysis/`.
///
/// A sweep with variants is analysed per variant (see the crate's doc); the
/// report returned is the baseline's, with [`AnalysisReport::sensitivity`].
pub fn analyze(sweep_dir: &Path, opts: &AnalysisOptions) -> Result<AnalysisReport> {
    let mut warnings = Vec::new();
    let data = input::load_sweep(sweep_dir, &mut warnings)?;
    if data.is_empty() {
        bail!(
            "no usable series below {} (a series folder holds summary.json and avalanches.csv, at most {} levels down){}",
            sweep_dir.display(),
            input::MAX_DEPTH,
            if warnings.is_empty() { String::new() } else { format!(": {}", warnings.join("; ")) }
        );
    }
    let output_dir = sweep_dir.join("analysis");
    if !data
        .iter()
        .any(|d| variant_of(sweep_dir, &d.rel_path).is_some())
    {
        let mut report = build_report(sweep_dir, &output_dir, &data, opts, warnings, None);
        write_report(&mut report, opts)?;
        return Ok(report);
    }

    // Variants: group, analyse each on its own, compare with the baseline.
    let mut groups: Vec<(String, Vec<SeriesData>)> = Vec::new();
    for d in data {
        let Some(v) = variant_of(sweep_dir, &d.rel_path) else {
            warnings.push(format!(
                "series {} is not in a variant folder (series/<variant>/<series>) of this sweep with variants: left out",
                d.rel_path.display()
            ));
            continue;
        };
        match groups.iter_mut().find(|g| g.0 == v) {
            Some(g) => g.1.push(d),
            None => groups.push((v, vec![d])),
        }
    }
    groups.sort_by(|a, b| a.0.cmp(&b.0));
    let partial = count_partial(sweep_dir);
    if partial > 0 {
        warnings.push(format!(
            "{partial} unfinished series (*.partial folders) not analysed"
        ));
    }
    let baseline = opts.baseline.clone();
    let base_data = groups
        .iter()
        .position(|g| g.0 == baseline)
        .map(|i| groups.remove(i).1)
        .unwrap_or_default();
    // The baseline's replicates, pooled with it (replicate=1 is its own
    // folder). They replicate the sweep's baseline, not another variant
    // chosen with --baseline.
    let mut replicate_runs: Vec<(String, Vec<SeriesData>)> = Vec::new();
    if opts.pool_replicates && baseline == sensitivity::BASELINE && !base_data.is_empty() {
        replicate_runs = groups
            .iter()
            .filter(|g| replicates::replicate_number(&g.0).is_some())
            .cloned()
            .collect();
        if !replicate_runs.is_empty() {
            replicate_runs.insert(0, (replicates::replicate_name(1), base_data.clone()));
            // Reported beside the other replicates.
            let at = groups
                .iter()
                .position(|g| replicates::replicate_number(&g.0).is_some())
                .unwrap_or(0);
            groups.insert(at, replicate_runs[0].clone());
        }
    }
    let mut results = Vec::new();
    let mut links = Vec::new();
    for (name, data) in &groups {
        let rel = format!("variants/{name}");
        let mut r = build_report(
            sweep_dir,
            &output_dir.join(&rel),
            data,
            opts,
            Vec::new(),
            Some(name.clone()),
        );
        write_report(&mut r, opts).with_context(|| format!("variant {name}"))?;
        results.push(sensitivity::variant_result(name, &rel, &r));
        links.push(VariantLink {
            name: name.clone(),
            dir: rel,
            series: r.series.len(),
            warnings: r.warnings.len(),
        });
    }
    if base_data.is_empty() {
        warnings.push(format!(
            "no finished series of the baseline (series/{baseline}/): the top-level tables and figures are empty; \
             each variant's own analysis is in variants/"
        ));
    }
    // Each replicate's reference: the pool of the others, analysed like a
    // variant but not written.
    let mut own = Vec::new();
    for (i, (name, _)) in replicate_runs.iter().enumerate() {
        let others: Vec<(String, Vec<SeriesData>)> = replicate_runs
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, m)| m.clone())
            .collect();
        let label = replicates::pool_label(others.iter().map(|m| m.0.as_str()));
        let data = replicates::pool(&others, &mut Vec::new());
        let r = build_report(sweep_dir, &output_dir, &data, opts, Vec::new(), None);
        own.push(sensitivity::OwnReference {
            variant: name.clone(),
            result: sensitivity::variant_result(&label, ".", &r),
            label,
        });
    }
    // The base configuration, for the values of the keys a variant leaves
    // alone: the config.toml of the sweep's own baseline (any of its series:
    // they differ only in the per-series keys), which variants are named
    // against even when another one is compared with (`--baseline`).
    let base_folder = if baseline == sensitivity::BASELINE {
        base_data.first()
    } else {
        groups
            .iter()
            .find(|g| g.0 == sensitivity::BASELINE)
            .and_then(|g| g.1.first())
    };
    let base_config: Option<toml::Value> = base_folder.and_then(|d| {
        let text = fs::read_to_string(sweep_dir.join(&d.rel_path).join("config.toml")).ok()?;
        toml::from_str(&text).ok()
    });
    let top_data = if replicate_runs.is_empty() {
        base_data
    } else {
        replicates::pool(&replicate_runs, &mut warnings)
    };
    let mut report = build_report(
        sweep_dir,
        &output_dir,
        &top_data,
        opts,
        warnings,
        Some(baseline.clone()),
    );
    results.insert(0, sensitivity::variant_result(&baseline, ".", &report));
    let mut sens = sensitivity::compare_variants_with(&baseline, results, own, opts.min_avalanches);
    sens.pooled = replicate_runs.iter().map(|m| m.0.clone()).collect();
    let base_value = |key: &str| -> Option<f64> {
        let mut v = base_config.as_ref()?;
        for part in key.split('.') {
            v = v.get(part)?;
        }
        v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
    };
    sens.levels = sensitivity::level_curves(&sens.variants, &baseline, &base_value);
    report.warnings.extend(sens.warnings.iter().cloned());
    for l in &links {
        if l.warnings > 0 {
            report.warnings.push(format!(
                "variant {}: {} warning(s), see {}/report.html",
                l.name, l.warnings, l.dir
            ));
        }
    }
    report.variant_reports = links;
    report.sensitivity = Some(sens);
    write_report(&mut report, opts)?;
    Ok(report)
}

/// The per-series and cross-series analysis of one set of series (a flat
/// sweep, or one variant); nothing is written.
fn build_report(
    sweep_dir: &Path,
    output_dir: &Path,
    data: &[SeriesData],
    opts: &AnalysisOptions,
    mut warnings: Vec<String>,
    variant: Option<String>,
) -> AnalysisReport {
    let mut series: Vec<SeriesResult> = data
        .iter()
        .map(|d| stats::compute_series(d, opts.include_transients, opts.min_avalanches))
        .collect();
    series.sort_by(|a, b| {
        a.outlet
            .total_cmp(&b.outlet)
            .then(a.gravity.total_cmp(&b.gravity))
    });
    for w in series.windows(2) {
        if study::same(w[0].outlet, w[1].outlet) && study::same(w[0].gravity, w[1].gravity) {
            warnings.push(format!(
                "{}: two series ({} and {}) have the same parameters; both are used as separate points",
                w[0].label(),
                w[0].path,
                w[1].path
            ));
        }
    }

    let limits = study::limit_sizes(&series, opts);
    study::apply_limits(&mut series, &limits);
    let k_fits = study::k_fits(&series, &limits, opts);
    let scalings = study::scalings(&series, opts);
    let collapse = study::collapse_scans(&series, opts);

    for s in &series {
        warnings.extend(
            s.warnings
                .iter()
                .map(|w| format!("{} [{}]: {w}", s.label(), s.path)),
        );
    }
    warnings.extend(limits.iter().flat_map(|l| l.warnings.iter().cloned()));
    warnings.extend(
        k_fits
            .per_gravity
            .iter()
            .chain([&k_fits.s0])
            .flat_map(|k| k.warnings.iter().cloned()),
    );
    warnings.extend(scalings.iter().flat_map(|s| s.warnings.iter().cloned()));
    warnings.extend(collapse.warnings.iter().cloned());

    AnalysisReport {
        sweep_dir: sweep_dir.to_path_buf(),
        output_dir: output_dir.to_path_buf(),
        options: opts.clone(),
        methods: methods(opts),
        series,
        limits,
        collapse,
        k_fits,
        scalings,
        warnings,
        files: Vec::new(),
        variant,
        variant_reports: Vec::new(),
        sensitivity: None,
    }
}

/// Writes a report's tables, figures, `report.html` and `analysis.json`
/// into its `output_dir`, and the sensitivity outputs if it has them.
fn write_report(report: &mut AnalysisReport, opts: &AnalysisOptions) -> Result<()> {
    let output_dir = report.output_dir.clone();
    fs::create_dir_all(&output_dir)
        .with_context(|| format!("cannot create {}", output_dir.display()))?;
    let mut files = tables::write_tables(report, &output_dir)?;
    if opts.figures {
        let (figs, fig_warnings) = figures::write_figures(report, &output_dir)?;
        files.extend(figs);
        report.warnings.extend(fig_warnings);
    }
    if let Some(s) = &report.sensitivity {
        let t = sensitivity::table(s);
        let csv = output_dir.join("sensitivity.csv");
        t.write_csv(&csv)?;
        let json = output_dir.join("sensitivity.json");
        fs::write(&json, serde_json::to_string_pretty(s)?)
            .with_context(|| format!("cannot write {}", json.display()))?;
        files.push("sensitivity.csv".into());
        files.push("sensitivity.json".into());
        if !s.levels.is_empty() {
            let t = sensitivity::levels_table(&s.levels);
            t.write_csv(&output_dir.join("sensitivity_levels.csv"))?;
            files.push("sensitivity_levels.csv".into());
        }
        if opts.figures {
            let mut figs = vec![sensitivity::figure(s)];
            figs.extend(sensitivity::levels_figures(&s.levels));
            for f in &figs {
                files.extend(
                    plot::write_figure(f, &output_dir)
                        .map_err(|e| anyhow!("{}: {e:#}", output_dir.display()))?,
                );
            }
        }
    }
    files.push("report.html".into());
    files.push("analysis.json".into());
    report.files = files;
    report::write_html(report, &output_dir.join("report.html"))?;
    let json = serde_json::to_string_pretty(&report)?;
    fs::write(output_dir.join("analysis.json"), json).with_context(|| {
        format!(
            "cannot write {}",
            output_dir.join("analysis.json").display()
        )
    })?;
    Ok(())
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

    /// A plain-text summary for the terminal.
    pub fn summary_table(&self) -> String {
        report::summary_table(self)
    }
}
