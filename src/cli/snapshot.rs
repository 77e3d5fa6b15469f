//! `silo snapshot`: clogged silos side by side, arch highlighted.

use super::checks::{check_panels, check_parent, check_px};
use super::overrides::{base_config, panels, Overrides};
use crate::study::number_list;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct SnapshotArgs {
    /// Outlets, one clogged silo each, side by side.
    #[arg(long, value_parser = number_list, default_value = "2.5,4.5")]
    outlets: std::vec::Vec<f64>,
    #[arg(long, default_value_t = 1.0)]
    gravity: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Base configuration (any key of a run's config.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output file stem: writes STEM.png, STEM.svg and STEM.json (the frames).
    #[arg(long, default_value = "fig1_clogged_silos")]
    out: PathBuf,
    /// Image size in pixels.
    #[arg(long, default_value_t = 1600)]
    width_px: u32,
    #[arg(long, default_value_t = 1300)]
    height_px: u32,
    /// Colour by speed on a linear axis instead of the log axis that shows a clog's creep.
    #[arg(long)]
    linear: bool,
}

pub fn main(a: SnapshotArgs) -> Result<()> {
    let base = base_config(a.config.as_deref())?;
    check_px(a.width_px, a.height_px)?;
    check_panels("--outlets", a.outlets.len())?;
    check_parent("--out", &a.out)?;
    let cfgs = panels(
        &base,
        a.outlets.iter().map(|&d| Overrides {
            outlet: Some(d),
            gravity: Some(a.gravity),
            seed: Some(a.seed),
            ..Overrides::default()
        }),
    )?;
    let mut frames = vec![];
    for c in &cfgs {
        let d = c.silo.outlet;
        eprintln!(
            "running D = {d}, Gamma = {} to its first clog...",
            a.gravity
        );
        frames.push(crate::pictures::first_clog(c)?);
    }
    let mut opts = if a.linear {
        silo_render::RenderOptions::sized(a.width_px, a.height_px)
    } else {
        silo_render::RenderOptions::clogged(a.width_px, a.height_px)
    };
    opts.title = Some("Clogged silos: the blocking arch in red".into());
    let (png, svg) = crate::pictures::write_snapshot(&frames, &opts, &a.out)?;
    crate::pictures::write_frames_json(&frames, &a.out.with_extension("json"))?;
    println!("wrote {} and {}", png.display(), svg.display());
    Ok(())
}
