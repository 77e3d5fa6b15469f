//! Text measurement and rasterisation with the embedded DejaVu Sans, so
//! PNG labels need no system fonts and the SVG layout (which names the same
//! font) matches the PNG's.

use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont};
use std::sync::OnceLock;

static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| {
        FontRef::try_from_slice(FONT_BYTES).expect("embedded DejaVuSans.ttf is valid")
    })
}

/// ab_glyph scales by the font's height (ascent - descent); SVG's font-size
/// is the em size. Convert so that `size` means the em size everywhere.
fn px_scale(size: f32) -> PxScale {
    let f = font();
    let upem = f.units_per_em().unwrap_or(2048.0);
    PxScale::from(size * f.height_unscaled() / upem)
}

/// The glyphs of `text` at em size `size`, each with its pen position x in
/// pixels (kerning applied), and the pen position after the last glyph.
fn lay_out(text: &str, size: f32) -> (Vec<(GlyphId, f32)>, f32) {
    let f = font().as_scaled(px_scale(size));
    let mut glyphs = Vec::new();
    let mut x = 0.0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            x += f.kern(p, id);
        }
        glyphs.push((id, x));
        x += f.h_advance(id);
        prev = Some(id);
    }
    (glyphs, x)
}

/// Advance width of `text` at em size `size`, pixels.
pub fn text_width(text: &str, size: f32) -> f32 {
    lay_out(text, size).1
}

/// Calls `put(u, v, coverage)` for every covered pixel of `text` laid out
/// with its baseline origin at (0, 0): u to the right, v downwards (pixel
/// centres at integer + 0.5 offsets are the caller's business).
pub fn rasterise(text: &str, size: f32, mut put: impl FnMut(i32, i32, f32)) {
    let scale = px_scale(size);
    for (id, x) in lay_out(text, size).0 {
        let glyph = id.with_scale_and_position(scale, ab_glyph::point(x, 0.0));
        if let Some(outlined) = font().outline_glyph(glyph) {
            let b = outlined.px_bounds();
            outlined
                .draw(|gx, gy, c| put(b.min.x as i32 + gx as i32, b.min.y as i32 + gy as i32, c));
        }
    }
}
