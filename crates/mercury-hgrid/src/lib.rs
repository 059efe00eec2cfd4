//! # Brief overview
//!
//! Broad-phase contact detection: given sphere centres and radii, list every pair that may be
//! in contact. The [`BroadPhase`] trait is the interface the engine core calls. Strategies:
//!
//! * [`BruteForce`]: the O(N^2) reference every other strategy is tested against;
//! * [`LinkedCells`]: one uniform grid, cell = largest cutoff, half stencil;
//! * [`HGrid`]: the multilevel hierarchical grid of Ogarko & Luding (2012), levels chosen
//!   from the size distribution by a cost model (see the [`HGrid`] docs);
//! * [`auto`] picks one from the radii.
//!
//! **Contract.** `find_pairs` clears `pairs` and appends exactly the pairs `[i, j]`, `i < j`,
//! with `|x_i - x_j| < r_i + r_j + margin`, evaluated in f64 exactly as [`BruteForce`] does
//! (`distance_squared < (r_i + r_j + margin)^2`), sorted by `(i, j)`. Every strategy therefore
//! returns the identical list (property-tested), whatever the positions: there is no domain;
//! the grids cover the bounding box of the particles, with a hashed cell index instead of a
//! dense one when the box would need more than 16 cells per particle (a few far-away
//! particles), so memory stays `O(N)`. Radii and the margin must be finite and non-negative;
//! positions finite. Periodic images are the caller's business (ghost copies appended to the
//! arrays). The broad phase knows nothing of contact laws, species or walls.
//!
//! **Layout.** Each grid keeps its particles counting-sorted (or radix-sorted) by cell in flat
//! arrays (`[x, y, z, r]` records of 32 bytes plus the original index), a CSR cell index
//! (`cell_start`), and scans a row of cells as one contiguous range. Pairs are emitted
//! branch-free into a reusable buffer and put into `(i, j)` order by a counting sort on `i`.
//! All buffers live in the strategy and are reused between calls: a rebuild allocates nothing
//! once the sizes have settled.

#![deny(missing_docs)]

use glam::DVec3;

mod grid;
mod hgrid;
mod linked_cells;
mod par;
mod sort;

pub use hgrid::{CrossLevel, HGrid, Levels, MAX_LEVELS};
pub use linked_cells::LinkedCells;

/// Below this many particles [`auto`] chooses [`BruteForce`] (measured crossover with
/// linked cells: ~90 particles).
pub const BRUTE_FORCE_BELOW: usize = 80;

/// Above this ratio of largest to smallest radius [`auto`] chooses [`HGrid`] rather than
/// [`LinkedCells`].
pub const HGRID_ABOVE_RATIO: f64 = 2.0;

/// Picks a strategy from the radii: [`BruteForce`] for fewer than [`BRUTE_FORCE_BELOW`]
/// particles, [`LinkedCells`] while `r_max / r_min <= HGRID_ABOVE_RATIO`, [`HGrid`] (levels
/// from its cost model) for wider size distributions. All return identical pair lists, so the
/// choice affects speed only.
pub fn auto(radii: &[f64]) -> Box<dyn BroadPhase> {
    if radii.len() < BRUTE_FORCE_BELOW {
        return Box::new(BruteForce);
    }
    let (lo, hi) = radii.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
    if hi <= HGRID_ABOVE_RATIO * lo { Box::new(LinkedCells::new()) } else { Box::new(HGrid::new()) }
}

/// Cells are at least this fraction of the mean particle spacing of their grid, so that a
/// dilute grid keeps a dense cell index of at most ~`1 / SPACING_FRACTION^3` cells per
/// particle instead of many empty cells.
pub(crate) const SPACING_FRACTION: f64 = 0.6;

/// Mean spacing of `n` particles spread over `extent` along the axes longer than `cut`
/// (0 if none is).
pub(crate) fn mean_spacing(extent: [f64; 3], n: usize, cut: f64) -> f64 {
    let (mut vol, mut dims) = (1.0, 0);
    for e in extent {
        if e > cut {
            vol *= e;
            dims += 1;
        }
    }
    if dims == 0 || n == 0 { 0.0 } else { (vol / n as f64).powf(1.0 / dims as f64) }
}

/// The extent of a packing along each axis, between its 1st and 99th percentile (scaled to
/// the whole population), so that a few far-away particles do not count; cached and
/// recomputed when the number of particles (by 5 %) or the bounding box (by 1.5x) changes,
/// and every 16 calls. It only tunes cell sizes, never correctness.
#[derive(Debug, Clone, Default)]
pub(crate) struct RobustExtent {
    for_n: usize,
    for_box: DVec3,
    extent: [f64; 3],
    scratch: Vec<f64>,
    valid: bool,
    calls: u32,
}

/// The robust extent is recomputed at least every this many calls (the packing may
/// compact or spread inside an unchanged bounding box).
const ROBUST_EXTENT_REFRESH: u32 = 16;

impl RobustExtent {
    /// The robust extent of `positions` (with bounding box `ext`).
    pub fn get(&mut self, positions: &[DVec3], ext: &Extent) -> [f64; 3] {
        let n = positions.len();
        let bbox = ext.hi - ext.lo;
        let close = |x: f64, y: f64| x == y || (x > 0.0 && y > 0.0 && x / y < 1.5 && y / x < 1.5);
        let same_n = self.for_n.abs_diff(n) * 20 <= self.for_n;
        self.calls += 1;
        if self.valid && same_n && self.calls < ROBUST_EXTENT_REFRESH && (0..3).all(|a| close(bbox[a], self.for_box[a]))
        {
            return self.extent;
        }
        self.calls = 0;
        for a in 0..3 {
            self.extent[a] = if n < 200 {
                bbox[a]
            } else {
                self.scratch.clear();
                self.scratch.extend(positions.iter().map(|p| p[a]));
                let lo_k = n / 100;
                let hi_k = n - 1 - n / 100;
                let (_, &mut lo, _) = self.scratch.select_nth_unstable_by(lo_k, f64::total_cmp);
                let (_, &mut hi, _) = self.scratch.select_nth_unstable_by(hi_k, f64::total_cmp);
                ((hi - lo) * n as f64 / (hi_k - lo_k) as f64).min(bbox[a])
            };
        }
        self.for_n = n;
        self.for_box = bbox;
        self.valid = true;
        self.extent
    }
}

/// Bounding box, radius range and coordinate magnitude of a particle set.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Extent {
    pub lo: DVec3,
    pub hi: DVec3,
    pub r_min: f64,
    pub r_max: f64,
    pub r_sum: f64,
    /// Largest coordinate magnitude.
    pub scale: f64,
}

impl Extent {
    pub fn of(positions: &[DVec3], radii: &[f64]) -> Self {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let (mut r_min, mut r_max, mut r_sum) = (f64::INFINITY, 0.0f64, 0.0);
        for &r in radii {
            r_min = r_min.min(r);
            r_max = r_max.max(r);
            r_sum += r;
        }
        let scale = lo.abs().max(hi.abs()).max_element();
        Self { lo, hi, r_min, r_max, r_sum, scale }
    }
}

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
