//! The results schema of `silo`, shared by the simulator and the analysis
//! (and knowing nothing of either): what a series folder holds and how each
//! file is spelled, the lab units, how files are written, and the one set of
//! estimators every number of a series comes from.
//!
//! - [`layout`]: folder layout and file names;
//! - [`units`]: the lab units (one `tau`);
//! - [`avalanche`]: the avalanche record, the schema of `avalanches.csv`;
//! - [`summary`]: `summary.json` and the series statistics in it;
//! - [`estimators`]: mean and sem, `Q`, `E_k`, the exponential-law check;
//! - [`io`]: atomic writes and provenance.

pub mod avalanche;
pub mod estimators;
pub mod io;
pub mod layout;
pub mod summary;
pub mod units;

pub use avalanche::Avalanche;
pub use summary::{SeriesStats, Summary};
