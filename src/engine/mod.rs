//! The engine: soft disks that translate and rotate, their contacts, the
//! neighbour search and the integrator. It knows nothing of silos: it sees
//! mobile grains, fixed grains, two smooth vertical walls and gravity.
//!
//! # One step
//! [`step`] is one pure function over explicit state, in named phases:
//! 1. **kick + drift** — `v += dt/2 a(t)`, `x += dt v` (velocity Verlet);
//! 2. **neighbours** — rebuild the Verlet list if some grain may have moved
//!    more than half the skin since the last build (the bound is the sum
//!    over steps of the largest speed times dt), or if asked to;
//! 3. **contacts** — forces and torques at the new positions (the dashpots
//!    see the half-step velocities, as in LAMMPS' `nve/sphere`);
//! 4. **kick** — `v += dt/2 a(t + dt)` and the kinetic energy; then the
//!    caller's [`Observer`] sees the new state.
//!
//! Velocity Verlet is second order and time reversible for conservative
//! forces; angles and angular velocities follow the same scheme with the
//! torque. Between steps the state holds positions, full-step velocities and
//! the forces of the current positions.

pub mod contact;
pub mod neighbours;

use contact::{ContactLaw, PairLaw, INERTIA, RADIUS};
use neighbours::{GridScratch, NeighbourList, Pair};
use serde::{Deserialize, Serialize};

/// Everything the step needs that does not change during it.
#[derive(Clone, Debug)]
pub struct Params {
    pub dt: f64,
    /// Gravity along `-y`, in units of `g` (the study's `Gamma`).
    pub gravity: f64,
    /// Verlet skin, in grain diameters.
    pub skin: f64,
    pub grain_grain: PairLaw,
    pub grain_fixed: PairLaw,
    /// Which instructions the step may use (the bits are the same either way).
    pub isa: Isa,
    /// Friction of the side walls: the grain–fixed law with the walls' own
    /// `mu` (tangential spring and dashpot as for grains). `None`: smooth
    /// walls, and the step runs no wall-friction pass at all.
    pub rough_walls: Option<PairLaw>,
}

/// The instruction set of the step. Both give bit-identical trajectories:
/// the arithmetic is the same IEEE operations in the same order (Rust never
/// fuses `a * b + c`, FMA is not enabled, sums are not reordered); AVX2 only
/// changes their encoding (three-operand forms, fewer register copies).
/// Tested: `avx2_and_portable_steps_give_identical_bits` in `tests/silo_protocol.rs`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Isa {
    /// AVX2 encodings where the CPU has them (x86-64), the portable code otherwise.
    #[default]
    Auto,
    /// The baseline x86-64 (SSE2) code, or whatever the build targets elsewhere.
    Portable,
}

impl Params {
    /// The step's constants; `law` is taken at `gravity` (see
    /// [`ContactLaw::at_gravity`]). Side walls start smooth
    /// ([`Params::with_wall_friction`] roughens them).
    pub fn new(law: &ContactLaw, dt: f64, gravity: f64, skin: f64) -> Self {
        let law = &law.at_gravity(gravity);
        Self {
            dt,
            gravity,
            skin,
            grain_grain: law.grain_grain(),
            grain_fixed: law.grain_fixed(),
            isa: Isa::Auto,
            rough_walls: None,
        }
    }

    /// The softness `kappa = k_n d / (m Gamma g)` of the grain–grain
    /// contact under this gravity.
    pub fn softness(&self) -> f64 {
        self.grain_grain.kn / self.gravity
    }

    /// Side walls with friction coefficient `mu` (0 keeps them smooth).
    pub fn with_wall_friction(mut self, mu: f64) -> Self {
        self.rough_walls = (mu > 0.0).then_some(PairLaw {
            mu,
            ..self.grain_fixed
        });
        self
    }
}

/// Two vertical walls (smooth unless [`Params::rough_walls`]).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Walls {
    pub left: f64,
    pub right: f64,
}

/// The whole dynamical state: grains, fixed grains, contact histories, clock.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct World {
    pub pos: Vec<[f64; 2]>,
    pub vel: Vec<[f64; 2]>,
    pub angle: Vec<f64>,
    pub omega: Vec<f64>,
    /// Contact forces of the current positions (gravity not included).
    pub force: Vec<[f64; 2]>,
    pub torque: Vec<f64>,
    /// Centres of the fixed grains (diameter 1, infinitely heavy).
    pub fixed: Vec<[f64; 2]>,
    pub walls: Walls,
    /// Elongation of each grain's tangential spring against the wall it
    /// touches (a grain touches at most one wall: `W >= 2`); 0 when clear
    /// or when the walls are smooth.
    pub wall_zeta: Vec<f64>,
    pub neighbours: NeighbourList,
    /// Steps taken; the time is `steps * dt`.
    pub steps: u64,
    /// Set when grains were moved or fixed grains changed outside a step.
    pub rebuild_requested: bool,
    forces_valid: bool,
}

/// Scratch buffers of the step; no state that matters for the trajectory.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    pub grid: GridScratch,
}

/// What the caller sees of each grain at the end of each step, inside the
/// engine's last loop (so observing costs no pass of its own).
pub trait Observer {
    /// Running sums of one step, kept in registers across the grains.
    type Sums: Default;
    /// Grain `k` at the end of the step; `force` holds its contact forces
    /// (non-zero: it is touching something).
    fn grain(
        &mut self,
        sums: &mut Self::Sums,
        k: usize,
        pos: [f64; 2],
        vel: [f64; 2],
        omega: f64,
        force: [f64; 2],
    );
    /// After the last grain of the step.
    fn finish(&mut self, sums: Self::Sums);
}

/// An observer that looks at nothing.
impl Observer for () {
    type Sums = ();
    #[inline(always)]
    fn grain(&mut self, _: &mut (), _: usize, _: [f64; 2], _: [f64; 2], _: f64, _: [f64; 2]) {}
    #[inline(always)]
    fn finish(&mut self, _: ()) {}
}

/// A contact between mobile grain `.0` and grain `.1` (mobile or fixed, by list).
pub type Contact = (usize, usize);

/// Totals of one step.
#[derive(Clone, Copy, Debug, Default)]
pub struct StepReport {
    /// Translational kinetic energy of all mobile grains (m g d).
    pub kinetic_energy: f64,
}

impl World {
    pub fn new(fixed: Vec<[f64; 2]>, walls: Walls) -> Self {
        Self {
            pos: vec![],
            vel: vec![],
            angle: vec![],
            omega: vec![],
            force: vec![],
            torque: vec![],
            fixed,
            walls,
            wall_zeta: vec![],
            neighbours: NeighbourList::default(),
            steps: 0,
            rebuild_requested: true,
            forces_valid: false,
        }
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Add a mobile grain at rest; returns its index.
    pub fn add_grain(&mut self, pos: [f64; 2], vel: [f64; 2]) -> usize {
        self.pos.push(pos);
        self.vel.push(vel);
        self.angle.push(0.0);
        self.omega.push(0.0);
        self.force.push([0.0; 2]);
        self.torque.push(0.0);
        self.wall_zeta.push(0.0);
        self.rebuild_requested = true;
        self.forces_valid = false;
        self.pos.len() - 1
    }

    /// Move grain `g` to `pos` at rest, forgetting its contacts (a relocation).
    pub fn relocate(&mut self, g: usize, pos: [f64; 2]) {
        self.pos[g] = pos;
        self.vel[g] = [0.0; 2];
        self.omega[g] = 0.0;
        self.force[g] = [0.0; 2];
        self.torque[g] = 0.0;
        self.wall_zeta[g] = 0.0;
        self.neighbours.forget(g);
        self.rebuild_requested = true;
    }

    /// Replace the fixed grains (e.g. remove the plug of an outlet).
    pub fn set_fixed(&mut self, fixed: Vec<[f64; 2]>) {
        self.fixed = fixed;
        // Indices into the fixed grains change: histories against them go.
        // The forces of the present stay as they are until the next evaluation.
        self.neighbours.anchored.clear();
        self.rebuild_requested = true;
    }

    pub fn time(&self, dt: f64) -> f64 {
        self.steps as f64 * dt
    }

    /// Total translational kinetic energy of the mobile grains.
    pub fn kinetic_energy(&self) -> f64 {
        self.vel
            .iter()
            .map(|v| 0.5 * (v[0] * v[0] + v[1] * v[1]))
            .sum()
    }

    /// Total rotational kinetic energy of the mobile grains.
    pub fn rotational_energy(&self) -> f64 {
        self.omega.iter().map(|w| 0.5 * INERTIA * w * w).sum()
    }

    /// Contacts with positive overlap, as `(i, j)` mobile pairs and
    /// `(i, fixed)` pairs. Valid between steps (the list covers all contacts).
    pub fn contacts(&self) -> (Vec<Contact>, Vec<Contact>) {
        let touching = |a: [f64; 2], b: [f64; 2]| {
            let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
            dx * dx + dy * dy < 4.0 * RADIUS * RADIUS
        };
        let mobile = self
            .neighbours
            .pairs
            .iter()
            .filter(|p| touching(self.pos[p.i as usize], self.pos[p.j as usize]))
            .map(|p| (p.i as usize, p.j as usize))
            .collect();
        let fixed = self
            .neighbours
            .anchored
            .iter()
            .filter(|p| touching(self.pos[p.i as usize], self.fixed[p.j as usize]))
            .map(|p| (p.i as usize, p.j as usize))
            .collect();
        (mobile, fixed)
    }

    /// Rebuild the neighbour list now if it may be stale (e.g. after grains
    /// were placed or relocated), so that [`World::contacts`] sees them all.
    pub fn refresh_neighbours(&mut self, p: &Params, s: &mut Scratch) {
        if self.rebuild_requested || self.neighbours.reference.len() != self.pos.len() {
            self.rebuild(p, s);
        }
    }

    fn rebuild(&mut self, p: &Params, s: &mut Scratch) {
        self.neighbours
            .rebuild(&self.pos, &self.fixed, p.skin, &mut s.grid);
        self.rebuild_requested = false;
    }
}

/// Advance the world by one time step `p.dt`. See the module docs for the phases.
pub fn step<O: Observer>(p: &Params, w: &mut World, s: &mut Scratch, obs: &mut O) -> StepReport {
    let avx2 = uses_avx2(p.isa);
    if !w.forces_valid {
        // First step: the forces of the initial positions, histories untouched.
        w.rebuild(p, s);
        wall_forces(&p.grain_fixed, w.walls, &w.pos, &w.vel, &mut w.force);
        contact_forces(p, w, avx2, 0.0);
        w.forces_valid = true;
    }
    kick_drift(p, w, avx2);
    if w.rebuild_requested {
        w.rebuild(p, s);
    }
    contact_forces(p, w, avx2, p.dt);
    let report = kick_observe(p, w, avx2, obs);
    w.steps += 1;
    report
}

/// Whether the hot loops run their AVX2 twins (see [`Isa`]).
#[inline]
pub fn uses_avx2(isa: Isa) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        // Cached by std after the first call: one load per step.
        isa == Isa::Auto && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = isa;
        false
    }
}

/// `twins!(fn name(args) -> R = body;)` defines `name(avx2, args)`, which
/// runs `body(args)` compiled either for the build's baseline or with AVX2
/// encodings: two out-of-line copies of one `#[inline(always)]` body, so each
/// keeps its own registers and the profile names the loop.
macro_rules! twins {
    ($(#[$m:meta])* fn $name:ident $(<$g:ident: $bound:path>)? ($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $body:ident;) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        #[inline(always)]
        fn $name $(<$g: $bound>)? (avx2: bool, $($arg: $ty),*) -> $ret {
            #[allow(clippy::too_many_arguments)]
            #[inline(never)]
            fn on_portable $(<$g: $bound>)? ($($arg: $ty),*) -> $ret {
                $body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx,avx2")]
            #[allow(clippy::too_many_arguments)]
            #[inline(never)]
            unsafe fn on_avx2 $(<$g: $bound>)? ($($arg: $ty),*) -> $ret {
                $body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: `avx2` is only set when the CPU has AVX2 (see `uses_avx2`).
                return unsafe { on_avx2($($arg),*) };
            }
            let _ = avx2;
            on_portable($($arg),*)
        }
    };
}

twins!(fn drift_loop(
    p: &Params,
    walls: Walls,
    pos: &mut [[f64; 2]],
    vel: &mut [[f64; 2]],
    angle: &mut [f64],
    omega: &mut [f64],
    force: &mut [[f64; 2]],
    torque: &mut [f64],
) -> f64 = drift_loop_body;);

twins!(fn mobile_pairs(
    law: &PairLaw,
    dt: f64,
    pairs: &mut [Pair],
    pos: &[[f64; 2]],
    vel: &[[f64; 2]],
    omega: &[f64],
    force: &mut [[f64; 2]],
    torque: &mut [f64],
) -> () = mobile_pairs_body;);

twins!(fn fixed_pairs(
    law: &PairLaw,
    dt: f64,
    pairs: &mut [Pair],
    pos: &[[f64; 2]],
    vel: &[[f64; 2]],
    omega: &[f64],
    fixed: &[[f64; 2]],
    force: &mut [[f64; 2]],
    torque: &mut [f64],
) -> () = fixed_pairs_body;);

twins!(fn kick_loop<O: Observer>(
    p: &Params,
    pos: &[[f64; 2]],
    vel: &mut [[f64; 2]],
    omega: &mut [f64],
    force: &[[f64; 2]],
    torque: &[f64],
    obs: &mut O,
) -> f64 = kick_loop_body;);

/// Phase 1: half kick with the forces of the present, then drift; the
/// forces are reset on the way for phase 3 to accumulate into, starting
/// with the walls' (a wall needs only the grain itself: it is cheaper to
/// compute it here than in a pass of its own).
#[inline(always)]
fn kick_drift(p: &Params, w: &mut World, avx2: bool) {
    let vmax2 = drift_loop(
        avx2,
        p,
        w.walls,
        &mut w.pos,
        &mut w.vel,
        &mut w.angle,
        &mut w.omega,
        &mut w.force,
        &mut w.torque,
    );
    // No grain moved more than `travel` since the list was built; two grains
    // can then have closed by at most twice that.
    w.neighbours.travel += vmax2.sqrt() * p.dt;
    w.rebuild_requested |= w.neighbours.travel > 0.5 * p.skin;
}

/// The loop of phase 1, over separate slices so the compiler knows they do
/// not alias and keeps each grain's values in registers.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn drift_loop_body(
    p: &Params,
    walls: Walls,
    pos: &mut [[f64; 2]],
    vel: &mut [[f64; 2]],
    angle: &mut [f64],
    omega: &mut [f64],
    force: &mut [[f64; 2]],
    torque: &mut [f64],
) -> f64 {
    let (dt, h) = (p.dt, 0.5 * p.dt);
    let hg = h * p.gravity;
    let hi = h / INERTIA;
    let mut vmax2: f64 = 0.0;
    let grains = pos
        .iter_mut()
        .zip(vel.iter_mut())
        .zip(angle.iter_mut().zip(omega.iter_mut()));
    for (((x, v), (a, w)), (f, t)) in grains.zip(force.iter_mut().zip(torque.iter_mut())) {
        let vx = v[0] + h * f[0];
        let vy = v[1] + h * f[1] - hg;
        vmax2 = vmax2.max(vx * vx + vy * vy);
        let wn = *w + hi * *t;
        *v = [vx, vy];
        *w = wn;
        *x = [x[0] + dt * vx, x[1] + dt * vy];
        *a += dt * wn;
        *f = [wall_force(&p.grain_fixed, walls, x[0], vx), 0.0];
        *t = 0.0;
    }
    vmax2
}

/// Phase 3: contact forces and torques at the new positions; the spring
/// histories advance by `dt_history` (0 when only priming the forces).
#[inline(always)]
fn contact_forces(p: &Params, w: &mut World, avx2: bool, dt_history: f64) {
    let World {
        pos,
        vel,
        omega,
        force,
        torque,
        fixed,
        walls,
        wall_zeta,
        neighbours,
        ..
    } = w;
    if let Some(law) = &p.rough_walls {
        wall_friction(
            law, *walls, dt_history, pos, vel, omega, wall_zeta, force, torque,
        );
    }
    assert_eq!(
        neighbours.reference.len(),
        pos.len(),
        "neighbour list built for another set of grains"
    );
    mobile_pairs(
        avx2,
        &p.grain_grain,
        dt_history,
        &mut neighbours.pairs,
        pos,
        vel,
        omega,
        force,
        torque,
    );
    fixed_pairs(
        avx2,
        &p.grain_fixed,
        dt_history,
        &mut neighbours.anchored,
        pos,
        vel,
        omega,
        fixed,
        force,
        torque,
    );
}

/// Unit normal, overlap and relative velocities of a pair in contact
/// (`d = r_i - r_j`, `r2 = |d|^2 < 1`).
#[inline(always)]
fn kinematics(d: [f64; 2], r2: f64, dv: [f64; 2], omega_sum: f64) -> ([f64; 2], f64, f64, f64) {
    // `1 / r2` runs in parallel with the square root instead of after it
    // (one division's latency off the chain of every contact).
    let r = r2.sqrt();
    let inv = r * (1.0 / r2);
    let n = [d[0] * inv, d[1] * inv];
    // Projections on the unnormalised `d`, scaled afterwards: computed while
    // the division runs, not after it.
    let vn = (dv[0] * d[0] + dv[1] * d[1]) * inv;
    let vt = (dv[1] * d[0] - dv[0] * d[1]) * inv - RADIUS * omega_sum;
    (n, 2.0 * RADIUS - r, vn, vt)
}

/// The pair loop visits the list grouped by `i` (it is sorted), so grain
/// `i`'s position, velocity and force accumulator stay in registers across
/// its run of pairs; only `j` is gathered and scattered per pair. (Packing
/// the pairs in contact first, to avoid the branch, measured 11 % slower.)
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn mobile_pairs_body(
    law: &PairLaw,
    dt: f64,
    pairs: &mut [Pair],
    pos: &[[f64; 2]],
    vel: &[[f64; 2]],
    omega: &[f64],
    force: &mut [[f64; 2]],
    torque: &mut [f64],
) {
    let n = pos.len();
    assert!(vel.len() == n && omega.len() == n && force.len() == n && torque.len() == n);
    let mut k = 0;
    while k < pairs.len() {
        let i = pairs[k].i as usize;
        let (pi, vi, wi) = (pos[i], vel[i], omega[i]);
        let (mut fxi, mut fyi, mut ti) = (0.0, 0.0, 0.0);
        while k < pairs.len() && pairs[k].i as usize == i {
            let pair = &mut pairs[k];
            k += 1;
            let j = pair.j as usize;
            // SAFETY: the list was built from these `n` grains (checked by the
            // caller: `reference.len() == n`), so `j < n`; grains are never removed.
            let pj = unsafe { *pos.get_unchecked(j) };
            let d = [pi[0] - pj[0], pi[1] - pj[1]];
            let r2 = d[0] * d[0] + d[1] * d[1];
            if r2 >= 4.0 * RADIUS * RADIUS {
                pair.zeta = 0.0;
                continue;
            }
            let (vj, wj) = unsafe { (*vel.get_unchecked(j), *omega.get_unchecked(j)) };
            let (nrm, xi, vn, vt) = kinematics(d, r2, [vi[0] - vj[0], vi[1] - vj[1]], wi + wj);
            let f = law.force(xi, vn, vt, &mut pair.zeta, dt);
            let fx = f.normal * nrm[0] - f.tangential * nrm[1];
            let fy = f.normal * nrm[1] + f.tangential * nrm[0];
            let tq = -RADIUS * f.tangential;
            fxi += fx;
            fyi += fy;
            ti += tq;
            unsafe {
                let fj = force.get_unchecked_mut(j);
                fj[0] -= fx;
                fj[1] -= fy;
                *torque.get_unchecked_mut(j) += tq;
            }
        }
        force[i][0] += fxi;
        force[i][1] += fyi;
        torque[i] += ti;
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn fixed_pairs_body(
    law: &PairLaw,
    dt: f64,
    pairs: &mut [Pair],
    pos: &[[f64; 2]],
    vel: &[[f64; 2]],
    omega: &[f64],
    fixed: &[[f64; 2]],
    force: &mut [[f64; 2]],
    torque: &mut [f64],
) {
    for pair in pairs.iter_mut() {
        let (i, k) = (pair.i as usize, pair.j as usize);
        let (pi, pk) = (pos[i], fixed[k]);
        let d = [pi[0] - pk[0], pi[1] - pk[1]];
        let r2 = d[0] * d[0] + d[1] * d[1];
        if r2 >= 4.0 * RADIUS * RADIUS {
            pair.zeta = 0.0;
            continue;
        }
        let (n, xi, vn, vt) = kinematics(d, r2, vel[i], omega[i]);
        let f = law.force(xi, vn, vt, &mut pair.zeta, dt);
        force[i][0] += f.normal * n[0] - f.tangential * n[1];
        force[i][1] += f.normal * n[1] + f.tangential * n[0];
        torque[i] += -RADIUS * f.tangential;
    }
}

/// The tangential part of rough walls (the normal part is [`wall_force`]'s):
/// the contact law against a fixed, flat surface. For the left wall
/// `n = +x`, `t = +y`; for the right wall `n = -x`, `t = -y`; the slip of
/// the grain's surface is `v . t - R omega`.
#[allow(clippy::too_many_arguments)]
fn wall_friction(
    law: &PairLaw,
    walls: Walls,
    dt: f64,
    pos: &[[f64; 2]],
    vel: &[[f64; 2]],
    omega: &[f64],
    zeta: &mut [f64],
    force: &mut [[f64; 2]],
    torque: &mut [f64],
) {
    let (lo, hi) = (walls.left + RADIUS, walls.right - RADIUS);
    for k in 0..pos.len() {
        let (x, v) = (pos[k][0], vel[k]);
        let (xi, vn, side) = if x < lo {
            (lo - x, v[0], 1.0)
        } else if x > hi {
            (x - hi, -v[0], -1.0)
        } else {
            zeta[k] = 0.0;
            continue;
        };
        let vt = side * v[1] - RADIUS * omega[k];
        let f = law.force(xi, vn, vt, &mut zeta[k], dt);
        force[k][1] += side * f.tangential;
        torque[k] += -RADIUS * f.tangential;
    }
}

/// Normal force of the walls: spring–dashpot, no history (docs/model.md §3).
#[inline(always)]
fn wall_forces(
    law: &PairLaw,
    walls: Walls,
    pos: &[[f64; 2]],
    vel: &[[f64; 2]],
    force: &mut [[f64; 2]],
) {
    for ((x, v), f) in pos.iter().zip(vel).zip(force) {
        f[0] += wall_force(law, walls, x[0], v[0]);
    }
}

/// Force of the smooth walls on a grain at `x` moving at `vx` (0 when
/// clear): the normal law of [`PairLaw::normal_force`], with no history.
#[inline(always)]
fn wall_force(law: &PairLaw, walls: Walls, x: f64, vx: f64) -> f64 {
    let (lo, hi) = (walls.left + RADIUS, walls.right - RADIUS);
    if x < lo {
        // n = +x, v_n = v_x.
        law.normal_force(lo - x, vx)
    } else if x > hi {
        // n = -x, v_n = -v_x; returned along +x.
        -law.normal_force(x - hi, -vx)
    } else {
        0.0
    }
}

/// Phase 4: second half kick and kinetic energy, each grain handed to the observer.
#[inline(always)]
fn kick_observe<O: Observer>(p: &Params, w: &mut World, avx2: bool, obs: &mut O) -> StepReport {
    let ke = kick_loop(
        avx2,
        p,
        &w.pos,
        &mut w.vel,
        &mut w.omega,
        &w.force,
        &w.torque,
        obs,
    );
    StepReport { kinetic_energy: ke }
}

/// The loop of phase 4, over separate slices (no aliasing): returns the
/// translational kinetic energy.
#[inline(always)]
fn kick_loop_body<O: Observer>(
    p: &Params,
    pos: &[[f64; 2]],
    vel: &mut [[f64; 2]],
    omega: &mut [f64],
    force: &[[f64; 2]],
    torque: &[f64],
    obs: &mut O,
) -> f64 {
    let h = 0.5 * p.dt;
    let hg = h * p.gravity;
    let hi = h / INERTIA;
    let mut ke = 0.0;
    let mut sums = O::Sums::default();
    let grains = pos.iter().zip(vel.iter_mut().zip(omega.iter_mut()));
    for (k, ((x, (v, w)), (f, t))) in grains.zip(force.iter().zip(torque)).enumerate() {
        let vx = v[0] + h * f[0];
        let vy = v[1] + h * f[1] - hg;
        *v = [vx, vy];
        *w += hi * *t;
        ke += vx * vx + vy * vy;
        obs.grain(&mut sums, k, *x, [vx, vy], *w, *f);
    }
    obs.finish(sums);
    0.5 * ke
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_free_grain_falls_as_a_parabola() {
        let law = ContactLaw::default();
        let p = Params::new(&law, 1e-3, 2.0, 0.2);
        let mut w = World::new(
            vec![],
            Walls {
                left: -100.0,
                right: 100.0,
            },
        );
        w.add_grain([0.0, 0.0], [1.0, 0.0]);
        let mut s = Scratch::default();
        for _ in 0..1000 {
            step(&p, &mut w, &mut s, &mut ());
        }
        // Velocity Verlet is exact for a constant force.
        assert!(
            (w.pos[0][1] + 0.5 * 2.0 * 1.0).abs() < 1e-12,
            "y = {}",
            w.pos[0][1]
        );
        assert!((w.pos[0][0] - 1.0).abs() < 1e-12);
        assert!((w.vel[0][1] + 2.0).abs() < 1e-12);
    }

    /// With `contact.clamp_normal` a wall only pushes: a grain leaving
    /// either wall faster than its spring pushes it out feels no pull, where
    /// the unclamped dashpot pulls it back; a grain pressing in is pushed
    /// the same either way.
    #[test]
    fn a_clamped_wall_only_pushes() {
        let walls = Walls {
            left: 0.0,
            right: 10.0,
        };
        // Overlap 1e-3: the spring pushes 100; at speed 1 the dashpot 300.
        let (left, right) = (RADIUS - 1e-3, 10.0 - RADIUS + 1e-3);
        let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
        for clamp in [false, true] {
            let law = PairLaw {
                clamp_normal: clamp,
                ..ContactLaw::default().grain_fixed()
            };
            let leaving = [
                wall_force(&law, walls, left, 1.0),
                wall_force(&law, walls, right, -1.0),
            ];
            if clamp {
                assert_eq!(leaving, [0.0, 0.0]);
            } else {
                assert!(
                    near(leaving[0], -200.0) && near(leaving[1], 200.0),
                    "{leaving:?}"
                );
            }
            let pressing = [
                wall_force(&law, walls, left, -1.0),
                wall_force(&law, walls, right, 1.0),
            ];
            assert!(
                near(pressing[0], 400.0) && near(pressing[1], -400.0),
                "{pressing:?}"
            );
            assert_eq!(wall_force(&law, walls, 5.0, 1.0), 0.0);
        }
    }
}
