//! A small plotting layer over plotters: a figure is described as plain
//! data ([`Figure`]: panels, point series with error bars, lines) and drawn
//! by one renderer for both backends, so the SVG and the PNG always show the
//! same thing.
//!
//! This file holds the description; `plot/axis.rs` the axes (ranges and
//! ticks) and `plot/draw.rs` the drawing with plotters.

mod axis;
mod draw;

pub use axis::{fmt_tick, linear_ticks, log_ticks};

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;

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

/// The panels' layout, (rows, columns): one row of up to three, else rows
/// of two columns or more (four panels are two by two).
pub fn grid(panels: usize) -> (usize, usize) {
    match panels {
        0..=3 => (1, panels.max(1)),
        n => {
            let cols = n.div_ceil(2).clamp(2, 3);
            (n.div_ceil(cols), cols)
        }
    }
}

/// Pixel size of a figure: 960 x 640 for one panel, 700 x 600 per panel
/// of its [`grid`] else.
pub fn size(fig: &Figure) -> (u32, u32) {
    if let Some(s) = fig.size {
        return s;
    }
    match fig.panels.len() {
        0 | 1 => (960, 640),
        n => {
            let (rows, cols) = grid(n);
            (700 * cols as u32, 600 * rows as u32)
        }
    }
}

/// Writes `stem.svg` and `stem.png` in `dir`.
pub fn write_figure(fig: &Figure, dir: &Path) -> Result<Vec<String>> {
    draw::register_font();
    let (svg, png) = (format!("{}.svg", fig.stem), format!("{}.png", fig.stem));
    let dims = size(fig);
    draw::render(
        SVGBackend::new(&dir.join(&svg), dims).into_drawing_area(),
        fig,
    )
    .map_err(|e| anyhow!("{svg}: {e:#}"))?;
    draw::render(
        BitMapBackend::new(&dir.join(&png), dims).into_drawing_area(),
        fig,
    )
    .map_err(|e| anyhow!("{png}: {e:#}"))?;
    Ok(vec![svg, png])
}
