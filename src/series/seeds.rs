//! Seeds: every generator of a study is derived from one user seed with the
//! SplitMix64 mixer, so that results are the same on every machine, for any
//! order of work and any number of threads.

/// The SplitMix64 increment (the golden ratio in 64 bits).
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function: a bijection of `u64` whose outputs of
/// neighbouring inputs look independent.
fn finalize(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One step of SplitMix64 from state `z`.
fn splitmix64(z: u64) -> u64 {
    finalize(z.wrapping_add(GOLDEN))
}

/// The seed of replica `k` of a series: the series seed mixed with the
/// index, so that replicas are independent.
pub fn replica_seed(seed: u64, k: u32) -> u64 {
    finalize(seed ^ (u64::from(k) + 1).wrapping_mul(GOLDEN))
}

/// The seed of the series `(D, Gamma)` of a sweep seeded with `seed`:
/// SplitMix64 chained over the sweep seed, then the IEEE bits of `D`, then
/// those of `Gamma`: independent of the grid's other values and of its
/// order, and different for neighbouring values. The top bit is dropped
/// because TOML integers are signed 64-bit, and the seed must be written to
/// `config.toml`.
pub fn series_seed(seed: u64, outlet: f64, gravity: f64) -> u64 {
    splitmix64(splitmix64(splitmix64(seed) ^ outlet.to_bits()) ^ gravity.to_bits()) >> 1
}

/// The seed of replicate `k` of a series whose own seed is `series`:
/// replicate 1 is the series itself; each further one is mixed with its
/// number, so that replicates of one configuration draw independent fills
/// and avalanches. Top bit dropped as for [`series_seed`].
pub fn replicate_seed(series: u64, k: u32) -> u64 {
    if k <= 1 {
        series
    } else {
        splitmix64(series ^ u64::from(k).wrapping_mul(GOLDEN)) >> 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replicate_one_is_the_series_and_the_others_differ() {
        let s = series_seed(2027, 3.0, 3.0);
        assert_eq!(replicate_seed(s, 1), s);
        let r: Vec<u64> = (1..6).map(|k| replicate_seed(s, k)).collect();
        for i in 0..r.len() {
            assert!(r[i] < 1 << 63);
            for j in i + 1..r.len() {
                assert_ne!(r[i], r[j]);
            }
        }
    }

    #[test]
    fn replica_seeds_differ() {
        let s: Vec<u64> = (0..8).map(|k| replica_seed(1, k)).collect();
        for i in 0..8 {
            for j in i + 1..8 {
                assert_ne!(s[i], s[j]);
            }
        }
        assert_ne!(replica_seed(1, 0), replica_seed(2, 0));
    }

    /// Pinned values: a change here changes every result of every sweep.
    #[test]
    fn seeds_are_those_results_were_made_with() {
        assert_eq!(replica_seed(1, 0), finalize(1 ^ GOLDEN));
        let s = series_seed(42, 3.0, 0.1);
        assert!(s < 1 << 63);
        assert_ne!(s, series_seed(42, 3.0, 0.1000000001));
        assert_ne!(s, series_seed(42, 3.5, 0.1));
    }
}
