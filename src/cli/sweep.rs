//! `silo sweep`: a grid of series run here, or written (and submitted) as a
//! SLURM job array; `silo sweep status DIR`.

use super::checks::{check_stall_after, check_threads, Spelling};
use crate::study::keys::{with_keys, KeyValue, PER_SERIES_KEYS};
use crate::study::slurm::{self, array_spec, SlurmOptions};
use crate::study::{self, Grid, PlanArgs, SweepOptions, SweepPlan, PLAN_FILE};
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The flags of `silo sweep` (the Python package's `silo.sweep` parses the
/// same, for a sweep run here).
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    action: Option<SweepAction>,
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Sweep directory (results go to DIR/series/...).
    #[arg(long, required_unless_present = "plan")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    cost: CostFlags,
    /// Series run at once, 0 for one per core; their fills share that many threads.
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Start series in plan order (variant by variant) rather than slowest
    /// first, so a long campaign finishes whole variants early.
    #[arg(long)]
    pub in_plan_order: bool,
    /// Start these series before all others but the
    /// interrupted ones, which always continue first (repeatable, in the
    /// order given). A variant (replicate=2, silo.grains=315), one series
    /// as `silo sweep status` lists it (series/silo.grains=315/D3_G3), or a
    /// point (D3_G3: its series in every variant). Changes no result.
    #[arg(long, value_name = "VARIANT|SERIES|POINT")]
    pub start_first: Vec<String>,
    /// Leave these series for a later run of the same sweep (repeatable;
    /// named as for --start-first): not started, nor continued when
    /// interrupted, and their folders untouched. Changes no result.
    #[arg(long, value_name = "VARIANT|SERIES|POINT")]
    pub hold: Vec<String>,
    /// Stop a series (with its checkpoints; a re-run resumes it) when one of
    /// its replicas records no avalanche for this many seconds of wall time
    /// [default: never].
    #[arg(long, value_name = "SECONDS")]
    pub stall_after: Option<f64>,
    #[command(flatten)]
    slurm: SlurmFlags,
    /// How messages name the arguments.
    #[arg(skip)]
    pub spelling: Spelling,
}

#[derive(Subcommand)]
enum SweepAction {
    /// Where a sweep stands: series done, running (with the avalanches recorded, the time spent and the time to go), failed (with the log to read), to do.
    Status(StatusArgs),
}

/// The arguments of `silo sweep status`.
#[derive(Args)]
struct StatusArgs {
    /// The sweep folder.
    dir: PathBuf,
    /// The results folder whose finished series the cost model of the line
    /// "left" is fitted to [default: the sweep folder's parent].
    #[arg(long, value_name = "DIR")]
    runs: Option<PathBuf>,
}

/// The flags of `silo sweep --plan`.
#[derive(Args)]
struct CostFlags {
    /// Run nothing and write nothing: print what each series of the grid
    /// will cost (its expected <s>, grain-steps and core-seconds an
    /// avalanche, the avalanches and fills --target-error needs) and the totals.
    #[arg(long, display_order = 90)]
    plan: bool,
    /// With --plan: the relative error of <s> wanted, across fills (0.1 is
    /// 10 %), for every outlet (E) or one (D:E; repeatable, e.g. 5:0.25)
    /// [default: none, the grid's avalanches and replicas are costed].
    #[arg(long, value_name = "E|D:E", display_order = 91, requires = "plan")]
    target_error: Vec<String>,
    /// With --plan: the results folder whose finished series the cost model is fitted to.
    #[arg(
        long,
        value_name = "DIR",
        default_value = "runs",
        display_order = 92,
        requires = "plan"
    )]
    runs: PathBuf,
    /// With --plan: grain-steps per second of one core (e.g. from `silo bench`)
    /// [default: that of the fitted series].
    #[arg(long, value_name = "GS", display_order = 93, requires = "plan")]
    rate: Option<f64>,
    /// With --plan: the relative spread of <s> between fills [default:
    /// measured on the repeated series of --runs, else 0.1].
    #[arg(long, value_name = "R", display_order = 94, requires = "plan")]
    fill_spread: Option<f64>,
}

/// The flags of `silo sweep` for SLURM.
#[derive(Args)]
struct SlurmFlags {
    /// Run nothing here: write DIR/sweep.sbatch, a SLURM job array with one task per series.
    #[arg(long, display_order = 99)]
    slurm: bool,
    /// With --slurm (implied): also submit the unfinished series with sbatch and print the job id.
    #[arg(long, display_order = 100)]
    submit: bool,
    #[command(flatten)]
    options: SlurmOptions,
}

impl SlurmFlags {
    /// Whether the sweep goes to SLURM.
    fn enabled(&self) -> bool {
        self.slurm || self.submit
    }
}

pub fn main(a: SweepArgs) -> Result<()> {
    if let Some(SweepAction::Status(s)) = &a.action {
        let (status, left) = status_and_left(&s.dir, s.runs.as_deref(), a.spelling)?;
        print!("{}", status.table());
        print!("{}", left.map_or(String::new(), |l| l.line()));
        return Ok(());
    }
    if a.cost.plan {
        let grid = a.plan.grid()?;
        check_threads(a.spelling, "jobs", a.jobs)?;
        return plan_main(&a, &grid.plan);
    }
    let out = a.out.clone().expect("clap requires --out");
    let (grid, warnings) = grid(&a, &[])?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    if a.slurm.enabled() {
        // These order the series run here; an array's tasks start in the
        // scheduler's order.
        for (flag, given) in [
            ("--in-plan-order", a.in_plan_order),
            ("--start-first", !a.start_first.is_empty()),
            ("--hold", !a.hold.is_empty()),
        ] {
            if given {
                bail!("{flag} orders the series run here and has no effect with --slurm: a job array's tasks start in the scheduler's order");
            }
        }
        let options = grid.slurm.overlaid(&a.slurm.options);
        return slurm_main(&grid.plan, &out, &options, a.slurm.submit);
    }
    let opts = options(
        &a,
        !a.quiet && std::io::stderr().is_terminal(),
        super::interrupt_flag()?,
    );
    let report = study::run_sweep(&grid.plan, &out, &opts)?;
    print!("{}", report.table());
    println!("analyse with: silo analyze {}", out.display());
    Ok(())
}

/// The grid of the sweep `a` asks for (the grid file's, or the defaults,
/// with the flags), the dotted `keys` set on its base, its plan validated
/// and the other flags checked; with its warnings. Writes nothing. The
/// keys the grid sets per series cannot be set on the base.
pub fn grid(a: &SweepArgs, keys: &[(String, KeyValue)]) -> Result<(Grid, Vec<String>)> {
    let s = a.spelling;
    let mut grid = a.plan.grid()?;
    if let Some((k, _)) = keys
        .iter()
        .find(|(k, _)| PER_SERIES_KEYS.contains(&k.as_str()))
    {
        bail!("`{k}` is set per series by the sweep (outlets, gravities, avalanches, seed): it cannot be set on its base");
    }
    grid.plan.base = with_keys(&grid.plan.base, keys)?;
    check_threads(s, "jobs", a.jobs)?;
    check_stall_after(s, a.stall_after)?;
    let warnings = grid.plan.validate()?;
    let order = SweepOptions {
        start_first: a.start_first.clone(),
        hold: a.hold.clone(),
        ..Default::default()
    };
    study::check_order(
        &grid.plan,
        &order,
        [&s.given("start-first", ""), &s.given("hold", "")],
    )?;
    Ok((grid, warnings))
}

/// The options of a sweep run here; `progress`: draw the progress bar.
pub fn options(a: &SweepArgs, progress: bool, interrupt: Arc<AtomicBool>) -> SweepOptions {
    SweepOptions {
        jobs: a.jobs,
        progress,
        in_plan_order: a.in_plan_order,
        start_first: a.start_first.clone(),
        hold: a.hold.clone(),
        interrupt: Some(interrupt),
        stall_after_s: a.stall_after,
    }
}

/// `silo sweep ... --plan`: the cost of every series of `plan`, and the
/// totals. Runs nothing, writes nothing.
fn plan_main(a: &SweepArgs, plan: &SweepPlan) -> Result<()> {
    if a.slurm.enabled() {
        bail!("--plan runs nothing and writes nothing: leave out --slurm and --submit (the plan prints the array's time limit)");
    }
    let warnings = plan.validate()?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    if let Some(r) = a.cost.rate {
        if !(r.is_finite() && r > 0.0) {
            bail!("--rate {r}: grain-steps per second must be positive");
        }
    }
    if let Some(r) = a.cost.fill_spread {
        if !(r.is_finite() && (0.0..1.0).contains(&r)) {
            bail!("--fill-spread {r}: a relative spread must be at least 0 and below 1");
        }
    }
    let opts = study::cost::CostOptions {
        targets: study::cost::Targets::parse(&a.cost.target_error)?,
        results: a.cost.runs.clone(),
        rate: a.cost.rate,
        spread: a.cost.fill_spread,
    };
    let cost = study::cost::plan_cost(plan, &opts)?;
    let jobs = match a.jobs {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        j => j,
    };
    print!("{}", cost.table(jobs));
    Ok(())
}

/// `silo sweep ... --slurm [--submit]`: write the job array of `plan` into
/// `out` with `options`, and submit it if asked. The job runs this binary.
/// (The plan's warnings are printed already.)
fn slurm_main(plan: &SweepPlan, out: &Path, options: &SlurmOptions, submit: bool) -> Result<()> {
    let exe = std::env::current_exe().context("cannot find the silo binary's path")?;
    let job = slurm::write_job(plan, out, options, &exe)?;
    println!(
        "wrote {} ({} tasks, at most {} at once) and {}",
        job.script.display(),
        job.tasks,
        job.options.throttle(),
        job.dir.join(PLAN_FILE).display()
    );
    if !submit {
        println!(
            "submit with: sbatch {}   (or add --submit); follow with: silo sweep status {}",
            job.script.display(),
            job.dir.display()
        );
        return Ok(());
    }
    match slurm::submit(&job.dir)? {
        None => println!(
            "nothing to submit: every series is finished, running or queued (silo sweep status {})",
            job.dir.display()
        ),
        Some(s) => {
            println!(
                "submitted job {} ({} of {} tasks: {}); follow with: silo sweep status {}",
                s.job_id,
                s.indices.len(),
                job.tasks,
                array_spec(&s.indices),
                job.dir.display()
            );
            println!("job id: {}", s.job_id);
        }
    }
    Ok(())
}

/// `silo sweep status DIR [--runs RUNS]`: where the sweep in `dir` stands,
/// and what is left of it (see [`left`]); a `runs` that is not a folder is
/// refused, named as `spelling` spells it.
pub fn status_and_left(
    dir: &Path,
    runs: Option<&Path>,
    spelling: Spelling,
) -> Result<(study::Status, Option<study::Left>)> {
    if let Some(r) = runs.filter(|r| !r.is_dir()) {
        bail!(
            "{}: results folder not found",
            spelling.given("runs", r.display())
        );
    }
    let status = study::status(dir)?;
    let left = left(&status, runs);
    Ok((status, left))
}

/// What is left of the sweep `status` (the line "left" of `silo sweep
/// status`): its unfinished series' cost by the model fitted to the
/// finished series of `runs` (default: the sweep folder's parent), and for
/// a sweep run here, the wall hours on this machine's cores. `None`
/// where nothing can be costed: the status itself never fails for it.
pub fn left(status: &study::Status, runs: Option<&Path>) -> Option<study::Left> {
    let results = runs.map_or_else(
        || status.dir.parent().unwrap_or(&status.dir).to_path_buf(),
        Path::to_path_buf,
    );
    let opts = study::cost::CostOptions {
        targets: study::cost::Targets::parse(&[]).ok()?,
        results,
        rate: None,
        spread: None,
    };
    let cost = study::cost::plan_cost(&status.plan, &opts).ok()?;
    let mut left = cost.model.is_some().then(|| status.left(&cost))?;
    // A sweep run here (not under SLURM): its wall hours on this machine.
    if !status.dir.join(study::slurm::SBATCH_FILE).is_file() {
        left.cores = std::thread::available_parallelism().ok().map(|n| n.get());
    }
    Some(left)
}
