//! The result tables, built once and written as CSV, JSON (an array of
//! objects) and, by `report`, HTML. A missing value is an empty CSV cell and
//! a JSON `null`; the row's `warning` column says why.

use crate::collapse::Scan;
use crate::findings::AnalysisReport;
use crate::fit::LinearFit;
pub use crate::table::{num, with_error, Cell, Column, Table};
use anyhow::{Context, Result};
use std::fs;
use std::path::Path;

fn text(s: impl Into<String>) -> Cell {
    Cell::Text(s.into())
}

fn joined(w: &[String]) -> Cell {
    Cell::Text(w.join("; "))
}

fn line_cells(f: Option<&LinearFit>) -> Vec<Cell> {
    vec![
        num(f.map(|f| f.a)),
        num(f.and_then(|f| f.sigma_a)),
        num(f.map(|f| f.b)),
        num(f.and_then(|f| f.sigma_b)),
        num(f.and_then(|f| f.cov_ab)),
        num(f.and_then(|f| f.chi2_red())),
    ]
}

pub fn series_table(r: &AnalysisReport) -> Table {
    let mut t = Table::new(
        "series",
        &[
            "path",
            "outlet",
            "gravity",
            // The contact at this gravity: series alike in both are the
            // same physics (docs/gravity.md).
            "softness",
            "restitution",
            "n",
            "n_rows",
            "n_transient_excluded",
            "mean_size",
            // Within the fills; then the error every fit uses, across them
            // (docs/analysis.md, "Errors across fills").
            "mean_size_sem",
            "mean_size_error",
            // About 0 when successive avalanches are independent, as the
            // standard errors assume.
            "size_lag1_correlation",
            // The fills (replicas, pooled runs) and the p-values of their
            // agreement in <s> and E_k: a small one says a fill's state
            // lasts, and the errors are too small.
            "fills",
            "fills_size_p",
            "fills_energy_p",
            // The factors on the within-fill errors (the Birge ratio where
            // it exceeds 1).
            "fills_size_scale",
            "fills_flow_scale",
            "fills_energy_scale",
            "n_flowing",
            "flow_rate_per_s",
            "flow_rate_per_s_err",
            "flow_rate_per_s_error",
            "flow_rate_per_tau",
            "flow_rate_per_tau_err",
            "flow_rate_per_tau_error",
            "kinetic_energy_mm2_s2",
            "kinetic_energy_mm2_s2_err",
            "kinetic_energy_mm2_s2_error",
            "rotational_energy_mm2_s2",
            "pile_energy_mm2_s2",
            "arch_not_found",
            // The arch that stopped the avalanches: its mean grains, within
            // and across fills.
            "arch_grains",
            "arch_grains_sem",
            "arch_grains_error",
            "geometric_p",
            "chi2",
            "chi2_dof",
            "chi2_p_value",
            "ks_distance",
            "s0",
            "s0_err",
            "p0",
            "p0_err",
            "p_b",
            "p_b_err",
            // The cost in grain-steps (as reproducible as the physics); the
            // wall time is in analysis.json only, so that the tables of the
            // same results are the same bytes wherever they ran.
            "grain_steps",
            // The settled pile before opening (m g / d, replica means).
            "outlet_pressure",
            "bottom_pressure",
            "weight_per_width",
            // Empty for a finished series; the avalanches planned for one
            // still running (`--partial`), whose numbers are interim.
            "planned_avalanches",
            "warning",
            // The pile's rest after the last passage (tau), within and
            // across fills, and the clog threshold (m g d, replica mean).
            "rest_tau",
            "rest_tau_sem",
            "rest_tau_error",
            "clog_threshold",
        ],
    );
    for s in &r.series {
        let g = s.geometric.as_ref();
        t.push(vec![
            text(s.path.clone()),
            num(Some(s.outlet)),
            num(Some(s.gravity)),
            num(s.softness),
            num(s.restitution),
            Cell::Int(s.n),
            Cell::Int(s.n_rows),
            Cell::Int(s.n_transient_excluded),
            num(s.mean_size),
            num(s.mean_size_sem),
            num(s.mean_size_error),
            num(s.size_lag1_correlation),
            Cell::Int(s.fills),
            num(s.fills_size_p),
            num(s.fills_energy_p),
            num(s.fills_size_scale),
            num(s.fills_flow_scale),
            num(s.fills_energy_scale),
            Cell::Int(s.n_flowing),
            num(s.flow_rate_per_s),
            num(s.flow_rate_per_s_err),
            num(s.flow_rate_per_s_error),
            num(s.flow_rate_per_tau),
            num(s.flow_rate_per_tau_err),
            num(s.flow_rate_per_tau_error),
            num(s.kinetic_energy_mm2_s2),
            num(s.kinetic_energy_mm2_s2_err),
            num(s.kinetic_energy_mm2_s2_error),
            num(s.rotational_energy_mm2_s2),
            num(s.pile_energy_mm2_s2),
            Cell::Int(s.arch_not_found),
            num(s.arch_grains),
            num(s.arch_grains_sem),
            num(s.arch_grains_error),
            num(g.map(|g| g.p)),
            num(g.and_then(|g| g.chi2)),
            num(g.and_then(|g| g.dof).map(|d| d as f64)),
            num(g.and_then(|g| g.p_value)),
            num(g.map(|g| g.ks_distance)),
            num(s.s0),
            num(s.s0_err),
            num(s.p0),
            num(s.p0_err),
            num(s.p_b),
            num(s.p_b_err),
            num(s.grain_steps.map(|g| g as f64)),
            num(s.pile.outlet_pressure),
            num(s.pile.bottom_pressure),
            num(s.pile.weight_per_width),
            num(s.unfinished.map(|p| p as f64)),
            joined(&s.warnings),
            num(s.rest_tau),
            num(s.rest_tau_sem),
            num(s.rest_tau_error),
            num(s.clog_threshold),
        ]);
    }
    t
}

pub fn histogram_table(r: &AnalysisReport) -> Table {
    let mut t = Table::new(
        "histograms",
        &["outlet", "gravity", "size", "count", "expected_geometric"],
    );
    for s in &r.series {
        let p = s.geometric.as_ref().map(|g| g.p);
        for &(size, count) in &s.histogram {
            let expected = p.map(|p| s.n as f64 * p.powf(size as f64) * (1.0 - p));
            t.push(vec![
                num(Some(s.outlet)),
                num(Some(s.gravity)),
                Cell::Int(size as usize),
                Cell::Int(count as usize),
                num(expected),
            ]);
        }
    }
    t
}

pub fn limits_table(r: &AnalysisReport) -> Table {
    let mut t = Table::new(
        "limit_sizes",
        &[
            "outlet",
            "points_gamma",
            "a",
            "a_err",
            "b",
            "b_err",
            "cov_ab",
            "chi2_red_gamma",
            "s0_gamma",
            "s0_gamma_err",
            "points_flow",
            "c",
            "c_err",
            "d",
            "d_err",
            "cov_cd",
            "chi2_red_flow",
            "s0_flow",
            "s0_flow_err",
            "methods_differ",
            "s0_used",
            "s0_used_err",
            "warning",
        ],
    );
    for l in &r.limits {
        let mut row = vec![num(Some(l.outlet)), Cell::Int(l.points_gamma)];
        row.extend(line_cells(l.fit_gamma.as_ref()));
        row.extend([
            num(l.s0_gamma),
            num(l.s0_gamma_err),
            Cell::Int(l.points_flow),
        ]);
        row.extend(line_cells(l.fit_flow.as_ref()));
        row.extend([
            num(l.s0_flow),
            num(l.s0_flow_err),
            Cell::Bool(l.methods_differ),
            num(l.s0),
            num(l.s0_err),
            joined(&l.warnings),
        ]);
        t.push(row);
    }
    t
}

pub fn scan_table(s: &Scan) -> Table {
    let mut t = Table::new(
        &format!("collapse_scan_{}", s.name),
        &[s.parameter.as_str(), "score", "filled_bins", "status"],
    );
    for (v, sc) in s.grid.iter().zip(&s.scores) {
        t.push(vec![
            num(Some(*v)),
            num(sc.score),
            Cell::Int(sc.filled_bins),
            text(if sc.score.is_some() {
                "ok"
            } else {
                "insufficient"
            }),
        ]);
    }
    t
}

pub fn collapse_summary_table(r: &AnalysisReport) -> Table {
    let mut t = Table::new(
        "collapse",
        &[
            "scan",
            "parameter",
            "variable",
            "points",
            "best_value",
            "best_score",
            "interior_minimum",
            "flat",
            "minimum_at",
        ],
    );
    for s in r.scans() {
        t.push(vec![
            text(s.name.clone()),
            text(s.parameter.clone()),
            text(s.variable.clone()),
            Cell::Int(s.points),
            num(s.best.map(|b| b.0)),
            num(s.best.map(|b| b.1)),
            Cell::Bool(Some(s.interior_minimum)),
            Cell::Bool(Some(s.flat)),
            text(s.minima_text()),
        ]);
    }
    t
}

pub fn k_table(r: &AnalysisReport) -> Table {
    let mut t = Table::new(
        "k_fits",
        &[
            "fit",
            "gravity",
            "points",
            "k1",
            "k1_err",
            "k2",
            "k2_err",
            "cov_lnk1_k2",
            "chi2_red",
            "warning",
        ],
    );
    for (fit, k) in r
        .k_fits
        .per_gravity
        .iter()
        .map(|k| ("k", k))
        .chain([("s0 (p1, p2)", &r.k_fits.s0)])
    {
        let l = k.law.as_ref();
        t.push(vec![
            text(fit),
            num(k.gravity),
            Cell::Int(k.points),
            num(l.map(|l| l.prefactor)),
            num(l.and_then(|l| l.prefactor_err)),
            num(l.map(|l| l.rate)),
            num(l.and_then(|l| l.rate_err)),
            num(l.and_then(|l| l.line.cov_ab)),
            num(l.and_then(|l| l.line.chi2_red())),
            joined(&k.warnings),
        ]);
    }
    t
}

pub fn scalings_table(r: &AnalysisReport) -> Table {
    let mut t = Table::new(
        "scalings",
        &[
            "relation",
            "group",
            "points",
            "exponent",
            "exponent_err",
            "prefactor",
            "prefactor_err",
            "chi2_red",
            "expected_exponent",
            "deviation_sigma",
            "warning",
        ],
    );
    for s in &r.scalings {
        let l = s.law.as_ref();
        let dev = match (l, s.expected_exponent) {
            (Some(l), Some(e)) => l
                .exponent_err
                .filter(|v| *v > 0.0)
                .map(|err| (l.exponent - e) / err),
            _ => None,
        };
        t.push(vec![
            text(s.relation.clone()),
            text(s.group.clone()),
            Cell::Int(s.points),
            num(l.map(|l| l.exponent)),
            num(l.and_then(|l| l.exponent_err)),
            num(l.map(|l| l.prefactor)),
            num(l.and_then(|l| l.prefactor_err)),
            num(l.and_then(|l| l.line.chi2_red())),
            num(s.expected_exponent),
            num(dev),
            joined(&s.warnings),
        ]);
    }
    t
}

/// The study's claims, tested ([`crate::claims`]).
pub fn claims_table(r: &AnalysisReport) -> Table {
    let mut t = Table::new(
        "claims",
        &["claim", "value", "error", "expected", "verdict", "detail"],
    );
    for c in crate::claims::claims(r) {
        t.push(vec![
            text(c.claim),
            num(c.value),
            num(c.error),
            text(c.expected),
            text(c.verdict.as_str()),
            text(c.detail),
        ]);
    }
    t
}

/// The claims as a markdown table (`claims.md`), for docs/results.md.
pub fn claims_markdown(r: &AnalysisReport) -> String {
    let mut s =
        String::from("| claim | number | expected | verdict | how |\n|---|---|---|---|---|\n");
    for c in crate::claims::claims(r) {
        let number = match (c.value, c.error) {
            (Some(v), None) if v.fract() == 0.0 => format!("{v}"),
            (v, e) => with_error(v, e),
        };
        s += &format!(
            "| {} | {number} | {} | {} | {} |\n",
            c.claim,
            c.expected,
            c.verdict.as_str(),
            c.detail
        );
    }
    s
}

/// Every table of the study in markdown (`tables.md`), one section a
/// question, for docs/results.md (`scripts/results.sh` copies it there).
pub fn tables_markdown(r: &AnalysisReport) -> String {
    let series = series_table(r).markdown(&[
        Column("D", "outlet", None),
        Column("Γ", "gravity", None),
        Column("n", "n", None),
        Column("fills", "fills", None),
        Column("<s>", "mean_size", Some("mean_size_error")),
        Column("Q (1/s)", "flow_rate_per_s", Some("flow_rate_per_s_error")),
        Column(
            "E_k (mm²/s²)",
            "kinetic_energy_mm2_s2",
            Some("kinetic_energy_mm2_s2_error"),
        ),
        Column("arch grains", "arch_grains", Some("arch_grains_error")),
        Column("p_b", "p_b", Some("p_b_err")),
        Column("n(s) geometric, p", "chi2_p_value", None),
    ]);
    let limits = limits_table(r).markdown(&[
        Column("D", "outlet", None),
        Column("points", "points_gamma", None),
        Column("slope of ln <s> on Γ^0.5", "b", Some("b_err")),
        Column("<s0> (Γ → 0)", "s0_gamma", Some("s0_gamma_err")),
        Column("chi²/dof", "chi2_red_gamma", None),
        Column("<s0> (Q → 0)", "s0_flow", Some("s0_flow_err")),
    ]);
    let k = k_table(r).markdown(&[
        Column("fit", "fit", None),
        Column("Γ", "gravity", None),
        Column("points", "points", None),
        Column("k1 (p1)", "k1", Some("k1_err")),
        Column("k2 (p2)", "k2", Some("k2_err")),
        Column("chi²/dof", "chi2_red", None),
    ]);
    let scalings = scalings_table(r).markdown(&[
        Column("relation", "relation", None),
        Column("group", "group", None),
        Column("points", "points", None),
        Column("exponent", "exponent", Some("exponent_err")),
        Column("expected", "expected_exponent", None),
        Column("off by (σ)", "deviation_sigma", None),
        Column("chi²/dof", "chi2_red", None),
    ]);
    let collapse = collapse_summary_table(r).markdown(&[
        Column("scan", "scan", None),
        Column("variable", "variable", None),
        Column("points", "points", None),
        Column("best value", "best_value", None),
        Column("lowest score at", "minimum_at", None),
        Column("score", "best_score", None),
        Column("interior minimum", "interior_minimum", None),
    ]);
    format!(
        "### Per point (figures 2, 3, 4, 8, 9, 10 to 14)\n\n{series}\n\
         ### The limit size (figures 2 and 6)\n\n{limits}\n\
         ### Size against outlet: k1 exp(k2 D²) per Γ, and p1 exp(p2 D²) for <s0> (figures 6 and 7)\n\n{k}\n\
         ### Flow and energy scalings (figures 4c, 10 to 13)\n\n{scalings}\n\
         ### The collapse (figure 5)\n\n{collapse}\n\
         ### The claims\n\n{}",
        claims_markdown(r)
    )
}

/// Writes every table as CSV and JSON (scans as CSV, and all of them in
/// `collapse.json`). Returns the file names.
pub fn write_tables(r: &AnalysisReport, dir: &Path) -> Result<Vec<String>> {
    let mut files = Vec::new();
    let with_json = [
        series_table(r),
        limits_table(r),
        k_table(r),
        scalings_table(r),
        histogram_table(r),
        collapse_summary_table(r),
        claims_table(r),
    ];
    for t in &with_json {
        t.write_csv(&dir.join(format!("{}.csv", t.name)))?;
        let path = dir.join(format!("{}.json", t.name));
        fs::write(&path, serde_json::to_string_pretty(&t.to_json())?)
            .with_context(|| format!("cannot write {}", path.display()))?;
        files.push(format!("{}.csv", t.name));
        files.push(format!("{}.json", t.name));
    }
    for (name, text) in [
        ("claims.md", claims_markdown(r)),
        ("tables.md", tables_markdown(r)),
    ] {
        let path = dir.join(name);
        fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        files.push(name.into());
    }
    for s in r.scans() {
        let t = scan_table(s);
        t.write_csv(&dir.join(format!("{}.csv", t.name)))?;
        files.push(format!("{}.csv", t.name));
    }
    Ok(files)
}
