//! The `#SBATCH` options of a sweep's job array, declared once: the flags
//! of `silo sweep --slurm`, the `[slurm]` table of a grid file and
//! `DIR/slurm.toml` are all this one type, merged by [`SlurmOptions::overlaid`].

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Tasks at once when no throttle is given.
pub const DEFAULT_THROTTLE: u32 = 100;
/// Job name when none is given.
pub const DEFAULT_JOB_NAME: &str = "silo-sweep";

/// The `#SBATCH` options of a sweep's job array. Unset ones are left to the
/// cluster's defaults. The flags of `silo sweep` (each doc line below is its
/// help), the `[slurm]` table of a grid file and `DIR/slurm.toml` (the keys
/// are the field names). Declared in the order of `slurm.toml`; the flags
/// keep their own order in `--help`.
#[derive(clap::Args, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmOptions {
    /// Job name (#SBATCH --job-name) [default: silo-sweep].
    #[arg(long, display_order = 108)]
    pub job_name: Option<String>,
    /// SLURM partition (#SBATCH --partition).
    #[arg(long, display_order = 101)]
    pub partition: Option<String>,
    /// Time limit of each task (#SBATCH --time), e.g. 2:00:00.
    #[arg(long, display_order = 102)]
    pub time: Option<String>,
    /// Memory of each task (#SBATCH --mem), e.g. 2G.
    #[arg(long, display_order = 103)]
    pub mem: Option<String>,
    /// CPUs of each task (#SBATCH --cpus-per-task): threads for the series' replicas.
    #[arg(long, display_order = 104)]
    pub cpus_per_task: Option<u32>,
    /// SLURM account (#SBATCH --account).
    #[arg(long, display_order = 105)]
    pub account: Option<String>,
    /// At most M tasks at once (#SBATCH --array=0-N%M) [default: 100].
    #[arg(long, value_name = "M", display_order = 106)]
    pub throttle: Option<u32>,
    /// Any other #SBATCH option, verbatim (repeatable), e.g. --sbatch-option=--qos=long.
    #[arg(
        long = "sbatch-option",
        value_name = "OPTION",
        allow_hyphen_values = true,
        display_order = 109
    )]
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extra: Vec<String>,
}

impl SlurmOptions {
    /// These options, with every option set in `over` replaced by its value
    /// there (and `over`'s extra options added).
    pub fn overlaid(&self, over: &SlurmOptions) -> SlurmOptions {
        fn pick<T: Clone>(a: &Option<T>, b: &Option<T>) -> Option<T> {
            b.clone().or_else(|| a.clone())
        }
        let mut extra = self.extra.clone();
        for e in &over.extra {
            if !extra.contains(e) {
                extra.push(e.clone());
            }
        }
        SlurmOptions {
            job_name: pick(&self.job_name, &over.job_name),
            partition: pick(&self.partition, &over.partition),
            time: pick(&self.time, &over.time),
            mem: pick(&self.mem, &over.mem),
            cpus_per_task: pick(&self.cpus_per_task, &over.cpus_per_task),
            account: pick(&self.account, &over.account),
            throttle: pick(&self.throttle, &over.throttle),
            extra,
        }
    }

    /// The tasks at once.
    pub fn throttle(&self) -> u32 {
        self.throttle.unwrap_or(DEFAULT_THROTTLE)
    }

    /// Refuse what would break the job script (sbatch checks the rest).
    pub fn validate(&self) -> Result<()> {
        let texts = [
            ("job_name", &self.job_name),
            ("partition", &self.partition),
            ("time", &self.time),
            ("mem", &self.mem),
            ("account", &self.account),
        ];
        for (key, v) in texts {
            if let Some(v) = v {
                if v.trim().is_empty() || v.chars().any(|c| c.is_whitespace() || c.is_control()) {
                    bail!("invalid SLURM option {key} = {v:?}: it must be one word");
                }
            }
        }
        for e in &self.extra {
            if !e.starts_with('-') || e.chars().any(|c| c == '\n' || c == '\r') {
                bail!(
                    "invalid extra sbatch option {e:?}: one option on one line, starting with '-'"
                );
            }
        }
        if self.cpus_per_task == Some(0) {
            bail!("invalid SLURM option cpus_per_task = 0: at least 1");
        }
        if self.throttle == Some(0) {
            bail!("invalid SLURM option throttle = 0: at least 1 task at once");
        }
        Ok(())
    }

    pub(crate) fn from_toml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        toml::from_str(&text).with_context(|| format!("malformed {}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_overlay_and_validate() {
        let a = SlurmOptions {
            partition: Some("short".into()),
            time: Some("1:00:00".into()),
            extra: vec!["--qos=low".into()],
            ..Default::default()
        };
        let b = SlurmOptions {
            time: Some("2:00:00".into()),
            throttle: Some(4),
            extra: vec!["--nice=10".into()],
            ..Default::default()
        };
        let c = a.overlaid(&b);
        assert_eq!(c.partition.as_deref(), Some("short"));
        assert_eq!(c.time.as_deref(), Some("2:00:00"));
        assert_eq!(c.throttle(), 4);
        assert_eq!(c.extra, ["--qos=low", "--nice=10"]);
        assert!(c.validate().is_ok());
        let bad = SlurmOptions {
            partition: Some("a b".into()),
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        let bad = SlurmOptions {
            throttle: Some(0),
            ..Default::default()
        };
        assert!(bad.validate().is_err());
    }
}
