//! Draws a [`Figure`] with plotters, one renderer for both backends (SVG and
//! PNG): panels, legends, error bars, markers and lines.

use super::axis::{fmt_tick, panel_ranges, Axis};
use super::{Figure, Panel, Pt};
use anyhow::{anyhow, Result};
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

/// DejaVu Sans, committed to the repository: PNG text needs a font and the
/// default build must not depend on system font libraries.
static FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");
const FONT_NAME: &str = "sans-serif";

pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file (checked by the tests).
        let _ = plotters::style::register_font(FONT_NAME, FontStyle::Normal, FONT);
    });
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

pub fn render<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<()> {
    root.fill(&WHITE).map_err(err)?;
    let body = root.titled(&fig.title, font(24)).map_err(err)?;
    let areas = body.split_evenly(super::grid(fig.panels.len()));
    for (a, p) in areas.iter().zip(&fig.panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(err)?;
    Ok(())
}
