//! The records of a series: each replica's append-only avalanche log, and
//! the series' `avalanches.csv` and `summary.json` built from the replicas.

use crate::config::Config;
use crate::series::protocol::Replica;
use crate::series::PROVENANCE;
use anyhow::{Context, Result};
use silo_results::io::write_atomic;
use silo_results::layout::replica_log_path;
use silo_results::summary::ContactAtGravity;
use silo_results::{avalanche, Avalanche, SeriesStats, Summary};
use std::io::Write;
use std::path::Path;

/// The append-only log of one replica's avalanches (CSV, a row per
/// avalanche, flushed and synced as each is recorded).
pub struct AvalancheLog {
    file: std::fs::File,
}

/// What [`AvalancheLog::open`] had to mend.
#[derive(Debug, Default, PartialEq)]
pub struct Repair {
    /// The last line had no end (killed while writing it).
    pub torn_line: bool,
    /// Complete rows beyond the checkpoint, dropped (they will be recomputed identically).
    pub extra_rows: usize,
}

impl AvalancheLog {
    /// Open the log of `replica` so that it holds exactly `records` (the
    /// checkpoint's), repairing a torn last line or rows written after it.
    pub fn open(dir: &Path, replica: u32, records: &[Avalanche]) -> Result<(Self, Repair)> {
        let path = replica_log_path(dir, replica);
        let parent = path.parent().expect("log has a folder");
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
        let expected = avalanche::to_csv(records)?;
        let mut repair = Repair::default();
        match std::fs::read(&path) {
            Ok(existing) if existing == expected => {}
            Ok(existing) => {
                repair.torn_line = !existing.is_empty() && !existing.ends_with(b"\n");
                let rows = |b: &[u8]| b.split(|&c| c == b'\n').filter(|l| !l.is_empty()).count();
                repair.extra_rows =
                    rows(&existing).saturating_sub(rows(&expected) + usize::from(repair.torn_line));
                write_atomic(&path, &expected)?;
            }
            Err(_) => write_atomic(&path, &expected)?,
        }
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        Ok((Self { file }, repair))
    }

    /// Append one avalanche, flushed to disk.
    pub fn append(&mut self, a: &Avalanche) -> Result<()> {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(vec![]);
        w.serialize(a)?;
        let row = w.into_inner()?;
        self.file
            .write_all(&row)
            .context("cannot append to the avalanche log")?;
        self.file
            .sync_data()
            .context("cannot sync the avalanche log")?;
        Ok(())
    }
}

/// The contact law of `cfg` at its gravity, as `summary.json` records it.
pub fn contact_at_gravity(cfg: &Config) -> ContactAtGravity {
    let law = cfg.contact_at_gravity();
    let grain_grain = law.head_on(0.5);
    let grain_wall = law.head_on(1.0);
    ContactAtGravity {
        scaling: cfg.contact.scaling.name().into(),
        kn: law.kn,
        kt: law.kt,
        gamma_n: law.gamma_n,
        gamma_t: law.gamma_t,
        softness: cfg.softness(),
        restitution_grain_grain: grain_grain.map(|(e, _)| e),
        contact_time_grain_grain: grain_grain.map(|(_, t)| t),
        restitution_grain_wall: grain_wall.map(|(e, _)| e),
        contact_time_grain_wall: grain_wall.map(|(_, t)| t),
        over_damped: grain_grain.is_none(),
        step_time: law.step_time().value(),
    }
}

/// `config.toml`'s text: the configuration, then, as comments (never read
/// back), the contact law it resolves to at its gravity.
pub fn config_text(cfg: &Config) -> String {
    let c = contact_at_gravity(cfg);
    let pair = |e: Option<f64>, t: Option<f64>| match (e, t) {
        (Some(e), Some(t)) => format!("restitution {e:.4}, t_c = {t:.4e} tau"),
        _ => "over-damped, no rebound".into(),
    };
    format!(
        "{}\n# The contact law at Gamma = {} (contact.scaling = \"{}\"), not read back:\n\
         # k_n = {:e}, k_t = {:e} (m g/d); gamma_n = {:e}, gamma_t = {:e} (m sqrt(g/d)); softness k_n/Gamma = {:e}\n\
         # grain-grain: {}; grain-wall: {}; the step is bounded by {:.4e} tau\n",
        cfg.to_toml().trim_end(),
        cfg.protocol.gravity,
        c.scaling,
        c.kn,
        c.kt,
        c.gamma_n,
        c.gamma_t,
        c.softness,
        pair(c.restitution_grain_grain, c.contact_time_grain_grain),
        pair(c.restitution_grain_wall, c.contact_time_grain_wall),
        c.step_time,
    )
}

/// The summary of the finished replicas of `cfg` (resolved), `wall`
/// seconds of wall time in all.
/// The summary of a finished series: `wall` its wall time, `core` its
/// replicas' running times summed.
pub fn summary(
    cfg: &Config,
    replicas: &[Replica],
    records: &[Avalanche],
    wall: f64,
    core: f64,
) -> Summary {
    let steps: u64 = replicas.iter().map(|r| r.state.silo.world.steps).sum();
    let grain_steps = steps * u64::from(cfg.silo.grains);
    let dt = cfg.dt();
    let per_replica = |f: &dyn Fn(&Replica) -> Option<f64>| {
        replicas
            .iter()
            .map(|r| f(r).unwrap_or(f64::NAN))
            .collect::<Vec<_>>()
    };
    Summary {
        silo_version: PROVENANCE.version.into(),
        git_commit: PROVENANCE.commit.into(),
        outlet: cfg.silo.outlet,
        gravity: cfg.protocol.gravity,
        grains: cfg.silo.grains,
        width: cfg.silo.width,
        seed: cfg.seed,
        replicas: cfg.replicas,
        dt,
        e_rest: cfg.rest_energy(),
        opening_kinetic_energy: per_replica(&|r| r.state.opening_energy),
        opening_mean_kinetic_energy: per_replica(&|r| r.state.opening_mean),
        clog_threshold: per_replica(&|r| Some(r.clog_threshold())),
        outlet_pressure: per_replica(&|r| {
            r.state
                .opening_loads
                .map(|l| l.plug / r.silo.geometry.free_span())
        }),
        bottom_pressure: per_replica(&|r| r.state.opening_loads.map(|l| l.bottom / cfg.silo.width)),
        weight_per_width: f64::from(cfg.silo.grains) * cfg.protocol.gravity / cfg.silo.width,
        clog_window_steps: cfg.window_steps(),
        clog_window_tau: cfg.window_steps() as f64 * dt,
        contact: Some(contact_at_gravity(cfg)),
        transients_excluded: !cfg.protocol.include_transient,
        stats: SeriesStats::of(records, cfg.protocol.include_transient),
        avalanches_recorded: records.len() as u64,
        grains_passed: replicas.iter().map(|r| r.state.total_passages).sum(),
        simulated_tau: replicas.iter().map(|r| r.time()).sum(),
        grain_steps,
        wall_seconds: wall,
        grain_steps_per_second: grain_steps as f64 / wall,
        core_seconds: Some(core),
    }
}

/// A readable table of a summary for the terminal.
pub fn summary_table(s: &Summary) -> String {
    let opt =
        |v: Option<f64>, unit: &str| v.map_or("—".to_string(), |v| format!("{v:.4} {unit}"));
    let exp = s.stats.exponential.as_ref();
    let rows = [
        ("outlet D", format!("{} d", s.outlet)),
        ("gravity Gamma", format!("{} g", s.gravity)),
        ("grains N", s.grains.to_string()),
        ("time step", format!("{:.3e} tau", s.dt)),
        ("E_rest", format!("{:.3e} m g d", s.e_rest)),
        (
            "avalanches",
            format!(
                "{} in statistics ({} recorded, {} of size 0, {} arches not found)",
                s.stats.avalanches,
                s.avalanches_recorded,
                s.stats.zero_avalanches,
                s.stats.arches_not_found
            ),
        ),
        (
            "mean size <s>",
            format!(
                "{:.3} ± {:.3} grains",
                s.stats.mean_size, s.stats.mean_size_sem
            ),
        ),
        ("flow rate Q", opt(s.stats.flow_rate_per_s, "grains/s")),
        (
            "kinetic energy E_k",
            opt(s.stats.kinetic_energy_mm2_s2, "mm²/s²"),
        ),
        (
            "exponential law",
            exp.map_or("—".into(), |e| {
                format!(
                    "p = {:.4}, chi2/dof = {}, p-value = {}",
                    e.p,
                    match (e.chi2, e.dof) {
                        (Some(c), Some(d)) => format!("{c:.2}/{d}"),
                        _ => "too few bins".into(),
                    },
                    e.p_value.map_or("—".into(), |p| format!("{p:.3}"))
                )
            }),
        ),
        (
            "simulated",
            format!(
                "{:.1} tau ({} grains passed)",
                s.simulated_tau, s.grains_passed
            ),
        ),
        (
            "cost",
            format!(
                "{:.3e} grain-steps in {:.1} s ({:.3e} grain-steps/s)",
                s.grain_steps as f64, s.wall_seconds, s.grain_steps_per_second
            ),
        ),
    ];
    rows.iter()
        .map(|(k, v)| format!("  {k:<20} {v}\n"))
        .collect()
}

/// Write the series' `avalanches.csv`, then its `summary.json` (last: with
/// it the folder reads as finished).
pub fn write_results(out: &Path, records: &[Avalanche], summary: &Summary) -> Result<()> {
    use silo_results::layout::{AVALANCHES_FILE, SUMMARY_FILE};
    write_atomic(&out.join(AVALANCHES_FILE), &avalanche::to_csv(records)?)?;
    silo_results::io::write_json(&out.join(SUMMARY_FILE), summary)
}
