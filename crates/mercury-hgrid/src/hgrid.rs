//! The hierarchical grid (see [`HGrid`]).

use glam::DVec3;

use crate::grid::{Grid, pad};
use crate::par::Executor;
use crate::{BroadPhase, Extent, RobustExtent, SPACING_FRACTION, mean_spacing};

/// Which side of a cross-level pair searches for the other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrossLevel {
    /// Every particle searches the finer levels (MercuryDPM's `TOPDOWN`).
    TopDown,
    /// Every particle searches the coarser levels (MercuryDPM's `BOTTOMUP`).
    BottomUp,
    /// Whichever the cost model predicts to be cheaper.
    Auto,
}

/// How the levels are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum Levels {
    /// By the cost model, with at most this many levels (clamped to `1..=MAX_LEVELS`).
    Auto {
        /// Upper bound on the number of levels.
        max_levels: usize,
    },
    /// This many levels (clamped to `1..=MAX_LEVELS`) with split radii geometric between
    /// `r_min` and `r_max`
    /// (MercuryDPM's `EXPONENTIAL` distribution: `rho_l = r_min (r_max / r_min)^((l+1)/K)`).
    Geometric(usize),
    /// Explicit split radii (level `l` holds `rho_{l-1} < r <= rho_l`); `r_max` closes the
    /// last level, splits at or above it are ignored, at most `MAX_LEVELS - 1` are used.
    Splits(Vec<f64>),
}

/// Number of cost terms.
const TERMS: usize = 6;

/// Modelled counts of one build: particles binned, cross-level queries, row look-ups
/// (dense), candidate distance checks, dense cells, hashed cell look-ups.
type Terms = [f64; TERMS];

/// Cost per term of [`Terms`], in ns, at 2e3, 2e4 and 2e5 particles: least-squares fits
/// (3-8 % mean error) to one-thread timings of the `calibrate` example on the project
/// machine (x86-64-v3 build). A distance check costs 1 ns while the particles fit in cache
/// and 5.5 ns when they do not, which is why one level (linked cells) wins up to ~2e4
/// particles even at size ratio 30 and several levels win beyond. Interpolated linearly in
/// `log10 N`, clamped outside.
const COST_TABLE: [(f64, [f64; TERMS]); 3] = [
    (3.3, [31.7, 9.0, 16.2, 1.02, 4.0, 6.0]),
    (4.3, [43.1, 12.7, 13.1, 1.59, 4.0, 9.0]),
    (5.3, [165.0, 57.0, 11.3, 5.47, 1.0, 30.0]),
];

/// The cost per term for `n` particles (see [`COST_TABLE`]).
fn costs_for(n: f64) -> [f64; TERMS] {
    let x = n.max(1.0).log10().clamp(COST_TABLE[0].0, COST_TABLE[2].0);
    let (lo, hi) =
        if x <= COST_TABLE[1].0 { (&COST_TABLE[0], &COST_TABLE[1]) } else { (&COST_TABLE[1], &COST_TABLE[2]) };
    let f = (x - lo.0) / (hi.0 - lo.0);
    std::array::from_fn(|i| lo.1[i] + f * (hi.1[i] - lo.1[i]))
}

const BINS: usize = 64;

/// A configuration with more levels is taken only if the model predicts it at least this
/// much cheaper (relative) than the best with fewer.
const LEVEL_GAIN: f64 = 0.08;

/// Most levels any rule may ask for (more are clamped).
pub const MAX_LEVELS: usize = 32;

/// The multilevel hierarchical grid of Ogarko & Luding (2012) as MercuryDPM implements it,
/// with the levels chosen by a cost model.
///
/// **Levels.** Level `l` holds the particles with `rho_{l-1} < r <= rho_l` (split radii
/// `rho_0 < ... < rho_{K-1} = r_max`): MercuryDPM's rule, a particle goes to the lowest
/// level whose cell exceeds its diameter. The cell of a level is `2 r_max(l) + margin`
/// (padded by a few ulps), `r_max(l)` being the largest radius actually in it, or 0.6 times
/// the mean spacing of the level's particles if that is larger (a sparse level, e.g. the few
/// small particles of a bimodal mix, then keeps a small dense cell index instead of millions
/// of empty cells). Each level is a flat grid like [`LinkedCells`](crate::LinkedCells)'
/// (counting sort into CSR over its own bounding box, or a hashed cell index when far-apart
/// particles would need more than 16 cells per particle).
///
/// **Search.** Within a level: the 13-cell half stencil plus the own cell. Across levels,
/// each pair of particles on different levels is found once, from one side, by a box query:
/// the querying particle scans the rows of cells of the other level that intersect
/// `x +- (r + r_max(other) + margin)`, skipping rows whose `(y, z)` square lies beyond that
/// reach.
/// * [`CrossLevel::TopDown`] (MercuryDPM's default): each particle queries every *finer*
///   level (more, smaller cells; few candidates).
/// * [`CrossLevel::BottomUp`]: each particle queries every *coarser* level (at most 3 cells
///   per axis, but the candidates are the coarse cells' contents).
/// * [`CrossLevel::Auto`] (default): whichever the cost model predicts cheaper.
///
/// **Cost model** (used by [`Levels::Auto`] and [`CrossLevel::Auto`]). In the spirit of
/// MercuryDPM's `HGridOptimiser` (expected cell look-ups weighted against expected distance
/// checks, there with a fixed ratio 0.2), the modelled time of one build is
///
/// ```text
/// T = C_part N + C_query Q + C_row R + C_pair P + C_cell D + C_hash H
/// P = sum_l N_l (P_l(3 h_l) - 1) / 2  +  sum over (q, t) with q querying t, sum_{i in q} P_t(k h_t)
/// R = sum_l N_l rows_half(l)           +  sum over (q, t), sum_{i in q} k_y k_z
/// ```
///
/// with `Q` the number of cross-level queries (one per particle and target level), `D` the
/// cells of the dense indices and `H` the hashed cell look-ups; `N_l` is the number of
/// particles of level `l`, `h_l` its cell, `P_l(w)` the expected number of its particles in
/// a box of sides `w` (`N_l * prod_a min(1, w_a / E_a)`, `E_a` the extent of the packing
/// along axis `a` between its 1st and 99th percentiles, so that a few far-away particles do
/// not dilute it and flat (2D) packings count as 2D), and `k_a = min(cells_a, 1 + 2 R / h_t)`
/// the cells that a query of reach `r_i + r_max(t) + margin` spans. The constants (ns)
/// depend on `N` through the caches and were fitted to one-thread timings of the
/// `calibrate` example (3-8 % mean error): a distance check costs 1.0 ns at 2e3 particles,
/// 1.6 at 2e4 and 5.5 at 2e5, a row look-up 11-16, a query 9-57. Hence one level (linked
/// cells) is chosen up to ~2e4 particles even for size ratios of 30 (uniform in radius),
/// and several levels beyond. The radii enter through a 64-bin logarithmic histogram; for
/// every number of levels up to `max_levels` the split radii (bin edges) start geometric,
/// MercuryDPM's `EXPONENTIAL` spacing, and are refined by coordinate descent; the cheapest
/// configuration wins. The selection is cached and redone only when the number of
/// particles, the radius range, the margin or the extent of the packing changes by more
/// than a few per cent.
#[derive(Debug, Clone)]
pub struct HGrid {
    cross: CrossLevel,
    levels_rule: Levels,
    // Current configuration.
    splits: Vec<f64>,
    method: CrossLevel,
    selected_for: Option<SelectionKey>,
    grids: Vec<Grid>,
    level_of: Vec<u8>,
    members: Vec<u32>,
    level_start: Vec<usize>,
    exec: Executor,
    robust: RobustExtent,
}

/// What the cached level selection depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SelectionKey {
    n: usize,
    r_min: f64,
    r_max: f64,
    r_sum: f64,
    margin: f64,
    extent: DVec3,
}

impl SelectionKey {
    /// The selection only tunes speed (any split radii give the exact pair list), so it is
    /// kept while the inputs stay within a few per cent: a growing or shrinking system does
    /// not pay for a new selection at every call.
    fn still_valid_for(&self, other: &SelectionKey) -> bool {
        let close = |a: f64, b: f64, tol: f64| a == b || (a - b).abs() <= tol * a.abs().max(b.abs());
        close(self.n as f64, other.n as f64, 0.05)
            && close(self.r_min, other.r_min, 0.01)
            && close(self.r_max, other.r_max, 0.01)
            && close(self.r_sum / self.n.max(1) as f64, other.r_sum / other.n.max(1) as f64, 0.01)
            && close(self.margin, other.margin, 0.05)
            && (0..3).all(|a| {
                let (x, y) = (self.extent[a], other.extent[a]);
                (x == y) || (x > 0.0 && y > 0.0 && x / y < 1.5 && y / x < 1.5)
            })
    }
}

impl Default for HGrid {
    fn default() -> Self {
        Self::new()
    }
}

impl HGrid {
    /// An HGrid with levels and cross-level direction chosen by the cost model, at most 6
    /// levels.
    pub fn new() -> Self {
        Self::with_config(Levels::Auto { max_levels: 6 }, CrossLevel::Auto)
    }

    /// An HGrid with the given level rule and cross-level direction.
    pub fn with_config(levels: Levels, cross: CrossLevel) -> Self {
        Self {
            cross,
            levels_rule: levels,
            splits: Vec::new(),
            method: CrossLevel::TopDown,
            selected_for: None,
            grids: Vec::new(),
            level_of: Vec::new(),
            members: Vec::new(),
            level_start: Vec::new(),
            exec: Executor::default(),
            robust: RobustExtent::default(),
        }
    }

    /// Split radii of the last call (`rho_l`: level `l` holds radii in `(rho_{l-1}, rho_l]`).
    pub fn split_radii(&self) -> &[f64] {
        &self.splits
    }

    /// Cross-level direction of the last call (never `Auto`).
    pub fn cross_level(&self) -> CrossLevel {
        self.method
    }

    /// The cost model's terms for the configuration of the last call (particles, queries,
    /// row look-ups, distance checks, dense cells, hashed look-ups), for calibration.
    #[doc(hidden)]
    pub fn model_terms(&mut self, positions: &[DVec3], radii: &[f64], margin: f64) -> [f64; 6] {
        let ext = Extent::of(positions, radii);
        let extent = self.robust.get(positions, &ext);
        let m = Model::new(radii, margin, &ext, extent);
        m.terms(&m.edges_for(&self.splits), self.method)
    }

    /// Cell edge of every non-empty level of the last call, finest first.
    pub fn cell_sizes(&self) -> Vec<f64> {
        self.grids.iter().filter(|g| g.len() > 0).map(|g| g.h).collect()
    }

    fn select(&mut self, positions: &[DVec3], radii: &[f64], margin: f64, ext: &Extent) {
        let key = SelectionKey {
            n: radii.len(),
            r_min: ext.r_min,
            r_max: ext.r_max,
            r_sum: ext.r_sum,
            margin,
            extent: ext.hi - ext.lo,
        };
        if let Some(k) = &self.selected_for
            && k.still_valid_for(&key)
        {
            return;
        }
        let (r_min, r_max) = (ext.r_min, ext.r_max);
        let geometric = |k: usize| -> Vec<f64> {
            if !(r_min > 0.0 && r_max > r_min) {
                return vec![r_max];
            }
            (0..k)
                .map(|l| if l + 1 == k { r_max } else { r_min * (r_max / r_min).powf((l + 1) as f64 / k as f64) })
                .collect()
        };
        let needs_model = matches!(self.levels_rule, Levels::Auto { .. }) || self.cross == CrossLevel::Auto;
        let extent = self.robust.get(positions, ext);
        let model = needs_model.then(|| Model::new(radii, margin, ext, extent));
        let (splits, method) = match (&self.levels_rule, model) {
            (Levels::Auto { max_levels }, Some(model)) => {
                model.optimise((*max_levels).clamp(1, MAX_LEVELS), self.cross)
            }
            (rule, model) => {
                let splits = match rule {
                    Levels::Geometric(k) => geometric((*k).clamp(1, MAX_LEVELS)),
                    Levels::Splits(s) => {
                        let mut v: Vec<f64> = s.iter().copied().filter(|&x| x < r_max && x.is_finite()).collect();
                        v.sort_by(f64::total_cmp);
                        v.dedup();
                        v.truncate(MAX_LEVELS - 1);
                        v.push(r_max);
                        v
                    }
                    Levels::Auto { .. } => unreachable!("handled above"),
                };
                let method = match (self.cross, model) {
                    (CrossLevel::Auto, Some(m)) => m.best_method(&m.edges_for(&splits)).1,
                    (c, _) => c,
                };
                (splits, method)
            }
        };
        self.splits = splits;
        self.method = if method == CrossLevel::Auto { CrossLevel::TopDown } else { method };
        self.selected_for = Some(key);
    }
}

impl BroadPhase for HGrid {
    fn name(&self) -> &'static str {
        "hierarchical grid"
    }

    fn find_pairs(&mut self, positions: &[DVec3], radii: &[f64], margin: f64, pairs: &mut Vec<[u32; 2]>) {
        pairs.clear();
        let n = positions.len();
        assert_eq!(radii.len(), n, "one radius per position");
        if n < 2 {
            return;
        }
        let ext = Extent::of(positions, radii);
        if (2.0 * ext.r_max + margin).is_nan() || 2.0 * ext.r_max + margin <= 0.0 {
            return;
        }
        self.select(positions, radii, margin, &ext);
        let extent = self.robust.get(positions, &ext);
        let k = self.splits.len();
        // Particles by level (stable, increasing index within a level).
        self.level_of.clear();
        self.level_of.extend(radii.iter().map(|&r| {
            let mut l = 0;
            while l + 1 < k && r > self.splits[l] {
                l += 1;
            }
            l as u8
        }));
        self.level_start.clear();
        self.level_start.resize(k + 1, 0);
        for &l in &self.level_of {
            self.level_start[l as usize + 1] += 1;
        }
        for l in 0..k {
            self.level_start[l + 1] += self.level_start[l];
        }
        self.members.resize(n, 0);
        {
            let mut cursor: Vec<usize> = self.level_start[..k].to_vec();
            for (i, &l) in self.level_of.iter().enumerate() {
                self.members[cursor[l as usize]] = i as u32;
                cursor[l as usize] += 1;
            }
        }
        if self.grids.len() < k {
            self.grids.resize_with(k, Grid::default);
        }
        let scale = ext.scale + 2.0 * ext.r_max + margin.abs();
        for l in 0..k {
            let m = &self.members[self.level_start[l]..self.level_start[l + 1]];
            let r_lvl = m.iter().map(|&i| radii[i as usize]).fold(0.0f64, f64::max);
            let cut = 2.0 * r_lvl + margin;
            let h = pad(cut.max(f64::MIN_POSITIVE), scale).max(SPACING_FRACTION * mean_spacing(extent, m.len(), cut));
            self.grids[l].build(positions, radii, m, h);
        }
        self.exec.begin(n);
        for (l, g) in self.grids[..k].iter().enumerate() {
            self.exec.plan_self(l, g, 1);
        }
        for q in 0..k {
            let nq = self.grids[q].len();
            if nq == 0 {
                continue;
            }
            let targets = match self.method {
                CrossLevel::BottomUp => q + 1..k,
                _ => 0..q,
            };
            for t in targets {
                if self.grids[t].len() > 0 {
                    self.exec.plan_query(q, t, nq);
                }
            }
        }
        self.exec.finish(&self.grids[..k], n, margin, scale, pairs);
    }
}

/// The cost model's view of the packing.
struct Model {
    /// Histogram of the radii: count, mean and largest radius per bin.
    count: [f64; BINS],
    mean_r: [f64; BINS],
    max_r: [f64; BINS],
    /// Bin edges (radii).
    edge: [f64; BINS + 1],
    margin: f64,
    /// Extent of the packing per axis (robust).
    extent: [f64; 3],
    /// Cost per term at this number of particles.
    costs: [f64; TERMS],
}

/// Level boundaries as bin indices: level `l` holds bins `e[l-1]..e[l]` (`e[-1] = 0`,
/// last `= BINS`).
type Edges = Vec<usize>;

impl Model {
    fn new(radii: &[f64], margin: f64, ext: &Extent, extent: [f64; 3]) -> Self {
        let (r_min, r_max) = (ext.r_min, ext.r_max);
        let mut edge = [0.0; BINS + 1];
        for (b, e) in edge.iter_mut().enumerate() {
            *e = if r_min > 0.0 {
                r_min * (r_max / r_min).powf(b as f64 / BINS as f64)
            } else {
                r_max * b as f64 / BINS as f64
            };
        }
        edge[BINS] = r_max;
        let mut count = [0.0; BINS];
        let mut sum = [0.0; BINS];
        let mut max_r = [0.0f64; BINS];
        let log_ratio = if r_min > 0.0 { (r_max / r_min).ln() } else { 0.0 };
        for &r in radii {
            let b = if r_max <= r_min {
                BINS - 1
            } else if r_min > 0.0 {
                ((r / r_min).ln() / log_ratio * BINS as f64) as usize
            } else {
                (r / r_max * BINS as f64) as usize
            };
            let b = b.min(BINS - 1);
            count[b] += 1.0;
            sum[b] += r;
            max_r[b] = max_r[b].max(r);
        }
        let mut mean_r = [0.0; BINS];
        for b in 0..BINS {
            mean_r[b] = if count[b] > 0.0 { sum[b] / count[b] } else { 0.5 * (edge[b] + edge[b + 1]) };
            if count[b] == 0.0 {
                max_r[b] = edge[b + 1];
            }
        }
        Self { count, mean_r, max_r, edge, margin, extent, costs: costs_for(radii.len() as f64) }
    }

    /// Bin boundaries of the given split radii.
    fn edges_for(&self, splits: &[f64]) -> Edges {
        let mut e: Edges = splits[..splits.len() - 1]
            .iter()
            .map(|&s| (1..BINS).find(|&b| self.edge[b] >= s).unwrap_or(BINS))
            .collect();
        e.push(BINS);
        e.dedup();
        e
    }

    fn splits_for(&self, e: &Edges) -> Vec<f64> {
        let mut s: Vec<f64> = e[..e.len() - 1].iter().map(|&b| self.edge[b]).collect();
        s.push(self.edge[BINS]);
        s
    }

    /// Expected fraction of the packing inside a box of sides `w`.
    fn fraction(&self, w: [f64; 3]) -> f64 {
        (0..3).map(|a| if self.extent[a] > w[a] { w[a] / self.extent[a] } else { 1.0 }).product()
    }

    /// Cells per axis of a level with cell `h`.
    fn cells_axis(&self, h: f64) -> [f64; 3] {
        [0, 1, 2].map(|a| (self.extent[a] / h).floor() + 1.0)
    }

    fn cost(&self, e: &Edges, method: CrossLevel) -> f64 {
        let t = self.terms(e, method);
        self.costs.iter().zip(&t).map(|(c, x)| c * x).sum()
    }

    /// The modelled counts of one build (see [`Terms`]).
    fn terms(&self, e: &Edges, method: CrossLevel) -> Terms {
        let k = e.len();
        let mut n_l = vec![0.0; k];
        let mut h_l = vec![0.0; k];
        let mut r_max_l = vec![0.0; k];
        let mut lo = 0;
        for l in 0..k {
            let mut r = 0.0f64;
            for b in lo..e[l] {
                n_l[l] += self.count[b];
                if self.count[b] > 0.0 {
                    r = r.max(self.max_r[b]);
                }
            }
            r_max_l[l] = r;
            let cut = 2.0 * r + self.margin;
            h_l[l] = cut.max(SPACING_FRACTION * mean_spacing(self.extent, n_l[l] as usize, cut));
            lo = e[l];
        }
        let mut t = [0.0; TERMS];
        for l in 0..k {
            if n_l[l] == 0.0 {
                continue;
            }
            let h = h_l[l];
            let cells = self.cells_axis(h);
            let ncell: f64 = cells.iter().product();
            let dense = ncell <= 16.0 * n_l[l] + 4096.0;
            t[0] += n_l[l];
            let rows_yz = cells[1].min(3.0) * cells[2].min(3.0);
            let rows_half = (rows_yz + 1.0) * 0.5;
            let w = [0, 1, 2].map(|a| cells[a].min(3.0) * h);
            t[3] += n_l[l] * (n_l[l] * self.fraction(w) - 1.0).max(0.0) * 0.5;
            if dense {
                t[4] += ncell;
                t[2] += n_l[l] * rows_half;
            } else {
                t[5] += n_l[l] * (1.0 + rows_half * cells[0].min(3.0));
            }
        }
        // Cross-level queries.
        let mut lo_q = 0;
        for q in 0..k {
            let hi_q = e[q];
            let targets = match method {
                CrossLevel::BottomUp => q + 1..k,
                _ => 0..q,
            };
            for tl in targets {
                if n_l[tl] == 0.0 {
                    continue;
                }
                let ht = h_l[tl];
                let cells = self.cells_axis(ht);
                let dense = cells.iter().product::<f64>() <= 16.0 * n_l[tl] + 4096.0;
                let r_t = r_max_l[tl];
                for b in lo_q..hi_q {
                    if self.count[b] == 0.0 {
                        continue;
                    }
                    let reach = self.mean_r[b] + r_t + self.margin;
                    let kk = [0, 1, 2].map(|a| cells[a].min(1.0 + 2.0 * reach / ht));
                    let w = kk.map(|c| c * ht);
                    let rows = kk[1] * kk[2];
                    t[1] += self.count[b];
                    if dense {
                        t[2] += self.count[b] * rows;
                    } else {
                        t[5] += self.count[b] * rows * kk[0];
                    }
                    t[3] += self.count[b] * n_l[tl] * self.fraction(w);
                }
            }
            lo_q = hi_q;
        }
        t
    }

    fn best_method(&self, e: &Edges) -> (f64, CrossLevel) {
        let td = self.cost(e, CrossLevel::TopDown);
        let bu = self.cost(e, CrossLevel::BottomUp);
        if bu < td { (bu, CrossLevel::BottomUp) } else { (td, CrossLevel::TopDown) }
    }

    fn eval(&self, e: &Edges, cross: CrossLevel) -> (f64, CrossLevel) {
        match cross {
            CrossLevel::Auto => self.best_method(e),
            c => (self.cost(e, c), c),
        }
    }

    /// Best split radii and direction over 1..=max_levels levels.
    fn optimise(&self, max_levels: usize, cross: CrossLevel) -> (Vec<f64>, CrossLevel) {
        let mut best_e: Edges = vec![BINS];
        let (mut best, mut best_m) = self.eval(&best_e, cross);
        let occupied = self.count.iter().filter(|&&c| c > 0.0).count();
        for k in 2..=max_levels.min(occupied) {
            // Geometric start.
            let mut e: Edges = (1..=k).map(|l| (l * BINS) / k).collect();
            let (mut c, mut m) = self.eval(&e, cross);
            for _sweep in 0..8 {
                let mut improved = false;
                for t in 0..k - 1 {
                    let lo = if t == 0 { 1 } else { e[t - 1] + 1 };
                    let hi = e[t + 1];
                    let keep = e[t];
                    let mut best_b = keep;
                    for b in lo..hi {
                        e[t] = b;
                        let (cb, mb) = self.eval(&e, cross);
                        if cb < c * (1.0 - 1e-9) {
                            c = cb;
                            m = mb;
                            best_b = b;
                            improved = true;
                        }
                    }
                    e[t] = best_b;
                }
                if !improved {
                    break;
                }
            }
            // Another level must pay for itself clearly: near-ties between configurations
            // are within the model's error (3-8 %), and fewer levels are more robust to it.
            if c < best * (1.0 - LEVEL_GAIN) {
                best = c;
                best_m = m;
                best_e = e;
            }
        }
        (self.splits_for(&best_e), best_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Body;

    fn lattice(n: usize, r: impl Fn(usize) -> f64) -> (Vec<DVec3>, Vec<f64>) {
        let side = (n as f64).cbrt().ceil() as usize;
        let pos = (0..n)
            .map(|i| DVec3::new((i % side) as f64, ((i / side) % side) as f64, (i / side / side) as f64) * 4.0)
            .collect();
        (pos, (0..n).map(r).collect())
    }

    #[test]
    fn model_prefers_one_level_for_monodisperse_and_more_for_wide_ranges() {
        let (pos, radii) = lattice(4000, |_| 1.0);
        let ext = Extent::of(&pos, &radii);
        let m = Model::new(&radii, 0.1, &ext, RobustExtent::default().get(&pos, &ext));
        assert_eq!(m.optimise(6, CrossLevel::Auto).0, vec![1.0]);
        // 1 in 8 particles 20 times larger.
        let (pos, radii) = lattice(4000, |i| if i % 8 == 0 { 20.0 } else { 1.0 });
        let ext = Extent::of(&pos, &radii);
        let m = Model::new(&radii, 0.1, &ext, RobustExtent::default().get(&pos, &ext));
        let (splits, _) = m.optimise(6, CrossLevel::Auto);
        assert!(splits.len() >= 2 && splits[0] < 20.0, "{splits:?}");
        let one = m.cost(&vec![BINS], CrossLevel::TopDown);
        let best = m.eval(&m.edges_for(&splits), CrossLevel::Auto).0;
        assert!(best < one, "{best} < {one}");
    }

    #[test]
    fn body_is_32_bytes() {
        assert_eq!(std::mem::size_of::<Body>(), 32);
    }
}
