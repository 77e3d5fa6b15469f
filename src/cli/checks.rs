//! Checks of flags shared by several subcommands, made before any work.

use crate::series;
use anyhow::Result;
use std::fmt::Display;
use std::path::Path;

/// How a message names what the user gave: the command line's flag
/// (`--threads 2000`) or the Python package's keyword argument
/// (`threads=2000`), so that each reads the words they typed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Spelling {
    #[default]
    Flag,
    Keyword,
}

impl Spelling {
    /// The argument whose flag is `--long`.
    pub fn name(self, long: &str) -> String {
        match self {
            Spelling::Flag => format!("--{long}"),
            Spelling::Keyword => long.replace('-', "_"),
        }
    }

    /// The argument whose flag is `--long`, given `value`.
    pub fn given(self, long: &str, value: impl Display) -> String {
        match self {
            Spelling::Flag => format!("--{long} {value}"),
            Spelling::Keyword => format!("{}={value}", self.name(long)),
        }
    }
}

/// Most worker threads or jobs a flag may ask for.
const MAX_THREADS: usize = 1024;

/// Picture sizes the renderer accepts (pixels per side).
const PX_RANGE: std::ops::RangeInclusive<u32> = 16..=16384;

/// Most silos side by side in one picture or movie.
pub const MAX_PANELS: usize = 16;

/// The configuration `--resume DIR` continues with: the folder's own
/// `config.toml`. `with_parameters`: parameters were given too, which a
/// resumed run refuses (it cannot change what it continues).
pub fn resume_config(
    s: Spelling,
    dir: &Path,
    with_parameters: bool,
) -> Result<crate::config::Config> {
    anyhow::ensure!(
        !with_parameters,
        "{} continues the run in {} with its own config.toml: it takes no parameters",
        s.name("resume"),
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

/// Threads or jobs of the flag `--long`.
pub fn check_threads(s: Spelling, long: &str, n: usize) -> Result<()> {
    anyhow::ensure!(
        n <= MAX_THREADS,
        "invalid {}: must be between 0 (one per core) and {MAX_THREADS}",
        s.given(long, n)
    );
    Ok(())
}

pub fn check_stall_after(s: Spelling, v: Option<f64>) -> Result<()> {
    if let Some(v) = v {
        anyhow::ensure!(
            v.is_finite() && v > 0.0,
            "invalid {}: must be a number of seconds > 0",
            s.given("stall-after", v)
        );
    }
    Ok(())
}

pub fn check_px(s: Spelling, width: u32, height: u32) -> Result<()> {
    for (long, v) in [("width-px", width), ("height-px", height)] {
        anyhow::ensure!(
            PX_RANGE.contains(&v),
            "invalid {}: must be between {} and {} pixels",
            s.given(long, v),
            PX_RANGE.start(),
            PX_RANGE.end()
        );
    }
    Ok(())
}

/// Between 1 and [`MAX_PANELS`] values of `--long`, one silo each.
pub fn check_panels(s: Spelling, long: &str, n: usize) -> Result<()> {
    anyhow::ensure!(
        (1..=MAX_PANELS).contains(&n),
        "invalid {}: between 1 and {MAX_PANELS} values",
        s.name(long)
    );
    Ok(())
}

/// The folder a file (of `--long`) is to be written into must exist
/// (nothing is created for it), checked before any work.
pub fn check_parent(s: Spelling, long: &str, path: &Path) -> Result<()> {
    let parent = series::parent_folder(path);
    let given = s.given(long, path.display());
    anyhow::ensure!(
        parent.is_dir(),
        "invalid {given}: folder {} {}",
        parent.display(),
        series::why_not_a_directory(parent)
    );
    anyhow::ensure!(
        !path.is_dir(),
        "invalid {given}: it is a folder, not a file name"
    );
    Ok(())
}
