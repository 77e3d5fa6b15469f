//! `silo sweep status DIR`: where every series of a sweep stands (done,
//! running, failed with the log to read, to do), for a SLURM sweep or a
//! local one.

use super::cost::CostPlan;
use super::lock::{self, lock_path};
use super::plan::{SeriesSpec, SweepPlan, PARTIAL_SUFFIX, PLAN_FILE};
use super::slurm::{
    failure_note, hostname, log_path, queued_tasks, read_record, squeue_state, unix_now, Attempt,
    TaskRecord, SBATCH_FILE,
};
use super::SUMMARY_FILE;
use crate::config::Config;
use crate::series::checkpoint;
use anyhow::{Context, Result};
use silo_results::layout::replica_log_path;
use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};

/// Where a series of a sweep stands.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskState {
    /// Its folder holds `summary.json`.
    Done {
        job: Option<String>,
        host: Option<String>,
    },
    /// An attempt is running now (a SLURM task, or a local sweep holding
    /// the series' lock); `partial`: how far it has come.
    Running {
        job: Option<String>,
        host: String,
        since: u64,
        partial: Option<Partial>,
        /// Its fills that a local sweep has queued on its cores but that
        /// wait for one, behind the fills of earlier series.
        waiting: u32,
    },
    /// The last attempt failed or was interrupted (cancelled, out of time or
    /// memory, node lost); `log` is the file to read.
    Failed {
        why: String,
        job: Option<String>,
        log: Option<PathBuf>,
    },
    /// Not run yet (or a local sweep's unfinished `.partial` folder is there:
    /// `partial` says how far its replicas have come); `queued`: the job it
    /// waits in; `held`: a running sweep leaves it for later (`--hold`).
    ToDo {
        queued: Option<String>,
        partial: Option<Partial>,
        held: bool,
    },
}

/// How far an unfinished series' `.partial` folder has come.
#[derive(Clone, Debug, PartialEq)]
pub struct Partial {
    /// Avalanches its replicas have recorded (transients not counted).
    pub recorded: u64,
    /// Wall time its replicas' checkpoints have spent, summed over the
    /// replicas (`None` where a checkpoint cannot be read).
    pub wall_seconds: Option<f64>,
}

impl Partial {
    /// `R of N avalanches recorded`, with the time spent and, at that rate,
    /// the time still to go.
    fn describe(&self, avalanches: u64, replicas: u32) -> String {
        let mut d = format!("{} of {avalanches} avalanches recorded", self.recorded);
        if let Some(w) = self.wall_seconds.filter(|w| *w > 0.0) {
            let summed = if replicas > 1 {
                ", summed over its replicas"
            } else {
                ""
            };
            d += &format!(" in {}", hours(w));
            if self.recorded > 0 {
                let left = avalanches.saturating_sub(self.recorded) as f64;
                d += &format!(
                    " (about {} more at that rate{summed})",
                    hours(w / self.recorded as f64 * left)
                );
            } else if replicas > 1 {
                d += summed;
            }
        }
        d
    }
}

/// Seconds as hours, or minutes below one hour, or seconds below one minute.
fn hours(s: f64) -> String {
    if s < 60.0 {
        format!("{s:.0} s")
    } else if s < 3600.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// One series in [`Status`].
#[derive(Clone, Debug)]
pub struct SeriesStatus {
    /// Its task index.
    pub index: usize,
    pub folder: String,
    pub outlet: f64,
    pub gravity: f64,
    /// Avalanches the series records when finished.
    pub avalanches: u64,
    /// Replicas it runs.
    pub replicas: u32,
    pub state: TaskState,
}

/// `job J on HOST`, as much of it as is known.
fn job_on(job: &Option<String>, host: &Option<String>) -> String {
    let mut d = vec![];
    if let Some(j) = job {
        d.push(format!("job {j}"));
    }
    if let Some(h) = host {
        d.push(format!("on {h}"));
    }
    d.join(" ")
}

impl SeriesStatus {
    /// The state column of the table and its detail, now.
    pub fn state_and_detail_now(&self) -> (&'static str, String) {
        self.state_and_detail(unix_now())
    }

    /// The state column of the table and its detail, at unix time `now`.
    fn state_and_detail(&self, now: u64) -> (&'static str, String) {
        match &self.state {
            TaskState::Done { job, host } => ("done", job_on(job, host)),
            TaskState::Running {
                job,
                host,
                since,
                partial,
                waiting,
            } => (
                "running",
                format!(
                    "{} for {}{}{}",
                    job_on(job, &Some(host.clone())),
                    hours(now.saturating_sub(*since) as f64),
                    match *waiting {
                        0 => String::new(),
                        w if w >= self.replicas => format!(
                            ", its {w} fills waiting for a core (queued behind earlier series')"
                        ),
                        w => format!(", {w} of {} fills waiting for a core", self.replicas),
                    },
                    partial.as_ref().map_or(String::new(), |p| format!(
                        ": {}",
                        p.describe(self.avalanches, self.replicas)
                    ))
                ),
            ),
            TaskState::Failed { why, log, .. } => (
                "FAILED",
                match log {
                    Some(l) => format!("{why}; read {}", l.display()),
                    None => why.clone(),
                },
            ),
            TaskState::ToDo {
                queued,
                partial,
                held,
            } => (
                "to do",
                match (queued, partial, held) {
                    (Some(j), _, _) => format!("queued in job {j}"),
                    (None, Some(p), held) => format!(
                        "{}{PARTIAL_SUFFIX}: {}; {}",
                        self.folder,
                        p.describe(self.avalanches, self.replicas),
                        if *held {
                            "held back by a running sweep (--hold): a run without the hold continues it"
                        } else {
                            "interrupted (no sweep holds its lock): running the sweep again continues it"
                        }
                    ),
                    (None, None, true) => "held back by a running sweep (--hold)".into(),
                    (None, None, false) => String::new(),
                },
            ),
        }
    }
}

/// `silo sweep status DIR`.
#[derive(Clone, Debug)]
pub struct Status {
    pub dir: PathBuf,
    /// The sweep's plan, as its `sweep.toml` says.
    pub plan: SweepPlan,
    pub series: Vec<SeriesStatus>,
}

impl Status {
    /// `(done, running, failed, to do)`.
    pub fn counts(&self) -> (usize, usize, usize, usize) {
        let mut c = (0, 0, 0, 0);
        for s in &self.series {
            match s.state {
                TaskState::Done { .. } => c.0 += 1,
                TaskState::Running { .. } => c.1 += 1,
                TaskState::Failed { .. } => c.2 += 1,
                TaskState::ToDo { .. } => c.3 += 1,
            }
        }
        c
    }

    /// Every series finished.
    pub fn all_done(&self) -> bool {
        self.counts().0 == self.series.len()
    }

    /// A readable table for the terminal.
    pub fn table(&self) -> String {
        let (done, running, failed, todo) = self.counts();
        let mut s = format!(
            "sweep {}: {} series: {done} done, {running} running, {failed} failed, {todo} to do\n",
            self.dir.display(),
            self.series.len()
        );
        let width = self
            .series
            .iter()
            .map(|r| r.folder.len())
            .max()
            .unwrap_or(6)
            .max(6);
        s += &format!(
            "  {:>4}  {:<width$}  {:<7}  detail\n",
            "task", "series", "state"
        );
        let now = unix_now();
        for r in &self.series {
            let (state, detail) = r.state_and_detail(now);
            let line = format!(
                "  {:>4}  {:<width$}  {:<7}  {detail}",
                r.index, r.folder, state
            );
            s += line.trim_end();
            s.push('\n');
        }
        if failed + todo > 0 && self.dir.join(SBATCH_FILE).is_file() {
            s += &format!(
                "resubmit the unfinished: silo sweep --grid {} --out {} --slurm --submit\n",
                self.dir.join(PLAN_FILE).display(),
                self.dir.display()
            );
        }
        s
    }
}

/// What the unfinished series of a sweep still cost, by a [`CostPlan`] of
/// the sweep's own plan (its avalanches and fills as they are).
#[derive(Clone, Debug, PartialEq)]
pub struct Left {
    /// Core-hours in all: each unfinished series' planned cost, less the
    /// share of its avalanches already recorded.
    pub core_hours: f64,
    /// The unfinished series the model could cost.
    pub series: usize,
    /// The unfinished series it could not (no expected size).
    pub uncosted: usize,
    /// The unfinished series that costs most, and its core-hours: on one
    /// core, the least wall time the sweep still needs.
    pub longest: Option<(String, f64)>,
    /// The fills of that series: the most cores it can use at once.
    pub longest_fills: u32,
    /// Series the model was fitted to.
    pub fitted: usize,
    /// The cores of this machine, where the sweep runs here (not under
    /// SLURM): the line then gives the wall hours left on them.
    pub cores: Option<usize>,
    pub results: PathBuf,
}

impl Left {
    /// The wall hours left on `cores` cores, as a sweep with `--jobs
    /// cores` shares them ([`super::cost::wall_hours`]).
    pub fn wall_hours(&self, cores: usize) -> f64 {
        let longest = self.longest.as_ref().map_or(0.0, |l| l.1);
        super::cost::wall_hours(self.core_hours, longest, self.longest_fills, cores)
    }

    /// One line for the end of the status table.
    pub fn line(&self) -> String {
        if self.series + self.uncosted == 0 {
            return String::new();
        }
        let mut s = format!(
            "left, by the cost model ({} finished series of {}): about {:.1} core-hours over {} series",
            self.fitted,
            self.results.display(),
            self.core_hours,
            self.series
        );
        if let Some((folder, h)) = &self.longest {
            s += &format!("; the costliest: {folder}, {h:.1} core-hours");
        }
        if let Some(cores) = self.cores {
            s += &format!(
                "; here, on {cores} cores, about {:.1} wall hours",
                self.wall_hours(cores)
            );
        }
        if self.uncosted > 0 {
            s += &format!("; {} more it cannot cost", self.uncosted);
        }
        s + "\n"
    }
}

impl Status {
    /// What the unfinished series still cost, by `cost`: the cost plan of
    /// this sweep's plan, in the same order (`plan_cost` of its
    /// `sweep.toml` without targets).
    pub fn left(&self, cost: &CostPlan) -> Left {
        let mut left = Left {
            core_hours: 0.0,
            series: 0,
            uncosted: 0,
            longest: None,
            longest_fills: 1,
            cores: None,
            fitted: cost.model.map_or(0, |m| m.series),
            results: cost.results.clone(),
        };
        for (st, point) in self.series.iter().zip(&cost.points) {
            let partial = match &st.state {
                TaskState::Done { .. } => continue,
                TaskState::Running { partial, .. } | TaskState::ToDo { partial, .. } => partial,
                TaskState::Failed { .. } => &None,
            };
            let Some(full) = point.core_hours else {
                left.uncosted += 1;
                continue;
            };
            let recorded = partial.as_ref().map_or(0, |p| p.recorded);
            let share = 1.0 - (recorded as f64 / st.avalanches.max(1) as f64).min(1.0);
            let h = full * share;
            left.core_hours += h;
            left.series += 1;
            if left.longest.as_ref().is_none_or(|(_, m)| h > *m) {
                left.longest = Some((st.folder.clone(), h));
                left.longest_fills = st.replicas.max(1);
            }
        }
        left
    }
}

/// Whether the attempt `r` of task `index` still runs: its lock is held, or
/// (where locks do not reach across nodes) squeue says its job runs.
fn still_running(dir: &Path, folder: &str, r: &TaskRecord) -> bool {
    let squeue_alive = || {
        r.job.as_deref().and_then(squeue_state).map(|s| {
            matches!(
                s.as_str(),
                "RUNNING" | "COMPLETING" | "CONFIGURING" | "SUSPENDED" | "STOPPED"
            )
        })
    };
    let lock = match File::open(lock_path(dir, folder)) {
        Ok(f) => f,
        Err(_) => return squeue_alive().unwrap_or(false),
    };
    match lock.try_lock_shared() {
        Err(TryLockError::WouldBlock) => true,
        Ok(()) => squeue_alive().unwrap_or(false),
        Err(TryLockError::Error(_)) => squeue_alive().unwrap_or_else(|| {
            if r.host == hostname() {
                Path::new(&format!("/proc/{}", r.pid)).exists()
            } else {
                true
            }
        }),
    }
}

/// Where every series of the sweep in `dir` stands (a local sweep's folder
/// works too).
pub fn status(dir: &Path) -> Result<Status> {
    let dir = dir
        .canonicalize()
        .with_context(|| format!("sweep folder {} not found", dir.display()))?;
    let (plan, _) = SweepPlan::from_toml_file(&dir.join(PLAN_FILE))?;
    let queued = queued_tasks(&dir);
    let mut series = vec![];
    for (index, spec) in plan.series()?.into_iter().enumerate() {
        let state = task_state(&dir, index, &spec, queued.get(&index));
        series.push(SeriesStatus {
            index,
            folder: spec.folder,
            outlet: spec.outlet,
            gravity: spec.gravity,
            avalanches: spec.config.avalanches,
            replicas: spec.config.replicas,
            state,
        });
    }
    Ok(Status { dir, plan, series })
}

/// Where the series `index` (`spec`) of the sweep in `dir` stands:
/// finished if it has its summary; else as its task's record says, checked
/// against its lock and squeue; `queued` in the job it waits in.
fn task_state(dir: &Path, index: usize, spec: &SeriesSpec, queued: Option<&String>) -> TaskState {
    let folder = &spec.folder;
    let record = read_record(dir, index);
    let log = Some(log_path(dir, index)).filter(|l| l.is_file());
    let progress = || {
        let partial = dir.join(format!("{folder}{PARTIAL_SUFFIX}"));
        recorded(&partial, spec.config.replicas).map(|recorded| Partial {
            recorded,
            wall_seconds: wall_seconds(&partial, &spec.config),
        })
    };
    let to_do = || TaskState::ToDo {
        queued: queued.cloned(),
        partial: progress(),
        held: lock::is_held(dir, folder),
    };
    if dir.join(folder).join(SUMMARY_FILE).is_file() {
        return TaskState::Done {
            job: record.as_ref().and_then(|r| r.job.clone()),
            host: record.as_ref().map(|r| r.host.clone()),
        };
    }
    match record {
        Some(r) if r.state == Attempt::Running && still_running(dir, folder, &r) => {
            TaskState::Running {
                job: r.job,
                host: r.host,
                since: r.started,
                partial: progress(),
                waiting: 0,
            }
        }
        _ if queued.is_some() => to_do(),
        Some(r) if r.state == Attempt::Running => TaskState::Failed {
            why: format!(
                "interrupted (cancelled, over its time limit or memory, or its node failed){}, started on {}",
                r.job.as_ref().map_or(String::new(), |j| format!(" in job {j}")),
                r.host
            ),
            job: r.job,
            log,
        },
        // A failure is the last word unless a new attempt holds the lock.
        Some(r) if r.state == Attempt::Failed && lock::holder(dir, folder).is_none() => {
            TaskState::Failed {
                why: r.error.unwrap_or_else(|| "failed".into()),
                job: r.job,
                log,
            }
        }
        // A local sweep keeps no record while it runs: its lock says it
        // does. (Or "done" without a summary: the series was moved away
        // since.)
        _ => match lock::holder(dir, folder) {
            Some(h) => TaskState::Running {
                job: None,
                host: format!("{} (pid {})", h.host, h.pid),
                since: h.since,
                partial: progress(),
                waiting: lock::waiting_fills(dir, folder, spec.config.replicas),
            },
            // No record here (another machine, a fresh clone): the note the
            // failure left in the series' folder.
            None => match std::fs::read_to_string(failure_note(dir, folder)) {
                Ok(why) => TaskState::Failed {
                    why: why.trim_end().to_string(),
                    job: None,
                    log,
                },
                Err(_) => to_do(),
            },
        },
    }
}

/// The wall time the replicas' checkpoints in an unfinished series folder
/// have spent, summed (0 for a replica without one yet); `None` if one
/// cannot be read (status only reports it: resuming is what judges it).
fn wall_seconds(partial: &Path, cfg: &Config) -> Option<f64> {
    (0..cfg.replicas)
        .map(|k| match checkpoint::load(partial, cfg, k) {
            Ok(Some(c)) => Some(c.wall_seconds),
            Ok(None) => Some(0.0),
            Err(_) => None,
        })
        .sum()
}

/// The avalanches an unfinished series folder's replicas have recorded so
/// far (each replica's log, its first, transient avalanche not counted, as
/// the series does not count it); `None` when there is no such folder.
fn recorded(partial: &Path, replicas: u32) -> Option<u64> {
    if !partial.is_dir() {
        return None;
    }
    let in_log = |k: u32| -> u64 {
        let Ok(text) = std::fs::read_to_string(replica_log_path(partial, k)) else {
            return 0;
        };
        let mut lines = text.lines();
        let transient = lines
            .next()
            .and_then(|h| h.split(',').position(|c| c == "transient"));
        lines
            .filter(|l| transient.is_none_or(|t| l.split(',').nth(t) == Some("false")))
            .count() as u64
    };
    Some((0..replicas).map(in_log).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unfinished_series_tells_the_time_spent_and_the_time_to_go_at_its_rate() {
        let p = |recorded, wall_seconds| Partial {
            recorded,
            wall_seconds,
        };
        assert_eq!(
            p(25, Some(1800.0)).describe(100, 1),
            "25 of 100 avalanches recorded in 30 min (about 1.5 h more at that rate)"
        );
        assert_eq!(
            p(30, Some(7200.0)).describe(300, 2),
            "30 of 300 avalanches recorded in 2.0 h (about 18.0 h more at that rate, summed over its replicas)"
        );
        assert_eq!(
            p(0, Some(120.0)).describe(100, 1),
            "0 of 100 avalanches recorded in 2 min"
        );
        for unknown in [None, Some(0.0)] {
            assert_eq!(
                p(7, unknown).describe(100, 1),
                "7 of 100 avalanches recorded"
            );
        }
    }

    #[test]
    fn what_is_left_is_the_unfinished_series_cost_less_what_their_checkpoints_hold() {
        use crate::study::cost::{CostModel, PlannedPoint, SizeSource};
        let partial = |recorded| {
            Some(Partial {
                recorded,
                wall_seconds: None,
            })
        };
        let states = [
            TaskState::Done {
                job: None,
                host: None,
            },
            TaskState::ToDo {
                queued: None,
                partial: partial(25),
                held: false,
            },
            TaskState::Running {
                job: None,
                host: "here".into(),
                since: 0,
                partial: partial(90),
                waiting: 0,
            },
            TaskState::ToDo {
                queued: None,
                partial: None,
                held: false,
            },
            TaskState::Failed {
                why: "killed".into(),
                job: None,
                log: None,
            },
            TaskState::ToDo {
                queued: None,
                partial: None,
                held: false,
            },
        ];
        let hours = [Some(5.0), Some(2.0), Some(10.0), Some(1.5), Some(0.5), None];
        let folder = |i: usize| format!("series/D{i}_G1");
        let status = Status {
            dir: PathBuf::from("sweep"),
            plan: SweepPlan::default(),
            series: states
                .into_iter()
                .enumerate()
                .map(|(index, state)| SeriesStatus {
                    index,
                    folder: folder(index),
                    outlet: index as f64,
                    gravity: 1.0,
                    avalanches: 100,
                    replicas: 4,
                    state,
                })
                .collect(),
        };
        let point = |i: usize, core_hours| PlannedPoint {
            folder: folder(i),
            outlet: i as f64,
            gravity: 1.0,
            dt: 1e-4,
            steps_per_contact: 20.0,
            mean_size: None,
            source: SizeSource::Pilot,
            grain_steps_per_avalanche: None,
            core_seconds_per_avalanche: None,
            target: None,
            avalanches: Some(100),
            fills: Some(4),
            core_hours,
        };
        let cost = CostPlan {
            points: hours
                .iter()
                .enumerate()
                .map(|(i, h)| point(i, *h))
                .collect(),
            model: Some(CostModel {
                per_fall: 1.0,
                per_avalanche: 1.0,
                per_grain: 1.0,
                rate: 1e7,
                series: 7,
            }),
            spread: (0.1, 0),
            results: PathBuf::from("runs"),
            measured: 7,
        };
        let left = status.left(&cost);
        // Done: nothing. A quarter and nine tenths recorded: the rest of
        // theirs. Not begun, or failed (to be run again): all of it.
        let expected = 2.0 * 0.75 + 10.0 * 0.1 + 1.5 + 0.5;
        assert!((left.core_hours - expected).abs() < 1e-12, "{left:?}");
        assert_eq!((left.series, left.uncosted), (4, 1));
        assert_eq!(
            left.longest,
            Some((folder(1), 1.5)),
            "the first of the largest"
        );
        assert_eq!(
            left.line(),
            "left, by the cost model (7 finished series of runs): about 4.5 core-hours over 4 series; \
             the costliest: series/D1_G1, 1.5 core-hours; 1 more it cannot cost\n"
        );
        // On 2 cores: the core-hours over them.
        assert!((left.wall_hours(2) - 2.25).abs() < 1e-12);
        let here = Left {
            cores: Some(2),
            ..left.clone()
        };
        assert!(
            here.line()
                .contains("; here, on 2 cores, about 2.2 wall hours; 1 more"),
            "{}",
            here.line()
        );
        // A costly series of 4 fills: on 16 cores it is what takes longest,
        // over its 4.
        let costly = Left {
            core_hours: 10.0,
            longest: Some((folder(0), 8.0)),
            longest_fills: 4,
            ..left
        };
        assert!((costly.wall_hours(2) - 5.0).abs() < 1e-12);
        assert!((costly.wall_hours(16) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_running_series_says_how_many_of_its_fills_wait_for_a_core() {
        let running = |waiting| SeriesStatus {
            index: 0,
            folder: "series/D5_G1".into(),
            outlet: 5.0,
            gravity: 1.0,
            avalanches: 40,
            replicas: 4,
            state: TaskState::Running {
                job: None,
                host: "vm (pid 7)".into(),
                since: 1000,
                partial: None,
                waiting,
            },
        };
        let detail = |waiting| running(waiting).state_and_detail(1000 + 300).1;
        assert_eq!(detail(0), "on vm (pid 7) for 5 min");
        assert_eq!(
            detail(2),
            "on vm (pid 7) for 5 min, 2 of 4 fills waiting for a core"
        );
        assert_eq!(
            detail(4),
            "on vm (pid 7) for 5 min, its 4 fills waiting for a core (queued behind earlier series')"
        );
    }

    #[test]
    fn an_unfinished_series_counts_its_replicas_avalanches_without_the_transient_ones() {
        let tmp = tempfile::tempdir().unwrap();
        let partial = tmp.path().join("D3_G1.partial");
        assert_eq!(recorded(&partial, 2), None, "no folder");
        std::fs::create_dir_all(partial.join("replicas")).unwrap();
        assert_eq!(recorded(&partial, 2), Some(0), "no log yet");
        let header = "replica,index,size,transient,arch_found";
        std::fs::write(
            replica_log_path(&partial, 0),
            format!("{header}\n0,0,8,true,true\n0,1,13,false,true\n0,2,4,false,true\n"),
        )
        .unwrap();
        std::fs::write(
            replica_log_path(&partial, 1),
            format!("{header}\n1,0,3,true,true\n1,1,21,false,true\n"),
        )
        .unwrap();
        assert_eq!(recorded(&partial, 2), Some(3));
        assert_eq!(recorded(&partial, 1), Some(2), "only the plan's replicas");
    }
}
