//! PNG / raw RGB output: the scene rasterised with tiny-skia (anti-aliased
//! disks), text drawn from the embedded font.

use crate::frame::Frame;
use crate::options::RenderOptions;
use crate::scene::{self, Anchor, Rgba, Scene, Shape};
use crate::text;
use anyhow::{anyhow, Context, Result};
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use tiny_skia::{Color, FillRule, Mask, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

/// Renders frames side by side into raw 8-bit RGB pixels, row-major from the
/// top-left: returns (width, height, pixels) with width x height exactly
/// as requested in `opts`.
pub fn render_rgb(frames: &[Frame], opts: &RenderOptions) -> Result<(u32, u32, Vec<u8>)> {
    let scene = scene::build(frames, opts)?;
    let pixmap = rasterise(&scene)?;
    let rgb = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    Ok((scene.width, scene.height, rgb))
}

/// Writes frames side by side as an 8-bit RGB PNG.
pub fn render_png(frames: &[Frame], opts: &RenderOptions, path: &Path) -> Result<()> {
    let (w, h, rgb) = render_rgb(frames, opts)?;
    write_png(path, w, h, &rgb)
}

/// Encodes raw RGB pixels as a PNG file.
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut enc = png::Encoder::new(BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Per-row filter choice: images of flat disks compress several-fold.
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(())
}

fn paint(c: Rgba) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(c[0], c[1], c[2], c[3]);
    p.anti_alias = true;
    p
}

/// Strokes `path` (when there is one: a degenerate path is `None`) with a
/// line `width` pixels wide.
fn stroke(
    pm: &mut Pixmap,
    path: Option<tiny_skia::Path>,
    width: f32,
    c: Rgba,
    mask: Option<&Mask>,
) {
    if let Some(path) = path {
        let stroke = Stroke {
            width,
            ..Default::default()
        };
        pm.stroke_path(&path, &paint(c), &stroke, Transform::identity(), mask);
    }
}

fn rasterise(scene: &Scene) -> Result<Pixmap> {
    let mut pm = Pixmap::new(scene.width, scene.height)
        .ok_or_else(|| anyhow!("cannot allocate a {}x{} image", scene.width, scene.height))?;
    let b = scene.background;
    pm.fill(Color::from_rgba8(b[0], b[1], b[2], 255));
    for s in &scene.shapes {
        draw(&mut pm, s, None);
    }
    Ok(pm)
}

fn draw(pm: &mut Pixmap, shape: &Shape, mask: Option<&Mask>) {
    let id = Transform::identity();
    match shape {
        Shape::Rect { x, y, w, h, fill } => {
            if let Some(r) = Rect::from_xywh(*x, *y, *w, *h) {
                pm.fill_rect(r, &paint(*fill), id, mask);
            }
        }
        Shape::Grain(g) => {
            if let Some(path) = PathBuilder::from_circle(g.cx, g.cy, g.r) {
                pm.fill_path(&path, &paint(g.fill), FillRule::Winding, id, mask);
            }
            // Outline inside the rim, so the disk keeps its true size.
            let ro = g.r - 0.5 * g.outline_w;
            if ro > 0.0 {
                let circle = PathBuilder::from_circle(g.cx, g.cy, ro);
                stroke(pm, circle, g.outline_w, g.outline, mask);
            }
        }
        Shape::Ring {
            cx,
            cy,
            r,
            width,
            colour,
        } => {
            stroke(
                pm,
                PathBuilder::from_circle(*cx, *cy, r.max(0.01)),
                *width,
                *colour,
                mask,
            );
        }
        Shape::Line(l) => {
            let mut pb = PathBuilder::new();
            pb.move_to(l.x1, l.y1);
            pb.line_to(l.x2, l.y2);
            stroke(pm, pb.finish(), l.width, l.colour, mask);
        }
        Shape::Polygon { points, fill } => {
            let mut pb = PathBuilder::new();
            for (k, p) in points.iter().enumerate() {
                if k == 0 {
                    pb.move_to(p[0], p[1]);
                } else {
                    pb.line_to(p[0], p[1]);
                }
            }
            pb.close();
            if let Some(path) = pb.finish() {
                pm.fill_path(&path, &paint(*fill), FillRule::Winding, id, mask);
            }
        }
        Shape::Gradient { x, y, w, h, map } => {
            // One exact colour per pixel row (t at the row centre).
            let (r0, r1) = (y.round() as i32, (y + h).round() as i32);
            for row in r0..r1 {
                let t = ((y + h) - (row as f32 + 0.5)) / h;
                let c = map.at(t as f64);
                if let Some(rect) = Rect::from_xywh(*x, row as f32, *w, 1.0) {
                    let mut p = paint([c[0], c[1], c[2], 255]);
                    p.anti_alias = false;
                    pm.fill_rect(rect, &p, id, mask);
                }
            }
        }
        Shape::Text {
            x,
            y,
            text,
            size,
            colour,
            anchor,
            vertical,
        } => draw_text(pm, *x, *y, text, *size, *colour, *anchor, *vertical),
        Shape::Clip { x, y, w, h, shapes } => {
            let clip = Rect::from_xywh(*x, *y, *w, *h)
                .map(PathBuilder::from_rect)
                .and_then(|path| {
                    let mut m = Mask::new(pm.width(), pm.height())?;
                    m.fill_path(&path, FillRule::Winding, true, id);
                    Some(m)
                });
            for s in shapes {
                draw(pm, s, clip.as_ref());
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn draw_text(
    pm: &mut Pixmap,
    x: f32,
    y: f32,
    s: &str,
    size: f32,
    c: Rgba,
    anchor: Anchor,
    vertical: bool,
) {
    let shift = match anchor {
        Anchor::Start => 0.0,
        Anchor::Middle => -0.5 * text::text_width(s, size),
        Anchor::End => -text::text_width(s, size),
    };
    let (w, h) = (pm.width() as i32, pm.height() as i32);
    let (ox, oy) = (x.round() as i32, y.round() as i32);
    let shift = shift.round() as i32;
    let alpha = c[3] as f32 / 255.0;
    let data = pm.data_mut();
    text::rasterise(s, size, |u, v, cov| {
        let u = u + shift;
        // Horizontal: (u, v) -> (x + u, y + v). Vertical (reads upwards):
        // the text direction maps to -y and "down" of the glyph to +x.
        let (px, py) = if vertical {
            (ox + v, oy - u)
        } else {
            (ox + u, oy + v)
        };
        if px < 0 || py < 0 || px >= w || py >= h {
            return;
        }
        let a = (cov * alpha).clamp(0.0, 1.0);
        let i = 4 * (py * w + px) as usize;
        // The canvas is opaque, so premultiplied equals straight colour.
        for k in 0..3 {
            let d = data[i + k] as f32;
            data[i + k] = (d + (c[k] as f32 - d) * a).round() as u8;
        }
    });
}
