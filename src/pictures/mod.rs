//! Pictures of the silo: frames for `silo-render` from the simulator's state,
//! snapshots of clogged silos (the study's Fig. 1), movies of discharges on
//! one clock, and ParaView frames during a run.
//!
//! This layer sits above the series: a run knows nothing of rendering, and
//! the caller registers the picture outputs ([`VtkFrames`], [`ClogSnapshots`])
//! it wants.

use crate::config::Config;
use crate::engine::contact::RADIUS;
use crate::series::outputs::{Frequency, MakeOutput, Output};
use crate::series::protocol::{ClogState, Event, Phase, Replica};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use silo_render::{Frame, Grain, MovieOptions, MovieWriter, PvdWriter, RenderOptions};
use silo_results::io::write_atomic;
use silo_results::layout::{SNAPSHOTS_DIR, VTK_DIR};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Contacts of each grain (grains, fixed grains and walls), counted from the
/// positions: pictures need them rarely, so a plain cell-free count is fine.
fn contact_counts(pos: &[[f64; 2]], fixed: &[[f64; 2]], width: f64) -> Vec<u32> {
    let touch = |a: [f64; 2], b: [f64; 2]| {
        (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) < 4.0 * RADIUS * RADIUS
    };
    let mut n = vec![0u32; pos.len()];
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            if touch(pos[i], pos[j]) {
                n[i] += 1;
                n[j] += 1;
            }
        }
        n[i] += fixed.iter().filter(|&&f| touch(pos[i], f)).count() as u32;
        n[i] += u32::from(pos[i][0] < RADIUS) + u32::from(pos[i][0] > width - RADIUS);
    }
    n
}

fn frame_of(
    r: &Replica,
    time_tau: f64,
    pos: &[[f64; 2]],
    vel: &[[f64; 2]],
    omega: &[f64],
    arch: &[usize],
) -> Frame {
    let g = &r.silo.geometry;
    let fixed = r.state.silo.world.fixed.clone();
    let contacts = contact_counts(pos, &fixed, g.width);
    Frame {
        time_tau,
        width: g.width,
        outlet: g.outlet,
        gravity: r.silo.params.gravity,
        grains: (0..pos.len())
            .map(|k| Grain {
                pos: pos[k],
                vel: vel[k],
                omega: omega[k],
                diameter: 2.0 * RADIUS,
                contacts: contacts[k],
            })
            .collect(),
        fixed,
        arch: arch.to_vec(),
    }
}

/// The replica's silo as it is now.
pub fn frame_now(r: &Replica) -> Frame {
    let w = &r.state.silo.world;
    frame_of(r, r.time(), &w.pos, &w.vel, &w.omega, &[])
}

/// The replica's silo at its last clog, arch highlighted.
pub fn frame_at_clog(r: &Replica, c: &ClogState) -> Frame {
    frame_of(r, c.time_tau, &c.pos, &c.vel, &c.omega, &c.arch)
}

/// Run a replica of `cfg` until its first clog and return that moment;
/// `None` when `stop` is raised first (it is read every 1000 steps).
pub fn first_clog(cfg: &Config, stop: &AtomicBool) -> Result<Option<Frame>> {
    let mut r = Replica::new(cfg, 0, u64::MAX)?;
    r.keep_clogs = true;
    for step in 1u64.. {
        if let Some(Event::Avalanche(_)) = r.advance()? {
            let c = r.last_clog.take().expect("kept at the clog");
            return Ok(Some(frame_at_clog(&r, &c)));
        }
        if step.is_multiple_of(1000) && stop.load(Ordering::Relaxed) {
            break;
        }
    }
    Ok(None)
}

/// Render frames side by side as `stem.png` and `stem.svg`; returns both paths.
pub fn write_snapshot(
    frames: &[Frame],
    opts: &RenderOptions,
    stem: &Path,
) -> Result<(PathBuf, PathBuf)> {
    let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
    silo_render::render_png(frames, opts, &png)?;
    silo_render::render_svg(frames, opts, &svg)?;
    Ok((png, svg))
}

/// The most frames a movie may have.
pub const MAX_FRAMES: f64 = 100_000.0;

/// What is wrong with a movie's clock.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ClockError {
    #[error("invalid movie duration {0} tau: must be a simulated time > 0")]
    Duration(f64),
    #[error("invalid frame interval {0} tau: must be a simulated time > 0")]
    FrameTau(f64),
    #[error("a movie of {duration} tau at one frame every {frame_tau} tau has {frames:.3e} frames, more than {MAX_FRAMES}")]
    TooManyFrames {
        duration: f64,
        frame_tau: f64,
        frames: f64,
    },
}

/// The frames of a movie of `duration_tau` at one every `frame_tau`, both
/// ends included; refuses a clock that is not finite and positive, or that
/// asks for more than [`MAX_FRAMES`].
pub fn frame_count(duration_tau: f64, frame_tau: f64) -> Result<u64, ClockError> {
    if !(duration_tau.is_finite() && duration_tau > 0.0) {
        return Err(ClockError::Duration(duration_tau));
    }
    if !(frame_tau.is_finite() && frame_tau > 0.0) {
        return Err(ClockError::FrameTau(frame_tau));
    }
    let frames = duration_tau / frame_tau;
    if frames > MAX_FRAMES {
        return Err(ClockError::TooManyFrames {
            duration: duration_tau,
            frame_tau,
            frames,
        });
    }
    Ok(frames.round() as u64 + 1)
}

/// Settle and open each silo, then record a movie of their discharges on the
/// same clock of simulated time: one frame every `frame_tau` for `duration_tau`
/// (at most [`MAX_FRAMES`] frames).
pub fn movie(
    cfgs: &[Config],
    duration_tau: f64,
    frame_tau: f64,
    opts: MovieOptions,
    progress: bool,
) -> Result<usize> {
    let frames = frame_count(duration_tau, frame_tau)?;
    let mut silos = cfgs
        .iter()
        .map(|c| Replica::new(c, 0, u64::MAX))
        .collect::<Result<Vec<_>, _>>()?;
    for r in &mut silos {
        while matches!(r.state.phase, Phase::Settling { .. }) {
            r.advance()?;
        }
    }
    let opened: Vec<f64> = silos.iter().map(|r| r.time()).collect();
    let bar = if progress {
        ProgressBar::new(frames)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} frames ({per_sec}, ETA {eta})")
            .expect("valid template"),
    );
    let mut writer = MovieWriter::new(opts)?;
    for k in 0..frames {
        let t = k as f64 * frame_tau;
        let mut set = Vec::with_capacity(silos.len());
        for (r, t0) in silos.iter_mut().zip(&opened) {
            while r.time() - t0 < t - 0.5 * r.silo.params.dt {
                r.advance()?;
            }
            let mut f = frame_now(r);
            f.time_tau -= t0; // the movie's clock starts at the opening
            set.push(f);
        }
        writer.push(&set)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    writer.finish()
}

/// ParaView output of one replica during a run: a `.vtp` every `every`
/// steps and a `.pvd` collection kept valid after each.
pub struct VtkFrames {
    pvd: PvdWriter,
    every: u64,
}

impl VtkFrames {
    pub fn new(dir: &Path, replica: u32, every: u64) -> Result<Self> {
        let sub = dir.join(VTK_DIR);
        std::fs::create_dir_all(&sub)
            .with_context(|| format!("cannot create {}", sub.display()))?;
        let pvd = PvdWriter::new(sub.join(format!("replica-{replica:03}.pvd")))?;
        Ok(Self { pvd, every })
    }

    /// The output maker to register with a run: frames every `every` steps.
    pub fn every(every: u64) -> Box<MakeOutput<'static>> {
        Box::new(move |dir: &Path, r: &Replica| -> Result<Box<dyn Output>> {
            Ok(Box::new(Self::new(dir, r.index(), every)?))
        })
    }
}

impl Output for VtkFrames {
    fn frequency(&self) -> Frequency {
        Frequency {
            steps: Some(self.every),
            ..Frequency::default()
        }
    }

    fn write(&mut self, r: &Replica, _: Option<&Event>) -> Result<()> {
        self.pvd.write_frame(&frame_now(r)).map(|_| ())
    }
}

/// Snapshots of one replica at each clog, arch highlighted:
/// `snapshots/replica-K/clog-NNNN.png` and `.svg`.
pub struct ClogSnapshots {
    dir: PathBuf,
    opts: RenderOptions,
}

impl ClogSnapshots {
    /// The output maker to register with a run.
    pub fn maker() -> Box<MakeOutput<'static>> {
        Box::new(|dir: &Path, _: &Replica| -> Result<Box<dyn Output>> {
            Ok(Box::new(Self {
                dir: dir.to_path_buf(),
                opts: RenderOptions::clogged(900, 1200),
            }))
        })
    }
}

impl Output for ClogSnapshots {
    fn frequency(&self) -> Frequency {
        Frequency {
            avalanches: true,
            ..Frequency::default()
        }
    }

    fn keeps_clogs(&self) -> bool {
        true
    }

    fn write(&mut self, r: &Replica, _: Option<&Event>) -> Result<()> {
        match &r.last_clog {
            Some(c) => clog_snapshot(&self.dir, r, c, &self.opts),
            None => Ok(()),
        }
    }
}

/// Snapshots of one replica at each clog: `snapshots/replica-K/clog-NNNN.png` and `.svg`.
pub fn clog_snapshot(dir: &Path, r: &Replica, c: &ClogState, opts: &RenderOptions) -> Result<()> {
    let sub = dir
        .join(SNAPSHOTS_DIR)
        .join(format!("replica-{:03}", r.index()));
    std::fs::create_dir_all(&sub).with_context(|| format!("cannot create {}", sub.display()))?;
    write_snapshot(
        &[frame_at_clog(r, c)],
        opts,
        &sub.join(format!("clog-{:04}", c.avalanche)),
    )?;
    Ok(())
}

/// Save a frame as JSON beside a snapshot, for re-rendering without re-running.
pub fn write_frames_json(frames: &[Frame], path: &Path) -> Result<()> {
    write_atomic(path, serde_json::to_string(frames)?.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_movie_clock_that_is_not_finite_and_positive_is_refused() {
        assert_eq!(frame_count(1.0, 0.25), Ok(5));
        assert_eq!(frame_count(1.0, 0.0), Err(ClockError::FrameTau(0.0)));
        assert_eq!(frame_count(0.0, 0.1), Err(ClockError::Duration(0.0)));
        assert!(matches!(
            frame_count(f64::NAN, 0.1),
            Err(ClockError::Duration(_))
        ));
        assert!(matches!(
            frame_count(1.0, 1e-300),
            Err(ClockError::TooManyFrames { .. })
        ));
    }
}
