//! The folder of one series, file by file:
//!
//! ```text
//! config.toml        the complete configuration it ran with
//! avalanches.csv     one row per avalanche (see `avalanche`)
//! summary.json       the series statistics (see `summary`); written last
//! provenance.json    version, commit and command line of every run
//! checkpoint/        replica-KKK.bin while it runs (removed at the end)
//! replicas/          replica-KKK.csv, each replica's log of avalanches
//! snapshots/         pictures of clogs (on request)
//! vtk/               ParaView frames (on request)
//! ```

use std::path::{Path, PathBuf};

pub const CONFIG_FILE: &str = "config.toml";
pub const AVALANCHES_FILE: &str = "avalanches.csv";
pub const SUMMARY_FILE: &str = "summary.json";
pub const PROVENANCE_FILE: &str = "provenance.json";
/// Every file a series writes into its folder.
pub const SERIES_FILES: [&str; 4] = [CONFIG_FILE, AVALANCHES_FILE, SUMMARY_FILE, PROVENANCE_FILE];

pub const CHECKPOINT_DIR: &str = "checkpoint";
pub const REPLICAS_DIR: &str = "replicas";
pub const SNAPSHOTS_DIR: &str = "snapshots";
pub const VTK_DIR: &str = "vtk";
/// Every folder a series writes into its folder.
pub const SERIES_DIRS: [&str; 4] = [CHECKPOINT_DIR, REPLICAS_DIR, SNAPSHOTS_DIR, VTK_DIR];

/// The variant of a sweep that changes nothing: `DIR/series/baseline/`.
pub const BASELINE_VARIANT: &str = "baseline";

/// The variant of the baseline's run `k` with seeds of its own,
/// `replicate=k` (`silo sweep --replicates`; the analysis calls the
/// baseline's own folder `replicate=1`).
pub fn replicate_variant(k: u32) -> String {
    format!("replicate={k}")
}

/// `Some(k)` for a variant folder `replicate=k` with `k >= 2` (replicate 1
/// is the baseline's own folder).
pub fn replicate_of(variant: &str) -> Option<u32> {
    let k: u32 = variant.strip_prefix("replicate=")?.parse().ok()?;
    (k >= 2).then_some(k)
}

/// Where `silo analyze` writes, inside the folder it analyses.
pub const ANALYSIS_DIR: &str = "analysis";

/// Replica `k`'s checkpoint.
pub fn checkpoint_path(series: &Path, replica: u32) -> PathBuf {
    series
        .join(CHECKPOINT_DIR)
        .join(format!("replica-{replica:03}.bin"))
}

/// Replica `k`'s log of avalanches.
pub fn replica_log_path(series: &Path, replica: u32) -> PathBuf {
    series
        .join(REPLICAS_DIR)
        .join(format!("replica-{replica:03}.csv"))
}

/// Suffix of the folder a sweep writes a series into until it is finished
/// (`D3_G10.partial`, renamed `D3_G10` at the end).
pub const PARTIAL_SUFFIX: &str = ".partial";

/// The folder `dir` will be once finished, if it holds an unfinished series
/// (its `config.toml` and the replicas' logs, no `summary.json` yet): a
/// sweep's `D3_G10.partial` becomes `D3_G10`, and a `silo run` folder in
/// progress keeps its name.
pub fn unfinished_series(dir: &Path) -> Option<PathBuf> {
    let usable = dir.join(CONFIG_FILE).is_file()
        && dir.join(REPLICAS_DIR).is_dir()
        && !is_finished_series(dir);
    usable.then(|| finished_name(dir).unwrap_or_else(|| dir.to_path_buf()))
}

/// The path a `*.partial` folder will have once its series is finished
/// (the suffix dropped); `None` for any other path. Names only, no disk.
pub fn finished_name(partial: &Path) -> Option<PathBuf> {
    let name = partial
        .file_name()?
        .to_str()?
        .strip_suffix(PARTIAL_SUFFIX)?;
    (!name.is_empty()).then(|| partial.with_file_name(name))
}

/// Whether `dir` holds a finished series: `summary.json` is written last,
/// so with it the folder is complete.
pub fn is_finished_series(dir: &Path) -> bool {
    dir.join(SUMMARY_FILE).is_file() && dir.join(AVALANCHES_FILE).is_file()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unfinished_series_is_a_folder_with_its_config_and_logs_and_no_summary() {
        let tmp = tempfile::tempdir().unwrap();
        let tmp = tmp.path();
        let dir = tmp.join("D3_G10.partial");
        std::fs::create_dir_all(dir.join(REPLICAS_DIR)).unwrap();
        assert_eq!(unfinished_series(&dir), None, "no config.toml yet");
        std::fs::write(dir.join(CONFIG_FILE), "").unwrap();
        assert_eq!(unfinished_series(&dir), Some(tmp.join("D3_G10")));
        // A `silo run` folder in progress keeps its name.
        let run = tmp.join("run-1");
        std::fs::create_dir_all(run.join(REPLICAS_DIR)).unwrap();
        std::fs::write(run.join(CONFIG_FILE), "").unwrap();
        assert_eq!(unfinished_series(&run), Some(run.clone()));
        std::fs::write(run.join(SUMMARY_FILE), "{}").unwrap();
        std::fs::write(run.join(AVALANCHES_FILE), "").unwrap();
        assert_eq!(unfinished_series(&run), None, "finished");
    }

    #[test]
    fn only_replicates_from_two_up_are_replicates() {
        assert_eq!(replicate_of("replicate=2"), Some(2));
        assert_eq!(replicate_of("replicate=17"), Some(17));
        assert_eq!(replicate_of("replicate=1"), None);
        assert_eq!(replicate_of("replicate=x"), None);
        assert_eq!(replicate_of("silo.grains=315"), None);
        assert_eq!(replicate_variant(3), "replicate=3");
    }
}
