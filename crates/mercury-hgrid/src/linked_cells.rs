//! Linked cells: one uniform grid whose cell is the largest cutoff divided by the stencil
//! reach.

use glam::DVec3;

use crate::grid::{Grid, pad};
use crate::par::Executor;
use crate::{BroadPhase, Extent, RobustExtent, SPACING_FRACTION, mean_spacing};

/// Linked-cell search on one uniform grid.
///
/// The cell edge is `(2 r_max + margin) / reach` (padded by a few ulps of the coordinates),
/// so every pair within the cutoff lies in cells at most `reach` apart along each axis.
/// Particles are counting-sorted by cell into flat arrays (CSR: counts, prefix sum, indices)
/// over the bounding box of the particles when it has at most 16 cells per particle, and
/// radix-sorted into a hashed cell table otherwise (memory stays `O(N)` when a few particles
/// are far away). Each cell is searched against a half stencil (`(2 reach + 1)^3 / 2` cells),
/// one contiguous range of the sorted arrays per row of cells. All buffers are kept between
/// calls.
///
/// `reach = 1` is the classic cell = cutoff; `reach = 2` are LAMMPS-style half-cutoff bins
/// (fewer candidates, more cell look-ups). The default (see [`LinkedCells::new`]) is the one
/// the `scaling` benchmark found faster.
#[derive(Debug, Clone)]
pub struct LinkedCells {
    reach: i64,
    grid: Grid,
    members: Vec<u32>,
    exec: Executor,
    robust: RobustExtent,
}

impl Default for LinkedCells {
    fn default() -> Self {
        Self::new()
    }
}

impl LinkedCells {
    /// Linked cells with the default stencil reach (cell = full cutoff, 27-cell stencil).
    pub fn new() -> Self {
        Self::with_reach(1)
    }

    /// Linked cells with cells of `cutoff / reach` and a `(2 reach + 1)^3` stencil
    /// (`reach` is clamped to `1..=4`).
    pub fn with_reach(reach: u32) -> Self {
        Self {
            reach: reach.clamp(1, 4) as i64,
            grid: Grid::default(),
            members: Vec::new(),
            exec: Executor::default(),
            robust: RobustExtent::default(),
        }
    }

    /// Whether the last call used a dense cell index (false: hashed cells).
    pub fn last_was_dense(&self) -> bool {
        self.grid.is_dense()
    }
}

impl BroadPhase for LinkedCells {
    fn name(&self) -> &'static str {
        "linked cells"
    }

    fn find_pairs(&mut self, positions: &[DVec3], radii: &[f64], margin: f64, pairs: &mut Vec<[u32; 2]>) {
        pairs.clear();
        let n = positions.len();
        assert_eq!(radii.len(), n, "one radius per position");
        if n < 2 {
            return;
        }
        let ext = Extent::of(positions, radii);
        let cut = 2.0 * ext.r_max + margin;
        if cut.is_nan() || cut <= 0.0 {
            return;
        }
        let extent = self.robust.get(positions, &ext);
        let cut_pad = pad(cut, ext.scale + cut);
        let h = (cut_pad / self.reach as f64).max(SPACING_FRACTION * mean_spacing(extent, n, cut));
        // A dilute packing may have cells wider than the cutoff / reach: fewer rows suffice.
        let mut reach = 1;
        while (reach as f64) * h < cut_pad {
            reach += 1;
        }
        self.members.clear();
        self.members.extend(0..n as u32);
        self.grid.build(positions, radii, &self.members, h);
        self.exec.begin(n);
        self.exec.plan_self(0, &self.grid, reach);
        self.exec.finish(std::slice::from_ref(&self.grid), n, margin, ext.scale + cut, pairs);
    }
}
