//! `silo movie`: silos discharging side by side on one clock of simulated time.

use super::checks::{check_panels, check_parent, check_px, Spelling};
use super::overrides::{base_config, panels, Overrides};
use crate::study::number_list;
use anyhow::Result;
use clap::Args;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Most frames of a movie.

#[derive(Args)]
pub struct MovieArgs {
    /// Gravities, one silo each, side by side on the same clock (alias: --compare).
    #[arg(long, alias = "compare", value_parser = number_list, default_value = "0.01,10")]
    gravities: std::vec::Vec<f64>,
    #[arg(long, default_value_t = 4.0)]
    outlet: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Base configuration (any key of a run's config.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Simulated time after the opening (tau).
    #[arg(long, default_value_t = 20.0)]
    duration: f64,
    /// Simulated time between frames (tau).
    #[arg(long, default_value_t = 0.1)]
    frame_tau: f64,
    /// Frames per second of the movie.
    #[arg(long, default_value_t = 20.0)]
    fps: f64,
    /// The GIF to write.
    #[arg(long, default_value = "discharge.gif")]
    out: PathBuf,
    /// Also an MP4 (needs ffmpeg).
    #[arg(long)]
    mp4: Option<PathBuf>,
    #[arg(long, default_value_t = 1200)]
    width_px: u32,
    #[arg(long, default_value_t = 900)]
    height_px: u32,
}

pub fn main(a: MovieArgs) -> Result<()> {
    let base = base_config(a.config.as_deref())?;
    let s = Spelling::Flag;
    check_px(s, a.width_px, a.height_px)?;
    check_panels(s, "gravities", a.gravities.len())?;
    check_times(&a)?;
    check_parent(s, "out", &a.out)?;
    if let Some(p) = &a.mp4 {
        check_parent(s, "mp4", p)?;
    }
    let (cfgs, warnings) = panels(
        &base,
        a.gravities.iter().map(|&g| Overrides {
            outlet: Some(a.outlet),
            gravity: Some(g),
            seed: Some(a.seed),
            ..Overrides::default()
        }),
    )?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    let mut render = silo_render::RenderOptions::sized(a.width_px, a.height_px);
    render.title = Some(format!(
        "Discharge through D = {}: same clock of simulated time",
        a.outlet
    ));
    let mut opts = silo_render::MovieOptions::gif(&a.out, render, a.fps);
    opts.mp4 = a.mp4.clone();
    if a.mp4.is_some() && !silo_render::ffmpeg_available(&opts.ffmpeg) {
        eprintln!(
            "warning: ffmpeg not found: no MP4 (apt-get install ffmpeg); writing the GIF only"
        );
        opts.mp4 = None;
    }
    eprintln!("settling {} silos...", cfgs.len());
    let mp4 = opts.mp4.clone();
    let frames = crate::pictures::movie(
        &cfgs,
        a.duration,
        a.frame_tau,
        opts,
        std::io::stderr().is_terminal(),
    )?;
    // Name only what was written (no MP4 without ffmpeg).
    println!(
        "wrote {} frames to {}{}",
        frames,
        a.out.display(),
        mp4.filter(|p| p.is_file())
            .map_or(String::new(), |p| format!(" and {}", p.display()))
    );
    Ok(())
}

/// The movie's clock: duration, time between frames, their number, fps.
fn check_times(a: &MovieArgs) -> Result<()> {
    // The library checks the clock; the message names the flags.
    use crate::pictures::{frame_count, ClockError};
    match frame_count(a.duration, a.frame_tau) {
        Err(ClockError::Duration(d)) => {
            anyhow::bail!("invalid --duration {d}: must be a simulated time > 0 (tau)")
        }
        Err(ClockError::FrameTau(f)) => {
            anyhow::bail!("invalid --frame-tau {f}: must be a simulated time > 0 (tau)")
        }
        Err(ClockError::TooManyFrames { frames, .. }) => anyhow::bail!(
            "invalid --duration {} with --frame-tau {}: {frames:.3e} frames, more than {}",
            a.duration,
            a.frame_tau,
            crate::pictures::MAX_FRAMES
        ),
        Ok(_) => {}
    }
    anyhow::ensure!(
        a.fps.is_finite() && a.fps > 0.0 && a.fps <= 1000.0,
        "invalid --fps {}: must be between 0 and 1000 frames per second",
        a.fps
    );
    Ok(())
}
