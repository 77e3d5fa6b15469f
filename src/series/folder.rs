//! The folder of a series: made ready for results, cleared of old ones when
//! overwriting, named when the user gives none.

use crate::config::Config;
use anyhow::{bail, Context, Result};
use silo_results::layout::{
    CHECKPOINT_DIR, REPLICAS_DIR, SERIES_FILES, SNAPSHOTS_DIR, SUMMARY_FILE, VTK_DIR,
};
use std::path::{Path, PathBuf};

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
        let parent = parent_folder(dir);
        if !parent.is_dir() {
            bail!(
                "cannot create output directory {}: parent {} {}",
                dir.display(),
                parent.display(),
                why_not_a_directory(parent)
            );
        }
        std::fs::create_dir(dir)
            .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    }
    Ok(())
}

/// The folder `path` is made or written in: its parent, or `.` for a bare
/// name.
pub fn parent_folder(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Why `dir`, which is not a directory, cannot take files, in the words of
/// every error that names such a folder: it is missing, or it is a file.
pub fn why_not_a_directory(dir: &Path) -> &'static str {
    match dir.exists() {
        true => "is not a directory",
        false => "does not exist",
    }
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
    for (sub, ext) in [(CHECKPOINT_DIR, "bin"), (REPLICAS_DIR, "csv")] {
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
    for name in [SNAPSHOTS_DIR, VTK_DIR] {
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
