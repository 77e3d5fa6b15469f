//! The `silo` command line: a thin layer over the library.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use silo::config::Config;
use silo::series::{self, RunOptions};
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "silo", version, about = "Clogging of a 2D silo under varied gravity: simulation and analysis")]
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
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

fn bench(a: BenchArgs) -> Result<()> {
    let report = silo::bench::run(&silo::bench::BenchOptions {
        steps: a.steps,
        warmup: a.warmup,
        rest_steps: a.rest_steps,
        series_avalanches: a.series_avalanches,
        outlet: a.outlet,
        gravity: a.gravity,
        dt: a.dt,
        seed: a.seed,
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
    let cfg = args.config()?;
    for w in cfg.validate()? {
        eprintln!("warning: {w}");
    }
    let out = args.out.clone().unwrap_or_else(|| series::fresh_run_dir(&cfg));
    if args.out.is_none() {
        std::fs::create_dir_all("runs").context("cannot create ./runs")?;
    }
    series::prepare_out_dir(&out, args.overwrite)?;
    let opts = RunOptions {
        overwrite: args.overwrite,
        progress: !args.quiet && std::io::stderr().is_terminal(),
        threads: args.threads,
    };
    eprintln!(
        "silo run: D = {}, Gamma = {}, {} avalanches, {} replica(s), seed {} -> {}",
        cfg.silo.outlet,
        cfg.protocol.gravity,
        cfg.avalanches,
        cfg.replicas,
        cfg.seed,
        out.display()
    );
    let result = series::run_series(&cfg, &out, &opts)?;
    println!("{}", series::summary_table(&result.summary));
    println!("results in {}", out.display());
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(args),
        Command::Bench(args) => bench(args),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
