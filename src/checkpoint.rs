//! Checkpoints and the append-only avalanche log of each replica.
//!
//! A checkpoint holds the whole state of a replica ([`ReplicaState`]: grains,
//! contact histories and neighbour list, generator, protocol phase, records,
//! counters). Taking one only copies the state: no rebuild, no re-sort, so
//! the trajectory is the same with or without checkpoints. Files are written
//! atomically (temporary file, fsync, rename): a kill at any moment leaves
//! the previous checkpoint intact.

use crate::config::Config;
use crate::protocol::{Avalanche, ReplicaState};
use crate::series::{provenance, write_atomic};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Version of the checkpoint layout; bump when [`ReplicaState`] changes.
pub const FORMAT: u32 = 3;

#[derive(Serialize, Deserialize)]
struct Checkpoint {
    format: u32,
    silo_version: String,
    git_commit: String,
    /// The configuration the replica runs (must match on resume).
    config: String,
    /// Wall time spent on this replica before the checkpoint.
    wall_seconds: f64,
    state: ReplicaState,
}

pub fn checkpoint_path(dir: &Path, replica: u32) -> PathBuf {
    dir.join("checkpoint")
        .join(format!("replica-{replica:03}.bin"))
}

pub fn log_path(dir: &Path, replica: u32) -> PathBuf {
    dir.join("replicas")
        .join(format!("replica-{replica:03}.csv"))
}

/// Write the checkpoint of one replica; returns its size in bytes.
pub fn save(dir: &Path, cfg: &Config, state: ReplicaState, wall_seconds: f64) -> Result<usize> {
    let path = checkpoint_path(dir, state.index);
    let parent = path.parent().expect("checkpoint has a folder");
    std::fs::create_dir_all(parent)
        .with_context(|| format!("cannot create {}", parent.display()))?;
    let (version, commit) = provenance();
    let ck = Checkpoint {
        format: FORMAT,
        silo_version: version.into(),
        git_commit: commit.into(),
        config: cfg.to_toml(),
        wall_seconds,
        state,
    };
    let bytes = bincode::serialize(&ck).context("cannot encode checkpoint")?;
    write_atomic(&path, &bytes)?;
    Ok(bytes.len())
}

/// The last checkpoint of a replica, if any: its state and the wall time
/// spent before it. Refuses a checkpoint of another version or configuration.
pub fn load(dir: &Path, cfg: &Config, replica: u32) -> Result<Option<(ReplicaState, f64)>> {
    let path = checkpoint_path(dir, replica);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(e).with_context(|| format!("cannot read checkpoint {}", path.display()))
        }
    };
    let (version, _) = provenance();
    // The header fields come first: read them alone so that an incompatible
    // layout is reported as such, not as a decoding error.
    let head: (u32, String) = bincode::deserialize(&bytes)
        .with_context(|| format!("checkpoint {} is not a silo checkpoint", path.display()))?;
    if head.0 != FORMAT || head.1 != version {
        bail!(
            "checkpoint {} was written by silo {} (checkpoint format {}); this is silo {version} (format {FORMAT}): it cannot be resumed by this version. Resume it with silo {}, or start the run again in a new directory",
            path.display(),
            head.1,
            head.0,
            head.1
        );
    }
    let ck: Checkpoint = bincode::deserialize(&bytes)
        .with_context(|| format!("checkpoint {} is damaged", path.display()))?;
    if ck.config != cfg.to_toml() {
        bail!(
            "checkpoint {} belongs to another configuration than {}/config.toml: refusing to resume",
            path.display(),
            dir.display()
        );
    }
    if ck.state.index != replica {
        bail!(
            "checkpoint {} holds replica {}, not {replica}",
            path.display(),
            ck.state.index
        );
    }
    Ok(Some((ck.state, ck.wall_seconds)))
}

/// The append-only log of one replica's avalanches (CSV, a row per
/// avalanche, flushed and synced as each is recorded).
pub struct AvalancheLog {
    file: std::fs::File,
}

/// What [`AvalancheLog::open`] had to mend.
#[derive(Debug, Default, PartialEq)]
pub struct Repair {
    /// The last line had no end (killed while writing it).
    pub torn_line: bool,
    /// Complete rows beyond the checkpoint, dropped (they will be recomputed identically).
    pub extra_rows: usize,
}

impl AvalancheLog {
    /// Open the log of `replica` so that it holds exactly `records` (the
    /// checkpoint's), repairing a torn last line or rows written after it.
    pub fn open(dir: &Path, replica: u32, records: &[Avalanche]) -> Result<(Self, Repair)> {
        let path = log_path(dir, replica);
        let parent = path.parent().expect("log has a folder");
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
        let expected = crate::series::avalanches_csv(records)?;
        let mut repair = Repair::default();
        match std::fs::read(&path) {
            Ok(existing) if existing == expected => {}
            Ok(existing) => {
                repair.torn_line = !existing.is_empty() && !existing.ends_with(b"\n");
                let rows = |b: &[u8]| b.split(|&c| c == b'\n').filter(|l| !l.is_empty()).count();
                repair.extra_rows =
                    rows(&existing).saturating_sub(rows(&expected) + usize::from(repair.torn_line));
                write_atomic(&path, &expected)?;
            }
            Err(_) => write_atomic(&path, &expected)?,
        }
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        Ok((Self { file }, repair))
    }

    /// Append one avalanche, flushed to disk.
    pub fn append(&mut self, a: &Avalanche) -> Result<()> {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(vec![]);
        w.serialize(a)?;
        let row = w.into_inner()?;
        self.file
            .write_all(&row)
            .context("cannot append to the avalanche log")?;
        self.file
            .sync_data()
            .context("cannot sync the avalanche log")?;
        Ok(())
    }
}
