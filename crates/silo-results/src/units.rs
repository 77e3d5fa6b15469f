//! Laboratory units: `d = 1 mm`, `g = 9.81 m/s^2` (docs/model.md §1). Simulations
//! work in `d`, `m`, `tau = sqrt(d/g)`; these convert for the files and
//! figures that speak seconds and mm^2/s^2.

/// `tau = sqrt(d/g)` in seconds: `sqrt(1e-3 / 9.81)`.
pub const TAU_S: f64 = 0.010_096_375_546_923_96;

/// `(d/tau)^2 = g d` in mm^2/s^2: one `m g d` of energy per unit mass.
pub const ENERGY_MM2_S2: f64 = 9810.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tau_and_energy_are_those_of_d_1mm_and_g_9_81() {
        assert!((TAU_S - (1e-3f64 / 9.81).sqrt()).abs() < 1e-15);
        assert!((ENERGY_MM2_S2 - 9.81 * 1e3).abs() < 1e-9);
    }
}
