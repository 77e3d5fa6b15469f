//! How deep the grains overlap, phase by phase: the fill and its settling,
//! then each avalanche until its clog. The guard of every run stops a
//! series when an overlap passes 0.1 d (`silo::silo::MAX_OVERLAP`); this
//! probe measures how far below that limit a configuration stays, so a
//! softer grain or a stronger gravity can be judged before a campaign.
//!
//! ```text
//! cargo run --release --example overlaps -- CONFIG.toml AVALANCHES > overlaps.csv
//! ```
//!
//! It runs replica 0 of the configuration (a series folder's `config.toml`
//! gives that series' own trajectory) until AVALANCHES avalanches are
//! recorded, transient included, looking at every step. It writes one CSV
//! row per phase to stdout: the phase (`fill` or `avalanche`), the
//! avalanche's index, the deepest overlap of the phase (d), with what
//! (`grain` or `base`), when (tau), the softness k_n d / (m Gamma g), and
//! the estimate of the phase's deepest overlap before the run
//! (`Config::fill_impact` for the fill, `Config::reinjection_impact` for
//! an avalanche under `silo.reinjection = "top"`; empty otherwise).
//! If the guard stops the run, the rows so far are written, the last one
//! the phase that failed, and the probe exits non-zero with the guard's
//! error. A probe, not a series: nothing is written to disk.

mod probe;

use anyhow::{bail, Result};
use silo::series::protocol::{Event, Replica};
use silo::silo::{Overlap, Partner};
use std::io::Write;

fn main() -> std::process::ExitCode {
    probe::exit(run())
}

/// The deepest overlap of one phase and when it happened.
#[derive(Default)]
struct Deepest {
    depth: f64,
    partner: &'static str,
    tau: f64,
}

impl Deepest {
    fn see(&mut self, o: Option<Overlap>, tau: f64) {
        if let Some(o) = o.filter(|o| o.depth > self.depth) {
            self.depth = o.depth;
            self.partner = match o.partner {
                Partner::Grain(_) => "grain",
                Partner::Base(_) => "base",
            };
            self.tau = tau;
        }
    }
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [config, avalanches] = args.as_slice() else {
        bail!("usage: overlaps CONFIG.toml AVALANCHES");
    };
    let avalanches = probe::positive("AVALANCHES", avalanches)?;
    let cfg = probe::config(config)?;
    let mut replica = Replica::new(&cfg, 0, avalanches)?;
    let softness = replica.silo.params.softness();
    let fill_estimate = cfg.fill_impact().overlap.to_string();
    let reinjection_estimate = cfg
        .reinjection_impact()
        .map_or(String::new(), |i| i.overlap.to_string());
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "phase,avalanche,deepest_overlap,partner,at_tau,softness,estimated"
    )?;
    let (mut phase, mut index) = ("fill", 0);
    let mut deepest = Deepest::default();
    let row = |out: &mut std::io::StdoutLock, phase: &str, index: u32, d: &Deepest| {
        let estimate = if phase == "fill" {
            &fill_estimate
        } else {
            &reinjection_estimate
        };
        writeln!(
            out,
            "{phase},{index},{},{},{},{softness},{estimate}",
            d.depth, d.partner, d.tau
        )
        .and_then(|()| out.flush())
    };
    let mut recorded = 0;
    while recorded < avalanches {
        let event = match replica.advance() {
            Ok(event) => event,
            Err(e) => {
                row(&mut out, phase, index, &deepest)?;
                return Err(e.into());
            }
        };
        deepest.see(
            replica.silo.deepest_overlap(&replica.state.silo),
            replica.time(),
        );
        match event {
            Some(Event::Opened { .. }) => {
                row(&mut out, phase, index, &deepest)?;
                eprintln!("fill: deepest overlap {:.4} d", deepest.depth);
                (phase, deepest) = ("avalanche", Deepest::default());
            }
            Some(Event::Avalanche(a)) => {
                row(&mut out, phase, a.index, &deepest)?;
                recorded += 1;
                eprintln!(
                    "avalanche {recorded} of {avalanches}: {} grains, deepest overlap {:.4} d",
                    a.size, deepest.depth
                );
                index = a.index + 1;
                deepest = Deepest::default();
            }
            Some(Event::Finished) => bail!("the replica finished after {recorded} avalanches"),
            None => {}
        }
    }
    Ok(())
}
