//! Movies: the GIF decodes with the right frames, size and colours; MP4
//! without ffmpeg gives the promised error and still writes the GIF.

mod common;

use common::*;
use silo_render::*;
use std::path::PathBuf;

fn decode_gif(path: &std::path::Path) -> (u16, u16, Vec<(u16, Vec<u8>)>) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (dec.width(), dec.height());
    let mut frames = Vec::new();
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (w, h));
        frames.push((f.delay, f.buffer.to_vec()));
    }
    (w, h, frames)
}

fn two_silos(k: usize) -> Vec<Frame> {
    let mut a = synthetic_silo(4.0, 0.01, false, 10 + k as u64);
    let mut b = synthetic_silo(4.0, 10.0, false, 20 + k as u64);
    a.time_tau = k as f64;
    b.time_tau = k as f64;
    vec![a, b]
}

#[test]
fn gif_has_every_frame_at_the_right_size() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.gif");
    let render = RenderOptions::sized(420, 300);
    let mut w = MovieWriter::new(MovieOptions::gif(&path, render.clone(), 10.0)).unwrap();
    for k in 0..5 {
        w.push(&two_silos(k)).unwrap();
    }
    assert_eq!(w.frames(), 5);
    assert_eq!(w.finish().unwrap(), 5);

    let (gw, gh, frames) = decode_gif(&path);
    assert_eq!((gw, gh), (420, 300));
    assert_eq!(frames.len(), 5);
    assert!(frames.iter().all(|(delay, _)| *delay == 10));

    // Colours survive the fixed palette: compare with the RGB render.
    let (_, _, rgb) = render_rgb(&two_silos(4), &render).unwrap();
    let gif = &frames[4].1;
    let mut worst = 0usize;
    let mut total = 0u64;
    for i in 0..(420 * 300) {
        let d = diff(
            [rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]],
            [gif[4 * i], gif[4 * i + 1], gif[4 * i + 2]],
        );
        worst += (d > 24) as usize;
        total += d as u64;
    }
    let mean = total as f64 / (420.0 * 300.0);
    // 256 colours, no dithering: anti-aliased edges between arbitrary
    // colours are approximate (rare), the rest is close.
    assert!(mean < 5.0, "mean palette error {mean}");
    let frac = worst as f64 / (420.0 * 300.0);
    eprintln!("mean {mean}, off by > 24: {frac}");
    assert!(frac < 0.03, "{frac} of the pixels off by more than 24");
    // Exact colours: background, and the map's ends are in the palette.
    let lay = layout(&two_silos(4), &render).unwrap();
    // Grain centres (their speed colour) within a few levels.
    for (f, p) in two_silos(4).iter().zip(&lay.panels) {
        for g in &f.grains {
            let c = p.to_pixel(g.pos);
            if c[1] < 0.0 || c[1] >= 300.0 {
                continue;
            }
            let i = c[1] as usize * 420 + c[0] as usize;
            let d = diff(
                [rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]],
                [gif[4 * i], gif[4 * i + 1], gif[4 * i + 2]],
            );
            assert!(d <= 4, "grain centre off by {d}");
        }
    }
    let fast = two_silos(4)[1].grains.len() - 1; // falling grain below the outlet
    let c = lay.panels[1].to_pixel(two_silos(4)[1].grains[fast].pos);
    let i = c[1] as usize * 420 + c[0] as usize;
    assert_eq!(
        [gif[4 * i], gif[4 * i + 1], gif[4 * i + 2]],
        ColourMap::Viridis.end()
    );
    assert_eq!([gif[0], gif[1], gif[2]], [255, 255, 255]);
}

#[test]
fn push_checks_the_frame_size() {
    let dir = tempfile::tempdir().unwrap();
    let mut w = MovieWriter::new(MovieOptions::gif(
        dir.path().join("m.gif"),
        RenderOptions::sized(40, 30),
        25.0,
    ))
    .unwrap();
    assert!(w.push_rgb(&[0; 10]).is_err());
    w.push_rgb(&vec![128; 40 * 30 * 3]).unwrap();
    assert_eq!(w.finish().unwrap(), 1);
}

#[test]
fn mp4_without_ffmpeg_still_writes_the_gif() {
    let dir = tempfile::tempdir().unwrap();
    let gif_path = dir.path().join("m.gif");
    let opts = MovieOptions {
        mp4: Some(dir.path().join("m.mp4")),
        ffmpeg: PathBuf::from("/nonexistent/ffmpeg-for-test"),
        ..MovieOptions::gif(&gif_path, RenderOptions::sized(200, 150), 5.0)
    };
    let mut w = MovieWriter::new(opts.clone()).unwrap();
    assert!(!w.writing_mp4());
    w.push(&two_silos(0)).unwrap();
    w.push(&two_silos(1)).unwrap();
    let err = w.finish().unwrap_err().to_string();
    assert!(err.contains("ffmpeg not found"), "{err}");
    assert!(err.contains("apt-get install ffmpeg"), "{err}");
    assert!(err.contains("GIF was written"), "{err}");
    let (_, _, frames) = decode_gif(&gif_path);
    assert_eq!(frames.len(), 2);

    // MP4 alone: fails at once.
    let only_mp4 = MovieOptions { gif: None, ..opts };
    let err = MovieWriter::new(only_mp4).err().unwrap().to_string();
    assert!(err.contains("ffmpeg not found"), "{err}");
    assert!(!err.contains("GIF was written"), "{err}");
}

#[test]
fn mp4_with_ffmpeg_when_installed() {
    if !ffmpeg_available(std::path::Path::new("ffmpeg")) {
        eprintln!("ffmpeg not on PATH: MP4 path not exercised");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mp4 = dir.path().join("m.mp4");
    let opts = MovieOptions {
        gif: None,
        mp4: Some(mp4.clone()),
        ..MovieOptions::gif("unused.gif", RenderOptions::sized(201, 151), 10.0)
    };
    let mut w = MovieWriter::new(opts).unwrap();
    assert!(w.writing_mp4());
    for k in 0..4 {
        w.push(&two_silos(k)).unwrap();
    }
    assert_eq!(w.finish().unwrap(), 4);
    assert!(std::fs::metadata(&mp4).unwrap().len() > 100);
    // With ffprobe: 4 frames, odd size padded to even for yuv420p.
    let probe = output_within(
        std::process::Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args(["-show_entries", "stream=width,height,nb_read_frames"])
            .args(["-of", "csv=p=0"])
            .arg(&mp4),
        std::time::Duration::from_secs(120),
    );
    if let Ok(out) = probe {
        let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
        assert_eq!(text, "202,152,4");
    }
}
