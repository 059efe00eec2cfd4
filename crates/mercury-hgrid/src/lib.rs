//! # Brief overview
//!
//! Broad-phase contact detection: given sphere centres and radii, list every pair that may be
//! in contact. The [`BroadPhase`] trait is the interface the engine core calls;
//! [`BruteForce`] is the O(N^2) reference every other strategy is tested against.
//!
//! **Contract.** `find_pairs` appends every pair `(i, j)` with `i < j` and
//! `|x_i - x_j| < r_i + r_j + margin`; it may add pairs that are farther apart (candidates),
//! never miss one, and yields them sorted by `(i, j)` so that every strategy (and every thread
//! count) produces the same list. The broad phase knows nothing of contact laws, species or
//! walls.

#![deny(missing_docs)]

use glam::DVec3;

/// A broad-phase strategy.
pub trait BroadPhase: Send + Sync + std::fmt::Debug {
    /// Short name, for logs.
    fn name(&self) -> &'static str;

    /// Appends to `pairs` (after clearing it) every pair `[i, j]`, `i < j`, that may have
    /// `|x_i - x_j| < r_i + r_j + margin`, sorted by `(i, j)`.
    fn find_pairs(&mut self, positions: &[DVec3], radii: &[f64], margin: f64, pairs: &mut Vec<[u32; 2]>);
}

/// The O(N^2) all-pairs search. Exact: it reports exactly the pairs within the cutoff.
#[derive(Debug, Clone, Copy, Default)]
pub struct BruteForce;

impl BroadPhase for BruteForce {
    fn name(&self) -> &'static str {
        "brute force"
    }

    fn find_pairs(&mut self, positions: &[DVec3], radii: &[f64], margin: f64, pairs: &mut Vec<[u32; 2]>) {
        pairs.clear();
        let n = positions.len();
        for i in 0..n {
            let (xi, ri) = (positions[i], radii[i]);
            for j in i + 1..n {
                let cut = ri + radii[j] + margin;
                if xi.distance_squared(positions[j]) < cut * cut {
                    pairs.push([i as u32, j as u32]);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brute_force_finds_touching_pairs_in_order() {
        let pos = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.9, 0.0, 0.0),
            DVec3::new(10.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let r = vec![1.0; 4];
        let mut pairs = Vec::new();
        BruteForce.find_pairs(&pos, &r, 0.0, &mut pairs);
        assert_eq!(pairs, vec![[0, 1], [0, 3]], "1-3 are 2.15 apart: not touching");
        BruteForce.find_pairs(&pos, &r, 0.0, &mut pairs);
        assert_eq!(pairs.len(), 2, "the list is cleared before it is filled");
    }
}
