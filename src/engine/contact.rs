//! The contact law of docs/model.md §2: a linear spring–dashpot along the normal and
//! a Cundall–Strack spring with a Coulomb cap along the tangent.
//!
//! Conventions (one pair `i`, `j`; `j` may be a fixed grain):
//! - `n = (r_i - r_j) / |r_i - r_j|` points from `j` to `i`; the overlap is
//!   `xi = d - |r_i - r_j|` (positive in contact);
//! - `t = (-n_y, n_x)` is `n` turned a quarter turn anticlockwise;
//! - `v_n = (v_i - v_j) . n`, positive when the grains separate;
//! - `v_t = (v_i - v_j) . t - R (omega_i + omega_j)`: the velocity of `i`'s
//!   surface relative to `j`'s at the contact point (each surface point moves
//!   with `v + omega x r`, the contact sits at `-R n` from `i` and `+R n` from `j`);
//! - `F_n = k_n xi - gamma_n v_n` (no clamp unless asked: LAMMPS' default);
//! - the spring elongation integrates `zeta += v_t dt` and the trial force is
//!   `F_t = -k_t zeta - gamma_t v_t`;
//! - Coulomb: when `|F_t| > mu |F_n|` (full `F_n`, dashpot included) the pair
//!   slides, `F_t = mu |F_n| sign(F_t trial)`; a spring stretched beyond the
//!   limit is truncated to it, `zeta = -F_t / k_t`, so that the spring alone
//!   carries the limit (see [`SlidingSpring`] for the variants);
//! - grain `i` receives `F_n n + F_t t`, grain `j` the opposite; both receive
//!   the torque `-R F_t` (the tangential force acts at their surfaces, on
//!   opposite sides of each centre).

use serde::{Deserialize, Serialize};

/// Radius of every grain: the grain diameter is the unit of length.
pub const RADIUS: f64 = 0.5;
/// Moment of inertia of a uniform disk of unit mass and diameter: `m d^2 / 8`.
pub const INERTIA: f64 = 0.125;

/// How the dashpot coefficients are read (docs/model.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Damping {
    /// `gamma` multiplies the relative velocity directly (the study's reading).
    Direct,
    /// `gamma` multiplies the reduced mass times the relative velocity
    /// (LAMMPS' `gran/hooke/history` reading).
    ReducedMass,
}

/// What the tangential spring holds while the pair slides (`|F_t|` is the
/// Coulomb limit in every case).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlidingSpring {
    /// Default. The spring is truncated to the limit when it alone exceeds it
    /// (`k_t |zeta| = mu |F_n|`, docs/model.md's rule), and otherwise keeps its
    /// elongation: when the dashpot is what exceeds the limit, the spring is
    /// not stretched up to it. Energy never grows (docs/physics.md).
    Capped,
    /// docs/model.md read literally: on every sliding step the spring alone is set
    /// to the limit. When the dashpot alone exceeds the limit (the onset of a
    /// fast grazing contact) this stretches the spring by fiat and stores
    /// energy no force paid for.
    Limit,
    /// LAMMPS: spring plus dashpot sit on the limit (can load the spring backwards).
    SpringPlusDashpot,
}

/// In which units the contact constants are fixed (docs/model.md §9): each of
/// `k` (m g/d) and `gamma` (m sqrt(g/d)) may be read in the reference `g` or
/// in the actual gravity `Gamma g`. In units of `d`, `m` and `Gamma g` the
/// model depends on `Gamma` only through the softness `k_n d / (m Gamma g)`
/// and the damping ratio `gamma_n / sqrt(k_n m)`; the four readings fix them
/// differently (docs/gravity.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scaling {
    /// Default (docs/model.md §1): `k` and `gamma` are fixed in units of the
    /// reference `g`, so a contact gets softer relative to a grain's weight as
    /// `Gamma` grows (softness `1e5 / Gamma`); the restitution is constant.
    Reference,
    /// Both constants in units of the actual gravity `Gamma g`:
    /// `k ~ Gamma`, `gamma ~ Gamma^0.5`, so overlaps under a grain's weight,
    /// the restitution and `t_c sqrt(Gamma)` are the same at every `Gamma`:
    /// with `dt ~ Gamma^-0.5` the model is exactly gravity-free.
    Weight,
    /// Only the stiffnesses in units of the actual gravity (`k ~ Gamma`,
    /// `gamma` fixed): the softness is constant, the restitution rises with
    /// `Gamma`, and below `Gamma` of about 0.45 the contact is over-damped.
    WeightStiffness,
    /// Only the dampings in units of the actual gravity (`gamma ~ Gamma^0.5`,
    /// `k` fixed): the softness is `1e5 / Gamma`, the restitution falls with
    /// `Gamma`, and above `Gamma` of about 2.2 the contact is over-damped.
    WeightDamping,
}

impl Scaling {
    /// Every reading, in the order of docs/gravity.md's table.
    pub const ALL: [Scaling; 4] = [
        Scaling::Reference,
        Scaling::Weight,
        Scaling::WeightStiffness,
        Scaling::WeightDamping,
    ];

    /// The factors on the stiffnesses and on the dampings at `gravity`.
    pub fn factors(self, gravity: f64) -> (f64, f64) {
        match self {
            Scaling::Reference => (1.0, 1.0),
            Scaling::Weight => (gravity, gravity.sqrt()),
            Scaling::WeightStiffness => (gravity, 1.0),
            Scaling::WeightDamping => (1.0, gravity.sqrt()),
        }
    }

    /// The name `config.toml` uses.
    pub fn name(self) -> &'static str {
        match self {
            Scaling::Reference => "reference",
            Scaling::Weight => "weight",
            Scaling::WeightStiffness => "weight_stiffness",
            Scaling::WeightDamping => "weight_damping",
        }
    }
}

/// Material constants of the contact law, in units of m, g, d.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactLaw {
    /// Normal stiffness `k_n` (m g / d).
    pub kn: f64,
    /// Tangential stiffness `k_t` (m g / d); docs/model.md: `2/7 k_n`.
    pub kt: f64,
    /// Normal damping `gamma_n` (m sqrt(g/d)).
    pub gamma_n: f64,
    /// Tangential damping `gamma_t` (m sqrt(g/d)).
    pub gamma_t: f64,
    /// Friction coefficient `mu` of grain–grain and grain–base contacts.
    pub mu: f64,
    /// Reading of the damping coefficients.
    pub damping: Damping,
    /// What the tangential spring holds while sliding.
    pub sliding_spring: SlidingSpring,
    /// Clamp the normal force to non-negative values (no attraction while the
    /// dashpot pulls during separation). Off by default, as in LAMMPS.
    pub clamp_normal: bool,
    /// Units the constants above are fixed in (see [`ContactLaw::at_gravity`]).
    pub scaling: Scaling,
}

impl Default for ContactLaw {
    fn default() -> Self {
        Self {
            kn: 1e5,
            kt: 2.0 / 7.0 * 1e5,
            gamma_n: 300.0,
            gamma_t: 200.0,
            mu: 0.5,
            damping: Damping::Direct,
            sliding_spring: SlidingSpring::Capped,
            clamp_normal: false,
            scaling: Scaling::Reference,
        }
    }
}

/// Reduced mass of a pair of mobile unit-mass grains.
pub const GRAIN_GRAIN_REDUCED_MASS: f64 = 0.5;
/// Reduced mass of a mobile grain against a fixed grain or a wall (infinitely heavy).
pub const GRAIN_FIXED_REDUCED_MASS: f64 = 1.0;

impl ContactLaw {
    /// The constants in force at gravity `Gamma`: unchanged under
    /// [`Scaling::Reference`]; otherwise the stiffnesses times `Gamma` and/or
    /// the dampings times `Gamma^0.5`, as [`Scaling::factors`] says.
    pub fn at_gravity(&self, gravity: f64) -> ContactLaw {
        if self.scaling == Scaling::Reference {
            return self.clone();
        }
        let (stiffness, damping) = self.scaling.factors(gravity);
        ContactLaw {
            kn: self.kn * stiffness,
            kt: self.kt * stiffness,
            gamma_n: self.gamma_n * damping,
            gamma_t: self.gamma_t * damping,
            ..self.clone()
        }
    }

    /// Coefficients for a pair of mobile grains.
    pub fn grain_grain(&self) -> PairLaw {
        self.pair(GRAIN_GRAIN_REDUCED_MASS)
    }

    /// Coefficients for a mobile grain against a fixed grain or a wall.
    pub fn grain_fixed(&self) -> PairLaw {
        self.pair(GRAIN_FIXED_REDUCED_MASS)
    }

    fn pair(&self, reduced_mass: f64) -> PairLaw {
        let factor = match self.damping {
            Damping::Direct => 1.0,
            Damping::ReducedMass => reduced_mass,
        };
        PairLaw {
            kn: self.kn,
            kt: self.kt,
            inv_kt: 1.0 / self.kt,
            gn: self.gamma_n * factor,
            gt: self.gamma_t * factor,
            mu: self.mu,
            sliding: self.sliding_spring,
            clamp_normal: self.clamp_normal,
            reduced_mass,
        }
    }

    /// The normal contact of `reduced_mass` as a damped oscillator:
    /// `(omega_0^2, beta)`, with `omega_0^2 = k_n / m_r` and `beta = gamma_n
    /// / 2 m_r` (the damping as the pair law applies it).
    fn oscillator(&self, reduced_mass: f64) -> (f64, f64) {
        let pl = self.pair(reduced_mass);
        (pl.kn / reduced_mass, pl.gn / (2.0 * reduced_mass))
    }

    /// Analytic head-on collision of a linear spring–dashpot (no clamp):
    /// `(restitution, contact time)` for the given reduced mass, or `None`
    /// when the contact is over-damped.
    pub fn head_on(&self, reduced_mass: f64) -> Option<(f64, f64)> {
        let (w0sq, beta) = self.oscillator(reduced_mass);
        let wsq = w0sq - beta * beta;
        if wsq <= 0.0 {
            return None;
        }
        let tc = std::f64::consts::PI / wsq.sqrt();
        Some(((-beta * tc).exp(), tc))
    }

    /// Analytic deepest overlap (diameters) of a head-on impact at relative
    /// speed `speed` (no clamp, no gravity): `speed / omega_0` for an
    /// undamped spring, less by the damping. Under-damped, the overlap
    /// peaks when `tan(omega t) = omega / beta`; critically damped, at `t =
    /// 1 / beta`; over-damped, where its two relaxations balance.
    pub fn impact_overlap(&self, reduced_mass: f64, speed: f64) -> f64 {
        let (w0sq, beta) = self.oscillator(reduced_mass);
        let wsq = w0sq - beta * beta;
        let peak = if wsq > 0.0 {
            let w = wsq.sqrt();
            let t = (w / beta).atan() / w;
            (-beta * t).exp() * (w * t).sin() / w
        } else if wsq == 0.0 {
            (-1.0f64).exp() / beta
        } else {
            let s = (-wsq).sqrt();
            let (fast, slow) = (beta + s, beta - s);
            let t = (fast / slow).ln() / (fast - slow);
            ((-slow * t).exp() - (-fast * t).exp()) / (fast - slow)
        };
        speed * peak
    }

    /// Grain–grain contact time `t_c`, the shortest of the model: it bounds
    /// the time step (docs/model.md §4). `None` when the contact is over-damped.
    pub fn contact_time(&self) -> Option<f64> {
        self.head_on(GRAIN_GRAIN_REDUCED_MASS).map(|(_, tc)| tc)
    }

    /// The time that bounds the step, of the grain–grain contact: `t_c`
    /// when the contact is under-damped; when it is over-damped (no
    /// rebound, so no `t_c`), `pi / lambda` with `lambda = beta +
    /// sqrt(beta^2 - omega_0^2)` its fast relaxation rate, from the
    /// stiffness (`omega_0^2 = k_n / m_r`) and the damping rate
    /// (`beta = gamma_n / 2 m_r`). At critical damping both are the undamped
    /// half-period `pi / omega_0`; deep in the over-damped range `lambda`
    /// tends to the dashpot's rate `gamma_n / m_r`, which an explicit step
    /// must resolve.
    pub fn step_time(&self) -> StepTime {
        match self.contact_time() {
            Some(tc) => StepTime::ContactTime(tc),
            None => {
                let (w0sq, beta) = self.oscillator(GRAIN_GRAIN_REDUCED_MASS);
                let lambda = beta + (beta * beta - w0sq).max(0.0).sqrt();
                StepTime::Relaxation(std::f64::consts::PI / lambda)
            }
        }
    }
}

/// The time scale of a contact that bounds the step (see
/// [`ContactLaw::step_time`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepTime {
    /// An under-damped contact: its contact time `t_c` (tau).
    ContactTime(f64),
    /// An over-damped contact: `pi` over its fast relaxation rate (tau).
    Relaxation(f64),
}

impl StepTime {
    /// The time itself (tau).
    pub fn value(self) -> f64 {
        match self {
            StepTime::ContactTime(t) | StepTime::Relaxation(t) => t,
        }
    }

    /// How messages name it.
    pub fn symbol(self) -> &'static str {
        match self {
            StepTime::ContactTime(_) => "t_c",
            StepTime::Relaxation(_) => "t_r",
        }
    }

    /// What it is, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            StepTime::ContactTime(_) => "contact time",
            StepTime::Relaxation(_) => {
                "the contact is over-damped: pi over its fast relaxation rate"
            }
        }
    }
}

/// Contact coefficients for one kind of pair, damping already scaled.
#[derive(Clone, Copy, Debug)]
pub struct PairLaw {
    pub kn: f64,
    pub kt: f64,
    pub inv_kt: f64,
    pub gn: f64,
    pub gt: f64,
    pub mu: f64,
    pub sliding: SlidingSpring,
    pub clamp_normal: bool,
    pub reduced_mass: f64,
}

/// Normal and tangential force of one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// Along `n` (positive: repulsion).
    pub normal: f64,
    /// Along `t`.
    pub tangential: f64,
}

impl PairLaw {
    /// Normal force of a contact with overlap `xi > 0` and normal relative
    /// velocity `vn` (positive: separating). The one place the normal law
    /// is written: pairs ([`PairLaw::force`]) and the walls share it.
    #[inline(always)]
    pub fn normal_force(&self, xi: f64, vn: f64) -> f64 {
        let f = self.kn * xi - self.gn * vn;
        if self.clamp_normal {
            f.max(0.0)
        } else {
            f
        }
    }

    /// Force of a contact with overlap `xi > 0`, normal and tangential relative
    /// velocities `vn`, `vt`; advances the spring elongation `zeta` by one step
    /// `dt` and applies the Coulomb limit to it.
    #[inline(always)]
    pub fn force(&self, xi: f64, vn: f64, vt: f64, zeta: &mut f64, dt: f64) -> ContactForce {
        let fnorm = self.normal_force(xi, vn);
        let z = *zeta + vt * dt;
        let trial = -self.kt * z - self.gt * vt;
        let limit = self.mu * fnorm.abs();
        let sliding = trial.abs() > limit;
        let ft = if sliding {
            limit.copysign(trial)
        } else {
            trial
        };
        if sliding {
            *zeta = match self.sliding {
                SlidingSpring::Capped => {
                    let cap = limit * self.inv_kt;
                    if z.abs() > cap {
                        -ft * self.inv_kt
                    } else {
                        z
                    }
                }
                SlidingSpring::Limit => -ft * self.inv_kt,
                SlidingSpring::SpringPlusDashpot => -(ft + self.gt * vt) * self.inv_kt,
            };
        } else {
            *zeta = z;
        }
        ContactForce {
            normal: fnorm,
            tangential: ft,
        }
    }
}

/// Elastic energy stored in a contact: normal and tangential springs.
pub fn spring_energy(law: &PairLaw, xi: f64, zeta: f64) -> f64 {
    let normal = if xi > 0.0 {
        0.5 * law.kn * xi * xi
    } else {
        0.0
    };
    normal + 0.5 * law.kt * zeta * zeta
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_values_match_model() {
        let law = ContactLaw::default();
        let (e, tc) = law.head_on(0.5).unwrap();
        assert!((e - 0.058).abs() < 0.001, "e = {e}");
        assert!((tc - 9.47e-3).abs() < 0.01e-3, "tc = {tc}");
        let (e, tc) = law.head_on(1.0).unwrap();
        assert!((e - 0.184).abs() < 0.001, "e = {e}");
        assert!((tc - 1.13e-2).abs() < 0.01e-2, "tc = {tc}");
        let rm = ContactLaw {
            damping: Damping::ReducedMass,
            ..ContactLaw::default()
        };
        let (e, tc) = rm.head_on(0.5).unwrap();
        assert!((e - 0.33).abs() < 0.005, "e = {e}");
        assert!((tc - 7.46e-3).abs() < 0.01e-3, "tc = {tc}");
    }

    /// Why `Capped` is the default: at the onset of a fast grazing contact the
    /// dashpot alone exceeds the limit, and the literal rule stretches the
    /// spring to the limit in one step, storing far more energy than the
    /// friction force did work in that step.
    #[test]
    fn literal_limit_rule_stores_energy_no_force_paid_for() {
        let (xi, vn, vt, dt) = (1e-4, -1.0, 1.0, 1e-4);
        for (rule, gains) in [(SlidingSpring::Limit, true), (SlidingSpring::Capped, false)] {
            let law = ContactLaw {
                sliding_spring: rule,
                ..ContactLaw::default()
            }
            .grain_fixed();
            let mut zeta = 0.0;
            let f = law.force(xi, vn, vt, &mut zeta, dt);
            let stored = 0.5 * law.kt * zeta * zeta;
            let work_against_slip = f.tangential.abs() * vt * dt;
            assert_eq!(
                stored > work_against_slip,
                gains,
                "{rule:?}: stored {stored}, work {work_against_slip}"
            );
        }
    }

    #[test]
    fn sliding_spring_alone_carries_the_limit() {
        let law = ContactLaw::default().grain_fixed();
        // A spring stretched past the limit: the trial force exceeds mu F_n.
        let mut zeta = 0.01;
        let f = law.force(1e-3, 0.0, 0.01, &mut zeta, 1e-4);
        assert!((f.tangential.abs() - law.mu * f.normal).abs() < 1e-9);
        assert!((law.kt * zeta.abs() - law.mu * f.normal).abs() < 1e-9);
        assert!(f.tangential < 0.0, "friction opposes the slip");
    }

    /// A slip one way is the mirror image of the slip the other way under
    /// every sliding rule (force and spring exactly negated), and
    /// `spring_plus_dashpot` puts spring and dashpot together on the limit
    /// with their signs, `-k_t zeta - gamma_t v_t = F_t`, for either slip.
    #[test]
    fn a_slip_either_way_slides_as_its_mirror_image_under_every_rule() {
        let (xi, dt) = (1e-3, 1e-4);
        for rule in [
            SlidingSpring::Capped,
            SlidingSpring::Limit,
            SlidingSpring::SpringPlusDashpot,
        ] {
            let law = ContactLaw {
                sliding_spring: rule,
                ..ContactLaw::default()
            }
            .grain_fixed();
            let limit = law.mu * law.kn * xi;
            // The dashpot alone carries 40 % of the limit at |v_t| = 0.1.
            let slide = |vt: f64| {
                let mut zeta = 0.0;
                let mut f = law.force(xi, 0.0, vt, &mut zeta, dt);
                for _ in 0..4000 {
                    f = law.force(xi, 0.0, vt, &mut zeta, dt);
                }
                (f.tangential, zeta)
            };
            let (ft, zeta) = slide(0.1);
            assert!(
                ft < 0.0 && (ft.abs() - limit).abs() < 1e-9 * limit,
                "{rule:?}: F_t = {ft}, limit {limit}"
            );
            assert_eq!(slide(-0.1), (-ft, -zeta), "{rule:?}");
            if rule == SlidingSpring::SpringPlusDashpot {
                for vt in [0.1, -0.1] {
                    let (ft, zeta) = slide(vt);
                    let (spring, dashpot) = (-law.kt * zeta, -law.gt * vt);
                    assert!(
                        (spring + dashpot - ft).abs() < 1e-9 * limit,
                        "v_t = {vt}: spring {spring} + dashpot {dashpot} vs F_t {ft}"
                    );
                }
            }
        }
    }
}
