//! What a run produces while it goes, as plug-ins (after lumol's `Output`):
//! each output says how often it wants to hear from its replica, and the
//! run's schedule calls it then. The series registers the avalanche log and
//! the checkpoints (what resuming needs) and the progress display; callers
//! add their own (pictures, a sweep's progress) through [`MakeOutput`].

use crate::config::Config;
use crate::series::checkpoint;
use crate::series::protocol::{Event, Phase, Replica};
use crate::series::records::AvalancheLog;
use anyhow::Result;
use indicatif::ProgressBar;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// How often an output is called: at every `steps`-th step, at every
/// avalanche recorded, and when `seconds` of wall time have passed since its
/// last call (checked with the run's other periodic checks). Any
/// combination; all `None`/`false`: only [`Output::stop`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Frequency {
    pub steps: Option<u64>,
    pub avalanches: bool,
    pub seconds: Option<f64>,
}

/// One output of one replica.
pub trait Output {
    fn frequency(&self) -> Frequency;

    /// The replica at a time its frequency asks for; `event` is what the
    /// step that just ended did (an avalanche recorded, the outlet opened).
    fn write(&mut self, replica: &Replica, event: Option<&Event>) -> Result<()>;

    /// The replica stops before it is finished (interrupted, stalled, or
    /// another replica failed): what must be written before it goes.
    fn stop(&mut self, _replica: &Replica) -> Result<()> {
        Ok(())
    }

    /// Whether it needs the silo kept at each clog (`Replica::last_clog`).
    fn keeps_clogs(&self) -> bool {
        false
    }
}

/// Makes one replica's output: called with the series folder and the
/// replica as it starts (new or restored).
pub type MakeOutput<'a> = dyn Fn(&Path, &Replica) -> Result<Box<dyn Output + 'a>> + Sync + 'a;

/// Each avalanche appended to `replicas/replica-KKK.csv` as it is recorded.
pub struct Log(pub AvalancheLog);

impl Output for Log {
    fn frequency(&self) -> Frequency {
        Frequency {
            avalanches: true,
            ..Frequency::default()
        }
    }

    fn write(&mut self, _: &Replica, event: Option<&Event>) -> Result<()> {
        match event {
            Some(Event::Avalanche(a)) => self.0.append(a),
            _ => Ok(()),
        }
    }
}

/// The replica's checkpoint: at each avalanche's end, every so many seconds,
/// and when it stops.
pub struct Checkpoints<'a> {
    pub dir: &'a Path,
    pub cfg: &'a Config,
    pub every_s: f64,
    /// Wall time spent on the replica in earlier runs of it, and this
    /// run's start (checkpoints carry the total).
    pub wall_before: f64,
    pub started: Instant,
}

impl Checkpoints<'_> {
    fn save(&self, r: &Replica) -> Result<()> {
        let wall = self.wall_before + self.started.elapsed().as_secs_f64();
        checkpoint::save(self.dir, self.cfg, &r.state, wall).map(|_| ())
    }
}

impl Output for Checkpoints<'_> {
    fn frequency(&self) -> Frequency {
        Frequency {
            avalanches: true,
            seconds: Some(self.every_s),
            ..Frequency::default()
        }
    }

    fn write(&mut self, r: &Replica, _: Option<&Event>) -> Result<()> {
        self.save(r)
    }

    fn stop(&mut self, r: &Replica) -> Result<()> {
        self.save(r)
    }
}

/// The series' progress: the bar (shared by the replicas) moves at each
/// avalanche that counts, and its message gives the grains passed and the
/// time simulated, summed over the replicas, and the longest avalanche under
/// way (its grains and simulated time); `on_avalanche` is told too. An
/// avalanche longer than [`long_avalanche`] allows is warned of on stderr,
/// progress bar or not (once per replica): such a run may never clog, and
/// would otherwise say nothing until `protocol.avalanche_max_tau`.
pub struct Progress<'a> {
    pub bar: ProgressBar,
    pub totals: &'a ProgressTotals,
    pub on_avalanche: &'a (dyn Fn() + Sync),
    /// This replica's steps and passages at the last report.
    pub last: (u64, u64),
    /// This replica has been warned of an avalanche that may never clog.
    pub warned: bool,
}

/// Sums over the replicas for the progress message.
#[derive(Debug, Default)]
pub struct ProgressTotals {
    pub passed: AtomicU64,
    pub steps: AtomicU64,
    /// Simulated time per step, over the replicas: `dt / replicas`.
    pub tau_per_step: f64,
    /// Each replica's avalanche under way, by index: grains passed and
    /// simulated time (tau); `None` while it settles or once it is done.
    pub under_way: Mutex<Vec<Option<(u64, f64)>>>,
    /// Avalanches recorded by the replicas (transients and earlier runs
    /// included), and their grains summed.
    pub recorded: AtomicU64,
    pub recorded_grains: AtomicU64,
}

impl ProgressTotals {
    /// Avalanches of `sizes` recorded.
    pub fn note(&self, sizes: impl Iterator<Item = u64>) {
        let (n, sum) = sizes.fold((0, 0), |(n, s), x| (n + 1, s + x));
        self.recorded.fetch_add(n, Ordering::Relaxed);
        self.recorded_grains.fetch_add(sum, Ordering::Relaxed);
    }
}

/// An avalanche that has let this many times the silo's grains through
/// without clogging may be warned of: each grain has been recycled ten
/// times, ten times more than an avalanche at `D <= 4` needs.
pub const LONG_AVALANCHE: u64 = 10;

/// Or this many times the mean of the avalanches recorded so far, once
/// there are [`MEAN_AFTER`]: the mean avalanche of a wide outlet is itself
/// many times the silo's grains (about 14 at `D = 4.5`, `Gamma = 10`), and
/// an exponential `n(s)` goes beyond 20 means once in `e^20`.
pub const LONG_AGAINST_MEAN: u64 = 20;
pub const MEAN_AFTER: u64 = 4;

/// The grains an avalanche may let through before it is warned of, in a
/// silo of `grains` grains after `recorded` avalanches of `recorded_grains`
/// in all; with the mean it was held against, when it was.
pub fn long_avalanche(grains: usize, recorded: u64, recorded_grains: u64) -> (u64, Option<f64>) {
    let by_silo = LONG_AVALANCHE * grains as u64;
    if recorded < MEAN_AFTER {
        return (by_silo, None);
    }
    let mean = recorded_grains as f64 / recorded as f64;
    let by_mean = LONG_AGAINST_MEAN * recorded_grains / recorded;
    if by_mean > by_silo {
        (by_mean, Some(mean))
    } else {
        (by_silo, None)
    }
}

/// The progress message: `passed` grains and `tau` simulated over the
/// replicas, and the longest avalanche under way (grains, tau), if any.
pub fn progress_message(passed: u64, tau: f64, under_way: Option<(u64, f64)>) -> String {
    let mut m = format!("{passed} grains passed, {tau:.0} tau simulated");
    if let Some((size, t)) = under_way {
        m += &format!("; avalanche under way: {size} grains in {t:.0} tau");
    }
    m
}

/// The warning of an avalanche of replica `replica` that started at
/// `start` tau and has let `size` grains through in `tau` without
/// clogging, in a silo of `grains` grains that gives up after `max_tau`;
/// `mean`: the mean avalanche so far, where the size was held against it.
pub fn long_avalanche_warning(
    replica: u32,
    start: f64,
    size: u64,
    tau: f64,
    grains: usize,
    max_tau: f64,
    mean: Option<f64>,
) -> String {
    let against_mean = mean.map_or(String::new(), |m| {
        format!(
            " and {:.0} times the mean avalanche so far ({m:.0})",
            size as f64 / m
        )
    });
    format!(
        "replica {replica}: the avalanche that started at t = {start:.1} tau has let {size} grains through in {tau:.0} tau without clogging, {} times the silo's {grains}{against_mean}: it may never clog (the outlet may be too wide, or the silo never quiet: with silo.reinjection = \"top\", grains released above a shallow pile keep landing on it and breaking its arches); the run gives up on it at protocol.avalanche_max_tau = {max_tau:.3e} tau (warned once per replica)",
        size / grains.max(1) as u64
    )
}

/// Steps between two progress messages (and the run's periodic checks).
pub const REPORT_EVERY: u64 = 10_000;

impl Output for Progress<'_> {
    fn frequency(&self) -> Frequency {
        Frequency {
            steps: Some(REPORT_EVERY),
            avalanches: true,
            seconds: None,
        }
    }

    fn write(&mut self, r: &Replica, event: Option<&Event>) -> Result<()> {
        if let Some(Event::Avalanche(a)) = event {
            self.totals.note(std::iter::once(a.size));
            if !a.transient || r.params.include_transient {
                self.bar.inc(1);
                (self.on_avalanche)();
            }
        }
        let (steps, passed) = (r.state.silo.world.steps, r.state.total_passages);
        let t = self.totals;
        t.steps.fetch_add(steps - self.last.0, Ordering::Relaxed);
        t.passed.fetch_add(passed - self.last.1, Ordering::Relaxed);
        self.last = (steps, passed);
        let dt = r.silo.params.dt;
        let flow = match &r.state.phase {
            Phase::Flowing(f) => Some(f),
            _ => None,
        };
        let now = flow.map(|f| (f.passages, (steps - f.start_step) as f64 * dt));
        let longest = {
            let mut under_way = t.under_way.lock().unwrap_or_else(|e| e.into_inner());
            let k = r.index() as usize;
            if under_way.len() <= k {
                under_way.resize(k + 1, None);
            }
            under_way[k] = now;
            under_way.iter().flatten().copied().max_by_key(|a| a.0)
        };
        self.bar.set_message(progress_message(
            t.passed.load(Ordering::Relaxed),
            t.steps.load(Ordering::Relaxed) as f64 * t.tau_per_step,
            longest,
        ));
        let grains = r.params.grains;
        if let (Some(f), Some((size, tau))) = (flow, now) {
            let (limit, mean) = long_avalanche(
                grains,
                t.recorded.load(Ordering::Relaxed),
                t.recorded_grains.load(Ordering::Relaxed),
            );
            if !self.warned && size >= limit {
                self.warned = true;
                let warning = long_avalanche_warning(
                    r.index(),
                    f.start_step as f64 * dt,
                    size,
                    tau,
                    grains,
                    r.params.flow_max_steps as f64 * dt,
                    mean,
                );
                // Printed whether the bar is drawn or hidden.
                self.bar.suspend(|| eprintln!("warning: {warning}"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_avalanche_is_held_against_the_silo_or_the_mean_whichever_is_longer() {
        // No history yet, or a few: ten times the silo's 630 grains.
        assert_eq!(long_avalanche(630, 0, 0), (6300, None));
        assert_eq!(long_avalanche(630, 3, 60_000), (6300, None));
        // Small outlets: the silo's bound is the longer.
        assert_eq!(long_avalanche(630, 100, 900), (6300, None));
        // D = 4.5 at Gamma = 10: a mean of 8500 grains, an avalanche of 6352
        // is ordinary; it takes 20 means.
        assert_eq!(long_avalanche(630, 10, 85_000), (170_000, Some(8500.0)));
        let w = long_avalanche_warning(1, 3.0, 200_000, 9000.0, 630, 3.2e4, Some(8500.0));
        assert!(
            w.contains("317 times the silo's 630 and 24 times the mean avalanche so far (8500)"),
            "{w}"
        );
    }

    #[test]
    fn the_progress_message_gives_the_avalanche_under_way() {
        assert_eq!(
            progress_message(1234, 56.4, None),
            "1234 grains passed, 56 tau simulated"
        );
        assert_eq!(
            progress_message(1234, 56.4, Some((800, 301.7))),
            "1234 grains passed, 56 tau simulated; avalanche under way: 800 grains in 302 tau"
        );
    }
}
