//! The `silo` command line: a thin layer over the library.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use silo::config::Config;
use silo::series::{self, RunOptions};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "silo",
    version,
    about = "Clogging of a 2D silo under varied gravity: simulation and analysis"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one clogging series (MODEL.md §4) and write its results.
    Run(RunArgs),
    /// The standard benchmark: grain-steps per second while discharging at
    /// D = 5, Gamma = 1 (630 grains, dt = 1e-4), in the rest phase, and
    /// avalanches per hour of a short D = 3 series.
    Bench(BenchArgs),
    /// Run a grid of series (outlets x gravities), in parallel, resumable;
    /// or write it as a SLURM job array (--slurm, --submit); `sweep status DIR`.
    Sweep(SweepArgs),
    /// Run one task of a sweep's SLURM job array (the command of DIR/sweep.sbatch).
    #[command(hide = true)]
    SweepTask(silo::slurm::TaskArgs),
    /// Analyse a sweep (or any folder of series): tables, figures 2-13, report.html.
    Analyze(AnalyzeArgs),
    /// Snapshots of clogged silos side by side, arch highlighted (the study's Fig. 1).
    Snapshot(SnapshotArgs),
    /// A movie of silos discharging side by side on one clock of simulated time.
    Movie(MovieArgs),
}

fn list(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|v| v.trim().parse::<f64>().map_err(|e| format!("{v:?}: {e}")))
        .collect()
}

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    action: Option<SweepAction>,
    /// Outlet widths D, comma-separated.
    #[arg(long, value_parser = list, allow_hyphen_values = true)]
    outlets: Option<std::vec::Vec<f64>>,
    /// Gravities Gamma, comma-separated.
    #[arg(long, value_parser = list, allow_hyphen_values = true)]
    gravities: Option<std::vec::Vec<f64>>,
    /// Avalanches per series.
    #[arg(long)]
    avalanches: Option<u64>,
    /// Seed of the sweep; each series derives its own from it and its (D, Gamma).
    #[arg(long)]
    seed: Option<u64>,
    /// The grid as TOML (outlets, gravities, avalanches, seed, [base]); flags override it.
    #[arg(long)]
    grid: Option<PathBuf>,
    /// Base configuration of every series (any key of a run's config.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Vary a configuration key: KEY=V1,V2,... (repeatable; e.g.
    /// contact.damping=reduced_mass or silo.wall_friction=0.3,0.6). Each
    /// variant's series go to DIR/series/<KEY=V>/D.._G../; adds to the grid's [vary].
    #[arg(long = "vary", value_name = "KEY=V1,V2")]
    vary: Vec<String>,
    /// Add one variant that sets several keys at once: 'KEY=V KEY2=V2'
    /// (repeatable; e.g. 'silo.width=30 silo.grains=1050'); adds to the grid's [[variant]].
    #[arg(long = "variant", value_name = "'KEY=V KEY2=V2'")]
    variant: Vec<String>,
    /// How --vary keys combine: one factor at a time (the baseline plus each
    /// value alone) or the full product [default: ofat, or the grid's].
    #[arg(long, value_enum)]
    design: Option<silo::sweep::Design>,
    /// Sweep directory (results go to DIR/series/...).
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// Series run at once [default: one per core].
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Start series in plan order (variant by variant) rather than slowest
    /// first, so a long campaign finishes whole variants early.
    #[arg(long)]
    in_plan_order: bool,
    /// Stop a series (with its checkpoints; a re-run resumes it) when one of
    /// its replicas records no avalanche for this many seconds of wall time
    /// [default: never].
    #[arg(long, value_name = "SECONDS")]
    stall_after: Option<f64>,
    #[command(flatten)]
    slurm: silo::slurm::SlurmFlags,
}

#[derive(Subcommand)]
enum SweepAction {
    /// Where a sweep stands: series done, running, failed (with the log to read), to do.
    Status(silo::slurm::StatusArgs),
}

#[derive(Args)]
struct AnalyzeArgs {
    /// The sweep directory (series folders are found below it).
    dir: PathBuf,
    /// Count each replica's first (transient) avalanche.
    #[arg(long)]
    include_transients: bool,
    /// Series with fewer avalanches are flagged as sparse.
    #[arg(long, default_value_t = 20)]
    min_avalanches: usize,
    /// Tables only, no figures.
    #[arg(long)]
    no_figures: bool,
    /// In a sweep with variants, the variant the others are compared with.
    #[arg(long, default_value = "baseline")]
    baseline: String,
}

#[derive(Args)]
struct SnapshotArgs {
    /// Outlets, one clogged silo each, side by side.
    #[arg(long, value_parser = list, default_value = "2.5,4.5")]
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

#[derive(Args)]
struct MovieArgs {
    /// Gravities, one silo each, side by side on the same clock (alias: --compare).
    #[arg(long, alias = "compare", value_parser = list, default_value = "0.01,10")]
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

/// Most worker threads or jobs a flag may ask for.
const MAX_THREADS: usize = 1024;

fn check_threads(flag: &str, n: usize) -> Result<()> {
    anyhow::ensure!(
        n <= MAX_THREADS,
        "invalid {flag} {n}: must be between 0 (one per core) and {MAX_THREADS}"
    );
    Ok(())
}

fn check_stall_after(v: Option<f64>) -> Result<()> {
    if let Some(v) = v {
        anyhow::ensure!(
            v.is_finite() && v > 0.0,
            "invalid --stall-after {v}: must be a number of seconds > 0"
        );
    }
    Ok(())
}

/// Picture sizes the renderer accepts (pixels per side).
const PX_RANGE: std::ops::RangeInclusive<u32> = 16..=16384;

fn check_px(width: u32, height: u32) -> Result<()> {
    for (flag, v) in [("--width-px", width), ("--height-px", height)] {
        anyhow::ensure!(
            PX_RANGE.contains(&v),
            "invalid {flag} {v}: must be between {} and {} pixels",
            PX_RANGE.start(),
            PX_RANGE.end()
        );
    }
    Ok(())
}

/// The folder a file is to be written into must exist (nothing is created
/// for it), checked before any work.
fn check_parent(flag: &str, path: &std::path::Path) -> Result<()> {
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    anyhow::ensure!(
        parent.is_dir(),
        "invalid {flag} {}: folder {} does not exist",
        path.display(),
        parent.display()
    );
    anyhow::ensure!(
        !path.is_dir(),
        "invalid {flag} {}: it is a folder, not a file name",
        path.display()
    );
    Ok(())
}

fn base_config(path: &Option<PathBuf>) -> Result<Config> {
    Ok(match path {
        Some(p) => Config::from_file(p)?,
        None => Config::default(),
    })
}

fn sweep(a: SweepArgs) -> Result<()> {
    use silo::sweep::{SweepOptions, SweepPlan};
    if let Some(SweepAction::Status(s)) = &a.action {
        return silo::slurm::status_main(s);
    }
    let out = a.out.clone().expect("clap requires --out");
    let (mut plan, grid_slurm) = match &a.grid {
        Some(p) => {
            let (plan, _, slurm) = silo::slurm::read_grid(p)?;
            (plan, slurm)
        }
        None => (
            SweepPlan {
                outlets: vec![],
                gravities: vec![],
                avalanches: 100,
                seed: 1,
                base: Config::default(),
                ..SweepPlan::default()
            },
            Default::default(),
        ),
    };
    if let Some(p) = &a.config {
        plan.base = Config::from_file(p)?;
    }
    if let Some(v) = a.outlets {
        plan.outlets = v;
    }
    if let Some(v) = a.gravities {
        plan.gravities = v;
    }
    if let Some(v) = a.avalanches {
        plan.avalanches = v;
    }
    if let Some(v) = a.seed {
        plan.seed = v;
    }
    for arg in &a.vary {
        let (key, values) = silo::sweep::parse_vary(arg)?;
        plan.vary.entry(key).or_default().extend(values);
    }
    for arg in &a.variant {
        plan.variants.push(silo::sweep::parse_variant(arg)?);
    }
    if let Some(d) = a.design {
        plan.design = d;
    }
    check_threads("--jobs", a.jobs)?;
    check_stall_after(a.stall_after)?;
    for w in plan.validate()? {
        eprintln!("warning: {w}");
    }
    if a.slurm.enabled() {
        return silo::slurm::sweep_main(&plan, &out, &grid_slurm, &a.slurm);
    }
    let opts = SweepOptions {
        jobs: a.jobs,
        progress: !a.quiet && std::io::stderr().is_terminal(),
        in_plan_order: a.in_plan_order,
        interrupt: Some(interrupt_flag()?),
        stall_after_s: a.stall_after,
    };
    let report = silo::sweep::run_sweep(&plan, &out, &opts)?;
    print!("{}", report.table());
    println!("analyse with: silo analyze {}", out.display());
    Ok(())
}

fn analyze(a: AnalyzeArgs) -> Result<()> {
    let opts = silo_analysis::AnalysisOptions {
        include_transients: a.include_transients,
        min_avalanches: a.min_avalanches,
        figures: !a.no_figures,
        baseline: a.baseline,
        ..Default::default()
    };
    let report = silo_analysis::analyze(&a.dir, &opts)?;
    print!("{}", report.summary_table());
    println!("report: {}", a.dir.join("analysis/report.html").display());
    Ok(())
}

fn snapshot(a: SnapshotArgs) -> Result<()> {
    let base = base_config(&a.config)?;
    check_px(a.width_px, a.height_px)?;
    anyhow::ensure!(
        (1..=MAX_PANELS).contains(&a.outlets.len()),
        "invalid --outlets: between 1 and {MAX_PANELS} values"
    );
    check_parent("--out", &a.out)?;
    let cfgs = a
        .outlets
        .iter()
        .map(|&d| {
            let mut c = base.clone();
            c.silo.outlet = d;
            c.protocol.gravity = a.gravity;
            c.seed = a.seed;
            c.validate().map(|w| {
                w.iter().for_each(|w| eprintln!("warning: {w}"));
                c
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut frames = vec![];
    for c in &cfgs {
        let d = c.silo.outlet;
        eprintln!(
            "running D = {d}, Gamma = {} to its first clog...",
            a.gravity
        );
        frames.push(silo::pictures::first_clog(c)?);
    }
    let mut opts = if a.linear {
        silo_render::RenderOptions::sized(a.width_px, a.height_px)
    } else {
        silo_render::RenderOptions::clogged(a.width_px, a.height_px)
    };
    opts.title = Some("Clogged silos: the blocking arch in red".into());
    let (png, svg) = silo::pictures::write_snapshot(&frames, &opts, &a.out)?;
    silo::pictures::write_frames_json(&frames, &a.out.with_extension("json"))?;
    println!("wrote {} and {}", png.display(), svg.display());
    Ok(())
}

/// Most silos side by side in one picture or movie.
const MAX_PANELS: usize = 16;
/// Most frames of a movie.
const MAX_FRAMES: f64 = 100_000.0;

fn movie(a: MovieArgs) -> Result<()> {
    let base = base_config(&a.config)?;
    check_px(a.width_px, a.height_px)?;
    anyhow::ensure!(
        (1..=MAX_PANELS).contains(&a.gravities.len()),
        "invalid --gravities: between 1 and {MAX_PANELS} values"
    );
    anyhow::ensure!(
        a.duration.is_finite() && a.duration > 0.0,
        "invalid --duration {}: must be a simulated time > 0 (tau)",
        a.duration
    );
    anyhow::ensure!(
        a.frame_tau.is_finite() && a.frame_tau > 0.0,
        "invalid --frame-tau {}: must be a simulated time > 0 (tau)",
        a.frame_tau
    );
    anyhow::ensure!(
        a.duration / a.frame_tau <= MAX_FRAMES,
        "invalid --duration {} with --frame-tau {}: {:.3e} frames, more than {MAX_FRAMES}",
        a.duration,
        a.frame_tau,
        a.duration / a.frame_tau
    );
    anyhow::ensure!(
        a.fps.is_finite() && a.fps > 0.0 && a.fps <= 1000.0,
        "invalid --fps {}: must be between 0 and 1000 frames per second",
        a.fps
    );
    check_parent("--out", &a.out)?;
    if let Some(p) = &a.mp4 {
        check_parent("--mp4", p)?;
    }
    let cfgs = a
        .gravities
        .iter()
        .map(|&g| {
            let mut c = base.clone();
            c.silo.outlet = a.outlet;
            c.protocol.gravity = g;
            c.seed = a.seed;
            c.validate().map(|w| {
                w.iter().for_each(|w| eprintln!("warning: {w}"));
                c
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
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
    let frames = silo::pictures::movie(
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

#[derive(Args)]
struct BenchArgs {
    /// Discharge steps to time.
    #[arg(long, default_value_t = 200_000)]
    steps: u64,
    /// Steps of flow before timing.
    #[arg(long, default_value_t = 50_000)]
    warmup: u64,
    /// Rest-phase steps to time.
    #[arg(long, default_value_t = 100_000)]
    rest_steps: u64,
    /// Avalanches of the D = 3 series (0 skips it).
    #[arg(long, default_value_t = 3)]
    series_avalanches: u64,
    #[arg(long, default_value_t = 5.0)]
    outlet: f64,
    #[arg(long, default_value_t = 1.0)]
    gravity: f64,
    #[arg(long, default_value_t = 1e-4)]
    dt: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Verlet skin in grain diameters [default: the configuration's, 0.2].
    #[arg(long)]
    skin: Option<f64>,
    /// Instructions of the step: auto (AVX2 where the CPU has it) or portable; same bits.
    #[arg(long, value_enum, default_value_t = IsaArg::Auto)]
    isa: IsaArg,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum IsaArg {
    Auto,
    Portable,
}

/// Most steps (each) a benchmark may time.
const MAX_BENCH_STEPS: u64 = 1_000_000_000;

fn bench(a: BenchArgs) -> Result<()> {
    for (flag, v, lo) in [
        ("--steps", a.steps, 1),
        ("--warmup", a.warmup, 0),
        ("--rest-steps", a.rest_steps, 1),
    ] {
        anyhow::ensure!(
            (lo..=MAX_BENCH_STEPS).contains(&v),
            "invalid {flag} {v}: must be between {lo} and {MAX_BENCH_STEPS} steps"
        );
    }
    anyhow::ensure!(
        a.series_avalanches <= 1000,
        "invalid --series-avalanches {}: must be between 0 (skip) and 1000",
        a.series_avalanches
    );
    let report = silo::bench::run(&silo::bench::BenchOptions {
        steps: a.steps,
        warmup: a.warmup,
        rest_steps: a.rest_steps,
        series_avalanches: a.series_avalanches,
        outlet: a.outlet,
        gravity: a.gravity,
        dt: a.dt,
        seed: a.seed,
        skin: a.skin,
        isa: match a.isa {
            IsaArg::Auto => silo::engine::Isa::Auto,
            IsaArg::Portable => silo::engine::Isa::Portable,
        },
    })?;
    if a.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print!("{}", report.table());
    }
    Ok(())
}

/// Flags override the configuration file, which overrides the defaults.
#[derive(Args)]
struct RunArgs {
    /// Outlet width D (grain diameters) [default: 3].
    #[arg(long, allow_negative_numbers = true)]
    outlet: Option<f64>,
    /// Gravity Gamma, in units of g [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    gravity: Option<f64>,
    /// Avalanches to record in the statistics [default: 20].
    #[arg(long)]
    avalanches: Option<u64>,
    /// Seed of the series.
    #[arg(long)]
    seed: Option<u64>,
    /// Independent silos run in parallel and pooled into one series.
    #[arg(long)]
    replicas: Option<u32>,
    /// Number of mobile grains [default: 630].
    #[arg(long)]
    grains: Option<u32>,
    /// Silo width W [default: 18].
    #[arg(long, allow_negative_numbers = true)]
    width: Option<f64>,
    /// Time step (tau) [default: the schedule of MODEL.md §4].
    #[arg(long, allow_negative_numbers = true)]
    dt: Option<f64>,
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

impl RunArgs {
    fn config(&self) -> Result<Config> {
        let mut cfg = match &self.config {
            Some(path) => Config::from_file(path)?,
            None => Config::default(),
        };
        if let Some(v) = self.outlet {
            cfg.silo.outlet = v;
        }
        if let Some(v) = self.gravity {
            cfg.protocol.gravity = v;
        }
        if let Some(v) = self.avalanches {
            cfg.avalanches = v;
        }
        if let Some(v) = self.seed {
            cfg.seed = v;
        }
        if let Some(v) = self.replicas {
            cfg.replicas = v;
        }
        if let Some(v) = self.grains {
            cfg.silo.grains = v;
        }
        if let Some(v) = self.width {
            cfg.silo.width = v;
        }
        if self.dt.is_some() {
            cfg.numerics.dt = self.dt;
        }
        Ok(cfg)
    }
}

fn run(args: RunArgs) -> Result<()> {
    let (cfg, out) = match &args.resume {
        Some(dir) => {
            let conflicting = args.outlet.is_some()
                || args.gravity.is_some()
                || args.avalanches.is_some()
                || args.seed.is_some()
                || args.replicas.is_some()
                || args.grains.is_some()
                || args.width.is_some()
                || args.dt.is_some()
                || args.config.is_some()
                || args.out.is_some();
            anyhow::ensure!(
                !conflicting,
                "--resume continues the run in {} with its own config.toml: it takes no parameters",
                dir.display()
            );
            let path = dir.join(series::CONFIG_FILE);
            anyhow::ensure!(
                path.is_file(),
                "cannot resume: {} not found",
                path.display()
            );
            (Config::from_file(&path)?, dir.clone())
        }
        None => {
            let cfg = args.config()?;
            let out = args
                .out
                .clone()
                .unwrap_or_else(|| series::fresh_run_dir(&cfg));
            (cfg, out)
        }
    };
    for w in cfg.validate()? {
        eprintln!("warning: {w}");
    }
    anyhow::ensure!(
        args.checkpoint_every > 0.0 && args.checkpoint_every.is_finite(),
        "invalid --checkpoint-every {}: must be a number of seconds > 0",
        args.checkpoint_every
    );
    check_stall_after(args.stall_after)?;
    check_threads("--threads", args.threads)?;
    if let Some(dir) = &args.resume {
        if series::has_results(dir) {
            anyhow::bail!(
                "{} holds a finished series (summary.json exists): nothing to resume",
                dir.display()
            );
        }
    }
    if args.resume.is_none() {
        if args.out.is_none() {
            std::fs::create_dir_all("runs").context("cannot create ./runs")?;
        }
        series::prepare_out_dir(&out, args.overwrite)?;
    }
    let interrupt = interrupt_flag()?;
    let opts = RunOptions {
        progress: !args.quiet && std::io::stderr().is_terminal(),
        threads: args.threads,
        resume: args.resume.is_some(),
        checkpoint_every_s: args.checkpoint_every,
        interrupt: Some(interrupt),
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
    let vtk = args.vtk_every.map(silo::pictures::VtkFrames::every);
    let snapshots = args.snapshots.then(silo::pictures::ClogSnapshots::maker);
    let pictures: Vec<&series::outputs::MakeOutput> =
        vtk.iter().chain(&snapshots).map(|m| &**m).collect();
    match series::run_series_with(&cfg, &out, &opts, &|| {}, &pictures) {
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

/// A flag raised by SIGINT or SIGTERM: runs checkpoint and stop on it.
fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let interrupt = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&interrupt))
            .context("cannot install signal handlers")?;
    }
    Ok(interrupt)
}

fn main() {
    // A panic is a bug: one line that says so (a sweep records it as the
    // series' failure and goes on); SILO_BACKTRACE=1 adds the backtrace.
    std::panic::set_hook(Box::new(|info| {
        let at = info
            .location()
            .map(|l| format!(" (at {}:{})", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!(
            "error: internal error, a bug in silo (please report it): {}{at}",
            silo::panic_message(info.payload())
        );
        if std::env::var_os("SILO_BACKTRACE").is_some_and(|v| v != "0") {
            eprintln!("{}", std::backtrace::Backtrace::force_capture());
        }
    }));
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(args),
        Command::Bench(args) => bench(args),
        Command::Sweep(args) => sweep(args),
        Command::SweepTask(args) => silo::slurm::task_main(&args),
        Command::Analyze(args) => analyze(args),
        Command::Snapshot(args) => snapshot(args),
        Command::Movie(args) => movie(args),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
