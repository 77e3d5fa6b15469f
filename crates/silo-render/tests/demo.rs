//! Renders the synthetic silos to `$SILO_RENDER_DEMO_DIR` (for looking at
//! them) or to a temporary folder, and checks the files exist.

mod common;

use common::synthetic_silo;
use silo_render::*;
use std::path::PathBuf;

#[test]
fn demo_images() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("SILO_RENDER_DEMO_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| tmp.path().to_path_buf());
    std::fs::create_dir_all(&dir).unwrap();

    let clog_small = synthetic_silo(2.5, 1.0, true, 1);
    let clog_large = synthetic_silo(4.5, 1.0, true, 2);
    let flow_low = synthetic_silo(4.0, 0.01, false, 3);
    let flow_high = synthetic_silo(4.0, 10.0, false, 4);

    let one = RenderOptions::sized(600, 1000);
    render_png(
        std::slice::from_ref(&flow_low),
        &one,
        &dir.join("flow_one.png"),
    )
    .unwrap();
    render_svg(
        std::slice::from_ref(&flow_low),
        &one,
        &dir.join("flow_one.svg"),
    )
    .unwrap();

    let fig1 = RenderOptions {
        title: Some("Clogged silos".into()),
        ..RenderOptions::sized(1100, 1000)
    };
    render_png(
        &[clog_small.clone(), clog_large.clone()],
        &fig1,
        &dir.join("fig1.png"),
    )
    .unwrap();
    let fig1_log = RenderOptions {
        title: Some("Clogged silos (log speed)".into()),
        ..RenderOptions::clogged(1100, 1000)
    };
    render_png(
        &[clog_small.clone(), clog_large.clone()],
        &fig1_log,
        &dir.join("fig1_log.png"),
    )
    .unwrap();
    render_svg(
        &[clog_small.clone(), clog_large.clone()],
        &fig1_log,
        &dir.join("fig1_log.svg"),
    )
    .unwrap();

    let outlet = RenderOptions {
        view: View::outlet(),
        ..RenderOptions::sized(1200, 560)
    };
    render_png(&[clog_small, clog_large], &outlet, &dir.join("outlet.png")).unwrap();

    let gammas = RenderOptions::sized(1100, 1000);
    render_png(
        &[flow_low.clone(), flow_high.clone()],
        &gammas,
        &dir.join("gammas.png"),
    )
    .unwrap();
    let abs = RenderOptions {
        speed_unit: SpeedUnit::Absolute,
        range: ColourRange::Auto,
        ..RenderOptions::sized(1100, 1000)
    };
    render_png(&[flow_low, flow_high], &abs, &dir.join("gammas_abs.png")).unwrap();

    // A short movie of two silos; its first frame back as PNG to look at.
    let gif_path = dir.join("movie.gif");
    let mut w = MovieWriter::new(MovieOptions::gif(
        &gif_path,
        RenderOptions::sized(800, 600),
        10.0,
    ))
    .unwrap();
    for k in 0..3 {
        let mut a = synthetic_silo(4.0, 0.01, false, 30 + k);
        let mut b = synthetic_silo(4.0, 10.0, false, 40 + k);
        a.time_tau = k as f64;
        b.time_tau = k as f64;
        w.push(&[a, b]).unwrap();
    }
    w.finish().unwrap();
    let mut o = gif::DecodeOptions::new();
    o.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = o
        .read_info(std::fs::File::open(&gif_path).unwrap())
        .unwrap();
    let f0 = dec.read_next_frame().unwrap().unwrap();
    let rgb: Vec<u8> = f0
        .buffer
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    write_png(&dir.join("movie_frame0.png"), 800, 600, &rgb).unwrap();

    for f in [
        "movie_frame0.png",
        "flow_one.png",
        "fig1.png",
        "fig1_log.png",
        "outlet.png",
        "gammas.png",
        "fig1_log.svg",
    ] {
        assert!(dir.join(f).metadata().unwrap().len() > 1000, "{f}");
    }
}
