//! The silo of docs/model.md §3 on top of the engine: the walls, the rough base of
//! fixed grains with its outlet and plug, the random fill, passages through
//! the outlet, relocation of passed grains onto the pile, and the blocking
//! arch.

pub mod arch;

use crate::engine::contact::{INERTIA, RADIUS};
use crate::engine::{self, Observer, Params, Scratch, World};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// What the outlet width `D` measures (docs/model.md §9).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutletConvention {
    /// Default (docs/model.md §3): `D` is the free span between the rim grains'
    /// surfaces; their centres sit at `W/2 +- (D + 1)/2`.
    #[default]
    Gap,
    /// `D` is the distance of the rim grains' centres, at `W/2 +- D/2`: the
    /// free span is `D - 1`.
    Centres,
}

/// Where a passed or removed grain is put back (docs/model.md §4.4, §9).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reinjection {
    /// Default: at rest, `reinjection_gap` above the local surface of the pile.
    #[default]
    Surface,
    /// At rest, `reinjection_height` above the top of the pile as it settled
    /// before the outlet opened: it falls onto the pile, as from a feed at the
    /// top of a tall silo.
    Top,
}

/// Geometry of the container.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Width `W` (walls at `x = 0` and `x = W`).
    pub width: f64,
    /// Outlet width `D`, read by `convention`.
    pub outlet: f64,
    /// Spacing of the base grains' centres.
    pub base_spacing: f64,
    pub convention: OutletConvention,
}

impl Geometry {
    pub fn centre(&self) -> f64 {
        0.5 * self.width
    }

    /// Free span of the outlet between the rim grains' surfaces.
    pub fn free_span(&self) -> f64 {
        match self.convention {
            OutletConvention::Gap => self.outlet,
            OutletConvention::Centres => self.outlet - 2.0 * RADIUS,
        }
    }

    /// Centres (x) of the two rim grains that flank the outlet.
    pub fn rims(&self) -> (f64, f64) {
        let half = 0.5 * (self.free_span() + 2.0 * RADIUS);
        (self.centre() - half, self.centre() + half)
    }

    /// The base: rim grains at the outlet's edges, continued outward at the
    /// base spacing up to the walls. Where the last grain leaves a wider gap
    /// to the wall than the gaps between base grains (spacings above 1), a
    /// grain centred on the wall closes it, so no grain can fall through.
    pub fn base(&self) -> Vec<[f64; 2]> {
        let (l, r) = self.rims();
        let eps = 1e-9;
        let mut left: Vec<[f64; 2]> = (0..)
            .map(|k| l - k as f64 * self.base_spacing)
            .take_while(|&x| x >= -eps)
            .map(|x| [x, 0.0])
            .collect();
        let mut right: Vec<[f64; 2]> = (0..)
            .map(|k| r + k as f64 * self.base_spacing)
            .take_while(|&x| x <= self.width + eps)
            .map(|x| [x, 0.0])
            .collect();
        let gap = (self.base_spacing - 2.0 * RADIUS).max(0.0);
        if left.last().is_some_and(|p| p[0] - RADIUS > gap + eps) {
            left.push([0.0, 0.0]);
        }
        if right
            .last()
            .is_some_and(|p| self.width - p[0] - RADIUS > gap + eps)
        {
            right.push([self.width, 0.0]);
        }
        left.reverse();
        left.into_iter().chain(right).collect()
    }

    /// Fixed grains that close the outlet during the fill, evenly spaced
    /// between the rims at no more than the base spacing.
    pub fn plug(&self) -> Vec<[f64; 2]> {
        let (l, r) = self.rims();
        let m = ((r - l) / self.base_spacing - 1e-9).ceil() as usize;
        let step = (r - l) / m as f64;
        (1..m).map(|k| [l + k as f64 * step, 0.0]).collect()
    }

    /// Whether `x` lies in the outlet span (between the rim grains' centres).
    #[inline]
    pub fn in_outlet(&self, x: f64) -> bool {
        let (l, r) = self.rims();
        x > l && x < r
    }
}

/// Everything of a silo that evolves: the engine's world and the silo's
/// per-grain bookkeeping. With the [`Silo`] it was made by, it continues a
/// run bit for bit; a checkpoint stores it as it is.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SiloState {
    pub world: World,
    /// The grain's passage has been counted (cleared when it is relocated).
    pub passed: Vec<bool>,
    /// Relocated and still falling: not yet part of the pile.
    pub in_flight: Vec<bool>,
    /// The outlet is open (the plug removed).
    pub open: bool,
}

impl SiloState {
    pub fn time(&self, dt: f64) -> f64 {
        self.world.time(dt)
    }

    /// Number of mobile grains whose centre is above the base.
    pub fn grains_inside(&self) -> usize {
        self.world.pos.iter().filter(|p| p[1] > 0.0).count()
    }
}

/// What a step's tracker leaves behind (reused from step to step).
#[derive(Clone, Debug, Default)]
pub struct TrackerScratch {
    /// Grains below the relocation height, to relocate after this step.
    to_relocate: Vec<usize>,
    // Sums of the last step (written by `finish` at every step).
    sums: StepEnergies,
    passages: u32,
}

/// Per-grain bookkeeping of a step, done by the engine's observer hook so
/// that it costs no extra pass over the grains.
struct Tracker<'a> {
    passed: &'a mut [bool],
    in_flight: &'a mut [bool],
    scratch: &'a mut TrackerScratch,
    outlet: (f64, f64),
    relocate_below: f64,
}

/// Energies of the grains inside the silo (centre above `y = 0`), one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepEnergies {
    /// Translational kinetic energy of the grains inside the silo.
    pub inside: f64,
    /// Rotational kinetic energy of the grains inside the silo.
    pub rotational: f64,
    /// Translational kinetic energy of the pile alone (relocated grains still falling excluded).
    pub pile: f64,
}

impl Tracker<'_> {
    /// Passage and relocation of grain `k`, at every step.
    #[inline(always)]
    fn passage(&mut self, k: usize, [x, y]: [f64; 2]) {
        if y < 0.0 {
            // Below the base: a passage, the first time, and a relocation once clear.
            if !self.passed[k] && x > self.outlet.0 && x < self.outlet.1 {
                self.passed[k] = true;
                self.scratch.passages += 1;
            }
            if y < self.relocate_below {
                self.scratch.to_relocate.push(k);
            }
        }
    }
}

impl Observer for Tracker<'_> {
    type Sums = StepEnergies;

    /// Energies of the grains inside the silo and of the pile, whether a
    /// relocated grain has landed, passages, and grains to relocate.
    #[inline(always)]
    fn grain(
        &mut self,
        sums: &mut StepEnergies,
        k: usize,
        pos: [f64; 2],
        vel: [f64; 2],
        omega: f64,
        force: [f64; 2],
    ) {
        let inside = (pos[1] > 0.0) as u8 as f64;
        let e = 0.5 * (vel[0] * vel[0] + vel[1] * vel[1]);
        let touching = force[0] != 0.0 || force[1] != 0.0;
        let in_flight = &mut self.in_flight[k];
        *in_flight &= !touching;
        sums.inside += inside * e;
        sums.rotational += inside * 0.5 * INERTIA * omega * omega;
        sums.pile += inside * (!*in_flight) as u8 as f64 * e;
        self.passage(k, pos);
    }

    fn finish(&mut self, sums: StepEnergies) {
        self.scratch.sums = sums;
    }
}

/// The tracker between energy samples: passages and relocations only.
struct PassagesOnly<'a, 'b>(&'a mut Tracker<'b>);

impl Observer for PassagesOnly<'_, '_> {
    type Sums = ();

    #[inline(always)]
    fn grain(&mut self, _: &mut (), k: usize, pos: [f64; 2], _: [f64; 2], _: f64, _: [f64; 2]) {
        self.0.passage(k, pos);
    }

    fn finish(&mut self, _: ()) {}
}

/// Vertical loads on the bottom of the silo (m g), see [`Silo::bottom_loads`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BottomLoads {
    /// On the plug grains that close the outlet.
    pub plug: f64,
    /// On every fixed grain: base and plug.
    pub bottom: f64,
}

/// What one step of the silo did.
#[derive(Clone, Copy, Debug, Default)]
pub struct SiloStep {
    /// Translational kinetic energy of all mobile grains (the clog criterion).
    pub kinetic_energy: f64,
    /// Energies of this step times the steps the sample stands for
    /// (`energy_every`), or zero between samples: summed over steps they
    /// integrate the energies over time (in units of the step).
    pub energies: StepEnergies,
    /// Grains that passed the outlet during this step.
    pub passages: u32,
}

/// Why the silo could not do what it was asked.
#[derive(Debug, thiserror::Error)]
pub enum SiloError {
    #[error("grains cannot fit: placed {placed} of {wanted} grains without overlap in the fill region (x in [{x0}, {x1}], y in [{y0:.2}, {y1:.2}])")]
    CannotFit {
        placed: usize,
        wanted: usize,
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
    },
    #[error(
        "grain {grain} left the silo at step {step}: position ({x}, {y}) is not below the outlet"
    )]
    Escaped {
        grain: usize,
        step: u64,
        x: f64,
        y: f64,
    },
    #[error("numerical failure at step {step}: grain {grain} overlaps {partner} by {depth:.4} d, beyond {MAX_OVERLAP} d: the grains are too soft for their weight (softness k_n d / (m Gamma g) = {softness:.0}). Stiffen the contact (contact.kn with contact.kt, and the damping to keep the restitution) or lower the gravity (docs/gravity.md); the last checkpoint is the last good state")]
    TooDeep {
        step: u64,
        grain: usize,
        depth: f64,
        partner: Partner,
        softness: f64,
    },
    #[error("numerical failure at step {step}: grain {grain} has {quantity} = {value:e} ({why}); the last checkpoint is the last good state")]
    Numerical {
        step: u64,
        grain: usize,
        quantity: &'static str,
        value: f64,
        why: &'static str,
    },
}

/// Overlap beyond which a contact is numerically broken (a fraction of the
/// diameter). The deepest of the source's range come in the fill at Gamma =
/// 10, about 0.05 (docs/gravity.md#how-deep-the-grains-overlap).
pub const MAX_OVERLAP: f64 = 0.1;

/// What a grain overlaps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Partner {
    /// Another mobile grain.
    Grain(usize),
    /// A fixed grain of the base or the plug.
    Base(usize),
}

impl std::fmt::Display for Partner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Grain(k) => write!(f, "grain {k}"),
            Self::Base(k) => write!(f, "base grain {k}"),
        }
    }
}

/// The deepest contact of a silo, see [`Silo::deepest_overlap`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    pub grain: usize,
    pub partner: Partner,
    /// In diameters.
    pub depth: f64,
}

/// A silo: its parameters (the geometry, the engine's parameters, the
/// reinjection) and the scratch of its steps. The grains are in a
/// [`SiloState`], passed to each call: the step is a function of the
/// parameters and the state, after rapier's `step(&params, &mut state, &mut
/// scratch)`.
pub struct Silo {
    pub geometry: Geometry,
    pub params: Params,
    pub scratch: Scratch,
    tracker: TrackerScratch,
    /// The outlet span the passages are counted in (rim centres).
    outlet: (f64, f64),
    /// Grains below this height are relocated.
    relocate_below: f64,
    pub reinjection: Reinjection,
    /// [`Reinjection::Surface`]: gap between the local surface and a
    /// relocated grain's bottom.
    pub reinjection_gap: f64,
    /// [`Reinjection::Top`]: height of the release above the settled pile's top.
    pub reinjection_height: f64,
    /// Sample the energies (and whether relocated grains have landed) every
    /// this many steps; passages and relocations are seen at every step.
    pub energy_every: u64,
}

impl Silo {
    /// The silo of `geometry`, with surface reinjection one gap above the pile.
    pub fn new(geometry: Geometry, params: Params, relocate_below: f64) -> Self {
        Self {
            geometry,
            params,
            scratch: Scratch::default(),
            tracker: TrackerScratch::default(),
            outlet: geometry.rims(),
            relocate_below,
            reinjection: Reinjection::Surface,
            reinjection_gap: 1.0,
            reinjection_height: 20.0,
            energy_every: 1,
        }
    }

    /// Its state with no grain yet, the outlet closed by the plug.
    pub fn empty(&self) -> SiloState {
        let mut fixed = self.geometry.base();
        fixed.extend(self.geometry.plug());
        SiloState {
            world: World::new(
                fixed,
                engine::Walls {
                    left: 0.0,
                    right: self.geometry.width,
                },
            ),
            passed: vec![],
            in_flight: vec![],
            open: false,
        }
    }

    /// Place `n` grains at random, without overlap, at rest, in a region above
    /// the base whose area fraction is `packing` (docs/model.md §4.1).
    pub fn fill(
        &self,
        st: &mut SiloState,
        n: usize,
        packing: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<(), SiloError> {
        let (x0, x1) = (RADIUS, self.geometry.width - RADIUS);
        let y0 = 2.0 * RADIUS + 0.05;
        let area = n as f64 * std::f64::consts::FRAC_PI_4;
        let y1 = y0 + area / (packing * (x1 - x0));
        // A grid of unit cells: a new disk can only overlap disks in the 3x3 block.
        let nx = (x1 - x0).ceil() as usize + 1;
        let ny = (y1 - y0).ceil() as usize + 1;
        let mut cells: Vec<Vec<usize>> = vec![vec![]; nx * ny];
        let mut placed: Vec<[f64; 2]> = Vec::with_capacity(n);
        let max_tries = 10_000 * n.max(1);
        let mut tries = 0;
        while placed.len() < n {
            tries += 1;
            if tries > max_tries || x1 < x0 {
                return Err(SiloError::CannotFit {
                    placed: placed.len(),
                    wanted: n,
                    x0,
                    x1,
                    y0,
                    y1,
                });
            }
            let p = [rng.gen_range(x0..=x1), rng.gen_range(y0..=y1)];
            let (cx, cy) = (
                ((p[0] - x0) as usize).min(nx - 1),
                ((p[1] - y0) as usize).min(ny - 1),
            );
            let clear = (cy.saturating_sub(1)..=(cy + 1).min(ny - 1)).all(|y| {
                (cx.saturating_sub(1)..=(cx + 1).min(nx - 1)).all(|x| {
                    cells[y * nx + x].iter().all(|&k| {
                        let q = placed[k];
                        (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) >= 1.0
                    })
                })
            });
            if clear {
                cells[cy * nx + cx].push(placed.len());
                placed.push(p);
            }
        }
        self.place(st, &placed);
        Ok(())
    }

    /// Add mobile grains at rest at the given centres.
    pub fn place(&self, st: &mut SiloState, centres: &[[f64; 2]]) {
        for &p in centres {
            st.world.add_grain(p, [0.0; 2]);
        }
        let n = st.world.len();
        st.passed.resize(n, false);
        st.in_flight.resize(n, false);
    }

    /// Vertical loads the mobile grains put on the fixed grains: on the
    /// plug (the closed outlet) and on the whole bottom (base and plug), in
    /// m g. Valid between steps; the forces are those of the contact law at
    /// the present state, springs as they stand.
    pub fn bottom_loads(&self, st: &SiloState) -> BottomLoads {
        let w = &st.world;
        let law = &self.params.grain_fixed;
        let base = self.geometry.base().len();
        let mut loads = BottomLoads::default();
        for pair in &w.neighbours.anchored {
            let (i, k) = (pair.i as usize, pair.j as usize);
            let (pi, pk) = (w.pos[i], w.fixed[k]);
            let d = [pi[0] - pk[0], pi[1] - pk[1]];
            let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if r >= 2.0 * RADIUS {
                continue;
            }
            let n = [d[0] / r, d[1] / r];
            let v = w.vel[i];
            let vn = v[0] * n[0] + v[1] * n[1];
            let vt = v[1] * n[0] - v[0] * n[1] - RADIUS * w.omega[i];
            let mut zeta = pair.zeta;
            let f = law.force(2.0 * RADIUS - r, vn, vt, &mut zeta, 0.0);
            // The load (downward, on the fixed grain) is the upward force
            // on the mobile grain: `F_n n + F_t t` along y, with `t_y = n_x`.
            let down = f.normal * n[1] + f.tangential * n[0];
            loads.bottom += down;
            if k >= base {
                loads.plug += down;
            }
        }
        loads
    }

    /// Open the outlet: remove the plug. Returns the settled pile's top
    /// (the highest grain's top), the reference of [`Reinjection::Top`].
    pub fn open_outlet(&self, st: &mut SiloState) -> f64 {
        st.world.set_fixed(self.geometry.base());
        st.open = true;
        st.world.pos.iter().map(|p| p[1]).fold(0.0, f64::max) + RADIUS
    }

    /// One time step, then relocation of the grains that have cleared the
    /// base (`settled_top`: the reference of [`Reinjection::Top`], once the
    /// outlet is open).
    pub fn step(
        &mut self,
        st: &mut SiloState,
        settled_top: Option<f64>,
        rng: &mut ChaCha8Rng,
    ) -> Result<SiloStep, SiloError> {
        self.tracker.passages = 0;
        self.tracker.to_relocate.clear();
        let every = self.energy_every.max(1);
        let sample = st.world.steps.is_multiple_of(every);
        let (p, w, s) = (&self.params, &mut st.world, &mut self.scratch);
        let mut tracker = Tracker {
            passed: &mut st.passed,
            in_flight: &mut st.in_flight,
            scratch: &mut self.tracker,
            outlet: self.outlet,
            relocate_below: self.relocate_below,
        };
        let (report, energies) = if sample {
            let r = engine::step(p, w, s, &mut tracker);
            let e = tracker.scratch.sums;
            let k = every as f64;
            let weighted = StepEnergies {
                inside: k * e.inside,
                rotational: k * e.rotational,
                pile: k * e.pile,
            };
            (r, weighted)
        } else {
            let r = engine::step(p, w, s, &mut PassagesOnly(&mut tracker));
            (r, StepEnergies::default())
        };
        let out = SiloStep {
            kinetic_energy: report.kinetic_energy,
            energies,
            passages: self.tracker.passages,
        };
        for k in 0..self.tracker.to_relocate.len() {
            let g = self.tracker.to_relocate[k];
            if !st.passed[g] {
                let [x, y] = st.world.pos[g];
                return Err(SiloError::Escaped {
                    grain: g,
                    step: st.world.steps,
                    x,
                    y,
                });
            }
            self.relocate_on_top(st, g, settled_top, rng);
        }
        Ok(out)
    }

    /// Height of the pile's surface over `[x - 1, x + 1]`: the top of the
    /// highest grain there that is part of the pile (relocated grains still
    /// falling and grains below the base do not count).
    fn surface_at(st: &SiloState, x: f64, skip: usize) -> f64 {
        let mut h = RADIUS; // the base grains' top
        for (k, p) in st.world.pos.iter().enumerate() {
            if k != skip && !st.in_flight[k] && p[1] > 0.0 && (p[0] - x).abs() < 2.0 * RADIUS {
                h = h.max(p[1] + RADIUS);
            }
        }
        h
    }

    /// Relocate grain `g` at rest at a random `x` where it overlaps nothing:
    /// about one gap above the pile's surface (docs/model.md §4.4), or at the
    /// release height of [`Reinjection::Top`].
    pub fn relocate_on_top(
        &self,
        st: &mut SiloState,
        g: usize,
        settled_top: Option<f64>,
        rng: &mut ChaCha8Rng,
    ) {
        let (x0, x1) = (RADIUS, self.geometry.width - RADIUS);
        let mut lift = 0.0;
        let target = loop {
            let mut found = None;
            for _ in 0..100 {
                let x = rng.gen_range(x0..=x1);
                let base = match (self.reinjection, settled_top) {
                    (Reinjection::Top, Some(top)) => top + self.reinjection_height,
                    _ => Self::surface_at(st, x, g) + self.reinjection_gap,
                };
                let y = base + RADIUS + lift;
                let free = st.world.pos.iter().enumerate().all(|(k, q)| {
                    k == g || (q[0] - x).powi(2) + (q[1] - y).powi(2) >= 4.0 * RADIUS * RADIUS
                });
                if free {
                    found = Some([x, y]);
                    break;
                }
            }
            match found {
                Some(p) => break p,
                None => lift += 2.0 * RADIUS,
            }
        };
        st.world.relocate(g, target);
        st.passed[g] = false;
        st.in_flight[g] = true;
    }

    /// The blocking arch over the outlet, as indices of mobile grains from
    /// the left foot to the right foot.
    pub fn blocking_arch(&mut self, st: &mut SiloState) -> Option<Vec<usize>> {
        st.world.refresh_neighbours(&self.params, &mut self.scratch);
        let (mobile, fixed) = st.world.contacts();
        arch::find_arch(&arch::ArchInput {
            pos: &st.world.pos,
            fixed: &st.world.fixed,
            contacts: &mobile,
            base_contacts: &fixed,
            outlet_centre: self.geometry.centre(),
        })
    }

    /// The `k` mobile grains nearest the outlet's centre (fallback when no arch is found).
    pub fn nearest_outlet(&self, st: &SiloState, k: usize) -> Vec<usize> {
        let c = [self.geometry.centre(), 0.0];
        let mut idx: Vec<usize> = (0..st.world.len()).collect();
        let d2 = |g: usize| {
            let p = st.world.pos[g];
            (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)
        };
        idx.sort_by(|&a, &b| d2(a).total_cmp(&d2(b)).then(a.cmp(&b)));
        idx.truncate(k);
        idx
    }

    /// Guard against a broken integration: non-finite values, overlaps far
    /// beyond any physical one, grains outside the silo. Costs one pass over
    /// the grains and the contacts: call it every so many steps.
    pub fn check_sanity(&self, st: &SiloState) -> Result<(), SiloError> {
        let w = &st.world;
        let fail = |grain, quantity, value, why| SiloError::Numerical {
            step: w.steps,
            grain,
            quantity,
            value,
            why,
        };
        for k in 0..w.len() {
            for (quantity, value) in [
                ("x", w.pos[k][0]),
                ("y", w.pos[k][1]),
                ("v_x", w.vel[k][0]),
                ("v_y", w.vel[k][1]),
                ("omega", w.omega[k]),
            ] {
                if !value.is_finite() {
                    return Err(fail(k, quantity, value, "not a finite number"));
                }
            }
            let [x, y] = w.pos[k];
            if x < -RADIUS || x > self.geometry.width + RADIUS {
                return Err(fail(k, "x", x, "outside the side walls"));
            }
            if y < self.relocate_below - 10.0 {
                return Err(fail(k, "y", y, "far below the outlet, never relocated"));
            }
        }
        match self.deepest_overlap(st) {
            Some(o) if o.depth > MAX_OVERLAP => Err(SiloError::TooDeep {
                step: w.steps,
                grain: o.grain,
                depth: o.depth,
                partner: o.partner,
                softness: self.params.softness(),
            }),
            _ => Ok(()),
        }
    }

    /// The deepest contact between a mobile grain and another grain or a
    /// base grain, among the neighbour pairs (`None`: no pair overlaps).
    /// One pass over the pairs: for the guard and for probes, not the step.
    pub fn deepest_overlap(&self, st: &SiloState) -> Option<Overlap> {
        let w = &st.world;
        let depth = |a: [f64; 2], b: [f64; 2]| {
            2.0 * RADIUS - ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
        };
        let grains = w.neighbours.pairs.iter().map(|p| Overlap {
            grain: p.i as usize,
            partner: Partner::Grain(p.j as usize),
            depth: depth(w.pos[p.i as usize], w.pos[p.j as usize]),
        });
        let base = w.neighbours.anchored.iter().map(|p| Overlap {
            grain: p.i as usize,
            partner: Partner::Base(p.j as usize),
            depth: depth(w.pos[p.i as usize], w.fixed[p.j as usize]),
        });
        // The first of equal depths, in pair order: the guard's report is
        // the same on every run.
        grains
            .chain(base)
            .filter(|o| o.depth > 0.0)
            .reduce(|a, b| if b.depth > a.depth { b } else { a })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outlet_is_exactly_d_between_rim_surfaces() {
        for d in [2.5, 3.0, 3.5, 4.0, 4.5, 5.0] {
            let g = Geometry {
                width: 18.0,
                outlet: d,
                base_spacing: 0.5,
                convention: OutletConvention::Gap,
            };
            let base = g.base();
            let (l, r) = g.rims();
            assert!(((r - RADIUS) - (l + RADIUS) - d).abs() < 1e-12);
            // No base grain inside the gap, spacing 0.5 everywhere else.
            assert!(base.iter().all(|p| p[0] <= l + 1e-12 || p[0] >= r - 1e-12));
            for w in base.windows(2) {
                let gap = w[1][0] - w[0][0];
                assert!(
                    (gap - 0.5).abs() < 1e-9 || (gap - (d + 1.0)).abs() < 1e-9,
                    "gap {gap}"
                );
            }
            assert!(base[0][0] >= 0.0 && base[0][0] < 0.5 + 1e-9);
            // The plug closes the gap at no more than the base spacing.
            let mut all = base.clone();
            all.extend(g.plug());
            all.sort_by(|a, b| a[0].total_cmp(&b[0]));
            assert!(all.windows(2).all(|w| w[1][0] - w[0][0] <= 0.5 + 1e-9));
        }
    }
}
