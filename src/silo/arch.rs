//! The arch that blocks the outlet (docs/model.md §4.6).
//!
//! The pile's contact network is one connected cluster, so "a chain that
//! spans the outlet" does not single out the arch. The blocking arch is the
//! lowest chain that bounds the empty cavity over the outlet, and a walk that
//! keeps the cavity on its right hand traces it: start at the mobile grain
//! that touches the base left of the gap nearest to it, step from contact to
//! contact always taking the most clockwise turn (the first neighbour
//! anticlockwise from the direction we came from), and stop at the first
//! grain that touches the base right of the gap.

use serde::{Deserialize, Serialize};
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

/// Which three grains of the blocking arch are removed to restart the flow
/// (docs/model.md §4.6, §9). An arch of three or fewer is removed whole.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Removal {
    /// Default: the keystone (the middle of the chain) and its two neighbours.
    #[default]
    Keystone,
    /// The three arch grains nearest the outlet centre (often a tall arch's feet).
    Nearest,
    /// Three consecutive arch grains at a place drawn from the replica's generator.
    Random,
}

/// The grains of `arch` to remove under `rule`; `outlet` is the outlet's
/// centre. Only [`Removal::Random`] draws from `rng`, once per arch longer
/// than three.
pub fn grains_to_remove(
    rule: Removal,
    arch: &[usize],
    pos: &[[f64; 2]],
    outlet: [f64; 2],
    rng: &mut impl rand::Rng,
) -> Vec<usize> {
    if arch.len() <= 3 {
        return arch.to_vec();
    }
    match rule {
        Removal::Keystone => keystone_and_neighbours(arch, pos),
        Removal::Nearest => {
            let d2 = |g: usize| (pos[g][0] - outlet[0]).powi(2) + (pos[g][1] - outlet[1]).powi(2);
            let mut near = arch.to_vec();
            near.sort_by(|&a, &b| d2(a).total_cmp(&d2(b)).then(a.cmp(&b)));
            near.truncate(3);
            near
        }
        Removal::Random => {
            let start = rng.gen_range(0..=arch.len() - 3);
            arch[start..start + 3].to_vec()
        }
    }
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
    fn removal_rules_pick_their_grains() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // A tall arch: feet on the rims near the outlet, keystone high above.
        let pos = vec![
            [7.5, 0.5],
            [7.3, 1.4],
            [8.0, 2.2],
            [9.0, 2.6],
            [10.0, 2.2],
            [10.8, 1.4],
            [10.5, 0.5],
        ];
        let arch: Vec<usize> = (0..7).collect();
        let c = [9.0, 0.0];
        assert_eq!(
            grains_to_remove(Removal::Keystone, &arch, &pos, c, &mut rng),
            vec![2, 3, 4]
        );
        let mut near = grains_to_remove(Removal::Nearest, &arch, &pos, c, &mut rng);
        near.sort();
        assert_eq!(near, vec![0, 1, 6], "the feet and the nearer leg grain");
        let mut starts = std::collections::BTreeSet::new();
        for _ in 0..200 {
            let r = grains_to_remove(Removal::Random, &arch, &pos, c, &mut rng);
            assert!(r.windows(2).all(|w| w[1] == w[0] + 1), "consecutive: {r:?}");
            starts.insert(r[0]);
        }
        assert_eq!(starts.len(), 5, "every place of the chain is drawn");
        // Short arches go whole, whatever the rule, and draw nothing.
        for rule in [Removal::Keystone, Removal::Nearest, Removal::Random] {
            assert_eq!(
                grains_to_remove(rule, &arch[..3], &pos, c, &mut rng),
                vec![0, 1, 2]
            );
        }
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
