//! The sensitivity's outputs: `sensitivity.csv`/`.json`'s table, the
//! figure `sensitivity.svg`/`.png` and the terminal summary.

use super::{Comparison, Scale, Sensitivity, VariantResult, Verdict, MOVES_SE, SUSPECT_P};
use crate::plot::{Figure, Panel, Pt, Series};
use crate::study::{distinct, fmt_point, same, same_at};
use crate::table::{num, Cell, Table};
use std::fmt::Write as _;

/// `sensitivity.csv` / `.json`'s rows.
pub fn table(s: &Sensitivity) -> Table {
    let mut t = Table::new(
        "sensitivity",
        &[
            "variant",
            "factor",
            "level",
            "quantity",
            "outlet",
            "gravity",
            "n",
            "value",
            "err",
            "reference",
            "baseline_n",
            "baseline_value",
            "baseline_err",
            "compared_on",
            "difference",
            "difference_err",
            "z",
            "relative_change",
            "verdict",
            "avalanches_to_resolve",
            "few_avalanches",
            "unfinished",
            "note",
        ],
    );
    for r in &s.rows {
        t.push(vec![
            Cell::Text(r.variant.clone()),
            Cell::Text(r.factor.clone()),
            Cell::Text(r.level.clone()),
            Cell::Text(r.quantity.clone()),
            num(r.outlet),
            num(r.gravity),
            num(r.n),
            num(r.value),
            num(r.err),
            Cell::Text(r.reference.clone()),
            num(r.baseline_n),
            num(r.baseline_value),
            num(r.baseline_err),
            Cell::Text(
                match r.scale {
                    Scale::Log => "ln",
                    Scale::Linear => "value",
                }
                .into(),
            ),
            num(r.difference),
            num(r.difference_err),
            num(r.z),
            num(r.relative_change),
            Cell::Text(r.verdict.as_str().into()),
            num(r.avalanches_to_resolve),
            Cell::Bool(Some(r.few_avalanches)),
            Cell::Bool(Some(r.unfinished)),
            Cell::Text(r.note.clone()),
        ]);
    }
    t
}

/// The rows of one variant and quantity at one point.
fn row<'a>(
    s: &'a Sensitivity,
    variant: &str,
    quantity: &str,
    outlet: Option<f64>,
    gravity: Option<f64>,
) -> Option<&'a Comparison> {
    s.rows.iter().find(|r| {
        r.variant == variant
            && r.quantity == quantity
            && same_at(r.outlet, outlet)
            && same_at(r.gravity, gravity)
    })
}

/// The figure: for each variant (one row each), (a) the change of `ln <s>`
/// at every `(D, Gamma)` and (b) the change of the slope of `ln <s>`
/// against `Gamma^0.5` at every `D`, with one-standard-error bars. Filled
/// markers: beyond 3 standard errors ("moves"); open: within noise.
pub fn figure(s: &Sensitivity) -> Figure {
    let others: Vec<&VariantResult> = s.variants.iter().filter(|v| v.name != s.baseline).collect();
    let rows = others.len();
    // Top row first: variant i sits at y = rows - 1 - i.
    let y_of = |i: usize| (rows - 1 - i) as f64;
    let ticks: Vec<(f64, String)> = others
        .iter()
        .enumerate()
        .map(|(i, v)| (y_of(i), v.name.clone()))
        .collect();
    let longest = ticks.iter().map(|t| t.1.chars().count()).max().unwrap_or(8);
    let label_area = (longest as u32 * 8 + 24).clamp(78, 420);
    let y_extent = if rows == 0 {
        vec![-0.5, 0.5]
    } else {
        vec![-0.5, rows as f64 - 0.5]
    };
    let points: Vec<(f64, f64)> = {
        let mut p: Vec<(f64, f64)> = s
            .rows
            .iter()
            .filter(|r| r.quantity == "<s>" && r.verdict != Verdict::Baseline)
            .filter_map(|r| Some((r.outlet?, r.gravity?)))
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        p.dedup_by(|a, b| same(a.0, b.0) && same(a.1, b.1));
        p
    };
    let outlets: Vec<f64> = distinct(
        s.rows
            .iter()
            .filter(|r| r.quantity == "slope" && r.verdict != Verdict::Baseline)
            .filter_map(|r| r.outlet),
    );
    // Points of one variant row spread over +-0.25 around it, the first on top.
    let offset = |k: usize, n: usize| {
        if n <= 1 {
            0.0
        } else {
            0.25 - 0.5 * k as f64 / (n - 1) as f64
        }
    };
    // Only panel (a) labels the variant rows; (b) sits beside it.
    let panel = |(caption, x_label): (&str, &str), labels: bool, legend: &str, empty: &str| {
        let mut p = Panel::new(caption, x_label, "", false, false);
        p.y_ticks = ticks
            .iter()
            .map(|(y, l)| (*y, if labels { l.clone() } else { String::new() }))
            .collect();
        p.y_label_area = Some(if labels { label_area } else { 24 });
        p.y_extent = y_extent.clone();
        p.vlines.push((0.0, "baseline".into()));
        p.legend_title = legend.into();
        p.empty_note = empty.into();
        p
    };
    let mut pa = panel(
        (
            "(a) change of ln<s> at each (D, Γ)",
            "Δ ln<s> (variant − baseline)",
        ),
        true,
        "point",
        "no variant shares a point with the baseline",
    );
    let mut pb = panel(
        (
            "(b) change of the slope of ln<s> vs Γ^0.5",
            "Δ slope (variant − baseline)",
        ),
        false,
        "outlet",
        "no slope: a variant and the baseline need two Γ at one D",
    );
    // One series per point (`(D, Gamma)` in (a), `D` in (b)): the change of
    // `quantity` in each variant's row; filled where it moves.
    let series = |quantity: &str, at: &[(Option<f64>, Option<f64>)]| -> Vec<Series> {
        at.iter()
            .enumerate()
            .map(|(k, &(d, g))| {
                let mut series = Series::new(fmt_point(d, g), k);
                for (i, v) in others.iter().enumerate() {
                    let Some(r) = row(s, &v.name, quantity, d, g) else {
                        continue;
                    };
                    let (Some(diff), Some(e)) = (r.difference, r.difference_err) else {
                        continue;
                    };
                    let pt = Pt {
                        x: diff,
                        y: y_of(i) + offset(k, at.len()),
                        xerr: Some(e),
                        yerr: None,
                    };
                    if r.verdict == Verdict::Moves {
                        series.points.push(pt);
                    } else {
                        series.open_points.push(pt);
                    }
                }
                series
            })
            .collect()
    };
    let at_points: Vec<_> = points.iter().map(|&(d, g)| (Some(d), Some(g))).collect();
    pa.series = series("<s>", &at_points);
    let at_outlets: Vec<_> = outlets.iter().map(|&d| (Some(d), None)).collect();
    pb.series = series("slope", &at_outlets);
    let width = 1100 + 600 + label_area;
    let height = (160 + 40 * rows as u32).max(600);
    Figure {
        stem: "sensitivity".into(),
        title: format!("Sensitivity of ln<s> and of its gravity slope to each variant (vs {})", s.baseline),
        caption: format!(
            "One row per variant. (a) ln<s>(variant) − ln<s>(baseline) at each (D, Γ), (b) the change of the slope b of \
             ln<s> = a + b Γ^0.5 at each D; bars: one standard error (both sides in quadrature). Filled markers: the \
             variant moves the quantity (|Δ| > {MOVES_SE} standard errors); open: within noise (the table gives the \
             avalanches per series that would resolve the difference shown)."
        ),
        panels: vec![pa, pb],
        size: Some((width, height)),
    }
}

/// `z` with one decimal, two near the threshold (so that 3.04 does not
/// read as 3.0 beside "MOVES").
fn fmt_z(z: f64) -> String {
    if (z.abs() - MOVES_SE).abs() < 0.1 {
        format!("{z:+.2}σ")
    } else {
        format!("{z:+.1}σ")
    }
}

/// A compact cell: `+16% (1.3σ; n≈520)`, or `+61% (3.4σ) MOVES`.
fn cell(r: Option<&Comparison>, label: &str) -> String {
    let Some(r) = r else {
        return String::new();
    };
    let change = match (r.scale, r.relative_change, r.difference) {
        (Scale::Log, Some(c), _) => format!("{:+.0}%", 100.0 * c),
        (Scale::Linear, _, Some(d)) if label == "slope" || label.ends_with("exp") => {
            format!("{d:+.3}")
        }
        (Scale::Linear, Some(c), _) => format!("{:+.1}%", 100.0 * c),
        (_, _, Some(d)) => format!("{d:+.3}"),
        _ => "–".into(),
    };
    let tail = match (r.verdict, r.z) {
        (Verdict::Moves, Some(z)) if r.few_avalanches => {
            format!(" ({}) MOVES (few avalanches)", fmt_z(z))
        }
        (Verdict::Moves, Some(z)) => format!(" ({}) MOVES", fmt_z(z)),
        (Verdict::WithinNoise, Some(z)) => match r.avalanches_to_resolve {
            Some(n) if n >= 1e5 => format!(" ({}; n≈{n:.1e})", fmt_z(z)),
            Some(n) => format!(" ({}; n≈{n:.0})", fmt_z(z)),
            None => format!(" ({})", fmt_z(z)),
        },
        (Verdict::NoBaseline, _) => " (no baseline)".into(),
        _ => " (no error)".into(),
    };
    let interim = if r.unfinished { " interim" } else { "" };
    format!("{label} {change}{tail}{interim}")
}

/// The terminal's sensitivity table: per variant one line per `(D, Gamma)`
/// (changes of `<s>`, `Q`, `E_k`), one per `D` (slope, `<s0>`) and one per
/// `Gamma` (exponents).
pub fn summary(s: &Sensitivity) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\nSensitivity vs `{}`: change (z = change in standard errors); MOVES when |z| > {MOVES_SE}, \
         else n ≈ avalanches per series that would resolve the change shown",
        s.baseline
    );
    if let Some(line) = pooled_line(s) {
        let _ = writeln!(out, "  {line}");
    }
    if s.rows.iter().any(|r| r.unfinished) {
        let _ = writeln!(
            out,
            "  interim: a change marked so uses a series not finished yet (--partial)"
        );
    }
    if !s.baseline_found {
        let _ = writeln!(out, "  no baseline series: nothing to compare");
        return out;
    }
    let w = s
        .variants
        .iter()
        .map(|v| v.name.chars().count())
        .max()
        .unwrap_or(8)
        .max(8);
    let _ = writeln!(out, "{:<w$}  {:<14} changes", "variant", "at");
    for v in s.variants.iter().filter(|v| v.name != s.baseline) {
        let mut lines: Vec<(String, Vec<String>)> = Vec::new();
        let mut line = |at: String, cells: Vec<String>, _: &mut String| {
            lines.push((at, cells.into_iter().filter(|c| !c.is_empty()).collect()));
        };
        for p in &v.series {
            let (d, g) = (Some(p.outlet), Some(p.gravity));
            line(
                fmt_point(d, g),
                vec![
                    cell(row(s, &v.name, "<s>", d, g), "<s>"),
                    cell(row(s, &v.name, "Q", d, g), "Q"),
                    cell(row(s, &v.name, "E_k", d, g), "E_k"),
                ],
                &mut out,
            );
        }
        for f in &v.slopes {
            let d = Some(f.outlet);
            line(
                fmt_point(d, None),
                vec![
                    cell(row(s, &v.name, "slope", d, None), "slope"),
                    cell(row(s, &v.name, "<s0>", d, None), "<s0>"),
                ],
                &mut out,
            );
        }
        for g in distinct(v.exponents.iter().map(|f| f.gravity)) {
            let gg = Some(g);
            line(
                fmt_point(None, gg),
                vec![
                    cell(row(s, &v.name, "Q exponent", None, gg), "Q exp"),
                    cell(row(s, &v.name, "E_k exponent", None, gg), "E_k exp"),
                ],
                &mut out,
            );
        }
        if lines.is_empty() {
            lines.push(("–".into(), vec!["no finished series".into()]));
        }
        for (i, (at, cells)) in lines.iter().enumerate() {
            let name = if i == 0 { v.name.as_str() } else { "" };
            let _ = writeln!(out, "{name:<w$}  {at:<14} {}", cells.join("   "));
        }
    }
    let _ = writeln!(out, "{}; table: sensitivity.csv", moves_line(s));
    for line in baseline_lines(s) {
        let _ = writeln!(out, "{line}");
    }
    out
}

/// A probability as a physicist reads it: 0.016, 1.2e-4.
fn fmt_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// What the baseline is when replicates are pooled into it; `None` when it
/// is its own folder alone.
pub fn pooled_line(s: &Sensitivity) -> Option<String> {
    (!s.pooled.is_empty()).then(|| {
        format!(
            "`{}` is the pool of {} runs of the base configuration with seeds of their own ({}; replicate=1 is \
             series/{}/): every variant is compared with their pooled avalanches, and each replicate with the \
             pool of the others",
            s.baseline,
            s.pooled.len(),
            s.pooled.join(" + "),
            s.baseline
        )
    })
}

/// One line per point where the variants fall on one side of the baseline
/// more often than chance allows, and what that means.
pub fn baseline_lines(s: &Sensitivity) -> Vec<String> {
    let mut lines: Vec<String> = s
        .baseline_checks
        .iter()
        .filter(|c| c.suspect)
        .map(|c| {
            let (k, side) = if c.above >= c.below {
                (c.above, "above")
            } else {
                (c.below, "below")
            };
            format!(
                "baseline check: {} at {}: {k} of {} variants {side} the baseline (median {}; sign test p = {})",
                c.quantity,
                fmt_point(c.outlet, c.gravity),
                c.variants,
                c.median_relative_change
                    .map_or("–".into(), |m| format!("{:+.1}%", 100.0 * m)),
                fmt_p(c.sign_test_p)
            )
        })
        .collect();
    if !lines.is_empty() {
        let remedy = if s.pooled.is_empty() {
            "replicates of the baseline (silo sweep --replicates K, which analyze pools) tell which"
                .to_string()
        } else {
            format!(
                "the baseline is already the pool of {} runs: each replicate's row against the others shows \
                 whether one draw is off, and more replicates (silo sweep --replicates K) shrink its weight",
                s.pooled.len()
            )
        };
        lines.push(format!(
            "  every comparison at a point shares the baseline's draw there: when the variants lean one way \
             (p < {SUSPECT_P}), the baseline's own value may be off and each variant's z biased by it; {remedy}"
        ));
    }
    lines
}

/// Two-sided probability of `|z| > 3` for a Gaussian: 0.0027.
pub const CHANCE_BEYOND_3SE: f64 = 0.002_699_796;

/// "2 of 40 comparisons move beyond 3 standard errors (0.1 expected by
/// chance alone ...)".
pub fn moves_line(s: &Sensitivity) -> String {
    let moves = s
        .rows
        .iter()
        .filter(|r| r.verdict == Verdict::Moves)
        .count();
    let tested = s
        .rows
        .iter()
        .filter(|r| matches!(r.verdict, Verdict::Moves | Verdict::WithinNoise))
        .count();
    format!(
        "{moves} of {tested} comparisons move beyond {MOVES_SE} standard errors ({:.1} expected by chance alone \
         if no variant changed anything, Gaussian errors)",
        tested as f64 * CHANCE_BEYOND_3SE
    )
}
