//! PNG snapshots: size, colours at known grains, arch highlight,
//! side-by-side composites, aspect ratio, views, colour scales.

mod common;

use common::*;
use silo_render::*;

/// Absolute speeds on a fixed linear axis [0, 2] d/tau.
fn abs_opts(w: u32, h: u32) -> RenderOptions {
    RenderOptions {
        speed_unit: SpeedUnit::Absolute,
        range: ColourRange::Fixed { min: 0.0, max: 2.0 },
        ..RenderOptions::sized(w, h)
    }
}

fn viridis() -> ColourMap {
    ColourMap::Viridis
}

fn png_of(frames: &[Frame], opts: &RenderOptions) -> (u32, u32, Vec<u8>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.png");
    render_png(frames, opts, &path).unwrap();
    decode_png(&path)
}

#[test]
fn requested_size_is_honoured_exactly() {
    let f = synthetic_silo(3.0, 1.0, false, 7);
    for (w, h) in [(333, 517), (1200, 400), (64, 64), (801, 999)] {
        let (dw, dh, px) = png_of(std::slice::from_ref(&f), &RenderOptions::sized(w, h));
        assert_eq!((dw, dh), (w, h));
        assert_eq!(px.len(), (3 * w * h) as usize);
        // Two panels too.
        let (dw, dh, _) = png_of(&[f.clone(), f.clone()], &RenderOptions::sized(w, h));
        assert_eq!((dw, dh), (w, h));
    }
}

#[test]
fn png_equals_raw_rgb() {
    let f = synthetic_silo(4.0, 0.1, false, 3);
    let opts = RenderOptions::sized(300, 420);
    let (w, h, rgb) = render_rgb(std::slice::from_ref(&f), &opts).unwrap();
    assert_eq!((w, h), (300, 420));
    let (_, _, png) = png_of(&[f], &opts);
    assert_eq!(rgb, png);
}

#[test]
fn colours_at_grain_centres() {
    let mut f = empty_silo(1.0);
    f.grains = vec![
        grain(2.0, 0.9, 0.0, 0.0),  // at rest: start colour
        grain(4.0, 0.9, 1.2, -1.6), // |v| = 2 = top of range: end colour
        grain(6.0, 0.9, 0.0, -7.0), // above the range: clamped to the end
        grain(14.0, 0.9, 0.6, 0.8), // |v| = 1: middle of the map
        grain(16.0, 0.9, 0.5, 0.0), // |v| = 0.5: a quarter
    ];
    let opts = abs_opts(500, 700);
    let (w, _, rgb) = png_of(std::slice::from_ref(&f), &opts);
    let lay = layout(std::slice::from_ref(&f), &opts).unwrap();
    let p = &lay.panels[0];
    let at = |x: f64, y: f64| pixel(&rgb, w, p.to_pixel([x, y]));
    // Orientation: x to the right, y up (the base at the bottom of the image).
    assert!(p.to_pixel([2.0, 0.9])[0] < p.to_pixel([16.0, 0.9])[0]);
    assert!(p.to_pixel([9.0, 0.0])[1] > p.to_pixel([9.0, 1.2])[1]);
    assert!(p.to_pixel([9.0, 0.0])[1] > 0.5 * 700.0);
    assert_eq!(at(2.0, 0.9), viridis().start());
    assert_eq!(at(4.0, 0.9), viridis().end());
    assert_eq!(at(6.0, 0.9), viridis().end());
    assert_eq!(at(14.0, 0.9), viridis().at(0.5));
    assert_eq!(at(16.0, 0.9), viridis().at(0.25));
    // A fixed grain (base grains overlap at spacing 0.5: look below the
    // centre, clear of the neighbours' rims), and empty space.
    assert_eq!(at(f.fixed[6][0], -0.3), FIXED_COLOUR);
    assert_eq!(at(9.0, 1.2), [255, 255, 255]);
    assert_eq!(at(3.0, 0.9 + 0.75), [255, 255, 255]);
    // Walls are drawn outside the silo (x < 0 and x > W).
    assert_eq!(at(-0.15, 1.0), WALL_COLOUR);
    assert_eq!(at(18.15, 1.0), WALL_COLOUR);
    // The outlet marker spans the gap under the base.
    assert_eq!(at(9.0, -0.85), OUTLET_COLOUR);
    assert_ne!(at(4.0, -0.85), OUTLET_COLOUR);

    // Options that hide things.
    let bare = RenderOptions {
        show_fixed: false,
        show_walls: false,
        show_outlet: false,
        ..opts.clone()
    };
    let (w, _, rgb) = png_of(std::slice::from_ref(&f), &bare);
    let at = |x: f64, y: f64| pixel(&rgb, w, p.to_pixel([x, y]));
    assert_eq!(at(f.fixed[6][0], -0.3), [255, 255, 255]);
    assert_eq!(at(-0.15, 1.0), [255, 255, 255]);
    assert_eq!(at(9.0, -0.85), [255, 255, 255]);
    assert_eq!(at(4.0, 0.9), viridis().end());
}

#[test]
fn colour_bar_runs_from_start_to_end_colour() {
    let f = synthetic_silo(3.0, 1.0, false, 1);
    let opts = RenderOptions::sized(600, 800);
    let (w, _, rgb) = render_rgb(std::slice::from_ref(&f), &opts).unwrap();
    let [x, y, bw, bh] = layout(&[f], &opts).unwrap().colour_bar.unwrap();
    let cx = x + 0.5 * bw;
    assert!(diff(pixel(&rgb, w, [cx, y + bh - 1.5]), viridis().start()) <= 2);
    assert!(diff(pixel(&rgb, w, [cx, y + 1.5]), viridis().end()) <= 3);
    assert!(diff(pixel(&rgb, w, [cx, y + 0.5 * bh]), viridis().at(0.5)) <= 3);
    // The bar is right of the panel.
    let p = layout(&[synthetic_silo(3.0, 1.0, false, 1)], &opts)
        .unwrap()
        .panels[0];
    assert!(x > p.x + p.width);
    let no_bar = RenderOptions {
        colour_bar: false,
        ..opts
    };
    assert!(layout(&[synthetic_silo(3.0, 1.0, false, 1)], &no_bar)
        .unwrap()
        .colour_bar
        .is_none());
}

#[test]
fn arch_grains_are_ringed_in_red() {
    let mut f = empty_silo(1.0);
    f.grains = vec![
        grain(7.0, 0.9, 0.0, 0.0),
        grain(8.0, 1.6, 0.0, 0.0),
        grain(9.0, 1.9, 0.0, 0.0),
        grain(12.0, 3.0, 0.0, 0.0), // not in the arch
        grain(14.0, 3.0, 2.0, 0.0), // not in the arch, fast
    ];
    f.arch = vec![0, 1, 2];
    let opts = abs_opts(600, 800);
    let (w, _, rgb) = png_of(std::slice::from_ref(&f), &opts);
    let p = layout(std::slice::from_ref(&f), &opts).unwrap().panels[0];
    // The ring's centre line is 0.09 d inside the rim.
    let ring = |g: &Grain, k: usize| {
        let a = k as f64 * std::f64::consts::FRAC_PI_2 + 0.3;
        let r = 0.5 - 0.09;
        pixel(
            &rgb,
            w,
            p.to_pixel([g.pos[0] + r * a.cos(), g.pos[1] + r * a.sin()]),
        )
    };
    for i in 0..5 {
        for k in 0..4 {
            let c = ring(&f.grains[i], k);
            if f.arch.contains(&i) {
                assert!(diff(c, ARCH_COLOUR) <= 8, "grain {i}: {c:?}");
            } else {
                assert!(diff(c, ARCH_COLOUR) > 60, "grain {i}: {c:?}");
            }
        }
        // The centre keeps the speed colour.
        let centre = pixel(&rgb, w, p.to_pixel(f.grains[i].pos));
        let expected = if i == 4 {
            viridis().end()
        } else {
            viridis().start()
        };
        assert_eq!(centre, expected);
    }
    // Switched off: no red.
    let plain = RenderOptions {
        highlight_arch: false,
        ..opts
    };
    let (w, _, rgb) = png_of(std::slice::from_ref(&f), &plain);
    let g = &f.grains[0];
    let c = pixel(&rgb, w, p.to_pixel([g.pos[0] + 0.41, g.pos[1]]));
    assert!(diff(c, ARCH_COLOUR) > 60);
}

#[test]
fn side_by_side_puts_frame_two_on_the_right() {
    let mut slow = empty_silo(1.0);
    slow.grains = vec![grain(9.0, 5.0, 0.0, 0.0)];
    let mut fast = empty_silo(1.0);
    fast.grains = vec![grain(9.0, 5.0, 0.0, -2.0)];
    let frames = [slow, fast];
    let opts = abs_opts(1000, 700);
    let (w, h, rgb) = png_of(&frames, &opts);
    let lay = layout(&frames, &opts).unwrap();
    assert_eq!(lay.panels.len(), 2);
    let (a, b) = (lay.panels[0], lay.panels[1]);
    let pa = a.to_pixel([9.0, 5.0]);
    let pb = b.to_pixel([9.0, 5.0]);
    assert!(pa[0] < (w / 2) as f32 && pb[0] > (w / 2) as f32);
    assert_eq!(pa[1], pb[1], "bases line up");
    assert_eq!(a.scale, b.scale, "same scale");
    assert_eq!(pixel(&rgb, w, pa), viridis().start());
    assert_eq!(pixel(&rgb, w, pb), viridis().end());
    // Independently of the layout: the end colour only occurs right of the middle.
    let end = viridis().end();
    let mut left = 0;
    let mut right = 0;
    for y in 0..h {
        for x in 0..(b.x as u32 - 2) {
            left += (pixel(&rgb, w, [x as f32, y as f32]) == end) as usize;
        }
        for x in (w / 2)..(b.x + b.width) as u32 {
            right += (pixel(&rgb, w, [x as f32, y as f32]) == end) as usize;
        }
    }
    assert_eq!(left, 0);
    // A disk of diameter `scale` pixels: about pi/4 scale^2 pixels of it.
    let disk = std::f64::consts::FRAC_PI_4 * b.scale * b.scale;
    assert!(
        right as f64 > 0.6 * disk && (right as f64) < 1.2 * disk,
        "{right} vs {disk}"
    );
}

/// Pixels of `colour` along the row and column through `p`.
fn extent(rgb: &[u8], w: u32, h: u32, p: [f32; 2], colour: [u8; 3]) -> (usize, usize) {
    let horiz = (0..w)
        .filter(|&x| pixel(rgb, w, [x as f32, p[1]]) == colour)
        .count();
    let vert = (0..h)
        .filter(|&y| pixel(rgb, w, [p[0], y as f32]) == colour)
        .count();
    (horiz, vert)
}

#[test]
fn aspect_ratio_is_preserved() {
    let mut f = empty_silo(1.0);
    f.grains = vec![grain(9.0, 2.0, 0.0, -2.0)];
    for (w, h) in [(1600, 300), (300, 1600), (500, 500)] {
        let opts = abs_opts(w, h);
        let (_, _, rgb) = render_rgb(std::slice::from_ref(&f), &opts).unwrap();
        let p = layout(std::slice::from_ref(&f), &opts).unwrap().panels[0];
        let c = p.to_pixel([9.0, 2.0]);
        let (dx, dy) = extent(&rgb, w, h, c, viridis().end());
        assert!(dx.abs_diff(dy) <= 1, "{w}x{h}: {dx} x {dy}");
        // Outline inside the rim: the solid core is a bit less than scale.
        assert!((dx as f64) < p.scale + 1.0 && (dx as f64) > 0.8 * p.scale - 2.0);
        // The silo (with its walls) fits inside the image.
        assert!(p.x >= 0.0 && p.y >= 0.0);
        assert!(p.x + p.width <= w as f32 && p.y + p.height <= h as f32);
        assert!((p.width as f64 / p.scale - (18.0 + 2.0 * 0.5)).abs() < 1e-3);
    }
}

#[test]
fn outlet_view_crops_around_the_outlet() {
    let mut f = empty_silo(1.0);
    f.grains = vec![grain(1.0, 0.9, 0.0, -2.0), grain(9.0, 3.0, 0.0, -2.0)];
    let opts = RenderOptions {
        view: View::Outlet {
            half_width: 4.0,
            height: 6.0,
        },
        ..abs_opts(800, 600)
    };
    let (w, h, rgb) = render_rgb(std::slice::from_ref(&f), &opts).unwrap();
    let p = layout(std::slice::from_ref(&f), &opts).unwrap().panels[0];
    assert!((p.width as f64 / p.scale - 8.0).abs() < 1e-3);
    assert!((p.world_x0 - 5.0).abs() < 1e-12 && (p.world_y1 - 6.0).abs() < 1e-12);
    // Zoomed: the grain near the outlet is big, the one at x = 1 is not drawn.
    let c = p.to_pixel([9.0, 3.0]);
    assert_eq!(pixel(&rgb, w, c), viridis().end());
    let n_end = rgb
        .chunks_exact(3)
        .filter(|px| [px[0], px[1], px[2]] == viridis().end())
        .count();
    let disk = std::f64::consts::FRAC_PI_4 * p.scale * p.scale;
    assert!(
        (n_end as f64) < 1.2 * disk,
        "only one grain drawn: {n_end} vs {disk}"
    );
    let _ = h;
}

#[test]
fn log_scale_maps_decades_evenly() {
    let mut f = empty_silo(1.0);
    f.grains = vec![
        grain(3.0, 0.9, 0.0, 1e-6),  // middle of [1e-8, 1e-4]
        grain(5.0, 0.9, 1e-4, 0.0),  // top
        grain(7.0, 0.9, 0.0, 0.0),   // zero: below the range, start colour
        grain(12.0, 0.9, 1e-7, 0.0), // a quarter
    ];
    let opts = RenderOptions {
        speed_unit: SpeedUnit::Absolute,
        scale: SpeedScale::Log,
        range: ColourRange::Fixed {
            min: 1e-8,
            max: 1e-4,
        },
        ..RenderOptions::sized(500, 700)
    };
    let (w, _, rgb) = render_rgb(std::slice::from_ref(&f), &opts).unwrap();
    let p = layout(std::slice::from_ref(&f), &opts).unwrap().panels[0];
    let at = |i: usize| pixel(&rgb, w, p.to_pixel(f.grains[i].pos));
    assert_eq!(at(0), viridis().at(0.5));
    assert_eq!(at(1), viridis().end());
    assert_eq!(at(2), viridis().start());
    assert_eq!(at(3), viridis().at(0.25));
    // A log axis needs min > 0.
    let bad = RenderOptions {
        range: ColourRange::Fixed { min: 0.0, max: 1.0 },
        ..opts
    };
    assert!(render_rgb(&[f], &bad).is_err());
}

#[test]
fn gravity_relative_speed_matches_across_gravities() {
    // |v| = 0.5 sqrt(Gamma g d) has the same colour at Gamma = 0.01 and 10.
    let mk = |gamma: f64| {
        let mut f = empty_silo(gamma);
        f.grains = vec![grain(9.0, 4.0, 0.0, -0.5 * gamma.sqrt())];
        f
    };
    let frames = [mk(0.01), mk(10.0)];
    let opts = RenderOptions::sized(900, 600); // default: Gravity, [0, 1]
    let (w, _, rgb) = render_rgb(&frames, &opts).unwrap();
    let lay = layout(&frames, &opts).unwrap();
    for p in &lay.panels {
        assert_eq!(pixel(&rgb, w, p.to_pixel([9.0, 4.0])), viridis().at(0.5));
    }
}

#[test]
fn auto_range_reaches_the_fastest_grain() {
    let mut f = empty_silo(1.0);
    f.grains = vec![grain(9.0, 4.0, 0.0, -0.8), grain(5.0, 4.0, 0.0, 0.0)];
    let opts = RenderOptions {
        speed_unit: SpeedUnit::Absolute,
        range: ColourRange::Auto,
        ..RenderOptions::sized(500, 700)
    };
    let (w, _, rgb) = render_rgb(std::slice::from_ref(&f), &opts).unwrap();
    let p = layout(&[f], &opts).unwrap().panels[0];
    // Auto linear range is [0, 0.8] (0.8 is a round number already).
    assert_eq!(pixel(&rgb, w, p.to_pixel([9.0, 4.0])), viridis().end());
    assert_eq!(pixel(&rgb, w, p.to_pixel([5.0, 4.0])), viridis().start());
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let f = empty_silo(1.0);
    assert!(render_rgb(&[], &RenderOptions::default()).is_err());
    assert!(render_rgb(std::slice::from_ref(&f), &RenderOptions::sized(0, 10)).is_err());
    let bad_view = RenderOptions {
        view: View::Window {
            x0: 1.0,
            x1: 1.0,
            y0: 0.0,
            y1: 1.0,
        },
        ..RenderOptions::default()
    };
    assert!(render_rgb(std::slice::from_ref(&f), &bad_view).is_err());
    // NaN speeds and an empty silo still render.
    let mut g = f.clone();
    g.grains = vec![grain(9.0, 3.0, f64::NAN, 0.0)];
    assert!(render_rgb(&[g], &RenderOptions::sized(200, 300)).is_ok());
}
