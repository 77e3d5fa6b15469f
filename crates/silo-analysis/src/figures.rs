//! The figures of MODEL.md §7 (numbers 2 to 13), built from the analysis
//! results and drawn by [`crate::plot`] as SVG and PNG.

use crate::plot::{write_figure, Figure, Line, Panel, Pt, Series};
use crate::stats::SeriesResult;
use crate::study::{distinct, same};
use crate::AnalysisReport;
use anyhow::Result;
use plotters::style::BLACK;
use std::path::Path;

/// `n` points evenly spaced over `[a, b]` (log-spaced if `log`).
fn samples(a: f64, b: f64, n: usize, log: bool) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            if log {
                (a.ln() + t * (b.ln() - a.ln())).exp()
            } else {
                a + t * (b - a)
            }
        })
        .collect()
}

/// Series grouped by outlet or gravity: (key, members).
type Groups<'a> = [(f64, Vec<&'a SeriesResult>)];

fn by_outlet(r: &AnalysisReport) -> Vec<(f64, Vec<&SeriesResult>)> {
    distinct(r.series.iter().map(|s| s.outlet))
        .into_iter()
        .map(|d| (d, r.series.iter().filter(|s| same(s.outlet, d)).collect()))
        .collect()
}

fn by_gravity(r: &AnalysisReport) -> Vec<(f64, Vec<&SeriesResult>)> {
    distinct(r.series.iter().map(|s| s.gravity))
        .into_iter()
        .map(|g| (g, r.series.iter().filter(|s| same(s.gravity, g)).collect()))
        .collect()
}

/// Points `(x, y)` of a group, with errors, for the series where both exist.
/// Points that a log axis cannot show are counted in `hidden`.
fn pts(
    members: &[&SeriesResult],
    x: impl Fn(&SeriesResult) -> (Option<f64>, Option<f64>),
    y: impl Fn(&SeriesResult) -> (Option<f64>, Option<f64>),
    (x_log, y_log): (bool, bool),
    hidden: &mut usize,
) -> Vec<Pt> {
    let mut out = Vec::new();
    for s in members {
        let ((xv, xe), (yv, ye)) = (x(s), y(s));
        match (xv, yv) {
            (Some(xv), Some(yv)) if (!x_log || xv > 0.0) && (!y_log || yv > 0.0) => out.push(Pt {
                x: xv,
                y: yv,
                xerr: xe,
                yerr: ye,
            }),
            (Some(_), Some(_)) => *hidden += 1,
            _ => {}
        }
    }
    out
}

type Get = fn(&SeriesResult) -> (Option<f64>, Option<f64>);
const MEAN: Get = |s| (s.mean_size, s.mean_size_sem);
const FLOW: Get = |s| (s.flow_rate_per_s, s.flow_rate_per_s_err);
const ENERGY: Get = |s| (s.kinetic_energy_mm2_s2, s.kinetic_energy_mm2_s2_err);
const PB: Get = |s| (s.p_b, s.p_b_err);
const SQRT_G: Get = |s| (Some(s.gravity.sqrt()), None);
const GRAVITY: Get = |s| (Some(s.gravity), None);
const OUTLET: Get = |s| (Some(s.outlet), None);
const D_MINUS_1: Get = |s| (Some(s.outlet - 1.0), None);
/// `<s>/<s0>` with both relative errors in quadrature.
const NORMALISED: Get = |s| match (s.mean_size, s.s0) {
    (Some(m), Some(s0)) if s0 > 0.0 => {
        let y = m / s0;
        let rel =
            (s.mean_size_sem.unwrap_or(0.0) / m.max(1e-300)).hypot(s.s0_err.unwrap_or(0.0) / s0);
        (Some(y), Some(y * rel))
    }
    _ => (None, None),
};
/// `E_k^0.5`, error `err / (2 sqrt(E_k))`.
const SQRT_E: Get = |s| match s.kinetic_energy_mm2_s2 {
    Some(e) if e > 0.0 => (
        Some(e.sqrt()),
        s.kinetic_energy_mm2_s2_err.map(|x| x / (2.0 * e.sqrt())),
    ),
    _ => (None, None),
};

/// "D=3 Γ=0.1", "D=3" or "Γ=0.1" (as in the warnings).
pub fn fmt_point(outlet: Option<f64>, gravity: Option<f64>) -> String {
    match (outlet, gravity) {
        (Some(d), Some(g)) => format!("D={d} Γ={g}"),
        (Some(d), None) => format!("D={d}"),
        (None, Some(g)) => format!("Γ={g}"),
        (None, None) => String::new(),
    }
}

fn d_label(d: f64) -> String {
    format!("D = {d}")
}

fn g_label(g: f64) -> String {
    format!("Γ = {g}")
}

/// One point series per group, with a fitted line per group.
#[allow(clippy::too_many_arguments)]
fn grouped(
    panel: &mut Panel,
    groups: &Groups,
    label: fn(f64) -> String,
    x: Get,
    y: Get,
    line: impl Fn(f64, &[Pt]) -> Vec<Line>,
    hidden: &mut usize,
) {
    for (i, (key, members)) in groups.iter().enumerate() {
        let mut s = Series::new(label(*key), i);
        s.points = pts(members, x, y, (panel.x_log, panel.y_log), hidden);
        s.lines = line(*key, &s.points);
        // Without a fitted law, a thin guide line makes each group readable.
        s.connect = s.lines.is_empty();
        panel.series.push(s);
    }
}

fn x_span(points: &[Pt]) -> Option<(f64, f64)> {
    let lo = points.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let hi = points.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// A power law drawn over the x range of its points.
fn power_line(r: &AnalysisReport, relation: &str, group: &str, points: &[Pt]) -> Vec<Line> {
    let law = r
        .scalings
        .iter()
        .find(|s| s.relation == relation && s.group == group)
        .and_then(|s| s.law);
    match (law, x_span(points)) {
        (Some(l), Some((a, b))) if a > 0.0 => {
            // A straight line on log-log axes: its two ends are enough.
            vec![Line {
                pts: [a, b].into_iter().map(|x| (x, l.eval(x))).collect(),
                dashed: false,
            }]
        }
        _ => Vec::new(),
    }
}

fn no_lines(_: f64, _: &[Pt]) -> Vec<Line> {
    Vec::new()
}

pub fn all_figures(r: &AnalysisReport) -> (Vec<Figure>, Vec<String>) {
    let mut figs = Vec::new();
    let mut warnings = Vec::new();
    let outlets = by_outlet(r);
    let gravities = by_gravity(r);
    let mut fig = |stem: &str, title: &str, caption: &str, panels: Vec<Panel>, hidden: usize| {
        if hidden > 0 {
            warnings.push(format!(
                "{stem}: {hidden} point(s) with non-positive values not shown on the log axis"
            ));
        }
        figs.push(Figure {
            stem: stem.into(),
            title: title.into(),
            caption: caption.into(),
            panels,
            size: None,
        });
    };

    // 2. <s> vs Gamma^0.5, with ln<s> = a + b Gamma^0.5 and its extrapolation.
    let mut h = 0;
    let mut p = Panel::new("", "Γ^0.5", "<s> (grains)", false, true);
    p.legend_title = "outlet".into();
    for (i, (d, members)) in outlets.iter().enumerate() {
        let mut s = Series::new(d_label(*d), i);
        s.points = pts(members, SQRT_G, MEAN, (false, true), &mut h);
        if let (Some(l), Some((lo, hi))) = (r.limit(*d), x_span(&s.points)) {
            if let Some(f) = l.fit_gamma {
                let line = |a: f64, b: f64| {
                    samples(a, b, 30, false)
                        .into_iter()
                        .map(|x| (x, f.predict(x).exp()))
                        .collect()
                };
                s.lines.push(Line {
                    pts: line(0.0, lo),
                    dashed: true,
                });
                s.lines.push(Line {
                    pts: line(lo, hi),
                    dashed: false,
                });
                s.open_points.push(Pt {
                    x: 0.0,
                    y: f.a.exp(),
                    xerr: None,
                    yerr: l.s0_gamma_err,
                });
            }
        }
        p.series.push(s);
    }
    fig(
        "fig02_s_vs_sqrt_gamma",
        "Mean avalanche size vs Γ^0.5",
        "Points: <s> ± sem per (D, Γ). Lines: weighted fit ln<s> = a + b Γ^0.5, dashed: extrapolation to Γ → 0; open markers: <s0> = exp(a).",
        vec![p],
        h,
    );

    // 3. <s> vs Q, with the Q -> 0 extrapolation.
    let mut h = 0;
    let mut p = Panel::new("", "Q (grains/s)", "<s> (grains)", false, true);
    p.legend_title = "outlet".into();
    for (i, (d, members)) in outlets.iter().enumerate() {
        let mut s = Series::new(d_label(*d), i);
        s.points = pts(members, FLOW, MEAN, (false, true), &mut h);
        if let (Some(l), Some((lo, hi))) = (r.limit(*d), x_span(&s.points)) {
            if let Some(f) = l.fit_flow {
                let line = |a: f64, b: f64| {
                    samples(a, b, 30, false)
                        .into_iter()
                        .map(|x| (x, f.predict(x).exp()))
                        .collect()
                };
                s.lines.push(Line {
                    pts: line(0.0, lo),
                    dashed: true,
                });
                s.lines.push(Line {
                    pts: line(lo, hi),
                    dashed: false,
                });
                s.open_points.push(Pt {
                    x: 0.0,
                    y: f.a.exp(),
                    xerr: None,
                    yerr: l.s0_flow_err,
                });
            }
        }
        p.series.push(s);
    }
    fig(
        "fig03_s_vs_q",
        "Mean avalanche size vs flow rate",
        "Points: <s> vs Q = Σ(s-1)/ΣT. Lines: weighted fit ln<s> = c + d Q, dashed: extrapolation to Q → 0; open markers: exp(c).",
        vec![p],
        h,
    );

    // 4. Normalised curves and E_k vs Q.
    let mut h = 0;
    let mut p = Panel::new("", "Q (grains/s)", "<s>/<s0>", false, true);
    p.legend_title = "outlet".into();
    grouped(
        &mut p, &outlets, d_label, FLOW, NORMALISED, no_lines, &mut h,
    );
    p.hlines.push((1.0, "<s> = <s0>".into()));
    fig(
        "fig04a_norm_s_vs_q",
        "Normalised avalanche size vs flow rate",
        "<s>/<s0>(D) vs Q: the curves of all outlets should collapse.",
        vec![p],
        h,
    );
    let mut h = 0;
    let mut p = Panel::new("", "E_k^0.5 (mm/s)", "<s>/<s0>", false, true);
    p.legend_title = "outlet".into();
    grouped(
        &mut p, &outlets, d_label, SQRT_E, NORMALISED, no_lines, &mut h,
    );
    p.hlines.push((1.0, "<s> = <s0>".into()));
    fig(
        "fig04b_norm_s_vs_sqrt_ek",
        "Normalised avalanche size vs kinetic energy^0.5",
        "<s>/<s0>(D) vs the square root of the duration-weighted mean kinetic energy of the grains in the silo.",
        vec![p],
        h,
    );
    let mut h = 0;
    let mut p = Panel::new("", "Q (grains/s)", "E_k (mm²/s²)", true, true);
    p.legend_title = "outlet".into();
    grouped(&mut p, &outlets, d_label, FLOW, ENERGY, no_lines, &mut h);
    let mut all = Series::new("fit, all D", 0);
    all.color = BLACK;
    all.marker = 3;
    let every: Vec<Pt> = p.series.iter().flat_map(|s| s.points.clone()).collect();
    all.lines = power_line(r, "E_k vs Q", "all", &every);
    p.series.push(all);
    fig(
        "fig04c_ek_vs_q",
        "Kinetic energy vs flow rate",
        "E_k vs Q (log-log); line: power-law fit over all series.",
        vec![p],
        h,
    );

    // 5. Collapse scans.
    let scan_series = |scan: &crate::collapse::Scan, label: String, i: usize| {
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
    };
    let c = &r.collapse;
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
    fig(
        "fig05_collapse_scan",
        "Collapse quality of <s>/<s0> (lower is better)",
        "Mean |Δ(<s>/<s0>)| over pairs in log-spaced bins of the trial variable; open marker: minimum; gaps: too few filled bins.",
        vec![pa, pb, pc],
        0,
    );

    // 6. <s> vs D per Gamma, with k1 exp(k2 D^2) and the <s0> curve.
    let mut h = 0;
    let mut p = Panel::new("", "D (grain diameters)", "<s> (grains)", false, true);
    p.legend_title = "gravity".into();
    let exp_line =
        |law: Option<crate::fit::ExpLaw>, pts: &[Pt], dashed: bool| match (law, x_span(pts)) {
            (Some(l), Some((a, b))) => {
                vec![Line {
                    pts: samples(a, b, 40, false)
                        .into_iter()
                        .map(|d| (d, l.eval(d * d)))
                        .collect(),
                    dashed,
                }]
            }
            _ => Vec::new(),
        };
    grouped(
        &mut p,
        &gravities,
        g_label,
        OUTLET,
        MEAN,
        |g, pts| {
            let law = r
                .k_fits
                .per_gravity
                .iter()
                .find(|k| k.gravity.is_some_and(|v| same(v, g)))
                .and_then(|k| k.law);
            exp_line(law, pts, false)
        },
        &mut h,
    );
    let mut s0 = Series::new("<s0>", 0);
    s0.color = BLACK;
    s0.marker = 1;
    s0.open_points = r
        .limits
        .iter()
        .filter_map(|l| {
            l.s0.filter(|v| *v > 0.0).map(|v| Pt {
                x: l.outlet,
                y: v,
                xerr: None,
                yerr: l.s0_err,
            })
        })
        .collect();
    s0.lines = exp_line(r.k_fits.s0.law, &s0.open_points, true);
    p.series.push(s0);
    fig(
        "fig06_s_vs_d",
        "Mean avalanche size vs outlet size",
        "<s> vs D per Γ with weighted fits <s> = k1 exp(k2 D²); black: <s0>(D) with p1 exp(p2 D²) (dashed).",
        vec![p],
        h,
    );

    // 7. k1 and k2 vs Gamma.
    let mut h = 0;
    let ks: Vec<_> = r
        .k_fits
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
    h += ks.len() - s.points.len();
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
    if let Some(l) = r.k_fits.s0.law {
        p1.hlines.push((l.prefactor, "p1 (<s0> fit)".into()));
        p2.hlines.push((l.rate, "p2 (<s0> fit)".into()));
    }
    fig(
        "fig07_k_vs_gamma",
        "Parameters of <s> = k1 exp(k2 D²) vs gravity",
        "k1 and k2 with fit errors; dashed: p1, p2 of the <s0>(D) fit.",
        vec![p1, p2],
        h,
    );

    // 8, 9. Arch-breaking probability.
    let mut h = 0;
    let mut p = Panel::new("", "D (grain diameters)", "p_b", false, false);
    p.legend_title = "gravity".into();
    grouped(&mut p, &gravities, g_label, OUTLET, PB, no_lines, &mut h);
    p.hlines.push((0.0, "p_b = 0".into()));
    fig("fig08_pb_vs_d", "Arch-breaking probability vs outlet size", "p_b = (<s> - <s0>)/(<s> + 1) with propagated errors; negative values are shown as they are.", vec![p], h);
    let mut h = 0;
    let mut p = Panel::new("", "E_k (mm²/s²)", "p_b", true, false);
    p.legend_title = "outlet".into();
    grouped(&mut p, &outlets, d_label, ENERGY, PB, no_lines, &mut h);
    p.hlines.push((0.0, "p_b = 0".into()));
    fig(
        "fig09_pb_vs_ek",
        "Arch-breaking probability vs kinetic energy",
        "p_b vs E_k per outlet.",
        vec![p],
        h,
    );

    // 10-13. Flow and energy scalings.
    let mut scaling = |stem: &str,
                       title: &str,
                       caption: &str,
                       (xl, yl): (&str, &str),
                       x: Get,
                       y: Get,
                       relation: &str,
                       per_d: bool| {
        let mut h = 0;
        let mut p = Panel::new("", xl, yl, true, true);
        p.legend_title = if per_d { "outlet" } else { "gravity" }.into();
        let (groups, label): (&Groups, fn(f64) -> String) = if per_d {
            (&outlets, d_label)
        } else {
            (&gravities, g_label)
        };
        grouped(
            &mut p,
            groups,
            label,
            x,
            y,
            |k, pts| power_line(r, relation, &label(k).replace(' ', ""), pts),
            &mut h,
        );
        fig(stem, title, caption, vec![p], h);
    };
    scaling(
        "fig10_q_vs_gamma",
        "Flow rate vs gravity",
        "Q vs Γ (log-log) with power-law fits per D (Beverloo: exponent 0.5).",
        ("Γ", "Q (grains/s)"),
        GRAVITY,
        FLOW,
        "Q vs Gamma",
        true,
    );
    scaling(
        "fig11_q_vs_d_minus_1",
        "Flow rate vs outlet size",
        "Q vs D - 1 (log-log) with power-law fits per Γ (Beverloo: exponent 1.5).",
        ("D - 1 (grain diameters)", "Q (grains/s)"),
        D_MINUS_1,
        FLOW,
        "Q vs D-1",
        false,
    );
    scaling(
        "fig12_ek_vs_gamma",
        "Kinetic energy vs gravity",
        "E_k vs Γ (log-log) with power-law fits per D.",
        ("Γ", "E_k (mm²/s²)"),
        GRAVITY,
        ENERGY,
        "E_k vs Gamma",
        true,
    );
    scaling(
        "fig13_ek_vs_d_minus_1",
        "Kinetic energy vs outlet size",
        "E_k vs D - 1 (log-log) with power-law fits per Γ.",
        ("D - 1 (grain diameters)", "E_k (mm²/s²)"),
        D_MINUS_1,
        ENERGY,
        "E_k vs D-1",
        false,
    );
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
