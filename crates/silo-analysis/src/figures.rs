//! The figures of docs/model.md §7 (numbers 2 to 14), built from the analysis
//! results and drawn by [`crate::plot`] as SVG and PNG.
//!
//! One function per figure, named after what it shows; figures that differ
//! only in an axis share one function with that axis as a parameter:
//! - fig. 2, 3: `size_with_limit` (`<s>` against `Γ^0.5` or `Q`);
//! - fig. 4a, 4b: `normalised_size` (`<s>/<s0>` against `Q` or `E_k^0.5`);
//! - fig. 4c: `energy_vs_flow_rate`;
//! - fig. 5: `collapse_scans`;
//! - fig. 6: `size_vs_outlet`;
//! - fig. 7: `k_vs_gravity`;
//! - fig. 8, 9: `arch_breaking` (`p_b` against `D` or `E_k`);
//! - fig. 10 to 13: `power_law_scaling` (`Q` or `E_k` against `Γ` or `D - 1`);
//! - fig. 14: `size_distributions` (`n(s)` at three outlets).
//!
//! Their building blocks (grouped series, plotted columns, fitted lines)
//! are in `figures/parts.rs`.

mod parts;

use crate::collapse::Scan;
use crate::findings::AnalysisReport;
use crate::fit::LinearFit;
use crate::plot::{write_figure, Figure, Line, Panel, Pt, Series};
use crate::study::{same, LimitSize};
use anyhow::Result;
use parts::{
    exp_line, grouped_panel, no_lines, power_line, pts, samples, x_span, Per, Study, D_MINUS_1,
    D_SQUARED, ENERGY, FLOW, GRAVITY, MEAN, NORMALISED, OUTLET, PB, SQRT_E, SQRT_G,
};
use plotters::style::BLACK;
use std::path::Path;

/// A figure without a fixed pixel size.
fn figure(stem: &str, title: &str, caption: &str, panels: Vec<Panel>) -> Figure {
    Figure {
        stem: stem.into(),
        title: title.into(),
        caption: caption.into(),
        panels,
        size: None,
    }
}

/// A figure and the number of its points that its log axes cannot show.
struct Drawn {
    figure: Figure,
    hidden: usize,
}

/// The x axis of [`size_with_limit`]: the variable `ln <s>` is fitted on
/// and extrapolated to 0 along.
#[derive(Debug, Clone, Copy)]
enum LimitAxis {
    /// Fig. 2: `Γ^0.5`, the study's limit `<s0>` (docs/model.md §6.1).
    SqrtGravity,
    /// Fig. 3: the flow rate `Q`, the `Q -> 0` extrapolation.
    FlowRate,
}

/// Figures 2 and 3: `<s>` per outlet against `Γ^0.5` or `Q`, with the
/// weighted fit `ln <s> = a + b x`, dashed its extrapolation to `x = 0`, and
/// an open marker at the limit `exp(a)`.
fn size_with_limit(study: &Study, axis: LimitAxis) -> Drawn {
    let (stem, title, caption, x_label, x) = match axis {
        LimitAxis::SqrtGravity => (
            "fig02_s_vs_sqrt_gamma",
            "Mean avalanche size vs Γ^0.5",
            "Points: <s> ± sem per (D, Γ). Lines: weighted fit ln<s> = a + b Γ^0.5, dashed: extrapolation to Γ → 0; open markers: <s0> = exp(a).",
            "Γ^0.5",
            SQRT_G,
        ),
        LimitAxis::FlowRate => (
            "fig03_s_vs_q",
            "Mean avalanche size vs flow rate",
            "Points: <s> vs Q = Σ(s-1)/ΣT. Lines: weighted fit ln<s> = c + d Q, dashed: extrapolation to Q → 0; open markers: exp(c).",
            "Q (grains/s)",
            FLOW,
        ),
    };
    let fit_of = |l: &LimitSize| match axis {
        LimitAxis::SqrtGravity => l.fit_gamma.map(|f| (f, l.s0_gamma_err)),
        LimitAxis::FlowRate => l.fit_flow.map(|f| (f, l.s0_flow_err)),
    };
    let mut hidden = 0;
    let mut p = Panel::new("", x_label, "<s> (grains)", false, true);
    p.legend_title = Per::Outlet.legend().into();
    for (i, (d, members)) in study.outlets.iter().enumerate() {
        let mut s = Series::new(Per::Outlet.label(*d), i);
        s.points = pts(members, x, MEAN, (false, true), &mut hidden);
        if let (Some((f, limit_err)), Some((lo, hi))) =
            (study.r.limit(*d).and_then(fit_of), x_span(&s.points))
        {
            add_extrapolated_fit(&mut s, &f, limit_err, (lo, hi));
        }
        p.series.push(s);
    }
    Drawn {
        figure: figure(stem, title, caption, vec![p]),
        hidden,
    }
}

/// The fit `exp(a + b x)` over the points' span `(lo, hi)`, dashed from
/// `x = 0` to `lo`, and the limit `exp(a)` (error `limit_err`) as an open marker.
fn add_extrapolated_fit(
    s: &mut Series,
    f: &LinearFit,
    limit_err: Option<f64>,
    (lo, hi): (f64, f64),
) {
    let line = |a: f64, b: f64, dashed: bool| Line {
        pts: samples(a, b, 30)
            .into_iter()
            .map(|x| (x, f.predict(x).exp()))
            .collect(),
        dashed,
    };
    s.lines.push(line(0.0, lo, true));
    s.lines.push(line(lo, hi, false));
    s.open_points.push(Pt {
        x: 0.0,
        y: f.a.exp(),
        xerr: None,
        yerr: limit_err,
    });
}

/// The x axis of [`normalised_size`].
#[derive(Debug, Clone, Copy)]
enum NormalisedAxis {
    /// Fig. 4a: the flow rate `Q`.
    FlowRate,
    /// Fig. 4b: `E_k^0.5`.
    SqrtEnergy,
}

/// Figures 4a and 4b: `<s>/<s0>(D)` per outlet against `Q` or `E_k^0.5`;
/// the curves of all outlets should collapse.
fn normalised_size(study: &Study, axis: NormalisedAxis) -> Drawn {
    let (stem, title, caption, x_label, x) = match axis {
        NormalisedAxis::FlowRate => (
            "fig04a_norm_s_vs_q",
            "Normalised avalanche size vs flow rate",
            "<s>/<s0>(D) vs Q: the curves of all outlets should collapse.",
            "Q (grains/s)",
            FLOW,
        ),
        NormalisedAxis::SqrtEnergy => (
            "fig04b_norm_s_vs_sqrt_ek",
            "Normalised avalanche size vs kinetic energy^0.5",
            "<s>/<s0>(D) vs the square root of the duration-weighted mean kinetic energy of the grains in the silo.",
            "E_k^0.5 (mm/s)",
            SQRT_E,
        ),
    };
    let mut hidden = 0;
    let mut p = grouped_panel(
        study,
        Per::Outlet,
        (x_label, "<s>/<s0>"),
        (false, true),
        (x, NORMALISED),
        no_lines,
        &mut hidden,
    );
    p.hlines.push((1.0, "<s> = <s0>".into()));
    Drawn {
        figure: figure(stem, title, caption, vec![p]),
        hidden,
    }
}

/// Figure 4c: `E_k` against `Q` per outlet (log-log), with the power law
/// fitted over all series.
fn energy_vs_flow_rate(study: &Study) -> Drawn {
    let mut hidden = 0;
    let mut p = grouped_panel(
        study,
        Per::Outlet,
        ("Q (grains/s)", "E_k (mm²/s²)"),
        (true, true),
        (FLOW, ENERGY),
        no_lines,
        &mut hidden,
    );
    let mut all = Series::new("fit, all D", 0);
    all.color = BLACK;
    all.marker = 3;
    let every: Vec<Pt> = p.series.iter().flat_map(|s| s.points.clone()).collect();
    all.lines = power_line(study.r, "E_k vs Q", "all", &every);
    p.series.push(all);
    Drawn {
        figure: figure(
            "fig04c_ek_vs_q",
            "Kinetic energy vs flow rate",
            "E_k vs Q (log-log); line: power-law fit over all series.",
            vec![p],
        ),
        hidden,
    }
}

/// One collapse scan as a line (broken where a score is insufficient) with
/// an open marker at its minimum.
fn scan_series(scan: &Scan, label: String, i: usize) -> Series {
    let mut s = Series::new(label, i);
    s.marker = 0; // only the open marker at the minimum
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (v, sc) in scan.grid.iter().zip(&scan.scores) {
        match sc.score {
            Some(y) => cur.push((*v, y)),
            None if !cur.is_empty() => s.lines.push(Line {
                pts: std::mem::take(&mut cur),
                dashed: false,
            }),
            None => {}
        }
    }
    if !cur.is_empty() {
        s.lines.push(Line {
            pts: cur,
            dashed: false,
        });
    }
    // A flat scan has no minimum worth marking.
    if let Some((v, y)) = scan.best.filter(|_| !scan.flat) {
        s.open_points.push(Pt {
            x: v,
            y,
            xerr: None,
            yerr: None,
        });
    }
    s
}

/// Figure 5: the collapse score of `<s>/<s0>` against (a) `β` in
/// `Q* = Γ^0.5 D^β`, (b) `α` in `Q* = Γ^α D^β` and (c) `γ` in `E_k^γ`.
fn collapse_scans(study: &Study) -> Drawn {
    let c = &study.r.collapse;
    let scan_panel = |caption: &str, x_label: &str, grid: &[f64]| {
        let mut p = Panel::new(caption, x_label, "collapse score", false, false);
        p.x_extent = grid.to_vec();
        p.empty_note = format!("insufficient: < {} filled bins", c.binning.min_filled);
        p
    };
    let mut pa = scan_panel("(a) Q* = Γ^0.5 D^β", "β", &c.beta_scan.grid);
    pa.series
        .push(scan_series(&c.beta_scan, "α = 0.5".into(), 0));
    pa.vlines.push((1.5, "Beverloo".into()));
    let mut pb = scan_panel("(b) Q* = Γ^α D^β", "α", &c.alpha_scan_beverloo.grid);
    if let Some(s) = &c.alpha_scan_best_beta {
        let b = c.beta_scan.best.map(|b| b.0).unwrap_or(f64::NAN);
        pb.series.push(scan_series(s, format!("β = {b} (best)"), 1));
    }
    pb.series
        .push(scan_series(&c.alpha_scan_beverloo, "β = 1.5".into(), 2));
    pb.vlines.push((0.5, "Beverloo".into()));
    let flat = if c.energy_scan.flat {
        " (flat: no minimum)"
    } else {
        ""
    };
    let mut pc = scan_panel(&format!("(c) E_k^γ{flat}"), "γ", &c.energy_scan.grid);
    pc.series
        .push(scan_series(&c.energy_scan, "E_k^γ".into(), 3));
    Drawn {
        figure: figure(
            "fig05_collapse_scan",
            "Collapse quality of <s>/<s0> (lower is better)",
            "Mean |Δ(<s>/<s0>)| over pairs in log-spaced bins of the trial variable; open marker: minimum; gaps: too few filled bins.",
            vec![pa, pb, pc],
        ),
        hidden: 0,
    }
}

/// Figure 6: `<s>` against `D²` per gravity with the fits `k1 exp(k2 D²)`,
/// and in black `<s0>(D)` with its fit `p1 exp(p2 D²)` (dashed).
fn size_vs_outlet(study: &Study) -> Drawn {
    let r = study.r;
    let mut hidden = 0;
    let mut p = grouped_panel(
        study,
        Per::Gravity,
        ("D² (grain diameters squared)", "<s> (grains)"),
        (false, true),
        (D_SQUARED, MEAN),
        |g, pts| {
            let law = r
                .k_fits
                .per_gravity
                .iter()
                .find(|k| k.gravity.is_some_and(|v| same(v, g)))
                .and_then(|k| k.law);
            exp_line(law, pts, false)
        },
        &mut hidden,
    );
    let mut s0 = Series::new("<s0>", 0);
    s0.color = BLACK;
    s0.marker = 1;
    s0.open_points = r
        .limits
        .iter()
        .filter_map(|l| {
            l.s0.filter(|v| *v > 0.0).map(|v| Pt {
                x: l.outlet * l.outlet,
                y: v,
                xerr: None,
                yerr: l.s0_err,
            })
        })
        .collect();
    s0.lines = exp_line(r.k_fits.s0.law, &s0.open_points, true);
    p.series.push(s0);
    Drawn {
        figure: figure(
            "fig06_s_vs_d",
            "Mean avalanche size vs outlet size",
            "<s> vs D² per Γ with weighted fits <s> = k1 exp(k2 D²), straight on these axes; black: <s0>(D) with p1 exp(p2 D²) (dashed).",
            vec![p],
        ),
        hidden,
    }
}

/// Figure 7: (a) `k1` and (b) `k2` of `<s> = k1 exp(k2 D²)` against `Γ`,
/// with `p1` and `p2` of the `<s0>(D)` fit as reference lines.
fn k_vs_gravity(study: &Study) -> Drawn {
    let k = &study.r.k_fits;
    let ks: Vec<_> = k
        .per_gravity
        .iter()
        .filter_map(|k| Some((k.gravity?, k.law?)))
        .collect();
    let mut p1 = Panel::new("(a) k1", "Γ", "k1 (grains)", true, true);
    let mut s = Series::new("k1", 0);
    s.points = ks
        .iter()
        .filter(|(_, l)| l.prefactor > 0.0)
        .map(|(g, l)| Pt {
            x: *g,
            y: l.prefactor,
            xerr: None,
            yerr: l.prefactor_err,
        })
        .collect();
    let hidden = ks.len() - s.points.len();
    p1.series.push(s);
    let mut p2 = Panel::new("(b) k2", "Γ", "k2 (1/d²)", true, false);
    let mut s = Series::new("k2", 1);
    s.points = ks
        .iter()
        .map(|(g, l)| Pt {
            x: *g,
            y: l.rate,
            xerr: None,
            yerr: l.rate_err,
        })
        .collect();
    p2.series.push(s);
    if let Some(l) = k.s0.law {
        p1.hlines.push((l.prefactor, "p1 (<s0> fit)".into()));
        p2.hlines.push((l.rate, "p2 (<s0> fit)".into()));
    }
    Drawn {
        figure: figure(
            "fig07_k_vs_gamma",
            "Parameters of <s> = k1 exp(k2 D²) vs gravity",
            "k1 and k2 with fit errors; dashed: p1, p2 of the <s0>(D) fit.",
            vec![p1, p2],
        ),
        hidden,
    }
}

/// The x axis of [`arch_breaking`].
#[derive(Debug, Clone, Copy)]
enum ArchBreakingAxis {
    /// Fig. 8: the outlet `D`, one series per gravity.
    Outlet,
    /// Fig. 9: `E_k` (log axis), one series per outlet.
    Energy,
}

/// Figures 8 and 9: the arch-breaking probability `p_b` against `D` or `E_k`.
fn arch_breaking(study: &Study, axis: ArchBreakingAxis) -> Drawn {
    let (stem, title, caption, x_label, x_log, x, per) = match axis {
        ArchBreakingAxis::Outlet => (
            "fig08_pb_vs_d",
            "Arch-breaking probability vs outlet size",
            "p_b = (<s> - <s0>)/(<s> + 1) with propagated errors; negative values are shown as they are.",
            "D (grain diameters)",
            false,
            OUTLET,
            Per::Gravity,
        ),
        ArchBreakingAxis::Energy => (
            "fig09_pb_vs_ek",
            "Arch-breaking probability vs kinetic energy",
            "p_b vs E_k per outlet.",
            "E_k (mm²/s²)",
            true,
            ENERGY,
            Per::Outlet,
        ),
    };
    let mut hidden = 0;
    let mut p = grouped_panel(
        study,
        per,
        (x_label, "p_b"),
        (x_log, false),
        (x, PB),
        no_lines,
        &mut hidden,
    );
    p.hlines.push((0.0, "p_b = 0".into()));
    Drawn {
        figure: figure(stem, title, caption, vec![p]),
        hidden,
    }
}

/// The quantity of [`power_law_scaling`] (its y axis).
#[derive(Debug, Clone, Copy)]
enum Scaled {
    FlowRate,
    Energy,
}

/// The variable of [`power_law_scaling`] (its x axis).
#[derive(Debug, Clone, Copy)]
enum ScaledAgainst {
    /// `Γ`, one series (and fit) per outlet.
    Gravity,
    /// `D - 1`, one series (and fit) per gravity.
    OutletMinus1,
}

/// Figures 10 to 13: `Q` or `E_k` against `Γ` or `D - 1` (log-log), with
/// the power law fitted to each group (docs/model.md §6.6).
fn power_law_scaling(study: &Study, y: Scaled, x: ScaledAgainst) -> Drawn {
    use Scaled::*;
    use ScaledAgainst::*;
    let (stem, title, caption) = match (y, x) {
        (FlowRate, Gravity) => (
            "fig10_q_vs_gamma",
            "Flow rate vs gravity",
            "Q vs Γ (log-log) with power-law fits per D (Beverloo: exponent 0.5).",
        ),
        (FlowRate, OutletMinus1) => (
            "fig11_q_vs_d_minus_1",
            "Flow rate vs outlet size",
            "Q vs D - 1 (log-log) with power-law fits per Γ (Beverloo: exponent 1.5).",
        ),
        (Energy, Gravity) => (
            "fig12_ek_vs_gamma",
            "Kinetic energy vs gravity",
            "E_k vs Γ (log-log) with power-law fits per D.",
        ),
        (Energy, OutletMinus1) => (
            "fig13_ek_vs_d_minus_1",
            "Kinetic energy vs outlet size",
            "E_k vs D - 1 (log-log) with power-law fits per Γ.",
        ),
    };
    let (y_name, y_label, y_get) = match y {
        FlowRate => ("Q", "Q (grains/s)", FLOW),
        Energy => ("E_k", "E_k (mm²/s²)", ENERGY),
    };
    let (x_name, x_label, x_get, per) = match x {
        Gravity => ("Gamma", "Γ", GRAVITY, Per::Outlet),
        OutletMinus1 => ("D-1", "D - 1 (grain diameters)", D_MINUS_1, Per::Gravity),
    };
    // As in `scalings.csv`: relation "Q vs Gamma", group "D=3".
    let relation = format!("{y_name} vs {x_name}");
    let mut hidden = 0;
    let p = grouped_panel(
        study,
        per,
        (x_label, y_label),
        (true, true),
        (x_get, y_get),
        |k, pts| power_line(study.r, &relation, &per.label(k).replace(' ', ""), pts),
        &mut hidden,
    );
    Drawn {
        figure: figure(stem, title, caption, vec![p]),
        hidden,
    }
}

/// Figure 14: `n(s)` at three outlets (the smallest, a middle one and the
/// largest) of the gravity with the most outlets: the fraction of
/// avalanches of size `>= s` against `s / <s>`, on a log axis, with the
/// geometric law `p^s` (`p = <s> / (<s> + 1)`) of each. An exponential
/// `n(s)` is a straight line, the same for every outlet.
fn size_distributions(study: &Study) -> Drawn {
    let r = study.r;
    let mut gravities: Vec<f64> = r.series.iter().map(|s| s.gravity).collect();
    gravities.sort_by(f64::total_cmp);
    gravities.dedup_by(|a, b| same(*a, *b));
    let with_sizes = |g: f64| -> Vec<&crate::stats::SeriesResult> {
        let mut v: Vec<_> = r
            .series
            .iter()
            .filter(|s| same(s.gravity, g) && s.mean_size.is_some_and(|m| m > 0.0) && s.n > 0)
            .collect();
        v.sort_by(|a, b| a.outlet.total_cmp(&b.outlet));
        v
    };
    // The most outlets; among equals, the gravity nearest 1.
    let g = gravities.iter().copied().max_by(|&a, &b| {
        (with_sizes(a).len(), -a.ln().abs())
            .partial_cmp(&(with_sizes(b).len(), -b.ln().abs()))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut p = Panel::new(
        &g.map_or("no series".into(), |g| format!("Γ = {g}")),
        "s / <s>",
        "fraction of avalanches of size >= s",
        false,
        true,
    );
    p.legend_title = "D".into();
    if let Some(g) = g {
        let all = with_sizes(g);
        let mut pick: Vec<&crate::stats::SeriesResult> = match all.len() {
            0..=3 => all.clone(),
            n => vec![all[0], all[n / 2], all[n - 1]],
        };
        pick.dedup_by(|a, b| same(a.outlet, b.outlet));
        for (i, s) in pick.iter().enumerate() {
            let mean = s.mean_size.unwrap_or(1.0);
            let n = s.histogram.iter().map(|h| h.1).sum::<u64>() as f64;
            let mut series = Series::new(format!("D = {}", s.outlet), i);
            let mut above = n;
            for &(size, count) in &s.histogram {
                series.points.push(Pt {
                    x: size as f64 / mean,
                    y: above / n,
                    xerr: None,
                    yerr: None,
                });
                above -= count as f64;
            }
            let q = mean / (mean + 1.0);
            let top = s.histogram.last().map_or(0, |h| h.0) as f64;
            let law = (0..=40)
                .map(|k| top * k as f64 / 40.0)
                .map(|x| (x / mean, q.powf(x)))
                .filter(|(_, y)| *y > 0.0)
                .collect();
            series.lines.push(Line {
                pts: law,
                dashed: true,
            });
            p.series.push(series);
        }
    }
    Drawn {
        figure: figure(
            "fig14_ns",
            "Avalanche size distributions",
            "n(s) at three outlets: the fraction of avalanches of size >= s against s/<s> (log), dashed the geometric law p^s of each.",
            vec![p],
        ),
        hidden: 0,
    }
}

/// Every figure, in the report's order, and a warning for each figure with
/// points its log axes cannot show.
pub fn all_figures(r: &AnalysisReport) -> (Vec<Figure>, Vec<String>) {
    let study = Study::new(r);
    let drawn = [
        size_with_limit(&study, LimitAxis::SqrtGravity),
        size_with_limit(&study, LimitAxis::FlowRate),
        normalised_size(&study, NormalisedAxis::FlowRate),
        normalised_size(&study, NormalisedAxis::SqrtEnergy),
        energy_vs_flow_rate(&study),
        collapse_scans(&study),
        size_vs_outlet(&study),
        k_vs_gravity(&study),
        arch_breaking(&study, ArchBreakingAxis::Outlet),
        arch_breaking(&study, ArchBreakingAxis::Energy),
        power_law_scaling(&study, Scaled::FlowRate, ScaledAgainst::Gravity),
        power_law_scaling(&study, Scaled::FlowRate, ScaledAgainst::OutletMinus1),
        power_law_scaling(&study, Scaled::Energy, ScaledAgainst::Gravity),
        power_law_scaling(&study, Scaled::Energy, ScaledAgainst::OutletMinus1),
        size_distributions(&study),
    ];
    let mut figs = Vec::new();
    let mut warnings = Vec::new();
    for Drawn { figure, hidden } in drawn {
        if hidden > 0 {
            warnings.push(format!(
                "{}: {hidden} point(s) with non-positive values not shown on the log axis",
                figure.stem
            ));
        }
        figs.push(figure);
    }
    (figs, warnings)
}

/// Writes every figure; returns the file names and the figure warnings.
pub fn write_figures(r: &AnalysisReport, dir: &Path) -> Result<(Vec<String>, Vec<String>)> {
    let (figs, warnings) = all_figures(r);
    let mut files = Vec::new();
    for f in &figs {
        files.extend(write_figure(f, dir)?);
    }
    Ok((files, warnings))
}
