//! Checks of flags shared by several subcommands, made before any work.

use crate::series;
use anyhow::Result;
use std::path::Path;

/// Most worker threads or jobs a flag may ask for.
const MAX_THREADS: usize = 1024;

/// Picture sizes the renderer accepts (pixels per side).
const PX_RANGE: std::ops::RangeInclusive<u32> = 16..=16384;

/// Most silos side by side in one picture or movie.
pub const MAX_PANELS: usize = 16;

/// The configuration `--resume DIR` continues with: the folder's own
/// `config.toml`. `with_parameters`: parameters were given too, which a
/// resumed run refuses (it cannot change what it continues).
pub fn resume_config(dir: &Path, with_parameters: bool) -> Result<crate::config::Config> {
    anyhow::ensure!(
        !with_parameters,
        "--resume continues the run in {} with its own config.toml: it takes no parameters",
        dir.display()
    );
    let path = dir.join(series::CONFIG_FILE);
    anyhow::ensure!(
        path.is_file(),
        "cannot resume: {} not found",
        path.display()
    );
    Ok(crate::config::Config::from_file(&path)?)
}

pub fn check_threads(flag: &str, n: usize) -> Result<()> {
    anyhow::ensure!(
        n <= MAX_THREADS,
        "invalid {flag} {n}: must be between 0 (one per core) and {MAX_THREADS}"
    );
    Ok(())
}

pub fn check_stall_after(v: Option<f64>) -> Result<()> {
    if let Some(v) = v {
        anyhow::ensure!(
            v.is_finite() && v > 0.0,
            "invalid --stall-after {v}: must be a number of seconds > 0"
        );
    }
    Ok(())
}

pub fn check_px(width: u32, height: u32) -> Result<()> {
    for (flag, v) in [("--width-px", width), ("--height-px", height)] {
        anyhow::ensure!(
            PX_RANGE.contains(&v),
            "invalid {flag} {v}: must be between {} and {} pixels",
            PX_RANGE.start(),
            PX_RANGE.end()
        );
    }
    Ok(())
}

/// Between 1 and [`MAX_PANELS`] values of `flag`, one silo each.
pub fn check_panels(flag: &str, n: usize) -> Result<()> {
    anyhow::ensure!(
        (1..=MAX_PANELS).contains(&n),
        "invalid {flag}: between 1 and {MAX_PANELS} values"
    );
    Ok(())
}

/// The folder a file is to be written into must exist (nothing is created
/// for it), checked before any work.
pub fn check_parent(flag: &str, path: &Path) -> Result<()> {
    let parent = series::parent_folder(path);
    anyhow::ensure!(
        parent.is_dir(),
        "invalid {flag} {}: folder {} {}",
        path.display(),
        parent.display(),
        series::why_not_a_directory(parent)
    );
    anyhow::ensure!(
        !path.is_dir(),
        "invalid {flag} {}: it is a folder, not a file name",
        path.display()
    );
    Ok(())
}
