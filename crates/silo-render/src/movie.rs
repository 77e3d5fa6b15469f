//! Movies: animated GIF (pure Rust) and MP4 (through `ffmpeg`, when found).
//!
//! The writer streams: each pushed frame-set is rendered, encoded and
//! dropped, so a long movie never sits in memory. Use a fixed colour range
//! (the default) in movies: an automatic one changes from frame to frame.

use crate::colour::Rgb;
use crate::frame::Frame;
use crate::options::RenderOptions;
use crate::raster::render_rgb;
use crate::scene::{
    outline_for, ARCH_COLOUR, FIXED_COLOUR, FIXED_OUTLINE, FRAME_COLOUR, OUTLET_COLOUR,
    TEXT_COLOUR, WALL_COLOUR,
};
use anyhow::{anyhow, bail, ensure, Context, Result};
use std::borrow::Cow;
use std::cell::RefCell;
use std::collections::HashMap;
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

/// What to write.
#[derive(Clone, Debug)]
pub struct MovieOptions {
    /// Options of every frame (size, view, colour axis...).
    pub render: RenderOptions,
    /// Frames per second of the movie.
    pub fps: f64,
    /// GIF output, if any.
    pub gif: Option<PathBuf>,
    /// MP4 output, if any (needs `ffmpeg`).
    pub mp4: Option<PathBuf>,
    /// The ffmpeg program (default "ffmpeg", looked up on PATH).
    pub ffmpeg: PathBuf,
}

impl MovieOptions {
    /// A GIF only.
    pub fn gif(path: impl Into<PathBuf>, render: RenderOptions, fps: f64) -> Self {
        MovieOptions {
            render,
            fps,
            gif: Some(path.into()),
            mp4: None,
            ffmpeg: PathBuf::from("ffmpeg"),
        }
    }
}

/// Streaming movie writer: `push` frame-sets one by one, then `finish`.
pub struct MovieWriter {
    opts: MovieOptions,
    width: u32,
    height: u32,
    gif: Option<gif::Encoder<BufWriter<File>>>,
    palette: Option<Palette>,
    ffmpeg: Option<(Child, ChildStdin)>,
    /// Why the MP4 is not being written (ffmpeg missing), reported by finish.
    mp4_error: Option<String>,
    frames: usize,
}

fn ffmpeg_missing(with_gif: bool) -> String {
    if with_gif {
        "ffmpeg not found; install it (apt-get install ffmpeg) for MP4, GIF was written".into()
    } else {
        "ffmpeg not found; install it (apt-get install ffmpeg) for MP4".into()
    }
}

impl MovieWriter {
    /// Opens the outputs. Fails at once when only an MP4 is asked for and
    /// ffmpeg cannot be run; with a GIF too, the GIF is written and
    /// `finish` reports the missing MP4.
    pub fn new(opts: MovieOptions) -> Result<Self> {
        ensure!(
            opts.gif.is_some() || opts.mp4.is_some(),
            "movie: no output (neither GIF nor MP4) requested"
        );
        ensure!(
            opts.fps.is_finite() && opts.fps > 0.0,
            "movie: frames per second must be > 0, got {}",
            opts.fps
        );
        let (width, height) = (opts.render.width, opts.render.height);
        ensure!(width > 0 && height > 0, "movie: empty frame size");

        let mut palette = None;
        let gif = match &opts.gif {
            None => None,
            Some(path) => {
                ensure!(
                    width <= u16::MAX as u32 && height <= u16::MAX as u32,
                    "GIF frames are at most 65535 pixels wide and high"
                );
                let pal = Palette::new(&opts.render);
                let file =
                    File::create(path).with_context(|| format!("creating {}", path.display()))?;
                let mut enc = gif::Encoder::new(
                    BufWriter::new(file),
                    width as u16,
                    height as u16,
                    &pal.bytes(),
                )?;
                enc.set_repeat(gif::Repeat::Infinite)?;
                palette = Some(pal);
                Some(enc)
            }
        };

        let mut ffmpeg = None;
        let mut mp4_error = None;
        if let Some(mp4) = &opts.mp4 {
            match spawn_ffmpeg(&opts.ffmpeg, width, height, opts.fps, mp4) {
                Ok(child) => ffmpeg = Some(child),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    let msg = ffmpeg_missing(gif.is_some());
                    if gif.is_none() {
                        bail!(ffmpeg_missing(false));
                    }
                    mp4_error = Some(msg);
                }
                Err(e) => {
                    return Err(anyhow!(e).context(format!("starting {}", opts.ffmpeg.display())))
                }
            }
        }
        Ok(MovieWriter {
            opts,
            width,
            height,
            gif,
            palette,
            ffmpeg,
            mp4_error,
            frames: 0,
        })
    }

    /// Whether the MP4 is being written (false when ffmpeg was not found).
    pub fn writing_mp4(&self) -> bool {
        self.ffmpeg.is_some()
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Renders one movie frame: the given silos side by side (e.g. two
    /// silos at the same simulated time).
    pub fn push(&mut self, frames: &[Frame]) -> Result<()> {
        let (_, _, rgb) = render_rgb(frames, &self.opts.render)?;
        self.push_rgb(&rgb)
    }

    /// Appends one frame given as raw RGB pixels of the movie's size.
    pub fn push_rgb(&mut self, rgb: &[u8]) -> Result<()> {
        let n = (self.width * self.height) as usize;
        ensure!(
            rgb.len() == 3 * n,
            "movie frame has {} bytes, expected {}",
            rgb.len(),
            3 * n
        );
        if let (Some(enc), Some(pal)) = (&mut self.gif, &self.palette) {
            let indices: Vec<u8> = rgb
                .chunks_exact(3)
                .map(|p| pal.index([p[0], p[1], p[2]]))
                .collect();
            let frame = gif::Frame {
                width: self.width as u16,
                height: self.height as u16,
                delay: gif_delay(self.opts.fps),
                buffer: Cow::Owned(indices),
                ..Default::default()
            };
            enc.write_frame(&frame).context("writing GIF frame")?;
        }
        if let Some((_, stdin)) = &mut self.ffmpeg {
            stdin
                .write_all(rgb)
                .context("piping a frame to ffmpeg (did it exit early?)")?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Closes the outputs. Errors if the MP4 was asked for but ffmpeg was
    /// missing (after the GIF was completed) or failed.
    pub fn finish(mut self) -> Result<usize> {
        if let Some(enc) = self.gif.take() {
            let mut w = enc.into_inner().context("finishing GIF")?;
            w.flush().context("finishing GIF")?;
        }
        if let Some((mut child, stdin)) = self.ffmpeg.take() {
            drop(stdin); // end of input: ffmpeg finishes the file
            let status = child.wait().context("waiting for ffmpeg")?;
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                let _ = e.read_to_string(&mut err);
            }
            ensure!(status.success(), "ffmpeg failed ({status}): {}", err.trim());
        }
        if let Some(msg) = self.mp4_error.take() {
            bail!(msg);
        }
        Ok(self.frames)
    }
}

/// GIF delays are in centiseconds; below 2 most viewers slow down to 10.
fn gif_delay(fps: f64) -> u16 {
    (100.0 / fps).round().clamp(2.0, u16::MAX as f64) as u16
}

fn spawn_ffmpeg(
    program: &Path,
    w: u32,
    h: u32,
    fps: f64,
    out: &Path,
) -> std::io::Result<(Child, ChildStdin)> {
    let mut child = Command::new(program)
        .args([
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
        ])
        .arg("-s")
        .arg(format!("{w}x{h}"))
        .arg("-r")
        .arg(format!("{fps}"))
        .args(["-i", "-"])
        // yuv420p needs even sizes: pad odd ones by one pixel.
        .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
        .args(["-pix_fmt", "yuv420p"])
        .arg(out)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()?;
    let stdin = child.stdin.take().expect("piped stdin");
    Ok((child, stdin))
}

/// Whether `program` (e.g. "ffmpeg") can be started.
pub fn ffmpeg_available(program: &Path) -> bool {
    Command::new(program)
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

/// Fixed 256-colour GIF palette: background, a grey ramp (text, walls,
/// fixed grains, anti-aliasing), the highlight colours and their blends
/// with the background, and the rest sampled along the colour map. Fixed
/// for the whole movie, so a speed has the same colour in every frame.
/// Nearest colours are cached per distinct RGB value (an image has a few
/// thousand), so mapping is exact and fast.
struct Palette {
    colours: Vec<Rgb>,
    cache: RefCell<HashMap<Rgb, u8>>,
}

impl Palette {
    fn new(opts: &RenderOptions) -> Self {
        let bg = opts.background;
        let mut colours: Vec<Rgb> = vec![bg, [255, 255, 255], [0, 0, 0]];
        for k in 1..24u32 {
            let v = (k * 255 / 24) as u8;
            colours.push([v, v, v]);
        }
        let blend = |a: Rgb, b: Rgb, f: f32| -> Rgb {
            let m = |x: u8, y: u8| (x as f32 + (y as f32 - x as f32) * f).round() as u8;
            [m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2])]
        };
        for c in [ARCH_COLOUR, OUTLET_COLOUR] {
            for f in [0.25, 0.5, 0.75, 1.0] {
                colours.push(blend(bg, c, f));
            }
        }
        colours.extend([
            FIXED_COLOUR,
            FIXED_OUTLINE,
            WALL_COLOUR,
            TEXT_COLOUR,
            FRAME_COLOUR,
        ]);
        let mut seen = std::collections::HashSet::new();
        colours.retain(|c| seen.insert(*c));
        // The colour map, its blends with the grain outline drawn over it
        // (fully and half covered pixels: small grains are mostly rim), and
        // with the background (edges against empty space).
        let map = opts.colour_map;
        let n_blend = 36;
        let n_bg = 24;
        let n_map = 256 - colours.len() - 2 * n_blend - n_bg;
        for k in 0..n_bg {
            colours.push(blend(map.at(k as f64 / (n_bg - 1) as f64), bg, 0.5));
        }
        for k in 0..n_map {
            colours.push(map.at(k as f64 / (n_map - 1) as f64));
        }
        for k in 0..n_blend {
            let fill = map.at(k as f64 / (n_blend - 1) as f64);
            let o = outline_for(fill);
            let a = o[3] as f32 / 255.0;
            colours.push(blend(fill, [o[0], o[1], o[2]], a));
            colours.push(blend(fill, [o[0], o[1], o[2]], 0.5 * a));
        }
        colours.truncate(256);
        Palette {
            colours,
            cache: RefCell::new(HashMap::new()),
        }
    }

    fn bytes(&self) -> Vec<u8> {
        let mut b: Vec<u8> = self.colours.iter().flatten().copied().collect();
        b.resize(256 * 3, 0);
        b
    }

    fn index(&self, c: Rgb) -> u8 {
        *self
            .cache
            .borrow_mut()
            .entry(c)
            .or_insert_with(|| nearest(&self.colours, c) as u8)
    }
}

fn nearest(colours: &[Rgb], c: Rgb) -> usize {
    let d = |p: &Rgb| -> i32 {
        let (dr, dg, db) = (
            p[0] as i32 - c[0] as i32,
            p[1] as i32 - c[1] as i32,
            p[2] as i32 - c[2] as i32,
        );
        // Green weighs most in perceived difference.
        2 * dr * dr + 4 * dg * dg + db * db
    };
    colours
        .iter()
        .enumerate()
        .min_by_key(|(_, p)| d(p))
        .map(|(i, _)| i)
        .unwrap_or(0)
}
