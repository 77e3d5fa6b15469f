//! A numeric factor's response: the variants that differ from one another
//! only in the value of one key, set side by side against that value.
//!
//! The screening varies some keys over several values, alone and together
//! with another (`silo.grains` = 315 and 1260 beside the base's 630, each
//! again with `silo.wall_friction = 0.5`, which also exists alone). For a
//! key `K` whose values are all numbers, every variant is placed at its
//! value of `K` (its own, or the base's when it does not set `K`) and
//! grouped by its other settings: the group with none holds the baseline,
//! the group `silo.wall_friction=0.5` the three frictional piles. A group
//! with at least [`MIN_LEVELS`] values of `K` is a curve: how `<s>`, the
//! slope of `ln <s>` against `Gamma^0.5` and the settled pile's pressures
//! change along `K` (for `silo.grains` at one width, along the height of
//! the pile), and whether the other settings change that dependence.

use super::{settings, PointStats, SlopeFit, VariantResult};
use crate::plot::{Figure, Panel, Pt, Series};
use crate::stats::SettledPile;
use crate::study::{fmt_point, same};
use crate::table::{num, Cell, Table};
use serde::{Deserialize, Serialize};

/// A curve needs this many values of its key (two are a difference, which
/// the main comparison already shows).
pub const MIN_LEVELS: usize = 3;

/// One variant on a curve.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LevelPoint {
    /// The value of the curve's key.
    pub value: f64,
    pub variant: String,
    pub series: Vec<PointStats>,
    pub slopes: Vec<SlopeFit>,
}

/// The variants that share every setting but one numeric key.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LevelCurve {
    pub key: String,
    /// The other settings its variants share, `key=value` joined by commas
    /// ("" for none: the curve through the baseline).
    pub with: String,
    /// By value of `key`.
    pub points: Vec<LevelPoint>,
}

impl LevelCurve {
    /// Its legend text.
    pub fn label(&self) -> String {
        if self.with.is_empty() {
            "base".into()
        } else {
            self.with.clone()
        }
    }
}

/// The curves of every numeric key (see the module's doc). `variants` are
/// the compared variants, the baseline (`baseline`) among them, each
/// replicate of the baseline left out (the baseline is their pool);
/// `base_value` gives the base configuration's value of a dotted key, where
/// it is a number.
pub fn level_curves(
    variants: &[VariantResult],
    baseline: &str,
    base_value: &dyn Fn(&str) -> Option<f64>,
) -> Vec<LevelCurve> {
    let set: Vec<(&VariantResult, Vec<(String, String)>)> = variants
        .iter()
        .filter(|v| v.name == baseline || super::replicates::replicate_number(&v.name).is_none())
        // A name is its difference from the sweep's base, whichever variant
        // is the baseline compared with (the base's own sets nothing).
        .map(|v| (v, settings(&v.name)))
        .collect();
    let mut keys: Vec<&str> = set
        .iter()
        .flat_map(|(_, s)| s.iter().map(|(k, _)| k.as_str()))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    // A key is numeric when every value any variant gives it is a number.
    keys.retain(|k| {
        set.iter()
            .flat_map(|(_, s)| s.iter().filter(|(sk, _)| sk == k))
            .all(|(_, v)| v.parse::<f64>().is_ok_and(f64::is_finite))
    });
    let mut curves = Vec::new();
    for key in keys {
        let base = base_value(key);
        let mut groups: Vec<LevelCurve> = Vec::new();
        for (v, s) in &set {
            let value = match s.iter().find(|(k, _)| k == key) {
                Some((_, x)) => x.parse::<f64>().ok(),
                None => base,
            };
            let Some(value) = value else { continue };
            let with: Vec<String> = s
                .iter()
                .filter(|(k, _)| k != key)
                .map(|(k, x)| format!("{k}={x}"))
                .collect();
            let with = with.join(",");
            let point = LevelPoint {
                value,
                variant: v.name.clone(),
                series: v.series.clone(),
                slopes: v.slopes.clone(),
            };
            match groups.iter_mut().find(|g| g.with == with) {
                Some(g) => g.points.push(point),
                None => groups.push(LevelCurve {
                    key: key.to_string(),
                    with,
                    points: vec![point],
                }),
            }
        }
        for mut g in groups {
            g.points.sort_by(|a, b| a.value.total_cmp(&b.value));
            let mut values: Vec<f64> = g.points.iter().map(|p| p.value).collect();
            values.dedup_by(|a, b| same(*a, *b));
            if values.len() >= MIN_LEVELS {
                curves.push(g);
            }
        }
    }
    // The curve through the baseline first within each key.
    curves.sort_by(|a, b| a.key.cmp(&b.key).then(a.with.cmp(&b.with)));
    curves
}

/// What a panel reads of a series: a value and its error.
type Measure = dyn Fn(&PointStats) -> Option<(f64, Option<f64>)>;

/// The walls' share of the settled pile's weight, `1 - bottom / weight`:
/// the fill before the outlet first opens, whose wall friction no flow has
/// mobilised yet (the share at the clogs needs the engine: see
/// `examples/clog_loads.rs`).
fn wall_share(p: &SettledPile) -> Option<f64> {
    match (p.bottom_pressure, p.weight_per_width) {
        (Some(b), Some(w)) if w > 0.0 => Some(1.0 - b / w),
        _ => None,
    }
}

/// `sensitivity_levels.csv`: one row per curve, variant and series.
pub fn levels_table(curves: &[LevelCurve]) -> Table {
    let mut t = Table::new(
        "sensitivity_levels",
        &[
            "key",
            "with",
            "value",
            "variant",
            "outlet",
            "gravity",
            "n",
            "mean_size",
            "mean_size_error",
            "slope",
            "slope_err",
            "outlet_pressure",
            "bottom_pressure",
            "weight_per_width",
            "wall_share",
        ],
    );
    for c in curves {
        for p in &c.points {
            for s in &p.series {
                let slope = p.slopes.iter().find(|f| same(f.outlet, s.outlet));
                t.push(vec![
                    Cell::Text(c.key.clone()),
                    Cell::Text(c.with.clone()),
                    num(Some(p.value)),
                    Cell::Text(p.variant.clone()),
                    num(Some(s.outlet)),
                    num(Some(s.gravity)),
                    Cell::Int(s.n),
                    num(s.mean_size),
                    num(s.mean_size_error),
                    num(slope.map(|f| f.slope)),
                    num(slope.and_then(|f| f.slope_err)),
                    num(s.pile.outlet_pressure),
                    num(s.pile.bottom_pressure),
                    num(s.pile.weight_per_width),
                    num(wall_share(&s.pile)),
                ]);
            }
        }
    }
    t
}

/// One figure per key with curves, `sensitivity_levels_<key>.svg`/`.png`.
pub fn levels_figures(curves: &[LevelCurve]) -> Vec<Figure> {
    let mut keys: Vec<&str> = curves.iter().map(|c| c.key.as_str()).collect();
    keys.dedup();
    keys.into_iter()
        .map(|key| {
            let of_key: Vec<&LevelCurve> = curves.iter().filter(|c| c.key == key).collect();
            key_figure(key, &of_key)
        })
        .collect()
}

/// `<s>`, the slope, the outlet pressure in units of the grains' own weight
/// and the walls' share of the weight against the value of `key`; one line
/// per curve and point.
fn key_figure(key: &str, curves: &[&LevelCurve]) -> Figure {
    let mut panels = [
        Panel::new("(a) <s>", key, "<s>", false, true),
        Panel::new("(b) slope of ln<s> vs Γ^0.5", key, "slope b", false, false),
        Panel::new(
            "(c) pressure on the closed outlet",
            key,
            "outlet pressure / Γ (m Γg / d)",
            false,
            false,
        ),
        Panel::new(
            "(d) the walls' share of the settled fill",
            key,
            "1 − bottom pressure / weight per width",
            false,
            false,
        ),
    ];
    let mut k = 0;
    for c in curves {
        // The (D, Gamma) of the curve's series, in order.
        let mut at: Vec<(f64, f64)> = c
            .points
            .iter()
            .flat_map(|p| p.series.iter().map(|s| (s.outlet, s.gravity)))
            .collect();
        at.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        at.dedup_by(|a, b| same(a.0, b.0) && same(a.1, b.1));
        for &(d, g) in &at {
            let label = format!("{}, {}", c.label(), fmt_point(Some(d), Some(g)));
            let of = |f: &Measure| {
                let mut s = Series::new(label.clone(), k);
                s.connect = true;
                s.points = c
                    .points
                    .iter()
                    .filter_map(|p| {
                        let here = p
                            .series
                            .iter()
                            .find(|s| same(s.outlet, d) && same(s.gravity, g))?;
                        let (y, yerr) = f(here)?;
                        Some(Pt {
                            x: p.value,
                            y,
                            xerr: None,
                            yerr,
                        })
                    })
                    .collect();
                s
            };
            panels[0]
                .series
                .push(of(&|s| Some((s.mean_size?, s.mean_size_error))));
            panels[2]
                .series
                .push(of(&|s| Some((s.pile.outlet_pressure? / s.gravity, None))));
            panels[3]
                .series
                .push(of(&|s| Some((wall_share(&s.pile)?, None))));
            k += 1;
        }
        let outlets: Vec<f64> = {
            let mut o: Vec<f64> = at.iter().map(|a| a.0).collect();
            o.dedup_by(|a, b| same(*a, *b));
            o
        };
        for d in outlets {
            let mut s = Series::new(format!("{}, {}", c.label(), fmt_point(Some(d), None)), k);
            s.connect = true;
            s.points = c
                .points
                .iter()
                .filter_map(|p| {
                    let f = p.slopes.iter().find(|f| same(f.outlet, d))?;
                    Some(Pt {
                        x: p.value,
                        y: f.slope,
                        xerr: None,
                        yerr: f.slope_err,
                    })
                })
                .collect();
            panels[1].series.push(s);
            k += 1;
        }
    }
    for p in &mut panels {
        p.legend_title = "curve, point".into();
        p.empty_note = "no value here".into();
    }
    Figure {
        stem: format!("sensitivity_levels_{key}"),
        title: format!("The response to {key}: variants that differ only in its value"),
        caption: format!(
            "Each line joins variants that share every setting but {key}, at its values (the base's where a variant \
             does not set it); one line per such group and point (\"base\": the group through the baseline, which \
             sets nothing else). (a) <s> ± sem, (b) the slope of ln<s> against \
             Γ^0.5 ± its error, (c) the settled pile's pressure on the closed outlet before opening, in units of a \
             grain's own weight per diameter, (d) the share of the settled fill's weight the side walls carry, before any flow has \
             mobilised their friction (at the clogs, after a flow, it can differ a lot: examples/clog_loads.rs)."
        ),
        panels: panels.into(),
        size: None,
    }
}
