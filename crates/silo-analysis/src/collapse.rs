//! The collapse test of docs/model.md §6.3: how well the points `<s>/<s0>` fall
//! on one curve when plotted against a trial variable `Q* = Gamma^alpha D^beta`
//! (or `E_k^gamma`).

use serde::{Deserialize, Serialize};

/// A scan grid `start, start + step, ..., stop` (inclusive).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

impl Grid {
    pub fn new(start: f64, stop: f64, step: f64) -> Self {
        Grid { start, stop, step }
    }

    /// The grid values, computed as `start + i step` (no accumulated
    /// rounding) and rounded to 1e-9 so that 0.1 + 0.2 prints as 0.3.
    pub fn values(&self) -> Vec<f64> {
        if !self.step.is_finite() || self.step <= 0.0 || self.stop < self.start {
            return vec![self.start];
        }
        let n = ((self.stop - self.start) / self.step + 1e-9).floor() as usize;
        (0..=n)
            .map(|i| ((self.start + i as f64 * self.step) * 1e9).round() / 1e9)
            .collect()
    }
}

/// Score of one trial variable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Mean over filled bins of the mean |y_i - y_j| over pairs in the bin;
    /// `None` ("insufficient") with fewer than the required filled bins.
    pub score: Option<f64>,
    /// Bins holding at least two points.
    pub filled_bins: usize,
}

/// Collapse score of points `(x, y)` given `ln x`.
///
/// The range of `ln x` is cut into `n_bins` equal bins (log-spaced bins in
/// x); bins with fewer than two points are dropped. With fewer than
/// `min_filled` bins left the score is `None`: when an exponent makes the
/// trial variable nearly constant, everything lands in one or two bins, and
/// an average over so few bins would reward it with a trivially small score.
pub fn collapse_score_ln(ln_x: &[f64], y: &[f64], n_bins: usize, min_filled: usize) -> Score {
    assert_eq!(ln_x.len(), y.len());
    let pts: Vec<(f64, f64)> = ln_x
        .iter()
        .zip(y)
        .filter(|(l, y)| l.is_finite() && y.is_finite())
        .map(|(l, y)| (*l, *y))
        .collect();
    let insufficient = Score {
        score: None,
        filled_bins: 0,
    };
    if pts.len() < 2 || n_bins == 0 {
        return insufficient;
    }
    let lo = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let hi = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let mut bins: Vec<Vec<f64>> = vec![Vec::new(); n_bins];
    if hi - lo <= 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        // A constant trial variable: a single bin.
        bins[0] = pts.iter().map(|p| p.1).collect();
    } else {
        for (l, y) in &pts {
            // The small offset puts a point that sits on a bin edge (up to
            // rounding) always in the upper bin, so that rescaling ln x (as
            // an exponent scan does) cannot move it between bins.
            let i = ((l - lo) / (hi - lo) * n_bins as f64 + 1e-9).floor() as usize;
            bins[i.min(n_bins - 1)].push(*y);
        }
    }
    let mut sum = 0.0;
    let mut filled = 0;
    for b in bins.iter().filter(|b| b.len() >= 2) {
        let mut d = 0.0;
        let mut pairs = 0usize;
        for i in 0..b.len() {
            for j in i + 1..b.len() {
                d += (b[i] - b[j]).abs();
                pairs += 1;
            }
        }
        sum += d / pairs as f64;
        filled += 1;
    }
    Score {
        score: (filled >= min_filled.max(1)).then(|| sum / filled as f64),
        filled_bins: filled,
    }
}

/// Collapse score of points `(x, y)`; points with `x <= 0` are ignored.
pub fn collapse_score(x: &[f64], y: &[f64], n_bins: usize, min_filled: usize) -> Score {
    let ln_x: Vec<f64> = x
        .iter()
        .map(|v| if *v > 0.0 { v.ln() } else { f64::NAN })
        .collect();
    collapse_score_ln(&ln_x, y, n_bins, min_filled)
}

/// A one-dimensional scan of an exponent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scan {
    /// Short name, used for the file `collapse_scan_<name>.csv`.
    pub name: String,
    /// What is scanned ("alpha", "beta" or "gamma"), and the trial
    /// variable, e.g. "Γ^0.5 D^β".
    pub parameter: String,
    pub variable: String,
    pub grid: Vec<f64>,
    pub scores: Vec<Score>,
    /// Grid value and score of the lowest score (first one on ties).
    pub best: Option<(f64, f64)>,
    /// Every run of neighbouring grid values `(from, to)` whose score ties
    /// the lowest (within 1e-9 relative), in grid order. The binned score is
    /// a step function of the exponent, so one run is the usual minimum;
    /// two or more say the minimum is not unique and `best` is the first.
    #[serde(default)]
    pub minima: Vec<(f64, f64)>,
    /// The score does not depend on the parameter (within 1e-9 relative).
    pub flat: bool,
    /// The minimum lies strictly inside the scanned range: lower than the
    /// scores at both ends of the range where a score exists.
    pub interior_minimum: bool,
    /// Points used.
    pub points: usize,
}

impl Scan {
    /// The Greek letter of the parameter, for display.
    pub fn symbol(&self) -> &str {
        match self.parameter.as_str() {
            "alpha" => "α",
            "beta" => "β",
            "gamma" => "γ",
            other => other,
        }
    }

    /// The runs of `minima` in words: `0.95 to 1.1; 1.6 to 1.7`, or `1.5`.
    pub fn minima_text(&self) -> String {
        let run = |&(a, b): &(f64, f64)| {
            if a == b {
                format!("{a}")
            } else {
                format!("{a} to {b}")
            }
        };
        self.minima.iter().map(run).collect::<Vec<_>>().join("; ")
    }
}

/// The runs of neighbouring grid values whose score ties `best`.
fn ties(grid: &[f64], scores: &[Score], best: f64) -> Vec<(f64, f64)> {
    let tied = |s: &Score| s.score.is_some_and(|v| v - best <= 1e-9 * best.abs());
    let mut runs: Vec<(f64, f64)> = Vec::new();
    let mut previous_tied = false;
    for (&g, s) in grid.iter().zip(scores) {
        let now = tied(s);
        match runs.last_mut() {
            Some(run) if now && previous_tied => run.1 = g,
            _ if now => runs.push((g, g)),
            _ => {}
        }
        previous_tied = now;
    }
    runs
}

/// How the trial variable's range is binned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Binning {
    pub n_bins: usize,
    pub min_filled: usize,
}

/// Scans `parameter` over `grid`; `ln_x(v, i)` gives `ln` of the trial
/// variable of point `i` at parameter value `v`.
pub fn scan(
    (name, parameter, variable): (&str, &str, &str),
    grid: &[f64],
    y: &[f64],
    ln_x: impl Fn(f64, usize) -> f64,
    binning: Binning,
) -> Scan {
    let scores: Vec<Score> = grid
        .iter()
        .map(|&v| {
            let lx: Vec<f64> = (0..y.len()).map(|i| ln_x(v, i)).collect();
            collapse_score_ln(&lx, y, binning.n_bins, binning.min_filled)
        })
        .collect();
    let finite: Vec<(usize, f64)> = scores
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.score.map(|v| (i, v)))
        .collect();
    let best_i = finite
        .iter()
        .copied()
        .fold(None, |acc: Option<(usize, f64)>, (i, v)| match acc {
            Some((_, bv)) if bv <= v => acc,
            _ => Some((i, v)),
        });
    let (flat, interior) = match (finite.first(), finite.last(), best_i) {
        (Some(&(_, first)), Some(&(_, last)), Some((_, best))) => {
            let max = finite.iter().map(|f| f.1).fold(f64::NEG_INFINITY, f64::max);
            let flat = max - best <= 1e-9 * max.abs();
            (flat, !flat && best < first && best < last)
        }
        _ => (false, false),
    };
    let minima = best_i.map_or_else(Vec::new, |(_, best)| ties(grid, &scores, best));
    Scan {
        name: name.to_string(),
        parameter: parameter.to_string(),
        variable: variable.to_string(),
        grid: grid.to_vec(),
        scores,
        best: best_i.map(|(i, v)| (grid[i], v)),
        minima,
        flat,
        interior_minimum: interior,
        points: y.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scores(v: &[Option<f64>]) -> Vec<Score> {
        v.iter()
            .map(|&score| Score {
                score,
                filled_bins: 8,
            })
            .collect()
    }

    #[test]
    fn a_tied_minimum_is_every_run_of_grid_values_at_the_lowest_score() {
        let grid = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0];
        let s = scores(&[
            Some(0.9),
            Some(0.5),
            Some(0.5),
            Some(0.7),
            None,
            Some(0.5),
            Some(0.6),
        ]);
        assert_eq!(ties(&grid, &s, 0.5), vec![(0.5, 1.0), (2.5, 2.5)]);
        // An insufficient score between two tied values splits the run.
        let s = scores(&[Some(0.5), None, Some(0.5)]);
        assert_eq!(ties(&grid[..3], &s, 0.5), vec![(0.0, 0.0), (1.0, 1.0)]);
    }

    #[test]
    fn a_scan_reports_its_ties_in_words() {
        // Two bins of points that collapse exactly whatever the exponent
        // (the trial variable only rescales them) tie everywhere: flat.
        let y = [1.0, 1.0, 2.0, 2.0, 3.0, 3.0];
        let lx = [0.0, 0.01, 1.0, 1.01, 2.0, 2.01];
        let binning = Binning {
            n_bins: 3,
            min_filled: 3,
        };
        let s = scan(
            ("t", "beta", "x^β"),
            &[0.5, 1.0, 1.5],
            &y,
            |v, i| v * lx[i],
            binning,
        );
        assert!(s.flat);
        assert_eq!(s.minima, vec![(0.5, 1.5)]);
        assert_eq!(s.minima_text(), "0.5 to 1.5");
    }
}
