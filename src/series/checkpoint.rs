//! Checkpoints and the append-only avalanche log of each replica.
//!
//! A checkpoint holds the whole state of a replica ([`ReplicaState`]: grains,
//! contact histories and neighbour list, generator, protocol phase, records,
//! counters). Taking one only copies the state: no rebuild, no re-sort, so
//! the trajectory is the same with or without checkpoints. Files are written
//! atomically (temporary file, fsync, rename): a kill at any moment leaves
//! the previous checkpoint intact.
//!
//! Format 4 (this one) ends with an 8-byte FNV-1a 64 checksum (little
//! endian) of every byte before it; [`load`] verifies it and refuses a
//! damaged file as damaged. Formats 3 (the same layout without the
//! checksum), 2 and 1 (older layouts, upgraded field by field) are still
//! resumed, with a warning that they cannot be verified.

use crate::config::Config;
use crate::series::protocol::ReplicaState;
use crate::series::PROVENANCE;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use silo_results::io::write_atomic;
use silo_results::layout::checkpoint_path;
use std::path::Path;

/// Version of the checkpoint layout; bump when [`ReplicaState`] changes.
/// Format 4: the layout of format 3, then a checksum.
pub const FORMAT: u32 = 4;
/// The current layout without a checksum: resumed, unverified.
pub const FORMAT_UNCHECKED: u32 = 3;
/// The layout before the opening loads, no checksum: upgraded on resume
/// (see `legacy`), unverified.
pub const FORMAT_UNCHECKED_V2: u32 = 2;
/// The layout of silo 0.2.0 (before wall friction and the opening mean),
/// no checksum: upgraded on resume, unverified.
pub const FORMAT_UNCHECKED_V1: u32 = 1;
/// Bytes of the checksum at the end of a format-4 file.
const CHECKSUM_BYTES: usize = 8;

/// FNV-1a 64 of `bytes`: every change of a single byte changes it.
pub fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// A checkpoint file: a header, then the state as it is (`S` is the
/// replica's state, or a reference to it when saving).
#[derive(Serialize, Deserialize)]
struct Checkpoint<S = ReplicaState> {
    format: u32,
    silo_version: String,
    git_commit: String,
    /// The configuration the replica runs (must match on resume).
    config: String,
    /// Wall time spent on this replica before the checkpoint.
    wall_seconds: f64,
    state: S,
}

impl<S> Checkpoint<S> {
    /// The same checkpoint with its state converted, in the current format
    /// (the upgrades of older layouts).
    fn upgraded<T>(self, f: impl FnOnce(S) -> Result<T>) -> Result<Checkpoint<T>> {
        Ok(Checkpoint {
            format: FORMAT,
            silo_version: self.silo_version,
            git_commit: self.git_commit,
            config: self.config,
            wall_seconds: self.wall_seconds,
            state: f(self.state)?,
        })
    }
}

/// Write the checkpoint of one replica; returns its size in bytes.
pub fn save(dir: &Path, cfg: &Config, state: &ReplicaState, wall_seconds: f64) -> Result<usize> {
    let path = checkpoint_path(dir, state.index);
    let parent = path.parent().expect("checkpoint has a folder");
    std::fs::create_dir_all(parent)
        .with_context(|| format!("cannot create {}", parent.display()))?;
    let ck = Checkpoint {
        format: FORMAT,
        silo_version: PROVENANCE.version.into(),
        git_commit: PROVENANCE.commit.into(),
        config: cfg.to_toml(),
        wall_seconds,
        state,
    };
    let mut bytes = bincode::serialize(&ck).context("cannot encode checkpoint")?;
    let sum = checksum(&bytes);
    bytes.extend_from_slice(&sum.to_le_bytes());
    write_atomic(&path, &bytes)?;
    Ok(bytes.len())
}

/// A checkpoint read back by [`load`].
#[derive(Debug)]
pub struct Loaded {
    pub state: ReplicaState,
    /// Wall time spent on the replica before the checkpoint.
    pub wall_seconds: f64,
    /// `Some(warning)` when the file could not be verified (format 1, no checksum).
    pub unverified: Option<String>,
}

/// Earlier versions whose trajectories are this version's, bit for bit, and
/// whose checkpoint layouts this version reads: their checkpoints resume.
/// A version that changes one bit of a trajectory leaves this list empty.
pub const SAME_TRAJECTORIES: &[&str] = &["0.2.0"];

/// A checkpoint written by silo `v` can be resumed by this version.
fn resumes(v: &str) -> bool {
    v == PROVENANCE.version || SAME_TRAJECTORIES.contains(&v)
}

/// The last checkpoint of a replica, if any. Refuses a damaged checkpoint
/// (checksum mismatch, undecodable), one of another version or layout, and
/// one of another configuration (compared by value: the checkpoint's
/// config text is parsed into the current [`Config`], keys it lacks taking
/// their defaults).
pub fn load(dir: &Path, cfg: &Config, replica: u32) -> Result<Option<Loaded>> {
    let path = checkpoint_path(dir, replica);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(e).with_context(|| format!("cannot read checkpoint {}", path.display()))
        }
    };
    let version = PROVENANCE.version;
    let damaged = |why: &str| {
        anyhow::anyhow!(
            "checkpoint {} is damaged ({why}): refusing to resume from it. Delete it to run this replica again from its start (the same results, in more time), or start the run again in a new directory",
            path.display()
        )
    };
    let sum_ok = |bytes: &[u8]| {
        bytes.len() > CHECKSUM_BYTES && {
            let (body, tail) = bytes.split_at(bytes.len() - CHECKSUM_BYTES);
            tail == checksum(body).to_le_bytes()
        }
    };
    let intact = sum_ok(&bytes);
    // A checksummed file whose format number was damaged into an older one.
    let damaged_current = || {
        let mut b = bytes.clone();
        b[..4].copy_from_slice(&FORMAT.to_le_bytes());
        sum_ok(&b)
    };
    // The header fields come first: read them alone so that an incompatible
    // layout is reported as such, not as a decoding error.
    let head: Option<(u32, String)> = bincode::deserialize(&bytes).ok();
    let other_version = |format: u32, v: &str| {
        anyhow::anyhow!(
            "checkpoint {} was written by silo {v} (checkpoint format {format}); this is silo {version} (format {FORMAT}, or 1 to {FORMAT_UNCHECKED} unverified): it cannot be resumed by this version. Resume it with silo {v}, or start the run again in a new directory",
            path.display(),
        )
    };
    let unverified = |format: u32| {
        format!(
            "checkpoint {} predates checksums (format {format}): it cannot be verified, resuming it as it is",
            path.display()
        )
    };
    let plausible =
        |v: &str| !v.is_empty() && v.len() <= 64 && v.bytes().all(|b| b.is_ascii_graphic());
    let decode = |body: &[u8]| -> Result<Checkpoint> {
        bincode::deserialize(body).map_err(|e| damaged(&format!("cannot decode it: {e}")))
    };
    let (ck, unverified) = match head {
        Some((FORMAT, v)) if intact => {
            if !resumes(&v) {
                return Err(other_version(FORMAT, &v));
            }
            (decode(&bytes[..bytes.len() - CHECKSUM_BYTES])?, None)
        }
        Some((FORMAT, _)) => return Err(damaged("its checksum does not match its contents")),
        Some((FORMAT_UNCHECKED | FORMAT_UNCHECKED_V2 | FORMAT_UNCHECKED_V1, _))
            if damaged_current() =>
        {
            return Err(damaged(&format!(
                "its format number was changed from {FORMAT}; the rest is intact"
            )))
        }
        Some((FORMAT_UNCHECKED, v)) if resumes(&v) => {
            (decode(&bytes)?, Some(unverified(FORMAT_UNCHECKED)))
        }
        Some((FORMAT_UNCHECKED_V2, v)) if resumes(&v) => {
            let old: Checkpoint<legacy::V2State> = bincode::deserialize(&bytes)
                .map_err(|e| damaged(&format!("cannot decode it: {e}")))?;
            (
                old.upgraded(|s| Ok(s.upgrade()))?,
                Some(unverified(FORMAT_UNCHECKED_V2)),
            )
        }
        Some((FORMAT_UNCHECKED_V1, v)) if resumes(&v) => {
            let old: Checkpoint<legacy::V1State> = bincode::deserialize(&bytes)
                .map_err(|e| damaged(&format!("cannot decode it: {e}")))?;
            let settling = matches!(old.state.phase, legacy::V1Phase::Settling { .. });
            let mut warning = unverified(FORMAT_UNCHECKED_V1);
            if settling {
                warning += "; it was taken while the fill settled, so this replica's opening_mean_kinetic_energy (summary.json) counts only the quiet steps after it";
            }
            (
                old.upgraded(legacy::V1State::upgrade)
                    .map_err(|e| damaged(&format!("{e:#}")))?,
                Some(warning),
            )
        }
        Some((format, v)) => {
            // One flipped bit away from a layout this version writes: damage.
            let one_flip = [
                FORMAT,
                FORMAT_UNCHECKED,
                FORMAT_UNCHECKED_V2,
                FORMAT_UNCHECKED_V1,
            ]
            .iter()
            .any(|k| (format ^ k).count_ones() == 1);
            if one_flip || !plausible(&v) {
                return Err(damaged(&format!(
                    "its header names checkpoint format {format}, which no silo writes"
                )));
            }
            if !resumes(&v) {
                return Err(other_version(format, &v));
            }
            bail!(
                "checkpoint {} names checkpoint format {format}; this is silo {version} (format {FORMAT}, or 1 to {FORMAT_UNCHECKED} unverified): it cannot be resumed by this version. If no other build of silo {version} wrote it, it is damaged; start the run again in a new directory",
                path.display()
            );
        }
        None if bytes.len() < 16 => return Err(damaged("truncated")),
        None => return Err(damaged("its header is unreadable")),
    };
    let theirs = Config::from_toml(&ck.config).map_err(|e| {
        anyhow::anyhow!(
            "checkpoint {} holds a configuration this version cannot read ({e}): refusing to resume",
            path.display()
        )
    })?;
    if theirs != *cfg {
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
    Ok(Some(Loaded {
        state: ck.state,
        wall_seconds: ck.wall_seconds,
        unverified,
    }))
}

/// The layouts of formats 1 (silo 0.2.0) and 2, read to resume their
/// checkpoints: the same fields in the same order, less those added since
/// (format 2: the opening loads; format 1 also the walls' spring
/// elongations, zero for smooth walls, the settling's energy sum, the
/// opening mean and the settled top), which the upgrades fill in. With the
/// default choices (smooth walls, surface reinjection, per-grain threshold)
/// none of them moves a trajectory.
mod legacy {
    use crate::engine::neighbours::NeighbourList;
    use crate::engine::Walls;
    use crate::series::protocol::{Avalanche, Flow, Phase, ReplicaState};
    use crate::silo::SiloState;
    use anyhow::{Context, Result};
    use rand_chacha::ChaCha8Rng;
    use serde::{Deserialize, Serialize};

    #[derive(Deserialize)]
    pub struct V2State {
        index: u32,
        target: u64,
        world: crate::engine::World,
        passed: Vec<bool>,
        in_flight: Vec<bool>,
        open: bool,
        rng: ChaCha8Rng,
        phase: Phase,
        records: Vec<Avalanche>,
        zero_run: u32,
        opening_energy: Option<f64>,
        opening_mean: Option<f64>,
        settled_top: Option<f64>,
        total_passages: u64,
    }

    impl V2State {
        /// The state in the current layout (no opening loads).
        pub fn upgrade(self) -> ReplicaState {
            let s = self;
            ReplicaState {
                index: s.index,
                target: s.target,
                silo: SiloState {
                    world: s.world,
                    passed: s.passed,
                    in_flight: s.in_flight,
                    open: s.open,
                },
                rng: s.rng,
                phase: s.phase,
                records: s.records,
                zero_run: s.zero_run,
                opening_energy: s.opening_energy,
                opening_mean: s.opening_mean,
                opening_loads: None,
                settled_top: s.settled_top,
                total_passages: s.total_passages,
            }
        }
    }

    #[derive(Serialize, Deserialize)]
    struct V1World {
        pos: Vec<[f64; 2]>,
        vel: Vec<[f64; 2]>,
        angle: Vec<f64>,
        omega: Vec<f64>,
        force: Vec<[f64; 2]>,
        torque: Vec<f64>,
        fixed: Vec<[f64; 2]>,
        walls: Walls,
        neighbours: NeighbourList,
        steps: u64,
        rebuild_requested: bool,
        forces_valid: bool,
    }

    /// The world in the current layout (re-encoded, so that the engine's
    /// private fields need no constructor here).
    #[derive(Serialize)]
    struct WorldNow<'a> {
        pos: &'a Vec<[f64; 2]>,
        vel: &'a Vec<[f64; 2]>,
        angle: &'a Vec<f64>,
        omega: &'a Vec<f64>,
        force: &'a Vec<[f64; 2]>,
        torque: &'a Vec<f64>,
        fixed: &'a Vec<[f64; 2]>,
        walls: Walls,
        wall_zeta: Vec<f64>,
        neighbours: &'a NeighbourList,
        steps: u64,
        rebuild_requested: bool,
        forces_valid: bool,
    }

    #[derive(Deserialize)]
    pub enum V1Phase {
        Settling { quiet: u64 },
        Flowing(Flow),
        Finished,
    }

    #[derive(Deserialize)]
    pub struct V1State {
        index: u32,
        target: u64,
        world: V1World,
        passed: Vec<bool>,
        in_flight: Vec<bool>,
        open: bool,
        rng: ChaCha8Rng,
        pub phase: V1Phase,
        records: Vec<Avalanche>,
        zero_run: u32,
        opening_energy: Option<f64>,
        total_passages: u64,
    }

    impl V1State {
        /// The state in the current layout.
        pub fn upgrade(self) -> Result<ReplicaState> {
            let s = self;
            let w = &s.world;
            let now = WorldNow {
                pos: &w.pos,
                vel: &w.vel,
                angle: &w.angle,
                omega: &w.omega,
                force: &w.force,
                torque: &w.torque,
                fixed: &w.fixed,
                walls: w.walls,
                wall_zeta: vec![0.0; w.pos.len()],
                neighbours: &w.neighbours,
                steps: w.steps,
                rebuild_requested: w.rebuild_requested,
                forces_valid: w.forces_valid,
            };
            let world = bincode::deserialize(&bincode::serialize(&now)?)
                .context("cannot upgrade the grains' state")?;
            Ok(ReplicaState {
                index: s.index,
                target: s.target,
                silo: SiloState {
                    world,
                    passed: s.passed,
                    in_flight: s.in_flight,
                    open: s.open,
                },
                rng: s.rng,
                phase: match s.phase {
                    V1Phase::Settling { quiet } => Phase::Settling {
                        quiet,
                        quiet_sum: 0.0,
                    },
                    V1Phase::Flowing(f) => Phase::Flowing(f),
                    V1Phase::Finished => Phase::Finished,
                },
                records: s.records,
                zero_run: s.zero_run,
                opening_energy: s.opening_energy,
                opening_mean: None,
                opening_loads: None,
                settled_top: None,
                total_passages: s.total_passages,
            })
        }
    }
}
