//! `silo run`: one clogging series, fresh or resumed from its checkpoints.

use super::checks::{check_stall_after, check_threads, resume_config};
use super::overrides::{base_config, Overrides};
use crate::config::Config;
use crate::series::{self, RunOptions};
use anyhow::{Context, Result};
use clap::Args;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    overrides: Overrides,
    /// TOML file with any parameter of the configuration (see `config.toml` of a run).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory [default: a fresh one under ./runs/].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write into a non-empty output directory.
    #[arg(long)]
    overwrite: bool,
    /// Worker threads [default: one per replica, up to the cores]; results do not depend on it.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Write a ParaView frame (VTK PolyData) every N steps into DIR/vtk/, with a .pvd collection.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    vtk_every: Option<u64>,
    /// Write a PNG and SVG snapshot of each clog, arch highlighted, into DIR/snapshots/.
    #[arg(long)]
    snapshots: bool,
    /// Continue an interrupted run in DIR from its checkpoints (bitwise as if uninterrupted).
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
    /// Seconds of wall time between checkpoints (one is also written at each avalanche's end).
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    checkpoint_every: f64,
    /// Stop with the checkpoints when a replica records no avalanche for this
    /// many seconds of wall time [default: never]; changes no result.
    #[arg(long, value_name = "SECONDS")]
    stall_after: Option<f64>,
}

pub fn main(args: RunArgs) -> Result<()> {
    let (cfg, out) = match &args.resume {
        Some(dir) => resumed(&args, dir)?,
        None => fresh(&args)?,
    };
    for w in cfg.validate()? {
        eprintln!("warning: {w}");
    }
    check(&args)?;
    if let Some(dir) = &args.resume {
        if series::has_results(dir) {
            anyhow::bail!(
                "{} holds a finished series (summary.json exists): nothing to resume",
                dir.display()
            );
        }
    } else {
        if args.out.is_none() {
            std::fs::create_dir_all("runs").context("cannot create ./runs")?;
        }
        series::prepare_out_dir(&out, args.overwrite)?;
    }
    let opts = RunOptions {
        progress: !args.quiet && std::io::stderr().is_terminal(),
        threads: args.threads,
        resume: args.resume.is_some(),
        checkpoint_every_s: args.checkpoint_every,
        interrupt: Some(super::interrupt_flag()?),
        stall_after_s: args.stall_after,
    };
    eprintln!(
        "silo run{}: D = {}, Gamma = {}, {} avalanches, {} replica(s), seed {} -> {}",
        if opts.resume { " (resumed)" } else { "" },
        cfg.silo.outlet,
        cfg.protocol.gravity,
        cfg.avalanches,
        cfg.replicas,
        cfg.seed,
        out.display()
    );
    // The picture outputs asked for, after the standard ones.
    let vtk = args.vtk_every.map(crate::pictures::VtkFrames::every);
    let snapshots = args.snapshots.then(crate::pictures::ClogSnapshots::maker);
    let pictures: Vec<&series::outputs::MakeOutput> =
        vtk.iter().chain(&snapshots).map(|m| &**m).collect();
    run_series(&cfg, &out, &opts, &pictures)
}

/// The configuration and folder of a resumed run: its own `config.toml`;
/// any parameter given with `--resume` is refused.
fn resumed(args: &RunArgs, dir: &Path) -> Result<(Config, PathBuf)> {
    let with_parameters = args.overrides.any() || args.config.is_some() || args.out.is_some();
    Ok((resume_config(dir, with_parameters)?, dir.to_path_buf()))
}

/// The configuration and folder of a new run: the file's (or the defaults)
/// with the flags applied, into `--out` or a fresh folder under ./runs/.
fn fresh(args: &RunArgs) -> Result<(Config, PathBuf)> {
    let mut cfg = base_config(args.config.as_deref())?;
    args.overrides.apply(&mut cfg);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| series::fresh_run_dir(&cfg));
    Ok((cfg, out))
}

/// The flags that are not configuration keys.
fn check(args: &RunArgs) -> Result<()> {
    anyhow::ensure!(
        args.checkpoint_every > 0.0 && args.checkpoint_every.is_finite(),
        "invalid --checkpoint-every {}: must be a number of seconds > 0",
        args.checkpoint_every
    );
    check_stall_after(args.stall_after)?;
    check_threads("--threads", args.threads)
}

/// Run the series and print its summary; a stalled or interrupted run exits
/// (1 or 130) with how to continue it.
fn run_series(
    cfg: &Config,
    out: &Path,
    opts: &RunOptions,
    outputs: &[&series::outputs::MakeOutput],
) -> Result<()> {
    match series::run_series_with(cfg, out, opts, &|| {}, outputs) {
        Ok(result) => {
            println!("{}", series::summary_table(&result.summary));
            println!("results in {}", out.display());
            Ok(())
        }
        Err(e) if e.downcast_ref::<series::Stalled>().is_some() => {
            eprintln!(
                "error: {e}\ncheckpoints are in {}; continue with: silo run --resume {}",
                out.display(),
                out.display()
            );
            std::process::exit(1);
        }
        Err(e) if e.downcast_ref::<series::Interrupted>().is_some() => {
            eprintln!(
                "interrupted: checkpoint written in {}; continue with: silo run --resume {}",
                out.display(),
                out.display()
            );
            std::process::exit(130);
        }
        Err(e) => Err(e),
    }
}
