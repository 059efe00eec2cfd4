//! The particle-particle pass: one kernel for every contact law, generic over the number
//! type ([`Real`]): `f64` (one contact at a time) or [`Lanes`] of 4 or 8 contacts side by side
//! (the vectorised path, see [`crate::simd`]). The kernel gathers the contact candidates that
//! are within reach into groups of lanes, computes their kinematics (written once, here) and
//! their forces with the laws' formulas (written once, [`PairLaw::forces`]), and scatters the
//! results in list order. Every lane computes exactly what `f64` computes for its contact, so
//! results do not depend on the lane width.
//!
//! **Laws per lane.** When every species pair has the same law (one species, or identical
//! ones) the law is splatted into the lanes once per pass. Otherwise each group gathers its
//! lanes' laws; a group whose lanes have laws of different kinds is computed lane by lane on
//! `f64` (the same formulas, hence the same bits).
//!
//! **Order.** One thread adds each pair's force to both particles as it goes, in list
//! order. Several threads write each pair's result to its own slot and then let every
//! particle sum its slots: first the entries where it is the second particle (ascending
//! entry), then those where it is the first. That is the same sequence of additions, so the
//! results are bit-identical for any thread count.

use glam::DVec3;
use mercury_contact::{ContactHistory, Forces, Kinematics, MAX_LANES, Mask, PairLaw, Real, SpeciesTable, Springs, V3};
use rayon::prelude::*;

use crate::forces::{KernelSettings, PARTICLE_CHUNK};
use crate::periodic::ImageTable;

/// Entries per parallel task (fixed: results never depend on it).
pub(crate) const PAIR_CHUNK: usize = 4096;

/// What the kernel reads.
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
    /// The law of every pair, when they all share one.
    pub uniform: Option<PairLaw>,
    /// Whether any particle is fixed (pairs of two fixed particles are skipped).
    pub any_fixed: bool,
    pub ks: KernelSettings,
}

/// The per-entry state a run reads and writes (the whole list, or one parallel task's piece
/// starting at entry `offset`). History parts no law uses are empty slices.
pub(crate) struct EntryState<'a> {
    pub offset: usize,
    pub active: &'a mut [bool],
    pub normal_force: &'a mut [f64],
    pub tangential_force: &'a mut [DVec3],
    pub sliding: &'a mut [DVec3],
    pub rolling: &'a mut [DVec3],
    pub torsion: &'a mut [DVec3],
    pub max_overlap: &'a mut [f64],
    pub bonded: &'a mut [bool],
}

impl EntryState<'_> {
    /// Entry `r` (relative) is out of reach or exerts nothing: inactive, history dropped.
    #[inline(always)]
    fn deactivate(&mut self, r: usize) {
        if self.active[r] {
            self.active[r] = false;
            self.store_history(r, &ContactHistory::default());
        }
    }

    /// The history of a group of lanes (parts not stored are zero).
    #[inline(always)]
    fn load_springs<R: Real>(&self, lanes: &[Lane; MAX_LANES]) -> Springs<R> {
        let mut s = Springs::<R>::default();
        if !self.sliding.is_empty() {
            s.sliding = V3::from_fn(|l| self.sliding[lanes[l].r]);
        }
        if !self.rolling.is_empty() {
            s.rolling = V3::from_fn(|l| self.rolling[lanes[l].r]);
        }
        if !self.torsion.is_empty() {
            s.torsion = V3::from_fn(|l| self.torsion[lanes[l].r]);
        }
        if !self.max_overlap.is_empty() {
            s.max_overlap = R::from_fn(|l| self.max_overlap[lanes[l].r]);
        }
        if !self.bonded.is_empty() {
            s.bonded = <R::Bool as Mask>::from_fn(|l| self.bonded[lanes[l].r]);
        }
        s
    }

    /// Stores lane `l` of `s` into entry `r` (the parts stored).
    #[inline(always)]
    fn store_springs<R: Real>(&mut self, r: usize, s: &Springs<R>, l: usize) {
        if !self.sliding.is_empty() {
            self.sliding[r] = s.sliding.lane(l);
        }
        if !self.rolling.is_empty() {
            self.rolling[r] = s.rolling.lane(l);
        }
        if !self.torsion.is_empty() {
            self.torsion[r] = s.torsion.lane(l);
        }
        if !self.max_overlap.is_empty() {
            self.max_overlap[r] = s.max_overlap.lane(l);
        }
        if !self.bonded.is_empty() {
            self.bonded[r] = s.bonded.lane(l);
        }
    }

    #[inline(always)]
    fn store_history(&mut self, r: usize, h: &ContactHistory) {
        if let Some(s) = self.sliding.get_mut(r) {
            *s = h.sliding;
        }
        if let Some(s) = self.rolling.get_mut(r) {
            *s = h.rolling;
        }
        if let Some(s) = self.torsion.get_mut(r) {
            *s = h.torsion;
        }
        if let Some(s) = self.max_overlap.get_mut(r) {
            *s = h.max_overlap;
        }
        if let Some(s) = self.bonded.get_mut(r) {
            *s = h.bonded;
        }
    }
}

/// Where a run's forces go: added to the particles in list order (one thread), or each
/// entry's force and torques into its slot (a parallel task; `slot_*` start at the task's
/// first entry).
pub(crate) enum Sink<'a> {
    /// `row`: the particle whose row is being summed in registers, its force and torque.
    Direct {
        force: &'a mut [DVec3],
        torque: &'a mut [DVec3],
        row: (usize, DVec3, DVec3),
    },
    Slots {
        force: &'a mut [DVec3],
        torque_i: &'a mut [DVec3],
        torque_j: &'a mut [DVec3],
    },
}

/// One contact candidate within reach: its entry and the vector between the centres.
#[derive(Clone, Copy, Default)]
struct Lane {
    /// Entry, relative to the run's first one.
    r: usize,
    i: usize,
    j: usize,
    code: u8,
    d: DVec3,
}

/// The kinematics of a group of lanes and the lever arms `a_i`, `a_j` (centre to contact
/// point).
#[inline(always)]
fn kinematics<R: Real>(c: &PairCtx, lanes: &[Lane; MAX_LANES]) -> (Kinematics<R>, R, R) {
    let z = R::zero();
    let d = V3::<R>::from_fn(|l| lanes[l].d);
    let dist2 = d.length_squared();
    let ri = R::from_fn(|l| c.radius[lanes[l].i]);
    let rj = R::from_fn(|l| c.radius[lanes[l].j]);
    let rsum = ri + rj;
    // The unit normal from j to i (a fixed direction when the centres coincide).
    let dist = dist2.sqrt();
    let positive = dist.gt(z);
    let normal = V3::select(positive, d * (R::splat(1.0) / dist), V3::splat(DVec3::X));
    let dist = R::select(positive, dist, z);
    let overlap = rsum - dist;
    let half = R::splat(0.5);
    let (a_i, a_j) = (ri - half * overlap, rj - half * overlap);
    let image_velocity = |l: usize| c.images.velocity[lanes[l].code as usize];
    let mut v_rel = V3::<R>::from_fn(|l| c.vc[lanes[l].i] - c.vc[lanes[l].j] - image_velocity(l));
    let rotation = c.ks.rotation;
    if rotation {
        let wi = V3::<R>::from_fn(|l| c.wc[lanes[l].i]);
        let wj = V3::<R>::from_fn(|l| c.wc[lanes[l].j]);
        v_rel -= (wi * a_i + wj * a_j).cross(normal);
    }
    let v_n = v_rel.dot(normal);
    let w_rel = if rotation { V3::from_fn(|l| c.wc[lanes[l].i] - c.wc[lanes[l].j]) } else { V3::zero() };
    let w_spring = if rotation { V3::from_fn(|l| c.wh[lanes[l].i] - c.wh[lanes[l].j]) } else { V3::zero() };
    // The springs advance with the half-step velocities: the contact points' displacement
    // over the step (only friction laws read it).
    let v_spring = if c.ks.features.needs_rotation() {
        let mut v = V3::<R>::from_fn(|l| c.vh[lanes[l].i] - c.vh[lanes[l].j] - image_velocity(l));
        if rotation {
            let hi = V3::<R>::from_fn(|l| c.wh[lanes[l].i]);
            let hj = V3::<R>::from_fn(|l| c.wh[lanes[l].j]);
            v -= (hi * a_i + hj * a_j).cross(normal);
        }
        v - normal * v.dot(normal)
    } else {
        V3::zero()
    };
    let inv_mass = R::from_fn(|l| c.inv_mass[lanes[l].i]) + R::from_fn(|l| c.inv_mass[lanes[l].j]);
    let k = Kinematics {
        overlap,
        normal,
        normal_velocity: v_n,
        tangential_velocity: v_rel - normal * v_n,
        angular_velocity: w_rel,
        spring_velocity: v_spring,
        spring_angular_velocity: w_spring,
        radius: ri * rj / (ri + rj),
        mass: R::splat(1.0) / inv_mass,
        dt: R::splat(c.ks.dt),
        window: c.ks.window,
    };
    (k, a_i, a_j)
}

/// Computes one group of `R::LANES` lanes (the first `n` real, the rest copies of lane
/// `n - 1`) and writes their results.
#[inline(always)]
fn group<R: Real>(
    c: &PairCtx,
    uniform: Option<&PairLaw<R>>,
    lanes: &[Lane; MAX_LANES],
    n: usize,
    state: &mut EntryState,
    sink: &mut Sink,
) {
    let (k, a_i, a_j) = kinematics::<R>(c, lanes);
    let mut springs = state.load_springs::<R>(lanes);
    let law_of = |l: usize| c.table.pair(c.species[lanes[l].i] as usize, c.species[lanes[l].j] as usize);
    let f: Forces<R> = match uniform {
        Some(law) => law.forces(&k, &mut springs),
        None => {
            let first = law_of(0);
            if (1..R::LANES).all(|l| law_of(l).same_shape(first)) {
                PairLaw::gather::<R>(law_of).forces(&k, &mut springs)
            } else {
                // Laws of different kinds: lane by lane, with the same formulas.
                let mut out =
                    [Forces::<f64> { normal_force: 0.0, tangential_force: V3::zero(), torque: V3::zero() }; MAX_LANES];
                let mut hist = [Springs::<f64>::default(); MAX_LANES];
                for l in 0..R::LANES {
                    hist[l] = springs.lane(l);
                    out[l] = law_of(l).forces(&k.lane(l), &mut hist[l]);
                }
                springs = Springs::from_lanes(|l| hist[l]);
                Forces::from_lanes(|l| out[l])
            }
        }
    };
    let z = R::zero();
    let idle = f.normal_force.eq_(z) & f.tangential_force.is_zero() & f.torque.is_zero() & k.overlap.le(z);
    let force = k.normal * f.normal_force + f.tangential_force;
    let (torque_i, torque_j) = if c.ks.rotation {
        let nxt = k.normal.cross(f.tangential_force);
        (f.torque - nxt * a_i, -f.torque - nxt * a_j)
    } else {
        (V3::zero(), V3::zero())
    };
    let keep_tangential = !state.tangential_force.is_empty();
    for (l, lane) in lanes.iter().enumerate().take(n) {
        let r = lane.r;
        if idle.lane(l) {
            state.deactivate(r);
            continue;
        }
        state.active[r] = true;
        state.normal_force[r] = f.normal_force.lane(l);
        if keep_tangential {
            state.tangential_force[r] = f.tangential_force.lane(l);
        }
        state.store_springs(r, &springs, l);
        let fl = force.lane(l);
        match sink {
            Sink::Direct { force, torque, row } => {
                // The row's particle `i` is summed in registers along the row: the same
                // additions in the same order as adding to memory (`j > i` never writes to it).
                if row.0 != lane.i {
                    if row.0 != usize::MAX {
                        force[row.0] = row.1;
                        torque[row.0] = row.2;
                    }
                    *row = (lane.i, force[lane.i], torque[lane.i]);
                }
                row.1 += fl;
                force[lane.j] -= fl;
                if c.ks.rotation {
                    row.2 += torque_i.lane(l);
                    torque[lane.j] += torque_j.lane(l);
                }
            }
            Sink::Slots { force, torque_i: ti, torque_j: tj } => {
                force[r] = fl;
                if c.ks.rotation {
                    ti[r] = torque_i.lane(l);
                    tj[r] = torque_j.lane(l);
                }
            }
        }
    }
}

/// The kernel over the entries `state.offset..state.offset + state.active.len()` of the
/// list `(i, j, image)`, `R::LANES` contacts at a time.
#[inline(always)]
pub(crate) fn run<R: Real>(c: &PairCtx, lists: (&[u32], &[u32], &[u8]), mut state: EntryState, mut sink: Sink) {
    let (li, lj, limage) = lists;
    let start = state.offset;
    let uniform = c.uniform.as_ref().map(|l| l.splat::<R>());
    let mut lanes = [Lane::default(); MAX_LANES];
    let mut n = 0;
    for r in 0..state.active.len() {
        let k = start + r;
        let (i, j, code) = (li[k] as usize, lj[k] as usize, limage[k]);
        if c.any_fixed && c.fixed[i] && c.fixed[j] {
            state.deactivate(r);
            continue;
        }
        let d = c.pos[i] - (c.pos[j] + c.images.shift[code as usize]);
        let cut = c.radius[i] + c.radius[j] + c.ks.reach;
        if d.length_squared() >= cut * cut {
            state.deactivate(r);
            continue;
        }
        lanes[n] = Lane { r, i, j, code, d };
        n += 1;
        if n == R::LANES {
            group::<R>(c, uniform.as_ref(), &lanes, n, &mut state, &mut sink);
            n = 0;
        }
    }
    if n > 0 {
        for l in n..R::LANES {
            lanes[l] = lanes[n - 1];
        }
        group::<R>(c, uniform.as_ref(), &lanes, n, &mut state, &mut sink);
    }
    if let Sink::Direct { force, torque, row } = &mut sink
        && row.0 != usize::MAX
    {
        force[row.0] = row.1;
        torque[row.0] = row.2;
    }
}

/// Sums every particle's slots in the serial order (see the module docs).
pub(crate) fn gather_slots(
    list: &crate::neighbors::PairList,
    force: &mut [DVec3],
    torque: &mut [DVec3],
    rotation: bool,
) {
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
