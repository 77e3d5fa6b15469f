//! `silo`: soft-disk molecular dynamics of clogging in a 2D silo.
//!
//! Layers, each knowing only the one below:
//! - [`engine`]: grains, contacts, neighbour lists, integration;
//! - [`silo`]: geometry, fill, outlet, reinjection, arches;
//! - [`protocol`]: the clogging series of one silo as a state machine;
//! - [`series`] and [`stats`]: replicas, records, statistics, result files;
//! - [`config`]: every parameter, validated;
//! - [`study`]: sweeps of many series (here or on SLURM), their status, the benchmark;
//! - [`cli`]: the `silo` command line over all of them.

pub mod checkpoint;
pub mod cli;
pub mod config;
pub mod engine;
pub mod protocol;
pub mod series;
pub mod silo;
pub mod stats;
pub mod study;
pub mod visual;

/// The message of a panic's payload (`&str` or `String`; otherwise a
/// placeholder).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}
