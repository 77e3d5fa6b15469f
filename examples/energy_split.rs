//! Where the kinetic energy E_k of the flowing silo lives: how much is the
//! mean flow (the pile's descent, the jet at the outlet) and how much the
//! grains' fluctuations about it, and how much sits near the outlet. E_k of
//! docs/model.md §5 counts every grain inside the silo, so it carries all of
//! these; a series' `kinetic_energy` cannot tell them apart.
//!
//! ```text
//! cargo run --release --example energy_split -- CONFIG.toml AVALANCHES [EVERY [PROFILE.csv]] > split.csv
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
//! stderr the series' duration-weighted shares. With PROFILE, the
//! duration-weighted profile over the height, in bands of 4 d, goes to that
//! CSV file: the grains in each band, their energy, its mean flow (by
//! cells), the energy of the band's mean velocity (the band moving as one:
//! what exceeds it in the mean flow is shear across the width), the band's
//! mean vertical velocity, and the energy a steady uniform descent at the
//! probe's flow rate Q would give the band, `8 Q^2 / n` (the band's n grains
//! crossing its 4 d at Q grains per tau; what the band's flow exceeds it by
//! is the descent's unsteadiness).
//! A probe, not a series: it writes nothing else and cannot be resumed.

mod probe;

use anyhow::{bail, Context, Result};
use silo::series::protocol::{Event, Phase, Replica};
use silo::silo::SiloState;
use std::io::Write;

/// Side of the cells of the mean flow, in diameters.
const CELL: f64 = 2.0;

/// Rows of cells in a band of the profile (4 d).
const BAND_ROWS: usize = 2;

/// A band of the profile in one sample, or summed over samples: its grains,
/// their energy, its mean flow (by cells), the band's momentum (x, y) and
/// the energy of the band's mean velocity, `|P|^2 / 2 n`.
type Band = [f64; 6];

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
    /// The sample's split, and in `profile` (one entry per band of
    /// [`BAND_ROWS`] rows of cells) its grains, energy and mean flow.
    fn split(&mut self, st: &SiloState, outlet_region: f64, profile: &mut Vec<Band>) -> Split {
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
            let band = cell / self.nx / BAND_ROWS;
            if band >= profile.len() {
                profile.resize(band + 1, [0.0; 6]);
            }
            let b = &mut profile[band];
            (b[0], b[1], b[3], b[4]) = (b[0] + 1.0, b[1] + e, b[3] + v[0], b[4] + v[1]);
        }
        s.above = s.total - s.outlet_region;
        let region_rows = (outlet_region / CELL).ceil() as usize;
        let mut region_mean = 0.0;
        for (k, c) in self.sums.iter().enumerate() {
            if c[0] > 0.0 {
                let m = 0.5 * (c[1] * c[1] + c[2] * c[2]) / c[0];
                s.mean_flow += m;
                profile[k / self.nx / BAND_ROWS][2] += m;
                if k / self.nx < region_rows {
                    region_mean += m;
                }
            }
        }
        for b in profile.iter_mut().filter(|b| b[0] > 0.0) {
            b[5] = 0.5 * (b[3] * b[3] + b[4] * b[4]) / b[0];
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
    probe::exit(run())
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (config, avalanches, every, profile_path) = match args.as_slice() {
        [c, a] => (c, a, "100", None),
        [c, a, e] => (c, a, e.as_str(), None),
        [c, a, e, p] => (c, a, e.as_str(), Some(std::path::Path::new(p))),
        _ => bail!("usage: energy_split CONFIG.toml AVALANCHES [EVERY [PROFILE.csv]]"),
    };
    if let Some(p) = profile_path {
        if p.exists() {
            bail!(
                "{}: the profile file exists already; not overwritten",
                p.display()
            );
        }
    }
    let avalanches = probe::positive("AVALANCHES", avalanches)?;
    let every = probe::positive("EVERY", every)?;
    let cfg = probe::config(config)?;
    let outlet_region = 3.0 * cfg.silo.outlet;
    let nx = (cfg.silo.width / CELL).ceil() as usize;
    let mut cells = Cells {
        nx,
        sums: vec![[0.0; 3]; nx * 64],
    };
    // Room for any transient: the probe stops at its own count.
    let mut replica = Replica::new(&cfg, 0, 2 * avalanches + 10)?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "avalanche,size,duration_tau,samples,{}",
        Split::COLUMNS
    )?;
    // This avalanche's samples (their step, split and profile).
    let mut samples: Vec<(u64, Split, Vec<Band>)> = vec![];
    let (mut series, mut weight, mut recorded) = (Split::default(), 0.0, 0);
    let mut profile: Vec<Band> = vec![];
    // The flow rate Q of docs/model.md §5 over the probe's avalanches.
    let (mut grains, mut duration) = (0.0, 0.0);
    while recorded < avalanches {
        match replica.advance()? {
            Some(Event::Avalanche(a)) => {
                let last = a
                    .last_passage_tau
                    .map_or(0, |t| (t / cfg.dt()).round() as u64);
                let kept: Vec<&(u64, Split, Vec<Band>)> =
                    samples.iter().filter(|(step, ..)| *step <= last).collect();
                if !a.transient && !kept.is_empty() {
                    let mut mean = Split::default();
                    let w = 1.0 / kept.len() as f64;
                    kept.iter().for_each(|(_, s, _)| mean.add(s, w));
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
                    for (_, s, p) in &kept {
                        series.add(s, 1.0);
                        if p.len() > profile.len() {
                            profile.resize(p.len(), [0.0; 6]);
                        }
                        for (acc, band) in profile.iter_mut().zip(p) {
                            acc.iter_mut().zip(band).for_each(|(a, b)| *a += b);
                        }
                    }
                    weight += kept.len() as f64;
                    if a.size >= 2 {
                        grains += (a.size - 1) as f64;
                        duration += a.duration_tau;
                    }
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
                let mut p = vec![];
                let split = cells.split(&st.silo, outlet_region, &mut p);
                samples.push((st.silo.world.steps, split, p));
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
    if let (Some(path), true) = (profile_path, weight > 0.0 && duration > 0.0) {
        let q = grains / duration;
        let mut f = std::io::BufWriter::new(
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
        );
        writeln!(
            f,
            "band_bottom,band_top,grains,energy,mean_flow,band_flow,mean_vy,uniform_descent"
        )?;
        for (k, b) in profile.iter().enumerate() {
            let n = b[0] / weight;
            let descent = if n > 0.0 { 8.0 * q * q / n } else { 0.0 };
            let vy = if b[0] > 0.0 { b[4] / b[0] } else { 0.0 };
            let bottom = (k * BAND_ROWS) as f64 * CELL;
            writeln!(
                f,
                "{bottom},{},{n},{},{},{},{vy},{descent}",
                bottom + BAND_ROWS as f64 * CELL,
                b[1] / weight,
                b[2] / weight,
                b[5] / weight,
            )?;
        }
        f.flush()?;
        eprintln!(
            "flow rate Q = {q:.4} grains per tau; profile in {}",
            path.display()
        );
    }
    Ok(())
}
