//! `silo`: soft-disk molecular dynamics of clogging in a 2D silo.
//!
//! Layers, each importing only those below it (`docs/architecture.md`,
//! enforced by `tests/architecture.rs`):
//! - [`engine`]: grains, contacts, neighbour lists, integration;
//! - [`silo`]: geometry, fill, outlet, reinjection, arches;
//! - [`config`]: every parameter of a series, validated;
//! - [`series`]: the clogging protocol of one replica, a series of replicas,
//!   its schedule, outputs, checkpoints and records;
//! - [`pictures`]: snapshots, movies and ParaView frames of replicas, and the
//!   picture outputs a run registers;
//! - [`study`]: sweeps of many series (here or on SLURM), variants, their
//!   status, the benchmark;
//! - [`cli`]: the `silo` command line over all of them.
//!
//! The results schema (file layout, records, summary, units, estimators)
//! is the crate `silo_results`, shared with the analysis.

pub mod cli;
pub mod config;
pub mod engine;
pub mod pictures;
pub mod series;
pub mod silo;
pub mod study;

/// The message of a panic's payload (`&str` or `String`; otherwise a
/// placeholder).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}
