//! Time integration.

use glam::{DQuat, DVec3};

use rayon::prelude::*;

use crate::forces::PARTICLE_CHUNK;
use crate::particles::Particles;
use crate::periodic::{Periodicity, encode_image};
use crate::{Dimension, Simulation};

/// Splits `v` into `n_chunks` read-only pieces of `chunk` elements (an empty slice gives
/// empty pieces).
fn split_chunks<T>(v: &[T], n_chunks: usize, chunk: usize) -> Vec<&[T]> {
    let mut out = Vec::with_capacity(n_chunks);
    let mut rest = v;
    for _ in 0..n_chunks {
        let (a, b) = rest.split_at(chunk.min(rest.len()));
        out.push(a);
        rest = b;
    }
    out
}

/// Splits `v` into `n_chunks` pieces of `chunk` elements (the last may be shorter).
fn split_pieces<T>(v: &mut [T], n_chunks: usize, chunk: usize) -> Vec<&mut [T]> {
    let mut out = Vec::with_capacity(n_chunks);
    let mut rest = v;
    for _ in 0..n_chunks {
        let (a, b) = rest.split_at_mut(chunk.min(rest.len()));
        out.push(a);
        rest = b;
    }
    out
}

/// Whether a per-particle pass over `n` particles is worth running on several threads.
/// (Results never depend on it: every per-particle pass is element-wise.)
#[inline]
pub(crate) fn parallel(n: usize) -> bool {
    n >= 2 * PARTICLE_CHUNK && rayon::current_num_threads() > 1
}

/// The time integrator.
///
/// The two velocity Verlet variants are kick-drift-kick (MercuryDPM's
/// `integrateBeforeForceComputation` / `integrateAfterForceComputation`):
/// `v += F/m dt/2; x += v dt; F = F(x, v*); v += F/m dt/2`. They differ only in the velocity
/// `v*` that velocity-dependent (dissipative) forces see. [`Integrator::SymplecticEuler`]
/// is first order, [`Integrator::ForestRuth`] fourth order (for smooth forces).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Dissipative forces see the predicted end-of-step velocity `v* = v(t) + dt F(t)/m`
    /// (Groot & Warren's modified velocity Verlet with lambda = 1). This removes the first
    /// order error the half-step velocity causes in the dashpot: at dt = t_c/50 the
    /// restitution error of a linear spring-dashpot drops from up to 0.5 % to 0.03 %.
    #[default]
    VelocityVerlet,
    /// Dissipative forces see the half-step velocity `v* = v(t + dt/2)`, exactly as
    /// MercuryDPM and LAMMPS do. Use it to reproduce their numbers.
    VelocityVerletHalfStep,
    /// Symplectic (semi-implicit) Euler: `v += F(x, v)/m dt; x += v dt`. First order, one
    /// force evaluation per step; the cheapest scheme, shown for comparison.
    SymplecticEuler,
    /// Forest & Ruth's (1990) fourth-order symplectic scheme (Yoshida's triple jump): three
    /// velocity Verlet sub-steps of `w1 dt, w0 dt, w1 dt` with `w1 = 1/(2 - 2^(1/3))`,
    /// `w0 = 1 - 2 w1` (negative). Three force evaluations per step. Dissipative forces see
    /// the half-step velocity (the sub-step must be time-symmetric for the composition to
    /// gain order). Chosen over Gear's predictor-corrector because it reuses the velocity
    /// Verlet pass, stores no extra derivatives and stays symplectic.
    ForestRuth,
}

/// Forest & Ruth's sub-step weights `[w1, w0, w1]`.
pub(crate) fn forest_ruth_weights() -> [f64; 3] {
    let w1 = 1.0 / (2.0 - 2f64.cbrt());
    [w1, 1.0 - 2.0 * w1, w1]
}

impl Integrator {
    /// Every integrator.
    pub const ALL: [Self; 4] =
        [Self::VelocityVerlet, Self::VelocityVerletHalfStep, Self::SymplecticEuler, Self::ForestRuth];

    /// Name used in files and logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::VelocityVerlet => "VelocityVerlet",
            Self::VelocityVerletHalfStep => "VelocityVerletHalfStep",
            Self::SymplecticEuler => "SymplecticEuler",
            Self::ForestRuth => "ForestRuth",
        }
    }

    /// Parses [`Integrator::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|i| i.name() == s)
    }

    /// Force evaluations per time step.
    pub fn force_evaluations(self) -> u32 {
        match self {
            Self::ForestRuth => 3,
            _ => 1,
        }
    }

    /// Order of accuracy for smooth forces.
    pub fn order(self) -> u32 {
        match self {
            Self::SymplecticEuler => 1,
            Self::ForestRuth => 4,
            _ => 2,
        }
    }

    /// Measured stability limits: `(restitution, largest stable dt/t_c)` of an isolated
    /// linear contact, `t_c = pi / sqrt(k/m* - (gamma/2m*)^2)`, from the stability sweep
    /// (`cargo xtask chart`, table `stability_limits.csv`: a resting contact, dt/t_c raised
    /// in steps of 0.0005 until the oscillation grows 100-fold). Undamped Hertz, with `t_c =
    /// pi sqrt(m*/k_t)` at the tangent stiffness, measures the same as the undamped linear
    /// contact (Forest-Ruth: 0.5115, above it); damped Hertz measures above the linear
    /// values of the same e (velocity Verlet: 0.4340 at e = 0.5, 0.2505 at e = 0.1; every
    /// integrator checked by `cargo xtask cases stability_limits`), so this table holds for
    /// it too. Closed form without damping: both Verlet
    /// schemes and symplectic Euler `omega dt < 2` (`dt/t_c < 2/pi = 0.6366`), Forest-Ruth
    /// `omega dt < 1.5734` (0.5008). The dashpot lowers the limit, most for velocity Verlet
    /// with the predicted velocity (the dashpot then acts on an extrapolated velocity).
    pub fn stability_table(self) -> [(f64, f64); 4] {
        match self {
            Self::VelocityVerlet => [(1.0, 0.6365), (0.5, 0.4090), (0.1, 0.1885), (0.01, E001_VV)],
            Self::VelocityVerletHalfStep | Self::SymplecticEuler => {
                [(1.0, 0.6365), (0.5, 0.5020), (0.1, 0.2930), (0.01, E001_HALF)]
            }
            Self::ForestRuth => [(1.0, 0.5005), (0.5, 0.5045), (0.1, 0.2215), (0.01, E001_FR)],
        }
    }

    /// The largest stable dt/t_c at restitution `e`: linear interpolation in `e` between the
    /// measured points of [`Self::stability_table`], the last value below e = 0.01 (taken as
    /// the limit of strong damping; not measured there).
    pub fn critical_ratio(self, restitution: f64) -> f64 {
        let t = self.stability_table();
        let e = restitution.clamp(0.0, 1.0);
        for w in t.windows(2) {
            let ((e0, r0), (e1, r1)) = (w[0], w[1]);
            if e <= e0 && e >= e1 {
                return r1 + (r0 - r1) * (e - e1) / (e0 - e1);
            }
        }
        t[t.len() - 1].1
    }
}

/// Measured critical dt/t_c at e = 0.01 (see [`Integrator::stability_table`]).
const E001_VV: f64 = 0.1000;
const E001_HALF: f64 = 0.1690;
const E001_FR: f64 = 0.1190;

/// Safety factor on [`Integrator::critical_ratio`]: a time step above
/// `STABILITY_SAFETY * critical_ratio(e) * t_c` is refused.
pub const STABILITY_SAFETY: f64 = 0.8;

/// What the fused drift pass measured, for the force computation that follows.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Prepared {
    /// Largest displacement since the last neighbour-list build (NaN if the list is stale).
    pub max_displacement: f64,
    /// Largest predicted contact speed.
    pub vmax: f64,
    /// The first particle (lowest index) whose velocity or position is not finite.
    pub non_finite: Option<usize>,
}

/// The per-particle arrays one drift task works on.
struct DriftChunk<'a> {
    start: usize,
    position: &'a mut [DVec3],
    velocity: &'a mut [DVec3],
    force: &'a [DVec3],
    orientation: &'a mut [DQuat],
    angular_velocity: &'a mut [DVec3],
    torque: &'a [DVec3],
    contact_velocity: &'a mut [DVec3],
    contact_angular_velocity: &'a mut [DVec3],
}

/// What a drift task needs to read.
struct DriftCtx<'a> {
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    ref_pos: &'a [DVec3],
    dt: f64,
    /// Kick time: `dt / 2` (velocity Verlet) or `dt` (symplectic Euler).
    kick: f64,
    rotation: bool,
    /// Turn the orientations (rotation integrated and [`Simulation::orientation_tracking`]).
    orientation: bool,
    predicted: bool,
    periodicity: &'a Periodicity,
}

/// Result of one drift task: maxima and the particles it wrapped.
struct DriftOut {
    max_disp2: f64,
    vmax2: f64,
    lo: DVec3,
    hi: DVec3,
    wrapped: Vec<(usize, [i8; 3])>,
    non_finite: Option<usize>,
}

/// Half kick, drift, periodic wrap, predicted contact velocities, largest displacement and
/// speed: one pass over the particles. The old forces stay (a hook may still invalidate
/// the prediction, which is then recomputed from them).
#[inline(always)]
fn drift_chunk(c: &DriftCtx, ch: DriftChunk) -> DriftOut {
    let half = c.kick;
    let (mut max_disp2, mut vmax2, mut wrapped) = (0.0f64, 0.0f64, Vec::new());
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    let mut non_finite = None;
    let periodic = c.periodicity.any();
    for e in 0..ch.position.len() {
        let i = ch.start + e;
        let im = c.inv_mass[i];
        let kick = ch.force[e] * (im * half);
        let mut v = ch.velocity[e] + kick;
        let mut x = ch.position[e] + v * c.dt;
        let mut shift = DVec3::ZERO;
        if periodic {
            let per = c.periodicity;
            let outside = (0..3).any(|a| per.periodic[a] && (x[a] < per.min[a] || x[a] >= per.max[a]));
            if outside {
                let w = per.wrap(&mut x, &mut v);
                if w != [0, 0, 0] {
                    shift = per.shift(encode_image(w));
                    wrapped.push((i, w));
                }
            }
        }
        ch.velocity[e] = v;
        ch.position[e] = x;
        if im != 0.0 {
            // Fixed particles (no inverse mass) never escape.
            lo = lo.min(x);
            hi = hi.max(x);
        }
        let vc = if c.predicted { v + kick } else { v };
        ch.contact_velocity[e] = vc;
        let speed2 = vc.length_squared();
        vmax2 = vmax2.max(speed2);
        // `max` ignores NaN: a non-finite speed or position is recorded on its own (one
        // comparison; the branch is almost never taken).
        if !(speed2 + x.x + x.y + x.z).is_finite() && non_finite.is_none() {
            non_finite = Some(i);
        }
        if let Some(r) = c.ref_pos.get(i) {
            max_disp2 = max_disp2.max(x.distance_squared(*r - shift));
        }
        if c.rotation {
            let ii = c.inv_inertia[i];
            let spin = ch.torque[e] * (ii * half);
            let w = ch.angular_velocity[e] + spin;
            ch.angular_velocity[e] = w;
            if c.orientation && w != DVec3::ZERO {
                ch.orientation[e] = renormalize(rotation(w * c.dt) * ch.orientation[e]);
            }
            ch.contact_angular_velocity[e] = if c.predicted { w + spin } else { w };
        }
    }
    DriftOut { max_disp2, vmax2, lo, hi, wrapped, non_finite }
}

/// [`drift_chunk`] for a 2D scene (MercuryDPM's `Mercury2D`): kick, drift, wrap, predicted
/// velocity and maxima over x and y only, and one rotational degree of freedom (`omega_z`
/// from `torque_z`, the orientation turned about z). The z components of positions,
/// velocities and spins are left untouched (zero: see [`Simulation::check_planar`]), so
/// files and observers are unchanged. Every x and y value is the one [`drift_chunk`]
/// computes for the same particles (it adds only zero z terms), so the two passes agree to
/// the last bit on a planar scene; this one leaves out the z arithmetic.
#[inline(always)]
fn drift_chunk_planar(c: &DriftCtx, ch: DriftChunk) -> DriftOut {
    let half = c.kick;
    let dt = c.dt;
    let (mut max_disp2, mut vmax2, mut wrapped) = (0.0f64, 0.0f64, Vec::new());
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    let mut non_finite = None;
    let periodic = c.periodicity.any();
    for e in 0..ch.position.len() {
        let i = ch.start + e;
        let im = c.inv_mass[i];
        let f = ch.force[e];
        let s = im * half;
        let (kx, ky) = (f.x * s, f.y * s);
        let (v0, x0) = (ch.velocity[e], ch.position[e]);
        let (mut vx, mut vy) = (v0.x + kx, v0.y + ky);
        let (mut xx, mut xy) = (x0.x + vx * dt, x0.y + vy * dt);
        let (mut sx, mut sy) = (0.0, 0.0);
        if periodic {
            let per = c.periodicity;
            let outside = (per.periodic[0] && (xx < per.min[0] || xx >= per.max[0]))
                || (per.periodic[1] && (xy < per.min[1] || xy >= per.max[1]));
            if outside {
                let (mut x, mut v) = (DVec3::new(xx, xy, x0.z), DVec3::new(vx, vy, v0.z));
                let w = per.wrap(&mut x, &mut v);
                (xx, xy, vx, vy) = (x.x, x.y, v.x, v.y);
                if w != [0, 0, 0] {
                    let shift = per.shift(encode_image(w));
                    (sx, sy) = (shift.x, shift.y);
                    wrapped.push((i, w));
                }
            }
        }
        ch.velocity[e].x = vx;
        ch.velocity[e].y = vy;
        ch.position[e].x = xx;
        ch.position[e].y = xy;
        if im != 0.0 {
            lo = lo.min(DVec3::new(xx, xy, x0.z));
            hi = hi.max(DVec3::new(xx, xy, x0.z));
        }
        let (vcx, vcy) = if c.predicted { (vx + kx, vy + ky) } else { (vx, vy) };
        ch.contact_velocity[e] = DVec3::new(vcx, vcy, v0.z);
        let speed2 = vcx * vcx + vcy * vcy;
        vmax2 = vmax2.max(speed2);
        if !(speed2 + xx + xy).is_finite() && non_finite.is_none() {
            non_finite = Some(i);
        }
        if let Some(r) = c.ref_pos.get(i) {
            let (dx, dy) = (xx - (r.x - sx), xy - (r.y - sy));
            max_disp2 = max_disp2.max(dx * dx + dy * dy);
        }
        if c.rotation {
            let spin = ch.torque[e].z * (c.inv_inertia[i] * half);
            let w0 = ch.angular_velocity[e];
            let wz = w0.z + spin;
            ch.angular_velocity[e].z = wz;
            if c.orientation && wz != 0.0 {
                ch.orientation[e] = renormalize(rotate_about_z(wz * dt, ch.orientation[e]));
            }
            ch.contact_angular_velocity[e] = DVec3::new(w0.x, w0.y, if c.predicted { wz + spin } else { wz });
        }
    }
    DriftOut { max_disp2, vmax2, lo, hi, wrapped, non_finite }
}

impl Simulation {
    /// First half of a velocity Verlet step: half kick, then drift, fused with everything
    /// the force computation needs from the particles (see [`drift_chunk`]). Walls with a
    /// prescribed motion move.
    pub(crate) fn integrate_before_force(&mut self) {
        let dt = self.dt;
        for wall in &mut self.walls {
            wall.advance(dt);
        }
        let lx = self.periodicity.lengths().x;
        if let Some(le) = &mut self.periodicity.lees_edwards {
            le.shift += le.velocity * dt;
            if le.shift >= lx {
                le.shift -= lx;
                self.list.on_lees_edwards_wrap(1);
            } else if le.shift < 0.0 {
                le.shift += lx;
                self.list.on_lees_edwards_wrap(-1);
            }
        }
        let n = self.particles.len();
        let rotation = self.rotation_active;
        self.contact_velocity.resize(n, DVec3::ZERO);
        if rotation {
            self.contact_angular_velocity.resize(n, DVec3::ZERO);
        } else {
            self.contact_angular_velocity.clear();
        }
        let list_fresh = self.list.valid && self.list.ref_pos.len() == n;
        let p = &mut self.particles;
        let ctx = DriftCtx {
            inv_mass: &p.inv_mass,
            inv_inertia: &p.inv_inertia,
            ref_pos: if list_fresh { &self.list.ref_pos } else { &[] },
            dt,
            kick: if self.integrator == Integrator::SymplecticEuler { dt } else { 0.5 * dt },
            rotation,
            orientation: rotation && self.orientation_tracking,
            predicted: self.integrator == Integrator::VelocityVerlet,
            periodicity: &self.periodicity,
        };
        let chunk = if parallel(n) { PARTICLE_CHUNK } else { n.max(1) };
        let n_chunks = n.div_ceil(chunk);
        let cw: &mut [DVec3] = &mut self.contact_angular_velocity;
        // The dimension is hoisted out of the loops: each pass is its own monomorphic loop,
        // compiled with AVX2 where the CPU has it.
        let planar = self.system_dim == Dimension::Two;
        let pass = |ctx: &DriftCtx, ch: DriftChunk| {
            crate::simd::with_avx2(
                #[inline(always)]
                || if planar { drift_chunk_planar(ctx, ch) } else { drift_chunk(ctx, ch) },
            )
        };
        let (one, many): (Option<DriftOut>, Vec<DriftOut>) = if n_chunks == 1 {
            // One task (a small system or one thread): the whole arrays, without the piece
            // and result vectors (an allocation each per step, which cost a one-particle scene
            // 20 % of its instructions per step, measured with callgrind).
            let whole = DriftChunk {
                start: 0,
                position: &mut p.position,
                velocity: &mut p.velocity,
                force: &p.force,
                orientation: &mut p.orientation,
                angular_velocity: &mut p.angular_velocity,
                torque: &p.torque,
                contact_velocity: &mut self.contact_velocity,
                contact_angular_velocity: cw,
            };
            (Some(pass(&ctx, whole)), Vec::new())
        } else {
            let chunks: Vec<DriftChunk> = split_pieces(&mut p.position, n_chunks, chunk)
                .into_iter()
                .zip(split_pieces(&mut p.velocity, n_chunks, chunk))
                .zip(split_chunks(&p.force, n_chunks, chunk))
                .zip(split_pieces(&mut p.orientation, n_chunks, chunk))
                .zip(split_pieces(&mut p.angular_velocity, n_chunks, chunk))
                .zip(split_chunks(&p.torque, n_chunks, chunk))
                .zip(split_pieces(&mut self.contact_velocity, n_chunks, chunk))
                .zip(split_pieces(cw, n_chunks, chunk))
                .enumerate()
                .map(|(c, (((((((position, velocity), force), orientation), angular_velocity), torque), cv), cw))| {
                    DriftChunk {
                        start: c * chunk,
                        position,
                        velocity,
                        force,
                        orientation,
                        angular_velocity,
                        torque,
                        contact_velocity: cv,
                        contact_angular_velocity: cw,
                    }
                })
                .collect();
            (None, chunks.into_par_iter().map(|ch| pass(&ctx, ch)).collect())
        };
        let outs = one.iter().chain(many.iter());
        let (mut max_disp2, mut vmax2) = (0.0f64, 0.0f64);
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        let mut non_finite = None;
        for o in outs.clone() {
            max_disp2 = max_disp2.max(o.max_disp2);
            vmax2 = vmax2.max(o.vmax2);
            lo = lo.min(o.lo);
            hi = hi.max(o.hi);
            non_finite = non_finite.or(o.non_finite);
        }
        self.drift_extent = Some((lo, hi));
        for o in outs {
            for &(i, w) in &o.wrapped {
                let shift = self.periodicity.shift(encode_image(w));
                self.list.on_wrap(i, w, shift);
            }
        }
        self.prepared = Some(Prepared {
            max_displacement: if list_fresh { max_disp2.sqrt() } else { f64::NAN },
            vmax: vmax2.sqrt(),
            non_finite,
        });
    }

    /// Second half kick (nothing for symplectic Euler, whose whole kick came first).
    pub(crate) fn integrate_after_force(&mut self) {
        if self.integrator == Integrator::SymplecticEuler {
            return;
        }
        let half = 0.5 * self.dt;
        let rotation = self.rotation_active;
        if self.system_dim == Dimension::Two {
            // `v_x`, `v_y` and `omega_z` only: the same values as the 3D kick, whose z terms
            // are zero.
            let kick = |(v, (f, im)): (&mut DVec3, (&DVec3, &f64))| {
                let s = *im * half;
                v.x += f.x * s;
                v.y += f.y * s;
            };
            let spin = |(w, (t, ii)): (&mut DVec3, (&DVec3, &f64))| w.z += t.z * (*ii * half);
            kick_all(&mut self.particles, rotation, kick, spin);
        } else {
            let kick = |(v, (f, im)): (&mut DVec3, (&DVec3, &f64))| *v += *f * (*im * half);
            kick_all(&mut self.particles, rotation, kick, kick);
        }
    }
}

/// One element of a kick: (velocity, (force, inverse mass)) or the rotational triple.
type KickItem<'a> = (&'a mut DVec3, (&'a DVec3, &'a f64));

/// Applies `kick` to every (velocity, force, inverse mass) and, when `rotation`, `spin` to
/// every (angular velocity, torque, inverse inertia); in parallel for large systems (each
/// element is independent, so the result does not depend on the thread count).
fn kick_all<K, S>(p: &mut Particles, rotation: bool, kick: K, spin: S)
where
    K: for<'a> Fn(KickItem<'a>) + Sync + Send,
    S: for<'a> Fn(KickItem<'a>) + Sync + Send,
{
    if parallel(p.len()) {
        p.velocity
            .par_iter_mut()
            .zip(p.force.par_iter().zip(p.inv_mass.par_iter()))
            .with_min_len(PARTICLE_CHUNK)
            .for_each(&kick);
        if rotation {
            p.angular_velocity
                .par_iter_mut()
                .zip(p.torque.par_iter().zip(p.inv_inertia.par_iter()))
                .with_min_len(PARTICLE_CHUNK)
                .for_each(&spin);
        }
    } else {
        p.velocity.iter_mut().zip(p.force.iter().zip(p.inv_mass.iter())).for_each(&kick);
        if rotation {
            p.angular_velocity.iter_mut().zip(p.torque.iter().zip(p.inv_inertia.iter())).for_each(&spin);
        }
    }
}

/// `rotation((0, 0, theta)) * q`, the orientation `q` turned by `theta` about z, with the
/// zero x and y terms of the rotation left out (the same values as the general product).
#[inline]
pub(crate) fn rotate_about_z(theta: f64, q: DQuat) -> DQuat {
    let h2 = 0.25 * (theta * theta);
    let (s, c) = if h2 < 1e-4 {
        let sinc = 1.0 - h2 * (1.0 / 6.0) * (1.0 - h2 * (1.0 / 20.0) * (1.0 - h2 * (1.0 / 42.0)));
        let cos = 1.0 - h2 * 0.5 * (1.0 - h2 * (1.0 / 12.0) * (1.0 - h2 * (1.0 / 30.0)));
        (theta * (0.5 * sinc), cos)
    } else {
        let r = DQuat::from_scaled_axis(DVec3::new(0.0, 0.0, theta));
        (r.z, r.w)
    };
    DQuat::from_xyzw(c * q.x - s * q.y, c * q.y + s * q.x, c * q.z + s * q.w, c * q.w - s * q.z)
}

/// Brings a quaternion that is unit to within rounding back to unit length with one Newton
/// step for `1/|q|` (`q (3 - |q|^2) / 2`): the error `|q|^2 - 1 = e` becomes `O(e^2)`, so
/// a product of unit quaternions stays unit to rounding, without the square root and
/// division of `normalize` (whose latency stalled the drift pass).
#[inline]
pub(crate) fn renormalize(q: DQuat) -> DQuat {
    q * (0.5 * (3.0 - q.length_squared()))
}

/// The unit quaternion of a rotation by the vector `theta` (angle `|theta|` about its
/// direction): `(sin(h) theta/|theta|, cos(h))` with `h = |theta|/2`. For the small angles of
/// a time step the series of `sin(h)/h` and `cos(h)` are exact to rounding (the first
/// omitted terms are below 1e-16 for h < 0.01) and avoid calling sin and cos.
#[inline]
pub(crate) fn rotation(theta: DVec3) -> DQuat {
    let h2 = 0.25 * theta.length_squared();
    if h2 < 1e-4 {
        // Multiplications by the rounded reciprocals: a division costs a dozen cycles of
        // latency; the series stays exact to rounding (the test below).
        let sinc = 1.0 - h2 * (1.0 / 6.0) * (1.0 - h2 * (1.0 / 20.0) * (1.0 - h2 * (1.0 / 42.0)));
        let cos = 1.0 - h2 * 0.5 * (1.0 - h2 * (1.0 / 12.0) * (1.0 - h2 * (1.0 / 30.0)));
        let v = theta * (0.5 * sinc);
        DQuat::from_xyzw(v.x, v.y, v.z, cos)
    } else {
        DQuat::from_scaled_axis(theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angle_rotation_matches_the_exact_one() {
        for &a in &[1e-12, 1e-8, 1e-5, 1e-3, 0.019, 0.021, 0.5] {
            let theta = DVec3::new(0.3, -0.5, 0.8).normalize() * a;
            let q = rotation(theta);
            let exact = DQuat::from_scaled_axis(theta);
            assert!((q.x - exact.x).abs() < 1e-17 && (q.w - exact.w).abs() < 2e-16, "angle {a}: {q} vs {exact}");
        }
    }

    #[test]
    fn renormalized_products_stay_unit_and_match_normalize() {
        // A million steps of a tumbling particle: the Newton renormalisation keeps |q| = 1
        // to rounding and agrees with the exact normalisation.
        let (mut q, mut exact) = (DQuat::IDENTITY, DQuat::IDENTITY);
        for k in 0..1_000_000u32 {
            let t = k as f64 * 1e-3;
            let theta = DVec3::new(t.sin(), (1.3 * t).cos(), 0.7) * 1e-3;
            q = renormalize(rotation(theta) * q);
            exact = (rotation(theta) * exact).normalize();
        }
        assert!((q.length() - 1.0).abs() < 1e-14, "|q| = {}", q.length());
        assert!((q - exact).length() < 1e-12, "{q} vs {exact}");
        // One step halves the digits of error: 1e-6 off unit becomes about 1e-12.
        let off = DQuat::from_xyzw(0.0, 0.0, 0.0, 1.0 + 1e-6);
        assert!((renormalize(off).length() - 1.0).abs() < 2e-12);
    }

    #[test]
    fn rotation_about_z_equals_the_general_product_and_stays_unit() {
        // The planar update is the general one with its zero terms left out: equal values,
        // on both sides of the small-angle series, for any orientation.
        let q0 = DQuat::from_xyzw(0.3, -0.2, 0.5, 0.78).normalize();
        for &a in &[0.0, 1e-12, -1e-8, 1e-5, -1e-3, 0.019, -0.021, 0.5, -2.0] {
            for q in [q0, DQuat::IDENTITY, DQuat::from_rotation_z(1.1)] {
                let general = rotation(DVec3::new(0.0, 0.0, a)) * q;
                assert_eq!(rotate_about_z(a, q), general, "angle {a}, q {q}");
            }
        }
        // A million steps of a disk spinning with a varying rate: unit to rounding, a
        // rotation about z whose angle is the sum of the steps' angles.
        let (mut q, mut angle, mut carry) = (DQuat::IDENTITY, 0.0f64, 0.0f64);
        for k in 0..1_000_000u32 {
            let theta = 1e-3 * (1.0 + (k as f64 * 1e-3).sin());
            q = renormalize(rotate_about_z(theta, q));
            // Compensated sum: the reference angle carries no rounding drift.
            let y = theta - carry;
            let t = angle + y;
            carry = (t - angle) - y;
            angle = t;
        }
        assert!((q.length() - 1.0).abs() < 1e-14, "|q| = {}", q.length());
        assert!(q.x == 0.0 && q.y == 0.0);
        let exact = DQuat::from_rotation_z(angle);
        assert!((q - exact).length() < 1e-9 || (q + exact).length() < 1e-9, "{q} vs {exact}");
    }
}
