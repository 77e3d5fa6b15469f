//! The colour bar: the colour map beside the panels, with its ticks, the
//! clipping triangles and, in lab units, a second axis in mm/s.

use super::{fit_size, opaque, Anchor, Shape, TEXT_COLOUR};
use crate::colour::{speed_value, ColourNorm};
use crate::frame::Frame;
use crate::text::text_width;

/// Most ticks a bar of this length holds without crowding.
const MAX_TICKS: usize = 9;

/// The colour bar beside the panels: the colour map with its ticks (and,
/// in lab units, a second axis in mm/s).
pub struct Bar {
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
    /// The bar of `norm` for these frames, its widths measured on the
    /// densest tick set (the set itself is chosen by [`Bar::choose_ticks`]
    /// once the bar's length is known); `lab_units` adds a mm/s axis.
    pub fn new(norm: &ColourNorm, frames: &[Frame], lab_units: bool, fs: f32) -> Self {
        let tick_size = 0.85 * fs;
        let ticks = norm.ticks(MAX_TICKS);
        let secondary = if lab_units {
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
    }

    /// As many ticks as a bar beside a panel `ph` pixels high holds.
    pub fn choose_ticks(&mut self, norm: &ColourNorm, frames: &[Frame], ph: f32, fs: f32) {
        let bar_len = ph - 1.6 * Bar::bar_w(fs);
        let max_n = ((bar_len / (2.0 * self.tick_size)) as usize).clamp(2, MAX_TICKS);
        self.ticks = norm.ticks(max_n);
        if self.secondary.is_some() {
            self.secondary = norm
                .mm_per_s_factor(frames)
                .map(|f| norm.ticks_scaled(f, max_n));
        }
    }

    pub fn bar_w(fs: f32) -> f32 {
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
    pub fn width(&self, fs: f32) -> f32 {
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

    /// The bar's shapes, left edge at `x_left`, beside a panel at `panel_y`
    /// `ph` pixels high; and its rectangle `[x, y, width, height]`.
    pub fn shapes(&self, x_left: f32, panel_y: f32, ph: f32, fs: f32) -> (Vec<Shape>, [f32; 4]) {
        let bar = self;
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
}
