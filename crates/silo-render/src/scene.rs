//! Layout: turns frames and options into a list of shapes in pixel
//! coordinates (y down). The PNG rasteriser and the SVG writer both draw this
//! one scene, so the two outputs agree.

use crate::colour::{format_sig, speed_value, ColourMap, ColourNorm, Rgb};
use crate::frame::{Frame, FIXED_DIAMETER, TAU_SECONDS};
use crate::options::{RenderOptions, View};
use crate::text::text_width;
use anyhow::{ensure, Result};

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
/// Width of the arch ring, grain diameters (drawn inside the grain).
const ARCH_RING: f64 = 0.18;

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
    /// One grain: a filled disk to scale with a thin outline on its rim.
    Grain {
        cx: f32,
        cy: f32,
        r: f32,
        fill: Rgba,
        outline: Rgba,
        outline_w: f32,
        class: GrainClass,
        /// Index in `Frame::grains` or `Frame::fixed`.
        index: usize,
        /// Coloured value (NaN for fixed grains).
        value: f64,
    },
    /// A circle stroked with `width` centred on radius `r`.
    Ring {
        cx: f32,
        cy: f32,
        r: f32,
        width: f32,
        colour: Rgba,
    },
    Line {
        x1: f32,
        y1: f32,
        x2: f32,
        y2: f32,
        width: f32,
        colour: Rgba,
    },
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

impl Shape {
    /// A straight line from `(x1, y1)` to `(x2, y2)`.
    pub fn line(x1: f32, y1: f32, x2: f32, y2: f32, width: f32, colour: Rgba) -> Self {
        Shape::Line {
            x1,
            y1,
            x2,
            y2,
            width,
            colour,
        }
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

/// Relative luminance (sRGB, rough) in [0, 1].
fn luminance(c: Rgb) -> f64 {
    (0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64) / 255.0
}

/// Outline of a mobile grain: light on dark grains, dark on light ones, so
/// that neighbours of the same colour (a pile at rest is one colour) stay
/// separate disks.
pub fn outline_for(fill: Rgb) -> Rgba {
    if luminance(fill) < 0.45 {
        [255, 255, 255, 120]
    } else {
        [0, 0, 0, 90]
    }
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

/// Most ticks a bar of this length holds without crowding.
const MAX_TICKS: usize = 9;

struct Bar {
    norm: ColourNorm,
    ticks: Vec<(f64, String)>,
    secondary: Option<Vec<(f64, String)>>,
    tick_size: f32,
    prim_w: f32,
    sec_w: f32,
    clip_lo: bool,
    clip_hi: bool,
}

impl Bar {
    fn bar_w(fs: f32) -> f32 {
        fs
    }
    fn tick_len(fs: f32) -> f32 {
        0.3 * fs
    }
    fn gap(fs: f32) -> f32 {
        0.25 * fs
    }
    fn rot_w(fs: f32) -> f32 {
        1.4 * fs
    }
    fn width(&self, fs: f32) -> f32 {
        let side =
            |w: f32| Self::tick_len(fs) + Self::gap(fs) + w + Self::gap(fs) + Self::rot_w(fs);
        Self::bar_w(fs)
            + side(self.prim_w)
            + if self.secondary.is_some() {
                side(self.sec_w)
            } else {
                0.0
            }
    }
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

    let bar = opts.colour_bar.then(|| {
        let tick_size = 0.85 * fs;
        // Widths from the densest tick set; the set itself is chosen
        // once the bar's length is known (below).
        let ticks = norm.ticks(MAX_TICKS);
        let secondary = if opts.lab_units {
            norm.mm_per_s_factor(frames)
                .map(|f| norm.ticks_scaled(f, MAX_TICKS))
        } else {
            None
        };
        let widest = |t: &[(f64, String)]| {
            t.iter()
                .map(|(_, l)| text_width(l, tick_size))
                .fold(0.0f32, f32::max)
        };
        let values = || {
            frames
                .iter()
                .flat_map(|f| f.grains.iter().map(move |g| speed_value(norm.unit, f, g)))
        };
        Bar {
            prim_w: widest(&ticks),
            sec_w: secondary.as_deref().map(widest).unwrap_or(0.0),
            ticks,
            secondary,
            tick_size,
            clip_lo: values().any(|v| v < norm.lo),
            clip_hi: values().any(|v| v > norm.hi),
            norm: norm.clone(),
        }
    });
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
        let bar_len = ph - 1.6 * Bar::bar_w(fs);
        let max_n = ((bar_len / (2.0 * bar.tick_size)) as usize).clamp(2, MAX_TICKS);
        bar.ticks = norm.ticks(max_n);
        if bar.secondary.is_some() {
            bar.secondary = norm
                .mm_per_s_factor(frames)
                .map(|f| norm.ticks_scaled(f, max_n));
        }
        let x = px - panel_gap + bar_gap;
        let (bar_shapes, rect) = colour_bar(&bar, x, panel_y, ph, fs);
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

fn panel(
    frame: &Frame,
    win: &Window,
    m: &PanelGeometry,
    norm: &ColourNorm,
    opts: &RenderOptions,
) -> Vec<Shape> {
    let mut out = Vec::new();
    // Grains entirely outside the window are left out (smaller SVGs).
    let visible = |x: f64, y: f64, r: f64| {
        x + r >= win.x0 && x - r <= win.x1 && y + r >= win.y0 && y - r <= win.y1
    };
    let outline_w = m.len(0.04).max(0.6);

    if opts.show_walls {
        let wall = |xa: f64, xb: f64| Shape::Rect {
            x: m.x(xa),
            y: m.y(win.y1 + 1.0),
            w: m.len(xb - xa),
            h: m.len(win.y1 + 1.0 + 0.5),
            fill: opaque(WALL_COLOUR),
        };
        out.push(wall(-WALL_DRAWN, 0.0));
        out.push(wall(frame.width, frame.width + WALL_DRAWN));
    }

    if opts.show_fixed {
        let r = 0.5 * FIXED_DIAMETER;
        for (i, p) in frame.fixed.iter().enumerate() {
            if visible(p[0], p[1], r) {
                out.push(Shape::Grain {
                    cx: m.x(p[0]),
                    cy: m.y(p[1]),
                    r: m.len(r),
                    fill: opaque(FIXED_COLOUR),
                    outline: opaque(FIXED_OUTLINE),
                    outline_w,
                    class: GrainClass::Fixed,
                    index: i,
                    value: f64::NAN,
                });
            }
        }
    }

    let mut rings = Vec::new();
    for (i, g) in frame.grains.iter().enumerate() {
        let r = 0.5 * g.diameter;
        if !visible(g.pos[0], g.pos[1], r) {
            continue;
        }
        let fill = norm.colour(frame, g);
        let arch = opts.highlight_arch && frame.in_arch(i);
        out.push(Shape::Grain {
            cx: m.x(g.pos[0]),
            cy: m.y(g.pos[1]),
            r: m.len(r),
            fill: opaque(fill),
            outline: outline_for(fill),
            outline_w,
            class: GrainClass::Mobile { arch },
            index: i,
            value: speed_value(norm.unit, frame, g),
        });
        if arch {
            // Inside the rim, so it does not spill onto the neighbours.
            let w = m.len(ARCH_RING * g.diameter).max(1.5).min(m.len(r));
            rings.push(Shape::Ring {
                cx: m.x(g.pos[0]),
                cy: m.y(g.pos[1]),
                r: m.len(r) - 0.5 * w,
                width: w,
                colour: opaque(ARCH_COLOUR),
            });
        }
    }
    // Rings after all disks: a later neighbour's outline never covers them.
    out.extend(rings);

    if opts.show_outlet {
        // Dimension line under the base from rim surface to rim surface.
        let c = 0.5 * frame.width;
        let (xa, xb) = (c - 0.5 * frame.outlet, c + 0.5 * frame.outlet);
        let w = m.len(0.1).max(1.5);
        let col = opaque(OUTLET_COLOUR);
        let (y_line, y_tick_top, y_tick_bottom) = (m.y(-0.85), m.y(-0.55), m.y(-1.15));
        out.push(Shape::line(m.x(xa), y_line, m.x(xb), y_line, w, col));
        for x in [m.x(xa), m.x(xb)] {
            out.push(Shape::line(x, y_tick_top, x, y_tick_bottom, w, col));
        }
    }
    out
}

fn colour_bar(bar: &Bar, x_left: f32, panel_y: f32, ph: f32, fs: f32) -> (Vec<Shape>, [f32; 4]) {
    let mut out = Vec::new();
    let (bw, tl, gap, rot_w) = (
        Bar::bar_w(fs),
        Bar::tick_len(fs),
        Bar::gap(fs),
        Bar::rot_w(fs),
    );
    let text = opaque(TEXT_COLOUR);
    let mut x = x_left;
    let sec_label_x = x;
    if bar.secondary.is_some() {
        x += rot_w + gap + bar.sec_w + gap + tl;
    }
    let bar_x = x;
    let tri = 0.8 * bw;
    let (top, bottom) = (panel_y + tri, panel_y + ph - tri);
    let h = (bottom - top).max(1.0);
    let ypos = |t: f64| bottom - (t as f32) * h;
    let map = bar.norm.map;

    out.push(Shape::Gradient {
        x: bar_x,
        y: top,
        w: bw,
        h,
        map,
    });
    // Triangles (as matplotlib's "extend") where speeds fall outside the range.
    if bar.clip_hi {
        out.push(Shape::Polygon {
            points: vec![
                [bar_x, top],
                [bar_x + bw, top],
                [bar_x + 0.5 * bw, top - tri],
            ],
            fill: opaque(map.end()),
        });
    }
    if bar.clip_lo {
        out.push(Shape::Polygon {
            points: vec![
                [bar_x, bottom],
                [bar_x + bw, bottom],
                [bar_x + 0.5 * bw, bottom + tri],
            ],
            fill: opaque(map.start()),
        });
    }
    let edge = |x1, y1, x2, y2| Shape::line(x1, y1, x2, y2, 1.0, text);
    out.push(edge(bar_x, top, bar_x + bw, top));
    out.push(edge(bar_x + bw, top, bar_x + bw, bottom));
    out.push(edge(bar_x + bw, bottom, bar_x, bottom));
    out.push(edge(bar_x, bottom, bar_x, top));

    // Vertical centring of tick labels: digits are ~0.73 em tall.
    let dy = 0.36 * bar.tick_size;
    let xr = bar_x + bw;
    for (t, label) in &bar.ticks {
        let y = ypos(*t);
        out.push(edge(xr, y, xr + tl, y));
        out.push(Shape::Text {
            x: xr + tl + gap,
            y: y + dy,
            text: label.clone(),
            size: bar.tick_size,
            colour: text,
            anchor: Anchor::Start,
            vertical: false,
        });
    }
    out.push(Shape::Text {
        x: xr + tl + gap + bar.prim_w + gap + 1.0 * fs,
        y: top + 0.5 * h,
        text: bar.norm.label().to_string(),
        size: fit_size(bar.norm.label(), fs, h),
        colour: text,
        anchor: Anchor::Middle,
        vertical: true,
    });
    if let Some(sec) = &bar.secondary {
        for (t, label) in sec {
            let y = ypos(*t);
            out.push(edge(bar_x - tl, y, bar_x, y));
            out.push(Shape::Text {
                x: bar_x - tl - gap,
                y: y + dy,
                text: label.clone(),
                size: bar.tick_size,
                colour: text,
                anchor: Anchor::End,
                vertical: false,
            });
        }
        let label = "speed (mm/s)";
        out.push(Shape::Text {
            x: sec_label_x + 1.0 * fs,
            y: top + 0.5 * h,
            text: label.to_string(),
            size: fit_size(label, fs, h),
            colour: text,
            anchor: Anchor::Middle,
            vertical: true,
        });
    }
    (out, [bar_x, top, bw, h])
}
