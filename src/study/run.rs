//! Running a sweep's series here: every unfinished series of the plan
//! (`--jobs` at a time, slowest first, one progress bar), interrupted ones
//! continued from their checkpoints before any new one starts, a failing
//! one recorded while the others go on; or one series alone, as a SLURM
//! task runs it.

use super::folder::{prepare_series, prepare_sweep_dir, series_paths, State};
use super::lock;
use super::plan::{SeriesSpec, SweepPlan};
use super::report::{Outcome, SeriesReport, SweepReport};
use super::RunOptions;
use super::SUMMARY_FILE;
use crate::config::Config;
use crate::series::turns::{Turn, Turns};
use crate::series::{Interrupted, OnQueued};
use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// How to run a sweep (what does not change its results).
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Series run at once (0: one per core).
    pub jobs: usize,
    /// Draw a progress bar when stderr is a terminal.
    pub progress: bool,
    /// Start the series in plan order (variant by variant) instead of the
    /// slowest first: a campaign that spans several invocations then finishes whole
    /// variants early. Changes no result.
    pub in_plan_order: bool,
    /// Variants (`silo.grains=315`), series (`silo.grains=315/D3_G3`, as
    /// `silo sweep status` lists them) or points (`D3_G3`) whose series start
    /// before all others but the interrupted ones, in this order; the rest
    /// follow in the order above. Changes no result.
    pub start_first: Vec<String>,
    /// Variants, series or points (named as for `start_first`) left for a
    /// later run of the same sweep: their unfinished series are neither
    /// started nor continued here, and their folders are not touched.
    /// Changes no result.
    pub hold: Vec<String>,
    /// Set by a signal handler: every running series checkpoints and stops,
    /// no new one starts; running the sweep again continues them.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// [`RunOptions::stall_after_s`] of every series.
    pub stall_after_s: Option<f64>,
}

impl SweepOptions {
    /// Whether the interrupt flag is raised.
    fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

/// A rough cost of a series, to start the slow ones first (longest-first
/// balances the jobs best): avalanches grow fast with `D`, and time per
/// grain and steps per tau grow as gravity falls. Only the order depends on it.
fn estimated_cost(spec: &SeriesSpec) -> f64 {
    let d = spec.outlet;
    d * d / (spec.gravity.sqrt() * spec.config.dt())
}

/// Run the sweep `plan` into `dir`: validate everything, then run every
/// series not yet finished, `opts.jobs` at a time, slow ones first. A series
/// that fails does not stop the others; the sweep then returns an error
/// naming it (re-running resumes).
pub fn run_sweep(plan: &SweepPlan, dir: &Path, opts: &SweepOptions) -> Result<SweepReport> {
    let started = Instant::now();
    let specs = plan.series()?;
    let (first, held) = resolve_order(plan, &specs, opts, ["--start-first ", "--hold "])?;
    let warnings = prepare_dir(plan, dir)?;
    let Classified {
        mut outcomes,
        mut todo,
        resuming,
    } = classify(&specs, dir, opts.in_plan_order, &held)?;
    // So that `silo sweep status` tells the held series from forgotten ones.
    let _marks: Vec<_> = specs
        .iter()
        .zip(&held)
        .filter(|(_, h)| **h)
        .filter_map(|(s, _)| lock::mark_held(dir, &s.folder))
        .collect();
    start_first(&specs, &mut todo, &first, &resuming);
    let results = run_queue(&specs, &todo, dir, opts);
    if opts.interrupted() {
        bail!(interrupted_message(&specs, &outcomes, &results));
    }
    let mut grain_steps = 0;
    for (i, r) in results {
        outcomes[i] = Some(match r {
            Ok(Some(g)) => {
                grain_steps += g;
                Outcome::Ran
            }
            Ok(None) => Outcome::Skipped,
            Err(e) if is_busy(&e) => Outcome::Busy(format!("{e:#}")),
            Err(e) => Outcome::Failed(format!("{e:#}")),
        });
    }
    let series: Vec<SeriesReport> = specs
        .iter()
        .zip(outcomes)
        .map(|(s, o)| SeriesReport::read(dir, s, o.expect("every series classified or run")))
        .collect();
    let report = SweepReport::new(
        series,
        started.elapsed().as_secs_f64(),
        grain_steps,
        warnings,
    );
    report.check_failures()?;
    Ok(report)
}

/// What an interrupted sweep says: each series counted once, as stopped
/// (checkpointed by the interrupt), finished (before or during this sweep),
/// left to another sweep that holds its lock, or failed.
fn interrupted_message(
    specs: &[SeriesSpec],
    outcomes: &[Option<Outcome>],
    results: &[(usize, Result<Option<u64>>)],
) -> String {
    let (mut stopped, mut finished, mut busy, mut held) = (0, 0, 0, 0);
    let mut failed = vec![];
    for (i, o) in outcomes.iter().enumerate() {
        match o {
            Some(Outcome::Ran | Outcome::Skipped) => finished += 1,
            Some(Outcome::Busy(_)) => busy += 1,
            Some(Outcome::Held) => held += 1,
            Some(Outcome::Failed(why)) => failed.push(format!("{}: {why}", specs[i].folder)),
            None => {}
        }
    }
    for (i, r) in results {
        match r {
            Ok(_) => finished += 1,
            Err(e) if e.chain().any(|c| c.is::<Interrupted>()) => stopped += 1,
            Err(e) if is_busy(e) => busy += 1,
            Err(e) => failed.push(format!("{}: {e:#}", specs[*i].folder)),
        }
    }
    let mut msg = format!(
        "interrupted: {stopped} running series checkpointed in their .partial folders; \
         run the same sweep again to continue ({finished} finished in all"
    );
    if busy > 0 {
        msg += &format!("; {busy} left to another sweep that holds its lock");
    }
    if held > 0 {
        msg += &format!("; {held} held by --hold");
    }
    msg += ")";
    if !failed.is_empty() {
        msg += &format!("; {} failed:\n  {}", failed.len(), failed.join("\n  "));
    }
    msg
}

/// Where the plan's series stand before any runs.
struct Classified {
    /// The outcome of each series already finished (by index into the specs).
    outcomes: Vec<Option<Outcome>>,
    /// The indices of the others, in the order to start them.
    todo: Vec<usize>,
    /// Which series (by index) continue from checkpoints.
    resuming: Vec<bool>,
}

/// Why a series is not run here: another process holds its lock. A type of
/// its own, so that an interrupted sweep counts such a series apart.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct Busy(String);

/// Whether `e` says that a series was left to another sweep: a [`Busy`]
/// anywhere in its chain of causes, whatever context wraps it.
fn is_busy(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.is::<Busy>())
}

/// The [`Busy`] error of the series in `folder`, naming the lock's holder.
fn busy(dir: &Path, folder: &str) -> Busy {
    let path = lock::lock_path(dir, folder);
    Busy(match lock::holder(dir, folder) {
        Some(h) => format!(
            "another sweep is running it (pid {} on {}; its lock {} is held): not run here; run this sweep again once that one has finished",
            h.pid,
            h.host,
            path.display()
        ),
        None => format!(
            "another sweep was running it (its lock {} was held): not run here; run this sweep again once that one has finished",
            path.display()
        ),
    })
}

/// Classify every series before running any, so a refusal costs nothing;
/// the series to run are ordered slowest first unless `in_plan_order`. An
/// unfinished series that `held` marks (by index) is left as it is.
fn classify(
    specs: &[SeriesSpec],
    dir: &Path,
    in_plan_order: bool,
    held: &[bool],
) -> Result<Classified> {
    let mut outcomes: Vec<Option<Outcome>> = vec![None; specs.len()];
    let mut resuming = vec![false; specs.len()];
    let mut todo = vec![];
    for (i, s) in specs.iter().enumerate() {
        let (folder, partial) = series_paths(dir, &s.folder);
        let finished = folder.join(SUMMARY_FILE).is_file();
        if held[i] && !finished {
            outcomes[i] = Some(Outcome::Held);
            continue;
        }
        // An unfinished series is prepared under its lock (another sweep may
        // be running it); a finished one is only read, and left untouched.
        let _lock = match finished {
            true => None,
            false => match lock::take(dir, &s.folder, "silo sweep")? {
                Some(l) => Some(l),
                None => {
                    outcomes[i] = Some(Outcome::Busy(busy(dir, &s.folder).to_string()));
                    continue;
                }
            },
        };
        match prepare_series(&folder, &partial, &s.config)? {
            State::Finished => outcomes[i] = Some(Outcome::Skipped),
            State::ToRun { resuming: r } => {
                resuming[i] = r;
                todo.push(i);
            }
        }
    }
    if !in_plan_order {
        todo.sort_by(|&a, &b| {
            estimated_cost(&specs[b])
                .total_cmp(&estimated_cost(&specs[a]))
                .then(a.cmp(&b))
        });
    }
    Ok(Classified {
        outcomes,
        todo,
        resuming,
    })
}

/// What one `--start-first` names: a variant's series, or one series (the
/// variant's at one point), or every series at one point.
#[derive(Clone, Debug, PartialEq)]
struct StartFirst {
    /// The plan's name of the variant; `None`: every variant.
    variant: Option<String>,
    /// `(D, Gamma)`; `None`: every point.
    point: Option<(f64, f64)>,
}

impl StartFirst {
    fn matches(&self, s: &SeriesSpec) -> bool {
        self.variant.as_ref().is_none_or(|v| *v == s.variant)
            && self
                .point
                .is_none_or(|(d, g)| d == s.outlet && g == s.gravity)
    }
}

/// The point of a series folder's name, `D3_G0.1` (any spelling of the
/// numbers); `None` if `name` is not of that form.
fn parse_point(name: &str) -> Option<(f64, f64)> {
    let (d, g) = name.strip_prefix('D')?.split_once("_G")?;
    Some((d.parse().ok()?, g.parse().ok()?))
}

/// Checks the `start_first` and `hold` of `opts` against `plan` (a name that
/// names nothing in it, a series named by both), as [`run_sweep`] does
/// before writing anything. `given_as` spells the two arguments before a
/// name (`["--start-first ", "--hold "]`, or `["start_first=", "hold="]`).
pub fn check_order(plan: &SweepPlan, opts: &SweepOptions, given_as: [&str; 2]) -> Result<()> {
    resolve_order(plan, &plan.series()?, opts, given_as).map(|_| ())
}

/// The series to start first, and which series (by index into `specs`)
/// are held; see [`check_order`].
fn resolve_order(
    plan: &SweepPlan,
    specs: &[SeriesSpec],
    opts: &SweepOptions,
    given_as: [&str; 2],
) -> Result<(Vec<StartFirst>, Vec<bool>)> {
    let first = resolve_names(plan, specs, given_as[0], &opts.start_first)?;
    let held = resolve_names(plan, specs, given_as[1], &opts.hold)?;
    let held: Vec<bool> = specs
        .iter()
        .map(|s| held.iter().any(|h| h.matches(s)))
        .collect();
    if let Some((s, _)) = specs
        .iter()
        .zip(&held)
        .find(|(s, &h)| h && first.iter().any(|f| f.matches(s)))
    {
        bail!(
            "{} is named by both {} and {}: a series cannot start first and wait",
            s.folder,
            given_as[0].trim_end_matches([' ', '=']),
            given_as[1].trim_end_matches([' ', '=']),
        );
    }
    Ok((first, held))
}

/// Resolves each name given to an argument (spelled `given_as` before a
/// name: `--start-first `, `hold=`) against the plan, refusing (before anything is written) one that names nothing
/// in it, with the plan's variants listed. A name is a variant (`silo.grains=315`), one series as
/// `silo sweep status` lists it (`series/silo.grains=315/D3_G3`, the
/// `series/` optional), or a point (`D3_G3`: its series in every variant).
/// A variant is matched by its settings ([`SweepPlan::variant_named`]),
/// whatever the order of its keys and the spelling of its numbers, and a
/// point by its numbers.
fn resolve_names(
    plan: &SweepPlan,
    specs: &[SeriesSpec],
    given_as: &str,
    names: &[String],
) -> Result<Vec<StartFirst>> {
    let no_variant = |n: &str| -> Result<StartFirst> {
        let variants: Vec<String> = plan.variants()?.into_iter().map(|v| v.name).collect();
        bail!(
            "{given_as}{n}: the plan has no such variant or series; its variants are: {} \
             (name one, or one series as `silo sweep status` lists it, e.g. {}/D3_G3)",
            variants.join("; "),
            variants.first().map_or("baseline", String::as_str)
        )
    };
    names
        .iter()
        .map(|n| {
            let name = n.strip_prefix("series/").unwrap_or(n);
            let (variant, point) = match name.rsplit_once('/') {
                Some((v, p)) => (Some(v), Some(p)),
                None if parse_point(name).is_some() => (None, Some(name)),
                None => (Some(name), None),
            };
            let variant = match variant {
                Some(v) => match plan
                    .variant_named(v)
                    .map_err(|e| anyhow!("{given_as}{n}: {e:#}"))?
                {
                    Some(v) => Some(v),
                    None => return no_variant(n),
                },
                None => None,
            };
            let point = match point {
                Some(p) => match parse_point(p) {
                    Some(p) => Some(p),
                    None => {
                        bail!("{given_as}{n}: {p:?} is not a point D<outlet>_G<gravity>, like D3_G0.1")
                    }
                },
                None => None,
            };
            let first = StartFirst { variant, point };
            if !specs.iter().any(|s| first.matches(s)) {
                let mut points: Vec<String> = vec![];
                for s in specs {
                    let p = format!("D{}_G{}", s.outlet, s.gravity);
                    if !points.contains(&p) {
                        points.push(p);
                    }
                }
                bail!(
                    "{given_as}{n}: the plan has no such series; its points are: {}",
                    points.join(", ")
                );
            }
            Ok(first)
        })
        .collect()
}

/// Moves the interrupted series (`resuming`, by index into `specs`) to the
/// front of `todo`, so the work their checkpoints hold is finished before
/// new series start; then the series that `first` names, in the order of
/// `first`. A stable sort: within each group the series keep the order they
/// had, and the others keep theirs behind them.
fn start_first(specs: &[SeriesSpec], todo: &mut [usize], first: &[StartFirst], resuming: &[bool]) {
    let rank = |i: &usize| {
        let named = first
            .iter()
            .position(|f| f.matches(&specs[*i]))
            .unwrap_or(first.len());
        (!resuming[*i], named)
    };
    todo.sort_by_key(rank);
}

/// The sweep's progress bar over `total_avalanches` (hidden unless `show`
/// and stderr is a terminal).
fn progress_bar(show: bool, total_avalanches: u64) -> ProgressBar {
    let bar = if show && std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(total_avalanches), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} avalanches  {msg}  (ETA {eta})",
        )
        .expect("valid template"),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(250));
    bar
}

/// Run the series `todo` (indices into `specs`), `opts.jobs` at a time from
/// one shared queue: each job takes the next series when free, none once
/// interrupted, each under the series' lock. Returns each series run with
/// its grain-steps (`None`: another sweep finished it meanwhile) or its
/// error.
fn run_queue(
    specs: &[SeriesSpec],
    todo: &[usize],
    dir: &Path,
    opts: &SweepOptions,
) -> Vec<(usize, Result<Option<u64>>)> {
    let cores = match opts.jobs {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        j => j,
    };
    let jobs = cores.min(todo.len()).max(1);
    // One pool of a thread a core for the replicas of every series in
    // flight: a core that a series leaves (its last replicas running
    // elsewhere, or the queue empty at the end of a campaign) takes a
    // waiting replica of another. Threads change no result.
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(cores).build() {
        Ok(p) => Arc::new(p),
        Err(e) => {
            let failed = |&i| (i, Err(anyhow!("cannot start worker threads: {e}")));
            return todo.iter().map(failed).collect();
        }
    };
    let total_avalanches: u64 = todo.iter().map(|&i| specs[i].config.avalanches).sum();
    let bar = progress_bar(opts.progress && !todo.is_empty(), total_avalanches);
    let done = AtomicUsize::new(specs.len() - todo.len());
    let series_msg = |done: usize| format!("{done}/{} series done", specs.len());
    bar.set_message(series_msg(done.load(Ordering::Relaxed)));
    let next = AtomicUsize::new(0);
    // The series queue their fills on the pool in the order of `todo`.
    let turns = Arc::new(Turns::default());
    let results: Mutex<Vec<(usize, Result<Option<u64>>)>> = Mutex::new(vec![]);
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let position = next.fetch_add(1, Ordering::Relaxed);
                // Passed on every way out of this turn, so none waits for it.
                let turn = Arc::new(turns.turn(position));
                let Some(&i) = todo.get(position) else {
                    break;
                };
                if opts.interrupted() {
                    break;
                }
                let r = attempt(&specs[i], i, dir, opts, &pool, turn, &|| bar.inc(1));
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                bar.set_message(series_msg(d));
                results.lock().expect("no job panicked").push((i, r));
            });
        }
    });
    bar.finish_and_clear();
    results.into_inner().expect("no job panicked")
}

/// One attempt of a local sweep at the series `spec` (index `index`):
/// under its lock (taken again, and the series prepared again under it:
/// another sweep may have run it since it was classified), run into its
/// `.partial` folder and renamed. A failure is recorded for `silo sweep
/// status` while the lock is still held; a new attempt clears the record.
/// Its replicas run on `pool`, shared with the other series in flight,
/// queued in `turn`.
fn attempt(
    spec: &SeriesSpec,
    index: usize,
    dir: &Path,
    opts: &SweepOptions,
    pool: &Arc<rayon::ThreadPool>,
    turn: Arc<Turn>,
    on_avalanche: &(dyn Fn() + Sync),
) -> Result<Option<u64>> {
    let started = super::slurm::unix_now();
    let Some(_lock) = lock::take(dir, &spec.folder, "silo sweep")? else {
        return Err(busy(dir, &spec.folder).into());
    };
    let (folder, partial) = series_paths(dir, &spec.folder);
    let result = guarded(|| match prepare_series(&folder, &partial, &spec.config)? {
        State::Finished => Ok(None),
        State::ToRun { resuming } => {
            super::slurm::clear_record(dir, index, &spec.folder)?;
            let run = RunOptions {
                resume: resuming,
                interrupt: opts.interrupt.clone(),
                stall_after_s: opts.stall_after_s,
                pool: Some(pool.clone()),
                turn: Some(turn.clone()),
                on_queued: Some(waiting_marks(dir, &spec.folder)),
                ..RunOptions::quiet(pool.current_num_threads())
            };
            run_one(&spec.config, &folder, &partial, &run, on_avalanche).map(Some)
        }
    });
    if let Err(e) = &result {
        if !e.chain().any(|c| c.is::<Interrupted>()) {
            // Best effort: unrecorded, status shows the series as to do,
            // and the sweep's own error still names the failure.
            let why = format!("{e:#}");
            let _ = super::slurm::record_local_failure(dir, index, &spec.folder, started, &why);
        }
    }
    result
}

/// The hook that marks each queued fill of the series in `folder` as
/// waiting for a core, for `silo sweep status`.
fn waiting_marks(dir: &Path, folder: &str) -> OnQueued {
    let (dir, folder) = (dir.to_path_buf(), folder.to_string());
    OnQueued(Arc::new(move |k| {
        Box::new(lock::mark_waiting(&dir, &folder, k)) as Box<dyn Send>
    }))
}

/// Validate `plan` and create or check its sweep folder `dir` (writing
/// `sweep.toml` if new), exactly as [`run_sweep`] does before running
/// anything: a folder holding another plan is refused. Returns the plan's
/// warnings.
pub fn prepare_dir(plan: &SweepPlan, dir: &Path) -> Result<Vec<String>> {
    let warnings = plan.validate()?;
    prepare_sweep_dir(plan, dir)?;
    Ok(warnings)
}

/// Run only the series `index` (in the order of [`SweepPlan::series`]) of
/// `plan` into the sweep folder `dir`, as [`run_sweep`] runs each: skipped if
/// finished, otherwise what an unfinished attempt left is removed and the
/// series is run into its `.partial` folder, renamed when finished. Its
/// results are those of a local sweep for any `threads` (>= 1). The caller
/// makes sure no other process runs the same series at the same time.
pub fn run_series_at(
    plan: &SweepPlan,
    dir: &Path,
    index: usize,
    threads: usize,
) -> Result<Outcome> {
    let specs = plan.series()?;
    let Some(spec) = specs.get(index) else {
        bail!(
            "series index {index} is out of range: the plan has {} series (0 to {})",
            specs.len(),
            specs.len().saturating_sub(1)
        );
    };
    let (folder, partial) = series_paths(dir, &spec.folder);
    match prepare_series(&folder, &partial, &spec.config)? {
        State::Finished => Ok(Outcome::Skipped),
        State::ToRun { resuming } => {
            let run = RunOptions {
                resume: resuming,
                ..RunOptions::quiet(threads.max(1))
            };
            guarded(|| run_one(&spec.config, &folder, &partial, &run, &|| {}))?;
            Ok(Outcome::Ran)
        }
    }
}

/// Run `f`, turning a panic (a bug) into an error that carries its message,
/// so that one failing series is recorded as failed and the others go on.
fn guarded<T>(f: impl FnOnce() -> Result<T>) -> Result<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|p| {
        Err(anyhow::anyhow!(
            "internal error (a bug in silo, please report it): {}",
            crate::panic_message(p.as_ref())
        ))
    })
}

/// Run one series into `partial`, continuing its checkpoints if
/// `opts.resume` (set where [`prepare_series`], just called under the
/// series' lock, found them resumable; it removed anything else), then
/// rename it to `folder`. Returns its grain-steps.
fn run_one(
    cfg: &Config,
    folder: &Path,
    partial: &Path,
    opts: &RunOptions,
    on_avalanche: &(dyn Fn() + Sync),
) -> Result<u64> {
    std::fs::create_dir_all(partial)
        .with_context(|| format!("cannot create {}", partial.display()))?;
    let result = super::run_series_observed(cfg, partial, opts, on_avalanche)?;
    std::fs::rename(partial, folder).with_context(|| {
        format!(
            "cannot rename {} to {}",
            partial.display(),
            folder.display()
        )
    })?;
    Ok(result.summary.grain_steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_series_becomes_an_error_with_its_message() {
        let e = guarded::<()>(|| panic!("boom at the series boundary")).unwrap_err();
        let e = format!("{e:#}");
        assert!(
            e.contains("internal error") && e.contains("boom at the series boundary"),
            "{e}"
        );
        assert_eq!(guarded(|| Ok(3)).unwrap(), 3);
    }

    /// Two gravities, one varied key and two replicates: variants
    /// `baseline`, `protocol.removal=nearest`, `replicate=2`.
    fn plan() -> SweepPlan {
        let (key, values) = super::super::parse_vary("protocol.removal=nearest").unwrap();
        let mut plan = SweepPlan {
            outlets: vec![3.0],
            gravities: vec![0.1, 1.0],
            avalanches: 10,
            seed: 7,
            replicates: 2,
            ..SweepPlan::default()
        };
        plan.vary.insert(key, values);
        plan
    }

    /// `names` resolved against [`plan`] as `--start-first` resolves them.
    fn firsts(s: &[SeriesSpec], names: &[&str]) -> Vec<StartFirst> {
        let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
        resolve_names(&plan(), s, "--start-first ", &names).unwrap()
    }

    /// The series of `todo` as "variant G<gravity>", in its order.
    fn labels(s: &[SeriesSpec], todo: &[usize]) -> Vec<String> {
        todo.iter()
            .map(|&i| format!("{} G{}", s[i].variant, s[i].gravity))
            .collect()
    }

    #[test]
    fn start_first_puts_the_named_variants_ahead_in_their_order_and_keeps_the_rest() {
        let s = plan().series().unwrap();
        let plan_order: Vec<usize> = (0..s.len()).collect();
        let none_resuming = vec![false; s.len()];
        let mut todo = plan_order.clone();
        start_first(&s, &mut todo, &[], &none_resuming);
        assert_eq!(todo, plan_order, "no names: the order is kept");
        let first = firsts(&s, &["replicate=2", "protocol.removal=nearest"]);
        start_first(&s, &mut todo, &first, &none_resuming);
        assert_eq!(
            labels(&s, &todo),
            [
                "replicate=2 G0.1",
                "replicate=2 G1",
                "protocol.removal=nearest G0.1",
                "protocol.removal=nearest G1",
                "baseline G0.1",
                "baseline G1",
            ]
        );
    }

    /// Regression: a resumed campaign started new series while the
    /// checkpoints of the interrupted ones waited behind them (the work
    /// they hold idle for hours); now they start first.
    #[test]
    fn interrupted_series_start_before_the_named_variants_and_the_rest() {
        let s = plan().series().unwrap();
        let find = |v: &str, g: f64| {
            s.iter()
                .position(|x| x.variant == v && x.gravity == g)
                .unwrap()
        };
        let mut resuming = vec![false; s.len()];
        resuming[find("baseline", 1.0)] = true;
        resuming[find("protocol.removal=nearest", 0.1)] = true;
        let mut todo: Vec<usize> = (0..s.len()).collect();
        start_first(&s, &mut todo, &firsts(&s, &["replicate=2"]), &resuming);
        assert_eq!(
            labels(&s, &todo),
            [
                "baseline G1",
                "protocol.removal=nearest G0.1",
                "replicate=2 G0.1",
                "replicate=2 G1",
                "baseline G0.1",
                "protocol.removal=nearest G1",
            ]
        );
    }

    #[test]
    fn start_first_refuses_a_name_that_is_no_variant_and_lists_them() {
        let p = plan();
        let s = p.series().unwrap();
        assert!(resolve_names(&p, &s, "--start-first ", &["replicate=2".into()]).is_ok());
        let e = resolve_names(
            &p,
            &s,
            "--start-first ",
            &["protocol.removal=random".into()],
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("--start-first protocol.removal=random")
                && e.contains("no such variant")
                && e.contains("baseline; protocol.removal=nearest; replicate=2"),
            "{e}"
        );
    }

    /// Regression: `--start-first silo.grains=1050,silo.width=30` was
    /// refused because the plan spells the variant
    /// `silo.grains=1050,silo.width=30.0`.
    #[test]
    fn start_first_matches_a_variant_whatever_the_order_of_its_keys_and_the_spelling_of_its_numbers(
    ) {
        let mut p = plan();
        p.variants
            .push(super::super::variants::parse_variant("silo.width=30 silo.grains=1050").unwrap());
        let s = p.series().unwrap();
        let names = |given: &[&str]| {
            let given: Vec<String> = given.iter().map(|g| g.to_string()).collect();
            resolve_names(&p, &s, "--start-first ", &given).map(|f| {
                f.into_iter()
                    .map(|f| f.variant.unwrap())
                    .collect::<Vec<_>>()
            })
        };
        let plan_name = "silo.grains=1050,silo.width=30.0";
        assert!(p.variants().unwrap().iter().any(|v| v.name == plan_name));
        for given in [
            plan_name,
            "silo.grains=1050,silo.width=30",
            "silo.width=30,silo.grains=1050",
        ] {
            assert_eq!(
                names(&[given]).unwrap(),
                vec![plan_name.to_string()],
                "{given}"
            );
        }
        assert!(names(&["silo.width=30"]).is_err());
        assert!(names(&["silo.grains=1050,silo.width=31"]).is_err());
        // Names that set no valid key are refused, not a panic.
        for bad in ["silo.nonsense=3", "silo.grains=many", "silo.grains", ""] {
            assert!(names(&[bad]).is_err(), "{bad:?}");
        }
        // A replicate is named only by its own name: its settings are the
        // baseline's.
        assert_eq!(names(&["replicate=2"]).unwrap(), vec!["replicate=2"]);
    }

    /// Regression: a campaign could start only whole variants first, so the
    /// one series that decides a question (a variant's and the baseline's
    /// at the same point) waited behind the variant's slower series.
    #[test]
    fn start_first_names_one_series_as_status_lists_it_or_every_series_at_a_point() {
        let s = plan().series().unwrap();
        let mut todo: Vec<usize> = (0..s.len()).collect();
        let first = firsts(
            &s,
            &[
                "series/protocol.removal=nearest/D3_G1",
                "baseline/D3.0_G1.0",
            ],
        );
        start_first(&s, &mut todo, &first, &vec![false; s.len()]);
        assert_eq!(
            labels(&s, &todo)[..2],
            ["protocol.removal=nearest G1", "baseline G1"]
        );
        let mut todo: Vec<usize> = (0..s.len()).collect();
        start_first(
            &s,
            &mut todo,
            &firsts(&s, &["D3_G0.1"]),
            &vec![false; s.len()],
        );
        assert_eq!(
            labels(&s, &todo),
            [
                "baseline G0.1",
                "protocol.removal=nearest G0.1",
                "replicate=2 G0.1",
                "baseline G1",
                "protocol.removal=nearest G1",
                "replicate=2 G1",
            ]
        );
        // A point the plan lacks, or a malformed one, is refused by name.
        let p = plan();
        for bad in [
            "baseline/D3_G2",
            "D4_G1",
            "baseline/D3",
            "baseline/G1_D3",
            "nonsense/D3_G1",
        ] {
            let e = resolve_names(&p, &s, "--start-first ", &[bad.to_string()])
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("--start-first {bad}")), "{bad}: {e}");
        }
    }
}
