//! Every parameter of a series, as read from and written to `config.toml`.
//!
//! Defaults are the constants of MODEL.md. Unknown keys are errors. Values
//! that have a schedule (the time step, the settling limit) are optional in
//! the input and always written out resolved, so `config.toml` in a result
//! folder repeats the run exactly.

use crate::engine::contact::ContactLaw;
use crate::silo::arch::Removal;
use crate::silo::{OutletConvention, Reinjection};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The study's primary time step `delta` (tau).
pub const DELTA: f64 = 1e-4;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Seed of the series; each replica derives its own from it.
    pub seed: u64,
    /// Avalanches to record in the statistics (transients not counted).
    pub avalanches: u64,
    /// Independent silos run in parallel and pooled into one series.
    pub replicas: u32,
    pub silo: SiloConfig,
    pub contact: ContactLaw,
    pub protocol: ProtocolConfig,
    pub numerics: Numerics,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SiloConfig {
    /// Width `W` between the side walls (grain diameters).
    pub width: f64,
    /// Free width `D` of the outlet between the rim grains' surfaces.
    pub outlet: f64,
    /// Number of mobile grains `N`.
    pub grains: u32,
    /// Spacing of the fixed base grains' centres.
    pub base_spacing: f64,
    /// Area fraction of the loose random start the grains fall from.
    pub fill_packing: f64,
    /// Gap between the pile's surface and a relocated grain's bottom.
    pub reinjection_gap: f64,
    /// A passed grain is relocated once its centre is below this height.
    pub relocate_below: f64,
    /// What `outlet` measures: `"gap"` (free span `D`) or `"centres"` (rim
    /// centres `D` apart, free span `D - 1`).
    pub outlet_convention: OutletConvention,
    /// Where relocated grains go: `"surface"` (`reinjection_gap` above the
    /// local surface) or `"top"` (`reinjection_height` above the settled
    /// pile's top, falling onto it).
    pub reinjection: Reinjection,
    /// Release height above the settled pile's top for `reinjection = "top"`.
    pub reinjection_height: f64,
    /// Friction coefficient of the side walls (tangential spring and dashpot
    /// as for grains); 0: smooth walls.
    pub wall_friction: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProtocolConfig {
    /// Gravity in units of `g` (the study's `Gamma`).
    pub gravity: f64,
    /// `epsilon`: `E_rest = epsilon N Gamma` (m g d).
    pub rest_energy_per_grain: f64,
    /// Consecutive steps at or below `E_rest` that make a clog (and a settled fill).
    pub clog_window: u64,
    /// Give up settling the fill after this simulated time (tau); default `500 / sqrt(Gamma)`.
    pub settle_max_tau: Option<f64>,
    /// Consecutive avalanches of size 0 that mean the unclogging is broken.
    pub max_zero_run: u32,
    /// Count each replica's first avalanche (a transient) in the statistics.
    pub include_transient: bool,
    /// Sample the energies of an avalanche (E_k and its parts) every this
    /// many steps (MODEL.md §5: "every step (or every few)"). The clog
    /// criterion and passages see every step.
    pub energy_every: u64,
    /// The clog threshold: `"per_grain"` (`E_rest = epsilon N Gamma`) or
    /// `"opening"` (each replica's kinetic energy before its outlet opened:
    /// the mean over the settling's last quiet window).
    pub rest_energy: RestEnergy,
    /// Which three arch grains are removed: `"keystone"`, `"nearest"` or `"random"`.
    pub removal: Removal,
}

/// The clog threshold (MODEL.md §4.5, §9).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RestEnergy {
    /// Default: `E_rest = epsilon N Gamma`, the same for settling and clogs.
    #[default]
    PerGrain,
    /// The source's words, "the value it had before opening the hole": the
    /// fill settles by `epsilon N Gamma` as usual; each replica's clogs are
    /// then detected against the mean translational kinetic energy of its
    /// last `clog_window` settling steps (the quiet window that opened the
    /// outlet), so no single noisy step sets it.
    Opening,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Numerics {
    /// Time step (tau); default from the schedule of MODEL.md §4.
    pub dt: Option<f64>,
    /// Verlet skin (grain diameters).
    pub skin: f64,
    /// Instructions of the step: `"auto"` (AVX2 encodings where the CPU has
    /// them) or `"portable"`; the results are bit-identical either way.
    pub isa: crate::engine::Isa,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            seed: 1,
            avalanches: 20,
            replicas: 1,
            silo: SiloConfig::default(),
            contact: ContactLaw::default(),
            protocol: ProtocolConfig::default(),
            numerics: Numerics::default(),
        }
    }
}

impl Default for SiloConfig {
    fn default() -> Self {
        Self {
            width: 18.0,
            outlet: 3.0,
            grains: 630,
            base_spacing: 0.5,
            fill_packing: 0.35,
            reinjection_gap: 1.0,
            relocate_below: -1.0,
            outlet_convention: OutletConvention::Gap,
            reinjection: Reinjection::Surface,
            reinjection_height: 20.0,
            wall_friction: 0.0,
        }
    }
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        Self {
            gravity: 1.0,
            rest_energy_per_grain: 1e-6,
            clog_window: 20_000,
            settle_max_tau: None,
            max_zero_run: 10,
            include_transient: false,
            energy_every: 10,
            rest_energy: RestEnergy::PerGrain,
            removal: Removal::Keystone,
        }
    }
}

impl Default for Numerics {
    fn default() -> Self {
        Self {
            dt: None,
            skin: 0.2,
            isa: crate::engine::Isa::Auto,
        }
    }
}

/// The study's time-step schedule (MODEL.md §4).
pub fn scheduled_dt(gravity: f64) -> f64 {
    if gravity <= 0.002 {
        10.0 * DELTA
    } else if gravity < 2.0 {
        DELTA
    } else if gravity < 4.5 {
        DELTA / 3.0
    } else {
        DELTA / 6.0
    }
}

/// A rejected configuration, naming the parameter.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("invalid `{key}` = {value}: {why}")]
    Invalid {
        key: &'static str,
        value: String,
        why: String,
    },
    #[error("cannot read config {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("malformed config {path}: {message}")]
    Malformed { path: String, message: String },
}

fn invalid(
    key: &'static str,
    value: impl std::fmt::Display,
    why: impl Into<String>,
) -> ConfigError {
    ConfigError::Invalid {
        key,
        value: value.to_string(),
        why: why.into(),
    }
}

/// Non-fatal remarks on a valid configuration.
pub type Warnings = Vec<String>;

impl Config {
    /// Read a TOML file; unknown keys and wrong types are errors.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml(&text).map_err(|e| match e {
            ConfigError::Malformed { message, .. } => ConfigError::Malformed {
                path: path.display().to_string(),
                message,
            },
            other => other,
        })
    }

    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Malformed {
            path: "<text>".into(),
            message: e.message().to_string()
                + &e.span()
                    .map(|s| format!(" (at byte {})", s.start))
                    .unwrap_or_default(),
        })
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a config always serialises")
    }

    pub fn dt(&self) -> f64 {
        self.numerics
            .dt
            .unwrap_or_else(|| scheduled_dt(self.protocol.gravity))
    }

    pub fn settle_max_tau(&self) -> f64 {
        self.protocol
            .settle_max_tau
            .unwrap_or_else(|| 500.0 / self.protocol.gravity.sqrt())
    }

    /// `E_rest = epsilon N Gamma` (m g d).
    pub fn rest_energy(&self) -> f64 {
        self.protocol.rest_energy_per_grain * self.silo.grains as f64 * self.protocol.gravity
    }

    /// The same configuration with every scheduled value written out.
    pub fn resolved(&self) -> Self {
        let mut c = self.clone();
        c.numerics.dt = Some(self.dt());
        c.protocol.settle_max_tau = Some(self.settle_max_tau());
        c
    }

    /// Check every parameter against its range; returns warnings for values
    /// that are allowed but suspicious.
    pub fn validate(&self) -> Result<Warnings, ConfigError> {
        let mut warnings = vec![];
        let finite_pos = |key: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(key, v, "must be a finite number > 0"))
            }
        };
        if self.avalanches == 0 {
            return Err(invalid("avalanches", 0, "at least one avalanche is needed"));
        }
        if self.replicas == 0 {
            return Err(invalid("replicas", 0, "at least one replica is needed"));
        }
        if self.replicas as u64 > self.avalanches {
            return Err(invalid(
                "replicas",
                self.replicas,
                format!("more replicas than avalanches ({})", self.avalanches),
            ));
        }

        let s = &self.silo;
        finite_pos("silo.width", s.width)?;
        let rim_centres = match s.outlet_convention {
            OutletConvention::Gap => 1.0,
            OutletConvention::Centres => 0.0,
        };
        if !s.outlet.is_finite() || s.outlet + rim_centres <= 2.0 {
            return Err(invalid(
                "silo.outlet",
                s.outlet,
                match s.outlet_convention {
                    OutletConvention::Gap => "the outlet must be wider than one grain diameter (D > 1)",
                    OutletConvention::Centres => "with outlet_convention = \"centres\" the free span D - 1 must be wider than one grain diameter (D > 2)",
                },
            ));
        }
        if s.outlet + 1.0 + rim_centres > s.width {
            return Err(invalid(
                "silo.outlet",
                s.outlet,
                format!(
                    "too wide for a silo of width {}: the outlet and its two rim grains need D + 2 <= W",
                    s.width
                ),
            ));
        }
        if s.grains == 0 {
            return Err(invalid("silo.grains", 0, "at least one grain is needed"));
        }
        finite_pos("silo.base_spacing", s.base_spacing)?;
        if s.base_spacing > 1.5 {
            return Err(invalid(
                "silo.base_spacing",
                s.base_spacing,
                "base grains' surfaces more than 0.5 diameter apart let grains sink into or through the base (at most 1.5)",
            ));
        }
        if !(s.fill_packing > 0.0 && s.fill_packing <= 0.5) {
            return Err(invalid(
                "silo.fill_packing",
                s.fill_packing,
                "grains cannot fit: a random non-overlapping start needs an area fraction in (0, 0.5]",
            ));
        }
        if s.width < 2.0 {
            return Err(invalid(
                "silo.width",
                s.width,
                "grains cannot fit in a silo narrower than 2 diameters",
            ));
        }
        if !(s.reinjection_gap.is_finite() && s.reinjection_gap >= 0.0) {
            return Err(invalid(
                "silo.reinjection_gap",
                s.reinjection_gap,
                "must be finite and >= 0",
            ));
        }
        if !(s.reinjection_height.is_finite() && s.reinjection_height >= 0.0) {
            return Err(invalid(
                "silo.reinjection_height",
                s.reinjection_height,
                "must be finite and >= 0",
            ));
        }
        if !(s.wall_friction.is_finite() && s.wall_friction >= 0.0) {
            return Err(invalid(
                "silo.wall_friction",
                s.wall_friction,
                "must be a finite number >= 0",
            ));
        }
        if !(s.relocate_below.is_finite() && s.relocate_below < -0.5) {
            return Err(invalid(
                "silo.relocate_below",
                s.relocate_below,
                "must be below -0.5, so that relocated grains have cleared the base",
            ));
        }

        let c = &self.contact;
        finite_pos("contact.kn", c.kn)?;
        finite_pos("contact.kt", c.kt)?;
        for (key, v) in [
            ("contact.gamma_n", c.gamma_n),
            ("contact.gamma_t", c.gamma_t),
            ("contact.mu", c.mu),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(key, v, "must be a finite number >= 0"));
            }
        }

        let p = &self.protocol;
        finite_pos("protocol.gravity", p.gravity)?;
        finite_pos("protocol.rest_energy_per_grain", p.rest_energy_per_grain)?;
        if p.clog_window == 0 {
            return Err(invalid(
                "protocol.clog_window",
                0,
                "must be at least one step",
            ));
        }
        if p.energy_every == 0 || p.energy_every > 1000 {
            return Err(invalid(
                "protocol.energy_every",
                p.energy_every,
                "must be between 1 and 1000 steps (a sample every 0.1 tau at dt = 1e-4)",
            ));
        }
        if let Some(t) = p.settle_max_tau {
            finite_pos("protocol.settle_max_tau", t)?;
        }
        if p.max_zero_run == 0 {
            return Err(invalid("protocol.max_zero_run", 0, "must be at least 1"));
        }

        finite_pos("numerics.skin", self.numerics.skin)?;
        if self.numerics.skin > 1.0 {
            return Err(invalid(
                "numerics.skin",
                self.numerics.skin,
                "a skin above one diameter only slows the run",
            ));
        }
        let dt = self.dt();
        finite_pos("numerics.dt", dt)?;
        let Some(tc) = c.at_gravity(p.gravity).contact_time() else {
            return Err(invalid(
                "contact.gamma_n",
                c.gamma_n,
                "the contact is over-damped (2 k_n < gamma_n^2): no contact time",
            ));
        };
        if dt > tc / 9.0 {
            return Err(invalid(
                "numerics.dt",
                dt,
                format!(
                    "unstable time step: above t_c/9 = {:.3e} (contact time t_c = {:.3e} tau{})",
                    tc / 9.0,
                    tc,
                    scaled_note(c, p.gravity)
                ),
            ));
        }
        if dt > tc / 50.0 {
            warnings.push(format!(
                "numerics.dt = {dt:.3e} is above t_c/50 = {:.3e} (t_c = {tc:.3e} tau{}): collisions are resolved in fewer than 50 steps and the restitution drifts from its analytic value",
                tc / 50.0,
                scaled_note(c, p.gravity)
            ));
        }
        Ok(warnings)
    }
}

/// How `t_c` was scaled, for messages that quote it.
fn scaled_note(c: &ContactLaw, gravity: f64) -> String {
    match c.scaling {
        crate::engine::contact::Scaling::Reference => String::new(),
        crate::engine::contact::Scaling::Weight => {
            format!(", contact.scaling = \"weight\" at Gamma = {gravity}: t_c ~ Gamma^-0.5")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_follows_the_study() {
        assert_eq!(scheduled_dt(0.001), 1e-3);
        assert_eq!(scheduled_dt(1.0), 1e-4);
        assert_eq!(scheduled_dt(3.0), 1e-4 / 3.0);
        assert_eq!(scheduled_dt(10.0), 1e-4 / 6.0);
    }

    #[test]
    fn default_round_trips_through_toml() {
        let c = Config::default().resolved();
        assert_eq!(Config::from_toml(&c.to_toml()).unwrap(), c);
        assert!(Config::default().validate().unwrap().is_empty());
    }
}
