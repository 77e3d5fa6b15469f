//! The analysis of a sweep directory, from its series folders to every
//! report (docs/model.md §5–§7): [`analyze`] reads the folders (`input`),
//! groups a sweep with variants by variant, builds each set's
//! [`AnalysisReport`] (`stats`, `study`), compares the variants with the
//! baseline (`sensitivity`) and writes the tables, figures, `report.html`
//! and `analysis.json` of each.

use crate::figures;
use crate::findings::{AnalysisReport, VariantLink};
use crate::input::{self, SeriesData};
use crate::options::{methods, AnalysisOptions};
use crate::plot;
use crate::report;
use crate::sensitivity::{self, replicates};
use crate::stats::{self, SeriesResult};
use crate::study;
use crate::tables;
use anyhow::{anyhow, bail, Context, Result};
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The analysis stopped when asked to, between two of its steps.
#[derive(Debug)]
pub struct Interrupted {
    /// Whether some of its files were written before it stopped (each
    /// file is whole; the others are an earlier analysis' or absent).
    pub written: bool,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.written {
            true => write!(
                f,
                "interrupted: the analysis folder holds part of this analysis"
            ),
            false => write!(f, "interrupted: nothing written"),
        }
    }
}

impl std::error::Error for Interrupted {}

/// Where an analysis stands: whether it is asked to stop, and whether it
/// has written anything yet.
struct Progress<'a> {
    stop: &'a AtomicBool,
    written: bool,
}

impl Progress<'_> {
    /// Stop here if asked to.
    fn check(&self) -> Result<()> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(Interrupted {
                written: self.written,
            }
            .into());
        }
        Ok(())
    }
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

/// Removes the analyses in `variants/` of variants this analysis does not
/// write (left by an earlier one: a variant read then with `--partial`, or
/// one since removed from the sweep), so that no stale table is read as
/// current. Only folders holding an `analysis.json` are removed: they are
/// this analysis' own output, regenerated from the series.
fn remove_stale_variants(dir: &Path, groups: &[(String, Vec<SeriesData>)]) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let current = groups
            .iter()
            .any(|g| path.file_name() == Some(g.0.as_ref()));
        if !current && path.join("analysis.json").is_file() {
            std::fs::remove_dir_all(&path)
                .with_context(|| format!("cannot remove the stale analysis {}", path.display()))?;
        }
    }
    Ok(())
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
    let partial = |p: &Path| silo_results::layout::finished_name(p).is_some();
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
    analyze_until(sweep_dir, opts, &AtomicBool::new(false))
}

/// [`analyze`], stopping with [`Interrupted`] between two of its steps
/// (reading, each report's figures and tables) once `stop` is raised.
pub fn analyze_until(
    sweep_dir: &Path,
    opts: &AnalysisOptions,
    stop: &AtomicBool,
) -> Result<AnalysisReport> {
    let mut at = Progress {
        stop,
        written: false,
    };
    let mut warnings = Vec::new();
    let data = input::load_sweep(sweep_dir, opts.unfinished, &mut warnings)?;
    at.check()?;
    if data.is_empty() {
        bail!(
            "no usable series below {} (a series folder holds summary.json and avalanches.csv, at most {} levels down){}",
            sweep_dir.display(),
            input::MAX_DEPTH,
            if warnings.is_empty() { String::new() } else { format!(": {}", warnings.join("; ")) }
        );
    }
    let partial = count_partial(sweep_dir);
    let read = data.iter().filter(|d| d.unfinished.is_some()).count();
    if read > 0 {
        warnings.push(format!(
            "{read} unfinished series (*.partial folders) included: their results are interim"
        ));
    }
    if partial > read {
        warnings.push(match opts.unfinished {
            true => format!("{} unfinished series (*.partial folders) not read: not begun (no replica log yet) or skipped as said above", partial - read),
            false => format!("{partial} unfinished series (*.partial folders) not analysed (--partial includes them)"),
        });
    }
    let output_dir = sweep_dir.join("analysis");
    let named = opts.baseline != sensitivity::BASELINE;
    if !data
        .iter()
        .any(|d| variant_of(sweep_dir, &d.rel_path).is_some())
    {
        if named {
            bail!(
                "{}{}: {} is a sweep without variants, so there is nothing to compare with it",
                opts.baseline_given_as,
                opts.baseline,
                sweep_dir.display()
            );
        }
        let mut report = build_report(sweep_dir, &output_dir, &data, opts, warnings, None);
        write_report(&mut report, opts, &mut at)?;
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
    let baseline = opts.baseline.clone();
    // A baseline named on the command line must be a variant of this sweep
    // (finished or not); the default one may still be to come.
    let series_dir = match sweep_dir.file_name().is_some_and(|n| n == "series") {
        true => sweep_dir.to_path_buf(),
        false => sweep_dir.join("series"),
    };
    if named && !groups.iter().any(|g| g.0 == baseline) && !series_dir.join(&baseline).is_dir() {
        bail!(
            "{}{baseline}: no variant of that name in {} (its variants: {})",
            opts.baseline_given_as,
            series_dir.display(),
            groups
                .iter()
                .map(|g| g.0.as_str())
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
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
    at.check()?;
    remove_stale_variants(&output_dir.join("variants"), &groups)?;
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
        at.check()?;
        write_report(&mut r, opts, &mut at).with_context(|| format!("variant {name}"))?;
        results.push(variant_result(name, &rel, &r));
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
            result: variant_result(&label, ".", &r),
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
    results.insert(0, variant_result(&baseline, ".", &report));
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
    at.check()?;
    write_report(&mut report, opts, &mut at)?;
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
fn write_report(
    report: &mut AnalysisReport,
    opts: &AnalysisOptions,
    at: &mut Progress,
) -> Result<()> {
    let output_dir = report.output_dir.clone();
    fs::create_dir_all(&output_dir)
        .with_context(|| format!("cannot create {}", output_dir.display()))?;
    at.written = true;
    let mut files = tables::write_tables(report, &output_dir)?;
    if opts.figures {
        at.check()?;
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
    at.check()?;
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

/// The numbers of one variant that the comparison uses, from its own analysis.
fn variant_result(name: &str, report_dir: &str, r: &AnalysisReport) -> sensitivity::VariantResult {
    sensitivity::variant_result(name, report_dir, &r.series, &r.limits, &r.scalings)
}
