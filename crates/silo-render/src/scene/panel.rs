//! One silo's panel: walls, base grains, grains coloured by speed with
//! their outlines, the arch rings and the outlet's dimension line.

use super::{
    opaque, GrainClass, GrainDisk, PanelGeometry, Rgba, Shape, Window, ARCH_COLOUR, FIXED_COLOUR,
    FIXED_OUTLINE, OUTLET_COLOUR, WALL_COLOUR, WALL_DRAWN,
};
use crate::colour::{speed_value, ColourNorm, Rgb};
use crate::frame::{Frame, FIXED_DIAMETER};
use crate::options::RenderOptions;

/// Width of the arch ring, grain diameters (drawn inside the grain).
const ARCH_RING: f64 = 0.18;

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

/// The shapes of one frame's panel.
pub fn panel(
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
                out.push(Shape::Grain(GrainDisk {
                    cx: m.x(p[0]),
                    cy: m.y(p[1]),
                    r: m.len(r),
                    fill: opaque(FIXED_COLOUR),
                    outline: opaque(FIXED_OUTLINE),
                    outline_w,
                    class: GrainClass::Fixed,
                    index: i,
                    value: f64::NAN,
                }));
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
        out.push(Shape::Grain(GrainDisk {
            cx: m.x(g.pos[0]),
            cy: m.y(g.pos[1]),
            r: m.len(r),
            fill: opaque(fill),
            outline: outline_for(fill),
            outline_w,
            class: GrainClass::Mobile { arch },
            index: i,
            value: speed_value(norm.unit, frame, g),
        }));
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
