//! The arch that blocks the outlet (MODEL.md §4.6).
//!
//! The pile's contact network is one connected cluster, so "a chain that
//! spans the outlet" does not single out the arch. The blocking arch is the
//! lowest chain that bounds the empty cavity over the outlet, and a walk that
//! keeps the cavity on its right hand traces it: start at the mobile grain
//! that touches the base left of the gap nearest to it, step from contact to
//! contact always taking the most clockwise turn (the first neighbour
//! anticlockwise from the direction we came from), and stop at the first
//! grain that touches the base right of the gap.

use std::f64::consts::TAU;

/// The geometry the arch detection needs, and nothing else.
pub struct ArchInput<'a> {
    /// Centres of the mobile grains.
    pub pos: &'a [[f64; 2]],
    /// Centres of the fixed base grains.
    pub fixed: &'a [[f64; 2]],
    /// Contacts between mobile grains.
    pub contacts: &'a [(usize, usize)],
    /// Contacts of mobile grains with fixed grains `(mobile, fixed)`.
    pub base_contacts: &'a [(usize, usize)],
    /// `x` of the outlet's centre.
    pub outlet_centre: f64,
}

/// Anticlockwise angle from direction `from` to direction `to`, in `(0, 2 pi]`:
/// the way straight back (angle 0) comes last.
fn anticlockwise(from: [f64; 2], to: [f64; 2]) -> f64 {
    let a = to[1].atan2(to[0]) - from[1].atan2(from[0]);
    let a = a.rem_euclid(TAU);
    if a <= 1e-12 {
        TAU
    } else {
        a
    }
}

/// The blocking arch, from the left foot to the right foot, or `None`.
pub fn find_arch(input: &ArchInput) -> Option<Vec<usize>> {
    let n = input.pos.len();
    let mut neighbours: Vec<Vec<usize>> = vec![vec![]; n];
    for &(i, j) in input.contacts {
        neighbours[i].push(j);
        neighbours[j].push(i);
    }
    let mut left = vec![false; n];
    let mut right = vec![false; n];
    for &(g, k) in input.base_contacts {
        if input.fixed[k][0] < input.outlet_centre {
            left[g] = true;
        } else {
            right[g] = true;
        }
    }
    // Candidate feet on the left, nearest the gap first; a rattler (resting on
    // the base with no other contact) is no start.
    let mut starts: Vec<usize> = (0..n)
        .filter(|&g| left[g] && !neighbours[g].is_empty())
        .collect();
    starts.sort_by(|&a, &b| {
        let da = (input.outlet_centre - input.pos[a][0]).abs();
        let db = (input.outlet_centre - input.pos[b][0]).abs();
        da.total_cmp(&db).then(a.cmp(&b))
    });
    starts
        .into_iter()
        .take(4)
        .find_map(|s| walk(input, &neighbours, &right, s))
}

fn walk(
    input: &ArchInput,
    neighbours: &[Vec<usize>],
    right: &[bool],
    start: usize,
) -> Option<Vec<usize>> {
    let pos = input.pos;
    let mut path = vec![start];
    let mut back = [0.0, -1.0]; // as if we had come up from the base
    let mut current = start;
    for _ in 0..4 * pos.len() + 4 {
        let c = pos[current];
        let next = *neighbours[current].iter().min_by(|&&a, &&b| {
            let da = [pos[a][0] - c[0], pos[a][1] - c[1]];
            let db = [pos[b][0] - c[0], pos[b][1] - c[1]];
            anticlockwise(back, da)
                .total_cmp(&anticlockwise(back, db))
                .then(a.cmp(&b))
        })?;
        back = [c[0] - pos[next][0], c[1] - pos[next][1]];
        current = next;
        if current == start {
            return None; // went round a closed loop: no cavity here
        }
        // Cut dead ends and loops: keep a simple chain.
        if let Some(k) = path.iter().position(|&g| g == current) {
            path.truncate(k + 1);
        } else {
            path.push(current);
        }
        if right[current] {
            return Some(path);
        }
    }
    None
}

/// The grains to remove from an arch: the keystone (the middle of the chain;
/// of two middles, the higher) and its two neighbours, or all of a short arch.
pub fn keystone_and_neighbours(arch: &[usize], pos: &[[f64; 2]]) -> Vec<usize> {
    if arch.len() <= 3 {
        return arch.to_vec();
    }
    let mut m = arch.len() / 2;
    if arch.len().is_multiple_of(2) && pos[arch[m - 1]][1] > pos[arch[m]][1] {
        m -= 1;
    }
    arch[m - 1..=m + 1].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_back_comes_last() {
        assert!((anticlockwise([0.0, -1.0], [1.0, 0.0]) - TAU / 4.0).abs() < 1e-12);
        assert!((anticlockwise([0.0, -1.0], [0.0, -1.0]) - TAU).abs() < 1e-12);
        assert!((anticlockwise([0.0, -1.0], [-1.0, 0.0]) - 3.0 * TAU / 4.0).abs() < 1e-12);
    }

    #[test]
    fn keystone_is_the_middle() {
        let pos = vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 1.5], [4.0, 1.0]];
        assert_eq!(
            keystone_and_neighbours(&[0, 1, 2, 3, 4], &pos),
            vec![1, 2, 3]
        );
        assert_eq!(keystone_and_neighbours(&[0, 1, 2], &pos), vec![0, 1, 2]);
        // Even: the higher of the two middles is the keystone.
        assert_eq!(keystone_and_neighbours(&[0, 1, 2, 3], &pos), vec![1, 2, 3]);
    }
}
