//! Replicates of the baseline (`silo sweep --replicates K`: variants
//! `replicate=2` … `replicate=K`, the baseline with seeds of its own) pooled
//! with it.
//!
//! Every comparison at a point shares the baseline's one draw there. With
//! replicates, the reference is the pool of all K runs: at each `(D,
//! Gamma)` their avalanches taken as one series (they are independent draws
//! of one configuration, so every statistic and every fit is computed from
//! the pooled avalanches exactly as from a longer series). Each replicate
//! is then compared with the pool of the *others* (leave one out), so its
//! row measures the baseline's own scatter against an independent
//! reference: `|z|` beyond 3 there says the errors are not honest. The
//! baseline's own folder is replicate 1 (`replicate=1` in the table).

use crate::input::{SeriesData, Summary};
use crate::study::same;
use std::path::PathBuf;

/// The names of the replicates' variant folders, as `silo sweep` writes them.
pub use silo_results::layout::{
    replicate_of as replicate_number, replicate_variant as replicate_name,
};

/// The label of a pool of replicates: their names joined by " + ".
pub fn pool_label<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    names.into_iter().collect::<Vec<_>>().join(" + ")
}

/// Several runs of one configuration merged point by point: for every `(D,
/// Gamma)` any member has, one series holding every member's avalanches
/// there, in member order. Its folder lists the members' folders joined by
/// " + "; its summary keeps only what pooling leaves true (the point, the
/// avalanches, the cost). A point that some members lack is pooled from
/// those that have it, with a warning.
pub fn pool(members: &[(String, Vec<SeriesData>)], warnings: &mut Vec<String>) -> Vec<SeriesData> {
    let mut points: Vec<(f64, f64)> = Vec::new();
    for (_, data) in members {
        for d in data {
            if !points
                .iter()
                .any(|&(o, g)| same(o, d.outlet) && same(g, d.gravity))
            {
                points.push((d.outlet, d.gravity));
            }
        }
    }
    let mut pooled = Vec::new();
    for (outlet, gravity) in points {
        let here: Vec<(&str, &SeriesData)> = members
            .iter()
            .filter_map(|(name, data)| {
                data.iter()
                    .find(|d| same(d.outlet, outlet) && same(d.gravity, gravity))
                    .map(|d| (name.as_str(), d))
            })
            .collect();
        if here.len() < members.len() {
            warnings.push(format!(
                "pooled baseline at D={outlet} Γ={gravity}: only {} of the {} replicates have a finished series there ({})",
                here.len(),
                members.len(),
                pool_label(here.iter().map(|h| h.0))
            ));
        }
        let sum = |f: &dyn Fn(&Summary) -> Option<u64>| -> Option<u64> {
            here.iter().map(|h| f(&h.1.summary)).sum()
        };
        let replicas = |f: &dyn Fn(&Summary) -> Option<&Vec<f64>>| -> Option<Vec<f64>> {
            here.iter()
                .map(|h| f(&h.1.summary).cloned())
                .collect::<Option<Vec<_>>>()
                .map(|v| v.concat())
        };
        let summary = Summary {
            outlet: Some(outlet),
            gravity: Some(gravity),
            avalanches: sum(&|s| s.avalanches),
            grain_steps: sum(&|s| s.grain_steps),
            wall_seconds: here.iter().map(|h| h.1.summary.wall_seconds).sum(),
            // Every run's replicas: the pool's means are over all of them.
            outlet_pressure: replicas(&|s| s.outlet_pressure.as_ref()),
            bottom_pressure: replicas(&|s| s.bottom_pressure.as_ref()),
            clog_threshold: replicas(&|s| s.clog_threshold.as_ref()),
            weight_per_width: here.first().and_then(|h| h.1.summary.weight_per_width),
            // The runs differ in their seeds only: the same contact.
            contact: here.first().and_then(|h| h.1.summary.contact),
            ..Summary::default()
        };
        let folders: Vec<String> = here
            .iter()
            .map(|h| h.1.rel_path.display().to_string())
            .collect();
        pooled.push(SeriesData {
            rel_path: PathBuf::from(pool_label(folders.iter().map(String::as_str))),
            outlet,
            gravity,
            summary,
            avalanches: here
                .iter()
                .flat_map(|h| h.1.avalanches.iter().cloned())
                .collect(),
            // Unfinished if any run is: its plan, the runs' plans summed.
            unfinished: here.iter().any(|h| h.1.unfinished.is_some()).then(|| {
                here.iter()
                    .map(|h| {
                        let rows = h.1.avalanches.len() as u64;
                        h.1.unfinished.or(h.1.summary.avalanches).unwrap_or(rows)
                    })
                    .sum()
            }),
        });
    }
    pooled
}
