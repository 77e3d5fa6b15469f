//! The clogging protocol of one silo (docs/model.md §4) as an explicit state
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
use crate::series::seeds::replica_seed;
use crate::silo::{arch, BottomLoads, Geometry, Silo, SiloError, SiloState};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use silo_results::units as lab;
pub use silo_results::Avalanche;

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
    #[error("the fill did not settle within settle_max_tau = {max_tau} tau: the kinetic energy (now {ke:.3e} m g d) stayed at or below E_rest = {e_rest:.3e} m g d for only {quiet} of the {window} consecutive steps the quiet window needs; raise protocol.settle_max_tau")]
    NotSettled {
        max_tau: f64,
        ke: f64,
        e_rest: f64,
        quiet: u64,
        window: u64,
    },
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

/// The parameters of the protocol, built once from the configuration.
#[derive(Clone, Debug)]
pub struct ProtocolParams {
    /// `E_rest` (m g d): the settling criterion, and the clog criterion
    /// under [`RestEnergy::PerGrain`].
    pub e_rest: f64,
    pub rest_energy: RestEnergy,
    pub removal: arch::Removal,
    /// Steps the kinetic energy must stay at or below the threshold.
    pub window: u64,
    pub settle_max_steps: u64,
    /// Steps one avalanche may flow before the run gives up on a clog.
    pub flow_max_steps: u64,
    pub max_zero_run: u32,
    pub include_transient: bool,
    /// The fill: grains and the packing of the region they are dropped in.
    pub grains: usize,
    pub fill_packing: f64,
    /// The series seed (each replica's generator is derived from it).
    pub seed: u64,
}

impl ProtocolParams {
    /// The clog criterion's threshold once the outlet has opened with
    /// `opening_mean` (see [`Replica::clog_threshold`]).
    #[inline]
    pub fn clog_threshold(&self, opening_mean: Option<f64>) -> f64 {
        match (self.rest_energy, opening_mean) {
            (RestEnergy::Opening, Some(mean)) => mean,
            _ => self.e_rest,
        }
    }

    pub fn new(cfg: &Config) -> Self {
        let dt = cfg.dt();
        Self {
            e_rest: cfg.rest_energy(),
            rest_energy: cfg.protocol.rest_energy,
            removal: cfg.protocol.removal,
            window: cfg.window_steps(),
            settle_max_steps: (cfg.settle_max_tau() / dt).ceil() as u64,
            flow_max_steps: (cfg.avalanche_max_tau() / dt).ceil() as u64,
            max_zero_run: cfg.protocol.max_zero_run,
            include_transient: cfg.protocol.include_transient,
            grains: cfg.silo.grains as usize,
            fill_packing: cfg.silo.fill_packing,
            seed: cfg.seed,
        }
    }
}

/// Everything of a replica that evolves: with the configuration it was made
/// from, it continues the run bit for bit. A checkpoint stores it as it is
/// (the field order is the checkpoint's layout: see `checkpoint::FORMAT`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReplicaState {
    pub index: u32,
    /// Avalanches this replica must record (not counting its transient).
    pub target: u64,
    pub silo: SiloState,
    pub rng: ChaCha8Rng,
    pub phase: Phase,
    pub records: Vec<Avalanche>,
    /// Avalanches of size 0 in a row.
    pub zero_run: u32,
    /// Kinetic energy measured when the outlet was opened.
    pub opening_energy: Option<f64>,
    /// Mean kinetic energy over the quiet window that opened the outlet.
    pub opening_mean: Option<f64>,
    /// Loads on the closed outlet and the bottom of the settled pile, just
    /// before the outlet opened.
    pub opening_loads: Option<BottomLoads>,
    /// The settled pile's top, measured when the outlet opened.
    pub settled_top: Option<f64>,
    pub total_passages: u64,
}

/// One silo running the protocol until it holds its share of avalanches:
/// the parameters, the silo (its parameters and scratch), and the state.
pub struct Replica {
    pub params: ProtocolParams,
    pub silo: Silo,
    pub state: ReplicaState,
    /// Keep the state of the silo at each clog, before the arch is broken
    /// (for snapshots).
    pub keep_clogs: bool,
    pub last_clog: Option<ClogState>,
}

/// The silo of `cfg`: its geometry, the engine's parameters, the reinjection.
fn silo_of(cfg: &Config) -> Silo {
    let geometry = Geometry {
        width: cfg.silo.width,
        outlet: cfg.silo.outlet,
        base_spacing: cfg.silo.base_spacing,
        convention: cfg.silo.outlet_convention,
    };
    let mut params = Params::new(
        &cfg.contact,
        cfg.dt(),
        cfg.protocol.gravity,
        cfg.numerics.skin,
    )
    .with_wall_friction(cfg.silo.wall_friction);
    params.isa = cfg.numerics.isa;
    let mut silo = Silo::new(geometry, params, cfg.silo.relocate_below);
    silo.reinjection = cfg.silo.reinjection;
    silo.reinjection_gap = cfg.silo.reinjection_gap;
    silo.reinjection_height = cfg.silo.reinjection_height;
    silo.energy_every = cfg.protocol.energy_every;
    silo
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
    /// Loads of the clogged pile on the bottom (the plug's part is zero:
    /// the outlet is open). After the flow, unlike the settled fill of
    /// `ReplicaState::opening_loads`, frictional walls have been slid along.
    pub loads: BottomLoads,
}

impl Replica {
    /// Build the silo of `cfg` and fill it (the grains start falling at the
    /// first step). `target` is this replica's share of the avalanches.
    pub fn new(cfg: &Config, index: u32, target: u64) -> Result<Self, ProtocolError> {
        let silo = silo_of(cfg);
        let mut state = ReplicaState {
            index,
            target,
            silo: silo.empty(),
            rng: ChaCha8Rng::seed_from_u64(replica_seed(cfg.seed, index)),
            phase: Phase::Settling {
                quiet: 0,
                quiet_sum: 0.0,
            },
            records: vec![],
            zero_run: 0,
            opening_energy: None,
            opening_mean: None,
            opening_loads: None,
            settled_top: None,
            total_passages: 0,
        };
        let params = ProtocolParams::new(cfg);
        silo.fill(
            &mut state.silo,
            params.grains,
            params.fill_packing,
            &mut state.rng,
        )?;
        Ok(Self::with_state(params, silo, state))
    }

    /// The replica of `cfg` continued from `state` (a checkpoint's).
    pub fn restore(cfg: &Config, state: ReplicaState) -> Self {
        Self::with_state(ProtocolParams::new(cfg), silo_of(cfg), state)
    }

    fn with_state(params: ProtocolParams, silo: Silo, state: ReplicaState) -> Self {
        Self {
            params,
            silo,
            state,
            keep_clogs: false,
            last_clog: None,
        }
    }

    pub fn index(&self) -> u32 {
        self.state.index
    }

    /// Simulated time, tau.
    pub fn time(&self) -> f64 {
        self.state.silo.time(self.silo.params.dt)
    }

    /// The silo's guard against a broken integration (see
    /// `Silo::check_sanity`), on this replica's grains.
    pub fn check_sanity(&self) -> Result<(), SiloError> {
        self.silo.check_sanity(&self.state.silo)
    }

    pub fn e_rest(&self) -> f64 {
        self.params.e_rest
    }

    /// The threshold of the clog criterion: `E_rest`, or under
    /// [`RestEnergy::Opening`] the opening mean once the outlet has opened
    /// (the settling always uses `E_rest`).
    pub fn clog_threshold(&self) -> f64 {
        self.params.clog_threshold(self.state.opening_mean)
    }

    /// Avalanches recorded that count towards the target.
    pub fn counted(&self) -> u64 {
        self.state
            .records
            .iter()
            .filter(|a| self.params.include_transient || !a.transient)
            .count() as u64
    }

    pub fn is_finished(&self) -> bool {
        self.state.phase == Phase::Finished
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
        let (p, st) = (&self.params, &mut self.state);
        let step = self.silo.step(&mut st.silo, st.settled_top, &mut st.rng)?;
        let steps = st.silo.world.steps;
        if steps.is_multiple_of(SANITY_EVERY) {
            self.silo.check_sanity(&st.silo)?;
            if let Phase::Flowing(f) = &st.phase {
                if steps - f.start_step > p.flow_max_steps {
                    let dt = self.silo.params.dt;
                    return Err(ProtocolError::NoClog {
                        replica: st.index,
                        start: f.start_step as f64 * dt,
                        max_tau: p.flow_max_steps as f64 * dt,
                        passages: f.passages,
                    });
                }
            }
        }
        match &mut st.phase {
            Phase::Settling { quiet, quiet_sum } => {
                if step.kinetic_energy <= p.e_rest {
                    *quiet += 1;
                    *quiet_sum += step.kinetic_energy;
                } else {
                    (*quiet, *quiet_sum) = (0, 0.0);
                }
                if *quiet >= p.window {
                    st.opening_mean = Some(*quiet_sum / *quiet as f64);
                    st.opening_loads = Some(self.silo.bottom_loads(&st.silo));
                    st.settled_top = Some(self.silo.open_outlet(&mut st.silo));
                    st.opening_energy = Some(step.kinetic_energy);
                    st.phase = Phase::Flowing(Flow {
                        start_step: steps,
                        ..Flow::default()
                    });
                    return Ok(Some(Event::Opened {
                        kinetic_energy: step.kinetic_energy,
                    }));
                }
                if steps >= p.settle_max_steps {
                    return Err(ProtocolError::NotSettled {
                        max_tau: p.settle_max_steps as f64 * self.silo.params.dt,
                        ke: step.kinetic_energy,
                        e_rest: p.e_rest,
                        quiet: *quiet,
                        window: p.window,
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
                    st.total_passages += u64::from(step.passages);
                    flow.last_step = steps;
                    flow.at_last = flow.running;
                }
                let quiet_now = step.kinetic_energy <= p.clog_threshold(st.opening_mean);
                flow.quiet = if quiet_now { flow.quiet + 1 } else { 0 };
                if flow.quiet < p.window {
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
        let st = &mut self.state;
        self.silo.check_sanity(&st.silo)?;
        let dt = self.silo.params.dt;
        let steps = st.silo.world.steps;
        let arch = self.silo.blocking_arch(&mut st.silo);
        if self.keep_clogs {
            let w = &st.silo.world;
            self.last_clog = Some(ClogState {
                time_tau: steps as f64 * dt,
                pos: w.pos.clone(),
                vel: w.vel.clone(),
                omega: w.omega.clone(),
                arch: arch.clone().unwrap_or_default(),
                avalanche: st.records.len() as u32,
                loads: self.silo.bottom_loads(&st.silo),
            });
        }
        let removed = match &arch {
            Some(a) => arch::grains_to_remove(
                self.params.removal,
                a,
                &st.silo.world.pos,
                [self.silo.geometry.centre(), 0.0],
                &mut st.rng,
            ),
            None => self.silo.nearest_outlet(&st.silo, 3),
        };
        let record = self.record(
            &flow,
            arch.as_ref().map(|a| a.len()),
            removed.len(),
            dt,
            steps,
        );
        let st = &mut self.state;
        for &g in &removed {
            self.silo
                .relocate_on_top(&mut st.silo, g, st.settled_top, &mut st.rng);
        }

        st.zero_run = if record.size == 0 { st.zero_run + 1 } else { 0 };
        if st.zero_run >= self.params.max_zero_run {
            return Err(ProtocolError::ZeroRun {
                replica: st.index,
                run: st.zero_run,
                time: steps as f64 * dt,
            });
        }
        st.records.push(record.clone());
        let finished = self.counted() >= self.state.target;
        self.state.phase = if finished {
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
            replica: self.state.index,
            index: self.state.records.len() as u32,
            size,
            transient: self.state.records.is_empty(),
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
