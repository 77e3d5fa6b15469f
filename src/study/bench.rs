//! The standard benchmark (`silo bench`): 630 grains, D = 5, Gamma = 1,
//! dt = 1e-4. It fills, settles and opens the silo, lets the flow develop,
//! then times a fixed number of discharge steps; it also times the rest
//! phase (a settled pile relaxing, most of a series' steps) and a short
//! D = 3 series for avalanches per hour.

use crate::config::Config;
use crate::series::protocol::{Phase, Replica};
use anyhow::Result;
use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Discharge steps timed.
    pub steps: u64,
    /// Steps of flow before timing, so the flow is steady.
    pub warmup: u64,
    /// Rest-phase steps timed.
    pub rest_steps: u64,
    /// Avalanches of the D = 3 series (0: skip it).
    pub series_avalanches: u64,
    /// The silo timed: [`BenchOptions::standard_silo`] unless changed
    /// (its outlet, gravity, seed, `numerics.dt`, skin and isa are reported;
    /// the D = 3 series takes it with its outlet, avalanches and the
    /// scheduled time step).
    pub config: Config,
}

impl BenchOptions {
    /// The standard silo: the default configuration at D = 5, Gamma = 1,
    /// dt = 1e-4, seed 1.
    pub fn standard_silo() -> Config {
        let mut c = Config {
            seed: 1,
            ..Config::default()
        };
        c.silo.outlet = 5.0;
        c.protocol.gravity = 1.0;
        c.numerics.dt = Some(1e-4);
        c
    }
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            steps: 200_000,
            warmup: 50_000,
            rest_steps: 100_000,
            series_avalanches: 3,
            config: Self::standard_silo(),
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub grains: u32,
    pub outlet: f64,
    pub gravity: f64,
    pub dt: f64,
    pub skin: f64,
    pub isa: crate::engine::Isa,
    /// Whether the AVX2 twins of the hot loops ran.
    pub avx2: bool,
    pub steps: u64,
    pub threads: usize,
    pub seconds: f64,
    pub grain_steps_per_second: f64,
    /// The same per second of this thread's CPU time (robust on a loaded machine).
    pub grain_steps_per_cpu_second: f64,
    /// Grains through the outlet per tau over the timed steps.
    pub flow_rate_per_tau: f64,
    pub passages: u64,
    pub neighbour_builds: u64,
    pub candidate_pairs: usize,
    /// Contacts at the end of the timed discharge.
    pub discharge_contacts: usize,
    pub rest_steps: u64,
    /// Contacts of the settled pile whose rest phase is timed.
    pub rest_contacts: usize,
    pub rest_grain_steps_per_second: f64,
    pub rest_grain_steps_per_cpu_second: f64,
    pub series_avalanches: u64,
    pub avalanches_per_hour: Option<f64>,
    /// The series' clogged pile relaxing (one tau or more after an
    /// avalanche's last passage, until the clog is declared).
    pub series_rest: Option<SeriesRest>,
    pub silo_version: String,
    pub git_commit: String,
}

/// The rest phase of the benchmark's series.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SeriesRest {
    pub grain_steps_per_second: f64,
    /// Fraction of the series' steps (fill and settling included) in it.
    pub share_of_steps: f64,
}

/// The benchmark's silo with the outlet `outlet`.
fn bench_config(o: &BenchOptions, outlet: f64) -> Config {
    let mut c = o.config.clone();
    c.silo.outlet = outlet;
    c
}

/// Step a replica until its outlet is open.
fn open(r: &mut Replica) -> Result<()> {
    while matches!(r.state.phase, Phase::Settling { .. }) {
        r.advance()?;
    }
    Ok(())
}

/// Steps the settled pile must have been quiet before the rest phase is
/// timed (20 tau at dt = 1e-4).
const REST_QUIET_STEPS: u64 = 2_000;

/// Contacts (grain–grain and grain–base) of a replica's silo now.
fn contact_count(r: &Replica) -> usize {
    let (mobile, fixed) = r.state.silo.world.contacts();
    mobile.len() + fixed.len()
}

/// Wall and CPU seconds (of this thread) of `n` calls of `step`.
fn timed<E>(
    n: u64,
    mut step: impl FnMut() -> std::result::Result<(), E>,
) -> std::result::Result<(f64, f64), E> {
    let t = Instant::now();
    let cpu = cpu_time::ThreadTime::now();
    for _ in 0..n {
        step()?;
    }
    Ok((t.elapsed().as_secs_f64(), cpu.elapsed().as_secs_f64()))
}

/// The short D = 3 series: avalanches per hour, and its own rest phase (a
/// clogged pile relaxing, from one tau after an avalanche's last passage
/// until the clog is declared). Only those steps are timed one by one (the
/// clock read costs far less than a step), so the series itself runs as it
/// would.
fn series_timing(o: &BenchOptions) -> Result<(f64, SeriesRest)> {
    let mut c = bench_config(o, 3.0);
    c.numerics.dt = None;
    c.avalanches = o.series_avalanches;
    let t = Instant::now();
    let mut s = Replica::new(&c, 0, c.avalanches)?;
    let after = (1.0 / s.silo.params.dt).ceil() as u64;
    let (mut rest_steps, mut rest_secs, mut all_steps) = (0u64, 0.0f64, 0u64);
    while !s.is_finished() {
        let resting = matches!(&s.state.phase, Phase::Flowing(f)
            if f.first_step.is_some() && s.state.silo.world.steps >= f.last_step + after);
        all_steps += 1;
        if resting {
            let t = Instant::now();
            s.advance()?;
            rest_secs += t.elapsed().as_secs_f64();
            rest_steps += 1;
        } else {
            s.advance()?;
        }
    }
    let rest = SeriesRest {
        grain_steps_per_second: (rest_steps * u64::from(c.silo.grains)) as f64
            / rest_secs.max(f64::MIN_POSITIVE),
        share_of_steps: rest_steps as f64 / all_steps.max(1) as f64,
    };
    let per_hour = o.series_avalanches as f64 / (t.elapsed().as_secs_f64() / 3600.0);
    Ok((per_hour, rest))
}

pub fn run(o: &BenchOptions) -> Result<BenchReport> {
    let cfg = o.config.clone();
    cfg.validate()?;
    let grains = cfg.silo.grains;

    // Rest phase: the pile once it has lain quiet on the closed outlet for
    // `REST_QUIET_STEPS`, contacts persisting, almost nothing moving. (Not
    // the first quiet step: the fill starts at rest, so the first steps are
    // quiet while every grain is still in the air.)
    let mut r = Replica::new(&cfg, 0, u64::MAX)?;
    let quiet_enough = REST_QUIET_STEPS.min(cfg.window_steps().saturating_sub(1));
    loop {
        match r.state.phase {
            Phase::Settling { quiet, .. }
                if quiet >= quiet_enough && r.state.silo.world.steps >= REST_QUIET_STEPS =>
            {
                break
            }
            Phase::Settling { .. } => {
                r.advance()?;
            }
            // A clog window shorter than the first REST_QUIET_STEPS steps
            // can open the outlet before the pile is timed: say so rather
            // than stepping through the whole series.
            _ => anyhow::bail!(
                "the outlet opened before the pile lay quiet for {quiet_enough} steps after step {REST_QUIET_STEPS} \
                 ({}): no settled pile to time the rest phase on",
                match cfg.protocol.clog_window_time {
                    Some(t) => format!(
                        "protocol.clog_window_time = {t}: a window of {} steps",
                        cfg.window_steps()
                    ),
                    None => format!("protocol.clog_window = {}", cfg.protocol.clog_window),
                }
            ),
        }
    }
    let rest_contacts = contact_count(&r);
    let (rest_s, rest_cpu_s) = timed(o.rest_steps, || {
        let st = &mut r.state;
        r.silo
            .step(&mut st.silo, st.settled_top, &mut st.rng)
            .map(|_| ())
    })?;
    open(&mut r)?;

    // Discharge.
    for _ in 0..o.warmup {
        r.advance()?;
    }
    let (p0, b0) = (r.state.total_passages, r.state.silo.world.neighbours.builds);
    let (secs, cpu_secs) = timed(o.steps, || r.advance().map(|_| ()))?;
    let passages = r.state.total_passages - p0;
    let discharge_contacts = contact_count(&r);

    let (aph, series_rest) = if o.series_avalanches > 0 {
        let (aph, rest) = series_timing(o)?;
        (Some(aph), Some(rest))
    } else {
        (None, None)
    };
    let (version, commit) = (
        crate::series::PROVENANCE.version,
        crate::series::PROVENANCE.commit,
    );
    Ok(BenchReport {
        grains,
        outlet: cfg.silo.outlet,
        gravity: cfg.protocol.gravity,
        dt: cfg.dt(),
        skin: cfg.numerics.skin,
        isa: cfg.numerics.isa,
        avx2: crate::engine::uses_avx2(cfg.numerics.isa),
        steps: o.steps,
        threads: 1,
        seconds: secs,
        grain_steps_per_second: (o.steps * u64::from(grains)) as f64 / secs,
        grain_steps_per_cpu_second: (o.steps * u64::from(grains)) as f64 / cpu_secs,
        flow_rate_per_tau: passages as f64 / (o.steps as f64 * cfg.dt()),
        passages,
        neighbour_builds: r.state.silo.world.neighbours.builds - b0,
        candidate_pairs: r.state.silo.world.neighbours.pairs.len()
            + r.state.silo.world.neighbours.anchored.len(),
        discharge_contacts,
        rest_steps: o.rest_steps,
        rest_contacts,
        rest_grain_steps_per_second: (o.rest_steps * u64::from(grains)) as f64 / rest_s,
        rest_grain_steps_per_cpu_second: (o.rest_steps * u64::from(grains)) as f64 / rest_cpu_s,
        series_avalanches: o.series_avalanches,
        avalanches_per_hour: aph,
        series_rest,
        silo_version: version.into(),
        git_commit: commit.into(),
    })
}

impl BenchReport {
    pub fn table(&self) -> String {
        format!(
            "silo bench: {} grains, D = {}, Gamma = {}, dt = {:e}, 1 thread, {} code\n  discharge  {:>10.3e} grain-steps/s  ({:.3e} per CPU second; {} steps in {:.2} s, Q = {:.2} grains/tau, {} neighbour builds, {} contacts)\n  rest phase {:>10.3e} grain-steps/s  ({:.3e} per CPU second; {} steps, settled pile of {} contacts)\n  series     {}\n{}",
            self.grains,
            self.outlet,
            self.gravity,
            self.dt,
            if self.avx2 { "AVX2" } else { "portable" },
            self.grain_steps_per_second,
            self.grain_steps_per_cpu_second,
            self.steps,
            self.seconds,
            self.flow_rate_per_tau,
            self.neighbour_builds,
            self.discharge_contacts,
            self.rest_grain_steps_per_second,
            self.rest_grain_steps_per_cpu_second,
            self.rest_steps,
            self.rest_contacts,
            self.avalanches_per_hour.map_or("skipped".into(), |a| format!(
                "{a:.0} avalanches/hour at D = 3, Gamma = 1 ({} avalanches)",
                self.series_avalanches
            )),
            self.series_rest.map_or(String::new(), |r| format!(
                "  series rest {:.3e} grain-steps/s  (clogged pile, from 1 tau after the last passage; {:.0} % of the series' steps)\n",
                r.grain_steps_per_second,
                100.0 * r.share_of_steps
            )),
        )
    }
}
