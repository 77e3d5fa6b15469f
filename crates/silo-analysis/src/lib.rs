//! silo-analysis: reads the result files of a sweep of silo-clogging series
//! and writes every table and figure of the study (docs/model.md §5–§7).
//!
//! It never runs a simulation. [`analyze()`] finds the series folders below a
//! sweep directory, recomputes each series' statistics from its
//! `avalanches.csv`, performs the cross-series analysis and writes
//! `DIR/analysis/` (CSV and JSON tables, SVG and PNG figures, `report.html`).
//!
//! A sweep with variants (`DIR/series/<variant>/D3_G0.1/`) is analysed per
//! variant, never pooled: the baseline's analysis is `DIR/analysis/`, each
//! other variant's `DIR/analysis/variants/<variant>/`, and
//! [`sensitivity`] compares every variant with the baseline
//! (`DIR/analysis/sensitivity.{csv,json,svg,png}`).
//!
//! The modules, from the bottom up (each imports only those above it in
//! this list): the primitives `fit`, `collapse`, `plot`, `table` and
//! `input`; `options` (the choices and the methods they make); `stats` (one
//! series); `study` (the fits across series); `sensitivity` (variants
//! against the baseline); `findings` (the [`AnalysisReport`]); `claims`
//! (the study's claims tested on it); its outputs
//! `tables`, `figures` and `report`; and `analyze`, which drives them all.

pub mod claims;
pub mod collapse;
pub mod figures;
pub mod findings;
pub mod fit;
pub mod input;
pub mod options;
pub mod plot;
pub mod report;
pub mod sensitivity;
pub mod stats;
pub mod study;
pub mod table;
pub mod tables;

mod analyze;

pub use analyze::{analyze, analyze_until, variant_of, Interrupted};
pub use findings::{AnalysisReport, VariantLink};
pub use options::{methods, AnalysisOptions, LimitMethod};
