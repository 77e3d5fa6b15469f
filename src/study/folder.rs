//! The sweep folder on disk: `DIR/sweep.toml` checked against the plan
//! (another plan is refused), each series' folder classified as finished or
//! to run, and what an unfinished attempt left removed unless its
//! checkpoints can continue it.

use super::keys::differences;
use super::plan::{SweepPlan, PARTIAL_SUFFIX, PLAN_FILE, SERIES_DIR};
use super::{write_atomic, CONFIG_FILE, SERIES_DIRS, SERIES_FILES, SUMMARY_FILE};
use crate::config::Config;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// The folder of a finished series and the `.partial` one it is written
/// into, inside the sweep folder `dir`.
pub(crate) fn series_paths(dir: &Path, folder: &str) -> (PathBuf, PathBuf) {
    (
        dir.join(folder),
        dir.join(format!("{folder}{PARTIAL_SUFFIX}")),
    )
}

/// Where a series stands in the sweep folder.
pub(crate) enum State {
    Finished,
    /// `resuming`: its `.partial` folder holds checkpoints that continue it.
    ToRun {
        resuming: bool,
    },
}

/// Whether the series in `folder` is finished with `expected`, after
/// removing what an unfinished one left. A finished series is never removed:
/// one whose `config.toml` is not the expected one is refused.
pub(crate) fn prepare_series(folder: &Path, partial: &Path, expected: &Config) -> Result<State> {
    // An interrupted run of this very series continues from its checkpoints
    // (run_one is told so); anything else in `.partial` is started over.
    if partial.exists() && !resumable(partial, expected) {
        std::fs::remove_dir_all(partial).with_context(|| {
            format!("cannot remove the unfinished series {}", partial.display())
        })?;
    }
    let to_run = State::ToRun {
        resuming: partial.exists(),
    };
    if !folder.exists() {
        return Ok(to_run);
    }
    if folder.join(SUMMARY_FILE).is_file() {
        let cfg = Config::from_file(&folder.join(CONFIG_FILE)).with_context(|| {
            format!(
                "{} holds a finished series without a readable config",
                folder.display()
            )
        })?;
        if cfg == *expected {
            return Ok(State::Finished);
        }
        bail!(
            "{} holds a finished series whose {CONFIG_FILE} is not the one this sweep expects: move it away to re-run it",
            folder.display()
        );
    }
    // Unfinished (no summary): remove only what a series writes.
    for name in SERIES_FILES {
        for f in [folder.join(name), folder.join(name).with_extension("tmp")] {
            if f.exists() {
                std::fs::remove_file(&f)
                    .with_context(|| format!("cannot remove {}", f.display()))?;
            }
        }
    }
    for name in SERIES_DIRS {
        let d = folder.join(name);
        if d.is_dir() {
            std::fs::remove_dir_all(&d)
                .with_context(|| format!("cannot remove {}", d.display()))?;
        }
    }
    std::fs::remove_dir(folder).with_context(|| {
        format!(
            "{} holds an unfinished series and other files: move them away to re-run it",
            folder.display()
        )
    })?;
    Ok(to_run)
}

/// Check `dir` against the plan: create it and write `sweep.toml` if it is
/// new; extend it if the plan only adds series to its own (new variants,
/// values, outlets or gravities: see [`extension`]); refuse a folder that
/// holds another plan or is not a sweep.
pub(crate) fn prepare_sweep_dir(plan: &SweepPlan, dir: &Path) -> Result<()> {
    let plan_file = dir.join(PLAN_FILE);
    if plan_file.is_file() {
        let (existing, _) = SweepPlan::from_toml_file(&plan_file)?;
        let mut diffs = vec![];
        differences(&existing.to_value(), &plan.to_value(), &mut diffs);
        let extension = if diffs.is_empty() {
            None
        } else {
            extension(&existing, plan, dir)?
        };
        if let Some((kept, added)) = extension {
            eprintln!(
                "extending the sweep in {} with {added} new series ({}); its {kept} series are kept",
                dir.display(),
                diffs.join("; "),
            );
            write_atomic(&plan_file, plan.to_toml().as_bytes())?;
        } else if !diffs.is_empty() {
            bail!(
                "{} holds a different sweep (see {}): {}. Use another output folder, or resume that sweep with --grid {}",
                dir.display(),
                plan_file.display(),
                diffs.join("; "),
                plan_file.display()
            );
        }
    } else {
        if dir.exists() {
            if !dir.is_dir() {
                bail!("output {} exists and is not a directory", dir.display());
            }
            let non_empty = std::fs::read_dir(dir)
                .with_context(|| format!("cannot read {}", dir.display()))?
                .next()
                .is_some();
            if non_empty {
                bail!(
                    "output directory {} is not empty and holds no {PLAN_FILE}: it is not a sweep; choose another folder",
                    dir.display()
                );
            }
        }
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        write_atomic(&plan_file, plan.to_toml().as_bytes())?;
    }
    let series_dir = dir.join(SERIES_DIR);
    std::fs::create_dir_all(&series_dir)
        .with_context(|| format!("cannot create {}", series_dir.display()))?;
    Ok(())
}

/// When `plan` only adds series to `existing`, the plan of the sweep in
/// `dir`, the series it keeps and those it adds: every series of `existing`
/// is a series of `plan` with the same folder and the same configuration
/// (seeds are per `(D, Gamma)`, so a new variant or value changes none of
/// them). Then the sweep can be extended in place: its finished and
/// interrupted series are kept as they are. Not while it is set up for
/// SLURM: the array's task numbers index the plan.
fn extension(existing: &SweepPlan, plan: &SweepPlan, dir: &Path) -> Result<Option<(usize, usize)>> {
    let (old, new) = (existing.series()?, plan.series()?);
    let adds = old.iter().all(|o| {
        new.iter()
            .any(|s| s.folder == o.folder && s.config == o.config)
    });
    let slurm = dir.join(super::slurm::SBATCH_FILE).exists();
    Ok((adds && !slurm).then(|| (old.len(), new.len() - old.len())))
}

/// Whether `partial` holds an interrupted run of `cfg` whose checkpoints
/// this `silo` can continue (same configuration, same version): then the
/// series goes on from them instead of starting over, with the same result.
fn resumable(partial: &Path, cfg: &Config) -> bool {
    let resolved = cfg.resolved();
    let same_config = Config::from_file(&partial.join(CONFIG_FILE)).is_ok_and(|c| c == resolved);
    same_config
        && partial.join("checkpoint").is_dir()
        && (0..resolved.replicas).all(|k| match super::load_checkpoint(partial, &resolved, k) {
            Ok(_) => true,
            Err(e) => {
                eprintln!(
                    "warning: {e:#}; the series {} runs again from its start",
                    partial.display()
                );
                false
            }
        })
}
