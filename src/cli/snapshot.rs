//! `silo snapshot`: clogged silos side by side, arch highlighted.

use super::checks::{check_panels, check_parent, check_px, Spelling};
use super::overrides::{self, base_config, Overrides};
use crate::config::Config;
use crate::study::keys::{with_keys, KeyValue};
use crate::study::number_list;
use anyhow::Result;
use clap::Args;
use silo_render::Frame;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// The flags of `silo snapshot` (the Python package's `silo.snapshot`
/// parses the same).
#[derive(Args, Debug)]
pub struct SnapshotArgs {
    /// Outlets, one clogged silo each, side by side.
    #[arg(long, value_parser = number_list, default_value = "2.5,4.5")]
    pub outlets: std::vec::Vec<f64>,
    /// Gravity Gamma of every silo, in units of g.
    #[arg(long, default_value_t = 1.0)]
    pub gravity: f64,
    /// Seed of every silo.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Base configuration (any key of a run's config.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output file stem: writes STEM.png, STEM.svg and STEM.json (the frames).
    #[arg(long, default_value = "fig1_clogged_silos")]
    pub out: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1600)]
    pub width_px: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 1300)]
    pub height_px: u32,
    /// Colour by speed on a linear axis instead of the log axis that shows a clog's creep.
    #[arg(long)]
    pub linear: bool,
    /// How messages name the arguments.
    #[arg(skip)]
    pub spelling: Spelling,
}

pub fn main(a: SnapshotArgs) -> Result<()> {
    let (cfgs, warnings) = panels(&a, &[])?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    let never = AtomicBool::new(false);
    let mut frames = vec![];
    for c in &cfgs {
        let d = c.silo.outlet;
        eprintln!(
            "running D = {d}, Gamma = {} to its first clog...",
            a.gravity
        );
        frames.extend(crate::pictures::first_clog(c, &never)?);
    }
    let (png, svg) = write(&a, &frames)?;
    println!("wrote {} and {}", png.display(), svg.display());
    Ok(())
}

/// The configuration of each panel (the file's or the defaults, with the
/// dotted `keys`, then the panel's outlet, gravity and seed), validated,
/// with their warnings; the other flags checked. Writes nothing.
pub fn panels(a: &SnapshotArgs, keys: &[(String, KeyValue)]) -> Result<(Vec<Config>, Vec<String>)> {
    let s = a.spelling;
    let base = with_keys(&base_config(a.config.as_deref())?, keys)?;
    check_px(s, a.width_px, a.height_px)?;
    check_panels(s, "outlets", a.outlets.len())?;
    check_parent(s, "out", &a.out)?;
    overrides::panels(
        &base,
        a.outlets.iter().map(|&d| Overrides {
            outlet: Some(d),
            gravity: Some(a.gravity),
            seed: Some(a.seed),
            ..Overrides::default()
        }),
    )
}

/// Draw the frames side by side into `STEM.png` and `STEM.svg`, with the
/// frames in `STEM.json`; returns the PNG's and the SVG's paths.
pub fn write(a: &SnapshotArgs, frames: &[Frame]) -> Result<(PathBuf, PathBuf)> {
    let mut opts = if a.linear {
        silo_render::RenderOptions::sized(a.width_px, a.height_px)
    } else {
        silo_render::RenderOptions::clogged(a.width_px, a.height_px)
    };
    opts.title = Some("Clogged silos: the blocking arch in red".into());
    let paths = crate::pictures::write_snapshot(frames, &opts, &a.out)?;
    crate::pictures::write_frames_json(frames, &a.out.with_extension("json"))?;
    Ok(paths)
}
