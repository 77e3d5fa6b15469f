//! The clogging protocol of one silo (MODEL.md §4) as an explicit state
//! machine:
//!
//! ```text
//! Settling --(KE <= E_rest for the window)--> open the outlet --> Flowing
//! Flowing  --(KE <= E_rest for the window)--> record the avalanche,
//!             break the arch, and Flowing again (or Finished)
//! ```
//!
//! Each step of [`Replica::advance`] is one time step of the silo; passages,
//! relocations and the energy sums of the avalanche in progress are updated
//! as they happen.

use crate::config::{Config, RestEnergy};
use crate::engine::Params;
use crate::silo::{arch, BottomLoads, Geometry, Silo, SiloError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Laboratory units: `d = 1 mm`, `g = 9.81 m/s^2`.
pub mod lab {
    /// `tau = sqrt(d/g)` in seconds.
    pub const TAU_S: f64 = 0.010_096_375_546_923_96;
    /// `(d/tau)^2 = g d` in mm^2/s^2 (kinetic energy per unit mass).
    pub const ENERGY_MM2_S2: f64 = 9810.0;
}

/// One avalanche, as written to `avalanches.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Avalanche {
    /// Replica (independent silo) it belongs to.
    pub replica: u32,
    /// Index within its replica, from 0.
    pub index: u32,
    /// Grains that passed the outlet since the flow was started.
    pub size: u64,
    /// The first avalanche after opening (left out of the statistics by default).
    pub transient: bool,
    /// Whether the blocking arch broken after it was found (false: the three
    /// grains nearest the outlet were removed instead).
    pub arch_found: bool,
    /// When the flow was started (outlet opened or arch broken), tau.
    pub start_tau: f64,
    pub first_passage_tau: Option<f64>,
    pub last_passage_tau: Option<f64>,
    /// `T`: from the first to the last passage.
    pub duration_tau: f64,
    pub duration_s: f64,
    /// When the clog was detected (end of the quiet window), tau.
    pub clog_tau: f64,
    /// `(s - 1) / T`; empty for `s <= 1`.
    pub flow_rate_per_tau: Option<f64>,
    pub flow_rate_per_s: Option<f64>,
    /// Mean translational kinetic energy of the grains inside the silo while
    /// it flowed (first to last passage), m g d; empty when `T = 0`.
    pub kinetic_energy: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    /// The same for the rotational energy.
    pub rotational_energy: Option<f64>,
    pub rotational_energy_mm2_s2: Option<f64>,
    /// The same for the pile alone (relocated grains still falling excluded).
    pub pile_energy: Option<f64>,
    pub pile_energy_mm2_s2: Option<f64>,
    /// Grains in the blocking arch found at the clog (0 if none).
    pub arch_grains: u32,
    /// Grains removed to restart the flow.
    pub removed_grains: u32,
}

/// Where the protocol of one silo stands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Phase {
    /// Grains falling onto the closed outlet; `quiet` steps at or below
    /// `E_rest` so far, and the sum of their kinetic energies.
    Settling { quiet: u64, quiet_sum: f64 },
    /// The outlet is open and an avalanche is in progress (or the silo is
    /// quiet and about to be declared clogged).
    Flowing(Flow),
    /// The replica holds all its avalanches.
    Finished,
}

/// The avalanche in progress.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Flow {
    pub start_step: u64,
    pub passages: u64,
    pub first_step: Option<u64>,
    pub last_step: u64,
    /// Consecutive steps at or below `E_rest`.
    pub quiet: u64,
    /// Energy sums since the start, and their values at the first and last passage.
    running: [f64; 3],
    at_first: [f64; 3],
    at_last: [f64; 3],
}

/// Failures of the protocol.
#[derive(Debug, thiserror::Error)]
pub enum ProtocolError {
    #[error(transparent)]
    Silo(#[from] SiloError),
    #[error("the fill did not settle within settle_max_tau = {max_tau} tau (kinetic energy {ke:.3e} > E_rest = {e_rest:.3e} m g d); raise protocol.settle_max_tau")]
    NotSettled { max_tau: f64, ke: f64, e_rest: f64 },
    #[error("replica {replica}: the avalanche that started at t = {start:.1} tau has not clogged after protocol.avalanche_max_tau = {max_tau:.3e} tau ({passages} grains passed): the outlet may be too wide to clog, or the grains never come to rest; raise protocol.avalanche_max_tau to wait longer")]
    NoClog {
        replica: u32,
        start: f64,
        max_tau: f64,
        passages: u64,
    },
    #[error("replica {replica}: {run} avalanches of size 0 in a row (at t = {time:.1} tau): removing arch grains does not restart the flow, so the unclogging is broken")]
    ZeroRun { replica: u32, run: u32, time: f64 },
}

/// What happened in a step that the caller may want to know.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// The fill settled and the outlet was opened.
    Opened { kinetic_energy: f64 },
    /// An avalanche ended in a clog and was recorded.
    Avalanche(Box<Avalanche>),
    /// The replica has all its avalanches.
    Finished,
}

/// Steps between two sanity checks of the state (a check costs about one step).
pub const SANITY_EVERY: u64 = 1000;

/// One silo running the protocol until it holds its share of avalanches.
pub struct Replica {
    pub index: u32,
    pub silo: Silo,
    pub rng: ChaCha8Rng,
    pub phase: Phase,
    /// Avalanches this replica must record (not counting its transient).
    pub target: u64,
    pub records: Vec<Avalanche>,
    e_rest: f64,
    rest_energy: RestEnergy,
    removal: arch::Removal,
    /// The threshold of the clog criterion: `e_rest`, or under
    /// [`RestEnergy::Opening`] the opening energy once the outlet is open.
    clog_threshold: f64,
    window: u64,
    settle_max_steps: u64,
    /// Steps one avalanche may flow before the run gives up on a clog.
    flow_max_steps: u64,
    max_zero_run: u32,
    zero_run: u32,
    include_transient: bool,
    /// Kinetic energy measured when the outlet was opened.
    pub opening_energy: Option<f64>,
    /// Mean kinetic energy over the quiet window that opened the outlet.
    pub opening_mean: Option<f64>,
    /// Loads on the closed outlet and the bottom of the settled pile, just
    /// before the outlet opened.
    pub opening_loads: Option<BottomLoads>,
    pub total_passages: u64,
    /// Keep the state of the silo at each clog, before the arch is broken
    /// (for snapshots).
    pub keep_clogs: bool,
    pub last_clog: Option<ClogState>,
}

/// Everything of a replica that evolves: with the configuration it was made
/// from, it continues the run bit for bit (checkpoints).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReplicaState {
    pub index: u32,
    pub target: u64,
    pub world: crate::engine::World,
    pub passed: Vec<bool>,
    pub in_flight: Vec<bool>,
    pub open: bool,
    pub rng: ChaCha8Rng,
    pub phase: Phase,
    pub records: Vec<Avalanche>,
    pub zero_run: u32,
    pub opening_energy: Option<f64>,
    pub opening_mean: Option<f64>,
    pub opening_loads: Option<BottomLoads>,
    pub settled_top: Option<f64>,
    pub total_passages: u64,
}

impl Replica {
    /// The state to checkpoint (a copy; the replica is untouched).
    pub fn state(&self) -> ReplicaState {
        ReplicaState {
            index: self.index,
            target: self.target,
            world: self.silo.world.clone(),
            passed: self.silo.tracker.passed.clone(),
            in_flight: self.silo.tracker.in_flight.clone(),
            open: self.silo.open,
            rng: self.rng.clone(),
            phase: self.phase.clone(),
            records: self.records.clone(),
            zero_run: self.zero_run,
            opening_energy: self.opening_energy,
            opening_mean: self.opening_mean,
            opening_loads: self.opening_loads,
            settled_top: self.silo.settled_top,
            total_passages: self.total_passages,
        }
    }

    /// The replica of `cfg` continued from `state`.
    pub fn restore(cfg: &Config, state: ReplicaState) -> Result<Self, ProtocolError> {
        let mut r = Self::build(cfg, state.index, state.target);
        r.silo.world = state.world;
        r.silo.tracker.passed = state.passed;
        r.silo.tracker.in_flight = state.in_flight;
        r.silo.open = state.open;
        r.rng = state.rng;
        r.phase = state.phase;
        r.records = state.records;
        r.zero_run = state.zero_run;
        r.opening_energy = state.opening_energy;
        r.opening_mean = state.opening_mean;
        r.opening_loads = state.opening_loads;
        r.silo.settled_top = state.settled_top;
        r.total_passages = state.total_passages;
        r.clog_threshold = r.threshold_after_opening();
        Ok(r)
    }
}

/// The silo at the moment a clog was detected, with its blocking arch.
#[derive(Clone, Debug)]
pub struct ClogState {
    pub time_tau: f64,
    pub pos: Vec<[f64; 2]>,
    pub vel: Vec<[f64; 2]>,
    pub omega: Vec<f64>,
    /// The blocking arch (empty if none was found).
    pub arch: Vec<usize>,
    /// Index of the avalanche that ended in this clog.
    pub avalanche: u32,
}

/// The seed of replica `k`: SplitMix64 of the series seed and the index, so
/// that replicas are independent and a series is the same on any machine.
pub fn replica_seed(seed: u64, k: u32) -> u64 {
    let mut z = seed ^ (u64::from(k) + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Replica {
    /// Build the silo of `cfg` and fill it (the grains start falling at the
    /// first step). `target` is this replica's share of the avalanches.
    pub fn new(cfg: &Config, index: u32, target: u64) -> Result<Self, ProtocolError> {
        let mut r = Self::build(cfg, index, target);
        r.silo
            .fill(cfg.silo.grains as usize, cfg.silo.fill_packing, &mut r.rng)?;
        Ok(r)
    }

    /// The empty silo of `cfg` with its generator, before the fill.
    fn build(cfg: &Config, index: u32, target: u64) -> Self {
        let geometry = Geometry {
            width: cfg.silo.width,
            outlet: cfg.silo.outlet,
            base_spacing: cfg.silo.base_spacing,
            convention: cfg.silo.outlet_convention,
        };
        let dt = cfg.dt();
        let mut params = Params::new(&cfg.contact, dt, cfg.protocol.gravity, cfg.numerics.skin)
            .with_wall_friction(cfg.silo.wall_friction);
        params.isa = cfg.numerics.isa;
        let mut silo = Silo::new(geometry, params, cfg.silo.relocate_below);
        silo.reinjection = cfg.silo.reinjection;
        silo.reinjection_gap = cfg.silo.reinjection_gap;
        silo.reinjection_height = cfg.silo.reinjection_height;
        silo.energy_every = cfg.protocol.energy_every;
        Self {
            index,
            silo,
            rng: ChaCha8Rng::seed_from_u64(replica_seed(cfg.seed, index)),
            phase: Phase::Settling {
                quiet: 0,
                quiet_sum: 0.0,
            },
            target,
            records: vec![],
            e_rest: cfg.rest_energy(),
            rest_energy: cfg.protocol.rest_energy,
            removal: cfg.protocol.removal,
            clog_threshold: cfg.rest_energy(),
            window: cfg.protocol.clog_window,
            settle_max_steps: (cfg.settle_max_tau() / dt).ceil() as u64,
            flow_max_steps: (cfg.avalanche_max_tau() / dt).ceil() as u64,
            max_zero_run: cfg.protocol.max_zero_run,
            zero_run: 0,
            include_transient: cfg.protocol.include_transient,
            opening_energy: None,
            opening_mean: None,
            opening_loads: None,
            total_passages: 0,
            keep_clogs: false,
            last_clog: None,
        }
    }

    pub fn e_rest(&self) -> f64 {
        self.e_rest
    }

    /// The threshold of the clog criterion (the settling uses `e_rest`).
    pub fn clog_threshold(&self) -> f64 {
        self.clog_threshold
    }

    fn threshold_after_opening(&self) -> f64 {
        match (self.rest_energy, self.opening_mean) {
            (RestEnergy::Opening, Some(mean)) => mean,
            _ => self.e_rest,
        }
    }

    /// Avalanches recorded that count towards the target.
    pub fn counted(&self) -> u64 {
        self.records
            .iter()
            .filter(|a| self.include_transient || !a.transient)
            .count() as u64
    }

    pub fn is_finished(&self) -> bool {
        self.phase == Phase::Finished
    }

    /// Run to the end, calling `on_step` after every step (for progress and
    /// output; it decides itself what to do when).
    pub fn run(
        &mut self,
        mut on_step: impl FnMut(&Replica, Option<&Event>) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        while !self.is_finished() {
            let event = self.advance()?;
            on_step(self, event.as_ref())?;
        }
        Ok(())
    }

    /// One time step of the protocol.
    pub fn advance(&mut self) -> Result<Option<Event>, ProtocolError> {
        let step = self.silo.step(&mut self.rng)?;
        let steps = self.silo.world.steps;
        if steps.is_multiple_of(SANITY_EVERY) {
            self.silo.check_sanity()?;
            if let Phase::Flowing(f) = &self.phase {
                if steps - f.start_step > self.flow_max_steps {
                    let dt = self.silo.params.dt;
                    return Err(ProtocolError::NoClog {
                        replica: self.index,
                        start: f.start_step as f64 * dt,
                        max_tau: self.flow_max_steps as f64 * dt,
                        passages: f.passages,
                    });
                }
            }
        }
        match &mut self.phase {
            Phase::Settling { quiet, quiet_sum } => {
                if step.kinetic_energy <= self.e_rest {
                    *quiet += 1;
                    *quiet_sum += step.kinetic_energy;
                } else {
                    (*quiet, *quiet_sum) = (0, 0.0);
                }
                if *quiet >= self.window {
                    self.opening_mean = Some(*quiet_sum / *quiet as f64);
                    self.clog_threshold = self.threshold_after_opening();
                    self.opening_loads = Some(self.silo.bottom_loads());
                    self.silo.open_outlet();
                    self.opening_energy = Some(step.kinetic_energy);
                    self.phase = Phase::Flowing(Flow {
                        start_step: steps,
                        ..Flow::default()
                    });
                    return Ok(Some(Event::Opened {
                        kinetic_energy: step.kinetic_energy,
                    }));
                }
                if steps >= self.settle_max_steps {
                    return Err(ProtocolError::NotSettled {
                        max_tau: self.settle_max_steps as f64 * self.silo.params.dt,
                        ke: step.kinetic_energy,
                        e_rest: self.e_rest,
                    });
                }
                Ok(None)
            }
            Phase::Flowing(flow) => {
                let e = step.energies;
                for (acc, v) in flow
                    .running
                    .iter_mut()
                    .zip([e.inside, e.rotational, e.pile])
                {
                    *acc += v;
                }
                if step.passages > 0 {
                    if flow.first_step.is_none() {
                        flow.first_step = Some(steps);
                        flow.at_first = flow.running;
                    }
                    flow.passages += u64::from(step.passages);
                    self.total_passages += u64::from(step.passages);
                    flow.last_step = steps;
                    flow.at_last = flow.running;
                }
                let quiet_now = step.kinetic_energy <= self.clog_threshold;
                flow.quiet = if quiet_now { flow.quiet + 1 } else { 0 };
                if flow.quiet < self.window {
                    return Ok(None);
                }
                let flow = std::mem::take(flow);
                self.clogged(flow).map(Some)
            }
            Phase::Finished => Ok(Some(Event::Finished)),
        }
    }

    /// The silo is clogged: record the avalanche, break the arch, go on.
    fn clogged(&mut self, flow: Flow) -> Result<Event, ProtocolError> {
        // No record from a broken state.
        self.silo.check_sanity()?;
        let dt = self.silo.params.dt;
        let steps = self.silo.world.steps;
        let arch = self.silo.blocking_arch();
        if self.keep_clogs {
            let w = &self.silo.world;
            self.last_clog = Some(ClogState {
                time_tau: steps as f64 * dt,
                pos: w.pos.clone(),
                vel: w.vel.clone(),
                omega: w.omega.clone(),
                arch: arch.clone().unwrap_or_default(),
                avalanche: self.records.len() as u32,
            });
        }
        let removed = match &arch {
            Some(a) => arch::grains_to_remove(
                self.removal,
                a,
                &self.silo.world.pos,
                [self.silo.geometry.centre(), 0.0],
                &mut self.rng,
            ),
            None => self.silo.nearest_outlet(3),
        };
        let record = self.record(
            &flow,
            arch.as_ref().map(|a| a.len()),
            removed.len(),
            dt,
            steps,
        );
        for &g in &removed {
            self.silo.relocate_on_top(g, &mut self.rng);
        }

        self.zero_run = if record.size == 0 {
            self.zero_run + 1
        } else {
            0
        };
        if self.zero_run >= self.max_zero_run {
            return Err(ProtocolError::ZeroRun {
                replica: self.index,
                run: self.zero_run,
                time: steps as f64 * dt,
            });
        }
        self.records.push(record.clone());
        self.phase = if self.counted() >= self.target {
            Phase::Finished
        } else {
            Phase::Flowing(Flow {
                start_step: steps,
                ..Flow::default()
            })
        };
        Ok(Event::Avalanche(Box::new(record)))
    }

    fn record(
        &self,
        flow: &Flow,
        arch_len: Option<usize>,
        removed: usize,
        dt: f64,
        steps: u64,
    ) -> Avalanche {
        let size = flow.passages;
        let (first, last) = match flow.first_step {
            Some(f) => (Some(f as f64 * dt), Some(flow.last_step as f64 * dt)),
            None => (None, None),
        };
        let span_steps = flow.first_step.map_or(0, |f| flow.last_step - f);
        let duration = span_steps as f64 * dt;
        let rate = (size >= 2 && duration > 0.0).then(|| (size - 1) as f64 / duration);
        let mean = |k: usize| {
            (span_steps > 0).then(|| (flow.at_last[k] - flow.at_first[k]) / span_steps as f64)
        };
        let lab = |v: Option<f64>| v.map(|e| e * lab::ENERGY_MM2_S2);
        let (ke, rot, pile) = (mean(0), mean(1), mean(2));
        Avalanche {
            replica: self.index,
            index: self.records.len() as u32,
            size,
            transient: self.records.is_empty(),
            arch_found: arch_len.is_some(),
            start_tau: flow.start_step as f64 * dt,
            first_passage_tau: first,
            last_passage_tau: last,
            duration_tau: duration,
            duration_s: duration * lab::TAU_S,
            clog_tau: steps as f64 * dt,
            flow_rate_per_tau: rate,
            flow_rate_per_s: rate.map(|q| q / lab::TAU_S),
            kinetic_energy: ke,
            kinetic_energy_mm2_s2: lab(ke),
            rotational_energy: rot,
            rotational_energy_mm2_s2: lab(rot),
            pile_energy: pile,
            pile_energy_mm2_s2: lab(pile),
            arch_grains: arch_len.unwrap_or(0) as u32,
            removed_grains: removed as u32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lab_units() {
        assert!((lab::TAU_S - (1e-3f64 / 9.81).sqrt()).abs() < 1e-15);
        assert!((lab::ENERGY_MM2_S2 - 9.81 * 1e3).abs() < 1e-9);
    }

    #[test]
    fn replica_seeds_differ() {
        let s: Vec<u64> = (0..8).map(|k| replica_seed(1, k)).collect();
        for i in 0..8 {
            for j in i + 1..8 {
                assert_ne!(s[i], s[j]);
            }
        }
        assert_ne!(replica_seed(1, 0), replica_seed(2, 0));
    }
}
