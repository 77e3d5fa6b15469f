//! Layout: turns frames and options into a list of shapes in pixel
//! coordinates (y down). The PNG rasteriser and the SVG writer both draw this
//! one scene, so the two outputs agree.
//!
//! This file holds the shapes and the layout of the whole image; one silo's
//! panel is drawn in `scene/panel.rs`, the colour bar in `scene/colour_bar.rs`.

use crate::colour::{format_sig, ColourMap, ColourNorm, Rgb};
use crate::frame::{Frame, TAU_SECONDS};
use crate::options::{RenderOptions, View};
use crate::text::text_width;
use anyhow::{ensure, Result};

mod colour_bar;
mod panel;

use colour_bar::Bar;
pub use panel::outline_for;
use panel::panel;

pub type Rgba = [u8; 4];

/// Red ring of the arch grains: no viridis colour is red, so it stands out
/// whatever the speed colour underneath.
pub const ARCH_COLOUR: Rgb = [228, 26, 28];
/// Fill of the fixed base grains.
pub const FIXED_COLOUR: Rgb = [160, 160, 160];
pub const FIXED_OUTLINE: Rgb = [105, 105, 105];
pub const WALL_COLOUR: Rgb = [64, 64, 64];
/// Magenta dimension line marking the outlet span under the base.
pub const OUTLET_COLOUR: Rgb = [214, 0, 140];
pub const TEXT_COLOUR: Rgb = [25, 25, 25];
pub const FRAME_COLOUR: Rgb = [170, 170, 170];

/// Wall thickness as drawn, grain diameters (the wall itself is the plane
/// x = 0 or x = W; the drawn slab lies outside the silo).
const WALL_DRAWN: f64 = 0.3;
pub fn opaque(c: Rgb) -> Rgba {
    [c[0], c[1], c[2], 255]
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GrainClass {
    Mobile { arch: bool },
    Fixed,
}

#[derive(Clone, Debug)]
pub enum Shape {
    Rect {
        x: f32,
        y: f32,
        w: f32,
        h: f32,
        fill: Rgba,
    },
    /// One grain.
    Grain(GrainDisk),
    /// A circle stroked with `width` centred on radius `r`.
    Ring {
        cx: f32,
        cy: f32,
        r: f32,
        width: f32,
        colour: Rgba,
    },
    Line(Segment),
    Polygon {
        points: Vec<[f32; 2]>,
        fill: Rgba,
    },
    /// Vertical colour-map gradient, start colour at the bottom.
    Gradient {
        x: f32,
        y: f32,
        w: f32,
        h: f32,
        map: ColourMap,
    },
    /// Text with its baseline through (x, y); `vertical` turns it 90°
    /// anticlockwise (reads upwards) about (x, y).
    Text {
        x: f32,
        y: f32,
        text: String,
        size: f32,
        colour: Rgba,
        anchor: Anchor,
        vertical: bool,
    },
    /// Shapes clipped to a rectangle (one panel).
    Clip {
        x: f32,
        y: f32,
        w: f32,
        h: f32,
        shapes: Vec<Shape>,
    },
}

/// One grain: a filled disk to scale with a thin outline on its rim.
#[derive(Clone, Debug)]
pub struct GrainDisk {
    pub cx: f32,
    pub cy: f32,
    pub r: f32,
    pub fill: Rgba,
    pub outline: Rgba,
    pub outline_w: f32,
    pub class: GrainClass,
    /// Index in `Frame::grains` or `Frame::fixed`.
    pub index: usize,
    /// Coloured value (NaN for fixed grains).
    pub value: f64,
}

/// A straight line from `(x1, y1)` to `(x2, y2)`, `width` pixels wide.
#[derive(Clone, Debug)]
pub struct Segment {
    pub x1: f32,
    pub y1: f32,
    pub x2: f32,
    pub y2: f32,
    pub width: f32,
    pub colour: Rgba,
}

impl Shape {
    /// A straight line from `(x1, y1)` to `(x2, y2)`.
    pub fn line(x1: f32, y1: f32, x2: f32, y2: f32, width: f32, colour: Rgba) -> Self {
        Shape::Line(Segment {
            x1,
            y1,
            x2,
            y2,
            width,
            colour,
        })
    }
}

pub struct Scene {
    pub width: u32,
    pub height: u32,
    pub background: Rgba,
    pub shapes: Vec<Shape>,
    pub layout: Layout,
}

/// Where one frame was drawn: pixel rectangle of its panel and the map
/// from silo coordinates (grain diameters, y up) to pixels (y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PanelGeometry {
    /// Left edge of the panel, pixels.
    pub x: f32,
    /// Top edge of the panel, pixels.
    pub y: f32,
    pub width: f32,
    pub height: f32,
    /// Pixels per grain diameter (the same along x and y, and for all panels).
    pub scale: f64,
    /// Silo x at the panel's left edge.
    pub world_x0: f64,
    /// Silo y at the panel's top edge.
    pub world_y1: f64,
}

impl PanelGeometry {
    /// Pixel position (x right, y down) of a point of the silo.
    pub fn to_pixel(&self, p: [f64; 2]) -> [f32; 2] {
        [self.x(p[0]), self.y(p[1])]
    }
    fn x(&self, x: f64) -> f32 {
        self.x + ((x - self.world_x0) * self.scale) as f32
    }
    fn y(&self, y: f64) -> f32 {
        self.y + ((self.world_y1 - y) * self.scale) as f32
    }
    fn len(&self, l: f64) -> f32 {
        (l * self.scale) as f32
    }
}

/// Geometry of an image: one panel per frame, and the colour bar's
/// rectangle [x, y, width, height] (pixels, start colour at the bottom).
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub panels: Vec<PanelGeometry>,
    pub colour_bar: Option<[f32; 4]>,
}

/// The layout `render_png` / `render_svg` / `render_rgb` use for these
/// frames and options (e.g. to annotate an image or to test it).
pub fn layout(frames: &[Frame], opts: &RenderOptions) -> Result<Layout> {
    Ok(build(frames, opts)?.layout)
}

/// World window (grain diameters) of one frame.
#[derive(Clone, Copy, Debug)]
struct Window {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

fn window(frame: &Frame, view: View) -> Result<Window> {
    let w = match view {
        View::Full => {
            let (lo, hi) = frame.y_extent().unwrap_or((-0.5, 1.0));
            Window {
                x0: -WALL_DRAWN - 0.2,
                x1: frame.width + WALL_DRAWN + 0.2,
                // Room under the base for the outlet marker and for grains
                // that just fell out (they are relocated below y = -1).
                y0: (lo - 0.1).clamp(-4.0, -1.4),
                y1: (hi + 0.3).max(1.0),
            }
        }
        View::Outlet { half_width, height } => {
            let c = 0.5 * frame.width;
            Window {
                x0: c - half_width,
                x1: c + half_width,
                y0: -1.6,
                y1: height,
            }
        }
        View::Window { x0, x1, y0, y1 } => Window { x0, x1, y0, y1 },
    };
    ensure!(
        w.x1 > w.x0 && w.y1 > w.y0 && [w.x0, w.x1, w.y0, w.y1].iter().all(|v| v.is_finite()),
        "empty or invalid view window {w:?}"
    );
    Ok(w)
}

fn caption(frame: &Frame) -> String {
    let t = frame.time_tau;
    format!(
        "D = {}   Γ = {}   t = {:.1} τ ({} s)",
        format_sig(frame.outlet, 3),
        format_sig(frame.gravity, 3),
        t,
        format_sig(t * TAU_SECONDS, 4)
    )
}

/// Default font size: scales with the image area, readable from 300 px up.
fn default_font_px(w: u32, h: u32) -> f32 {
    (0.021 * (w as f32 * h as f32).sqrt()).clamp(8.0, 40.0)
}

pub fn build(frames: &[Frame], opts: &RenderOptions) -> Result<Scene> {
    ensure!(!frames.is_empty(), "nothing to render: no frames");
    ensure!(
        opts.width > 0 && opts.height > 0,
        "image size must be positive, got {}x{}",
        opts.width,
        opts.height
    );
    let (wpx, hpx) = (opts.width as f32, opts.height as f32);
    let fs = opts
        .font_px
        .unwrap_or_else(|| default_font_px(opts.width, opts.height));
    let margin = 0.8 * fs;
    let title_h = if opts.title.is_some() { 1.8 * fs } else { 0.0 };
    let cap_h = if opts.caption { 1.5 * fs } else { 0.0 };
    let panel_gap = 1.2 * fs;
    let bar_gap = 1.0 * fs;

    let norm = ColourNorm::new(
        opts.colour_map,
        opts.speed_unit,
        opts.scale,
        opts.range,
        frames,
    )?;

    let bar = opts
        .colour_bar
        .then(|| Bar::new(&norm, frames, opts.lab_units, fs));
    let bar_block = bar.as_ref().map(|b| b.width(fs) + bar_gap).unwrap_or(0.0);

    // One scale for all panels, so silos side by side are comparable, and
    // one y range, so their bases line up.
    let mut wins = frames
        .iter()
        .map(|f| window(f, opts.view))
        .collect::<Result<Vec<_>>>()?;
    let y0 = wins.iter().map(|w| w.y0).fold(f64::INFINITY, f64::min);
    let y1 = wins.iter().map(|w| w.y1).fold(f64::NEG_INFINITY, f64::max);
    for w in &mut wins {
        w.y0 = y0;
        w.y1 = y1;
    }
    let n = frames.len() as f32;
    let avail_w = wpx - 2.0 * margin - bar_block - (n - 1.0) * panel_gap;
    let avail_h = hpx - 2.0 * margin - title_h - cap_h;
    let sum_ww: f64 = wins.iter().map(|w| w.x1 - w.x0).sum();
    let scale = (avail_w as f64 / sum_ww)
        .min(avail_h as f64 / (y1 - y0))
        .max(1e-3);
    let ph = ((y1 - y0) * scale) as f32;
    let pws: Vec<f32> = wins
        .iter()
        .map(|w| ((w.x1 - w.x0) * scale) as f32)
        .collect();
    let content_w = pws.iter().sum::<f32>() + (n - 1.0) * panel_gap + bar_block;
    let left = 0.5 * (wpx - content_w);
    let panel_y = margin + title_h + cap_h + 0.5 * (avail_h - ph).max(0.0);

    let mut shapes = Vec::new();
    let bg = opaque(opts.background);

    if let Some(title) = &opts.title {
        shapes.push(Shape::Text {
            x: 0.5 * wpx,
            y: margin + 1.2 * fs,
            text: title.clone(),
            size: fit_size(title, 1.15 * fs, wpx - 2.0 * margin),
            colour: opaque(TEXT_COLOUR),
            anchor: Anchor::Middle,
            vertical: false,
        });
    }

    let mut panels = Vec::new();
    let mut px = left;
    for ((frame, win), &pw) in frames.iter().zip(&wins).zip(&pws) {
        if opts.caption {
            let text = caption(frame);
            shapes.push(Shape::Text {
                x: px + 0.5 * pw,
                y: panel_y - 0.45 * fs,
                // Side by side, captions stay within their panels so that
                // neighbours never touch.
                size: fit_size(
                    &text,
                    fs,
                    if frames.len() > 1 {
                        0.96 * pw
                    } else {
                        pw + panel_gap
                    },
                ),
                text,
                colour: opaque(TEXT_COLOUR),
                anchor: Anchor::Middle,
                vertical: false,
            });
        }
        let geom = PanelGeometry {
            x: px,
            y: panel_y,
            width: pw,
            height: ph,
            scale,
            world_x0: win.x0,
            world_y1: win.y1,
        };
        panels.push(geom);
        shapes.push(Shape::Clip {
            x: px,
            y: panel_y,
            w: pw,
            h: ph,
            shapes: panel(frame, win, &geom, &norm, opts),
        });
        if opts.view != View::Full {
            // A thin frame shows where the crop cuts the pile.
            shapes.extend(frame_lines(px, panel_y, pw, ph));
        }
        px += pw + panel_gap;
    }

    let mut bar_rect = None;
    if let Some(mut bar) = bar {
        bar.choose_ticks(&norm, frames, ph, fs);
        let x = px - panel_gap + bar_gap;
        let (bar_shapes, rect) = bar.shapes(x, panel_y, ph, fs);
        shapes.extend(bar_shapes);
        bar_rect = Some(rect);
    }

    Ok(Scene {
        width: opts.width,
        height: opts.height,
        background: bg,
        shapes,
        layout: Layout {
            panels,
            colour_bar: bar_rect,
        },
    })
}

/// Shrinks `size` so that `text` fits in `max_w` pixels.
fn fit_size(text: &str, size: f32, max_w: f32) -> f32 {
    let w = text_width(text, size);
    if w > max_w && w > 0.0 {
        (size * max_w / w).max(1.0)
    } else {
        size
    }
}

fn frame_lines(x: f32, y: f32, w: f32, h: f32) -> Vec<Shape> {
    let c = opaque(FRAME_COLOUR);
    let l = |x1, y1, x2, y2| Shape::line(x1, y1, x2, y2, 1.0, c);
    vec![
        l(x, y, x + w, y),
        l(x + w, y, x + w, y + h),
        l(x + w, y + h, x, y + h),
        l(x, y + h, x, y),
    ]
}
