//! What the figures are made of: the series grouped per outlet or per
//! gravity, the columns they plot (with errors), panels of one point
//! series per group, and the fitted lines drawn over them.

use crate::findings::AnalysisReport;
use crate::fit::ExpLaw;
use crate::plot::{Line, Panel, Pt, Series};
use crate::stats::SeriesResult;
use crate::study::{distinct, same};

/// `n` points evenly spaced over `[a, b]`.
pub fn samples(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + i as f64 / (n - 1) as f64 * (b - a))
        .collect()
}

/// Series grouped by outlet or gravity: (key, members).
pub type Groups<'a> = [(f64, Vec<&'a SeriesResult>)];

/// How the series of a panel are grouped: one point series per outlet or per gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Per {
    Outlet,
    Gravity,
}

impl Per {
    pub fn key(self, s: &SeriesResult) -> f64 {
        match self {
            Per::Outlet => s.outlet,
            Per::Gravity => s.gravity,
        }
    }

    /// The legend's title.
    pub fn legend(self) -> &'static str {
        match self {
            Per::Outlet => "outlet",
            Per::Gravity => "gravity",
        }
    }

    /// A group's legend entry: "D = 3" or "Γ = 0.1".
    pub fn label(self, key: f64) -> String {
        match self {
            Per::Outlet => format!("D = {key}"),
            Per::Gravity => format!("Γ = {key}"),
        }
    }
}

/// The analysis results, with the series grouped once for all figures.
pub struct Study<'a> {
    pub r: &'a AnalysisReport,
    pub outlets: Vec<(f64, Vec<&'a SeriesResult>)>,
    pub gravities: Vec<(f64, Vec<&'a SeriesResult>)>,
}

impl<'a> Study<'a> {
    pub fn new(r: &'a AnalysisReport) -> Self {
        let group = |per: Per| {
            distinct(r.series.iter().map(|s| per.key(s)))
                .into_iter()
                .map(|k| (k, r.series.iter().filter(|s| same(per.key(s), k)).collect()))
                .collect()
        };
        Study {
            r,
            outlets: group(Per::Outlet),
            gravities: group(Per::Gravity),
        }
    }

    pub fn groups(&self, per: Per) -> &Groups<'a> {
        match per {
            Per::Outlet => &self.outlets,
            Per::Gravity => &self.gravities,
        }
    }
}

/// Points `(x, y)` of a group, with errors, for the series where both exist.
/// Points that a log axis cannot show are counted in `hidden`.
pub fn pts(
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

/// A column of the series table with its error: what a figure plots.
pub type Get = fn(&SeriesResult) -> (Option<f64>, Option<f64>);
pub const MEAN: Get = |s| (s.mean_size, s.mean_size_error);
pub const FLOW: Get = |s| (s.flow_rate_per_s, s.flow_rate_per_s_error);
pub const ENERGY: Get = |s| (s.kinetic_energy_mm2_s2, s.kinetic_energy_mm2_s2_error);
pub const PB: Get = |s| (s.p_b, s.p_b_err);
pub const SQRT_G: Get = |s| (Some(s.gravity.sqrt()), None);
pub const GRAVITY: Get = |s| (Some(s.gravity), None);
pub const OUTLET: Get = |s| (Some(s.outlet), None);
pub const D_MINUS_1: Get = |s| (Some(s.outlet - 1.0), None);
pub const D_SQUARED: Get = |s| (Some(s.outlet * s.outlet), None);
/// `<s>/<s0>` with both relative errors in quadrature.
pub const NORMALISED: Get = |s| match (s.mean_size, s.s0) {
    (Some(m), Some(s0)) if s0 > 0.0 => {
        let y = m / s0;
        let rel =
            (s.mean_size_error.unwrap_or(0.0) / m.max(1e-300)).hypot(s.s0_err.unwrap_or(0.0) / s0);
        (Some(y), Some(y * rel))
    }
    _ => (None, None),
};
/// `E_k^0.5`, error `err / (2 sqrt(E_k))`.
pub const SQRT_E: Get = |s| match s.kinetic_energy_mm2_s2 {
    Some(e) if e > 0.0 => (
        Some(e.sqrt()),
        s.kinetic_energy_mm2_s2_error.map(|x| x / (2.0 * e.sqrt())),
    ),
    _ => (None, None),
};

/// A panel with one point series per group (`per`), each with the lines
/// `line` gives for its key and points; `hidden` counts the points the log
/// axes cannot show.
pub fn grouped_panel(
    study: &Study,
    per: Per,
    (x_label, y_label): (&str, &str),
    (x_log, y_log): (bool, bool),
    (x, y): (Get, Get),
    line: impl Fn(f64, &[Pt]) -> Vec<Line>,
    hidden: &mut usize,
) -> Panel {
    let mut panel = Panel::new("", x_label, y_label, x_log, y_log);
    panel.legend_title = per.legend().into();
    for (i, (key, members)) in study.groups(per).iter().enumerate() {
        let mut s = Series::new(per.label(*key), i);
        s.points = pts(members, x, y, (x_log, y_log), hidden);
        s.lines = line(*key, &s.points);
        // Without a fitted law, a thin guide line makes each group readable.
        s.connect = s.lines.is_empty();
        panel.series.push(s);
    }
    panel
}

pub fn no_lines(_: f64, _: &[Pt]) -> Vec<Line> {
    Vec::new()
}

pub fn x_span(points: &[Pt]) -> Option<(f64, f64)> {
    let lo = points.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let hi = points.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// A power law drawn over the x range of its points.
pub fn power_line(r: &AnalysisReport, relation: &str, group: &str, points: &[Pt]) -> Vec<Line> {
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

/// `k exp(rate D^2)` drawn over the range of its points, whose x is `D²`:
/// a straight line on a log y axis, so its two ends are enough.
pub fn exp_line(law: Option<ExpLaw>, points: &[Pt], dashed: bool) -> Vec<Line> {
    match (law, x_span(points)) {
        (Some(l), Some((a, b))) => vec![Line {
            pts: [a, b].into_iter().map(|d2| (d2, l.eval(d2))).collect(),
            dashed,
        }],
        _ => Vec::new(),
    }
}
