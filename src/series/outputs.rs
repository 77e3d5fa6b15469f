//! What a run produces while it goes, as plug-ins (after lumol's `Output`):
//! each output says how often it wants to hear from its replica, and the
//! run's schedule calls it then. The series registers the avalanche log and
//! the checkpoints (what resuming needs) and the progress display; callers
//! add their own (pictures, a sweep's progress) through [`MakeOutput`].

use crate::config::Config;
use crate::series::checkpoint;
use crate::series::protocol::{Event, Replica};
use crate::series::records::AvalancheLog;
use anyhow::Result;
use indicatif::ProgressBar;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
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
    /// Wall time spent on the replica in earlier sessions, and this
    /// session's start (checkpoints carry the total).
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
/// time simulated, summed over the replicas; `on_avalanche` is told too.
pub struct Progress<'a> {
    pub bar: ProgressBar,
    pub totals: &'a ProgressTotals,
    pub on_avalanche: &'a (dyn Fn() + Sync),
    /// This replica's steps and passages at the last report.
    pub last: (u64, u64),
}

/// Sums over the replicas for the progress message.
#[derive(Debug, Default)]
pub struct ProgressTotals {
    pub passed: AtomicU64,
    pub steps: AtomicU64,
    /// Simulated time per step, over the replicas: `dt / replicas`.
    pub tau_per_step: f64,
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
        self.bar.set_message(format!(
            "{} grains passed, {:.0} tau simulated",
            t.passed.load(Ordering::Relaxed),
            t.steps.load(Ordering::Relaxed) as f64 * t.tau_per_step
        ));
        Ok(())
    }
}
