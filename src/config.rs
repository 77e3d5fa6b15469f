//! Every parameter of a series, as read from and written to `config.toml`.
//!
//! Defaults are the constants of docs/model.md. Unknown keys are errors. Values
//! that have a schedule (the time step, the settling limit) are optional in
//! the input and always written out resolved, so `config.toml` in a result
//! folder repeats the run exactly.

use crate::engine::contact::{ContactLaw, StepTime, GRAIN_GRAIN_REDUCED_MASS};
use crate::silo::arch::Removal;
use crate::silo::{OutletConvention, Reinjection, MAX_OVERLAP};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The study's primary time step `delta` (tau).
pub const DELTA: f64 = 1e-4;
/// The source's settle and clog window (steps).
pub const DEFAULT_WINDOW: u64 = 20_000;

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
    /// Consecutive steps at or below `E_rest` that make a clog (and a settled
    /// fill); steps of the source's schedule under `numerics.schedule =
    /// "contact"`, so that the window keeps its duration.
    pub clog_window: u64,
    /// The same window as a time in units of the actual gravity's
    /// `sqrt(d / (Gamma g))` (`tau / sqrt(Gamma)`), when set: it replaces
    /// `clog_window` (which must then keep its default), so the window lasts
    /// the same number of free-fall times at every `Gamma`. Unset (default):
    /// the window is counted in steps, as the source does. Never written
    /// when unset; `summary.json` records the window in steps and in tau.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clog_window_time: Option<f64>,
    /// Give up settling the fill after this simulated time (tau); default `500 / sqrt(Gamma)`.
    pub settle_max_tau: Option<f64>,
    /// Give up an avalanche that has not clogged after this simulated time
    /// (tau, from its start); default `1e5 / sqrt(min(Gamma, 1))`. Never
    /// written when unset, so older `config.toml` files read the same.
    pub avalanche_max_tau: Option<f64>,
    /// Consecutive avalanches of size 0 that mean the unclogging is broken.
    pub max_zero_run: u32,
    /// Count each replica's first avalanche (a transient) in the statistics.
    pub include_transient: bool,
    /// Sample the energies of an avalanche (E_k and its parts) every this
    /// many steps (docs/model.md §5: "every step (or every few)"). The clog
    /// criterion and passages see every step.
    pub energy_every: u64,
    /// The clog threshold: `"per_grain"` (`E_rest = epsilon N Gamma`) or
    /// `"opening"` (each replica's kinetic energy before its outlet opened:
    /// the mean over the settling's last quiet window).
    pub rest_energy: RestEnergy,
    /// Which three arch grains are removed: `"keystone"`, `"nearest"` or `"random"`.
    pub removal: Removal,
}

/// The clog threshold (docs/model.md §4.5, §9).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RestEnergy {
    /// Default: `E_rest = epsilon N Gamma`, the same for settling and clogs.
    #[default]
    PerGrain,
    /// The source's words, "the value it had before opening the hole": the
    /// fill settles by `epsilon N Gamma` as usual; each replica's clogs are
    /// then detected against the mean translational kinetic energy of the
    /// quiet window that opened its outlet (its last
    /// [`Config::window_steps`] settling steps: `clog_window`, or
    /// `clog_window_time` when set), so no single noisy step sets it.
    Opening,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Numerics {
    /// Time step (tau); default from the schedule of docs/model.md §4.
    pub dt: Option<f64>,
    /// Factor on the scheduled time step, when `dt` is not set (default 1,
    /// at most 1): the one key that shortens the step at every gravity, to
    /// measure what the step moves. Not written when 1; a resolved
    /// configuration holds the scaled `dt` beside it.
    #[serde(skip_serializing_if = "is_one")]
    pub dt_scale: f64,
    /// When set, the time step is the contact's own time divided by this
    /// many steps, at every `Gamma` (`dt = t_c(Gamma) / N`, with `t_c` of
    /// the reading `contact.scaling` makes; an over-damped contact's
    /// relaxation time where it has no `t_c`), instead of the source's
    /// schedule. Never written when unset; a resolved configuration holds
    /// the `dt` it gives beside it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps_per_contact: Option<f64>,
    /// How `steps_per_contact` meets the source's schedule: `"source"`
    /// (default: `t_c / N` at every `Gamma` where `steps_per_contact` is
    /// set, else the schedule) or `"contact"` (the coarser of the two: `t_c
    /// / N` where the schedule is finer, the schedule where it is already
    /// coarser; needs `steps_per_contact`). The study's named choice
    /// (docs/model.md, "The study's numerics"). Never written when
    /// `"source"`.
    #[serde(skip_serializing_if = "Schedule::is_source")]
    pub schedule: Schedule,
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
            clog_window: DEFAULT_WINDOW,
            clog_window_time: None,
            settle_max_tau: None,
            avalanche_max_tau: None,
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
            dt_scale: 1.0,
            steps_per_contact: None,
            schedule: Schedule::Source,
            skin: 0.2,
            isa: crate::engine::Isa::Auto,
        }
    }
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// `numerics.schedule`: how the step from the contact time meets the
/// source's schedule.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Schedule {
    /// The source's schedule, or `t_c / N` at every `Gamma` where
    /// `numerics.steps_per_contact` is set.
    #[default]
    Source,
    /// The coarser of the source's schedule and `t_c / N`.
    Contact,
}

impl Schedule {
    fn is_source(&self) -> bool {
        *self == Schedule::Source
    }
}

/// The study's time-step schedule (docs/model.md §4).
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
    // The I/O error is in the message, not a `source`: a source would be
    // printed a second time by `{:#}`, which prints the chain.
    #[error("cannot read config {path}: {error}")]
    Read { path: String, error: std::io::Error },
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
        let text = std::fs::read_to_string(path).map_err(|error| ConfigError::Read {
            path: path.display().to_string(),
            error,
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
                    .map(|s| {
                        // Name the line, hence the key, the error is on.
                        let at = s.start.min(text.len());
                        let line = text.as_bytes()[..at]
                            .iter()
                            .filter(|&&b| b == b'\n')
                            .count()
                            + 1;
                        let shown = text.lines().nth(line - 1).unwrap_or("").trim();
                        let shown: String = shown.chars().take(80).collect();
                        format!(" (at byte {}, line {line}: `{shown}`)", s.start)
                    })
                    .unwrap_or_default(),
        })
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a config always serialises")
    }

    /// The time step: `numerics.dt` if set, else the contact's time over
    /// `numerics.steps_per_contact` if set, else the schedule times
    /// `numerics.dt_scale`.
    pub fn dt(&self) -> f64 {
        self.numerics.dt.unwrap_or_else(|| self.unset_dt())
    }

    /// The step `dt()` gives when `numerics.dt` is not set.
    fn unset_dt(&self) -> f64 {
        let schedule = scheduled_dt(self.protocol.gravity) * self.numerics.dt_scale;
        match (self.numerics.steps_per_contact, self.numerics.schedule) {
            (Some(n), Schedule::Source) => self.step_time().value() / n,
            (Some(n), Schedule::Contact) => (self.step_time().value() / n).max(schedule),
            (None, _) => schedule,
        }
    }

    /// The contact law in force at this configuration's gravity.
    pub fn contact_at_gravity(&self) -> ContactLaw {
        self.contact.at_gravity(self.protocol.gravity)
    }

    /// The time that bounds the step at this configuration's gravity (see
    /// [`ContactLaw::step_time`]).
    pub fn step_time(&self) -> StepTime {
        self.contact_at_gravity().step_time()
    }

    /// Consecutive steps at or below the threshold that make a clog (and a
    /// settled fill): `protocol.clog_window`, or `protocol.clog_window_time`
    /// in steps of `dt()` (rounded, at least one). Under `numerics.schedule
    /// = "contact"`, `protocol.clog_window` counts steps of the source's
    /// schedule: the window lasts as long as the source's.
    pub fn window_steps(&self) -> u64 {
        // A count of steps, rounded, at least one.
        let whole = |n: f64| {
            let n = n.round();
            if n.is_finite() && n >= 1.0 {
                (n as u64).min(MAX_WINDOW_STEPS)
            } else {
                1
            }
        };
        match (self.protocol.clog_window_time, self.numerics.schedule) {
            (Some(t), _) => whole(t / (self.protocol.gravity.sqrt() * self.dt())),
            (None, Schedule::Source) => self.protocol.clog_window,
            // A coarser step keeps the source's windows in time: as many
            // of its own steps as last `clog_window` steps of the schedule,
            // so that only the step differs from the source.
            (None, Schedule::Contact) => {
                let schedule = scheduled_dt(self.protocol.gravity) * self.numerics.dt_scale;
                whole(self.protocol.clog_window as f64 * schedule / self.dt())
            }
        }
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

    /// Every key of a configuration with its default value, as a TOML
    /// table, so that tools naming keys (sweep variants, the fuzz) know them
    /// all: the resolved defaults, plus [`Config::unwritten_keys`].
    pub fn every_key() -> toml::Value {
        let c = Self::default().resolved();
        let mut v = toml::Value::try_from(&c).expect("a config serialises");
        for (section, key, value) in c.unwritten_keys() {
            v[section]
                .as_table_mut()
                .expect("a section is a table")
                .insert(key.into(), value);
        }
        v
    }

    /// The keys a `config.toml` leaves out while they hold their default
    /// (unset, or skipped when at their default), as `(section, key, value)`:
    /// each with the value that reads as its default, the unset ones at
    /// Gamma = 1 (the scheduled step, the 20 000-step window). A key the
    /// parser knows that neither the written defaults nor this list hold
    /// fails `every_key_lists_every_key_the_parser_knows`.
    fn unwritten_keys(&self) -> [(&'static str, &'static str, toml::Value); 5] {
        use toml::Value::{Float, String};
        let tc = self.step_time().value();
        [
            (
                "protocol",
                "avalanche_max_tau",
                Float(self.avalanche_max_tau()),
            ),
            (
                "protocol",
                "clog_window_time",
                Float(DEFAULT_WINDOW as f64 * scheduled_dt(1.0)),
            ),
            ("numerics", "dt_scale", Float(self.numerics.dt_scale)),
            ("numerics", "schedule", String("source".into())),
            (
                "numerics",
                "steps_per_contact",
                Float(tc / scheduled_dt(1.0)),
            ),
        ]
    }

    /// The longest one avalanche may flow before the run gives up on a clog
    /// (tau); default `1e5 / sqrt(min(Gamma, 1))`. Below `Gamma = 1` the
    /// flow slows as `Gamma^0.5`, so the limit grows. Above, it stays at
    /// 1e5 tau: the flow speeds up, but at wide outlets the avalanches grow
    /// faster (at `D = 5`, `Gamma = 10`, `1e5 / sqrt(Gamma)` would hold only
    /// about 8 mean avalanches).
    pub fn avalanche_max_tau(&self) -> f64 {
        self.protocol
            .avalanche_max_tau
            .unwrap_or_else(|| 1e5 / self.protocol.gravity.min(1.0).sqrt())
    }

    /// Check every parameter against its range, before anything is written;
    /// returns warnings for values that are allowed but suspicious. The
    /// checks go section by section (`validate_counts`, `silo`,
    /// `contact`, `protocol`, `numerics`), then the combinations (time step
    /// against contact time, memory): a new key goes into its section's
    /// function.
    pub fn validate(&self) -> Result<Warnings, ConfigError> {
        let mut warnings = vec![];
        self.validate_counts()?;
        self.validate_silo(&mut warnings)?;
        self.validate_contact(&mut warnings)?;
        self.validate_protocol(&mut warnings)?;
        self.validate_numerics(&mut warnings)?;
        self.validate_memory()?;
        Ok(warnings)
    }

    /// `seed`, `avalanches`, `replicas`.
    fn validate_counts(&self) -> Result<(), ConfigError> {
        // TOML integers are signed 64-bit: `config.toml` must hold them.
        int_range(
            "seed",
            self.seed,
            0,
            I64_MAX,
            "TOML integers are signed 64-bit",
        )?;
        int_range(
            "avalanches",
            self.avalanches,
            1,
            I64_MAX,
            "at least one avalanche is needed, and TOML integers are signed 64-bit",
        )?;
        int_range(
            "replicas",
            self.replicas.into(),
            1,
            MAX_REPLICAS,
            "at least one replica is needed",
        )?;
        if self.replicas as u64 > self.avalanches {
            return Err(invalid(
                "replicas",
                self.replicas,
                format!("more replicas than avalanches ({})", self.avalanches),
            ));
        }
        Ok(())
    }

    /// `[silo]`: the geometry, the grains, the reinjection.
    fn validate_silo(&self, warnings: &mut Warnings) -> Result<(), ConfigError> {
        let s = &self.silo;
        range(
            "silo.width",
            s.width,
            2.0,
            MAX_WIDTH,
            "grains cannot fit in a silo narrower than 2 diameters; wider ones do not fit in memory",
        )?;
        let rim_centres = match s.outlet_convention {
            OutletConvention::Gap => 1.0,
            OutletConvention::Centres => 0.0,
        };
        if !s.outlet.is_finite() || s.outlet + rim_centres <= 2.0 {
            return Err(invalid(
                "silo.outlet",
                show_number(s.outlet),
                match s.outlet_convention {
                    OutletConvention::Gap => "the outlet must be wider than one grain diameter (D > 1)",
                    OutletConvention::Centres => "with outlet_convention = \"centres\" the free span D - 1 must be wider than one grain diameter (D > 2)",
                },
            ));
        }
        if s.outlet + 1.0 + rim_centres > s.width {
            return Err(invalid(
                "silo.outlet",
                show_number(s.outlet),
                format!(
                    "too wide for a silo of width {}: the outlet and its two rim grains need D + 2 <= W",
                    s.width
                ),
            ));
        }
        if s.outlet > 0.5 * s.width {
            return Err(invalid(
                "silo.outlet",
                show_number(s.outlet),
                format!(
                    "spans more than half the silo (W = {}): an arch across it is so rare that the run would flow until protocol.avalanche_max_tau = {:.3e} tau without a clog; widen the silo (silo.width) or narrow the outlet",
                    s.width,
                    self.avalanche_max_tau()
                ),
            ));
        }
        if s.outlet > CLOG_RARE_OUTLET {
            warnings.push(format!(
                "silo.outlet = {} is above {CLOG_RARE_OUTLET}: clogs become exponentially rare with D, an avalanche may flow until protocol.avalanche_max_tau = {:.3e} tau and stop the run",
                s.outlet,
                self.avalanche_max_tau()
            ));
        }
        int_range(
            "silo.grains",
            s.grains.into(),
            1,
            MAX_GRAINS,
            "at least one grain is needed",
        )?;
        range(
            "silo.base_spacing",
            s.base_spacing,
            MIN_BASE_SPACING,
            MAX_BASE_SPACING,
            "base grains' surfaces more than 0.5 diameter apart let grains sink into or through the base; closer than 0.01 d they only slow the run",
        )?;
        if !(s.fill_packing > 0.0 && s.fill_packing <= 0.5) {
            return Err(invalid(
                "silo.fill_packing",
                show_number(s.fill_packing),
                "grains cannot fit: a random non-overlapping start needs an area fraction in (0, 0.5]",
            ));
        }
        if s.fill_packing < MIN_FILL_PACKING {
            return Err(invalid(
                "silo.fill_packing",
                show_number(s.fill_packing),
                format!("must be at least {MIN_FILL_PACKING}: a sparser start only makes the grains fall for longer"),
            ));
        }
        range(
            "silo.reinjection_gap",
            s.reinjection_gap,
            0.0,
            MAX_REINJECTION_GAP,
            "a relocated grain must land on the pile: it starts this far above the surface",
        )?;
        range(
            "silo.reinjection_height",
            s.reinjection_height,
            0.0,
            MAX_REINJECTION_HEIGHT,
            "release height above the settled pile's top for reinjection = \"top\"",
        )?;
        range(
            "silo.wall_friction",
            s.wall_friction,
            0.0,
            MAX_FRICTION,
            "friction coefficient of the side walls",
        )?;
        if !(s.relocate_below.is_finite()
            && s.relocate_below < -0.5
            && s.relocate_below >= -MAX_RELOCATE_DEPTH)
        {
            return Err(invalid(
                "silo.relocate_below",
                show_number(s.relocate_below),
                format!("must be below -0.5, so that relocated grains have cleared the base, and at least -{MAX_RELOCATE_DEPTH}, so that passed grains get there"),
            ));
        }
        Ok(())
    }

    /// `[contact]`: the contact law.
    fn validate_contact(&self, _warnings: &mut Warnings) -> Result<(), ConfigError> {
        let c = &self.contact;
        range(
            "contact.kn",
            c.kn,
            1.0,
            MAX_STIFFNESS,
            "normal stiffness (m g / d)",
        )?;
        positive_range(
            "contact.kt",
            c.kt,
            MAX_STIFFNESS,
            "tangential stiffness (m g / d)",
        )?;
        range(
            "contact.gamma_n",
            c.gamma_n,
            0.0,
            MAX_DAMPING,
            "normal damping (m sqrt(g/d))",
        )?;
        range(
            "contact.gamma_t",
            c.gamma_t,
            0.0,
            MAX_DAMPING,
            "tangential damping (m sqrt(g/d))",
        )?;
        range(
            "contact.mu",
            c.mu,
            0.0,
            MAX_FRICTION,
            "friction coefficient",
        )?;
        if c.gamma_n == 0.0 {
            return Err(invalid(
                "contact.gamma_n",
                0,
                "no normal damping: collisions are perfectly elastic, the fill never comes to rest and no clog is ever detected",
            ));
        }
        Ok(())
    }

    /// `[protocol]`: gravity, the clog criterion, the limits.
    fn validate_protocol(&self, warnings: &mut Warnings) -> Result<(), ConfigError> {
        let p = &self.protocol;
        range(
            "protocol.gravity",
            p.gravity,
            MIN_GRAVITY,
            MAX_GRAVITY,
            "gravity in units of g",
        )?;
        positive_range(
            "protocol.rest_energy_per_grain",
            p.rest_energy_per_grain,
            1.0,
            "E_rest per grain (m g d): above one, every silo counts as at rest",
        )?;
        int_range(
            "protocol.clog_window",
            p.clog_window,
            1,
            MAX_WINDOW_STEPS,
            "steps at rest that make a clog",
        )?;
        if let Some(t) = p.clog_window_time {
            positive_range(
                "protocol.clog_window_time",
                t,
                MAX_WINDOW_TIME,
                "the settle and clog window in units of sqrt(d / (Gamma g))",
            )?;
            if p.clog_window != DEFAULT_WINDOW {
                return Err(invalid(
                    "protocol.clog_window_time",
                    show_number(t),
                    format!(
                        "and protocol.clog_window = {} both set the window: give one of the two",
                        p.clog_window
                    ),
                ));
            }
        }
        if p.energy_every == 0 || p.energy_every > 1000 {
            return Err(invalid(
                "protocol.energy_every",
                p.energy_every,
                "must be between 1 and 1000 steps (a sample every 0.1 tau at dt = 1e-4)",
            ));
        }
        if let Some(t) = p.settle_max_tau {
            positive_range(
                "protocol.settle_max_tau",
                t,
                MAX_WAIT_TAU,
                "simulated time allowed for the fill to settle (tau)",
            )?;
        }
        if let Some(t) = p.avalanche_max_tau {
            positive_range(
                "protocol.avalanche_max_tau",
                t,
                MAX_WAIT_TAU,
                "simulated time one avalanche may flow before the run gives up on a clog (tau)",
            )?;
        }
        int_range(
            "protocol.max_zero_run",
            p.max_zero_run.into(),
            1,
            u32::MAX.into(),
            "avalanches of size 0 in a row",
        )?;
        if p.rest_energy_per_grain < 1e-12 {
            warnings.push(format!(
                "protocol.rest_energy_per_grain = {:e} is below 1e-12: the pile's creep may never fall that low, and the run stops at the settling or avalanche limit",
                p.rest_energy_per_grain
            ));
        }
        Ok(())
    }

    /// `[numerics]`, and the time step against the contact time.
    fn validate_numerics(&self, warnings: &mut Warnings) -> Result<(), ConfigError> {
        let (c, p) = (&self.contact, &self.protocol);
        finite_pos("numerics.skin", self.numerics.skin)?;
        if self.numerics.skin > 1.0 {
            return Err(invalid(
                "numerics.skin",
                show_number(self.numerics.skin),
                "a skin above one diameter only slows the run",
            ));
        }
        let scale = self.numerics.dt_scale;
        finite_pos("numerics.dt_scale", scale)?;
        if scale > 1.0 {
            return Err(invalid(
                "numerics.dt_scale",
                show_number(scale),
                "must be at most 1: it shortens the scheduled step (set numerics.dt for any other step)",
            ));
        }
        if self.numerics.schedule == Schedule::Contact && self.numerics.steps_per_contact.is_none()
        {
            return Err(invalid(
                "numerics.schedule",
                "\"contact\"",
                "needs numerics.steps_per_contact, the N of the step t_c / N it takes where the schedule is finer",
            ));
        }
        if let Some(n) = self.numerics.steps_per_contact {
            range(
                "numerics.steps_per_contact",
                n,
                9.0,
                MAX_STEPS_PER_CONTACT,
                "steps of the contact's time: fewer than 9 is an unstable step",
            )?;
            if scale != 1.0 {
                return Err(invalid(
                    "numerics.steps_per_contact",
                    show_number(n),
                    "and numerics.dt_scale both set the step: give one of the two",
                ));
            }
        }
        // A resolved configuration holds the step beside the key that made
        // it, in agreement; a user who gives both must give the same step.
        let unset = self.unset_dt();
        if let Some(dt) = self.numerics.dt.filter(|&dt| dt != unset) {
            let made_by = if self.numerics.steps_per_contact.is_some() {
                Some("numerics.steps_per_contact")
            } else if scale != 1.0 {
                Some("numerics.dt_scale")
            } else {
                None
            };
            if let Some(key) = made_by {
                return Err(invalid(
                    key,
                    show_number(self.numerics.steps_per_contact.unwrap_or(scale)),
                    format!(
                        "gives the step {unset:e}, but numerics.dt is set to another ({dt:e}): give one of the two"
                    ),
                ));
            }
        }
        let dt = self.dt();
        finite_pos("numerics.dt", dt)?;
        if dt < MIN_DT {
            return Err(invalid(
                "numerics.dt",
                show_number(dt),
                format!("must be at least {MIN_DT:e} tau: smaller steps cannot reach a clog in any reasonable time"),
            ));
        }
        if let Some(t) = p.clog_window_time {
            let steps = (t / (p.gravity.sqrt() * dt)).round();
            if !(1.0..=MAX_WINDOW_STEPS as f64).contains(&steps) {
                return Err(invalid(
                    "protocol.clog_window_time",
                    show_number(t),
                    format!(
                        "is {} steps of dt = {dt:e}: the window must be between 1 and {MAX_WINDOW_STEPS} steps",
                        show_number(steps),
                    ),
                ));
            }
        }
        let law = self.contact_at_gravity();
        let time = law.step_time();
        let (t, sym) = (time.value(), time.symbol());
        let note = scaled_note(c, p.gravity);
        if let StepTime::Relaxation(_) = time {
            warnings.push(format!(
                "the contact is over-damped at Gamma = {} (k_n = {}, gamma_n = {}{note}): grains do not rebound, and without contact.clamp_normal the dashpot holds them together (docs/gravity.md); the step is bounded by t_r = {t:.3e} tau, pi over the fast relaxation rate",
                p.gravity,
                show_number(law.kn),
                show_number(law.gamma_n),
            ));
        }
        if let Some(impact) = self.reinjection_impact() {
            if impact.overlap > FILL_OVERLAP_WARNING {
                warnings.push(format!(
                    "silo.reinjection = \"top\" releases grains about {:.0} d above the pile: at the softness k_n d / (m Gamma g) = {:.0}{note} they would overlap by about {:.3} d where they land, close to or beyond the {MAX_OVERLAP} d at which the state check stops the run (docs/gravity.md#how-deep-the-grains-overlap). A stiffer contact (contact.kn), a lower gravity or a lower silo.reinjection_height keeps them shallower",
                    impact.drop,
                    self.softness(),
                    impact.overlap,
                ));
            }
        }
        let impact = self.fill_impact();
        if impact.overlap > FILL_OVERLAP_WARNING {
            warnings.push(format!(
                "the fill drops its top grains about {:.0} d onto the pile: at the softness k_n d / (m Gamma g) = {:.0}{note} they would overlap by about {:.3} d, close to or beyond the {MAX_OVERLAP} d at which the state check stops the run (docs/gravity.md#how-deep-the-grains-overlap). A stiffer contact (contact.kn), a lower gravity or a denser fill (silo.fill_packing) keeps them shallower",
                impact.drop,
                self.softness(),
                impact.overlap,
            ));
        }
        if dt > t / 9.0 {
            return Err(invalid(
                "numerics.dt",
                dt,
                format!(
                    "unstable time step: above {sym}/9 = {:.3e} ({} {sym} = {t:.3e} tau{note})",
                    t / 9.0,
                    time.describe(),
                ),
            ));
        }
        if dt > t / 50.0 {
            warnings.push(format!(
                "numerics.dt = {dt:.3e} is above {sym}/50 = {:.3e} ({sym} = {t:.3e} tau{note}): collisions are resolved in fewer than 50 steps and the restitution drifts from its analytic value",
                t / 50.0,
            ));
        }
        self.validate_limits(dt)
    }

    /// The settling and avalanche limits must outlast the quiet window that
    /// ends a settling or an avalanche, or no run could open or clog. The
    /// key named is the limit the user set, else the window.
    fn validate_limits(&self, dt: f64) -> Result<(), ConfigError> {
        let p = &self.protocol;
        let window = self.window_steps() as f64 * dt;
        let window_key = if p.clog_window_time.is_some() {
            "protocol.clog_window_time"
        } else {
            "protocol.clog_window"
        };
        for (key, set, limit, what) in [
            (
                "protocol.settle_max_tau",
                p.settle_max_tau,
                self.settle_max_tau(),
                "the settling",
            ),
            (
                "protocol.avalanche_max_tau",
                p.avalanche_max_tau,
                self.avalanche_max_tau(),
                "an avalanche",
            ),
        ] {
            if limit >= window {
                continue;
            }
            let why = format!(
                "{key} = {} tau is shorter than the quiet window of {} steps ({} tau) that ends {what}: no run could get past it",
                show_number(limit),
                self.window_steps(),
                show_number(window)
            );
            return Err(match set {
                Some(v) => invalid(key, show_number(v), why),
                None => invalid(window_key, self.window_steps(), why),
            });
        }
        Ok(())
    }

    /// Refuse a run that cannot fit in this machine's memory (see
    /// [`Config::memory_estimate`]), naming the key that weighs most.
    fn validate_memory(&self) -> Result<(), ConfigError> {
        let need = self.memory_estimate();
        let have = physical_memory();
        if need.total() <= have {
            return Ok(());
        }
        let (key, value) = need.heaviest(self);
        Err(invalid(
            key,
            value,
            format!(
                "the run needs about {} GiB of memory ({} replica(s) of {} grains, {} fixed grains, {} avalanches), more than this machine's {:.1} GiB",
                show_number((need.total() as f64 / GIB * 10.0).round() / 10.0),
                self.replicas,
                self.silo.grains,
                need.fixed_grains,
                self.avalanches,
                have as f64 / GIB
            ),
        ))
    }

    /// How deep the fill's falling grains overlap the pile they land on,
    /// estimated before the run. The fill region is `silo.fill_packing`
    /// dense; the settled pile about [`PILE_PACKING`]: its top grains fall
    /// the difference of the two heights. One grain falling that far onto
    /// another overlaps by [`ContactLaw::impact_overlap`] (`sqrt(drop /
    /// kappa)` d undamped); the column behind it presses deeper, by the
    /// factor [`FILL_IMPACT_FACTOR`] measured with `examples/overlaps.rs`
    /// (docs/gravity.md#how-deep-the-grains-overlap).
    pub fn fill_impact(&self) -> FillImpact {
        let s = &self.silo;
        let pile = f64::from(s.grains) * std::f64::consts::FRAC_PI_4 / (PILE_PACKING * s.width);
        self.impact_after_falling((self.fill_height() - pile).max(0.0))
    }

    /// The estimated deepest overlap of grains landing on the pile after
    /// falling `drop` diameters: one grain's [`ContactLaw::impact_overlap`]
    /// at the speed of the fall, times [`FILL_IMPACT_FACTOR`] for the
    /// column behind it.
    fn impact_after_falling(&self, drop: f64) -> FillImpact {
        let speed = (2.0 * self.protocol.gravity * drop).sqrt();
        let law = self.contact_at_gravity();
        let overlap = FILL_IMPACT_FACTOR * law.impact_overlap(GRAIN_GRAIN_REDUCED_MASS, speed);
        FillImpact { drop, overlap }
    }

    /// How deep grains reinjected from the top (`silo.reinjection =
    /// "top"`) overlap the pile they land on, estimated as for the fill
    /// ([`Config::fill_impact`]) with the release height as the drop: a
    /// grain landing on the pile presses as deep as the fill's top grains,
    /// within the same factor [`FILL_IMPACT_FACTOR`]. `None` for the
    /// default reinjection, which releases grains a gap above the surface.
    pub fn reinjection_impact(&self) -> Option<FillImpact> {
        (self.silo.reinjection == Reinjection::Top)
            .then(|| self.impact_after_falling(self.silo.reinjection_height))
    }

    /// Height of the fill region (diameters): the grains' area at
    /// `silo.fill_packing` across the width their centres may take.
    pub fn fill_height(&self) -> f64 {
        let s = &self.silo;
        f64::from(s.grains) * std::f64::consts::FRAC_PI_4
            / (s.fill_packing * (s.width - 1.0).max(1.0))
    }

    /// The softness `kappa = k_n d / (m Gamma g)` of the contact at this
    /// configuration's gravity (docs/gravity.md).
    pub fn softness(&self) -> f64 {
        self.contact_at_gravity().kn / self.protocol.gravity
    }

    /// A generous estimate of the memory a run of this configuration holds
    /// at once (every replica, its grains, its base, the fill's grid, its
    /// records, and the copies a checkpoint makes). Valid values only.
    pub fn memory_estimate(&self) -> MemoryEstimate {
        let s = &self.silo;
        let replicas = f64::from(self.replicas);
        let grains = f64::from(s.grains);
        let fixed = (s.width + s.outlet) / s.base_spacing + 4.0;
        let fill_height = self.fill_height();
        let fill_cells = (s.width + 1.0) * (fill_height + 2.0);
        let grid = (s.width / 1.2 + 2.0).min(4097.0) * (fill_height / 1.2 + 2.0).min(4097.0);
        let per_avalanche = 3.0 * std::mem::size_of::<silo_results::Avalanche>() as f64 + 400.0;
        let records = self.avalanches as f64 / replicas.max(1.0) + 1.0;
        let bytes = |x: f64| {
            if x.is_finite() && x < u64::MAX as f64 {
                x as u64
            } else {
                u64::MAX
            }
        };
        MemoryEstimate {
            grains: bytes(replicas * grains * BYTES_PER_GRAIN),
            fixed: bytes(replicas * fixed * BYTES_PER_FIXED),
            grids: bytes(replicas * (fill_cells * 24.0 + grid * 8.0)),
            records: bytes(replicas * records * per_avalanche),
            fixed_grains: fixed as u64,
            fill_height,
        }
    }
}

/// See [`Config::fill_impact`] and [`Config::reinjection_impact`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FillImpact {
    /// How far the grains fall onto the pile (diameters).
    pub drop: f64,
    /// The deepest overlap they make, estimated (diameters).
    pub overlap: f64,
}

/// Area fraction of a settled pile of disks (random close packing in 2D).
pub const PILE_PACKING: f64 = 0.82;
/// The fill's deepest overlap over one grain's impact from the same drop:
/// 1.2 to 1.6 measured from `kappa` = 3.4e3 to 1e5, with 150 to 1260
/// grains (docs/gravity.md#how-deep-the-grains-overlap); 1.7 keeps the
/// estimate above every one.
pub const FILL_IMPACT_FACTOR: f64 = 1.7;
/// An estimated fill overlap above this is warned of: 80 % of the
/// state check's limit.
pub const FILL_OVERLAP_WARNING: f64 = 0.8 * MAX_OVERLAP;

/// What [`Config::memory_estimate`] counts, in bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryEstimate {
    pub grains: u64,
    pub fixed: u64,
    pub grids: u64,
    pub records: u64,
    /// Fixed grains of one replica (the base and the plug).
    pub fixed_grains: u64,
    /// Height of the fill region (diameters).
    pub fill_height: f64,
}

impl MemoryEstimate {
    pub fn total(&self) -> u64 {
        self.grains
            .saturating_add(self.fixed)
            .saturating_add(self.grids)
            .saturating_add(self.records)
    }

    /// The key whose term weighs most, with its value.
    fn heaviest(&self, cfg: &Config) -> (&'static str, String) {
        let terms = [
            (self.grains, "silo.grains", cfg.silo.grains.to_string()),
            (
                self.fixed,
                "silo.base_spacing",
                cfg.silo.base_spacing.to_string(),
            ),
            if cfg.silo.width >= self.fill_height {
                (self.grids, "silo.width", cfg.silo.width.to_string())
            } else {
                (
                    self.grids,
                    "silo.fill_packing",
                    cfg.silo.fill_packing.to_string(),
                )
            },
            (self.records, "avalanches", cfg.avalanches.to_string()),
        ];
        let (_, key, value) = terms.into_iter().max_by_key(|t| t.0).expect("four terms");
        (key, value)
    }
}

/// Bytes a mobile grain holds: its state, neighbour pairs, scratch, and the
/// checkpoint's copies.
const BYTES_PER_GRAIN: f64 = 2048.0;
/// Bytes a fixed grain holds (position, cells, anchored pairs).
const BYTES_PER_FIXED: f64 = 128.0;
const GIB: f64 = (1u64 << 30) as f64;

/// Physical memory of this machine (bytes): `MemTotal` of `/proc/meminfo`,
/// or 64 GiB where it cannot be read.
pub fn physical_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find_map(|l| l.strip_prefix("MemTotal:"))
                .and_then(|v| v.trim().strip_suffix("kB"))
                .and_then(|v| v.trim().parse::<u64>().ok())
        })
        .map_or(64 << 30, |kb| kb.saturating_mul(1024))
}

/// The ranges of [`Config::validate`] (docs/physics.md lists them).
pub const I64_MAX: u64 = i64::MAX as u64;
pub const MAX_REPLICAS: u64 = 10_000;
pub const MAX_WIDTH: f64 = 1e5;
pub const MAX_GRAINS: u64 = 100_000_000;
pub const MIN_BASE_SPACING: f64 = 0.01;
pub const MIN_FILL_PACKING: f64 = 0.01;
pub const MAX_BASE_SPACING: f64 = 1.5;
pub const MAX_REINJECTION_GAP: f64 = 100.0;
pub const MAX_REINJECTION_HEIGHT: f64 = 1000.0;
pub const MAX_RELOCATE_DEPTH: f64 = 100.0;
pub const MAX_STIFFNESS: f64 = 1e12;
pub const MAX_DAMPING: f64 = 1e6;
pub const MAX_FRICTION: f64 = 100.0;
pub const MIN_GRAVITY: f64 = 1e-6;
pub const MAX_GRAVITY: f64 = 1e3;
pub const MAX_WINDOW_STEPS: u64 = 100_000_000;
pub const MAX_WAIT_TAU: f64 = 1e9;
pub const MAX_WINDOW_TIME: f64 = 1e6;
pub const MIN_DT: f64 = 1e-7;
pub const MAX_STEPS_PER_CONTACT: f64 = 1e6;
/// Above this outlet width clogs are rare enough to warn.
pub const CLOG_RARE_OUTLET: f64 = 10.0;

/// A number as a reader wants it in a message: `1e300`, not 301 digits.
pub fn show_number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e6).contains(&a) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

fn finite_pos(key: &'static str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(key, show_number(v), "must be a finite number > 0"))
    }
}

/// `lo <= v <= hi`, finite.
fn range(key: &'static str, v: f64, lo: f64, hi: f64, what: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(invalid(
            key,
            show_number(v),
            format!(
                "must be between {} and {} ({what})",
                show_number(lo),
                show_number(hi)
            ),
        ))
    }
}

/// `0 < v <= hi`, finite.
fn positive_range(key: &'static str, v: f64, hi: f64, what: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 && v <= hi {
        Ok(())
    } else {
        Err(invalid(
            key,
            show_number(v),
            format!("must be > 0 and at most {} ({what})", show_number(hi)),
        ))
    }
}

/// `lo <= v <= hi` for an integer key.
fn int_range(key: &'static str, v: u64, lo: u64, hi: u64, what: &str) -> Result<(), ConfigError> {
    if v >= lo && v <= hi {
        Ok(())
    } else {
        Err(invalid(
            key,
            v,
            format!("must be between {lo} and {hi} ({what})"),
        ))
    }
}

/// How `t_c` was scaled, for messages that quote it.
fn scaled_note(c: &ContactLaw, gravity: f64) -> String {
    use crate::engine::contact::Scaling;
    let scales = match c.scaling {
        Scaling::Reference => return String::new(),
        Scaling::Weight => "k ~ Gamma, gamma ~ Gamma^0.5",
        Scaling::WeightStiffness => "k ~ Gamma",
        Scaling::WeightDamping => "gamma ~ Gamma^0.5",
    };
    format!(
        ", contact.scaling = \"{}\" at Gamma = {gravity}: {scales}",
        c.scaling.name()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_contact_schedule_takes_the_coarser_of_the_schedule_and_t_c_over_n() {
        let at = |gravity: f64| {
            let mut c = Config::default();
            c.protocol.gravity = gravity;
            c.numerics.steps_per_contact = Some(20.0);
            c.numerics.schedule = Schedule::Contact;
            c.validate().unwrap();
            (c.dt(), c.step_time().value() / 20.0)
        };
        // The schedule's 1e-3 is coarser than t_c / 20 at Gamma <= 0.002.
        let (dt, tc_n) = at(0.001);
        assert!(dt == 1e-3 && tc_n < 1e-3);
        // Elsewhere t_c / 20, coarser than the schedule's 1e-4 and below.
        for g in [0.01, 1.0, 3.0, 10.0] {
            let (dt, tc_n) = at(g);
            assert_eq!(dt, tc_n);
            assert!(dt > scheduled_dt(g));
        }
        // It is written out, and read back to the same step.
        let mut c = Config::default();
        c.numerics.steps_per_contact = Some(20.0);
        c.numerics.schedule = Schedule::Contact;
        let text = c.resolved().to_toml();
        assert!(text.contains("schedule = \"contact\""), "{text}");
        assert_eq!(Config::from_toml(&text).unwrap().dt(), c.dt());
        // The default is never written.
        assert!(!Config::default().resolved().to_toml().contains("schedule"));
    }

    #[test]
    fn the_contact_schedule_keeps_the_source_windows_in_time() {
        for g in [0.001, 0.01, 1.0, 3.0, 10.0] {
            let mut source = Config::default();
            source.protocol.gravity = g;
            let mut contact = source.clone();
            contact.numerics.steps_per_contact = Some(20.0);
            contact.numerics.schedule = Schedule::Contact;
            let window = |c: &Config| c.window_steps() as f64 * c.dt();
            // The source's 20 000 steps, within one step of the coarser one.
            assert_eq!(source.window_steps(), DEFAULT_WINDOW);
            assert!(
                (window(&contact) - window(&source)).abs() <= 0.5 * contact.dt(),
                "{g}"
            );
            // And the same read back from the config.toml it writes.
            let back = Config::from_toml(&contact.resolved().to_toml()).unwrap();
            assert_eq!(back.window_steps(), contact.window_steps());
        }
        // A window set in time is the same under either schedule.
        let mut c = Config::default();
        c.protocol.clog_window_time = Some(2.0);
        c.numerics.steps_per_contact = Some(20.0);
        let source = c.window_steps();
        c.numerics.schedule = Schedule::Contact;
        assert_eq!(c.window_steps(), source);
    }

    /// At wide outlets the avalanches grow with gravity faster than the
    /// flow speeds up. `1e5 / sqrt(Gamma)` held about 8 mean avalanches at
    /// `D = 5`, `Gamma = 10` (some 7.7e5 grains, at the 24 a tau that the
    /// flow measured at `D = 4.5` gives there), so a few per cent of such
    /// series would have stopped on a genuine avalanche. The limit must not
    /// shrink above `Gamma = 1`.
    #[test]
    fn the_avalanche_limit_does_not_shrink_under_strong_gravity() {
        let limit = |gravity: f64| {
            let mut c = Config::default();
            c.protocol.gravity = gravity;
            c.avalanche_max_tau()
        };
        for g in [1.0, 3.0, 10.0, 1000.0] {
            assert_eq!(limit(g), 1e5, "Gamma = {g}");
        }
        // Below 1 the flow slows as Gamma^0.5: the limit grows with it.
        for g in [0.001, 0.01, 0.1] {
            let grains_passed = limit(g) * g.sqrt();
            assert!((grains_passed / 1e5 - 1.0).abs() < 1e-12, "Gamma = {g}");
        }
        // A limit set in the configuration is kept as it is.
        let mut c = Config::default();
        c.protocol.gravity = 10.0;
        c.protocol.avalanche_max_tau = Some(50.0);
        assert_eq!(c.avalanche_max_tau(), 50.0);
    }

    #[test]
    fn schedule_follows_the_study() {
        assert_eq!(scheduled_dt(0.001), 1e-3);
        assert_eq!(scheduled_dt(1.0), 1e-4);
        assert_eq!(scheduled_dt(3.0), 1e-4 / 3.0);
        assert_eq!(scheduled_dt(10.0), 1e-4 / 6.0);
    }

    /// The keys the parser knows in `section` ("": the top level), read
    /// from its refusal of one it does not know (serde: "unknown field
    /// `x`, expected one of `a`, `b`, ..." or "expected `a` or `b`").
    fn parser_keys(section: &str) -> Vec<String> {
        let header = if section.is_empty() {
            String::new()
        } else {
            format!("[{section}]\n")
        };
        let e = Config::from_toml(&format!("{header}not_a_key = 1\n"))
            .unwrap_err()
            .to_string();
        let expected = e
            .split_once("unknown field `not_a_key`, expected ")
            .and_then(|(_, rest)| rest.split_once(" (at byte"))
            .unwrap_or_else(|| panic!("[{section}]: {e}"))
            .0;
        let mut keys: Vec<String> = expected
            .split('`')
            .skip(1)
            .step_by(2)
            .map(String::from)
            .collect();
        keys.sort();
        keys
    }

    /// `every_key` lists every key of every section the parser reads, so
    /// that a key added to a section without a written default or an entry
    /// in `unwritten_keys` (an unset option, a key skipped at its default)
    /// fails here; and each listed value reads back.
    #[test]
    fn every_key_lists_every_key_the_parser_knows() {
        let every = Config::every_key();
        let top = every.as_table().expect("a table");
        let listed = |t: &toml::Table| {
            let mut keys: Vec<String> = t.keys().cloned().collect();
            keys.sort();
            keys
        };
        assert_eq!(listed(top), parser_keys(""), "the top level");
        let mut sections = 0;
        for (section, value) in top {
            if let Some(t) = value.as_table() {
                assert_eq!(listed(t), parser_keys(section), "[{section}]");
                sections += 1;
            }
        }
        assert_eq!(sections, 4, "{every}");
        let text = toml::to_string(&every).expect("a table serialises");
        Config::from_toml(&text).expect("every listed value reads");
    }

    #[test]
    fn default_round_trips_through_toml() {
        let c = Config::default().resolved();
        assert_eq!(Config::from_toml(&c.to_toml()).unwrap(), c);
        assert!(Config::default().validate().unwrap().is_empty());
    }
}
