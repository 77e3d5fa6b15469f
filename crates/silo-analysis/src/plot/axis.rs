//! The axes of a panel: their ranges from the data, and our own ticks and
//! tick labels (plotters' own log axis puts no tick on a range within one
//! decade).

use super::Panel;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

/// Tick labels: plain decimals in a readable range, else `1e-4` style.
pub fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e4).contains(&a) {
        let e = a.log10().floor();
        let m = v / 10f64.powf(e);
        if (m.abs() - 1.0).abs() < 1e-9 {
            return format!("{}1e{}", if v < 0.0 { "-" } else { "" }, e as i64);
        }
        return format!("{m:.3}e{}", e as i64).replace(".000e", "e");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    // Keep at most 4 significant digits so labels stay short.
    let sig = format!(
        "{:.*}",
        (3 - a.log10().floor() as i64).clamp(0, 6) as usize,
        v
    );
    let sig = if sig.contains('.') {
        sig.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        sig
    };
    if sig.len() < s.len() {
        sig
    } else {
        s.to_string()
    }
}

/// Nice linear ticks (1, 2 or 5 times a power of ten apart) within `[lo, hi]`.
pub fn linear_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let raw = (hi - lo) / target.max(1) as f64;
    if !raw.is_finite() || raw <= 0.0 {
        return vec![lo];
    }
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// Ticks of a log axis over `[lo, hi]`: powers of ten over many decades,
/// 1-2-5 over a few, 1..9 over about one, nice linear ticks over less.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi >= lo) {
        // Not a log axis: the loop below would never end on an infinite one.
        return linear_ticks(lo, hi, 5)
            .into_iter()
            .filter(|v| *v > 0.0)
            .collect();
    }
    let decades = (hi / lo).log10();
    let mantissas: &[f64] = if decades > 3.5 {
        &[1.0]
    } else if decades > 1.5 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    };
    let step = if decades > 10.0 {
        (decades / 8.0).ceil() as i32
    } else {
        1
    };
    let mut out = Vec::new();
    let mut k = lo.log10().floor() as i32;
    while 10f64.powi(k) <= hi {
        for m in mantissas {
            let v = m * 10f64.powi(k);
            if v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9) {
                out.push(v);
            }
        }
        k += step;
    }
    if out.len() < 3 {
        out = linear_ticks(lo, hi, 5)
            .into_iter()
            .filter(|v| *v > 0.0)
            .collect();
    }
    out
}

/// An axis with our own ticks: [`log_ticks`] or [`linear_ticks`] (plotters'
/// own log axis puts no tick at all on a range within one decade).
#[derive(Debug, Clone)]
pub struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
    /// Fixed ticks (a categorical axis) instead of computed ones.
    pub ticks: Option<Vec<f64>>,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        limit.0 + (t * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Only bold (labelled) lines; the light-line request gets none.
        if hint.weight().allow_light_points() {
            return Vec::new();
        }
        if let Some(t) = &self.ticks {
            return t.clone();
        }
        if self.log {
            log_ticks(self.lo, self.hi)
        } else {
            linear_ticks(self.lo, self.hi, 7)
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Data range of an axis, padded by 5 % (in log space for log axes).
fn axis_range(vals: &[f64], log: bool) -> (f64, f64) {
    let v: Vec<f64> = vals
        .iter()
        .copied()
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .collect();
    if v.is_empty() {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if log {
        let (mut l, mut h) = (lo.ln(), hi.ln());
        if h - l < 1e-9 {
            l -= std::f64::consts::LN_2;
            h += std::f64::consts::LN_2;
        }
        let pad = 0.05 * (h - l);
        ((l - pad).exp(), (h + pad).exp())
    } else {
        let (mut l, mut h) = (lo, hi);
        if h - l < 1e-12 * h.abs().max(1e-300) {
            let d = 0.5 * h.abs().max(1e-3);
            l -= d;
            h += d;
        }
        let pad = 0.05 * (h - l);
        (l - pad, h + pad)
    }
}

pub fn panel_ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for s in &p.series {
        for pt in s.points.iter().chain(&s.open_points) {
            xs.push(pt.x);
            ys.push(pt.y);
            if let Some(e) = pt.xerr {
                xs.extend([pt.x - e, pt.x + e]);
            }
            if let Some(e) = pt.yerr {
                ys.extend([pt.y - e, pt.y + e]);
            }
        }
        for l in &s.lines {
            for &(x, y) in &l.pts {
                xs.push(x);
                ys.push(y);
            }
        }
    }
    ys.extend(p.hlines.iter().map(|h| h.0));
    xs.extend(p.vlines.iter().map(|v| v.0));
    xs.extend(&p.x_extent);
    ys.extend(&p.y_extent);
    let (mut xr, mut yr) = (axis_range(&xs, p.x_log), axis_range(&ys, p.y_log));
    // Error bars reaching below zero must not drag a log axis down by
    // decades: keep the lower end within two decades of the lowest value.
    for (r, vals, log) in [(&mut xr, &xs, p.x_log), (&mut yr, &ys, p.y_log)] {
        if log {
            let min_val = vals
                .iter()
                .copied()
                .filter(|v| v.is_finite() && *v > 0.0)
                .fold(f64::INFINITY, f64::min);
            if min_val.is_finite() && r.0 < min_val * 1e-2 {
                r.0 = min_val * 1e-2;
            }
        }
    }
    (xr, yr)
}
