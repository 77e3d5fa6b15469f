//! The loads of the clogged pile on the bottom, clog by clog: how much of
//! the weight the side walls carry once grains have flowed past them
//! (Janssen's screening needs friction that the flow has mobilised). The
//! series' own `bottom_pressure` (summary.json) is measured on the settled
//! fill before the outlet first opens, when nothing has yet slid along the
//! walls.
//!
//! ```text
//! cargo run --release --example clog_loads -- CONFIG.toml AVALANCHES > loads.csv
//! ```
//!
//! It runs replica 0 of the configuration (a series folder's `config.toml`
//! gives that series' own trajectory, so the sizes match its
//! `avalanches.csv`) until AVALANCHES avalanches are recorded, transient
//! included, and writes one CSV row per clog to stdout: the avalanche, its
//! size, when it clogged, the load on the bottom per width (m g / d, as in
//! summary.json), the weight per width, and the walls' share
//! `1 - bottom / weight`. A probe, not a series: nothing is written to disk
//! and it cannot be resumed.

mod probe;

use anyhow::{bail, Context, Result};
use silo::series::protocol::{Event, Replica};
use std::io::Write;

fn main() -> std::process::ExitCode {
    probe::exit(run())
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [config, avalanches] = args.as_slice() else {
        bail!("usage: clog_loads CONFIG.toml AVALANCHES");
    };
    let avalanches = probe::positive("AVALANCHES", avalanches)?;
    let cfg = probe::config(config)?;
    let mut replica = Replica::new(&cfg, 0, avalanches)?;
    replica.keep_clogs = true;
    let weight = cfg.silo.grains as f64 * cfg.protocol.gravity / cfg.silo.width;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "avalanche,size,clog_tau,bottom_pressure,weight_per_width,wall_share"
    )?;
    let mut recorded = 0;
    while recorded < avalanches {
        let a = match replica.advance()? {
            Some(Event::Avalanche(a)) => a,
            Some(Event::Finished) => bail!("the replica finished after {recorded} avalanches"),
            _ => continue,
        };
        let clog = replica.last_clog.take().context("kept at the clog")?;
        let bottom = clog.loads.bottom / cfg.silo.width;
        writeln!(
            out,
            "{},{},{},{bottom},{weight},{}",
            a.index,
            a.size,
            a.clog_tau,
            1.0 - bottom / weight
        )?;
        out.flush()?;
        recorded += 1;
        eprintln!(
            "avalanche {} of {avalanches}: {} grains, walls carry {:.1} % of the weight",
            recorded,
            a.size,
            100.0 * (1.0 - bottom / weight)
        );
    }
    Ok(())
}
