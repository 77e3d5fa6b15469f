//! A clogging series: `replicas` independent silos run in parallel, their
//! avalanches pooled in replica order, the statistics, and the result files.
//!
//! Replica `k` records `share(k)` avalanches with its own seed derived from
//! the series seed, so a series is byte-identical for any number of threads.
//!
//! - [`protocol`]: one replica's clogging protocol (params, state, step);
//! - [`outputs`]: what a run writes while it goes, as plug-ins;
//! - [`checkpoint`]: a replica's state on disk, to resume bit for bit;
//! - [`records`]: the avalanche logs, `avalanches.csv` and `summary.json`;
//! - [`folder`]: preparing, overwriting and naming a series folder;
//! - [`seeds`]: every generator's seed from the user's one;
//! - [`turns`]: the order in which series sharing a pool queue their fills.
//!
//! Each replica runs one schedule (`ReplicaRun::replica`): advance the protocol
//! one step, call the outputs that are due, then the periodic checks
//! (interrupt, another replica's failure, a stall).

pub mod checkpoint;
pub mod folder;
pub mod outputs;
pub mod protocol;
pub mod records;
pub mod seeds;
pub mod turns;

pub use folder::{
    fresh_run_dir, has_results, parent_folder, prepare_out_dir, remove_results, why_not_a_directory,
};
pub use records::summary_table;
pub use silo_results::layout::{
    AVALANCHES_FILE, CONFIG_FILE, PROVENANCE_FILE, SERIES_DIRS, SERIES_FILES, SUMMARY_FILE,
};
pub use silo_results::Summary;

use crate::config::Config;
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use outputs::{Frequency, MakeOutput, Output, ProgressTotals, REPORT_EVERY};
use protocol::{Avalanche, Event, Replica};
use records::AvalancheLog;
use silo_results::io::{append_provenance, write_atomic, Provenance};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The version of `silo` and the commit it was built from, for every file
/// that records who wrote it.
pub const PROVENANCE: Provenance = Provenance {
    version: env!("CARGO_PKG_VERSION"),
    commit: env!("SILO_GIT_COMMIT"),
};

/// How to run a series (what does not change its results).
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Draw a progress bar on a terminal.
    pub progress: bool,
    /// Worker threads (0: one per replica, up to the cores).
    pub threads: usize,
    /// Run the replicas on this pool instead of one of `threads` of the
    /// series' own: several series then share its cores, and a core that
    /// one of them leaves takes a waiting replica of another.
    pub pool: Option<Arc<rayon::ThreadPool>>,
    /// Queue the replicas on the shared pool in this turn: after those of
    /// the series before it, so that the pool runs them in that order.
    pub turn: Option<Arc<turns::Turn>>,
    /// Told of each fill as it is queued; what it returns is held until the
    /// fill takes a core (so that a sweep's status can tell fills that wait).
    pub on_queued: Option<OnQueued>,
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

/// A hook told of each fill (replica) as it is queued: what it returns is
/// dropped when the fill takes a core. It changes no result.
#[derive(Clone)]
pub struct OnQueued(pub Arc<dyn Fn(u32) -> Box<dyn Send> + Send + Sync>);

impl std::fmt::Debug for OnQueued {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("OnQueued")
    }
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
    /// Results only: no progress bar.
    pub fn quiet(threads: usize) -> Self {
        Self {
            progress: false,
            threads,
            pool: None,
            turn: None,
            on_queued: None,
            resume: false,
            checkpoint_every_s: 60.0,
            interrupt: None,
            stall_after_s: None,
        }
    }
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

/// Run the series of `cfg` into `out` (already prepared), with the
/// standard outputs: avalanche logs, checkpoints, progress.
pub fn run_series(cfg: &Config, out: &Path, opts: &RunOptions) -> Result<SeriesResult> {
    run_series_with(cfg, out, opts, &|| {}, &[])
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
    run_series_with(cfg, out, opts, on_avalanche, &[])
}

/// [`run_series_observed`] with more outputs per replica (`extra`, after the
/// standard ones, in order).
pub fn run_series_with(
    cfg: &Config,
    out: &Path,
    opts: &RunOptions,
    on_avalanche: &(dyn Fn() + Sync),
    extra: &[&MakeOutput],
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
        write_atomic(
            &out.join(CONFIG_FILE),
            records::config_text(&cfg).as_bytes(),
        )?;
    }
    append_provenance(out, PROVENANCE)?;
    let started = Instant::now();

    let bar = progress_bar(opts.progress, cfg.avalanches);
    let totals = ProgressTotals {
        tau_per_step: cfg.dt() / f64::from(cfg.replicas),
        ..ProgressTotals::default()
    };
    let threads = if opts.threads == 0 {
        (cfg.replicas as usize).min(std::thread::available_parallelism().map_or(1, |n| n.get()))
    } else {
        opts.threads
    };
    let failed = AtomicBool::new(false);
    let own;
    let pool = match &opts.pool {
        Some(shared) => shared.as_ref(),
        None => {
            own = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .context("cannot start worker threads")?;
            &own
        }
    };
    let run = ReplicaRun {
        cfg: &cfg,
        out,
        opts,
        failed: &failed,
    };
    let one = |k: u32| -> Result<(Replica, f64, f64)> {
        let (replica, wall_before) = run.start(k)?;
        bar.inc(replica.counted());
        totals.note(replica.state.records.iter().map(|a| a.size));
        let mut more: Vec<Box<dyn Output + '_>> = vec![Box::new(outputs::Progress {
            bar: bar.clone(),
            totals: &totals,
            on_avalanche,
            last: (replica.state.silo.world.steps, replica.state.total_passages),
            warned: false,
        })];
        for make in extra {
            more.push(make(out, &replica)?);
        }
        let ran = run.replica(replica, wall_before, more);
        if ran.is_err() {
            // The others checkpoint and stop: the run ends with this error.
            failed.store(true, Ordering::Relaxed);
        }
        ran
    };
    // Each replica is a job of its own, queued in order from this thread
    // (which waits, running none): a pool thread that ends one takes the
    // next queued, of this series or of another sharing the pool. (A
    // parallel iterator would nest: a thread waiting for its half takes
    // another series' replicas and holds this series' end until they end.)
    // The pool takes jobs queued from outside it first in, first out; with
    // a turn (a sweep's), they are queued after the series before it.
    let mut slots: Vec<Option<Result<(Replica, f64, f64)>>> =
        (0..cfg.replicas).map(|_| None).collect();
    // Queued from now (the turn included) until each takes a core.
    let queued: Vec<Option<Box<dyn Send>>> = (0..cfg.replicas)
        .map(|k| opts.on_queued.as_ref().map(|q| (q.0)(k)))
        .collect();
    pool.in_place_scope(|scope| {
        let _in_turn = opts.turn.as_deref().map(turns::Turn::wait);
        for ((k, slot), queued) in (0..cfg.replicas).zip(slots.iter_mut()).zip(queued) {
            let one = &one;
            scope.spawn(move |_| {
                drop(queued);
                *slot = Some(one(k))
            });
        }
    });
    let replicas: Vec<Result<(Replica, f64, f64)>> = slots
        .into_iter()
        .map(|r| r.expect("every replica's job ran"))
        .collect();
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
    // Wall time of the series: this run plus the longest earlier one. Its
    // cost: every replica's running time, earlier runs included.
    let before = replicas.iter().map(|r| r.1).fold(0.0, f64::max);
    let core: f64 = replicas.iter().map(|r| r.2).sum();
    let replicas: Vec<Replica> = replicas.into_iter().map(|r| r.0).collect();
    let wall = before + started.elapsed().as_secs_f64();

    let records: Vec<Avalanche> = replicas
        .iter()
        .flat_map(|r| r.state.records.iter().cloned())
        .collect();
    let summary = records::summary(&cfg, &replicas, &records, wall, core);
    records::write_results(out, &records, &summary)?;
    // The series is complete: its checkpoints have served.
    let _ = std::fs::remove_dir_all(out.join(silo_results::layout::CHECKPOINT_DIR));
    Ok(SeriesResult { records, summary })
}

fn progress_bar(shown: bool, avalanches: u64) -> ProgressBar {
    let bar = if shown {
        ProgressBar::with_draw_target(Some(avalanches), ProgressDrawTarget::stderr())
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
    bar
}

/// What every replica of one run shares.
struct ReplicaRun<'a> {
    cfg: &'a Config,
    out: &'a Path,
    opts: &'a RunOptions,
    /// Set when a replica fails: the others checkpoint and stop.
    failed: &'a AtomicBool,
}

/// An output with its frequency and the time of its last call.
struct Registered<'a> {
    output: Box<dyn Output + 'a>,
    frequency: Frequency,
    last: Instant,
}

impl Registered<'_> {
    /// Whether it is due after a step: its step count, an avalanche, or
    /// (at the periodic checks only) its seconds.
    fn due(&self, steps: u64, event: Option<&Event>, checking: bool) -> bool {
        let f = self.frequency;
        f.steps.is_some_and(|n| steps.is_multiple_of(n))
            || (f.avalanches && matches!(event, Some(Event::Avalanche(_))))
            || (checking
                && f.seconds
                    .is_some_and(|s| self.last.elapsed().as_secs_f64() >= s))
    }
}

impl<'a> ReplicaRun<'a> {
    /// Replica `k`: restored from its checkpoint when resuming and there is
    /// one, new otherwise; with the wall time it has had before.
    fn start(&self, k: u32) -> Result<(Replica, f64)> {
        let cfg = self.cfg;
        let restored = if self.opts.resume {
            checkpoint::load(self.out, cfg, k)?
        } else {
            None
        };
        Ok(match restored {
            Some(l) => {
                if let Some(w) = &l.unverified {
                    eprintln!("warning: {w}");
                }
                (Replica::restore(cfg, l.state), l.wall_seconds)
            }
            None => (
                Replica::new(cfg, k, share(cfg.avalanches, cfg.replicas, k))?,
                0.0,
            ),
        })
    }

    /// The schedule of one replica: advance one step, call the outputs that
    /// are due, then (at events and every [`REPORT_EVERY`] steps) the
    /// checks that may stop it; until it holds its avalanches. Returns it
    /// with its running time before this run and in all.
    fn replica<'o>(
        &self,
        mut replica: Replica,
        wall_before: f64,
        more: Vec<Box<dyn Output + 'o>>,
    ) -> Result<(Replica, f64, f64)>
    where
        'a: 'o,
    {
        let k = replica.index();
        let started = Instant::now();
        let (log, repair) = AvalancheLog::open(self.out, k, &replica.state.records)?;
        if repair.torn_line || repair.extra_rows > 0 {
            eprintln!(
                "replica {k}: repaired its avalanche log (torn last line: {}, rows after the checkpoint dropped: {})",
                repair.torn_line, repair.extra_rows
            );
        }
        let mut outputs: Vec<Box<dyn Output + 'o>> = vec![
            Box::new(outputs::Log(log)),
            Box::new(outputs::Checkpoints {
                dir: self.out,
                cfg: self.cfg,
                every_s: self.opts.checkpoint_every_s,
                wall_before,
                started: Instant::now(),
            }),
        ];
        outputs.extend(more);
        replica.keep_clogs = outputs.iter().any(|o| o.keeps_clogs());
        let mut outputs: Vec<Registered> = outputs
            .into_iter()
            .map(|output| Registered {
                frequency: output.frequency(),
                output,
                last: Instant::now(),
            })
            .collect();
        let mut watch = Watch::new(&replica);
        while !replica.is_finished() {
            let event = replica.advance()?;
            let steps = replica.state.silo.world.steps;
            let checking = event.is_some() || steps.is_multiple_of(REPORT_EVERY);
            for o in outputs.iter_mut() {
                if o.due(steps, event.as_ref(), checking) {
                    o.output.write(&replica, event.as_ref())?;
                    o.last = Instant::now();
                }
            }
            if !checking {
                continue;
            }
            watch.saw(&replica, event.as_ref());
            if let Some(why) = self.stop_reason(&replica, &watch) {
                for o in outputs.iter_mut() {
                    o.output.stop(&replica)?;
                }
                return Err(why);
            }
        }
        let total = wall_before + started.elapsed().as_secs_f64();
        Ok((replica, wall_before, total))
    }

    /// Why the replica must stop now, if it must: a signal, another
    /// replica's failure, or no progress for `stall_after_s`.
    fn stop_reason(&self, r: &Replica, watch: &Watch) -> Option<anyhow::Error> {
        let opts = self.opts;
        if opts
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
        {
            return Some(Interrupted.into());
        }
        if self.failed.load(Ordering::Relaxed) {
            return Some(Stopped.into());
        }
        let limit = opts.stall_after_s?;
        (watch.since.elapsed().as_secs_f64() >= limit).then(|| {
            Stalled {
                replica: r.index(),
                seconds: limit,
                since_tau: watch.since_tau,
                now_tau: r.time(),
            }
            .into()
        })
    }
}

/// When the replica last made progress (recorded an avalanche or opened its
/// outlet), in wall time and simulated time.
struct Watch {
    since: Instant,
    since_tau: f64,
}

impl Watch {
    fn new(r: &Replica) -> Self {
        Self {
            since: Instant::now(),
            since_tau: r.time(),
        }
    }

    fn saw(&mut self, r: &Replica, event: Option<&Event>) {
        if matches!(event, Some(Event::Avalanche(_) | Event::Opened { .. })) {
            *self = Self::new(r);
        }
    }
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
