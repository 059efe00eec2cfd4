//! # Brief overview
//!
//! Coarse-graining for mercury (MercuryCG: Weinhart, Thornton, Luding & Bokhove 2012, "From
//! discrete particles to continuum fields near a boundary"; Goldhirsch 2010): continuum
//! fields from particle states and contacts, on a 1D, 2D or 3D grid or averaged over chosen
//! directions.
//!
//! - [`Snapshot`]: one state (particles and contacts), built from a running simulation
//!   ([`Snapshot::from_simulation`]) or read from files by `mercury-io`.
//! - [`CgSettings`] + [`Coarse`]: add snapshots, get time-averaged [`CgFields`]: volume
//!   fraction, density, momentum, momentum flux, contact stress, boundary interaction force
//!   density, particle-size moments, fabric, and from them velocity, kinetic stress, total
//!   stress and granular temperature.
//! - [`Kernel`]: Gauss (cut off at 3 widths, normalised over the cut-off ball), Lucy,
//!   Heaviside, radial in the resolved dimensions.
//!
//! **Definitions** (compressive stress positive, as MercuryCG): with `phi` the kernel,
//! `rho = sum_i m_i phi(r - x_i)`, `p = sum_i m_i v_i phi(r - x_i)`, contact stress
//! `sigma^c = sum_{pairs} f_ij (x) r_ij psi_ij(r) + sum_{boundary} f_ik (x) b_ik psi_ik(r)`
//! with `r_ij = x_i - x_j`, `f_ij` the force on `i`, `psi` the kernel averaged along the
//! branch (`int_0^1 phi(r - x_i + s r_ij) ds`); a boundary contact (a wall, or a fixed
//! particle in [`FixedMode::Boundary`]) has the branch `b_ik = x_i - c_ik` from the contact
//! point and adds the boundary interaction force density `t = sum f_ik phi(r - c_ik)`. Then
//! `div sigma = rho g + t` holds pointwise in a static packing, whatever the width.
//!
//! **Architecture invariant:** this crate reads simulation state and snapshots only; it never
//! changes a simulation and performs no I/O (files are `mercury-io`'s).

#![deny(missing_docs)]

mod fields;
mod grid;
mod kernel;
mod snapshot;

pub use fields::{COLUMNS, CgFields, Column, FieldInfo, Full, NRAW, NVALUES, Raw, SYM_PAIRS, Sym};
pub use grid::Grid;
pub use kernel::{GAUSS_CUTOFF, Kernel, KernelKind, gauss_legendre_16};
pub use snapshot::{SnapContact, SnapParticle, Snapshot};

use fields::raw;
use glam::DVec3;
use mercury_core::{Dimension, Partner};

/// Errors of settings and snapshots.
#[derive(Debug, thiserror::Error)]
pub enum CgError {
    /// A setting out of range.
    #[error("{field} = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// The setting.
        field: String,
        /// Its value.
        value: String,
        /// What is accepted.
        expected: String,
    },
    /// The grid would not fit in memory.
    #[error(
        "a grid of {points} points needs {bytes} bytes for its fields, more than the {limit} allowed: use fewer points (or average over more directions)"
    )]
    TooLarge {
        /// Number of points (saturating).
        points: u128,
        /// Bytes needed.
        bytes: u128,
        /// The limit.
        limit: u64,
    },
    /// A snapshot that does not fit the settings.
    #[error("snapshot at t = {time}: {message}")]
    Snapshot {
        /// Its time.
        time: f64,
        /// What is wrong.
        message: String,
    },
}

impl CgError {
    pub(crate) fn range(field: impl Into<String>, value: impl std::fmt::Display, expected: impl Into<String>) -> Self {
        Self::OutOfRange { field: field.into(), value: value.to_string(), expected: expected.into() }
    }
}

/// How fixed particles count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FixedMode {
    /// Fixed particles are a boundary, like walls (Weinhart et al.): not in the particle
    /// sums; a contact with one has the branch from the contact point and adds to the
    /// boundary interaction force density.
    #[default]
    Boundary,
    /// Fixed particles count like the others (density, momentum, full branch vectors).
    Particles,
    /// Fixed particles are left out of the particle sums, but their contacts have full branch
    /// vectors (`mercury-post`'s `ProfileAccumulator` convention).
    StressOnly,
}

/// Bytes of field storage allowed by default (4 GiB).
pub const DEFAULT_MAX_BYTES: u64 = 4 << 30;

/// What to coarse-grain and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgSettings {
    /// The points.
    pub grid: Grid,
    /// The kernel.
    pub kernel: KernelKind,
    /// Its width (Gauss: standard deviation, cut-off 3 widths; Lucy, Heaviside: cut-off).
    pub width: f64,
    /// How fixed particles count.
    pub fixed: FixedMode,
    /// Bytes of field storage allowed ([`CgError::TooLarge`] above).
    pub max_bytes: u64,
}

impl CgSettings {
    /// Settings with the default fixed mode and memory limit.
    pub fn new(grid: Grid, kernel: KernelKind, width: f64) -> Self {
        Self { grid, kernel, width, fixed: FixedMode::default(), max_bytes: DEFAULT_MAX_BYTES }
    }

    /// Checks the settings: a finite positive width whose cut-off is at least half the grid
    /// spacing along every resolved axis (so that no particle falls between points), and a
    /// grid whose fields fit in `max_bytes`.
    pub fn validated(self) -> Result<Self, CgError> {
        let g = self.grid.validated()?;
        if !(self.width.is_finite() && self.width > 0.0) {
            return Err(CgError::range("width", self.width, "a finite number > 0"));
        }
        let cutoff = Kernel::new(self.kernel, self.width, 3).cutoff();
        for a in g.resolved() {
            let h = g.spacing(a);
            if cutoff < 0.5 * h * (1.0 - 1e-12) {
                return Err(CgError::range(
                    "width",
                    self.width,
                    format!(
                        "a {} width whose cut-off ({cutoff}) is at least half the grid spacing along {} ({h}): below that the grid does not resolve the kernel and particles fall between its points",
                        self.kernel.name(),
                        ["x", "y", "z"][a]
                    ),
                ));
            }
        }
        let points = g.n.iter().map(|&n| n as u128).product::<u128>();
        let bytes = points * (NRAW as u128) * 8;
        if bytes > u128::from(self.max_bytes) {
            return Err(CgError::TooLarge { points, bytes, limit: self.max_bytes });
        }
        Ok(self)
    }
}

/// Increments of one particle: volume, mass, momentum, momentum flux, size moments.
struct PItem {
    x: DVec3,
    inc: [f64; 17],
}

/// One branch line: from `a` along `d`, carrying `f (x) branch`.
struct LItem {
    a: DVec3,
    d: DVec3,
    inc: [f64; 9],
}

/// A contact-point quantity: boundary force (3) and fabric (6) at `c`.
struct CItem {
    c: DVec3,
    inc: [f64; 9],
}

fn vol(r: f64, d: Dimension) -> f64 {
    match d {
        Dimension::Three => 4.0 / 3.0 * std::f64::consts::PI * r * r * r,
        Dimension::Two => std::f64::consts::PI * r * r,
    }
}

/// The per-snapshot items the kernel sums run over.
struct Items {
    p: Vec<PItem>,
    l: Vec<LItem>,
    c: Vec<CItem>,
}

fn outer9(f: DVec3, b: DVec3) -> [f64; 9] {
    let (f, b) = (f.to_array(), b.to_array());
    let mut t = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            t[3 * i + j] = f[i] * b[j];
        }
    }
    t
}

fn items(s: &Snapshot, fixed: FixedMode) -> Result<Items, CgError> {
    let n = s.particles.len();
    let counted = |i: usize| fixed == FixedMode::Particles || !s.particles[i].fixed;
    let mut p = Vec::with_capacity(n);
    for (i, q) in s.particles.iter().enumerate() {
        if !counted(i) {
            continue;
        }
        let (m, v, r) = (q.mass, q.velocity, q.radius);
        let mut inc = [0.0; 17];
        inc[0] = vol(r, s.particle_dimension);
        inc[1] = m;
        for a in 0..3 {
            inc[2 + a] = m * v[a];
        }
        for (c, &(a, b)) in SYM_PAIRS.iter().enumerate() {
            inc[5 + c] = m * v[a] * v[b];
        }
        let mut rk = 1.0;
        for k in 0..6 {
            inc[11 + k] = rk;
            rk *= r;
        }
        p.push(PItem { x: q.position, inc });
    }
    let mut l = Vec::with_capacity(s.contacts.len());
    let mut c = Vec::new();
    let bad = |msg: String| CgError::Snapshot { time: s.time, message: msg };
    for ct in &s.contacts {
        let i = ct.i as usize;
        if i >= n {
            return Err(bad(format!("a contact names particle index {i}, but there are {n} particles")));
        }
        let f = ct.force();
        let boundary = |x: DVec3, f: DVec3, point: DVec3, l: &mut Vec<LItem>, c: &mut Vec<CItem>| {
            let b = x - point;
            l.push(LItem { a: point, d: b, inc: outer9(f, b) });
            let mut inc = [0.0; 9];
            inc[..3].copy_from_slice(&f.to_array());
            c.push(CItem { c: point, inc });
        };
        match ct.partner {
            Partner::Wall(_) => {
                if counted(i) {
                    boundary(s.particles[i].position, f, ct.contact_point, &mut l, &mut c);
                }
            }
            Partner::Particle(j) => {
                let j = j as usize;
                if j >= n {
                    return Err(bad(format!("a contact names particle index {j}, but there are {n} particles")));
                }
                let xi = s.particles[i].position;
                let full = match fixed {
                    FixedMode::Particles => true,
                    FixedMode::StressOnly => !(s.particles[i].fixed && s.particles[j].fixed),
                    FixedMode::Boundary => counted(i) && counted(j),
                };
                if full {
                    let r = s.branch(ct);
                    l.push(LItem { a: xi - r, d: r, inc: outer9(f, r) });
                    let nn = ct.normal;
                    let mut inc = [0.0; 9];
                    for (k, &(a, b)) in SYM_PAIRS.iter().enumerate() {
                        inc[3 + k] = nn[a] * nn[b];
                    }
                    c.push(CItem { c: ct.contact_point, inc });
                } else if counted(i) {
                    boundary(xi, f, ct.contact_point, &mut l, &mut c);
                } else if counted(j) {
                    boundary(s.particles[j].position, -f, ct.contact_point, &mut l, &mut c);
                }
            }
        }
    }
    Ok(Items { p, l, c })
}

/// The periodic lengths along the resolved axes of `s` (0 along the others); errors when a
/// 2D scene's z is resolved or the cut-off exceeds half a periodic length.
fn check_snapshot(kernel: &Kernel, width: f64, axes: &[usize], s: &Snapshot) -> Result<[f64; 3], CgError> {
    let mut period = [0.0; 3];
    for &a in axes {
        if s.dimension == Dimension::Two && a == 2 {
            return Err(CgError::Snapshot {
                time: s.time,
                message: "a 2D scene has no z to resolve: average over z (nz = 0)".into(),
            });
        }
        if s.periodic[a] {
            let l = s.domain_max[a] - s.domain_min[a];
            if kernel.cutoff().partial_cmp(&(0.5 * l)).is_none_or(|o| o == std::cmp::Ordering::Greater) {
                return Err(CgError::range(
                    "width",
                    width,
                    format!(
                        "a cut-off ({}) at most half the periodic length along {} ({l})",
                        kernel.cutoff(),
                        ["x", "y", "z"][a]
                    ),
                ));
            }
            period[a] = l;
        }
    }
    Ok(period)
}

/// Accumulates snapshots into time-averaged fields on a grid.
#[derive(Debug, Clone)]
pub struct Coarse {
    settings: CgSettings,
    kernel: Kernel,
    axes: Vec<usize>,
    /// 1 / (product of the averaged lengths).
    avg: f64,
    sums: Vec<Raw>,
    samples: usize,
    time_min: f64,
    time_max: f64,
    dimension: Dimension,
}

/// One axis' run of grid indices for one item: indices `k0..=k1` with the item shifted by
/// `shift` (a periodic image).
#[derive(Clone, Copy, Default)]
struct Run {
    k0: usize,
    k1: usize,
    shift: f64,
}

impl Coarse {
    /// An empty accumulator (checks the settings).
    pub fn new(settings: CgSettings) -> Result<Self, CgError> {
        let s = settings.validated()?;
        let axes = s.grid.resolved();
        let kernel = Kernel::new(s.kernel, s.width, axes.len());
        let avg = (0..3).filter(|&a| s.grid.averaged[a]).map(|a| 1.0 / s.grid.averaged_length(a)).product();
        let n = s.grid.len().unwrap_or(0);
        Ok(Self {
            settings: s,
            kernel,
            axes,
            avg,
            sums: vec![[0.0; NRAW]; n],
            samples: 0,
            time_min: f64::NAN,
            time_max: f64::NAN,
            dimension: Dimension::Three,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &CgSettings {
        &self.settings
    }

    /// The kernel (in the resolved dimensions).
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }

    /// Number of snapshots added.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Forgets every snapshot added.
    pub fn reset(&mut self) {
        self.sums.iter_mut().for_each(|r| *r = [0.0; NRAW]);
        self.samples = 0;
        self.time_min = f64::NAN;
        self.time_max = f64::NAN;
    }

    /// Adds one snapshot.
    pub fn add(&mut self, s: &Snapshot) -> Result<(), CgError> {
        let period = check_snapshot(&self.kernel, self.settings.width, &self.axes, s)?;
        let it = items(s, self.settings.fixed)?;
        let g = self.settings.grid;
        let c = self.kernel.cutoff();
        let (kernel, avg, axes) = (self.kernel, self.avg, self.axes.clone());
        let sums = &mut self.sums;
        // The grid is the cell list: an item at x reaches the points within the cut-off,
        // index ranges per axis (and per periodic image).
        let runs = |lo: DVec3, hi: DVec3, out: &mut [[Run; 3]; 3], counts: &mut [usize; 3]| {
            for a in 0..3 {
                counts[a] = 0;
                if g.averaged[a] {
                    out[a][0] = Run { k0: 0, k1: 0, shift: 0.0 };
                    counts[a] = 1;
                    continue;
                }
                let h = g.spacing(a);
                let shifts: &[f64] = if period[a] > 0.0 { &[0.0, -1.0, 1.0] } else { &[0.0] };
                for &sh in shifts {
                    let shift = sh * period[a];
                    let k0 = ((lo[a] + shift - c - g.min[a]) / h - 0.5).ceil().max(0.0);
                    let k1 = ((hi[a] + shift + c - g.min[a]) / h - 0.5).floor().min(g.n[a] as f64 - 1.0);
                    if k1 >= k0 {
                        out[a][counts[a]] = Run { k0: k0 as usize, k1: k1 as usize, shift };
                        counts[a] += 1;
                    }
                }
            }
        };
        let coord = |a: usize, k: usize| g.min[a] + (k as f64 + 0.5) * g.spacing(a);
        let mut rr = [[Run::default(); 3]; 3];
        let mut cnt = [0usize; 3];
        let mut visit = |lo: DVec3, hi: DVec3, f: &mut dyn FnMut(usize, DVec3)| {
            runs(lo, hi, &mut rr, &mut cnt);
            for rx in &rr[0][..cnt[0]] {
                for ry in &rr[1][..cnt[1]] {
                    for rz in &rr[2][..cnt[2]] {
                        for ix in rx.k0..=rx.k1 {
                            for iy in ry.k0..=ry.k1 {
                                for iz in rz.k0..=rz.k1 {
                                    let idx = [ix, iy, iz];
                                    let sh = [rx.shift, ry.shift, rz.shift];
                                    let mut p = DVec3::ZERO;
                                    for a in 0..3 {
                                        if !g.averaged[a] {
                                            // The point seen from the unshifted item.
                                            p[a] = coord(a, idx[a]) - sh[a];
                                        }
                                    }
                                    f(g.index(idx), p);
                                }
                            }
                        }
                    }
                }
            }
        };
        let resolved = |v: DVec3| {
            let mut e = [0.0; 3];
            for (k, &a) in axes.iter().enumerate() {
                e[k] = v[a];
            }
            e
        };
        for q in &it.p {
            visit(q.x, q.x, &mut |k, p| {
                let e = resolved(p - q.x);
                let phi = kernel.value(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) * avg;
                if phi != 0.0 {
                    let r = &mut sums[k];
                    for m in 0..11 {
                        r[m] += phi * q.inc[m];
                    }
                    for m in 0..6 {
                        r[raw::PARTICLE_SIZE + m] += phi * q.inc[11 + m];
                    }
                }
            });
        }
        for q in &it.l {
            let b = q.a + q.d;
            visit(q.a.min(b), q.a.max(b), &mut |k, p| {
                let psi = kernel.line_integral(resolved(p - q.a), resolved(q.d)) * avg;
                if psi != 0.0 {
                    let r = &mut sums[k];
                    for m in 0..9 {
                        r[raw::CONTACT_STRESS + m] += psi * q.inc[m];
                    }
                }
            });
        }
        for q in &it.c {
            visit(q.c, q.c, &mut |k, p| {
                let e = resolved(p - q.c);
                let phi = kernel.value(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) * avg;
                if phi != 0.0 {
                    let r = &mut sums[k];
                    for m in 0..3 {
                        r[raw::INTERACTION_FORCE + m] += phi * q.inc[m];
                    }
                    for m in 0..6 {
                        r[raw::FABRIC + m] += phi * q.inc[3 + m];
                    }
                }
            });
        }
        if self.samples == 0 {
            self.time_min = s.time;
        }
        self.time_max = s.time;
        self.samples += 1;
        self.dimension = s.dimension;
        Ok(())
    }

    /// The time average of the snapshots added (zero fields before the first one).
    pub fn fields(&self) -> CgFields {
        let n = self.samples.max(1) as f64;
        CgFields {
            info: self.info(),
            samples: self.samples,
            time_min: self.time_min,
            time_max: self.time_max,
            raw: self.sums.iter().map(|r| r.map(|x| x / n)).collect(),
        }
    }

    fn info(&self) -> FieldInfo {
        FieldInfo {
            grid: self.settings.grid,
            kernel: self.settings.kernel,
            width: self.settings.width,
            cutoff: self.kernel.cutoff(),
            dimension: self.dimension,
        }
    }
}

/// The raw fields of one snapshot at arbitrary `points` (each particle and contact visits
/// the points within its reach along the first resolved axis, found in a sorted index: for
/// checks and irregular point sets). Averaged
/// axes and periodic images are treated as in [`Coarse`]; `settings.grid` gives the averaged
/// axes and their lengths (its resolution is not used).
pub fn evaluate_at(settings: &CgSettings, s: &Snapshot, points: &[DVec3]) -> Result<Vec<Raw>, CgError> {
    if !(settings.width.is_finite() && settings.width > 0.0) {
        return Err(CgError::range("width", settings.width, "a finite number > 0"));
    }
    let grid = settings.grid.validated()?;
    let axes = grid.resolved();
    let kernel = Kernel::new(settings.kernel, settings.width, axes.len());
    let avg: f64 = (0..3).filter(|&a| grid.averaged[a]).map(|a| 1.0 / grid.averaged_length(a)).product();
    let period = check_snapshot(&kernel, settings.width, &axes, s)?;
    let it = items(s, settings.fixed)?;
    let axes = &axes;
    let resolved = |v: DVec3| {
        let mut e = [0.0; 3];
        for (k, &a) in axes.iter().enumerate() {
            let mut x = v[a];
            if period[a] > 0.0 {
                x -= period[a] * (x / period[a]).round();
            }
            e[k] = x;
        }
        e
    };
    let mut out = vec![[0.0; NRAW]; points.len()];
    // Points sorted along the first resolved axis: an item visits only those within its
    // reach along it (and their periodic images).
    let first = axes.first().copied();
    let mut order: Vec<usize> = (0..points.len()).collect();
    if let Some(a) = first {
        order.sort_by(|&i, &j| points[i][a].total_cmp(&points[j][a]));
    }
    let keys: Vec<f64> = order.iter().map(|&i| first.map_or(0.0, |a| points[i][a])).collect();
    let c = kernel.cutoff();
    let visit = |lo: f64, hi: f64, f: &mut dyn FnMut(usize)| match first {
        None => order.iter().for_each(|&i| f(i)),
        Some(a) => {
            let l = period[a];
            let shifts: &[f64] = if l > 0.0 { &[0.0, -1.0, 1.0] } else { &[0.0] };
            for &sh in shifts {
                let (a0, a1) = (lo - c + sh * l, hi + c + sh * l);
                let k0 = keys.partition_point(|&x| x <= a0);
                let k1 = keys.partition_point(|&x| x < a1);
                order[k0..k1.max(k0)].iter().for_each(|&i| f(i));
            }
        }
    };
    let along = |v: DVec3| first.map_or(0.0, |a| v[a]);
    for q in &it.p {
        let x = along(q.x);
        visit(x, x, &mut |i| {
            let e = resolved(points[i] - q.x);
            let phi = kernel.value(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) * avg;
            if phi != 0.0 {
                let r = &mut out[i];
                for m in 0..11 {
                    r[m] += phi * q.inc[m];
                }
                for m in 0..6 {
                    r[raw::PARTICLE_SIZE + m] += phi * q.inc[11 + m];
                }
            }
        });
    }
    for q in &it.l {
        let (x0, x1) = (along(q.a), along(q.a + q.d));
        let mut d = [0.0; 3];
        for (k, &a) in axes.iter().enumerate() {
            d[k] = q.d[a];
        }
        visit(x0.min(x1), x0.max(x1), &mut |i| {
            // The image of the segment nearest the point: the minimum image of the point seen
            // from the segment's midpoint, moved back to its start.
            let mut e = resolved(points[i] - (q.a + 0.5 * q.d));
            for k in 0..3 {
                e[k] += 0.5 * d[k];
            }
            let psi = kernel.line_integral(e, d) * avg;
            if psi != 0.0 {
                let r = &mut out[i];
                for m in 0..9 {
                    r[raw::CONTACT_STRESS + m] += psi * q.inc[m];
                }
            }
        });
    }
    for q in &it.c {
        let x = along(q.c);
        visit(x, x, &mut |i| {
            let e = resolved(points[i] - q.c);
            let phi = kernel.value(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) * avg;
            if phi != 0.0 {
                let r = &mut out[i];
                for m in 0..3 {
                    r[raw::INTERACTION_FORCE + m] += phi * q.inc[m];
                }
                for m in 0..6 {
                    r[raw::FABRIC + m] += phi * q.inc[3 + m];
                }
            }
        });
    }
    Ok(out)
}
