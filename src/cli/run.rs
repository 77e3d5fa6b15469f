//! `silo run`: one clogging series, fresh or resumed from its checkpoints.

use super::checks::{check_stall_after, check_threads, resume_config, Spelling};
use super::overrides::{base_config, Overrides};
use crate::config::Config;
use crate::series::{self, RunOptions};
use crate::study::keys::{with_keys, KeyValue};
use anyhow::{Context, Result};
use clap::Args;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The flags of `silo run` (the Python package's `silo.run` parses the
/// same).
#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub overrides: Overrides,
    /// TOML file with any parameter of the configuration (see `config.toml` of a run).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory [default: a fresh one under ./runs/].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into a non-empty output directory.
    #[arg(long)]
    pub overwrite: bool,
    /// Worker threads, 0 for one per replica (up to the cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Write a ParaView frame (VTK PolyData) every N steps into DIR/vtk/, with a .pvd collection.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub vtk_every: Option<u64>,
    /// Write a PNG and SVG snapshot of each clog, arch highlighted, into DIR/snapshots/.
    #[arg(long)]
    pub snapshots: bool,
    /// Continue an interrupted run in DIR from its checkpoints (bitwise as if uninterrupted).
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Seconds of wall time between checkpoints (one is also written at each avalanche's end).
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    pub checkpoint_every: f64,
    /// Stop with the checkpoints when a replica records no avalanche for this
    /// many seconds of wall time [default: never]; changes no result.
    #[arg(long, value_name = "SECONDS")]
    pub stall_after: Option<f64>,
    /// How messages name the arguments.
    #[arg(skip)]
    pub spelling: Spelling,
}

/// A run as its arguments ask for it, checked; nothing is written yet.
pub struct Planned {
    /// The configuration (validated).
    pub cfg: Config,
    /// The folder.
    pub out: PathBuf,
    /// The configuration's warnings.
    pub warnings: Vec<String>,
}

pub fn main(args: RunArgs) -> Result<()> {
    let Planned { cfg, out, warnings } = plan(&args, &[])?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    prepare(&args, &out)?;
    let opts = options(
        &args,
        !args.quiet && std::io::stderr().is_terminal(),
        super::interrupt_flag()?,
    );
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
    let pictures = pictures(&args);
    let pictures: Vec<&series::outputs::MakeOutput> = pictures.iter().map(|m| &**m).collect();
    run_series(&cfg, &out, &opts, &pictures)
}

/// The run `args` asks for: its configuration (`--resume`: the folder's
/// own; else the file's or the defaults, then the dotted `keys`, then the
/// flags), validated, and its folder; the other flags checked. Writes
/// nothing.
pub fn plan(args: &RunArgs, keys: &[(String, KeyValue)]) -> Result<Planned> {
    let s = args.spelling;
    let (cfg, out) = match &args.resume {
        Some(dir) => {
            let with_parameters = args.overrides.any()
                || args.config.is_some()
                || args.out.is_some()
                || !keys.is_empty();
            (resume_config(s, dir, with_parameters)?, dir.clone())
        }
        None => {
            let mut cfg = with_keys(&base_config(args.config.as_deref())?, keys)?;
            args.overrides.apply(&mut cfg);
            let out = args
                .out
                .clone()
                .unwrap_or_else(|| series::fresh_run_dir(&cfg));
            (cfg, out)
        }
    };
    let warnings = cfg.validate().map_err(|e| args.overrides.refusal(s, e))?;
    anyhow::ensure!(
        args.checkpoint_every > 0.0 && args.checkpoint_every.is_finite(),
        "invalid {}: must be a number of seconds > 0",
        s.given("checkpoint-every", args.checkpoint_every)
    );
    check_stall_after(s, args.stall_after)?;
    check_threads(s, "threads", args.threads)?;
    Ok(Planned { cfg, out, warnings })
}

/// Make the run's folder ready: a resumed run's must hold no finished
/// series; a fresh run's is created (refused when not empty, unless
/// `--overwrite`, which removes the old run's results).
pub fn prepare(args: &RunArgs, out: &Path) -> Result<()> {
    if let Some(dir) = &args.resume {
        anyhow::ensure!(
            !series::has_results(dir),
            "{} holds a finished series (summary.json exists): nothing to resume",
            dir.display()
        );
    } else {
        if args.out.is_none() {
            std::fs::create_dir_all("runs").context("cannot create ./runs")?;
        }
        series::prepare_out_dir(out, args.overwrite)?;
    }
    Ok(())
}

/// The run's options; `progress`: draw the progress bar.
pub fn options(args: &RunArgs, progress: bool, interrupt: Arc<AtomicBool>) -> RunOptions {
    RunOptions {
        progress,
        threads: args.threads,
        pool: None,
        turn: None,
        on_queued: None,
        resume: args.resume.is_some(),
        checkpoint_every_s: args.checkpoint_every,
        interrupt: Some(interrupt),
        stall_after_s: args.stall_after,
    }
}

/// The picture outputs asked for, to register after the standard ones.
pub fn pictures(args: &RunArgs) -> Vec<Box<series::outputs::MakeOutput<'static>>> {
    let vtk = args.vtk_every.map(crate::pictures::VtkFrames::every);
    let snapshots = args.snapshots.then(crate::pictures::ClogSnapshots::maker);
    vtk.into_iter().chain(snapshots).collect()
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
