//! SVG output, written by hand from the same scene as the PNG.
//!
//! Every grain (mobile and fixed) is exactly one `<circle>` with the true
//! radius and a class: `grain mobile`, `grain mobile arch` or `grain fixed`
//! (plus `data-index` and, for mobile grains, `data-value`, the coloured
//! speed), so the file can be restyled or inspected. Arch highlights are
//! separate `<path class="arch-ring">` rings.

use crate::frame::Frame;
use crate::options::RenderOptions;
use crate::scene::{self, Anchor, GrainClass, Rgba, Scene, Shape};
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;

/// Writes frames side by side as an SVG image of the requested pixel size.
pub fn render_svg(frames: &[Frame], opts: &RenderOptions, path: &Path) -> Result<()> {
    let svg = svg_string(frames, opts)?;
    std::fs::write(path, svg).with_context(|| format!("writing {}", path.display()))
}

/// The SVG document as a string.
pub fn svg_string(frames: &[Frame], opts: &RenderOptions) -> Result<String> {
    let scene = scene::build(frames, opts)?;
    Ok(write_scene(&scene))
}

fn colour(c: Rgba) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// fill="#rrggbb" plus fill-opacity when translucent.
fn paint_attr(name: &str, c: Rgba) -> String {
    if c[3] == 255 {
        format!("{name}=\"{}\"", colour(c))
    } else {
        format!(
            "{name}=\"{}\" {name}-opacity=\"{:.3}\"",
            colour(c),
            c[3] as f32 / 255.0
        )
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn write_scene(scene: &Scene) -> String {
    let mut out = String::new();
    let (w, h) = (scene.width, scene.height);
    let _ = writeln!(out, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Verdana, sans-serif">"#
    );
    let _ = writeln!(
        out,
        r#"<rect class="background" x="0" y="0" width="{w}" height="{h}" {}/>"#,
        paint_attr("fill", scene.background)
    );
    let mut clip_id = 0;
    for s in &scene.shapes {
        write_shape(&mut out, s, &mut clip_id);
    }
    out.push_str("</svg>\n");
    out
}

fn write_shape(out: &mut String, shape: &Shape, clip_id: &mut usize) {
    match shape {
        Shape::Rect { x, y, w, h, fill } => {
            let _ = writeln!(
                out,
                r#"<rect x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{h:.2}" {}/>"#,
                paint_attr("fill", *fill)
            );
        }
        Shape::Grain(g) => {
            let value = g.value;
            let (class, data) = match g.class {
                GrainClass::Mobile { arch: false } => {
                    ("grain mobile", format!(" data-value=\"{value:e}\""))
                }
                GrainClass::Mobile { arch: true } => {
                    ("grain mobile arch", format!(" data-value=\"{value:e}\""))
                }
                GrainClass::Fixed => ("grain fixed", String::new()),
            };
            let _ = writeln!(
                out,
                r#"<circle class="{class}" data-index="{}"{data} cx="{:.2}" cy="{:.2}" r="{:.3}" {} {} stroke-width="{:.2}"/>"#,
                g.index,
                g.cx,
                g.cy,
                g.r,
                paint_attr("fill", g.fill),
                paint_attr("stroke", g.outline),
                g.outline_w,
            );
        }
        Shape::Ring {
            cx,
            cy,
            r,
            width,
            colour: c,
        } => {
            // A closed path of two arcs (not a <circle>: one circle per grain).
            let _ = writeln!(
                out,
                r#"<path class="arch-ring" d="M {:.2} {cy:.2} a {r:.3} {r:.3} 0 1 0 {:.3} 0 a {r:.3} {r:.3} 0 1 0 {:.3} 0 z" fill="none" {} stroke-width="{width:.2}"/>"#,
                cx - r,
                2.0 * r,
                -2.0 * r,
                paint_attr("stroke", *c)
            );
        }
        Shape::Line(l) => {
            let _ = writeln!(
                out,
                r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" {} stroke-width="{:.2}"/>"#,
                l.x1,
                l.y1,
                l.x2,
                l.y2,
                paint_attr("stroke", l.colour),
                l.width,
            );
        }
        Shape::Polygon { points, fill } => {
            let pts: Vec<String> = points
                .iter()
                .map(|p| format!("{:.2},{:.2}", p[0], p[1]))
                .collect();
            let _ = writeln!(
                out,
                r#"<polygon points="{}" {}/>"#,
                pts.join(" "),
                paint_attr("fill", *fill)
            );
        }
        Shape::Gradient { x, y, w, h, map } => {
            let id = format!("cmap{clip_id}");
            *clip_id += 1;
            // y1 = 1 (bottom) is the start of the map.
            let _ = writeln!(
                out,
                r#"<defs><linearGradient id="{id}" x1="0" y1="1" x2="0" y2="0">"#
            );
            for (t, c) in map.anchors() {
                let _ = writeln!(
                    out,
                    r#"<stop offset="{t:.5}" stop-color="{}"/>"#,
                    colour([c[0], c[1], c[2], 255])
                );
            }
            let _ = writeln!(out, "</linearGradient></defs>");
            let _ = writeln!(
                out,
                r#"<rect class="colour-bar" x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{h:.2}" fill="url(#{id})"/>"#
            );
        }
        Shape::Text {
            x,
            y,
            text,
            size,
            colour: c,
            anchor,
            vertical,
        } => {
            let anchor = match anchor {
                Anchor::Start => "start",
                Anchor::Middle => "middle",
                Anchor::End => "end",
            };
            let rot = if *vertical {
                format!(r#" transform="rotate(-90 {x:.2} {y:.2})""#)
            } else {
                String::new()
            };
            let _ = writeln!(
                out,
                r#"<text x="{x:.2}" y="{y:.2}" font-size="{size:.2}" text-anchor="{anchor}" xml:space="preserve" {}{rot}>{}</text>"#,
                paint_attr("fill", *c),
                escape(text)
            );
        }
        Shape::Clip { x, y, w, h, shapes } => {
            let id = format!("panel{clip_id}");
            *clip_id += 1;
            let _ = writeln!(
                out,
                r#"<defs><clipPath id="{id}"><rect x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{h:.2}"/></clipPath></defs>"#
            );
            let _ = writeln!(out, r#"<g class="panel" clip-path="url(#{id})">"#);
            for s in shapes {
                write_shape(out, s, clip_id);
            }
            out.push_str("</g>\n");
        }
    }
}
