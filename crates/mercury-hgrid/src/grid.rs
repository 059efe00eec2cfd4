//! One uniform grid of cubic cells over a subset of the particles, in flat arrays.
//!
//! The particles of the grid are sorted by cell key `(z, y, x)` (lexicographic, the
//! linear index `(z * ny + y) * nx + x`), so a *row segment* — cells `x0..=x1` at fixed
//! `(y, z)` — is one contiguous range of the sorted arrays. Two indexings of the cells:
//!
//! * **dense**: `cell_start[k]..cell_start[k + 1]` for every cell of the bounding box of the
//!   grid's particles (a counting sort builds it), used while the box has at most
//!   [`DENSE_CELLS_PER_PARTICLE`] cells per particle;
//! * **hashed**: only occupied cells, in an open-addressing table from key to range (a radix
//!   sort orders the particles), so memory stays `O(n)` however far apart particles are.
//!
//! Cell coordinates are clamped to `[0, dim)` with `dim <= 2^21` per axis. Clamping is
//! monotone and does not increase distances between cell coordinates, so two particles
//! closer than a cell still land in the same or adjacent cells: correctness never depends
//! on the box, only the work does.

use glam::DVec3;

/// A particle in the sorted arrays: centre and radius side by side (32 bytes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Body {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub r: f64,
}

/// Largest number of cells per axis (keys use at most 63 bits).
const MAX_DIM: i64 = 1 << 21;

/// A dense cell index is used while the box has at most this many cells per particle
/// (plus [`DENSE_CELLS_SLACK`]).
pub(crate) const DENSE_CELLS_PER_PARTICLE: u64 = 16;
/// Cells always allowed in a dense index, however few particles.
const DENSE_CELLS_SLACK: u64 = 4096;

/// Rows of a half stencil of reach `s` other than the home row: `s + s (2 s + 1)`, at most
/// 40 for the largest reach (4).
const MAX_ROWS: usize = 40;

/// A small stack list of row ranges (no allocation per call).
struct RowList {
    items: [(usize, usize); MAX_ROWS],
    len: usize,
}

impl RowList {
    fn new() -> Self {
        Self { items: [(0, 0); MAX_ROWS], len: 0 }
    }
    #[inline(always)]
    fn push(&mut self, r: (usize, usize)) {
        self.items[self.len] = r;
        self.len += 1;
    }
    #[inline(always)]
    fn as_slice(&self) -> &[(usize, usize)] {
        &self.items[..self.len]
    }
}

/// Unit roundoff of f64.
const EPS: f64 = f64::EPSILON * 0.5;

/// Pads a length so that rounding in the cell-coordinate map and in the distance test
/// cannot lose a pair: `len * (1 + 1e-12) + 16 eps * scale`, where `scale` bounds the
/// magnitude of the coordinates involved.
///
/// The cell coordinate `fl(fl(x - o) * fl(1 / h))` differs from `(x - o) / h` by at most
/// `3.01 eps |x - o| / h`, so the computed coordinates of two points differ from the exact
/// ones by at most `6.02 eps * scale / h` together; the distance test `fl(d^2) < fl(c)^2`
/// accepts only pairs with exact distance below `c (1 + 4 eps)`. Both are covered by the pad.
pub(crate) fn pad(len: f64, scale: f64) -> f64 {
    len * (1.0 + 1e-12) + 16.0 * EPS * scale
}

/// `floor(u)` as an integer without a libm call (the baseline x86-64 target has no
/// `roundsd`): `as` truncates toward zero and saturates (NaN becomes 0); step down for
/// negative non-integers. Exact for every finite `u` with `|u| < 2^63`.
#[inline(always)]
pub(crate) fn floor_i64(u: f64) -> i64 {
    let t = u as i64;
    if (t as f64) > u { t.saturating_sub(1) } else { t }
}

/// Scans candidates `bodies[k]` (original indices `ids[k]`) against `a` (original index
/// `ida`) and appends the pairs within the cutoff, unordered (`[ida, idb]`: the pair sorter
/// orders them); room must have been reserved.
#[inline(always)]
fn scan(a: &Body, ida: u32, bodies: &[Body], ids: &[u32], lo: usize, hi: usize, margin: f64, out: &mut Emitter) {
    let (bodies, ids) = (&bodies[lo..hi], &ids[lo..hi]);
    let n0 = out.n;
    let buf = &mut out.buf[n0..n0 + bodies.len()];
    let mut k = 0;
    for (b, &idb) in bodies.iter().zip(ids) {
        // `k <= t < len`: the index is in range (the check is cheap and predictable).
        buf[k] = [ida, idb];
        k += within(a, b, margin) as usize;
    }
    out.n = n0 + k;
}

/// Open-addressing map from cell key to the range of the cell in the sorted arrays.
#[derive(Debug, Clone, Default)]
struct CellTable {
    keys: Vec<u64>,
    ranges: Vec<[u32; 2]>,
    shift: u32,
}

const EMPTY: u64 = u64::MAX;

impl CellTable {
    fn clear_for(&mut self, cells: usize) {
        let cap = (2 * cells).next_power_of_two().max(16);
        self.keys.clear();
        self.keys.resize(cap, EMPTY);
        self.ranges.clear();
        self.ranges.resize(cap, [0, 0]);
        self.shift = 64 - cap.trailing_zeros();
    }

    #[inline]
    fn slot(&self, key: u64) -> usize {
        (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> self.shift) as usize
    }

    fn insert(&mut self, key: u64, range: [u32; 2]) {
        let mask = self.keys.len() - 1;
        let mut s = self.slot(key);
        while self.keys[s] != EMPTY {
            s = (s + 1) & mask;
        }
        self.keys[s] = key;
        self.ranges[s] = range;
    }

    #[inline]
    fn get(&self, key: u64) -> Option<[u32; 2]> {
        let mask = self.keys.len() - 1;
        let mut s = self.slot(key);
        loop {
            let k = self.keys[s];
            if k == key {
                return Some(self.ranges[s]);
            }
            if k == EMPTY {
                return None;
            }
            s = (s + 1) & mask;
        }
    }
}

/// One grid level: cell geometry, cell index and the particles sorted by cell.
#[derive(Debug, Clone, Default)]
pub(crate) struct Grid {
    /// Cell edge.
    pub h: f64,
    inv_h: f64,
    origin: DVec3,
    /// Bounding box of the grid's particles (centres).
    pub lo: DVec3,
    /// See `lo`.
    pub hi: DVec3,
    dims: [i64; 3],
    dense: bool,
    /// Dense: start of every cell, `len = cells + 1`.
    cell_start: Vec<u32>,
    table: CellTable,
    /// Particles sorted by (cell key, original index).
    pub bodies: Vec<Body>,
    /// Original index of each sorted particle.
    pub ids: Vec<u32>,
    /// Cell key of each sorted particle.
    keys: Vec<u64>,
    /// Largest radius in the grid.
    pub r_max: f64,
    // Scratch for building.
    tmp_keys: Vec<u64>,
    tmp_ids: Vec<u32>,
    radix_counts: Vec<u32>,
}

/// Reusable buffer of emitted pairs (each pair once, in either order) with branch-free
/// conditional append.
#[derive(Debug, Clone, Default)]
pub(crate) struct Emitter {
    pub buf: Vec<[u32; 2]>,
    pub n: usize,
}

impl Emitter {
    pub fn reset(&mut self) {
        self.n = 0;
    }

    /// Makes room for `k` more pairs.
    #[inline]
    pub fn reserve(&mut self, k: usize) {
        if self.buf.len() < self.n + k {
            let new_len = (self.n + k).max(2 * self.buf.len()).max(1024);
            self.buf.resize(new_len, [0, 0]);
        }
    }

    pub fn pairs(&self) -> &[[u32; 2]] {
        &self.buf[..self.n]
    }
}

/// The exact contact test, written as BruteForce evaluates it (`distance_squared` is
/// `dx*dx + dy*dy + dz*dz` left to right; the cutoff `(r_i + r_j) + margin`), so every
/// strategy accepts exactly the same pairs.
#[inline(always)]
pub(crate) fn within(a: &Body, b: &Body, margin: f64) -> bool {
    let dx = a.x - b.x;
    let dy = a.y - b.y;
    let dz = a.z - b.z;
    let cut = a.r + b.r + margin;
    dx * dx + dy * dy + dz * dz < cut * cut
}

impl Grid {
    /// Number of cells along each axis.
    #[cfg(test)]
    pub fn dims(&self) -> [i64; 3] {
        self.dims
    }

    /// Whether the dense index is in use.
    pub fn is_dense(&self) -> bool {
        self.dense
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    #[inline(always)]
    fn coord_f(&self, x: f64, axis: usize) -> f64 {
        (x - self.origin[axis]) * self.inv_h
    }

    #[inline(always)]
    fn clamp_cell(&self, u: f64, axis: usize) -> i64 {
        floor_i64(u).clamp(0, self.dims[axis] - 1)
    }

    #[inline(always)]
    fn key_of(&self, c: [i64; 3]) -> u64 {
        ((c[2] as u64 * self.dims[1] as u64) + c[1] as u64) * self.dims[0] as u64 + c[0] as u64
    }

    #[inline(always)]
    fn decode(&self, key: u64) -> [i64; 3] {
        let nx = self.dims[0] as u64;
        let ny = self.dims[1] as u64;
        let x = key % nx;
        let yz = key / nx;
        [x as i64, (yz % ny) as i64, (yz / ny) as i64]
    }

    /// Rebuilds the grid over `members` (original indices, increasing) with cell edge `h`
    /// (already padded by the caller).
    pub fn build(&mut self, positions: &[DVec3], radii: &[f64], members: &[u32], h: f64) {
        let n = members.len();
        self.ids.clear();
        self.bodies.clear();
        self.keys.clear();
        self.h = h;
        self.inv_h = 1.0 / h;
        self.r_max = 0.0;
        if n == 0 {
            self.lo = DVec3::ZERO;
            self.hi = DVec3::ZERO;
            self.dims = [1, 1, 1];
            self.dense = true;
            self.cell_start.clear();
            self.cell_start.extend_from_slice(&[0, 0]);
            return;
        }
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut r_max = 0.0f64;
        for &i in members {
            let p = positions[i as usize];
            lo = lo.min(p);
            hi = hi.max(p);
            r_max = r_max.max(radii[i as usize]);
        }
        self.lo = lo;
        self.hi = hi;
        self.r_max = r_max;
        self.origin = lo;
        let mut cells: u64 = 1;
        for a in 0..3 {
            let ext = ((hi[a] - lo[a]) * self.inv_h).floor();
            let d = if ext.is_finite() { (ext as i64).saturating_add(1).clamp(1, MAX_DIM) } else { MAX_DIM };
            self.dims[a] = d;
            cells = cells.saturating_mul(d as u64);
        }
        self.dense = cells <= DENSE_CELLS_PER_PARTICLE * n as u64 + DENSE_CELLS_SLACK;

        self.tmp_keys.clear();
        for &i in members {
            let p = positions[i as usize];
            let c = [
                self.clamp_cell(self.coord_f(p.x, 0), 0),
                self.clamp_cell(self.coord_f(p.y, 1), 1),
                self.clamp_cell(self.coord_f(p.z, 2), 2),
            ];
            let k = self.key_of(c);
            self.tmp_keys.push(k);
        }

        if self.dense {
            self.counting_sort(members, cells as usize);
        } else {
            self.radix_sort(members);
            // Index the occupied cells.
            let mut occupied = 0;
            let mut prev = EMPTY;
            for &k in &self.keys {
                occupied += (k != prev) as usize;
                prev = k;
            }
            self.table.clear_for(occupied);
            let mut a = 0;
            while a < n {
                let k = self.keys[a];
                let mut b = a + 1;
                while b < n && self.keys[b] == k {
                    b += 1;
                }
                self.table.insert(k, [a as u32, b as u32]);
                a = b;
            }
        }
        self.bodies.extend(self.ids.iter().map(|&i| {
            let p = positions[i as usize];
            Body { x: p.x, y: p.y, z: p.z, r: radii[i as usize] }
        }));
    }

    /// Stable counting sort of `members` by `tmp_keys` into `ids`/`keys`, filling `cell_start`.
    fn counting_sort(&mut self, members: &[u32], cells: usize) {
        let n = members.len();
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        for &k in &self.tmp_keys {
            self.cell_start[k as usize] += 1;
        }
        // Inclusive prefix sum: cell_start[k] = end of cell k.
        let mut acc = 0u32;
        for c in self.cell_start[..cells].iter_mut() {
            acc += *c;
            *c = acc;
        }
        self.cell_start[cells] = n as u32;
        self.ids.resize(n, 0);
        self.keys.resize(n, 0);
        // Reverse scatter keeps each cell in increasing index order and leaves
        // cell_start[k] = start of cell k.
        for m in (0..n).rev() {
            let k = self.tmp_keys[m];
            let slot = &mut self.cell_start[k as usize];
            *slot -= 1;
            self.ids[*slot as usize] = members[m];
            self.keys[*slot as usize] = k;
        }
    }

    /// Stable LSD radix sort of `members` by `tmp_keys` into `ids`/`keys`.
    fn radix_sort(&mut self, members: &[u32]) {
        const BITS: u32 = 11;
        const RADIX: usize = 1 << BITS;
        let n = members.len();
        let max_key = self.tmp_keys.iter().copied().max().unwrap_or(0);
        let key_bits = 64 - max_key.leading_zeros();
        let passes = key_bits.div_ceil(BITS).max(1);
        self.keys.clear();
        self.keys.extend_from_slice(&self.tmp_keys);
        self.ids.clear();
        self.ids.extend_from_slice(members);
        self.tmp_ids.resize(n, 0);
        self.radix_counts.resize(RADIX, 0);
        for pass in 0..passes {
            let shift = pass * BITS;
            self.radix_counts.fill(0);
            for &k in &self.keys {
                self.radix_counts[((k >> shift) as usize) & (RADIX - 1)] += 1;
            }
            let mut acc = 0u32;
            for c in self.radix_counts.iter_mut() {
                let t = *c;
                *c = acc;
                acc += t;
            }
            for m in 0..n {
                let k = self.keys[m];
                let d = ((k >> shift) as usize) & (RADIX - 1);
                let slot = self.radix_counts[d] as usize;
                self.radix_counts[d] += 1;
                self.tmp_keys[slot] = k;
                self.tmp_ids[slot] = self.ids[m];
            }
            std::mem::swap(&mut self.keys, &mut self.tmp_keys);
            std::mem::swap(&mut self.ids, &mut self.tmp_ids);
        }
    }

    /// Range of the sorted arrays holding cells `x0..=x1` of row `(y, z)`; all coordinates in
    /// range.
    #[inline(always)]
    fn row_range(&self, x0: i64, x1: i64, y: i64, z: i64) -> (usize, usize) {
        let k0 = self.key_of([x0, y, z]);
        if self.dense {
            let k1 = k0 + (x1 - x0) as u64;
            (self.cell_start[k0 as usize] as usize, self.cell_start[k1 as usize + 1] as usize)
        } else {
            let mut start = usize::MAX;
            let mut end = 0;
            for dx in 0..=(x1 - x0) as u64 {
                if let Some([s, e]) = self.table.get(k0 + dx) {
                    if start == usize::MAX {
                        start = s as usize;
                    }
                    end = e as usize;
                }
            }
            if start == usize::MAX { (0, 0) } else { (start, end) }
        }
    }

    /// Emits every pair within the grid (both particles in it) that passes the contact test,
    /// using a half stencil of `reach` cells (the cell edge must be at least
    /// `pad(2 r_max + margin) / reach`).
    #[cfg(test)]
    pub fn self_pairs(&self, margin: f64, reach: i64, out: &mut Emitter) {
        let units = self.work_units();
        self.self_pairs_part(0, units, margin, reach, out);
    }

    /// Number of work units of the self search: rows of cells (dense) or particles (hashed).
    pub fn work_units(&self) -> usize {
        if self.dense { (self.dims[1] * self.dims[2]) as usize } else { self.len() }
    }

    /// Particles before work unit `u` (monotone in `u`).
    pub fn particles_before(&self, u: usize) -> usize {
        if self.dense { self.cell_start[u * self.dims[0] as usize] as usize } else { u }
    }

    /// The part of [`Grid::self_pairs`] whose home cells lie in work units `u0..u1` (parts
    /// for a partition of `0..work_units()` emit every pair exactly once together).
    pub fn self_pairs_part(&self, u0: usize, u1: usize, margin: f64, reach: i64, out: &mut Emitter) {
        if self.dense {
            self.self_pairs_dense(u0, u1, margin, reach, out);
        } else {
            self.self_pairs_hashed(u0, u1, margin, reach, out);
        }
    }

    /// Row offsets `(dy, dz)` of the half stencil other than the home row.
    fn half_stencil_rows(s: i64) -> impl Iterator<Item = (i64, i64)> {
        (0..=s).flat_map(move |dz| (if dz == 0 { 1 } else { -s }..=s).map(move |dy| (dy, dz)))
    }

    /// Pairs of the particles `a0..a1` (one cell) with the rest of the home row up to
    /// `home_end` and with the ranges `rows`.
    #[inline(always)]
    fn cell_pairs(
        &self,
        a0: usize,
        a1: usize,
        home_end: usize,
        rows: &[(usize, usize)],
        margin: f64,
        out: &mut Emitter,
    ) {
        let total: usize = rows.iter().map(|&(lo, hi)| hi - lo).sum::<usize>() + (home_end - a0);
        for i in a0..a1 {
            let bi = self.bodies[i];
            let idi = self.ids[i];
            out.reserve(total);
            scan(&bi, idi, &self.bodies, &self.ids, i + 1, home_end, margin, out);
            for &(lo, hi) in rows {
                scan(&bi, idi, &self.bodies, &self.ids, lo, hi, margin, out);
            }
        }
    }

    fn self_pairs_dense(&self, r0: usize, r1: usize, margin: f64, s: i64, out: &mut Emitter) {
        let [nx, ny, nz] = self.dims;
        let cs = &self.cell_start;
        let mut bases = RowList::new();
        let mut rows = RowList::new();
        {
            for row in r0..r1 {
                let (y, z) = ((row as i64) % ny, (row as i64) / ny);
                let home = row * nx as usize;
                // Skip empty rows quickly.
                if cs[home] == cs[home + nx as usize] {
                    continue;
                }
                bases.len = 0;
                for (dy, dz) in Self::half_stencil_rows(s) {
                    let (yy, zz) = (y + dy, z + dz);
                    if yy >= 0 && yy < ny && zz < nz {
                        bases.push((((zz * ny + yy) * nx) as usize, 0));
                    }
                }
                for x in 0..nx {
                    let k = home + x as usize;
                    let (a0, a1) = (cs[k] as usize, cs[k + 1] as usize);
                    if a0 == a1 {
                        continue;
                    }
                    let x0 = (x - s).max(0) as usize;
                    let x1 = (x + s).min(nx - 1) as usize;
                    let home_end = cs[home + x1 + 1] as usize;
                    rows.len = 0;
                    for &(b, _) in bases.as_slice() {
                        let (lo, hi) = (cs[b + x0] as usize, cs[b + x1 + 1] as usize);
                        if lo < hi {
                            rows.push((lo, hi));
                        }
                    }
                    self.cell_pairs(a0, a1, home_end, rows.as_slice(), margin, out);
                }
            }
        }
    }

    fn self_pairs_hashed(&self, a0: usize, a1: usize, margin: f64, s: i64, out: &mut Emitter) {
        let n = self.len();
        // Home cells are those starting in a0..a1.
        let mut a = a0;
        while a > 0 && a < n && self.keys[a] == self.keys[a - 1] {
            a += 1;
        }
        let mut rows = RowList::new();
        while a < a1 {
            let key = self.keys[a];
            let [cx, cy, cz] = self.decode(key);
            let mut cell_end = a + 1;
            while cell_end < n && self.keys[cell_end] == key {
                cell_end += 1;
            }
            let x0 = (cx - s).max(0);
            let x1 = (cx + s).min(self.dims[0] - 1);
            rows.len = 0;
            for (dy, dz) in Self::half_stencil_rows(s) {
                let (y, z) = (cy + dy, cz + dz);
                if y >= 0 && y < self.dims[1] && z < self.dims[2] {
                    let (lo, hi) = self.row_range(x0, x1, y, z);
                    if lo < hi {
                        rows.push((lo, hi));
                    }
                }
            }
            // Home row: the home cell after each particle, then cells cx+1..=cx+s.
            let home_end = if cx < x1 { self.row_range(cx + 1, x1, cy, cz).1.max(cell_end) } else { cell_end };
            self.cell_pairs(a, cell_end, home_end, rows.as_slice(), margin, out);
            a = cell_end;
        }
    }

    /// Emits the pairs between the particle `q` (original index `qid`, not in this grid) and
    /// the particles of this grid, scanning every cell within `reach` of its centre
    /// (`reach >= r_q + r_max + margin`, padded). `scale` bounds the coordinates' magnitude
    /// (for the slack on cell boundaries).
    #[inline]
    pub fn query(&self, q: &Body, qid: u32, reach: f64, margin: f64, scale: f64, out: &mut Emitter) {
        let p = [q.x, q.y, q.z];
        let mut c0 = [0i64; 3];
        let mut c1 = [0i64; 3];
        for a in 0..3 {
            if p[a] + reach < self.lo[a] || p[a] - reach > self.hi[a] {
                return;
            }
            c0[a] = self.clamp_cell(self.coord_f(p[a] - reach, a), a);
            c1[a] = self.clamp_cell(self.coord_f(p[a] + reach, a), a);
        }
        // Rows whose (y, z) square is farther than `reach` are skipped (with a slack for the
        // rounding of cell boundaries; the distance test decides in the end).
        let slack = 1e-9 * self.h + 64.0 * EPS * scale;
        // The last cell along an axis also holds anything clamped into it.
        let gap = |a: usize, c: i64| -> f64 {
            let lo = self.origin[a] + c as f64 * self.h;
            let hi = if c == self.dims[a] - 1 { f64::INFINITY } else { lo + self.h };
            ((lo - p[a]).max(p[a] - hi) - slack).max(0.0)
        };
        let r2 = reach * reach;
        for z in c0[2]..=c1[2] {
            let gz = gap(2, z);
            let gz2 = gz * gz;
            for y in c0[1]..=c1[1] {
                let gy = gap(1, y);
                if gy * gy + gz2 > r2 {
                    continue;
                }
                let (lo, hi) = self.row_range(c0[0], c1[0], y, z);
                out.reserve(hi - lo);
                scan(q, qid, &self.bodies, &self.ids, lo, hi, margin, out);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_matches_f64_floor() {
        for u in [0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 2.999, -2.999, 1e15 + 0.5, -1e15 - 0.5, 3e18, -3e18] {
            assert_eq!(floor_i64(u), u.floor() as i64, "{u}");
        }
        assert_eq!(floor_i64(f64::NAN), 0);
        assert_eq!(floor_i64(1e300), i64::MAX);
        assert_eq!(floor_i64(-1e300), i64::MIN);
    }

    #[test]
    fn dense_box_and_hashed_fallback() {
        let pos = vec![DVec3::ZERO, DVec3::new(9.5, 0.5, 3.0), DVec3::new(1.0, 1.0, 1.0)];
        let r = vec![0.5; 3];
        let mut g = Grid::default();
        g.build(&pos, &r, &[0, 1, 2], 2.0);
        assert!(g.is_dense());
        assert_eq!(g.dims(), [5, 1, 2]);
        let far = vec![DVec3::ZERO, DVec3::splat(1e9), DVec3::new(1.0, 1.0, 1.0)];
        g.build(&far, &r, &[0, 1, 2], 2.0);
        assert!(!g.is_dense());
        assert_eq!(g.dims(), [MAX_DIM; 3]);
        let mut out = Emitter::default();
        g.self_pairs(1.0, 1, &mut out);
        assert_eq!(out.pairs(), &[[0, 2]]);
    }
}
