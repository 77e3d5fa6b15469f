//! Studies: many series at once, and the benchmark.
//!
//! A sweep runs one clogging series for every `(D, Gamma)` of a grid, once
//! per variant of the base configuration, into one folder, resumable:
//!
//! ```text
//! DIR/sweep.toml              the plan (a valid grid file: it resumes the sweep)
//! DIR/series/D3_G0.1/         one finished series: config.toml, avalanches.csv, summary.json
//! DIR/series/D3_G0.1.partial/ a series being run (renamed when finished)
//! DIR/series/<variant>/D3_G0.1/  the same, in a plan with variants
//! DIR/tasks/locks/series/D3_G0.1.lock  held while a process prepares or runs that series
//! DIR/tasks/holds/series/D3_G0.1.hold  held (shared) while a running sweep leaves it for later (--hold)
//! ```
//!
//! - `plan.rs`: the plan ([`SweepPlan`]) with its one set of defaults, its
//!   series ([`SeriesSpec`]) and their seeds and folders; `grid.rs`: the
//!   grid file ([`Grid`]) and the flags over it ([`PlanArgs`]);
//! - `variants.rs`: `--vary`, `--variant`, the [`Design`], the variants' names;
//! - `run.rs`: running the series here ([`run_sweep`]), or one alone
//!   ([`run_series_at`]); `folder.rs`: the sweep folder against the plan;
//!   `report.rs`: what a local sweep did ([`SweepReport`]);
//! - [`slurm`]: the sweep as a SLURM job array (script, submission, tasks);
//! - `status.rs`: where every series of a sweep stands ([`status`], `silo sweep status`);
//!   `lock.rs`: each series' lock, which keeps two processes (two local
//!   sweeps, or a local sweep and a SLURM task) off one series;
//! - [`cost`]: what a sweep will cost before it runs (`silo sweep --plan`),
//!   from a cost model fitted to the finished series of a results folder;
//! - [`bench`](mod@bench): the standard benchmark (`silo bench`).
//!
//! A series is written into `<name>.partial` and renamed to `<name>` when
//! `summary.json` is written, so a folder `series/<name>` holding
//! `summary.json` is always complete. A later run of the same plan skips the
//! finished series and continues or redoes the others; a different plan in
//! the same folder is refused. Each series gets its own seed (see
//! [`series_seed`]) and runs single-threaded with its replicas from its
//! config, so its results depend on nothing but its `config.toml`: not on
//! the order series run in, nor on the number of jobs, and
//! `silo run --config series/<name>/config.toml` repeats it exactly. The
//! same `(D, Gamma)` has the same seed in every variant.

pub mod bench;
pub mod cost;
mod folder;
mod grid;
pub mod keys;
mod lock;
mod plan;
mod report;
mod run;
pub mod slurm;
mod status;
mod variants;

pub use grid::{number_list, Grid, PlanArgs};
pub use plan::{
    series_folder, series_seed, SeriesSpec, SweepPlan, PARTIAL_SUFFIX, PLAN_FILE, SERIES_DIR,
};
pub use report::{Outcome, SeriesReport, SweepReport};
pub use run::{check_order, prepare_dir, run_series_at, run_sweep, SweepOptions};
pub use status::{status, Left, Partial, SeriesStatus, Status, TaskState};
pub use variants::{parse_value, parse_variant, parse_vary, Design, Variant, BASELINE};

// What the study takes from the layers below, in one place.
use crate::series::checkpoint::load as load_checkpoint;
use crate::series::run_series_observed;
use crate::series::{RunOptions, CONFIG_FILE, SERIES_DIRS, SERIES_FILES, SUMMARY_FILE};
use silo_results::io::write_atomic;
