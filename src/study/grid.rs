//! The grid file read whole (its `[slurm]` table included) and the flags
//! of `silo sweep` that make a plan over it.

use super::plan::SweepPlan;
use super::slurm::SlurmOptions;
use super::variants::{parse_variant, parse_vary, Design};
use crate::config::Config;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// A grid file read whole: the plan, its `jobs` (which changes no result,
/// so it is not part of the plan) and its `[slurm]` table.
#[derive(Clone, Debug, Default)]
pub struct Grid {
    pub plan: SweepPlan,
    pub jobs: Option<usize>,
    /// The `#SBATCH` options of the `[slurm]` table (default when absent).
    pub slurm: SlurmOptions,
}

impl Grid {
    /// Read a grid file that may hold a `[slurm]` table.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read grid {}", path.display()))?;
        let mut table: toml::Table = toml::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}", e.message()))
            .with_context(|| format!("malformed grid {}", path.display()))?;
        let slurm = match table.remove("slurm") {
            Some(v) => v
                .try_into::<SlurmOptions>()
                .map_err(|e| anyhow::anyhow!("{}", e.message()))
                .with_context(|| format!("malformed [slurm] table in {}", path.display()))?,
            None => SlurmOptions::default(),
        };
        let rest = toml::to_string(&table).expect("a TOML table always serialises");
        let (plan, jobs) = SweepPlan::from_toml_str(&rest)
            .with_context(|| format!("malformed grid {}", path.display()))?;
        Ok(Self { plan, jobs, slurm })
    }
}

/// A comma-separated list of numbers (`2.5,3,3.5`), as flags take them.
pub fn number_list(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|v| v.trim().parse::<f64>().map_err(|e| format!("{v:?}: {e}")))
        .collect()
}

/// The flags of `silo sweep` that make its plan: each replaces (or, for
/// `--vary` and `--variant`, adds to) what the grid file says, which
/// replaces the defaults of [`SweepPlan::default`].
// The flags' help names TOML tables ([base], [vary]), not items.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(clap::Args, Clone, Debug, Default)]
pub struct PlanArgs {
    /// Outlet widths D, comma-separated.
    #[arg(long, value_parser = number_list, allow_hyphen_values = true)]
    pub outlets: Option<std::vec::Vec<f64>>,
    /// Gravities Gamma, comma-separated.
    #[arg(long, value_parser = number_list, allow_hyphen_values = true)]
    pub gravities: Option<std::vec::Vec<f64>>,
    /// Avalanches per series, at every outlet (it replaces the grid's
    /// `avalanches_at` too) [default: 20, or the grid's].
    #[arg(long)]
    pub avalanches: Option<u64>,
    /// Seed of the sweep; each series derives its own from it and its (D, Gamma).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The grid as TOML (outlets, gravities, avalanches, seed, [base]); flags override it.
    #[arg(long)]
    pub grid: Option<PathBuf>,
    /// Base configuration of every series (any key of a run's config.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Vary a configuration key: KEY=V1,V2,... (repeatable; e.g.
    /// contact.damping=reduced_mass or silo.wall_friction=0.3,0.6). Each
    /// variant's series go to DIR/series/<KEY=V>/D.._G../; adds to the grid's [vary].
    #[arg(long = "vary", value_name = "KEY=V1,V2")]
    pub vary: Vec<String>,
    /// Add one variant that sets several keys at once: 'KEY=V KEY2=V2'
    /// (repeatable; e.g. 'silo.width=30 silo.grains=1050'); adds to the grid's [[variant]].
    #[arg(long = "variant", value_name = "'KEY=V KEY2=V2'")]
    pub variant: Vec<String>,
    /// How --vary keys combine: one factor at a time (the baseline plus each
    /// value alone) or the full product [default: ofat, or the grid's].
    #[arg(long, value_enum)]
    pub design: Option<Design>,
    /// Run the baseline K times with independent seeds (K >= 1): each
    /// further run is a variant `replicate=k`, which measures the
    /// baseline's own scatter [default: 1, or the grid's].
    #[arg(long, value_name = "K")]
    pub replicates: Option<u32>,
    /// Leave the point D:GAMMA out of the grid (repeatable; e.g. 3.5:0.1
    /// with --outlets 3,3.5 --gravities 0.1,3); adds to the grid's `exclude`.
    #[arg(long, value_name = "D:GAMMA", value_parser = point, allow_hyphen_values = true)]
    pub exclude: Vec<[f64; 2]>,
}

/// A point of the grid as a flag takes it: `D:GAMMA` (`3.5:0.1`).
pub fn point(s: &str) -> Result<[f64; 2], String> {
    let (d, g) = s
        .split_once(':')
        .ok_or_else(|| format!("{s:?}: a point is D:GAMMA, e.g. 3.5:0.1"))?;
    let num = |v: &str| v.trim().parse::<f64>().map_err(|e| format!("{v:?}: {e}"));
    Ok([num(d)?, num(g)?])
}

impl PlanArgs {
    /// The grid (the file's, or the defaults) with the flags applied. The
    /// plan is not validated yet.
    pub fn grid(&self) -> Result<Grid> {
        let mut grid = match &self.grid {
            Some(p) => Grid::read(p)?,
            None => Grid::default(),
        };
        self.apply(&mut grid.plan)?;
        Ok(grid)
    }

    /// Replace (or extend) what the flags set in `plan`.
    fn apply(&self, plan: &mut SweepPlan) -> Result<()> {
        if let Some(p) = &self.config {
            plan.base = Config::from_file(p)?;
        }
        if let Some(v) = &self.outlets {
            plan.outlets = v.clone();
        }
        if let Some(v) = &self.gravities {
            plan.gravities = v.clone();
        }
        if let Some(v) = self.avalanches {
            plan.avalanches = v;
            plan.avalanches_at.clear();
        }
        if let Some(v) = self.seed {
            plan.seed = v;
        }
        for arg in &self.vary {
            let (key, values) = parse_vary(arg)?;
            plan.vary.entry(key).or_default().extend(values);
        }
        for arg in &self.variant {
            plan.variants.push(parse_variant(arg)?);
        }
        if let Some(d) = self.design {
            plan.design = d;
        }
        if let Some(k) = self.replicates {
            plan.replicates = k;
        }
        plan.exclude.extend(self.exclude.iter().copied());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_and_grid_file_share_one_set_of_defaults() {
        let flags = PlanArgs {
            outlets: Some(vec![3.0]),
            gravities: Some(vec![1.0]),
            ..PlanArgs::default()
        }
        .grid()
        .unwrap()
        .plan;
        let (file, _) = SweepPlan::from_toml_str("outlets = [3]\ngravities = [1]\n").unwrap();
        assert_eq!(flags, file);
        assert_eq!((flags.avalanches, flags.seed), (20, 1));
    }

    #[test]
    fn exclude_takes_points_as_d_colon_gamma_and_adds_to_the_grid() {
        assert_eq!(point("3.5:0.1"), Ok([3.5, 0.1]));
        assert!(point("3.5,0.1").unwrap_err().contains("D:GAMMA"));
        assert!(point("3.5:x").is_err());
        let (mut plan, _) = SweepPlan::from_toml_str(
            "outlets = [3, 3.5]\ngravities = [0.1, 3]\nexclude = [[3.5, 0.1]]\n",
        )
        .unwrap();
        PlanArgs {
            exclude: vec![[3.0, 3.0]],
            ..PlanArgs::default()
        }
        .apply(&mut plan)
        .unwrap();
        assert_eq!(plan.exclude, [[3.5, 0.1], [3.0, 3.0]]);
        let folders: Vec<String> = plan
            .series()
            .unwrap()
            .into_iter()
            .map(|s| s.folder)
            .collect();
        assert_eq!(folders, ["series/D3_G0.1", "series/D3.5_G3"]);
    }
}
