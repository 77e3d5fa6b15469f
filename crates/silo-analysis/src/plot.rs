//! A small plotting layer over plotters: a figure is described as plain
//! data ([`Figure`]: panels, point series with error bars, lines) and drawn
//! by one renderer for both backends, so the SVG and the PNG always show the
//! same thing.

use anyhow::{anyhow, Result};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans, committed to the repository: PNG text needs a font and the
/// default build must not depend on system font libraries.
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
const FONT_NAME: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file (checked by the tests).
        let _ = plotters::style::register_font(FONT_NAME, FontStyle::Normal, FONT);
    });
}

/// Tableau 10: distinct, colour-blind-friendlier than plotters' palette.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pt {
    pub x: f64,
    pub y: f64,
    pub xerr: Option<f64>,
    pub yerr: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub pts: Vec<(f64, f64)>,
    pub dashed: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub color: RGBColor,
    /// 0 circle, 1 square, 2 triangle, 3 none.
    pub marker: usize,
    pub points: Vec<Pt>,
    /// Drawn as hollow markers (e.g. the extrapolated limit).
    pub open_points: Vec<Pt>,
    /// Join the points, in order of x, by a thin line (a guide to the eye).
    pub connect: bool,
    pub lines: Vec<Line>,
}

impl Series {
    pub fn new(label: impl Into<String>, i: usize) -> Self {
        Series {
            label: label.into(),
            color: color(i),
            marker: i % 3,
            points: Vec::new(),
            open_points: Vec::new(),
            connect: false,
            lines: Vec::new(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub caption: String,
    pub x_label: String,
    pub y_label: String,
    pub x_log: bool,
    pub y_log: bool,
    pub series: Vec<Series>,
    /// Dashed grey reference lines (value, legend text).
    pub hlines: Vec<(f64, String)>,
    pub vlines: Vec<(f64, String)>,
    pub legend_title: String,
    /// Values the x axis must span (e.g. a scan grid with no score at all).
    pub x_extent: Vec<f64>,
    /// Shown when nothing can be drawn.
    pub empty_note: String,
    /// Values the y axis must span.
    pub y_extent: Vec<f64>,
    /// Categorical y axis: ticks at these values with these labels (empty:
    /// numeric ticks).
    pub y_ticks: Vec<(f64, String)>,
    /// Width of the y label area in pixels (default 78).
    pub y_label_area: Option<u32>,
}

impl Panel {
    pub fn new(caption: &str, x_label: &str, y_label: &str, x_log: bool, y_log: bool) -> Self {
        Panel {
            caption: caption.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_log,
            y_log,
            series: Vec::new(),
            hlines: Vec::new(),
            vlines: Vec::new(),
            legend_title: String::new(),
            x_extent: Vec::new(),
            empty_note: "no data".into(),
            y_extent: Vec::new(),
            y_ticks: Vec::new(),
            y_label_area: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File name without extension, e.g. "fig02_s_vs_sqrt_gamma".
    pub stem: String,
    pub title: String,
    /// One-sentence description for the HTML report.
    pub caption: String,
    pub panels: Vec<Panel>,
    /// Pixel size; `None`: [`size`]'s default for the number of panels.
    pub size: Option<(u32, u32)>,
}

/// Tick labels: plain decimals in a readable range, else `1e-4` style.
pub fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e4).contains(&a) {
        let e = a.log10().floor();
        let m = v / 10f64.powf(e);
        if (m.abs() - 1.0).abs() < 1e-9 {
            return format!("{}1e{}", if v < 0.0 { "-" } else { "" }, e as i64);
        }
        return format!("{m:.3}e{}", e as i64).replace(".000e", "e");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    // Keep at most 4 significant digits so labels stay short.
    let sig = format!(
        "{:.*}",
        (3 - a.log10().floor() as i64).clamp(0, 6) as usize,
        v
    );
    let sig = if sig.contains('.') {
        sig.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        sig
    };
    if sig.len() < s.len() {
        sig
    } else {
        s.to_string()
    }
}

/// Nice linear ticks (1, 2 or 5 times a power of ten apart) within `[lo, hi]`.
pub fn linear_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let raw = (hi - lo) / target.max(1) as f64;
    if !raw.is_finite() || raw <= 0.0 {
        return vec![lo];
    }
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// Ticks of a log axis over `[lo, hi]`: powers of ten over many decades,
/// 1-2-5 over a few, 1..9 over about one, nice linear ticks over less.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi >= lo) {
        // Not a log axis: the loop below would never end on an infinite one.
        return linear_ticks(lo, hi, 5)
            .into_iter()
            .filter(|v| *v > 0.0)
            .collect();
    }
    let decades = (hi / lo).log10();
    let mantissas: &[f64] = if decades > 3.5 {
        &[1.0]
    } else if decades > 1.5 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    };
    let step = if decades > 10.0 {
        (decades / 8.0).ceil() as i32
    } else {
        1
    };
    let mut out = Vec::new();
    let mut k = lo.log10().floor() as i32;
    while 10f64.powi(k) <= hi {
        for m in mantissas {
            let v = m * 10f64.powi(k);
            if v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9) {
                out.push(v);
            }
        }
        k += step;
    }
    if out.len() < 3 {
        out = linear_ticks(lo, hi, 5)
            .into_iter()
            .filter(|v| *v > 0.0)
            .collect();
    }
    out
}

/// An axis with our own ticks: [`log_ticks`] or [`linear_ticks`] (plotters'
/// own log axis puts no tick at all on a range within one decade).
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    /// Fixed ticks (a categorical axis) instead of computed ones.
    ticks: Option<Vec<f64>>,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        limit.0 + (t * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Only bold (labelled) lines; the light-line request gets none.
        if hint.weight().allow_light_points() {
            return Vec::new();
        }
        if let Some(t) = &self.ticks {
            return t.clone();
        }
        if self.log {
            log_ticks(self.lo, self.hi)
        } else {
            linear_ticks(self.lo, self.hi, 7)
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Data range of an axis, padded by 5 % (in log space for log axes).
fn axis_range(vals: &[f64], log: bool) -> (f64, f64) {
    let v: Vec<f64> = vals
        .iter()
        .copied()
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .collect();
    if v.is_empty() {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if log {
        let (mut l, mut h) = (lo.ln(), hi.ln());
        if h - l < 1e-9 {
            l -= std::f64::consts::LN_2;
            h += std::f64::consts::LN_2;
        }
        let pad = 0.05 * (h - l);
        ((l - pad).exp(), (h + pad).exp())
    } else {
        let (mut l, mut h) = (lo, hi);
        if h - l < 1e-12 * h.abs().max(1e-300) {
            let d = 0.5 * h.abs().max(1e-3);
            l -= d;
            h += d;
        }
        let pad = 0.05 * (h - l);
        (l - pad, h + pad)
    }
}

fn panel_ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for s in &p.series {
        for pt in s.points.iter().chain(&s.open_points) {
            xs.push(pt.x);
            ys.push(pt.y);
            if let Some(e) = pt.xerr {
                xs.extend([pt.x - e, pt.x + e]);
            }
            if let Some(e) = pt.yerr {
                ys.extend([pt.y - e, pt.y + e]);
            }
        }
        for l in &s.lines {
            for &(x, y) in &l.pts {
                xs.push(x);
                ys.push(y);
            }
        }
    }
    ys.extend(p.hlines.iter().map(|h| h.0));
    xs.extend(p.vlines.iter().map(|v| v.0));
    xs.extend(&p.x_extent);
    ys.extend(&p.y_extent);
    let (mut xr, mut yr) = (axis_range(&xs, p.x_log), axis_range(&ys, p.y_log));
    // Error bars reaching below zero must not drag a log axis down by
    // decades: keep the lower end within two decades of the lowest value.
    for (r, vals, log) in [(&mut xr, &xs, p.x_log), (&mut yr, &ys, p.y_log)] {
        if log {
            let min_val = vals
                .iter()
                .copied()
                .filter(|v| v.is_finite() && *v > 0.0)
                .fold(f64::INFINITY, f64::min);
            if min_val.is_finite() && r.0 < min_val * 1e-2 {
                r.0 = min_val * 1e-2;
            }
        }
    }
    (xr, yr)
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e:?}")
}

fn font(size: u32) -> TextStyle<'static> {
    (FONT_NAME, size).into_font().color(&BLACK)
}

fn marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    kind: usize,
    style: ShapeStyle,
) -> Result<()> {
    match kind {
        0 => area.draw(&Circle::new((x, y), 4, style)).map_err(err),
        1 => area
            .draw(&Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], style))
            .map_err(err),
        2 => area
            .draw(&Polygon::new(
                vec![(x, y - 5), (x + 5, y + 4), (x - 5, y + 4)],
                style,
            ))
            .map_err(err),
        _ => Ok(()),
    }
}

/// Draws the legend of a panel in its own strip, so it never hides data.
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()> {
    let mut y = 60;
    if !p.legend_title.is_empty() {
        area.draw(&Text::new(p.legend_title.clone(), (8, y - 10), font(16)))
            .map_err(err)?;
        y += 16;
    }
    let entries = p.series.iter().filter(|s| !s.label.is_empty());
    for s in entries {
        let has_line = !s.lines.is_empty();
        if has_line {
            let dashed = s.lines.iter().all(|l| l.dashed);
            let st = s.color.stroke_width(2);
            if dashed {
                for k in 0..2 {
                    area.draw(&PathElement::new(
                        vec![(6 + 12 * k, y), (13 + 12 * k, y)],
                        st,
                    ))
                    .map_err(err)?;
                }
            } else {
                area.draw(&PathElement::new(vec![(6, y), (30, y)], st))
                    .map_err(err)?;
            }
        }
        if !s.points.is_empty() {
            marker(area, (18, y), s.marker, s.color.filled())?;
        } else if !s.open_points.is_empty() {
            marker(area, (18, y), s.marker, s.color.stroke_width(2))?;
        }
        area.draw(&Text::new(s.label.clone(), (38, y - 8), font(15)))
            .map_err(err)?;
        y += 22;
    }
    for (_, label) in p.hlines.iter().chain(&p.vlines).filter(|l| !l.1.is_empty()) {
        let st = RGBColor(90, 90, 90).stroke_width(1);
        for k in 0..2 {
            area.draw(&PathElement::new(
                vec![(6 + 12 * k, y), (13 + 12 * k, y)],
                st,
            ))
            .map_err(err)?;
        }
        area.draw(&Text::new(label.clone(), (38, y - 8), font(15)))
            .map_err(err)?;
        y += 22;
    }
    Ok(())
}

/// Markers in pixel offsets around each data point: circle, square,
/// triangle (kind 3: none).
fn draw_markers<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    pts: &[(f64, f64)],
    kind: usize,
    style: ShapeStyle,
) -> Result<()>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let at = pts.iter().copied();
    match kind {
        0 => chart
            .draw_series(at.map(|c| EmptyElement::at(c) + Circle::new((0, 0), 4, style)))
            .map(|_| ()),
        1 => chart
            .draw_series(
                at.map(|c| EmptyElement::at(c) + Rectangle::new([(-4, -4), (4, 4)], style)),
            )
            .map(|_| ()),
        2 => {
            if style.filled {
                chart
                    .draw_series(at.map(|c| {
                        EmptyElement::at(c) + Polygon::new(vec![(0, -5), (5, 4), (-5, 4)], style)
                    }))
                    .map(|_| ())
            } else {
                chart
                    .draw_series(at.map(|c| {
                        EmptyElement::at(c)
                            + PathElement::new(vec![(0, -5), (5, 4), (-5, 4), (0, -5)], style)
                    }))
                    .map(|_| ())
            }
        }
        _ => Ok(()),
    }
    .map_err(err)
}

/// One-standard-error bars of `pts`, clamped to the frame `[x0, x1] x [y0, y1]`
/// (a log axis cannot show `y - err <= 0`).
fn draw_error_bars<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    pts: &[Pt],
    style: ShapeStyle,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<()>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let clamp_y = |v: f64| v.clamp(y0, y1);
    let clamp_x = |v: f64| v.clamp(x0, x1);
    for pt in pts {
        if let Some(e) = pt.yerr {
            let (lo, hi) = (clamp_y(pt.y - e), clamp_y(pt.y + e));
            let bar = ErrorBar::new_vertical(pt.x, lo, pt.y, hi, style, 8);
            chart.draw_series(std::iter::once(bar)).map_err(err)?;
        }
        if let Some(e) = pt.xerr {
            let (lo, hi) = (clamp_x(pt.x - e), clamp_x(pt.x + e));
            let bar = ErrorBar::new_horizontal(pt.y, lo, pt.x, hi, style, 8);
            chart.draw_series(std::iter::once(bar)).map_err(err)?;
        }
    }
    Ok(())
}

fn draw_chart<DB, X, Y>(area: &DrawingArea<DB, Shift>, p: &Panel, xc: X, yc: Y) -> Result<()>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (x0, x1) = (xc.range().start, xc.range().end);
    let (y0, y1) = (yc.range().start, yc.range().end);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.caption, font(19))
        .margin(12)
        .x_label_area_size(56)
        .y_label_area_size(p.y_label_area.unwrap_or(78))
        .build_cartesian_2d(xc, yc)
        .map_err(err)?;
    let (x_log, y_log) = (p.x_log, p.y_log);
    let xf = |v: &f64| fmt_tick(*v);
    let yf = |v: &f64| {
        if p.y_ticks.is_empty() {
            fmt_tick(*v)
        } else {
            p.y_ticks
                .iter()
                .find(|t| (t.0 - v).abs() < 1e-9)
                .map(|t| t.1.clone())
                .unwrap_or_default()
        }
    };
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .x_labels(8)
        .y_labels(8)
        .label_style(font(15))
        .axis_desc_style(font(17))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(WHITE)
        .draw()
        .map_err(err)?;

    let grey = RGBColor(90, 90, 90).stroke_width(1);
    for (v, _) in &p.hlines {
        chart
            .draw_series(DashedLineSeries::new(vec![(x0, *v), (x1, *v)], 6, 4, grey))
            .map_err(err)?;
    }
    for (v, _) in &p.vlines {
        chart
            .draw_series(DashedLineSeries::new(vec![(*v, y0), (*v, y1)], 6, 4, grey))
            .map_err(err)?;
    }
    for s in &p.series {
        for l in &s.lines {
            let pts: Vec<(f64, f64)> = l
                .pts
                .iter()
                .copied()
                .filter(|(x, y)| {
                    x.is_finite() && y.is_finite() && (!y_log || *y > 0.0) && (!x_log || *x > 0.0)
                })
                .collect();
            let st = s.color.stroke_width(2);
            if l.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, st))
                    .map_err(err)?;
            } else {
                chart.draw_series(LineSeries::new(pts, st)).map_err(err)?;
            }
        }
        let bar = s.color.stroke_width(1);
        if s.connect {
            let mut guide: Vec<(f64, f64)> = s.points.iter().map(|p| (p.x, p.y)).collect();
            guide.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(guide, s.color.mix(0.6).stroke_width(1)))
                .map_err(err)?;
        }
        draw_error_bars(&mut chart, &s.points, bar, (x0, x1), (y0, y1))?;
        let filled: Vec<(f64, f64)> = s.points.iter().map(|p| (p.x, p.y)).collect();
        draw_markers(&mut chart, &filled, s.marker, s.color.filled())?;
        draw_error_bars(&mut chart, &s.open_points, bar, (x0, x1), (y0, y1))?;
        let open: Vec<(f64, f64)> = s.open_points.iter().map(|p| (p.x, p.y)).collect();
        draw_markers(&mut chart, &open, s.marker, s.color.stroke_width(2))?;
    }
    let empty = p
        .series
        .iter()
        .all(|s| s.points.is_empty() && s.open_points.is_empty() && s.lines.is_empty());
    if empty {
        // Centre the note on the plot area.
        let (w, h) = area.dim_in_pixel();
        let style = font(20);
        let tw = area
            .estimate_text_size(&p.empty_note, &style)
            .map(|s| s.0)
            .unwrap_or(100);
        area.draw(&Text::new(
            p.empty_note.clone(),
            ((w as i32 - tw as i32) / 2, h as i32 / 2),
            style,
        ))
        .map_err(err)?;
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()> {
    let has_legend = p.series.iter().any(|s| !s.label.is_empty())
        || p.hlines.iter().chain(&p.vlines).any(|l| !l.1.is_empty());
    let (w, _) = area.dim_in_pixel();
    let (plot, legend) = if has_legend {
        let lw = 170.min(w as i32 / 3);
        let (a, b) = area.split_horizontally(w as i32 - lw);
        (a, Some(b))
    } else {
        (area.clone(), None)
    };
    let ((x0, x1), (y0, y1)) = panel_ranges(p);
    let xa = Axis {
        lo: x0,
        hi: x1,
        log: p.x_log,
        ticks: None,
    };
    let ya = Axis {
        lo: y0,
        hi: y1,
        log: p.y_log,
        ticks: (!p.y_ticks.is_empty()).then(|| p.y_ticks.iter().map(|t| t.0).collect()),
    };
    draw_chart(&plot, p, xa, ya)?;
    if let Some(l) = legend {
        draw_legend(&l, p)?;
    }
    Ok(())
}

fn render<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<()> {
    root.fill(&WHITE).map_err(err)?;
    let body = root.titled(&fig.title, font(24)).map_err(err)?;
    let areas = body.split_evenly((1, fig.panels.len().max(1)));
    for (a, p) in areas.iter().zip(&fig.panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Pixel size of a figure: 960 x 640 for one panel, 700 wide per panel else.
pub fn size(fig: &Figure) -> (u32, u32) {
    if let Some(s) = fig.size {
        return s;
    }
    match fig.panels.len() {
        0 | 1 => (960, 640),
        n => (700 * n as u32, 600),
    }
}

/// Writes `stem.svg` and `stem.png` in `dir`.
pub fn write_figure(fig: &Figure, dir: &Path) -> Result<Vec<String>> {
    register_font();
    let (svg, png) = (format!("{}.svg", fig.stem), format!("{}.png", fig.stem));
    let dims = size(fig);
    render(
        SVGBackend::new(&dir.join(&svg), dims).into_drawing_area(),
        fig,
    )
    .map_err(|e| anyhow!("{svg}: {e:#}"))?;
    render(
        BitMapBackend::new(&dir.join(&png), dims).into_drawing_area(),
        fig,
    )
    .map_err(|e| anyhow!("{png}: {e:#}"))?;
    Ok(vec![svg, png])
}
