//! The particle-particle pass: kernels (the general one and the specialised ones a scene
//! may qualify for) and the loops that run them on one or several threads.
//!
//! **Order.** One thread adds each pair's force to both particles as it goes, in list
//! order. Several threads write each pair's result to its own slot and then let every
//! particle sum its slots: first the entries where it is the second particle (ascending
//! entry), then those where it is the first. That is the same sequence of additions, so the
//! results are bit-identical for any thread count.

use glam::DVec3;
use mercury_contact::{
    ContactHistory, ContactInput, FrictionModel, LinearViscoelastic, NormalModel, SlidingFriction, SpeciesTable,
    TangentialModel, coulomb, rotate_into_plane,
};
use rayon::prelude::*;

use crate::forces::{KernelSettings, PARTICLE_CHUNK, effective_radius, normal_and_distance};
use crate::neighbors::{HistoryParts, PairList};
use crate::periodic::ImageTable;

/// Entries per parallel task (fixed: results never depend on it).
pub(crate) const PAIR_CHUNK: usize = 4096;

/// The kernel a scene's particle pairs need.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum KernelKind {
    /// Any combination of laws, through `PairLaw::compute`.
    General,
    /// Every pair: linear spring-dashpot, no friction, no adhesion (one law per species
    /// pair, row-major).
    Linear(Vec<LinearViscoelastic>),
    /// Every pair: linear spring-dashpot with Cundall-Strack sliding friction (a spring),
    /// no rolling, torsion or adhesion.
    LinearSliding(Vec<LinearViscoelastic>, Vec<SlidingFriction>),
}

impl KernelKind {
    /// Classifies the species table. The specialised kernels compute exactly what
    /// `PairLaw::compute` computes for these laws (same operations, same order), only without
    /// the parts the laws do not use.
    pub fn classify(table: &SpeciesTable) -> Self {
        let n = table.len();
        let mut linear = Vec::with_capacity(n * n);
        let mut sliding = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                let law = table.pair(a, b);
                let NormalModel::LinearViscoelastic(l) = law.normal else { return Self::General };
                if !matches!(law.adhesion, mercury_contact::AdhesionModel::None) || law.friction.spin_active() {
                    return Self::General;
                }
                match law.friction {
                    FrictionModel { tangential: TangentialModel::Sliding(s), .. } if s.active() => {
                        if s.stiffness <= 0.0 {
                            return Self::General;
                        }
                        sliding.push(s);
                        linear.push(l);
                    }
                    f if !f.is_active() => linear.push(l),
                    _ => return Self::General,
                }
            }
        }
        match sliding.len() {
            0 => Self::Linear(linear),
            s if s == n * n => Self::LinearSliding(linear, sliding),
            _ => Self::General,
        }
    }

    /// History parts the kernel reads and writes.
    pub fn history_parts(&self, table: &SpeciesTable) -> HistoryParts {
        match self {
            Self::Linear(_) => HistoryParts::default(),
            Self::LinearSliding(..) => HistoryParts { sliding: true, rest: false },
            Self::General => HistoryParts { sliding: false, rest: table.features().history },
        }
    }
}

/// What the kernels read.
pub(crate) struct PairCtx<'a> {
    pub pos: &'a [DVec3],
    pub radius: &'a [f64],
    pub inv_mass: &'a [f64],
    pub species: &'a [u32],
    pub fixed: &'a [bool],
    /// Velocities seen by dissipative forces (the predicted end-of-step velocities under the
    /// default integrator).
    pub vc: &'a [DVec3],
    pub wc: &'a [DVec3],
    pub images: ImageTable,
    /// Half-step velocities `v(t + dt/2)` (the particles' velocities during the force
    /// computation): they advance the springs, whose increment must be the displacement.
    pub vh: &'a [DVec3],
    pub wh: &'a [DVec3],
    pub table: &'a SpeciesTable,
    pub n_species: usize,
    /// Whether any particle is fixed (pairs of two fixed particles are skipped).
    pub any_fixed: bool,
    pub ks: KernelSettings,
}

/// What one pair contributes (its history is updated in place).
pub(crate) struct PairResult {
    pub normal_force: f64,
    pub tangential_force: DVec3,
    /// Force on `i` (`j` gets its negative).
    pub force: DVec3,
    pub torque_i: DVec3,
    pub torque_j: DVec3,
}

/// The history a kernel keeps per entry: nothing, the sliding spring, or everything.
pub(crate) trait Hist: Copy + Default + Send {
    fn load(h: &HistorySlices, k: usize) -> Self;
    fn store(self, h: &mut HistorySlicesMut, k: usize);
}

impl Hist for () {
    #[inline(always)]
    fn load(_: &HistorySlices, _: usize) -> Self {}
    #[inline(always)]
    fn store(self, _: &mut HistorySlicesMut, _: usize) {}
}

impl Hist for DVec3 {
    #[inline(always)]
    fn load(h: &HistorySlices, k: usize) -> Self {
        h.sliding[k]
    }
    #[inline(always)]
    fn store(self, h: &mut HistorySlicesMut, k: usize) {
        h.sliding[k] = self;
    }
}

impl Hist for ContactHistory {
    #[inline(always)]
    fn load(h: &HistorySlices, k: usize) -> Self {
        let mut c = ContactHistory::default();
        if let Some(s) = h.sliding.get(k) {
            c.sliding = *s;
        }
        if !h.rolling.is_empty() {
            c.rolling = h.rolling[k];
            c.torsion = h.torsion[k];
            c.max_overlap = h.max_overlap[k];
            c.bonded = h.bonded[k];
        }
        c
    }
    #[inline(always)]
    fn store(self, h: &mut HistorySlicesMut, k: usize) {
        if let Some(s) = h.sliding.get_mut(k) {
            *s = self.sliding;
        }
        if !h.rolling.is_empty() {
            h.rolling[k] = self.rolling;
            h.torsion[k] = self.torsion;
            h.max_overlap[k] = self.max_overlap;
            h.bonded[k] = self.bonded;
        }
    }
}

/// Read views of the history arrays (empty for parts not stored).
pub(crate) struct HistorySlices<'a> {
    sliding: &'a [DVec3],
    rolling: &'a [DVec3],
    torsion: &'a [DVec3],
    max_overlap: &'a [f64],
    bonded: &'a [bool],
}

/// Write views of the history arrays (whole arrays or one parallel task's piece).
pub(crate) struct HistorySlicesMut<'a> {
    sliding: &'a mut [DVec3],
    rolling: &'a mut [DVec3],
    torsion: &'a mut [DVec3],
    max_overlap: &'a mut [f64],
    bonded: &'a mut [bool],
}

impl HistorySlicesMut<'_> {
    #[inline(always)]
    fn view(&self) -> HistorySlices<'_> {
        HistorySlices {
            sliding: self.sliding,
            rolling: self.rolling,
            torsion: self.torsion,
            max_overlap: self.max_overlap,
            bonded: self.bonded,
        }
    }
}

/// The geometry and relative motion of a candidate pair, or `None` if it is out of reach.
struct Kinematics {
    normal: DVec3,
    overlap: f64,
    a_i: f64,
    a_j: f64,
    v_rel: DVec3,
    v_n: f64,
}

/// `PLANAR` (a 2D scene): distance, normal and relative velocity over x and y, spins about
/// z; the z components are zero. The values are those of the 3D formulas, whose z terms are
/// zero in a planar scene.
#[inline(always)]
fn kinematics<const PLANAR: bool>(c: &PairCtx, i: usize, j: usize, code: u8) -> Option<Kinematics> {
    if c.any_fixed && c.fixed[i] && c.fixed[j] {
        return None;
    }
    let (pi, pj, shift) = (c.pos[i], c.pos[j], c.images.shift[code as usize]);
    let (d, dist2) = if PLANAR {
        let (dx, dy) = (pi.x - (pj.x + shift.x), pi.y - (pj.y + shift.y));
        (DVec3::new(dx, dy, 0.0), dx * dx + dy * dy)
    } else {
        let d = pi - (pj + shift);
        (d, d.length_squared())
    };
    let rsum = c.radius[i] + c.radius[j];
    let cut = rsum + c.ks.reach;
    if dist2 >= cut * cut {
        return None;
    }
    let (normal, dist) = normal_and_distance(d, dist2);
    let overlap = rsum - dist;
    let (a_i, a_j) = (c.radius[i] - 0.5 * overlap, c.radius[j] - 0.5 * overlap);
    let v_rel = relative_velocity::<PLANAR>(c, c.vc, c.wc, i, j, code, a_i, a_j, normal);
    let v_n = if PLANAR { v_rel.x * normal.x + v_rel.y * normal.y } else { v_rel.dot(normal) };
    Some(Kinematics { normal, overlap, a_i, a_j, v_rel, v_n })
}

/// `v_i - v_j - (w_i a_i + w_j a_j) x n` (spins only when rotation is integrated); in 2D
/// over x and y with spins about z.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn relative_velocity<const PLANAR: bool>(
    c: &PairCtx,
    v: &[DVec3],
    w: &[DVec3],
    i: usize,
    j: usize,
    code: u8,
    a_i: f64,
    a_j: f64,
    normal: DVec3,
) -> DVec3 {
    let (vi, vj, vimg) = (v[i], v[j], c.images.velocity[code as usize]);
    if PLANAR {
        let (mut x, mut y) = (vi.x - vj.x - vimg.x, vi.y - vj.y - vimg.y);
        if c.ks.rotation {
            let s = w[i].z * a_i + w[j].z * a_j;
            x += normal.y * s;
            y -= s * normal.x;
        }
        DVec3::new(x, y, 0.0)
    } else {
        let mut v_rel = vi - vj - vimg;
        if c.ks.rotation {
            v_rel -= (w[i] * a_i + w[j] * a_j).cross(normal);
        }
        v_rel
    }
}

/// The tangential relative velocity at the contact point from the half-step velocities: the
/// rate at which the contact points slide past each other over the step, which advances the
/// springs (the same operations as [`kinematics`] on `vh`, `wh`).
#[inline(always)]
fn spring_velocity<const PLANAR: bool>(c: &PairCtx, i: usize, j: usize, code: u8, k: &Kinematics) -> DVec3 {
    let v = relative_velocity::<PLANAR>(c, c.vh, c.wh, i, j, code, k.a_i, k.a_j, k.normal);
    if PLANAR {
        let vn = v.x * k.normal.x + v.y * k.normal.y;
        DVec3::new(v.x - k.normal.x * vn, v.y - k.normal.y * vn, 0.0)
    } else {
        v - k.normal * v.dot(k.normal)
    }
}

#[inline(always)]
fn finish(
    k: &Kinematics,
    normal_force: f64,
    tangential_force: DVec3,
    torque: DVec3,
    rotation: bool,
) -> Option<PairResult> {
    if normal_force == 0.0 && tangential_force == DVec3::ZERO && torque == DVec3::ZERO && k.overlap <= 0.0 {
        return None;
    }
    let force = k.normal * normal_force + tangential_force;
    let (torque_i, torque_j) = if rotation {
        let nxt = k.normal.cross(tangential_force);
        (torque - nxt * k.a_i, -torque - nxt * k.a_j)
    } else {
        (DVec3::ZERO, DVec3::ZERO)
    };
    Some(PairResult { normal_force, tangential_force, force, torque_i, torque_j })
}

/// Any laws: `PairLaw::compute`.
#[inline(always)]
pub(crate) fn general_kernel<const PLANAR: bool>(
    c: &PairCtx,
    i: usize,
    j: usize,
    code: u8,
    hist: &mut ContactHistory,
) -> Option<PairResult> {
    let k = kinematics::<PLANAR>(c, i, j, code)?;
    let law = c.table.pair(c.species[i] as usize, c.species[j] as usize);
    let w_rel = if c.ks.rotation { c.wc[i] - c.wc[j] } else { DVec3::ZERO };
    let w_spring = if c.ks.rotation { c.wh[i] - c.wh[j] } else { DVec3::ZERO };
    // Only friction laws read it (a frictionless scene has no tangential or spin features).
    let v_spring =
        if c.ks.features.needs_rotation() { spring_velocity::<PLANAR>(c, i, j, code, &k) } else { DVec3::ZERO };
    let input = ContactInput {
        overlap: k.overlap,
        normal: k.normal,
        normal_velocity: k.v_n,
        tangential_velocity: k.v_rel - k.normal * k.v_n,
        angular_velocity: w_rel,
        spring_velocity: v_spring,
        spring_angular_velocity: w_spring,
        radius: effective_radius(c.radius[i], c.radius[j]),
        mass: 1.0 / (c.inv_mass[i] + c.inv_mass[j]),
        dt: c.ks.dt,
        window: c.ks.window,
    };
    let out = law.compute(&input, hist);
    finish(&k, out.normal_force, out.tangential_force, out.torque, c.ks.rotation)
}

#[inline(always)]
fn linear_normal_force(l: &LinearViscoelastic, k: &Kinematics, ks: &KernelSettings) -> f64 {
    if ks.window {
        l.window_force(k.overlap, k.v_n, ks.dt)
    } else if k.overlap > 0.0 {
        l.force(k.overlap, k.v_n)
    } else {
        0.0
    }
}

/// Linear spring-dashpot, nothing else.
#[inline(always)]
pub(crate) fn linear_kernel<const PLANAR: bool>(
    c: &PairCtx,
    laws: &[LinearViscoelastic],
    i: usize,
    j: usize,
    code: u8,
    _: &mut (),
) -> Option<PairResult> {
    let k = kinematics::<PLANAR>(c, i, j, code)?;
    let l = &laws[c.species[i] as usize * c.n_species + c.species[j] as usize];
    let f = linear_normal_force(l, &k, &c.ks);
    finish(&k, f, DVec3::ZERO, DVec3::ZERO, c.ks.rotation)
}

/// Linear spring-dashpot with Cundall-Strack sliding friction.
#[inline(always)]
pub(crate) fn linear_sliding_kernel<const PLANAR: bool>(
    c: &PairCtx,
    normal: &[LinearViscoelastic],
    sliding: &[SlidingFriction],
    i: usize,
    j: usize,
    code: u8,
    spring: &mut DVec3,
) -> Option<PairResult> {
    let k = kinematics::<PLANAR>(c, i, j, code)?;
    let p = c.species[i] as usize * c.n_species + c.species[j] as usize;
    let (l, s) = (&normal[p], &sliding[p]);
    let f = linear_normal_force(l, &k, &c.ks);
    let fn_abs = f.abs();
    let mut ft = DVec3::ZERO;
    if fn_abs != 0.0 {
        let v_t = k.v_rel - k.normal * k.v_n;
        *spring = rotate_into_plane(*spring, k.normal);
        ft = coulomb(
            spring,
            spring_velocity::<PLANAR>(c, i, j, code, &k),
            v_t,
            s.stiffness,
            s.dissipation,
            s.friction_coefficient_static,
            s.friction_coefficient,
            fn_abs,
            c.ks.dt,
        );
    }
    finish(&k, f, ft, DVec3::ZERO, c.ks.rotation)
}

/// Runs `kernel` over every entry on one thread, adding forces as it goes.
pub(crate) fn run_serial<H, K>(list: &mut PairList, force: &mut [DVec3], torque: &mut [DVec3], c: &PairCtx, kernel: K)
where
    H: Hist,
    K: Fn(&PairCtx, usize, usize, u8, &mut H) -> Option<PairResult>,
{
    let keep_tan = !list.tangential_force.is_empty();
    let rotation = c.ks.rotation;
    let hs = &mut list.history;
    let mut hist = HistorySlicesMut {
        sliding: &mut hs.sliding,
        rolling: &mut hs.rolling,
        torsion: &mut hs.torsion,
        max_overlap: &mut hs.max_overlap,
        bonded: &mut hs.bonded,
    };
    let (li, lj, limage) = (&list.i, &list.j, &list.image);
    for k in 0..li.len() {
        let (i, j) = (li[k] as usize, lj[k] as usize);
        let mut h = H::load(&hist.view(), k);
        match kernel(c, i, j, limage[k], &mut h) {
            Some(r) => {
                list.active[k] = true;
                list.normal_force[k] = r.normal_force;
                if keep_tan {
                    list.tangential_force[k] = r.tangential_force;
                }
                h.store(&mut hist, k);
                force[i] += r.force;
                force[j] -= r.force;
                if rotation {
                    torque[i] += r.torque_i;
                    torque[j] += r.torque_j;
                }
            }
            None => {
                if list.active[k] {
                    list.active[k] = false;
                    H::default().store(&mut hist, k);
                }
            }
        }
    }
}

/// Runs `kernel` over every entry on the rayon pool, then gathers (see the module docs).
pub(crate) fn run_parallel<H, K>(list: &mut PairList, force: &mut [DVec3], torque: &mut [DVec3], c: &PairCtx, kernel: K)
where
    H: Hist,
    K: Fn(&PairCtx, usize, usize, u8, &mut H) -> Option<PairResult> + Sync,
{
    let m = list.i.len();
    let rotation = c.ks.rotation;
    let keep_tan = !list.tangential_force.is_empty();
    list.slot_force.resize(m, DVec3::ZERO);
    if rotation {
        list.slot_torque_i.resize(m, DVec3::ZERO);
        list.slot_torque_j.resize(m, DVec3::ZERO);
    }
    {
        let (li, lj, limage) = (&list.i, &list.j, &list.image);
        let n_chunks = m.div_ceil(PAIR_CHUNK);
        let h = &mut list.history;
        let chunks: Vec<_> = pieces(&mut list.active, n_chunks)
            .into_iter()
            .zip(pieces(&mut list.normal_force, n_chunks))
            .zip(pieces(&mut list.tangential_force, n_chunks))
            .zip(pieces(&mut h.sliding, n_chunks))
            .zip(pieces(&mut h.rolling, n_chunks))
            .zip(pieces(&mut h.torsion, n_chunks))
            .zip(pieces(&mut h.max_overlap, n_chunks))
            .zip(pieces(&mut h.bonded, n_chunks))
            .zip(pieces(&mut list.slot_force, n_chunks))
            .zip(pieces(&mut list.slot_torque_i, n_chunks))
            .zip(pieces(&mut list.slot_torque_j, n_chunks))
            .enumerate()
            .collect();
        chunks.into_par_iter().for_each(|(ci, ((((((((((act, nf), tf), sl), ro), to), mo), bo), sf), ti), tj))| {
            let mut hist = HistorySlicesMut { sliding: sl, rolling: ro, torsion: to, max_overlap: mo, bonded: bo };
            for e in 0..act.len() {
                let k = ci * PAIR_CHUNK + e;
                let (i, j) = (li[k] as usize, lj[k] as usize);
                let mut h = H::load(&hist.view(), e);
                match kernel(c, i, j, limage[k], &mut h) {
                    Some(r) => {
                        act[e] = true;
                        nf[e] = r.normal_force;
                        if keep_tan {
                            tf[e] = r.tangential_force;
                        }
                        h.store(&mut hist, e);
                        sf[e] = r.force;
                        if rotation {
                            ti[e] = r.torque_i;
                            tj[e] = r.torque_j;
                        }
                    }
                    None => {
                        if act[e] {
                            act[e] = false;
                            H::default().store(&mut hist, e);
                        }
                    }
                }
            }
        });
    }
    gather_slots(list, force, torque, rotation);
}

/// Sums every particle's slots in the serial order (see the module docs).
pub(crate) fn gather_slots(list: &PairList, force: &mut [DVec3], torque: &mut [DVec3], rotation: bool) {
    let (active, slot_f, slot_ti, slot_tj) = (&list.active, &list.slot_force, &list.slot_torque_i, &list.slot_torque_j);
    let (row_start, col_start, col_idx) = (&list.row_start, &list.col_start, &list.col_idx);
    force.par_chunks_mut(PARTICLE_CHUNK).zip(torque.par_chunks_mut(PARTICLE_CHUNK)).enumerate().for_each(
        |(ci, (fs, ts))| {
            for (e, (f, t)) in fs.iter_mut().zip(ts.iter_mut()).enumerate() {
                let o = ci * PARTICLE_CHUNK + e;
                for &k in &col_idx[col_start[o] as usize..col_start[o + 1] as usize] {
                    let k = k as usize;
                    if active[k] {
                        *f -= slot_f[k];
                        if rotation {
                            *t += slot_tj[k];
                        }
                    }
                }
                for k in row_start[o] as usize..row_start[o + 1] as usize {
                    if active[k] {
                        *f += slot_f[k];
                        if rotation {
                            *t += slot_ti[k];
                        }
                    }
                }
            }
        },
    );
}
/// Splits `s` into `n_chunks` pieces of [`PAIR_CHUNK`] (an empty slice gives empty pieces:
/// arrays a scene does not need stay empty).
pub(crate) fn pieces<T>(mut s: &mut [T], n_chunks: usize) -> Vec<&mut [T]> {
    let mut out = Vec::with_capacity(n_chunks);
    for _ in 0..n_chunks {
        let (a, b) = s.split_at_mut(PAIR_CHUNK.min(s.len()));
        out.push(a);
        s = b;
    }
    out
}
