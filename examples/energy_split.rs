//! Where the kinetic energy E_k of the flowing silo lives: how much is the
//! mean flow (the pile's descent, the jet at the outlet) and how much the
//! grains' fluctuations about it, and how much sits near the outlet. E_k of
//! MODEL.md §5 counts every grain inside the silo, so it carries all of
//! these; a series' `kinetic_energy` cannot tell them apart.
//!
//! ```text
//! cargo run --release --example energy_split -- CONFIG.toml AVALANCHES [EVERY] > split.csv
//! ```
//!
//! It runs replica 0 of the configuration (a series folder's `config.toml`
//! gives that series' own trajectory) until AVALANCHES avalanches past the
//! transient are recorded, and samples the grains inside the silo every
//! EVERY steps (default 100) from the first to the last passage of each
//! avalanche, as E_k is averaged. Each sample is split
//! - by cells of 2 x 2 d: the mean flow `sum_cells n |mean v|^2 / 2` and the
//!   fluctuations, the rest of the energy (a granular temperature; a cell
//!   holds some 4 grains, so this reads it about a quarter low);
//! - by height: below `3 D` above the base (the outlet's region) and above;
//! - the pile's descent alone, `n V^2 / 2` with V the mean velocity of all
//!   grains inside, and the relocated grains still falling.
//!
//! One CSV row per avalanche on stdout, energies averaged over its samples
//! in m g d (reduced units, as `avalanches.csv`'s `kinetic_energy`); on
//! stderr the series' duration-weighted shares. A probe, not a series:
//! nothing is written to disk and it cannot be resumed.

use anyhow::{bail, Context, Result};
use silo::config::Config;
use silo::series::protocol::{Event, Phase, Replica};
use silo::silo::SiloState;
use std::io::Write;

/// Side of the cells of the mean flow, in diameters.
const CELL: f64 = 2.0;

/// One sample's energies (m g d); the order of [`Split::COLUMNS`].
#[derive(Clone, Copy, Debug, Default)]
struct Split {
    total: f64,
    mean_flow: f64,
    fluctuations: f64,
    outlet_region: f64,
    outlet_region_fluctuations: f64,
    above: f64,
    above_fluctuations: f64,
    descent: f64,
    falling: f64,
}

impl Split {
    const COLUMNS: &'static str = "total,mean_flow,fluctuations,outlet_region,outlet_region_fluctuations,above,above_fluctuations,descent,falling";

    fn values(&self) -> [f64; 9] {
        [
            self.total,
            self.mean_flow,
            self.fluctuations,
            self.outlet_region,
            self.outlet_region_fluctuations,
            self.above,
            self.above_fluctuations,
            self.descent,
            self.falling,
        ]
    }

    fn add(&mut self, o: &Split, w: f64) {
        self.total += w * o.total;
        self.mean_flow += w * o.mean_flow;
        self.fluctuations += w * o.fluctuations;
        self.outlet_region += w * o.outlet_region;
        self.outlet_region_fluctuations += w * o.outlet_region_fluctuations;
        self.above += w * o.above;
        self.above_fluctuations += w * o.above_fluctuations;
        self.descent += w * o.descent;
        self.falling += w * o.falling;
    }
}

/// The cells' sums (count, momentum) reused from sample to sample.
struct Cells {
    nx: usize,
    sums: Vec<[f64; 3]>,
}

impl Cells {
    fn split(&mut self, st: &SiloState, outlet_region: f64) -> Split {
        let w = &st.world;
        let mut s = Split::default();
        let (mut n, mut px, mut py) = (0.0, 0.0, 0.0);
        self.sums.iter_mut().for_each(|c| *c = [0.0; 3]);
        for (i, (p, v)) in w.pos.iter().zip(&w.vel).enumerate() {
            if p[1] <= 0.0 {
                continue; // passed the outlet: out of the silo
            }
            let e = 0.5 * (v[0] * v[0] + v[1] * v[1]);
            s.total += e;
            if st.in_flight[i] {
                s.falling += e;
            }
            if p[1] < outlet_region {
                s.outlet_region += e;
            }
            (n, px, py) = (n + 1.0, px + v[0], py + v[1]);
            let cx = ((p[0] / CELL) as usize).min(self.nx - 1);
            let cell = cx + self.nx * (p[1] / CELL) as usize;
            if cell >= self.sums.len() {
                self.sums.resize(cell + self.nx, [0.0; 3]);
            }
            let c = &mut self.sums[cell];
            *c = [c[0] + 1.0, c[1] + v[0], c[2] + v[1]];
        }
        s.above = s.total - s.outlet_region;
        let region_rows = (outlet_region / CELL).ceil() as usize;
        let mut region_mean = 0.0;
        for (k, c) in self.sums.iter().enumerate() {
            if c[0] > 0.0 {
                let m = 0.5 * (c[1] * c[1] + c[2] * c[2]) / c[0];
                s.mean_flow += m;
                if k / self.nx < region_rows {
                    region_mean += m;
                }
            }
        }
        s.fluctuations = s.total - s.mean_flow;
        // The region's cells reach a little above `outlet_region` when it is
        // not a whole number of cells; its energy is counted by centres.
        s.outlet_region_fluctuations = (s.outlet_region - region_mean).max(0.0);
        s.above_fluctuations = s.fluctuations - s.outlet_region_fluctuations;
        if n > 0.0 {
            s.descent = 0.5 * (px * px + py * py) / n;
        }
        s
    }
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (config, avalanches, every) = match args.as_slice() {
        [c, a] => (c, a, "100"),
        [c, a, e] => (c, a, e.as_str()),
        _ => bail!("usage: energy_split CONFIG.toml AVALANCHES [EVERY]"),
    };
    let positive = |what: &str, s: &str| -> Result<u64> {
        s.parse()
            .ok()
            .filter(|&n: &u64| n > 0)
            .with_context(|| format!("{what} must be a positive integer, not {s:?}"))
    };
    let avalanches = positive("AVALANCHES", avalanches)?;
    let every = positive("EVERY", every)?;
    let cfg = Config::from_file(std::path::Path::new(config))?;
    for w in cfg.validate()? {
        eprintln!("warning: {w}");
    }
    let outlet_region = 3.0 * cfg.silo.outlet;
    let nx = (cfg.silo.width / CELL).ceil() as usize;
    let mut cells = Cells {
        nx,
        sums: vec![[0.0; 3]; nx * 64],
    };
    // Room for any transient: the probe stops at its own count.
    let mut replica = Replica::new(&cfg, 0, 2 * avalanches + 10)?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "avalanche,size,duration_tau,samples,{}", Split::COLUMNS)?;
    // This avalanche's samples, with the last passage's step when each was taken.
    let mut samples: Vec<(u64, Split)> = vec![];
    let (mut series, mut weight, mut recorded) = (Split::default(), 0.0, 0);
    while recorded < avalanches {
        match replica.advance()? {
            Some(Event::Avalanche(a)) => {
                let last = a
                    .last_passage_tau
                    .map_or(0, |t| (t / cfg.dt()).round() as u64);
                let kept: Vec<&Split> = samples
                    .iter()
                    .filter(|(step, _)| *step <= last)
                    .map(|(_, s)| s)
                    .collect();
                if !a.transient && !kept.is_empty() {
                    let mut mean = Split::default();
                    let w = 1.0 / kept.len() as f64;
                    kept.iter().for_each(|s| mean.add(s, w));
                    let row: Vec<String> = mean.values().iter().map(|v| v.to_string()).collect();
                    writeln!(
                        out,
                        "{},{},{},{},{}",
                        a.index,
                        a.size,
                        a.duration_tau,
                        kept.len(),
                        row.join(",")
                    )?;
                    out.flush()?;
                    kept.iter().for_each(|s| series.add(s, 1.0));
                    weight += kept.len() as f64;
                    recorded += 1;
                    eprintln!("avalanche {recorded} of {avalanches}: {} grains", a.size);
                }
                samples.clear();
            }
            Some(Event::Finished) => bail!("the replica finished after {recorded} avalanches"),
            _ => {}
        }
        let st = &replica.state;
        if let Phase::Flowing(f) = &st.phase {
            if f.first_step.is_some() && st.silo.world.steps.is_multiple_of(every) {
                samples.push((st.silo.world.steps, cells.split(&st.silo, outlet_region)));
            }
        }
    }
    if weight > 0.0 {
        let t = series.total;
        eprintln!(
            "duration-weighted over {recorded} avalanches: E_k {:.4} m g d; mean flow {:.1} %, fluctuations {:.1} %; below {outlet_region} d {:.1} % (its fluctuations {:.1} %), above {:.1} % (its fluctuations {:.1} %); descent {:.1} %, falling {:.1} %",
            t / weight,
            100.0 * series.mean_flow / t,
            100.0 * series.fluctuations / t,
            100.0 * series.outlet_region / t,
            100.0 * series.outlet_region_fluctuations / t,
            100.0 * series.above / t,
            100.0 * series.above_fluctuations / t,
            100.0 * series.descent / t,
            100.0 * series.falling / t,
        );
    }
    Ok(())
}
