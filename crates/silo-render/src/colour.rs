//! Colour map and the mapping from grain speed to colour.
//!
//! The colour map is viridis (perceptually uniform, monotone in lightness,
//! readable in grey and by colour-blind readers), so equal steps of the
//! coloured quantity look like equal steps of colour and "brighter" always
//! means "faster".

use crate::frame::{Frame, Grain, MM_PER_S_PER_D_TAU};
use serde::{Deserialize, Serialize};

/// 8-bit sRGB colour.
pub type Rgb = [u8; 3];

/// Perceptual colour maps available for the speed colouring.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ColourMap {
    /// matplotlib's default map: dark purple (slow) to yellow (fast).
    #[default]
    Viridis,
}

/// Viridis anchors (the colours of R's `viridis(9)` and `viridis(10)`,
/// i.e. viridis sampled at k/8 and k/9), linearly interpolated in sRGB in
/// between; the error against the 256-entry table is a couple of 8-bit levels.
const VIRIDIS: [(f64, Rgb); 17] = [
    (0.0 / 9.0, [0x44, 0x01, 0x54]),
    (1.0 / 9.0, [0x48, 0x28, 0x78]),
    (1.0 / 8.0, [0x47, 0x2d, 0x7b]),
    (2.0 / 9.0, [0x3e, 0x4a, 0x89]),
    (2.0 / 8.0, [0x3b, 0x52, 0x8b]),
    (3.0 / 9.0, [0x31, 0x68, 0x8e]),
    (3.0 / 8.0, [0x2c, 0x72, 0x8e]),
    (4.0 / 9.0, [0x26, 0x82, 0x8e]),
    (4.0 / 8.0, [0x21, 0x90, 0x8c]),
    (5.0 / 9.0, [0x1f, 0x9e, 0x89]),
    (5.0 / 8.0, [0x27, 0xad, 0x81]),
    (6.0 / 9.0, [0x35, 0xb7, 0x79]),
    (6.0 / 8.0, [0x5d, 0xc8, 0x63]),
    (7.0 / 9.0, [0x6d, 0xcd, 0x59]),
    (7.0 / 8.0, [0xaa, 0xdc, 0x32]),
    (8.0 / 9.0, [0xb4, 0xde, 0x2c]),
    (1.0, [0xfd, 0xe7, 0x25]),
];

impl ColourMap {
    /// Colour at `t` in [0, 1] (clamped; NaN gives the start colour).
    pub fn at(self, t: f64) -> Rgb {
        let anchors: &[(f64, Rgb)] = match self {
            ColourMap::Viridis => &VIRIDIS,
        };
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let k = anchors
            .windows(2)
            .position(|w| t <= w[1].0)
            .unwrap_or(anchors.len() - 2);
        let ((t0, c0), (t1, c1)) = (anchors[k], anchors[k + 1]);
        let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
        let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
        [mix(c0[0], c1[0]), mix(c0[1], c1[1]), mix(c0[2], c1[2])]
    }

    /// Colour of the slowest end (a grain at rest on a linear scale).
    pub fn start(self) -> Rgb {
        self.at(0.0)
    }

    /// Colour of the fastest end (top of the range and everything above).
    pub fn end(self) -> Rgb {
        self.at(1.0)
    }

    /// The anchor positions and colours (for SVG gradients and GIF palettes).
    pub fn anchors(self) -> &'static [(f64, Rgb)] {
        match self {
            ColourMap::Viridis => &VIRIDIS,
        }
    }
}

/// Which speed the colour shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum SpeedUnit {
    /// |v| in d/tau (optionally also mm/s on the colour bar).
    Absolute,
    /// |v| / sqrt(Gamma g d): speed relative to the free-fall speed over one
    /// grain diameter under the frame's own gravity. A flow has the same
    /// colours at Gamma = 0.01 and Gamma = 10 (only its time scale
    /// changes), so two silos under different gravity can share one bar.
    #[default]
    Gravity,
}

/// Linear or logarithmic colour axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum SpeedScale {
    /// Colour linear in the speed; a grain at rest has the start colour.
    #[default]
    Linear,
    /// Colour linear in log10(speed): for the residual motion of a clogged
    /// pile (1e-8..1e-4 d/tau). Speeds below the range's minimum (including
    /// zero) get the start colour.
    Log,
}

/// Range of the colour axis, in the units of [`SpeedUnit`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ColourRange {
    /// Linear: [0, a round number >= the largest speed]. Log: whole decades
    /// from the largest speed down to the smallest positive one, at most
    /// six decades. Auto ranges differ from frame to frame, so movies
    /// should use a fixed range.
    Auto,
    /// Fixed [min, max]; speeds outside are clamped to the end colours and
    /// the colour bar shows a triangle at that end. For a log scale `min`
    /// must be > 0.
    Fixed { min: f64, max: f64 },
}

impl Default for ColourRange {
    fn default() -> Self {
        ColourRange::Fixed { min: 0.0, max: 1.0 }
    }
}

/// A resolved colour axis: what a grain's colour means.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourNorm {
    pub map: ColourMap,
    pub unit: SpeedUnit,
    pub scale: SpeedScale,
    pub lo: f64,
    pub hi: f64,
}

/// Largest number of decades an automatic log range spans.
const AUTO_LOG_DECADES: f64 = 6.0;

impl ColourNorm {
    /// Resolve the options for these frames (one shared axis for all panels).
    pub fn new(
        map: ColourMap,
        unit: SpeedUnit,
        scale: SpeedScale,
        range: ColourRange,
        frames: &[Frame],
    ) -> anyhow::Result<Self> {
        let (lo, hi) = match range {
            ColourRange::Fixed { min, max } => {
                anyhow::ensure!(
                    min.is_finite() && max.is_finite() && max > min,
                    "colour range must have finite min < max, got [{min}, {max}]"
                );
                anyhow::ensure!(
                    scale == SpeedScale::Linear || min > 0.0,
                    "a log colour scale needs a range minimum > 0, got {min}"
                );
                (min, max)
            }
            ColourRange::Auto => {
                let values = frames.iter().flat_map(|f| {
                    f.grains
                        .iter()
                        .map(move |g| speed_value(unit, f, g))
                        .filter(|v| v.is_finite())
                });
                match scale {
                    SpeedScale::Linear => {
                        let max = values.fold(0.0, f64::max);
                        (0.0, if max > 0.0 { nice_ceil(max) } else { 1.0 })
                    }
                    SpeedScale::Log => {
                        let (mn, mx) = values
                            .filter(|&v| v > 0.0)
                            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
                        if mx > 0.0 {
                            let hi = mx.log10().ceil();
                            let lo = mn.log10().floor().max(hi - AUTO_LOG_DECADES).min(hi - 1.0);
                            (10f64.powf(lo), 10f64.powf(hi))
                        } else {
                            (1e-6, 1.0)
                        }
                    }
                }
            }
        };
        Ok(ColourNorm {
            map,
            unit,
            scale,
            lo,
            hi,
        })
    }

    /// Position in [0, 1] of a value on the colour axis (clamped).
    pub fn t(&self, value: f64) -> f64 {
        let t = match self.scale {
            SpeedScale::Linear => (value - self.lo) / (self.hi - self.lo),
            SpeedScale::Log => {
                if value <= 0.0 {
                    0.0
                } else {
                    (value / self.lo).log10() / (self.hi / self.lo).log10()
                }
            }
        };
        if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, 1.0)
        }
    }

    /// Colour of a grain of frame `f`.
    pub fn colour(&self, f: &Frame, g: &Grain) -> Rgb {
        self.map.at(self.t(speed_value(self.unit, f, g)))
    }

    /// Label of the colour bar's main axis.
    pub fn label(&self) -> &'static str {
        match self.unit {
            SpeedUnit::Absolute => "speed |v| (d/τ)",
            SpeedUnit::Gravity => "speed |v| / √(Γgd)",
        }
    }

    /// Factor from the axis unit to mm/s (d = 1 mm, g = 9.81 m/s²), when
    /// one exists: always for absolute speeds, and for speeds relative to
    /// sqrt(Gamma g d) only when every frame has the same Gamma.
    pub fn mm_per_s_factor(&self, frames: &[Frame]) -> Option<f64> {
        match self.unit {
            SpeedUnit::Absolute => Some(MM_PER_S_PER_D_TAU),
            SpeedUnit::Gravity => {
                let g0 = frames.first()?.gravity;
                let same = frames.iter().all(|f| f.gravity == g0);
                (same && g0 > 0.0 && g0.is_finite()).then(|| g0.sqrt() * MM_PER_S_PER_D_TAU)
            }
        }
    }

    /// At most `max_n` ticks of the main axis: (position in [0, 1], label).
    pub fn ticks(&self, max_n: usize) -> Vec<(f64, String)> {
        self.ticks_scaled(1.0, max_n)
    }

    /// At most `max_n` ticks of an axis showing the value times `factor`
    /// (e.g. mm/s).
    pub fn ticks_scaled(&self, factor: f64, max_n: usize) -> Vec<(f64, String)> {
        let (lo, hi) = (self.lo * factor, self.hi * factor);
        let max_n = max_n.max(2);
        let values = match self.scale {
            SpeedScale::Linear => linear_ticks(lo, hi, max_n),
            SpeedScale::Log => log_ticks(lo, hi, max_n),
        };
        values
            .into_iter()
            .map(|(v, label)| (self.t(v / factor), label))
            .collect()
    }
}

/// The coloured value of a grain: |v| in d/tau, or |v| / sqrt(Gamma g d)
/// (g = d = 1 in simulation units; a non-positive Gamma falls back to |v|).
pub fn speed_value(unit: SpeedUnit, f: &Frame, g: &Grain) -> f64 {
    match unit {
        SpeedUnit::Absolute => g.speed(),
        SpeedUnit::Gravity if f.gravity > 0.0 => g.speed() / f.gravity.sqrt(),
        SpeedUnit::Gravity => g.speed(),
    }
}

/// Smallest of 1, 1.5, 2, 2.5, 3, 4, 5, 6, 8 x 10^k that is >= x (x > 0).
fn nice_ceil(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    for m in [1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0] {
        if m * p >= x * (1.0 - 1e-12) {
            return m * p;
        }
    }
    10.0 * p
}

/// Round tick step (1, 2, 2.5, 5 x 10^k) for about five intervals over
/// `span`, and at most `max_n` ticks.
fn nice_step(span: f64, max_n: usize) -> f64 {
    let raw = span / 5.0;
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0, 20.0, 25.0, 50.0, 100.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s >= raw * (1.0 - 1e-9) && ((span / s + 1e-9).floor() as usize) < max_n)
        .unwrap_or(span)
}

fn linear_ticks(lo: f64, hi: f64, max_n: usize) -> Vec<(f64, String)> {
    let step = nice_step(hi - lo, max_n);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    // Decimals: enough to show the step (one more for steps like 2.5).
    let mut decimals = (-step.log10().floor()).max(0.0) as usize;
    if ((step / 10f64.powf(step.log10().floor())) - 2.5).abs() < 1e-9 {
        decimals += 1;
    }
    let sci = !(1e-3..1e5).contains(&step);
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            let label = if k == 0 {
                "0".to_string()
            } else if sci {
                format_sci(v)
            } else {
                format!("{v:.decimals$}")
            };
            (v, label)
        })
        .collect()
}

fn log_ticks(lo: f64, hi: f64, max_n: usize) -> Vec<(f64, String)> {
    let (a, b) = (lo.log10(), hi.log10());
    let (k0, k1) = ((a - 1e-9).ceil() as i32, (b + 1e-9).floor() as i32);
    let decades = k1 - k0;
    if decades >= 1 {
        // Whole decades, thinned to at most max_n labels.
        let every = (decades as usize + max_n) / max_n;
        (k0..=k1)
            .filter(|k| ((k - k0) as usize).is_multiple_of(every.max(1)))
            .map(|k| (10f64.powi(k), pow10_label(k)))
            .collect()
    } else {
        // Less than a decade: 1, 2, 5 x 10^k.
        let mut out = Vec::new();
        for k in (a.floor() as i32)..=(b.ceil() as i32) {
            for m in [1.0, 2.0, 5.0] {
                let v = m * 10f64.powi(k);
                if v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9) {
                    out.push((v, format_sci(v)));
                }
            }
        }
        out
    }
}

fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            '9' => '⁹',
            c => c,
        })
        .collect()
}

fn pow10_label(k: i32) -> String {
    match k {
        0 => "1".into(),
        1 => "10".into(),
        _ => format!("10{}", superscript(k)),
    }
}

/// "2.5×10⁻⁴" style label (plain for 0.01 .. 1000).
pub(crate) fn format_sci(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-2..1e4).contains(&a) {
        return format_sig(v, 3);
    }
    let k = a.log10().floor() as i32;
    let m = v / 10f64.powi(k);
    let m_str = format_sig(m, 3);
    if m_str == "1" {
        pow10_label(k)
    } else {
        format!("{m_str}×{}", pow10_label(k))
    }
}

/// `v` with at most `sig` significant digits, trailing zeros removed.
pub(crate) fn format_sig(v: f64, sig: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let k = v.abs().log10().floor() as i64;
    let decimals = (sig as i64 - 1 - k).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_midpoint() {
        assert_eq!(ColourMap::Viridis.start(), [0x44, 0x01, 0x54]);
        assert_eq!(ColourMap::Viridis.end(), [0xfd, 0xe7, 0x25]);
        assert_eq!(ColourMap::Viridis.at(0.5), [0x21, 0x90, 0x8c]);
        assert_eq!(ColourMap::Viridis.at(f64::NAN), ColourMap::Viridis.start());
    }

    #[test]
    fn ticks_are_round() {
        let labels: Vec<String> = linear_ticks(0.0, 1.0, 9).into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let labels: Vec<String> = log_ticks(1e-8, 1e-4, 9).into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["10⁻⁸", "10⁻⁷", "10⁻⁶", "10⁻⁵", "10⁻⁴"]);
        assert_eq!(nice_ceil(0.73), 0.8);
        assert_eq!(nice_ceil(2.2), 2.5);
        assert_eq!(nice_ceil(6.3), 8.0);
        assert_eq!(log_ticks(1e-8, 1.0, 5).len(), 5);
        assert_eq!(linear_ticks(0.0, 1.0, 3).len(), 3);
        assert_eq!(format_sci(2.5e-4), "2.5×10⁻⁴");
        assert_eq!(format_sig(12.3456, 3), "12.3");
    }
}
