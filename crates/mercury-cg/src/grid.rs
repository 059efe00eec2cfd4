//! The points fields are evaluated at: a regular grid over a box, with some axes averaged.

use glam::DVec3;

use crate::CgError;

/// A regular grid of `n[a]` points along each resolved axis `a`, at the centres of the
/// `n[a]` equal cells between `min[a]` and `max[a]` (MercuryCG's `CGPoints`); along an
/// averaged axis the fields are averaged over `[min[a], max[a]]` (one point, no coordinate
/// column). Points are ordered with x outermost and z innermost (MercuryCG's order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Lower corner.
    pub min: DVec3,
    /// Upper corner.
    pub max: DVec3,
    /// Points per axis (1 along an averaged axis).
    pub n: [usize; 3],
    /// Axes averaged over.
    pub averaged: [bool; 3],
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl Grid {
    /// A grid with `n[a]` points along each axis, an axis with `n[a] == 0` averaged.
    pub fn new(min: DVec3, max: DVec3, n: [usize; 3]) -> Result<Self, CgError> {
        let averaged = [n[0] == 0, n[1] == 0, n[2] == 0];
        let g = Self { min, max, n: [n[0].max(1), n[1].max(1), n[2].max(1)], averaged };
        g.validated()
    }

    /// Checks the corners (finite, `min <= max`, `min < max` along resolved axes).
    pub fn validated(self) -> Result<Self, CgError> {
        for a in 0..3 {
            let (lo, hi) = (self.min[a], self.max[a]);
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(CgError::range(format!("grid {} bounds", AXES[a]), format!("[{lo}, {hi}]"), "finite"));
            }
            if self.averaged[a] {
                if hi < lo {
                    return Err(CgError::range(format!("grid max {}", AXES[a]), hi, "a number >= the minimum"));
                }
                if self.n[a] != 1 {
                    return Err(CgError::range(format!("grid n{}", AXES[a]), self.n[a], "1 along an averaged axis"));
                }
            } else {
                if hi <= lo {
                    return Err(CgError::range(
                        format!("grid max {}", AXES[a]),
                        hi,
                        "a number > the minimum along a resolved axis",
                    ));
                }
                if self.n[a] == 0 {
                    return Err(CgError::range(format!("grid n{}", AXES[a]), 0, "an integer >= 1"));
                }
            }
        }
        Ok(self)
    }

    /// The resolved axes, in order.
    pub fn resolved(&self) -> Vec<usize> {
        (0..3).filter(|&a| !self.averaged[a]).collect()
    }

    /// Number of points (`None` if it overflows).
    pub fn len(&self) -> Option<usize> {
        self.n[0].checked_mul(self.n[1])?.checked_mul(self.n[2])
    }

    /// True when the grid has no points (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.len() == Some(0)
    }

    /// Spacing along axis `a` (the cell size; the averaged extent along an averaged axis).
    pub fn spacing(&self, a: usize) -> f64 {
        (self.max[a] - self.min[a]) / self.n[a] as f64
    }

    /// The length fields are averaged over along an averaged axis `a` (its extent, or 1 for a
    /// flat axis such as z of a 2D scene).
    pub fn averaged_length(&self, a: usize) -> f64 {
        let l = self.max[a] - self.min[a];
        if l > 0.0 { l } else { 1.0 }
    }

    /// Point number `k` (x outermost, z innermost).
    pub fn point(&self, k: usize) -> DVec3 {
        let iz = k % self.n[2];
        let iy = (k / self.n[2]) % self.n[1];
        let ix = k / (self.n[2] * self.n[1]);
        let idx = [ix, iy, iz];
        let mut p = DVec3::ZERO;
        for a in 0..3 {
            p[a] = if self.averaged[a] {
                0.5 * (self.min[a] + self.max[a])
            } else {
                self.min[a] + (idx[a] as f64 + 0.5) * self.spacing(a)
            };
        }
        p
    }

    /// Index of the point `(ix, iy, iz)`.
    #[inline]
    pub fn index(&self, i: [usize; 3]) -> usize {
        (i[0] * self.n[1] + i[1]) * self.n[2] + i[2]
    }

    /// MercuryCG's name of the coordinates (`O`, `Z`, `XZ`, `XYZ`, ...).
    pub fn coordinates_name(&self) -> String {
        let s: String = (0..3).filter(|&a| !self.averaged[a]).map(|a| AXES[a].to_ascii_uppercase()).collect();
        if s.is_empty() { "O".into() } else { s }
    }
}
