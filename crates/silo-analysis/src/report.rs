//! `report.html` (one offline page: laws, tables, figures, options,
//! warnings) and the terminal summary.

use crate::figures;
use crate::findings::AnalysisReport;
use crate::fit::{ExpLaw, LinearFit};
use crate::plot::Figure;
use crate::sensitivity;
use crate::study;
use crate::table::{Cell, Table};
use crate::tables;
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

/// `value ± error` with the error to two significant digits and the value
/// to the same decimal place; scientific notation for very large or small
/// numbers.
pub fn fmt_pm(v: f64, e: Option<f64>) -> String {
    match e.filter(|e| e.is_finite() && *e > 0.0) {
        None => fmt_val(v),
        Some(e) => {
            let mag = v.abs().max(e);
            if !(1e-3..1e6).contains(&mag) {
                let p = mag.log10().floor();
                let s = 10f64.powf(p);
                let digits = (p - e.log10().floor() + 1.0).clamp(0.0, 8.0) as usize;
                format!("({:.*} ± {:.*})e{}", digits, v / s, digits, e / s, p as i64)
            } else {
                let digits = (1.0 - e.log10().floor()).clamp(0.0, 10.0) as usize;
                format!("{v:.digits$} ± {e:.digits$}")
            }
        }
    }
}

/// A value alone with 4 significant digits.
pub fn fmt_val(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        format!("{v:.3e}")
    } else {
        let digits = (3.0 - a.log10().floor()).clamp(0.0, 10.0) as usize;
        format!("{v:.digits$}")
    }
}

fn opt_pm(v: Option<f64>, e: Option<f64>) -> String {
    v.map(|v| fmt_pm(v, e)).unwrap_or_else(|| "–".into())
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A figure in the report: its SVG, title and caption, and links to both files.
fn html_figure(f: &Figure, h: &mut String) {
    let _ = writeln!(
        h,
        "<figure id=\"{0}\"><img src=\"{0}.svg\" alt=\"{1}\"><figcaption><b>{1}.</b> {2} \
         [<a href=\"{0}.svg\">SVG</a>, <a href=\"{0}.png\">PNG</a>]</figcaption></figure>",
        f.stem,
        esc(&f.title),
        esc(&f.caption)
    );
}

fn chi(f: &LinearFit) -> String {
    f.chi2_red()
        .map(|c| format!(", χ²/dof = {c:.2}"))
        .unwrap_or_default()
}

/// A softness or restitution to 3 significant digits: `1e6`, `1.02e5`,
/// `0.058`.
fn short_number(v: f64) -> String {
    let s = format!("{v:.2e}");
    let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
    match exp.parse::<i32>().unwrap_or(0) {
        0 => mantissa.to_string(),
        -3..=-1 => {
            let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
            let t = format!("{v:.digits$}");
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        }
        e => format!("{mantissa}e{e}"),
    }
}

/// What the grains' softness `kappa = k_n d / (m Gamma g)` does across
/// the series' gravities, in one sentence (docs/gravity.md): gravity acts
/// on the model only through it and the numerics. `None` when no series
/// records it. An unfinished series (`--partial`) has no summary yet, and
/// one written before the contact was recorded has none in it: the
/// sentence then speaks of the series that record it, and counts the rest.
pub fn softness_line(r: &AnalysisReport) -> Option<String> {
    use crate::stats::SeriesResult;
    let known: Vec<&SeriesResult> = r.series.iter().filter(|s| s.softness.is_some()).collect();
    let first = *known.first()?;
    let unknown = r.series.len() - known.len();
    let (every, unrecorded) = match unknown {
        0 => ("in every series", String::new()),
        n => (
            "in every series that records it",
            format!(
                " {n} of the {} series record{} no contact (unfinished, or written before it was recorded).",
                r.series.len(),
                if n == 1 { "s" } else { "" }
            ),
        ),
    };
    // Over-damped contacts (no restitution) rank as e = 0.
    let by = |f: fn(&SeriesResult) -> f64| {
        let order = |a: &&SeriesResult, b: &&SeriesResult| f(a).total_cmp(&f(b));
        let series = || known.iter().copied();
        (
            series().min_by(order).unwrap_or(first),
            series().max_by(order).unwrap_or(first),
        )
    };
    let (softest, stiffest) = by(|s| s.softness.unwrap_or(f64::NAN));
    let (least, most) = by(|s| s.restitution.unwrap_or(0.0));
    let kappa = |s: &SeriesResult| short_number(s.softness.unwrap_or(f64::NAN));
    let e = |s: &SeriesResult| {
        s.restitution
            .map_or("over-damped".to_string(), short_number)
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    let one_kappa = close(softest.softness?, stiffest.softness?);
    let one_e = match (least.restitution, most.restitution) {
        (Some(a), Some(b)) => close(a, b),
        (a, b) => a == b,
    };
    let restitution = if one_e {
        // "that records it" is said once, after the softness.
        match unknown {
            0 => format!("restitution {} in every series", e(first)),
            _ => format!("restitution {}", e(first)),
        }
    } else {
        format!(
            "restitution from {} (Γ = {}) to {} (Γ = {})",
            e(least),
            least.gravity,
            e(most),
            most.gravity
        )
    };
    let many_gravities = known.iter().any(|s| !study::same(s.gravity, first.gravity));
    let line = if !one_kappa {
        format!(
            "Softness κ = k_n d/(m Γ g) from {} (Γ = {}) to {} (Γ = {}), {restitution}: grains under a \
             heavier load are softer, so a change of <s> with Γ is in part a softness effect; series of \
             equal softness and restitution are the same physics at any Γ (docs/gravity.md).",
            kappa(stiffest),
            stiffest.gravity,
            kappa(softest),
            softest.gravity
        )
    } else if many_gravities && one_e {
        format!(
            "Softness κ = k_n d/(m Γ g) = {} {every}, {restitution}: the contacts scale with the \
             weight, so these series differ only in their numerics (docs/gravity.md).",
            kappa(first)
        )
    } else {
        format!(
            "Softness κ = k_n d/(m Γ g) = {} {every}, {restitution} (docs/gravity.md).",
            kappa(first)
        )
    };
    Some(line + &unrecorded)
}

/// The fitted laws in words, one line each.
pub fn laws(r: &AnalysisReport) -> Vec<String> {
    let mut out = Vec::new();
    // "D = 3: ln<s> = a ± σ + (b ± σ) Γ^0.5, χ²/dof = c  ⇒  <s0> = v ± σ".
    let ln_s_law = |outlet: f64, f: &LinearFit, x: &str, limit: &str, value: String| {
        format!(
            "D = {outlet}: ln<s> = {} + ({}) {x}{}  ⇒  {limit} = {value}",
            fmt_pm(f.a, f.sigma_a),
            fmt_pm(f.b, f.sigma_b),
            chi(f),
        )
    };
    for l in &r.limits {
        if let Some(f) = &l.fit_gamma {
            let s0 = opt_pm(l.s0_gamma, l.s0_gamma_err);
            out.push(ln_s_law(l.outlet, f, "Γ^0.5", "<s0>", s0));
        }
        if let Some(f) = &l.fit_flow {
            let differs = if l.methods_differ == Some(true) {
                "  (differs from the Γ → 0 value)"
            } else {
                ""
            };
            let s0 = opt_pm(l.s0_flow, l.s0_flow_err) + differs;
            out.push(ln_s_law(l.outlet, f, "Q·s", "<s0>(Q→0)", s0));
        }
    }
    // "Γ = 0.1: <s> = k1 ± σ exp((k2 ± σ) D²), χ²/dof = c".
    let exp_law = |y: &str, l: &ExpLaw| {
        format!(
            "{y} = {} exp(({}) D²){}",
            fmt_pm(l.prefactor, l.prefactor_err),
            fmt_pm(l.rate, l.rate_err),
            chi(&l.line)
        )
    };
    for k in &r.k_fits.per_gravity {
        if let (Some(g), Some(l)) = (k.gravity, &k.law) {
            out.push(format!("Γ = {g}: {}", exp_law("<s>", l)));
        }
    }
    if let Some(l) = &r.k_fits.s0.law {
        out.push(exp_law("<s0>", l));
    }
    for s in &r.scalings {
        if let Some(l) = &s.law {
            let x = s
                .relation
                .split(" vs ")
                .nth(1)
                .unwrap_or("x")
                .replace("Gamma", "Γ");
            let y = s.relation.split(" vs ").next().unwrap_or("y");
            let expect = s
                .expected_exponent
                .map(|e| format!(" (Beverloo: {e})"))
                .unwrap_or_default();
            out.push(format!(
                "{} ({}): {y} = {} ({x})^({}){}{expect}",
                s.relation.replace("Gamma", "Γ"),
                s.group,
                fmt_pm(l.prefactor, l.prefactor_err),
                fmt_pm(l.exponent, l.exponent_err),
                chi(&l.line)
            ));
        }
    }
    for s in r.scans() {
        let best = match s.best {
            Some((v, sc)) if s.minima.len() > 1 => format!(
                "minimum at {} = {v} (score {}; tied at {})",
                s.symbol(),
                fmt_val(sc),
                s.minima_text()
            ),
            Some((v, sc)) => format!("minimum at {} = {v} (score {})", s.symbol(), fmt_val(sc)),
            None => "no grid value has enough filled bins".into(),
        };
        let interior = if s.flat {
            "flat: no minimum"
        } else if s.interior_minimum {
            "interior minimum"
        } else {
            "minimum at the edge of the grid"
        };
        out.push(format!("Collapse vs {}: {best}; {interior}", s.variable));
    }
    out
}

fn html_table(t: &Table, out: &mut String) {
    let _ = writeln!(out, "<div class=\"scroll\"><table><thead><tr>");
    for c in &t.columns {
        let _ = write!(out, "<th>{}</th>", esc(c));
    }
    let _ = writeln!(out, "</tr></thead><tbody>");
    for r in &t.rows {
        out.push_str("<tr>");
        for c in r {
            let s = match c {
                Cell::Num(Some(v)) => fmt_val(*v),
                other => other.csv(),
            };
            let class = if matches!(c, Cell::Text(_)) {
                " class=\"txt\""
            } else {
                ""
            };
            let _ = write!(out, "<td{class}>{}</td>", esc(&s));
        }
        out.push_str("</tr>\n");
    }
    let _ = writeln!(out, "</tbody></table></div>");
}

/// Writes the report page. Figures are referenced by relative path (they sit
/// beside it), so the folder can be copied and read offline.
pub fn write_html(r: &AnalysisReport, path: &Path) -> Result<()> {
    let mut h = String::new();
    h.push_str(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>Silo clogging analysis</title>\n<style>\n\
         body{font-family:DejaVu Sans,Verdana,sans-serif;max-width:1400px;margin:1em auto;padding:0 1em;color:#222}\n\
         table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 5px;text-align:right}\n\
         td{white-space:nowrap}td.txt{text-align:left;white-space:normal;min-width:28em}th{background:#eee}.scroll{overflow-x:auto;max-height:40em;overflow-y:auto}\n\
         figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}.warn{color:#8a4b00}\n\
         code,pre{background:#f5f5f5}li{margin:.2em 0}\n</style></head><body>\n",
    );
    let _ = writeln!(
        h,
        "<h1>Silo clogging: analysis of <code>{}</code></h1>",
        esc(&r.sweep_dir.display().to_string())
    );
    let _ = writeln!(
        h,
        "<p>{} series, {} outlets, {} gravities, {} warnings. All numbers are recomputed from each series' \
         <code>avalanches.csv</code>. Tables: CSV and JSON beside this page; everything in \
         <a href=\"analysis.json\">analysis.json</a>.</p>",
        r.series.len(),
        r.limits.len(),
        r.k_fits.per_gravity.len(),
        r.warnings.len()
    );
    let pooled = r.sensitivity.as_ref().and_then(sensitivity::pooled_line);
    if let (Some(v), Some(line)) = (&r.variant, &pooled) {
        let _ = writeln!(
            h,
            "<p>This page is the analysis of the baseline <code>{}</code> pooled with its replicates: {}; each \
             replicate and each other variant has its own page, and every variant is compared with the pool in \
             <a href=\"#sensitivity\">Sensitivity of variants</a>.</p>",
            esc(v),
            esc(line)
        );
    } else if let Some(v) = &r.variant {
        let _ = writeln!(
            h,
            "<p>This page is the analysis of the variant <code>{}</code> alone{}.</p>",
            esc(v),
            if r.sensitivity.is_some() {
                " (the baseline); each other variant has its own page, and every variant is compared with it in \
                 <a href=\"#sensitivity\">Sensitivity of variants</a>"
            } else {
                "; every variant is compared with the baseline in the sweep's \
                 <a href=\"../../report.html#sensitivity\">report</a>"
            }
        );
    }
    if let Some(line) = softness_line(r) {
        let _ = writeln!(h, "<p>{}</p>", esc(&line));
    }
    h.push_str("<h2>Contents</h2><ul>");
    if r.sensitivity.is_some() {
        h.push_str("<li><a href=\"#sensitivity\">Sensitivity of variants</a></li>");
    }
    h.push_str("<li><a href=\"#laws\">Fitted laws</a></li><li><a href=\"#figures\">Figures</a></li>\
                <li><a href=\"#tables\">Tables</a></li><li><a href=\"#methods\">Methods and options</a></li>\
                <li><a href=\"#files\">Files</a></li><li><a href=\"#warnings\">Warnings</a></li></ul>\n");

    if let Some(sens) = &r.sensitivity {
        sensitivity_section(r, sens, &mut h);
    }

    h.push_str("<h2 id=\"laws\">Fitted laws</h2>\n<p>Errors: one standard deviation.</p><ul>\n");
    for l in laws(r) {
        let _ = writeln!(h, "<li>{}</li>", esc(&l));
    }
    h.push_str("</ul>\n");

    h.push_str("<h2 id=\"figures\">Figures</h2>\n");
    if r.options.figures {
        let (figs, _) = figures::all_figures(r);
        for f in &figs {
            html_figure(f, &mut h);
        }
    } else {
        h.push_str("<p>Figures were not requested (option <code>figures = false</code>).</p>\n");
    }

    h.push_str("<h2 id=\"tables\">Tables</h2>\n");
    let mut section = |title: &str, t: Table, note: &str| {
        let _ = writeln!(
            h,
            "<h3>{} (<a href=\"{2}.csv\">{2}.csv</a>, <a href=\"{2}.json\">{2}.json</a>)</h3><p>{}</p>",
            esc(title),
            esc(note),
            t.name
        );
        html_table(&t, &mut h);
    };
    section("Series", tables::series_table(r), "Per (D, Γ). Q in grains/s (and per τ), E_k in mm²/s² (m = 1, d = 1 mm, g = 9.81 m/s²); empty: not computable (see warning).");
    section(
        "Limit avalanche sizes",
        tables::limits_table(r),
        "ln<s> = a + b Γ^0.5 and ln<s> = c + d Q (Q in grains/s); <s0> = exp(a) resp. exp(c).",
    );
    section(
        "Fits of <s>(D)",
        tables::k_table(r),
        "<s> = k1 exp(k2 D²) per Γ; last row: <s0> = p1 exp(p2 D²) (p1, p2 in the k1, k2 columns).",
    );
    section(
        "Scalings",
        tables::scalings_table(r),
        "y = A x^n, weighted log-log least squares; deviation_sigma = (n - expected)/error.",
    );
    section("Collapse scans", tables::collapse_summary_table(r), "");
    section(
        "The study's claims",
        tables::claims_table(r),
        "Each claim of the study tested on the fits above: a shape by its chi-square (p >= 0.01), an exponent within 3 errors, a trend's sign at 2 errors (also as claims.md).",
    );
    h.push_str("<p>Scan grids and scores: ");
    for s in r.scans() {
        let _ = write!(
            h,
            "<a href=\"collapse_scan_{0}.csv\">collapse_scan_{0}.csv</a> ",
            s.name
        );
    }
    h.push_str(
        "; histograms n(s) with the geometric expectation: <a href=\"histograms.csv\">histograms.csv</a>, \
         <a href=\"histograms.json\">histograms.json</a>.</p>\n",
    );

    h.push_str("<h2 id=\"methods\">Methods and options</h2>\n<ul>\n");
    for m in &r.methods {
        let _ = writeln!(h, "<li>{}</li>", esc(m));
    }
    h.push_str("</ul>\n<pre>");
    h.push_str(&esc(&serde_json::to_string_pretty(&r.options)?));
    h.push_str("</pre>\n");

    h.push_str("<h2 id=\"files\">Files</h2>\n<p>");
    for f in &r.files {
        let _ = write!(h, "<a href=\"{0}\">{0}</a> ", esc(f));
    }
    h.push_str("</p>\n");

    let _ = writeln!(
        h,
        "<h2 id=\"warnings\">Warnings ({})</h2>",
        r.warnings.len()
    );
    if r.warnings.is_empty() {
        h.push_str("<p>None.</p>\n");
    } else {
        h.push_str("<ul class=\"warn\">\n");
        for w in &r.warnings {
            let _ = writeln!(h, "<li>{}</li>", esc(w));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("</body></html>\n");
    fs::write(path, h).with_context(|| format!("cannot write {}", path.display()))
}

/// The terminal summary: one line per series, the limits, the exponents.
impl AnalysisReport {
    /// A plain-text summary for the terminal.
    pub fn summary_table(&self) -> String {
        summary_table(self)
    }
}

pub fn summary_table(r: &AnalysisReport) -> String {
    let mut s = String::new();
    if let Some(v) = &r.variant {
        let _ = writeln!(
            s,
            "Variant `{v}`{}: {} series",
            if r.sensitivity.is_some() {
                " (the baseline; each other variant's analysis is in analysis/variants/)"
            } else {
                ""
            },
            r.series.len()
        );
    }
    // An unfinished series shows its plan: `87/200` (the column widens
    // only then).
    let counts: Vec<String> = r
        .series
        .iter()
        .map(|x| match x.unfinished {
            Some(planned) => format!("{}/{planned}", x.n),
            None => x.n.to_string(),
        })
        .collect();
    let w = counts.iter().map(String::len).max().unwrap_or(0).max(6);
    let _ = writeln!(
        s,
        "{:>5} {:>8} {:>w$} {:>22} {:>22} {:>22} {:>18}  warn",
        "D", "Γ", "n", "<s>", "Q (1/s)", "E_k (mm²/s²)", "p_b"
    );
    for (x, n) in r.series.iter().zip(&counts) {
        let _ = writeln!(
            s,
            "{:>5} {:>8} {:>w$} {:>22} {:>22} {:>22} {:>18}  {}",
            x.outlet,
            x.gravity,
            n,
            opt_pm(x.mean_size, x.mean_size_error),
            opt_pm(x.flow_rate_per_s, x.flow_rate_per_s_error),
            opt_pm(x.kinetic_energy_mm2_s2, x.kinetic_energy_mm2_s2_error),
            opt_pm(x.p_b, x.p_b_err),
            x.warnings.len()
        );
    }
    let _ = writeln!(s, "\n{:>5} {:>22} {:>22}", "D", "<s0> (Γ→0)", "<s0> (Q→0)");
    for l in &r.limits {
        let _ = writeln!(
            s,
            "{:>5} {:>22} {:>22}{}",
            l.outlet,
            opt_pm(l.s0_gamma, l.s0_gamma_err),
            opt_pm(l.s0_flow, l.s0_flow_err),
            if l.methods_differ == Some(true) {
                "  (differ)"
            } else {
                ""
            }
        );
    }
    if let Some(line) = softness_line(r) {
        let _ = writeln!(s, "\n{line}");
    }
    let (a, b) = r.best_exponents();
    let f = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_else(|| "–".into());
    let _ = writeln!(
        s,
        "\ncollapse minimum: α = {}, β = {} (Beverloo: 0.5, 1.5)",
        f(a),
        f(b)
    );
    for x in &r.scalings {
        if let Some(l) = &x.law {
            let _ = writeln!(
                s,
                "{:<14} {:<10} exponent {}",
                x.relation,
                x.group,
                fmt_pm(l.exponent, l.exponent_err)
            );
        }
    }
    if let Some(sens) = &r.sensitivity {
        s.push_str(&sensitivity::summary(sens));
    }
    let _ = writeln!(
        s,
        "\n{} warning(s); report: {}",
        r.warnings.len(),
        r.output_dir.join("report.html").display()
    );
    s
}

/// The report's section on the variants: the figure, the table, the links.
fn sensitivity_section(r: &AnalysisReport, s: &sensitivity::Sensitivity, h: &mut String) {
    let _ = writeln!(
        h,
        "<h2 id=\"sensitivity\">Sensitivity of variants</h2>\n<p>Each variant is analysed on its own and compared \
         with <code>{}</code> at the same D and Γ: <code>&lt;s&gt;</code> and <code>&lt;s0&gt;</code> on ln \
         (difference = ln of the ratio), Q, E_k, the slope of ln&lt;s&gt; against Γ^0.5 (per D with two Γ or more) and \
         the exponents of Q and E_k against D − 1 (per Γ with two D or more) as values. The standard error of a \
         difference is the two errors in quadrature (independent runs); z = difference / error. A variant \
         <b>moves</b> a quantity when |z| &gt; {}; otherwise <code>avalanches_to_resolve</code> is the number of \
         avalanches per series (variant and baseline alike) at which the difference shown would reach {} standard \
         errors, errors shrinking as 1/√n. That is an estimate, as uncertain as the difference itself. \
         Table: <a href=\"sensitivity.csv\">sensitivity.csv</a>, everything: <a href=\"sensitivity.json\">sensitivity.json</a>.</p>",
        esc(&s.baseline),
        sensitivity::MOVES_SE,
        sensitivity::MOVES_SE
    );
    if let Some(line) = sensitivity::pooled_line(s) {
        let _ = writeln!(h, "<p>{}.</p>", esc(&line));
    }
    if !s.baseline_found {
        let _ = writeln!(
            h,
            "<p class=\"warn\">No finished series of the baseline: nothing is compared.</p>"
        );
    }
    if r.options.figures {
        html_figure(&sensitivity::figure(s), h);
        for f in sensitivity::levels_figures(&s.levels) {
            html_figure(&f, h);
        }
    }
    if !s.levels.is_empty() {
        let _ = writeln!(
            h,
            "<p>Variants that differ only in the value of one numeric key are also set side by side against that \
             value ({}table: <a href=\"sensitivity_levels.csv\">sensitivity_levels.csv</a>).</p>",
            if r.options.figures { "the figures above; " } else { "" }
        );
    }
    let moves: Vec<&sensitivity::Comparison> = s
        .rows
        .iter()
        .filter(|c| c.verdict == sensitivity::Verdict::Moves)
        .collect();
    let _ = writeln!(h, "<p>{}.</p>", esc(&sensitivity::moves_line(s)));
    let checks = sensitivity::baseline_lines(s);
    if !checks.is_empty() {
        h.push_str("<p class=\"warn\">");
        for line in checks {
            let _ = writeln!(h, "{}<br>", esc(line.trim()));
        }
        h.push_str("</p>\n");
    }
    if !moves.is_empty() {
        h.push_str("<p>Beyond 3 standard errors:</p><ul>\n");
        for c in moves {
            let _ = writeln!(
                h,
                "<li><code>{}</code>: {} at {}: {} vs {} (z = {:.1})</li>",
                esc(&c.variant),
                esc(&c.quantity),
                esc(&study::fmt_point(c.outlet, c.gravity)),
                esc(&opt_pm(c.value, c.err)),
                esc(&opt_pm(c.baseline_value, c.baseline_err)),
                c.z.unwrap_or(f64::NAN)
            );
        }
        h.push_str("</ul>\n");
    }
    html_table(&sensitivity::table(s), h);
    h.push_str("<p>Each variant's own analysis (tables, figures, warnings): ");
    for l in &r.variant_reports {
        let _ = write!(
            h,
            "<a href=\"{0}/report.html\">{1}</a> ({2} series) ",
            esc(&l.dir),
            esc(&l.name),
            l.series
        );
    }
    h.push_str("</p>\n");
}
