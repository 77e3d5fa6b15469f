//! Verlet neighbour lists built from a cell grid.
//!
//! The list holds every pair closer than `d + skin` when it was built. It stays
//! valid until some grain has moved more than `skin / 2` from where it was then
//! (two grains approaching each other can then close at most `skin`). Each
//! entry carries the pair's tangential spring elongation, so the contact
//! history lives with the pair, in list order, and no map is looked up in the
//! step. Pairs are sorted by `(i, j)`: a rebuild carries the histories over
//! with one merge of the old and new lists, and the order of the force sums —
//! hence every bit of the trajectory — depends only on the positions.

use super::contact::RADIUS;

/// One candidate pair and its contact history.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[repr(C)]
pub struct Pair {
    /// Mobile grain.
    pub i: u32,
    /// Mobile grain (`j > i`), or fixed grain, by list.
    pub j: u32,
    /// Elongation of the tangential spring (0 when not in contact).
    pub zeta: f64,
}

/// Candidate pairs: mobile–mobile and mobile–fixed, with their histories.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct NeighbourList {
    /// Mobile–mobile pairs, `i < j`, sorted.
    pub pairs: Vec<Pair>,
    /// Mobile–fixed pairs (`j` indexes the fixed grains), sorted.
    pub anchored: Vec<Pair>,
    /// Mobile positions when the list was built.
    pub reference: Vec<[f64; 2]>,
    /// Number of builds so far.
    pub builds: u64,
    /// Bound on how far any grain has moved since the last build.
    pub travel: f64,
}

/// Buffers reused by every rebuild, so a rebuild allocates nothing once warm.
#[derive(Clone, Debug, Default)]
pub struct GridScratch {
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_points: Vec<[f64; 2]>,
    fixed_start: Vec<u32>,
    fixed_items: Vec<u32>,
    fixed_points: Vec<[f64; 2]>,
    cell_of: Vec<u32>,
    fill: Vec<u32>,
    candidates: Vec<u32>,
    new_pairs: Vec<Pair>,
    new_anchored: Vec<Pair>,
}

/// Geometry of the cell grid of one build.
struct Grid {
    x0: f64,
    y0: f64,
    inv: f64,
    nx: usize,
    ny: usize,
}

impl Grid {
    fn cover(points: impl Iterator<Item = [f64; 2]>, cell: f64) -> Grid {
        let (mut xmin, mut ymin, mut xmax, mut ymax) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        // Non-finite positions (a broken integration, caught by the caller's
        // guards) must not size the grid; they fall into edge cells.
        for p in points.filter(|p| p[0].is_finite() && p[1].is_finite()) {
            xmin = xmin.min(p[0]);
            ymin = ymin.min(p[1]);
            xmax = xmax.max(p[0]);
            ymax = ymax.max(p[1]);
        }
        if xmin > xmax {
            (xmin, ymin, xmax, ymax) = (0.0, 0.0, 0.0, 0.0);
        }
        // Capped so that a runaway grain cannot make the grid huge; clamping
        // coordinates into the edge cells keeps every pair within reach in
        // neighbouring cells (the map to cells stays monotone).
        const MAX_CELLS: usize = 1 << 12;
        // (Capped before the cast: a span of 1e300 must not wrap to 0 cells.)
        let cells =
            |span: f64| ((span / cell).floor().min(MAX_CELLS as f64) as usize + 1).min(MAX_CELLS);
        let (nx, ny) = (cells(xmax - xmin), cells(ymax - ymin));
        Grid {
            x0: xmin,
            y0: ymin,
            inv: 1.0 / cell,
            nx,
            ny,
        }
    }

    #[inline]
    fn coords(&self, p: [f64; 2]) -> (usize, usize) {
        let cx = (((p[0] - self.x0) * self.inv) as usize).min(self.nx - 1);
        let cy = (((p[1] - self.y0) * self.inv) as usize).min(self.ny - 1);
        (cx, cy)
    }
}

/// Counting sort of points into cells: `start[c]..start[c+1]` indexes
/// `items` (the points' indices) and `sorted` (their positions, so that a
/// scan of neighbouring cells reads memory in order).
fn bin(
    grid: &Grid,
    points: &[[f64; 2]],
    cell_of: &mut Vec<u32>,
    fill: &mut Vec<u32>,
    start: &mut Vec<u32>,
    items: &mut Vec<u32>,
    sorted: &mut Vec<[f64; 2]>,
) {
    let ncell = grid.nx * grid.ny;
    start.clear();
    start.resize(ncell + 1, 0);
    cell_of.clear();
    for p in points {
        let (cx, cy) = grid.coords(*p);
        let c = cy * grid.nx + cx;
        cell_of.push(c as u32);
        start[c + 1] += 1;
    }
    for c in 0..ncell {
        start[c + 1] += start[c];
    }
    items.clear();
    items.resize(points.len(), 0);
    sorted.clear();
    sorted.resize(points.len(), [0.0; 2]);
    // Stable: within a cell, grains stay in index order.
    fill.clear();
    fill.extend_from_slice(&start[..ncell]);
    for (k, &c) in cell_of.iter().enumerate() {
        let slot = &mut fill[c as usize];
        items[*slot as usize] = k as u32;
        sorted[*slot as usize] = points[k];
        *slot += 1;
    }
}

/// Appends to `out` the indices `items[k]` above `above` (all of them for
/// `None`) whose `sorted[k]` lies within `sqrt(reach2)` of `p`, over `k` in
/// `range`. Branch-free: each candidate is written, and kept by advancing
/// the end only where it counts.
#[inline(always)]
fn within(
    p: [f64; 2],
    items: &[u32],
    sorted: &[[f64; 2]],
    reach2: f64,
    above: Option<u32>,
    out: &mut Vec<u32>,
) {
    let floor = above.map_or(0, |i| i as u64 + 1);
    let mut n = out.len();
    out.resize(n + items.len(), 0);
    for (&j, q) in items.iter().zip(sorted) {
        let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
        let keep = (dx * dx + dy * dy < reach2) & (j as u64 >= floor);
        out[n] = j;
        n += keep as usize;
    }
    out.truncate(n);
}

impl NeighbourList {
    /// Rebuild from the current positions, keeping the history of every pair
    /// present in both the old and the new list.
    pub fn rebuild(
        &mut self,
        mobile: &[[f64; 2]],
        fixed: &[[f64; 2]],
        skin: f64,
        s: &mut GridScratch,
    ) {
        let reach = 2.0 * RADIUS + skin;
        let reach2 = reach * reach;
        let grid = Grid::cover(mobile.iter().chain(fixed.iter()).copied(), reach);
        let GridScratch {
            cell_start,
            cell_items,
            cell_points,
            fixed_start,
            fixed_items,
            fixed_points,
            cell_of,
            fill,
            candidates,
            new_pairs,
            new_anchored,
        } = s;
        bin(
            &grid,
            fixed,
            cell_of,
            fill,
            fixed_start,
            fixed_items,
            fixed_points,
        );
        bin(
            &grid,
            mobile,
            cell_of,
            fill,
            cell_start,
            cell_items,
            cell_points,
        );
        new_pairs.clear();
        new_anchored.clear();

        for (i, &pi) in mobile.iter().enumerate() {
            let (cx, cy) = grid.coords(pi);
            let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(grid.nx - 1));
            let ys = cy.saturating_sub(1)..=(cy + 1).min(grid.ny - 1);
            for (start, items, sorted, out, above) in [
                (
                    &*cell_start,
                    &*cell_items,
                    &*cell_points,
                    &mut *new_pairs,
                    Some(i as u32),
                ),
                (
                    &*fixed_start,
                    &*fixed_items,
                    &*fixed_points,
                    &mut *new_anchored,
                    None,
                ),
            ] {
                candidates.clear();
                // The cells x0..=x1 of a row are one run of the binned order.
                for y in ys.clone() {
                    let run =
                        start[y * grid.nx + x0] as usize..start[y * grid.nx + x1 + 1] as usize;
                    within(
                        pi,
                        &items[run.clone()],
                        &sorted[run],
                        reach2,
                        above,
                        candidates,
                    );
                }
                candidates.sort_unstable();
                out.extend(candidates.iter().map(|&j| Pair {
                    i: i as u32,
                    j,
                    zeta: 0.0,
                }));
            }
        }
        carry_history(&self.pairs, new_pairs);
        carry_history(&self.anchored, new_anchored);
        std::mem::swap(&mut self.pairs, new_pairs);
        std::mem::swap(&mut self.anchored, new_anchored);
        self.reference.clear();
        self.reference.extend_from_slice(mobile);
        self.builds += 1;
        self.travel = 0.0;
    }

    /// Forget every contact history of mobile grain `g` (it was relocated or
    /// removed, docs/model.md §4.8).
    pub fn forget(&mut self, g: usize) {
        let g = g as u32;
        for p in self.pairs.iter_mut().filter(|p| p.i == g || p.j == g) {
            p.zeta = 0.0;
        }
        // In `anchored`, `j` indexes fixed grains: only `i` can be `g`.
        for p in self.anchored.iter_mut().filter(|p| p.i == g) {
            p.zeta = 0.0;
        }
    }
}

/// Copy `zeta` from `old` into the matching entries of `new` (both sorted).
fn carry_history(old: &[Pair], new: &mut [Pair]) {
    let mut k = 0;
    for p in new.iter_mut() {
        while k < old.len() && (old[k].i, old[k].j) < (p.i, p.j) {
            k += 1;
        }
        if k < old.len() && (old[k].i, old[k].j) == (p.i, p.j) {
            p.zeta = old[k].zeta;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(points: &[[f64; 2]], reach: f64) -> Vec<(u32, u32)> {
        let mut v = vec![];
        for i in 0..points.len() {
            for j in i + 1..points.len() {
                let (dx, dy) = (points[i][0] - points[j][0], points[i][1] - points[j][1]);
                if dx * dx + dy * dy < reach * reach {
                    v.push((i as u32, j as u32));
                }
            }
        }
        v
    }

    #[test]
    fn finds_exactly_the_pairs_within_reach_and_keeps_history() {
        // A scattered deterministic cloud.
        let pts: Vec<[f64; 2]> = (0..300)
            .map(|k| {
                let a = k as f64 * 0.618_033_988_75;
                [(a.fract()) * 12.0, ((a * 7.31).fract()) * 9.0 - 1.0]
            })
            .collect();
        let mut list = NeighbourList::default();
        let mut s = GridScratch::default();
        list.rebuild(&pts, &[], 0.3, &mut s);
        let got: Vec<(u32, u32)> = list.pairs.iter().map(|p| (p.i, p.j)).collect();
        assert_eq!(got, brute(&pts, 1.3));
        for (k, p) in list.pairs.iter_mut().enumerate() {
            p.zeta = k as f64 + 1.0;
        }
        let before = list.pairs.clone();
        list.rebuild(&pts, &[], 0.3, &mut s);
        assert_eq!(
            list.pairs, before,
            "a rebuild at the same positions keeps every history"
        );
    }

    #[test]
    fn finds_exactly_the_fixed_grains_within_reach_of_each_mobile_one() {
        // A base row under a scattered cloud, some grains past its ends.
        let mobile: Vec<[f64; 2]> = (0..200)
            .map(|k| {
                let a = k as f64 * 0.618_033_988_75;
                [a.fract() * 14.0 - 1.0, (a * 5.77).fract() * 4.0 - 0.5]
            })
            .collect();
        let fixed: Vec<[f64; 2]> = (0..12).map(|k| [k as f64, -0.4]).collect();
        let mut list = NeighbourList::default();
        list.rebuild(&mobile, &fixed, 0.2, &mut GridScratch::default());
        let mut want = vec![];
        for (i, p) in mobile.iter().enumerate() {
            for (j, q) in fixed.iter().enumerate() {
                let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
                if dx * dx + dy * dy < 1.2 * 1.2 {
                    want.push((i as u32, j as u32));
                }
            }
        }
        let got: Vec<(u32, u32)> = list.anchored.iter().map(|p| (p.i, p.j)).collect();
        assert!(!want.is_empty());
        assert_eq!(got, want);
        let pairs: Vec<(u32, u32)> = list.pairs.iter().map(|p| (p.i, p.j)).collect();
        assert_eq!(pairs, brute(&mobile, 1.2));
    }
}
