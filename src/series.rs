//! A clogging series: `replicas` independent silos run in parallel, their
//! avalanches pooled in replica order, the statistics, and the result files.
//!
//! Replica `k` records `share(k)` avalanches with its own seed derived from
//! the series seed, so a series is byte-identical for any number of threads.

use crate::checkpoint::{self, AvalancheLog};
use crate::config::Config;
use crate::protocol::{Avalanche, Event, Replica};
use crate::stats::SeriesStats;
use crate::visual::{self, VtkOutput};
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

pub const CONFIG_FILE: &str = "config.toml";
pub const AVALANCHES_FILE: &str = "avalanches.csv";
pub const SUMMARY_FILE: &str = "summary.json";
pub const PROVENANCE_FILE: &str = "provenance.json";
/// Every file a series writes into its folder.
pub const SERIES_FILES: [&str; 4] = [CONFIG_FILE, AVALANCHES_FILE, SUMMARY_FILE, PROVENANCE_FILE];
/// Every folder a series writes into its folder (checkpoints, per-replica
/// logs, pictures).
pub const SERIES_DIRS: [&str; 4] = ["checkpoint", "replicas", "snapshots", "vtk"];

/// The version of `silo` and the commit it was built from.
pub fn provenance() -> (&'static str, &'static str) {
    (env!("CARGO_PKG_VERSION"), env!("SILO_GIT_COMMIT"))
}

/// How to run a series (what does not change its results).
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Draw a progress bar on a terminal.
    pub progress: bool,
    /// Worker threads (0: one per replica, up to the cores).
    pub threads: usize,
    /// Write a ParaView frame every this many steps (`DIR/vtk/`).
    pub vtk_every: Option<u64>,
    /// Write a PNG and SVG snapshot of each clog (`DIR/snapshots/`).
    pub snapshot_clogs: bool,
    /// Continue from the checkpoints in the output directory.
    pub resume: bool,
    /// Wall-time interval between checkpoints (one is also taken at each avalanche's end).
    pub checkpoint_every_s: f64,
    /// Set by a signal handler: checkpoint and stop.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Stop with the checkpoints when a replica has recorded no avalanche
    /// (nor opened its outlet) for this many seconds of wall time; `None`:
    /// never. Changes no result: the run resumes bit for bit.
    pub stall_after_s: Option<f64>,
}

/// A replica made no progress for [`RunOptions::stall_after_s`]: the run
/// stopped after writing its checkpoints.
#[derive(Debug, thiserror::Error)]
#[error("no progress for {seconds} s of wall time: replica {replica} has recorded no avalanche since t = {since_tau:.1} tau (now t = {now_tau:.1} tau); stopped with its checkpoints")]
pub struct Stalled {
    pub replica: u32,
    pub seconds: f64,
    pub since_tau: f64,
    pub now_tau: f64,
}

/// Another replica failed: this one wrote its checkpoint and stopped.
#[derive(Debug, thiserror::Error)]
#[error("stopped with its checkpoint because another replica failed")]
struct Stopped;

/// The run was stopped by a signal after writing its checkpoints.
#[derive(Debug, thiserror::Error)]
#[error("interrupted: checkpoints written")]
pub struct Interrupted;

impl RunOptions {
    /// Results only: no progress bar, no pictures.
    pub fn quiet(threads: usize) -> Self {
        Self {
            progress: false,
            threads,
            vtk_every: None,
            snapshot_clogs: false,
            resume: false,
            checkpoint_every_s: 60.0,
            interrupt: None,
            stall_after_s: None,
        }
    }
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub silo_version: String,
    pub git_commit: String,
    pub outlet: f64,
    pub gravity: f64,
    pub grains: u32,
    pub width: f64,
    pub seed: u64,
    pub replicas: u32,
    pub dt: f64,
    /// `E_rest` (m g d).
    pub e_rest: f64,
    /// Kinetic energy measured when each replica's outlet opened (m g d).
    pub opening_kinetic_energy: Vec<f64>,
    /// Each replica's mean kinetic energy over the quiet window that opened
    /// its outlet (m g d): the clog threshold under `rest_energy = "opening"`.
    pub opening_mean_kinetic_energy: Vec<f64>,
    /// The threshold each replica's clogs were detected against (m g d).
    pub clog_threshold: Vec<f64>,
    /// Pressure on the closed outlet of each replica's settled pile: the
    /// vertical load on the plug over the outlet's free span (m g / d).
    pub outlet_pressure: Vec<f64>,
    /// Mean pressure on the bottom of each settled pile: the load on base
    /// and plug over the width (m g / d).
    pub bottom_pressure: Vec<f64>,
    /// The weight of the grains over the width, `N Gamma / W` (m g / d): the
    /// bottom pressure if the walls carry nothing.
    pub weight_per_width: f64,
    pub clog_window_steps: u64,
    pub clog_window_tau: f64,
    pub transients_excluded: bool,
    #[serde(flatten)]
    pub stats: SeriesStats,
    /// Every avalanche recorded, transients included.
    pub avalanches_recorded: u64,
    pub grains_passed: u64,
    pub simulated_tau: f64,
    pub grain_steps: u64,
    pub wall_seconds: f64,
    pub grain_steps_per_second: f64,
}

/// What a finished series gives back.
pub struct SeriesResult {
    pub records: Vec<Avalanche>,
    pub summary: Summary,
}

/// Avalanches of replica `k` out of `n` for `total`: as even as possible,
/// the first replicas taking the remainder.
pub fn share(total: u64, replicas: u32, k: u32) -> u64 {
    let r = u64::from(replicas);
    total / r + u64::from(u64::from(k) < total % r)
}

/// Check that `dir` can take results: absent or empty, unless overwriting.
pub fn prepare_out_dir(dir: &Path, overwrite: bool) -> Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            bail!("output {} exists and is not a directory", dir.display());
        }
        let non_empty = std::fs::read_dir(dir)
            .with_context(|| format!("cannot read output directory {}", dir.display()))?
            .next()
            .is_some();
        if non_empty && !overwrite {
            bail!(
                "output directory {} is not empty: refusing to overwrite results (pass --overwrite, or choose another --out)",
                dir.display()
            );
        }
        if non_empty {
            remove_results(dir)?;
        }
    } else {
        let parent = dir
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !parent.is_dir() {
            bail!(
                "cannot create output directory {}: parent {} does not exist",
                dir.display(),
                parent.display()
            );
        }
        std::fs::create_dir(dir)
            .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    }
    Ok(())
}

/// Whether `dir` holds a finished series (its `summary.json`).
pub fn has_results(dir: &Path) -> bool {
    dir.join(SUMMARY_FILE).exists()
}

/// Remove every file a series writes in `dir`, before anything new is
/// written: `summary.json` first (so that an interruption never leaves a
/// folder that reads as finished), the other result files, the replicas'
/// checkpoints and logs, the `snapshots/` and `vtk/` folders. An overwrite
/// interrupted at any point leaves no old result beside the new
/// `config.toml`. Other files are left alone.
pub fn remove_results(dir: &Path) -> Result<()> {
    let mut names = vec![SUMMARY_FILE];
    names.extend(SERIES_FILES.iter().filter(|n| **n != SUMMARY_FILE));
    for name in names {
        for f in [dir.join(name), dir.join(name).with_extension("tmp")] {
            match std::fs::remove_file(&f) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(e).with_context(|| {
                        format!(
                            "cannot remove the old result {} to overwrite it",
                            f.display()
                        )
                    })
                }
            }
        }
    }
    // The old run's checkpoints and logs (other files there are left
    // alone), and its pictures.
    for (sub, ext) in [("checkpoint", "bin"), ("replicas", "csv")] {
        let Ok(entries) = std::fs::read_dir(dir.join(sub)) else {
            continue;
        };
        for f in entries.flatten().map(|e| e.path()) {
            let ours = f.extension().is_some_and(|x| x == ext)
                && f.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("replica-"));
            if ours {
                std::fs::remove_file(&f).with_context(|| {
                    format!(
                        "cannot remove the old result {} to overwrite it",
                        f.display()
                    )
                })?;
            }
        }
    }
    for name in ["snapshots", "vtk"] {
        let d = dir.join(name);
        if d.is_dir() {
            std::fs::remove_dir_all(&d).with_context(|| {
                format!(
                    "cannot remove the old results in {} to overwrite them",
                    d.display()
                )
            })?;
        }
    }
    Ok(())
}

/// Write `bytes` to `path` atomically: a temporary file, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("cannot write {}", path.display()))
}

/// The avalanche table as CSV text (header and one row per avalanche).
pub fn avalanches_csv(records: &[Avalanche]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(vec![]);
    if records.is_empty() {
        w.write_record(AVALANCHE_COLUMNS)?;
    }
    for r in records {
        w.serialize(r)?;
    }
    Ok(w.into_inner()?)
}

/// Columns of `avalanches.csv`, in order.
pub const AVALANCHE_COLUMNS: [&str; 21] = [
    "replica",
    "index",
    "size",
    "transient",
    "arch_found",
    "start_tau",
    "first_passage_tau",
    "last_passage_tau",
    "duration_tau",
    "duration_s",
    "clog_tau",
    "flow_rate_per_tau",
    "flow_rate_per_s",
    "kinetic_energy",
    "kinetic_energy_mm2_s2",
    "rotational_energy",
    "rotational_energy_mm2_s2",
    "pile_energy",
    "pile_energy_mm2_s2",
    "arch_grains",
    "removed_grains",
];

/// Run the series of `cfg` into `out` (already prepared).
pub fn run_series(cfg: &Config, out: &Path, opts: &RunOptions) -> Result<SeriesResult> {
    run_series_observed(cfg, out, opts, &|| {})
}

/// [`run_series`], calling `on_avalanche` whenever an avalanche that counts
/// towards the target is recorded, so that a caller running many series (a
/// sweep) can keep its own progress display.
pub fn run_series_observed(
    cfg: &Config,
    out: &Path,
    opts: &RunOptions,
    on_avalanche: &(dyn Fn() + Sync),
) -> Result<SeriesResult> {
    let cfg = cfg.resolved();
    if opts.resume {
        if out.join(SUMMARY_FILE).exists() {
            bail!(
                "{} holds a finished series (summary.json exists): nothing to resume",
                out.display()
            );
        }
    } else {
        write_atomic(&out.join(CONFIG_FILE), cfg.to_toml().as_bytes())?;
    }
    write_provenance(out)?;
    let started = Instant::now();

    let bar = if opts.progress {
        ProgressBar::with_draw_target(Some(cfg.avalanches), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} avalanches  {msg}  ({per_sec}, ETA {eta})",
        )
        .expect("valid template"),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(250));
    let passed = AtomicU64::new(0);
    let sim_steps = AtomicU64::new(0);
    let dt = cfg.dt();
    let report_every = 10_000;
    let snapshot_opts = silo_render::RenderOptions::clogged(900, 1200);

    let threads = if opts.threads == 0 {
        (cfg.replicas as usize).min(std::thread::available_parallelism().map_or(1, |n| n.get()))
    } else {
        opts.threads
    };
    let failed = AtomicBool::new(false);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start worker threads")?;
    let replicas: Vec<Result<(Replica, f64)>> = pool.install(|| {
        (0..cfg.replicas)
            .into_par_iter()
            .map(|k| {
                let share = share(cfg.avalanches, cfg.replicas, k);
                let restored = if opts.resume { checkpoint::load(out, &cfg, k)? } else { None };
                let (mut replica, wall_before) = match restored {
                    Some(l) => {
                        if let Some(w) = &l.unverified {
                            eprintln!("warning: {w}");
                        }
                        (Replica::restore(&cfg, l.state)?, l.wall_seconds)
                    }
                    None => (Replica::new(&cfg, k, share)?, 0.0),
                };
                replica.keep_clogs = opts.snapshot_clogs;
                let (mut log, repair) = AvalancheLog::open(out, k, &replica.records)?;
                if repair.torn_line || repair.extra_rows > 0 {
                    eprintln!(
                        "replica {k}: repaired its avalanche log (torn last line: {}, rows after the checkpoint dropped: {})",
                        repair.torn_line, repair.extra_rows
                    );
                }
                bar.inc(replica.counted());
                let mut vtk = opts
                    .vtk_every
                    .map(|n| VtkOutput::new(out, k, n))
                    .transpose()?;
                let (mut last_steps, mut last_passed) = (replica.silo.world.steps, replica.total_passages);
                let started_here = Instant::now();
                let mut last_checkpoint = Instant::now();
                let (mut last_progress, mut progress_tau) = (Instant::now(), replica.silo.time());
                let wall = || wall_before + started_here.elapsed().as_secs_f64();
                let ran = replica.run(|r, event| {
                    if let Some(v) = vtk.as_mut() {
                        v.on_step(r)?;
                    }
                    if matches!(event, Some(Event::Avalanche(_) | Event::Opened { .. })) {
                        (last_progress, progress_tau) = (Instant::now(), r.silo.time());
                    }
                    if let Some(Event::Avalanche(a)) = event {
                        log.append(a)?;
                        checkpoint::save(out, &cfg, r.state(), wall())?;
                        last_checkpoint = Instant::now();
                        if !a.transient || cfg.protocol.include_transient {
                            bar.inc(1);
                            on_avalanche();
                        }
                        if let Some(c) = &r.last_clog {
                            visual::clog_snapshot(out, r, c, &snapshot_opts)?;
                        }
                    }
                    let steps = r.silo.world.steps;
                    if event.is_none() && !steps.is_multiple_of(report_every) {
                        return Ok(());
                    }
                    if opts.interrupt.as_ref().is_some_and(|f| f.load(Ordering::Relaxed)) {
                        checkpoint::save(out, &cfg, r.state(), wall())?;
                        return Err(Interrupted.into());
                    }
                    if failed.load(Ordering::Relaxed) {
                        checkpoint::save(out, &cfg, r.state(), wall())?;
                        return Err(Stopped.into());
                    }
                    if let Some(limit) = opts.stall_after_s {
                        if last_progress.elapsed().as_secs_f64() >= limit {
                            checkpoint::save(out, &cfg, r.state(), wall())?;
                            return Err(Stalled {
                                replica: r.index,
                                seconds: limit,
                                since_tau: progress_tau,
                                now_tau: r.silo.time(),
                            }
                            .into());
                        }
                    }
                    if last_checkpoint.elapsed().as_secs_f64() >= opts.checkpoint_every_s {
                        checkpoint::save(out, &cfg, r.state(), wall())?;
                        last_checkpoint = Instant::now();
                    }
                    sim_steps.fetch_add(steps - last_steps, Ordering::Relaxed);
                    passed.fetch_add(r.total_passages - last_passed, Ordering::Relaxed);
                    (last_steps, last_passed) = (steps, r.total_passages);
                    bar.set_message(format!(
                        "{} grains passed, {:.0} tau simulated",
                        passed.load(Ordering::Relaxed),
                        sim_steps.load(Ordering::Relaxed) as f64 * dt / f64::from(cfg.replicas)
                    ));
                    Ok(())
                });
                if ran.is_err() {
                    // The others checkpoint and stop: the run ends with this error.
                    failed.store(true, Ordering::Relaxed);
                }
                ran?;
                Ok((replica, wall_before))
            })
            .collect()
    });
    bar.finish_and_clear();
    // The error to report: a replica's own failure (the first, in replica
    // order) over the stops it caused in the others.
    if let Some(e) = replicas.iter().position(|r| {
        r.as_ref()
            .is_err_and(|e| e.downcast_ref::<Stopped>().is_none())
    }) {
        let mut replicas = replicas;
        return Err(replicas.swap_remove(e).err().expect("an error"));
    }
    let replicas = replicas.into_iter().collect::<Result<Vec<_>, _>>()?;
    // Wall time of the series: this session plus the longest earlier one.
    let before = replicas.iter().map(|r| r.1).fold(0.0, f64::max);
    let replicas: Vec<Replica> = replicas.into_iter().map(|r| r.0).collect();
    let wall = before + started.elapsed().as_secs_f64();

    let records: Vec<Avalanche> = replicas
        .iter()
        .flat_map(|r| r.records.iter().cloned())
        .collect();
    let stats = SeriesStats::of(&records, cfg.protocol.include_transient);
    let steps: u64 = replicas.iter().map(|r| r.silo.world.steps).sum();
    let grain_steps = steps * u64::from(cfg.silo.grains);
    let (version, commit) = provenance();
    let summary = Summary {
        silo_version: version.into(),
        git_commit: commit.into(),
        outlet: cfg.silo.outlet,
        gravity: cfg.protocol.gravity,
        grains: cfg.silo.grains,
        width: cfg.silo.width,
        seed: cfg.seed,
        replicas: cfg.replicas,
        dt,
        e_rest: cfg.rest_energy(),
        opening_kinetic_energy: replicas
            .iter()
            .map(|r| r.opening_energy.unwrap_or(f64::NAN))
            .collect(),
        opening_mean_kinetic_energy: replicas
            .iter()
            .map(|r| r.opening_mean.unwrap_or(f64::NAN))
            .collect(),
        clog_threshold: replicas.iter().map(|r| r.clog_threshold()).collect(),
        outlet_pressure: replicas
            .iter()
            .map(|r| {
                r.opening_loads
                    .map_or(f64::NAN, |l| l.plug / r.silo.geometry.free_span())
            })
            .collect(),
        bottom_pressure: replicas
            .iter()
            .map(|r| {
                r.opening_loads
                    .map_or(f64::NAN, |l| l.bottom / cfg.silo.width)
            })
            .collect(),
        weight_per_width: f64::from(cfg.silo.grains) * cfg.protocol.gravity / cfg.silo.width,
        clog_window_steps: cfg.protocol.clog_window,
        clog_window_tau: cfg.protocol.clog_window as f64 * dt,
        transients_excluded: !cfg.protocol.include_transient,
        stats,
        avalanches_recorded: records.len() as u64,
        grains_passed: replicas.iter().map(|r| r.total_passages).sum(),
        simulated_tau: replicas.iter().map(|r| r.silo.time()).sum(),
        grain_steps,
        wall_seconds: wall,
        grain_steps_per_second: grain_steps as f64 / wall,
    };
    write_atomic(&out.join(AVALANCHES_FILE), &avalanches_csv(&records)?)?;
    write_atomic(
        &out.join(SUMMARY_FILE),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    // The series is complete: its checkpoints have served.
    let _ = std::fs::remove_dir_all(out.join("checkpoint"));
    Ok(SeriesResult { records, summary })
}

/// `provenance.json`: the version and commit of `silo` that wrote the
/// folder, and the command line (appended to on each resume).
fn write_provenance(out: &Path) -> Result<()> {
    let path = out.join(PROVENANCE_FILE);
    let mut runs: Vec<serde_json::Value> = std::fs::read(&path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or_default();
    let (version, commit) = provenance();
    runs.push(serde_json::json!({
        "silo_version": version,
        "git_commit": commit,
        "command": std::env::args().collect::<Vec<_>>(),
        "started_unix_s": std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs()),
    }));
    write_atomic(
        &path,
        (serde_json::to_string_pretty(&runs)? + "\n").as_bytes(),
    )
}

/// A default output directory under `./runs/` that does not exist yet.
pub fn fresh_run_dir(cfg: &Config) -> PathBuf {
    let base = format!(
        "runs/D{}_G{}_seed{}",
        cfg.silo.outlet, cfg.protocol.gravity, cfg.seed
    );
    let mut dir = PathBuf::from(&base);
    let mut k = 2;
    while dir.exists() {
        dir = PathBuf::from(format!("{base}_{k}"));
        k += 1;
    }
    dir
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_add_up() {
        for total in [1, 7, 100] {
            for r in 1..=7u32.min(total as u32) {
                let sum: u64 = (0..r).map(|k| share(total, r, k)).sum();
                assert_eq!(sum, total);
            }
        }
    }
}
