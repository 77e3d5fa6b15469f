//! `silo bench`: the standard benchmark.

use super::overrides::Overrides;
use crate::engine::Isa;
use crate::study::bench::{self, BenchOptions};
use anyhow::Result;
use clap::builder::PossibleValuesParser;
use clap::builder::TypedValueParser;
use clap::Args;

/// Most steps (each) a benchmark may time.
const MAX_BENCH_STEPS: u64 = 1_000_000_000;

#[derive(Args)]
pub struct BenchArgs {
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
    #[arg(long, default_value = "auto", value_parser = isa_parser())]
    isa: Isa,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// `auto` or `portable`, parsed into the engine's [`Isa`] (the engine
/// knows nothing of clap).
fn isa_parser() -> impl TypedValueParser<Value = Isa> {
    PossibleValuesParser::new(["auto", "portable"]).map(|s| match s.as_str() {
        "portable" => Isa::Portable,
        _ => Isa::Auto,
    })
}

pub fn main(a: BenchArgs) -> Result<()> {
    check(&a)?;
    let report = bench::run(&BenchOptions {
        steps: a.steps,
        warmup: a.warmup,
        rest_steps: a.rest_steps,
        series_avalanches: a.series_avalanches,
        config: silo(&a),
    })?;
    if a.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print!("{}", report.table());
    }
    Ok(())
}

/// The standard silo with the flags applied.
fn silo(a: &BenchArgs) -> crate::config::Config {
    let mut config = BenchOptions::standard_silo();
    let flags = Overrides {
        outlet: Some(a.outlet),
        gravity: Some(a.gravity),
        dt: Some(a.dt),
        seed: Some(a.seed),
        ..Overrides::default()
    };
    flags.apply(&mut config);
    if let Some(skin) = a.skin {
        config.numerics.skin = skin;
    }
    config.numerics.isa = a.isa;
    config
}

/// The counts of steps and avalanches.
fn check(a: &BenchArgs) -> Result<()> {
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
    Ok(())
}
