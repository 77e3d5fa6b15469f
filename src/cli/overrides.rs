//! The flags that set configuration keys (`--outlet`, `--gravity`,
//! `--seed`, ...), declared once: `silo run` takes them all, and `snapshot`,
//! `movie` and `bench` set their silos through the same type.

use super::checks::Spelling;
use crate::config::{Config, ConfigError};
use anyhow::Result;
use clap::Args;
use std::path::Path;

/// Flags override the configuration file, which overrides the defaults.
/// Each field is one flag and one key; unset ones change nothing.
#[derive(Args, Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Outlet width D (grain diameters) [default: 3].
    #[arg(long, allow_negative_numbers = true)]
    pub outlet: Option<f64>,
    /// Gravity Gamma, in units of g [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub gravity: Option<f64>,
    /// Avalanches to record in the statistics [default: 20].
    #[arg(long)]
    pub avalanches: Option<u64>,
    /// Seed of the series [default: 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Independent silos run in parallel and pooled into one series [default: 1].
    #[arg(long)]
    pub replicas: Option<u32>,
    /// Number of mobile grains [default: 630].
    #[arg(long)]
    pub grains: Option<u32>,
    /// Silo width W [default: 18].
    #[arg(long, allow_negative_numbers = true)]
    pub width: Option<f64>,
    /// Time step (tau) [default: the schedule of docs/model.md §4].
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
}

impl Overrides {
    /// Whether any of the flags is given.
    pub fn any(&self) -> bool {
        *self != Self::default()
    }

    /// Set in `cfg` every key whose flag is given.
    pub fn apply(&self, cfg: &mut Config) {
        if let Some(v) = self.outlet {
            cfg.silo.outlet = v;
        }
        if let Some(v) = self.gravity {
            cfg.protocol.gravity = v;
        }
        if let Some(v) = self.avalanches {
            cfg.avalanches = v;
        }
        if let Some(v) = self.seed {
            cfg.seed = v;
        }
        if let Some(v) = self.replicas {
            cfg.replicas = v;
        }
        if let Some(v) = self.grains {
            cfg.silo.grains = v;
        }
        if let Some(v) = self.width {
            cfg.silo.width = v;
        }
        if self.dt.is_some() {
            cfg.numerics.dt = self.dt;
        }
    }

    /// Each flag: its long name, the configuration key it sets, and
    /// whether it is given.
    fn flags(&self) -> [(&'static str, &'static str, bool); 8] {
        [
            ("outlet", "silo.outlet", self.outlet.is_some()),
            ("gravity", "protocol.gravity", self.gravity.is_some()),
            ("avalanches", "avalanches", self.avalanches.is_some()),
            ("seed", "seed", self.seed.is_some()),
            ("replicas", "replicas", self.replicas.is_some()),
            ("grains", "silo.grains", self.grains.is_some()),
            ("width", "silo.width", self.width.is_some()),
            ("dt", "numerics.dt", self.dt.is_some()),
        ]
    }

    /// The configuration key the flag `--long` sets (`silo.outlet` for
    /// `--outlet`).
    pub fn key(long: &str) -> Option<&'static str> {
        let flags = Self::default().flags();
        flags.iter().find(|f| f.0 == long).map(|f| f.1)
    }

    /// A refusal of the configuration, in the words of the flag given for
    /// the refused key when one was (in Python: `invalid outlet=0.5: ...`
    /// rather than `` invalid `silo.outlet` = 0.5: ... ``). The command
    /// line's words name the key, as a file's refusal does.
    pub fn refusal(&self, s: Spelling, e: ConfigError) -> anyhow::Error {
        if let (Spelling::Keyword, ConfigError::Invalid { key, value, why }) = (s, &e) {
            if let Some(f) = self.flags().iter().find(|f| f.1 == *key && f.2) {
                return anyhow::anyhow!("invalid {}: {why}", s.given(f.0, value));
            }
        }
        e.into()
    }
}

/// One validated configuration per panel of a picture or movie: `base`
/// with each panel's flags; and their warnings, each once.
pub fn panels(
    base: &Config,
    panels: impl IntoIterator<Item = Overrides>,
) -> Result<(Vec<Config>, Vec<String>)> {
    let (mut cfgs, mut warnings) = (vec![], vec![]);
    for p in panels {
        let mut c = base.clone();
        p.apply(&mut c);
        for w in c.validate()? {
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
        cfgs.push(c);
    }
    Ok((cfgs, warnings))
}

/// The configuration file `path` (any key of a run's config.toml), or the
/// defaults.
pub fn base_config(path: Option<&Path>) -> Result<Config> {
    Ok(match path {
        Some(p) => Config::from_file(p)?,
        None => Config::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Args, FromArgMatches};

    /// Each flag of [`Overrides`], given alone, sets a key and counts as
    /// given (so `--resume` refuses it), whatever flags are added later.
    #[test]
    fn every_override_flag_changes_the_config_and_counts_as_given() {
        let cmd = Overrides::augment_args(clap::Command::new("t"));
        let longs: Vec<String> = cmd
            .get_arguments()
            .filter_map(|a| a.get_long().map(String::from))
            .collect();
        assert_eq!(longs.len(), 8, "{longs:?}");
        let defaults = toml::Value::try_from(Config::default()).unwrap();
        for long in longs {
            let m = Overrides::augment_args(clap::Command::new("t"))
                .try_get_matches_from(["t", &format!("--{long}"), "2"])
                .unwrap();
            let o = Overrides::from_arg_matches(&m).unwrap();
            assert!(o.any(), "--{long}");
            let mut c = Config::default();
            o.apply(&mut c);
            assert_ne!(c, Config::default(), "--{long} sets no key");
            // The key the flag is said to set is the one it sets.
            let mut changed = vec![];
            let set = toml::Value::try_from(&c).unwrap();
            crate::study::keys::differences(&defaults, &set, &mut changed);
            let key = Overrides::key(&long).unwrap_or_else(|| panic!("--{long} has no key"));
            assert_eq!(changed.len(), 1, "--{long}: {changed:?}");
            assert!(
                changed[0].starts_with(&format!("{key}: ")),
                "--{long}: {changed:?}"
            );
        }
        assert!(!Overrides::default().any());
    }
}
