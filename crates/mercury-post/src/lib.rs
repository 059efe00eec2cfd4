//! # Brief overview
//!
//! Post-processing for mercury: time-averaged **depth profiles** of a layer that is uniform in
//! two directions (a chute flow, a settled column, a shear cell) and the fits of the flow laws
//! the self-tests compare with.
//!
//! - [`ProfileAccumulator`]: add snapshots of a running [`Simulation`] (from a hook's
//!   `custom_output`, at the start of a step, where positions, velocities and contact forces
//!   are all those of one time; in `actions_after_time_step`, before the final half kick, the
//!   velocities are half a step behind the positions), then [`finish`](ProfileAccumulator::finish) to get a
//!   [`DepthProfile`]: per bin of the depth coordinate the solid fraction, the mass density,
//!   the mass-weighted velocity and the stress tensor, split into its kinetic part
//!   `sum m v' v' / V` and its contact part `sum f_ij (x) b_ij / V` (Irving-Kirkwood /
//!   Todd-Evans: each contact's branch vector is shared between the bins it crosses in
//!   proportion to the length it spends in each).
//! - [`fit_bagnold`]: fits `u(z) = u_0 + A (H^a - (H - z)^a)` (Bagnold's profile has
//!   `a = 3/2`); [`fit_beverloo`]: fits `W = C rho_b sqrt(g) (D - k d)^n` to a sweep of outlet
//!   sizes.
//!
//! Stress sign convention: compressive stresses are positive (the granular convention), so a
//! column at rest under gravity has `sigma_zz(z)` = weight above `z` per unit area.
//!
//! **Architecture invariant:** this crate reads a simulation's state and performs no I/O
//! (the profile file is `mercury-io`'s).

#![deny(missing_docs)]

use glam::DVec3;
use mercury_core::{Dimension, Partner, Simulation};

/// Errors of profile settings and fits.
#[derive(Debug, thiserror::Error)]
pub enum PostError {
    /// A setting out of range.
    #[error("{field} = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// The setting.
        field: &'static str,
        /// Its value, as text.
        value: String,
        /// What is accepted.
        expected: &'static str,
    },
    /// Not enough data for a fit or profile.
    #[error("not enough data: {0}")]
    NotEnoughData(String),
}

fn range(field: &'static str, value: impl mercury_fmt::Echo, expected: &'static str) -> PostError {
    PostError::OutOfRange { field, value: value.echo(), expected }
}

/// Where and how finely a depth profile is taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileSettings {
    /// The depth axis: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Lower end of the profile along `axis`.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Number of bins (`>= 1`).
    pub bins: usize,
    /// Cross-section of the layer normal to `axis` (an area in 3D, a length in 2D).
    pub area: f64,
    /// Whether fixed particles count in the solid fraction, density and velocity (their
    /// contacts always count in the stress).
    pub include_fixed: bool,
}

impl ProfileSettings {
    /// `bins` bins over `[lo, hi]` along `axis`, the cross-section taken from the
    /// simulation's domain (the product of its extents along the two other axes; an axis of
    /// zero extent, as the third axis of a 2D scene, counts 1); fixed particles excluded.
    pub fn from_domain(sim: &Simulation, axis: usize, lo: f64, hi: f64, bins: usize) -> Result<Self, PostError> {
        if axis > 2 {
            return Err(range("axis", axis, "0, 1 or 2"));
        }
        let ext = sim.domain_max() - sim.domain_min();
        let area = (0..3).filter(|&a| a != axis).map(|a| if ext[a] > 0.0 { ext[a] } else { 1.0 }).product();
        Self { axis, lo, hi, bins, area, include_fixed: false }.validated()
    }

    /// Checks the settings.
    pub fn validated(self) -> Result<Self, PostError> {
        if self.axis > 2 {
            return Err(range("axis", self.axis, "0, 1 or 2"));
        }
        if !(self.lo.is_finite() && self.hi.is_finite() && self.hi > self.lo) {
            return Err(range("hi", self.hi, "a finite number > lo"));
        }
        if self.bins == 0 {
            return Err(range("bins", self.bins, "an integer >= 1"));
        }
        if !(self.area.is_finite() && self.area > 0.0) {
            return Err(range("area", self.area, "a finite number > 0"));
        }
        Ok(self)
    }

    fn width(&self) -> f64 {
        (self.hi - self.lo) / self.bins as f64
    }
}

/// A symmetric 3x3 tensor stored as a full matrix, `t[a][b]`.
pub type Tensor = [[f64; 3]; 3];

fn outer(a: DVec3, b: DVec3) -> Tensor {
    let (a, b) = (a.to_array(), b.to_array());
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = a[i] * b[j];
        }
    }
    t
}

fn add_scaled(t: &mut Tensor, s: &Tensor, w: f64) {
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] += w * s[i][j];
        }
    }
}

/// One bin of a [`DepthProfile`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileBin {
    /// Centre of the bin along the depth axis.
    pub z: f64,
    /// Solid (volume, or area in 2D) fraction.
    pub solid_fraction: f64,
    /// Mass per unit volume.
    pub density: f64,
    /// Mass-weighted mean velocity (zero where the bin is empty).
    pub velocity: DVec3,
    /// Kinetic stress `sum m (v - u)(v - u) / V`.
    pub kinetic_stress: Tensor,
    /// Contact stress `sum f_ij (x) b_ij / V` (`b_ij = x_i - x_j`, `f_ij` the force on `i`).
    pub contact_stress: Tensor,
}

impl ProfileBin {
    /// Total stress: kinetic + contact.
    pub fn stress(&self) -> Tensor {
        let mut t = self.kinetic_stress;
        add_scaled(&mut t, &self.contact_stress, 1.0);
        t
    }
}

/// A time-averaged depth profile.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthProfile {
    /// The settings it was taken with.
    pub settings: ProfileSettings,
    /// Number of snapshots averaged.
    pub samples: usize,
    /// The bins, from `lo` to `hi`.
    pub bins: Vec<ProfileBin>,
}

/// The running sums of a [`ProfileAccumulator`], per bin: what a restart file must carry for a
/// continued run to average the same samples as an uninterrupted one.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileSums {
    /// Number of snapshots added.
    pub samples: usize,
    /// Particle volume (area in 2D) in each bin, summed over the snapshots.
    pub volume: Vec<f64>,
    /// Mass.
    pub mass: Vec<f64>,
    /// Momentum `sum m v`.
    pub momentum: Vec<DVec3>,
    /// `sum m v v`.
    pub mvv: Vec<Tensor>,
    /// Contact stress sums `sum f (x) b` (share of each branch vector in the bin).
    pub contact: Vec<Tensor>,
}

/// Accumulates snapshots into a time-averaged [`DepthProfile`].
#[derive(Debug, Clone)]
pub struct ProfileAccumulator {
    settings: ProfileSettings,
    samples: usize,
    volume: Vec<f64>,
    mass: Vec<f64>,
    momentum: Vec<DVec3>,
    mvv: Vec<Tensor>,
    contact: Vec<Tensor>,
}

/// Fraction of a sphere's (or disk's) volume between `a` and `b` along the axis, the centre
/// at 0, radius `r`.
fn slice_volume(a: f64, b: f64, r: f64, dim: Dimension) -> f64 {
    let (a, b) = (a.clamp(-r, r), b.clamp(-r, r));
    if b <= a {
        return 0.0;
    }
    let f = |s: f64| match dim {
        Dimension::Three => std::f64::consts::PI * (r * r * s - s * s * s / 3.0),
        Dimension::Two => s * (r * r - s * s).max(0.0).sqrt() + r * r * (s / r).clamp(-1.0, 1.0).asin(),
    };
    f(b) - f(a)
}

fn full_volume(r: f64, dim: Dimension) -> f64 {
    match dim {
        Dimension::Three => 4.0 / 3.0 * std::f64::consts::PI * r * r * r,
        Dimension::Two => std::f64::consts::PI * r * r,
    }
}

impl ProfileAccumulator {
    /// An empty accumulator.
    pub fn new(settings: ProfileSettings) -> Result<Self, PostError> {
        let s = settings.validated()?;
        let n = s.bins;
        Ok(Self {
            settings: s,
            samples: 0,
            volume: vec![0.0; n],
            mass: vec![0.0; n],
            momentum: vec![DVec3::ZERO; n],
            mvv: vec![[[0.0; 3]; 3]; n],
            contact: vec![[[0.0; 3]; 3]; n],
        })
    }

    /// Number of snapshots added.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The settings.
    pub fn settings(&self) -> &ProfileSettings {
        &self.settings
    }

    /// The running sums (to continue the average after a restart).
    pub fn sums(&self) -> ProfileSums {
        ProfileSums {
            samples: self.samples,
            volume: self.volume.clone(),
            mass: self.mass.clone(),
            momentum: self.momentum.clone(),
            mvv: self.mvv.clone(),
            contact: self.contact.clone(),
        }
    }

    /// Continues from `sums` (of an accumulator with the same number of bins). Errors when a
    /// list has the wrong length.
    pub fn with_sums(mut self, sums: ProfileSums) -> Result<Self, PostError> {
        let n = self.settings.bins;
        let lens = [sums.volume.len(), sums.mass.len(), sums.momentum.len(), sums.mvv.len(), sums.contact.len()];
        if let Some(&bad) = lens.iter().find(|&&l| l != n) {
            return Err(PostError::OutOfRange {
                field: "profile sums",
                value: format!("{bad} bins"),
                expected: "one value per bin of the profile's settings",
            });
        }
        self.samples = sums.samples;
        self.volume = sums.volume;
        self.mass = sums.mass;
        self.momentum = sums.momentum;
        self.mvv = sums.mvv;
        self.contact = sums.contact;
        Ok(self)
    }

    /// Adds the simulation's current state: particles, and the contacts of its last force
    /// computation. Call it where that state is consistent: in `Hooks::custom_output` (the
    /// state of time t); `actions_after_time_step` sees velocities of `t + dt/2` with
    /// positions and forces of `t + dt`.
    pub fn add(&mut self, sim: &Simulation) {
        let s = self.settings;
        let (w, ax) = (s.width(), s.axis);
        let dim = sim.particle_dimension();
        let p = sim.particles();
        for i in 0..p.len() {
            if p.fixed()[i] && !s.include_fixed {
                continue;
            }
            let (x, r) = (p.position()[i][ax], p.radius()[i]);
            let full = full_volume(r, dim);
            let m = if p.inv_mass()[i] > 0.0 { 1.0 / p.inv_mass()[i] } else { 0.0 };
            let v = p.velocity()[i];
            let vv = outer(v, v);
            let first = (((x - r - s.lo) / w).floor().max(0.0)) as usize;
            let last = (((x + r - s.lo) / w).floor()).min(s.bins as f64 - 1.0);
            if last < 0.0 {
                continue;
            }
            for b in first..=last as usize {
                let a0 = s.lo + b as f64 * w - x;
                let vol = slice_volume(a0, a0 + w, r, dim);
                if vol <= 0.0 {
                    continue;
                }
                let frac = vol / full;
                self.volume[b] += vol;
                self.mass[b] += m * frac;
                self.momentum[b] += m * frac * v;
                add_scaled(&mut self.mvv[b], &vv, m * frac);
            }
        }
        for c in sim.contact_details() {
            let i = c.i as usize;
            let xi = p.position()[i];
            let b = match c.partner {
                Partner::Particle(j) => c.normal * (p.radius()[i] + p.radius()[j as usize] - c.overlap),
                Partner::Wall(_) => c.normal * (p.radius()[i] - c.overlap),
            };
            let f = c.force();
            let fb = outer(f, b);
            let (z1, z0) = (xi[ax], xi[ax] - b[ax]);
            let (lo, hi) = (z0.min(z1), z0.max(z1));
            let len = hi - lo;
            if len <= 0.0 {
                let k = ((lo - s.lo) / w).floor();
                if k >= 0.0 && (k as usize) < s.bins {
                    add_scaled(&mut self.contact[k as usize], &fb, 1.0);
                }
                continue;
            }
            let first = (((lo - s.lo) / w).floor().max(0.0)) as usize;
            let last = ((hi - s.lo) / w).floor().min(s.bins as f64 - 1.0);
            if last < 0.0 {
                continue;
            }
            for k in first..=last as usize {
                let (a, bb) = (s.lo + k as f64 * w, s.lo + (k + 1) as f64 * w);
                let inside = (hi.min(bb) - lo.max(a)).max(0.0);
                if inside > 0.0 {
                    add_scaled(&mut self.contact[k], &fb, inside / len);
                }
            }
        }
        self.samples += 1;
    }

    /// The time average of the snapshots added. Errors when none were.
    pub fn finish(&self) -> Result<DepthProfile, PostError> {
        if self.samples == 0 {
            return Err(PostError::NotEnoughData("no snapshot was added to the profile".into()));
        }
        let s = self.settings;
        let n = self.samples as f64;
        let bin_volume = s.width() * s.area;
        let bins = (0..s.bins)
            .map(|k| {
                let mass = self.mass[k];
                let u = if mass > 0.0 { self.momentum[k] / mass } else { DVec3::ZERO };
                // sum m (v - u)(v - u) = sum m v v - M u u (u the time-averaged mean).
                let mut kinetic = self.mvv[k];
                add_scaled(&mut kinetic, &outer(u, u), -mass);
                let scale = 1.0 / (n * bin_volume);
                let mut contact = [[0.0; 3]; 3];
                add_scaled(&mut contact, &self.contact[k], scale);
                let mut kin = [[0.0; 3]; 3];
                add_scaled(&mut kin, &kinetic, scale);
                ProfileBin {
                    z: s.lo + (k as f64 + 0.5) * s.width(),
                    solid_fraction: self.volume[k] * scale,
                    density: mass * scale,
                    velocity: u,
                    kinetic_stress: kin,
                    contact_stress: contact,
                }
            })
            .collect();
        Ok(DepthProfile { settings: s, samples: self.samples, bins })
    }
}

/// The result of [`fit_bagnold`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BagnoldFit {
    /// Fitted exponent `a` (Bagnold: 3/2).
    pub exponent: f64,
    /// Prefactor `A`.
    pub prefactor: f64,
    /// Slip velocity `u_0` at `z = 0`.
    pub slip: f64,
    /// Root-mean-square residual.
    pub rms: f64,
}

/// Least squares of `u = c0 + c1 g(z)` for fixed `g`: returns (c0, c1, sum of squares).
fn linear_lsq(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let n = points.len() as f64;
    let (sx, sy) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (sxx, sxy) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + (x - mx).powi(2), b + (x - mx) * (y - my)));
    if sxx <= 0.0 {
        return None;
    }
    let c1 = sxy / sxx;
    let c0 = my - c1 * mx;
    let ss = points.iter().map(|&(x, y)| (y - c0 - c1 * x).powi(2)).sum();
    Some((c0, c1, ss))
}

/// Fits `u(z) = u_0 + A (H^a - (H - z)^a)` to `(z, u)` points with `0 <= z <= H` (z measured
/// from the base, `H` the flow height) by least squares: linear in `(u_0, A)` for each
/// exponent, the exponent by a scan of [0.5, 4] refined to 1e-4.
pub fn fit_bagnold(points: &[(f64, f64)], height: f64) -> Result<BagnoldFit, PostError> {
    if !(height.is_finite() && height > 0.0) {
        return Err(range("height", height, "a finite number > 0"));
    }
    if points.len() < 4 {
        return Err(PostError::NotEnoughData(format!("{} points for a 3-parameter fit (need 4)", points.len())));
    }
    let eval = |a: f64| {
        let pts: Vec<(f64, f64)> =
            points.iter().map(|&(z, u)| (height.powf(a) - (height - z).max(0.0).powf(a), u)).collect();
        linear_lsq(&pts)
    };
    let mut best = (f64::INFINITY, 1.5);
    let mut step = 0.01;
    let (mut lo, mut hi) = (0.5, 4.0);
    while step >= 1e-4 {
        let mut a = lo;
        while a <= hi + 1e-12 {
            if let Some((_, _, ss)) = eval(a)
                && ss < best.0
            {
                best = (ss, a);
            }
            a += step;
        }
        lo = (best.1 - 2.0 * step).max(0.5);
        hi = (best.1 + 2.0 * step).min(4.0);
        step /= 10.0;
    }
    let a = best.1;
    let (c0, c1, ss) = eval(a).ok_or_else(|| PostError::NotEnoughData("all points at the same depth".into()))?;
    Ok(BagnoldFit { exponent: a, prefactor: c1, slip: c0, rms: (ss / points.len() as f64).sqrt() })
}

/// The result of [`fit_beverloo`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeverlooFit {
    /// Prefactor `C`.
    pub c: f64,
    /// Empty-annulus coefficient `k`.
    pub k: f64,
    /// Exponent `n` (Beverloo: 5/2).
    pub exponent: f64,
    /// Root-mean-square relative residual `(W_i - W_fit(D_i)) / W_i`.
    pub rms_rel: f64,
    /// Free fit with more than three points: the one-sigma profile interval of `n`, the
    /// exponents where the sum of squares minimised over `C` and `k` rises by
    /// `S_min / (N - 3)` (Delta chi^2 = 1 with the variance estimated from the residuals).
    /// An end that does not close inside the scanned range `[0.5, 6]` is that range's end.
    /// `None` for a fixed exponent or three points.
    pub exponent_interval: Option<(f64, f64)>,
}

/// Lowest and highest exponent [`fit_beverloo`] considers.
const BEVERLOO_N_RANGE: (f64, f64) = (0.5, 6.0);

/// Fits Beverloo's law `W = C rho_b sqrt(g) (D - k d)^n` to `(D, W)` points (outlet size,
/// mass flow rate) by nonlinear least squares on the relative residuals
/// `(W_i - W(D_i)) / W_i` (each rate measured to a similar relative precision). With
/// `exponent = Some(n)` only `C` and `k` are fitted; otherwise all three, and the result
/// carries the profile interval of `n`. `C` is solved in closed form for given `k` and `n`;
/// `k` is searched over `[0, min(D)/d)` and `n` over `[0.5, 6]` (a grid, then golden-section
/// refinement around the best grid point).
pub fn fit_beverloo(
    points: &[(f64, f64)],
    bulk_density: f64,
    g: f64,
    d: f64,
    exponent: Option<f64>,
) -> Result<BeverlooFit, PostError> {
    for (name, v) in [("bulk_density", bulk_density), ("g", g), ("d", d)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(range(if name == "g" { "g" } else { "bulk_density or d" }, v, "a finite number > 0"));
        }
    }
    if let Some(n) = exponent
        && !(n.is_finite() && n > 0.0)
    {
        return Err(range("exponent", n, "a finite number > 0"));
    }
    let need = if exponent.is_some() { 2 } else { 3 };
    if points.len() < need || points.iter().any(|&(dd, w)| !(dd.is_finite() && w.is_finite() && dd > 0.0 && w > 0.0)) {
        return Err(PostError::NotEnoughData(format!("need {need} points with finite D > 0 and W > 0")));
    }
    let dmin = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let scale = bulk_density * g.sqrt();
    // Sum of squares and C for given k and n: with x_i = scale (D_i - k d)^n / W_i the
    // residuals are 1 - C x_i, so C = sum x / sum x^2 and S = N - (sum x)^2 / sum x^2.
    let eval = |k: f64, n: f64| -> (f64, f64) {
        let (sx, sxx) = points.iter().fold((0.0, 0.0), |(a, b), &(dd, w)| {
            let x = scale * (dd - k * d).powf(n) / w;
            (a + x, b + x * x)
        });
        if !(sxx > 0.0 && sxx.is_finite()) {
            return (f64::NAN, f64::INFINITY);
        }
        (sx / sxx, (points.len() as f64 - sx * sx / sxx).max(0.0))
    };
    let kmax = dmin / d * (1.0 - 1e-9);
    // min over k of S(k, n): returns (S, k).
    let best_k = |n: f64| -> (f64, f64) { minimise(|k| eval(k, n).1, 0.0, kmax, 200) };
    let (ss, k, n) = match exponent {
        Some(n) => {
            let (ss, k) = best_k(n);
            (ss, k, n)
        }
        None => {
            let (ss, n) = minimise(|n| best_k(n).0, BEVERLOO_N_RANGE.0, BEVERLOO_N_RANGE.1, 220);
            (ss, best_k(n).1, n)
        }
    };
    if !ss.is_finite() {
        return Err(PostError::NotEnoughData("degenerate outlet sizes".into()));
    }
    let c = eval(k, n).0;
    let m = points.len();
    let exponent_interval = if exponent.is_none() && m > 3 {
        let threshold = ss * (1.0 + 1.0 / (m - 3) as f64);
        let profile = |x: f64| best_k(x).0;
        Some((
            crossing(&profile, n, BEVERLOO_N_RANGE.0, threshold),
            crossing(&profile, n, BEVERLOO_N_RANGE.1, threshold),
        ))
    } else {
        None
    };
    Ok(BeverlooFit { c, k, exponent: n, rms_rel: (ss / m as f64).sqrt(), exponent_interval })
}

/// Minimum of `f` over `[lo, hi]`: the best of `steps + 1` grid points, refined by golden
/// section between its neighbours. Returns `(f_min, x_min)`.
fn minimise(f: impl Fn(f64) -> f64, lo: f64, hi: f64, steps: usize) -> (f64, f64) {
    let h = (hi - lo) / steps as f64;
    let mut best = (f64::INFINITY, lo);
    for s in 0..=steps {
        let x = lo + h * s as f64;
        let v = f(x);
        if v < best.0 {
            best = (v, x);
        }
    }
    let (mut a, mut b) = ((best.1 - h).max(lo), (best.1 + h).min(hi));
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (b - r * (b - a), a + r * (b - a));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..80 {
        if f1 < f2 {
            (b, x2, f2) = (x2, x1, f1);
            x1 = b - r * (b - a);
            f1 = f(x1);
        } else {
            (a, x1, f1) = (x1, x2, f2);
            x2 = a + r * (b - a);
            f2 = f(x2);
        }
    }
    let (fx, x) = if f1 < f2 { (f1, x1) } else { (f2, x2) };
    if fx < best.0 { (fx, x) } else { best }
}

/// Where `f` first rises to `threshold` going from `from` (below it) towards `to`: scanned
/// in steps of 0.005, then bisected; `to` if it never does.
fn crossing(f: &impl Fn(f64) -> f64, from: f64, to: f64, threshold: f64) -> f64 {
    let step = 0.005 * (to - from).signum();
    let mut x = from;
    while (to - x) * step.signum() > 0.0 {
        let next = if (to - (x + step)) * step.signum() > 0.0 { x + step } else { to };
        if f(next) >= threshold {
            let (mut a, mut b) = (x, next);
            for _ in 0..40 {
                let mid = 0.5 * (a + b);
                if f(mid) >= threshold {
                    b = mid;
                } else {
                    a = mid;
                }
            }
            return 0.5 * (a + b);
        }
        x = next;
    }
    to
}

#[cfg(test)]
mod tests {
    use super::*;
    use mercury_check::nan_max;
    use mercury_contact::Species;
    use mercury_core::geometry::Wall;
    use mercury_core::{NoHooks, NoOutput, Particle};

    #[test]
    fn slices_add_up_to_the_whole() {
        for dim in [Dimension::Two, Dimension::Three] {
            let r = 0.7;
            let total: f64 = (0..7).map(|k| slice_volume(-1.0 + 0.3 * k as f64, -0.7 + 0.3 * k as f64, r, dim)).sum();
            assert!((total - full_volume(r, dim)).abs() < 1e-12, "{dim:?}: {total}");
            // The half below the centre is half the volume.
            assert!((slice_volume(-1.0, 0.0, r, dim) - 0.5 * full_volume(r, dim)).abs() < 1e-12);
        }
    }

    /// A vertical column of frictionless spheres resting on a floor in a periodic box: the
    /// contact stress at height z is the weight of the spheres above z per unit area
    /// (closed form, static equilibrium), the solid fraction integrates to the spheres'
    /// volume and the kinetic stress vanishes.
    #[test]
    fn static_column_stress_is_the_weight_above() {
        let (n, r, rho, g, side) = (8usize, 0.5, 2.0, 9.81, 1.2);
        let mut sim = Simulation::new("column");
        sim.set_domain(DVec3::ZERO, DVec3::new(side, side, 10.0)).unwrap();
        sim.set_periodic([true, true, false]).unwrap();
        sim.set_gravity(DVec3::new(0.0, 0.0, -g)).unwrap();
        let m = mercury_core::particle_mass(rho, r, Dimension::Three);
        // Stiff, critically damped: settles in a few collision times.
        let k = 1e5;
        let gamma = 2.0 * (k * 0.5 * m).sqrt();
        sim.add_species(Species::linear(rho, k, gamma).unwrap());
        sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
        for i in 0..n {
            sim.add_particle(Particle::new(DVec3::new(0.6, 0.6, r + 2.0 * r * i as f64), r)).unwrap();
        }
        let tc = std::f64::consts::PI / (2.0 * k / m).sqrt();
        sim.set_time_step(tc / 50.0).unwrap();
        sim.set_time_max(400.0 * tc).unwrap();
        sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        let bins = 2 * n;
        let mut acc =
            ProfileAccumulator::new(ProfileSettings::from_domain(&sim, 2, 0.0, 2.0 * r * n as f64, bins).unwrap())
                .unwrap();
        acc.add(&sim);
        let prof = acc.finish().unwrap();
        let area = side * side;
        let mut worst: f64 = 0.0;
        for b in &prof.bins {
            // Particles whose centre is above the bin centre (to within the settled overlaps).
            let above = sim.particles().position().iter().filter(|x| x.z > b.z).count() as f64;
            // At the bin centre the contact just below the centre is straddled when the bin
            // centre lies between two centres: the stress is piecewise constant between
            // centres, equal to the weight of the particles above.
            let expected = above * m * g / area;
            let got = b.contact_stress[2][2];
            // The bin averages the step function over its width: a bin holding a particle
            // centre mixes two levels. Compare only bins without a centre inside.
            let lo = b.z - 0.5 * r;
            let hi = b.z + 0.5 * r;
            if sim.particles().position().iter().any(|x| x.z >= lo && x.z < hi) {
                continue;
            }
            worst = nan_max(worst, (got - expected).abs() / (n as f64 * m * g / area));
            assert!(b.kinetic_stress[2][2].abs() < 1e-6 * expected.max(1.0));
            assert!(b.contact_stress[0][2].abs() < 1e-9);
        }
        assert!(worst < 1e-6, "worst relative stress error {worst}");
        let solid: f64 = prof.bins.iter().map(|b| b.solid_fraction * area * r).sum();
        let expected = n as f64 * full_volume(r, Dimension::Three);
        assert!((solid - expected).abs() < 1e-3 * expected, "solid volume {solid} vs {expected}");
        let mass: f64 = prof.bins.iter().map(|b| b.density * area * r).sum();
        assert!((mass - n as f64 * m).abs() < 1e-3 * n as f64 * m);
    }

    #[test]
    fn bagnold_fit_recovers_exponent_and_slip() {
        let h: f64 = 12.0;
        let pts: Vec<(f64, f64)> =
            (0..24).map(|k| 0.5 * k as f64).map(|z| (z, 0.3 + 0.02 * (h.powf(1.5) - (h - z).powf(1.5)))).collect();
        let f = fit_bagnold(&pts, h).unwrap();
        assert!((f.exponent - 1.5).abs() < 1e-3, "{f:?}");
        assert!((f.slip - 0.3).abs() < 1e-3 && (f.prefactor - 0.02).abs() < 1e-3);
        assert!(fit_bagnold(&pts[..3], h).is_err());
    }

    #[test]
    fn beverloo_fit_recovers_c_k_and_exponent() {
        let (c, k, rho_b, g, d): (f64, f64, f64, f64, f64) = (0.58, 1.5, 1.2, 1.0, 1.0);
        let pts: Vec<(f64, f64)> = [4.0, 5.0, 6.0, 8.0, 10.0]
            .iter()
            .map(|&dd: &f64| (dd, c * rho_b * g.sqrt() * (dd - k * d).powf(2.5)))
            .collect();
        let f = fit_beverloo(&pts, rho_b, g, d, None).unwrap();
        assert!((f.exponent - 2.5).abs() < 1e-3 && (f.k - 1.5).abs() < 1e-3 && (f.c - 0.58).abs() < 1e-3, "{f:?}");
        assert!(f.rms_rel < 1e-6, "{f:?}");
        let f = fit_beverloo(&pts, rho_b, g, d, Some(2.5)).unwrap();
        assert!((f.k - 1.5).abs() < 1e-4 && (f.c - 0.58).abs() < 1e-4 && f.exponent_interval.is_none(), "{f:?}");
        assert!(fit_beverloo(&pts[..2], rho_b, g, d, None).is_err());
        assert!(fit_beverloo(&pts, rho_b, g, d, Some(f64::NAN)).is_err());
    }

    /// Rates with +-3 % alternating errors: the fit's interval of `n` brackets the fitted
    /// exponent, the profiled sum of squares at its ends is `S_min (1 + 1/(N - 3))` (checked by
    /// refitting with the exponent fixed there), and it contains the true 5/2.
    #[test]
    fn beverloo_exponent_interval_is_the_profile_interval() {
        let (c, k, rho_b) = (0.6, 1.4, 1.1);
        let sizes = [5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0];
        let pts: Vec<(f64, f64)> = sizes
            .iter()
            .enumerate()
            .map(|(i, &dd): (usize, &f64)| {
                (dd, c * rho_b * (dd - k).powf(2.5) * (1.0 + if i % 2 == 0 { 0.03 } else { -0.03 }))
            })
            .collect();
        let f = fit_beverloo(&pts, rho_b, 1.0, 1.0, None).unwrap();
        let (lo, hi) = f.exponent_interval.unwrap();
        assert!(lo < f.exponent && f.exponent < hi && lo < 2.5 && hi > 2.5, "{f:?}");
        let ss_min = f.rms_rel.powi(2) * pts.len() as f64;
        let target = ss_min * (1.0 + 1.0 / (pts.len() - 3) as f64);
        for end in [lo, hi] {
            let p = fit_beverloo(&pts, rho_b, 1.0, 1.0, Some(end)).unwrap();
            let ss = p.rms_rel.powi(2) * pts.len() as f64;
            assert!((ss / target - 1.0).abs() < 1e-3, "at n = {end}: {ss} vs {target}");
        }
    }
}
