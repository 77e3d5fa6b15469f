//! The plain data the simulator hands to the renderer: one instant of one silo.
//!
//! Units are the simulation's: lengths in grain diameters `d`, time in
//! `tau = sqrt(d/g)`, velocities in `d/tau`, angular velocities in `1/tau`.

use serde::{Deserialize, Serialize};

/// Laboratory time unit: `tau = sqrt(d/g)` with `d = 1 mm`, `g = 9.81 m/s^2`
/// (the one of `silo_results::units`).
pub use silo_results::units::TAU_S as TAU_SECONDS;
/// One `d/tau` in mm/s (`d = 1 mm`): `1 / tau`.
pub const MM_PER_S_PER_D_TAU: f64 = 1.0 / TAU_SECONDS;

/// One mobile grain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grain {
    /// Centre (x, y), grain diameters; y = 0 is the line of base-grain centres.
    pub pos: [f64; 2],
    /// Velocity, d/tau.
    pub vel: [f64; 2],
    /// Angular velocity about z, 1/tau.
    pub omega: f64,
    /// Diameter (1 for the monodisperse study).
    pub diameter: f64,
    /// Number of contacts (grains, base grains and walls).
    pub contacts: u32,
}

impl Grain {
    /// |v| in d/tau.
    pub fn speed(&self) -> f64 {
        self.vel[0].hypot(self.vel[1])
    }
}

/// One instant of one silo.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Simulated time, tau.
    pub time_tau: f64,
    /// Silo width W: walls at x = 0 and x = W.
    pub width: f64,
    /// Outlet width D, centred at W/2, between the surfaces of the rim grains.
    pub outlet: f64,
    /// Gravity factor Gamma (gravity is Gamma g).
    pub gravity: f64,
    /// Mobile grains.
    pub grains: Vec<Grain>,
    /// Centres of the fixed base grains (diameter 1), on y = 0.
    pub fixed: Vec<[f64; 2]>,
    /// Indices into `grains` of the detected blocking arch (may be empty).
    pub arch: Vec<usize>,
}

/// Diameter of the fixed base grains.
pub const FIXED_DIAMETER: f64 = 1.0;

impl Frame {
    /// Lowest and highest y reached by any grain surface (mobile or fixed),
    /// `None` for a frame without grains.
    pub fn y_extent(&self) -> Option<(f64, f64)> {
        let mobile = self
            .grains
            .iter()
            .map(|g| (g.pos[1] - 0.5 * g.diameter, g.pos[1] + 0.5 * g.diameter));
        let fixed = self
            .fixed
            .iter()
            .map(|p| (p[1] - 0.5 * FIXED_DIAMETER, p[1] + 0.5 * FIXED_DIAMETER));
        mobile
            .chain(fixed)
            .filter(|(lo, hi)| lo.is_finite() && hi.is_finite())
            .fold(None, |acc, (lo, hi)| match acc {
                None => Some((lo, hi)),
                Some((a, b)) => Some((f64::min(a, lo), f64::max(b, hi))),
            })
    }

    /// Whether grain `i` belongs to the detected arch.
    pub fn in_arch(&self, i: usize) -> bool {
        self.arch.contains(&i)
    }

    /// Largest mobile-grain speed, d/tau (0 without grains).
    pub fn max_speed(&self) -> f64 {
        self.grains
            .iter()
            .map(Grain::speed)
            .filter(|s| s.is_finite())
            .fold(0.0, f64::max)
    }
}
