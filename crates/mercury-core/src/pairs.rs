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
use mercury_contact::{
    AdhesionModel, ContactHistory, Forces, FrictionModel, HistoryLayout, Kinematics, MAX_LANES, Mask, NormalModel,
    PairLaw, Real, SpeciesTable, Springs, TangentialModel, V3,
};
use rayon::prelude::*;

use crate::forces::{KernelSettings, PARTICLE_CHUNK};
use crate::periodic::ImageTable;
use crate::simd::{SimdLevel, WithReal};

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

/// Contacts per block: the gather stage fills this many lanes (a multiple of every lane
/// width) before the compute stage runs over them.
const BLOCK: usize = 32;

/// Three components of a block of lane values.
type B3 = [[f64; BLOCK]; 3];

/// One block of contact candidates within reach, structure of arrays: the gather stage
/// writes the lanes' inputs (plain loads and stores, one contact at a time), the compute
/// stage reads them `R::LANES` at a time with vector loads and writes the results back, the
/// scatter stage stores them in list order. The stages are small loops, so little has to
/// live in registers at once.
struct Block {
    /// Entry (relative to the run's first one) and particles of each lane.
    r: [usize; BLOCK],
    i: [usize; BLOCK],
    j: [usize; BLOCK],
    /// Vector from `j` (its image) to `i`.
    d: B3,
    ri: [f64; BLOCK],
    rj: [f64; BLOCK],
    /// `1/m_i + 1/m_j`.
    inv_mass: [f64; BLOCK],
    /// `v_i - v_j - image velocity` (velocities seen by the dashpots).
    v: B3,
    wi: B3,
    wj: B3,
    /// The same with the half-step velocities (advance the springs).
    vs: B3,
    hi: B3,
    hj: B3,
    // History in, history out.
    sliding: B3,
    rolling: B3,
    torsion: B3,
    max_overlap: [f64; BLOCK],
    bonded: [bool; BLOCK],
    // Results.
    idle: [bool; BLOCK],
    normal_force: [f64; BLOCK],
    tangential_force: B3,
    force: B3,
    torque_i: B3,
    torque_j: B3,
}

impl Block {
    fn new() -> Box<Self> {
        let z = [0.0; BLOCK];
        let z3 = [z; 3];
        Box::new(Self {
            r: [0; BLOCK],
            i: [0; BLOCK],
            j: [0; BLOCK],
            d: z3,
            ri: z,
            rj: z,
            inv_mass: z,
            v: z3,
            wi: z3,
            wj: z3,
            vs: z3,
            hi: z3,
            hj: z3,
            sliding: z3,
            rolling: z3,
            torsion: z3,
            max_overlap: z,
            bonded: [false; BLOCK],
            idle: [false; BLOCK],
            normal_force: z,
            tangential_force: z3,
            force: z3,
            torque_i: z3,
            torque_j: z3,
        })
    }

    /// Copies lane `n - 1` into lanes `n..to` (the padding of a last, partial group: padded
    /// lanes compute a real contact's values, which are then discarded).
    fn pad(&mut self, n: usize, to: usize) {
        let l = n - 1;
        for p in n..to {
            self.r[p] = self.r[l];
            self.i[p] = self.i[l];
            self.j[p] = self.j[l];
            self.ri[p] = self.ri[l];
            self.rj[p] = self.rj[l];
            self.inv_mass[p] = self.inv_mass[l];
            self.max_overlap[p] = self.max_overlap[l];
            self.bonded[p] = self.bonded[l];
            for a in [
                &mut self.d,
                &mut self.v,
                &mut self.wi,
                &mut self.wj,
                &mut self.vs,
                &mut self.hi,
                &mut self.hj,
                &mut self.sliding,
                &mut self.rolling,
                &mut self.torsion,
            ] {
                for c in a.iter_mut() {
                    c[p] = c[l];
                }
            }
        }
    }
}

thread_local! {
    /// The kernel's block, reused by the thread's next run.
    static SPARE_BLOCK: std::cell::RefCell<Option<Box<Block>>> = const { std::cell::RefCell::new(None) };
}

/// Lanes `k..k + R::LANES` of `a` (one vector load).
#[inline(always)]
fn load<R: Real>(a: &[f64; BLOCK], k: usize) -> R {
    let s = &a[k..k + R::LANES];
    R::from_fn(|l| s[l])
}

#[inline(always)]
fn load3<R: Real>(a: &B3, k: usize) -> V3<R> {
    V3::new(load(&a[0], k), load(&a[1], k), load(&a[2], k))
}

/// Stores `x` into lanes `k..k + R::LANES` of `a`.
#[inline(always)]
fn store<R: Real>(a: &mut [f64; BLOCK], k: usize, x: R) {
    let s = &mut a[k..k + R::LANES];
    for (l, o) in s.iter_mut().enumerate() {
        *o = x.lane(l);
    }
}

#[inline(always)]
fn store3<R: Real>(a: &mut B3, k: usize, x: V3<R>) {
    store(&mut a[0], k, x.x);
    store(&mut a[1], k, x.y);
    store(&mut a[2], k, x.z);
}

/// Which history parts are stored, for the stages.
type Parts = HistoryLayout;

/// The kinematics of lanes `k..k + R::LANES` of a block and the lever arms `a_i`, `a_j`
/// (centre to contact point).
#[inline(always)]
fn kinematics<R: Real>(c: &PairCtx, b: &Block, k: usize) -> (Kinematics<R>, R, R) {
    let z = R::zero();
    let d = load3::<R>(&b.d, k);
    let dist2 = d.length_squared();
    let ri = load::<R>(&b.ri, k);
    let rj = load::<R>(&b.rj, k);
    let rsum = ri + rj;
    // The unit normal from j to i (a fixed direction when the centres coincide).
    let dist = dist2.sqrt();
    let positive = dist.gt(z);
    let normal = V3::select(positive, d * (R::splat(1.0) / dist), V3::splat(DVec3::X));
    let dist = R::select(positive, dist, z);
    let overlap = rsum - dist;
    let half = R::splat(0.5);
    let (a_i, a_j) = (ri - half * overlap, rj - half * overlap);
    let mut v_rel = load3::<R>(&b.v, k);
    let rotation = c.ks.rotation;
    let (mut w_rel, mut w_spring) = (V3::zero(), V3::zero());
    if rotation {
        let wi = load3::<R>(&b.wi, k);
        let wj = load3::<R>(&b.wj, k);
        v_rel -= (wi * a_i + wj * a_j).cross(normal);
        w_rel = wi - wj;
        w_spring = load3::<R>(&b.hi, k) - load3::<R>(&b.hj, k);
    }
    let v_n = v_rel.dot(normal);
    // The springs advance with the half-step velocities: the contact points' displacement
    // over the step (only friction laws read it).
    let v_spring = if c.ks.features.needs_rotation() {
        let mut v = load3::<R>(&b.vs, k);
        if rotation {
            let hi = load3::<R>(&b.hi, k);
            let hj = load3::<R>(&b.hj, k);
            v -= (hi * a_i + hj * a_j).cross(normal);
        }
        v - normal * v.dot(normal)
    } else {
        V3::zero()
    };
    let inv_mass = load::<R>(&b.inv_mass, k);
    let kin = Kinematics {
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
    (kin, a_i, a_j)
}

/// A law composition the kernel is compiled for ([`Shape::narrow`] fixes which parts a
/// uniform law has, so that its instantiation has no branch or select for absent parts); the
/// formulas are the laws' own ([`PairLaw::forces`]).
pub(crate) trait Shape {
    /// Whether the instantiation serves a uniform law only (no per-group law look-up).
    const UNIFORM: bool = true;
    /// The history parts the composition stores (fixed at compile time, so that the stages
    /// have no test for absent parts); `None`: the list's, read at run time.
    const PARTS: Option<Parts> = None;
    /// Whether `law` has this composition.
    fn matches(law: &PairLaw) -> bool;
    /// `law` with its parts' kinds fixed at compile time (`law` must [`Self::matches`]).
    fn narrow<R: Real>(law: &PairLaw<R>) -> PairLaw<R>;
    /// Runs `op` at `level`, among the widths this composition is compiled for (AVX2 x4 and
    /// AVX-512; the general composition: every level).
    #[inline(always)]
    fn dispatch<Op: WithReal>(level: SimdLevel, op: Op) -> Op::Output {
        crate::simd::dispatch_wide(level, op)
    }
}

/// Any composition (laws resolved per group).
pub(crate) struct AnyShape;

impl Shape for AnyShape {
    const UNIFORM: bool = false;
    fn matches(_: &PairLaw) -> bool {
        true
    }
    #[inline(always)]
    fn narrow<R: Real>(law: &PairLaw<R>) -> PairLaw<R> {
        *law
    }
    #[inline(always)]
    fn dispatch<Op: WithReal>(level: SimdLevel, op: Op) -> Op::Output {
        crate::simd::dispatch(level, op)
    }
}

/// Declares a [`Shape`]: a normal law, a tangential law (or `None`), rolling and torsion
/// present or not, no adhesion.
macro_rules! shape {
    ($(#[$m:meta])* $name:ident, $normal:ident, $tangential:ident, $rolling:literal, $torsion:literal) => {
        $(#[$m])*
        pub(crate) struct $name;
        impl Shape for $name {
            const PARTS: Option<Parts> = Some(HistoryLayout {
                sliding: !shape!(@none $tangential),
                rolling: $rolling,
                torsion: $torsion,
                max_overlap: false,
                bonded: false,
            });
            fn matches(law: &PairLaw) -> bool {
                Some(law.history_layout()) == Self::PARTS
                && matches!(law.normal, NormalModel::$normal(_))
                    && shape!(@t law.friction.tangential, $tangential)
                    && law.friction.rolling.is_some() == $rolling
                    && law.friction.torsion.is_some() == $torsion
                    && matches!(law.adhesion, AdhesionModel::None)
            }
            #[inline(always)]
            fn narrow<R: Real>(law: &PairLaw<R>) -> PairLaw<R> {
                let normal = match law.normal {
                    NormalModel::$normal(x) => NormalModel::$normal(x),
                    _ => unreachable!("law of another shape"),
                };
                let tangential = shape!(@n law.friction.tangential, $tangential);
                let rolling = if $rolling { Some(law.friction.rolling.expect("law of another shape")) } else { None };
                let torsion = if $torsion { Some(law.friction.torsion.expect("law of another shape")) } else { None };
                PairLaw { normal, friction: FrictionModel { tangential, rolling, torsion }, adhesion: AdhesionModel::None }
            }
        }
    };
    (@none None) => { true };
    (@none $t:ident) => { false };
    (@t $e:expr, None) => { matches!($e, TangentialModel::None) };
    (@t $e:expr, $t:ident) => { matches!($e, TangentialModel::$t(_)) };
    (@n $e:expr, None) => { TangentialModel::None };
    (@n $e:expr, $t:ident) => {
        match $e {
            TangentialModel::$t(x) => TangentialModel::$t(x),
            _ => unreachable!("law of another shape"),
        }
    };
}

shape!(
    /// Linear spring-dashpot, frictionless.
    Linear, LinearViscoelastic, None, false, false
);
shape!(
    /// Linear spring-dashpot with sliding friction.
    LinearSliding, LinearViscoelastic, Sliding, false, false
);
shape!(
    /// Hertz with Mindlin friction.
    HertzMindlin, HertzianViscoelastic, Mindlin, false, false
);
shape!(
    /// Hertz with Mindlin, rolling and torsion friction.
    HertzMindlinRollingTorsion, HertzianViscoelastic, Mindlin, true, true
);

/// Computes the lanes `0..n` of a block (`n` a multiple of `R::LANES`, padded) and writes
/// their results into it.
#[inline(always)]
fn compute<R: Real, S: Shape>(c: &PairCtx, uniform: Option<&PairLaw<R>>, b: &mut Block, n: usize, parts: Parts) {
    let mut k = 0;
    while k < n {
        let (kin, a_i, a_j) = kinematics::<R>(c, b, k);
        let mut springs = Springs::<R>::default();
        if parts.sliding {
            springs.sliding = load3(&b.sliding, k);
        }
        if parts.rolling {
            springs.rolling = load3(&b.rolling, k);
        }
        if parts.torsion {
            springs.torsion = load3(&b.torsion, k);
        }
        if parts.max_overlap {
            springs.max_overlap = load(&b.max_overlap, k);
        }
        if parts.bonded {
            springs.bonded = <R::Bool as Mask>::from_fn(|l| b.bonded[k + l]);
        }
        let law_of = |l: usize| c.table.pair(c.species[b.i[k + l]] as usize, c.species[b.j[k + l]] as usize);
        let f: Forces<R> = match uniform {
            Some(law) => law.forces(&kin, &mut springs),
            None if S::UNIFORM => unreachable!("a composition's kernel runs a uniform law"),
            None => {
                let first = law_of(0);
                if (1..R::LANES).all(|l| law_of(l).same_shape(first)) {
                    PairLaw::gather::<R>(law_of).forces(&kin, &mut springs)
                } else {
                    // Laws of different kinds: lane by lane, with the same formulas.
                    let mut out =
                        [Forces::<f64> { normal_force: 0.0, tangential_force: V3::zero(), torque: V3::zero() };
                            MAX_LANES];
                    let mut hist = [Springs::<f64>::default(); MAX_LANES];
                    for l in 0..R::LANES {
                        hist[l] = springs.lane(l);
                        out[l] = law_of(l).forces(&kin.lane(l), &mut hist[l]);
                    }
                    springs = Springs::from_lanes(|l| hist[l]);
                    Forces::from_lanes(|l| out[l])
                }
            }
        };
        let z = R::zero();
        let idle = f.normal_force.eq_(z) & f.tangential_force.is_zero() & f.torque.is_zero() & kin.overlap.le(z);
        for l in 0..R::LANES {
            b.idle[k + l] = idle.lane(l);
        }
        store(&mut b.normal_force, k, f.normal_force);
        store3(&mut b.tangential_force, k, f.tangential_force);
        store3(&mut b.force, k, kin.normal * f.normal_force + f.tangential_force);
        if c.ks.rotation {
            let nxt = kin.normal.cross(f.tangential_force);
            store3(&mut b.torque_i, k, f.torque - nxt * a_i);
            store3(&mut b.torque_j, k, -f.torque - nxt * a_j);
        }
        if parts.sliding {
            store3(&mut b.sliding, k, springs.sliding);
        }
        if parts.rolling {
            store3(&mut b.rolling, k, springs.rolling);
        }
        if parts.torsion {
            store3(&mut b.torsion, k, springs.torsion);
        }
        if parts.max_overlap {
            store(&mut b.max_overlap, k, springs.max_overlap);
        }
        if parts.bonded {
            for l in 0..R::LANES {
                b.bonded[k + l] = springs.bonded.lane(l);
            }
        }
        k += R::LANES;
    }
}

#[inline(always)]
fn lane3(a: &B3, l: usize) -> DVec3 {
    DVec3::new(a[0][l], a[1][l], a[2][l])
}

/// `s[..m]` when the part is stored, else empty: slices of a known length, so that one test
/// of an entry index serves every array.
#[inline(always)]
fn part<T>(s: &mut [T], stored: bool, m: usize) -> &mut [T] {
    if stored { &mut s[..m] } else { &mut s[..0] }
}

/// Writes the results of lanes `0..n` of a block, in list order.
#[inline(always)]
fn scatter(rotation: bool, b: &Block, n: usize, parts: Parts, state: &mut EntryState, sink: &mut Sink) {
    let m = state.active.len();
    let keep_tangential = !state.tangential_force.is_empty();
    let EntryState { active, normal_force, tangential_force, sliding, rolling, torsion, max_overlap, bonded, .. } =
        state;
    for l in 0..n {
        let r = b.r[l];
        assert!(r < m, "entry out of the run");
        if b.idle[l] {
            // Out of reach or exerting nothing: inactive, history dropped.
            if active[r] {
                active[r] = false;
                let h = ContactHistory::default();
                if parts.sliding {
                    sliding[r] = h.sliding;
                }
                if parts.rolling {
                    rolling[r] = h.rolling;
                }
                if parts.torsion {
                    torsion[r] = h.torsion;
                }
                if parts.max_overlap {
                    max_overlap[r] = h.max_overlap;
                }
                if parts.bonded {
                    bonded[r] = h.bonded;
                }
            }
            continue;
        }
        active[r] = true;
        normal_force[r] = b.normal_force[l];
        if keep_tangential {
            tangential_force[r] = lane3(&b.tangential_force, l);
        }
        if parts.sliding {
            sliding[r] = lane3(&b.sliding, l);
        }
        if parts.rolling {
            rolling[r] = lane3(&b.rolling, l);
        }
        if parts.torsion {
            torsion[r] = lane3(&b.torsion, l);
        }
        if parts.max_overlap {
            max_overlap[r] = b.max_overlap[l];
        }
        if parts.bonded {
            bonded[r] = b.bonded[l];
        }
        let fl = lane3(&b.force, l);
        let (i, j) = (b.i[l], b.j[l]);
        match sink {
            Sink::Direct { force, torque, row } => {
                // The row's particle `i` is summed in registers along the row: the same
                // additions in the same order as adding to memory (`j > i` never writes to it).
                if row.0 != i {
                    if row.0 != usize::MAX {
                        force[row.0] = row.1;
                        if rotation {
                            torque[row.0] = row.2;
                        }
                    }
                    *row = (i, force[i], if rotation { torque[i] } else { DVec3::ZERO });
                }
                row.1 += fl;
                force[j] -= fl;
                if rotation {
                    row.2 += lane3(&b.torque_i, l);
                    torque[j] += lane3(&b.torque_j, l);
                }
            }
            Sink::Slots { force, torque_i: ti, torque_j: tj } => {
                // Slots of the run's length (cut once per run, in `run`).
                force[r] = fl;
                if rotation {
                    ti[r] = lane3(&b.torque_i, l);
                    tj[r] = lane3(&b.torque_j, l);
                }
            }
        }
    }
}

/// The kernel over the entries `state.offset..state.offset + state.active.len()` of the
/// list `(i, j, image)`, in blocks of [`BLOCK`] candidates within reach, `R::LANES` contacts
/// at a time, for laws of shape `S` (every pair's, when [`PairCtx::uniform`] is set).
#[inline(always)]
pub(crate) fn run<R: Real, S: Shape>(c: &PairCtx, lists: (&[u32], &[u32], &[u8]), state: EntryState, mut sink: Sink) {
    let start = state.offset;
    let m = state.active.len();
    if m == 0 {
        // Nothing to do (and the stored parts cannot be read off empty arrays).
        return;
    }
    let (li, lj, limage) = (&lists.0[start..start + m], &lists.1[start..start + m], &lists.2[start..start + m]);
    let uniform = c.uniform.as_ref().map(|l| S::narrow(&l.splat::<R>()));
    let stored = Parts {
        sliding: !state.sliding.is_empty(),
        rolling: !state.rolling.is_empty(),
        torsion: !state.torsion.is_empty(),
        max_overlap: !state.max_overlap.is_empty(),
        bonded: !state.bonded.is_empty(),
    };
    let parts = match S::PARTS {
        Some(p) => {
            assert_eq!(p, stored, "history parts of another composition");
            p
        }
        None => stored,
    };
    let rotation = c.ks.rotation;
    let springs = c.ks.features.needs_rotation();
    if let Sink::Slots { force, torque_i, torque_j } = &mut sink {
        *force = &mut std::mem::take(force)[..m];
        if rotation {
            *torque_i = &mut std::mem::take(torque_i)[..m];
            *torque_j = &mut std::mem::take(torque_j)[..m];
        }
    }
    // Every per-particle array has the particles' length: one test of `i` and `j` serves all.
    let np = c.pos.len();
    let (pos, radius, inv_mass, vc, vh) = (&c.pos[..np], &c.radius[..np], &c.inv_mass[..np], &c.vc[..np], &c.vh[..np]);
    let (wc, wh) = if rotation { (&c.wc[..np], &c.wh[..np]) } else { (&c.wc[..0], &c.wh[..0]) };
    let fixed = if c.any_fixed { &c.fixed[..np] } else { &c.fixed[..0] };
    // The per-entry arrays with lengths the compiler can see (the run's, or zero for parts
    // no law keeps), so that one test of an entry index serves them all.
    let keep_tangential = !state.tangential_force.is_empty();
    let EntryState { offset, active, normal_force, tangential_force, sliding, rolling, torsion, max_overlap, bonded } =
        state;
    let mut state = EntryState {
        offset,
        active: &mut active[..m],
        normal_force: &mut normal_force[..m],
        tangential_force: part(tangential_force, keep_tangential, m),
        sliding: part(sliding, parts.sliding, m),
        rolling: part(rolling, parts.rolling, m),
        torsion: part(torsion, parts.torsion, m),
        max_overlap: part(max_overlap, parts.max_overlap, m),
        bonded: part(bonded, parts.bonded, m),
    };
    // The block is kept per thread between runs (a fresh one is 15 KB to allocate and zero
    // per run); every lane the stages read is written first in each run.
    let mut b = SPARE_BLOCK.with_borrow_mut(Option::take).unwrap_or_else(Block::new);
    let mut n = 0;
    // The first particle of the current row (rows are sorted by it): its values are loaded
    // once per row.
    let mut row_i = usize::MAX;
    let (mut pos_i, mut rad_i, mut im_i) = (DVec3::ZERO, 0.0, 0.0);
    let (mut vc_i, mut vh_i, mut wc_i, mut wh_i) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
    for r in 0..m {
        let (i, j, code) = (li[r] as usize, lj[r] as usize, limage[r] as usize);
        assert!(i < np && j < np, "particle index out of range");
        if i != row_i {
            row_i = i;
            (pos_i, rad_i, im_i, vc_i, vh_i) = (pos[i], radius[i], inv_mass[i], vc[i], vh[i]);
            if rotation {
                (wc_i, wh_i) = (wc[i], wh[i]);
            }
        }
        let idle = (c.any_fixed && fixed[i] && fixed[j]) || {
            let d = pos_i - (pos[j] + c.images.shift[code]);
            let cut = rad_i + radius[j] + c.ks.reach;
            d.length_squared() >= cut * cut
        };
        if idle {
            state.deactivate(r);
            continue;
        }
        let d = pos_i - (pos[j] + c.images.shift[code]);
        let rj = radius[j];
        b.r[n] = r;
        b.i[n] = i;
        b.j[n] = j;
        b.d[0][n] = d.x;
        b.d[1][n] = d.y;
        b.d[2][n] = d.z;
        b.ri[n] = rad_i;
        b.rj[n] = rj;
        b.inv_mass[n] = im_i + inv_mass[j];
        let image_velocity = c.images.velocity[code];
        let v = vc_i - vc[j] - image_velocity;
        (b.v[0][n], b.v[1][n], b.v[2][n]) = (v.x, v.y, v.z);
        if rotation {
            let (wj, hj) = (wc[j], wh[j]);
            (b.wi[0][n], b.wi[1][n], b.wi[2][n]) = (wc_i.x, wc_i.y, wc_i.z);
            (b.wj[0][n], b.wj[1][n], b.wj[2][n]) = (wj.x, wj.y, wj.z);
            (b.hi[0][n], b.hi[1][n], b.hi[2][n]) = (wh_i.x, wh_i.y, wh_i.z);
            (b.hj[0][n], b.hj[1][n], b.hj[2][n]) = (hj.x, hj.y, hj.z);
        }
        if springs {
            let v = vh_i - vh[j] - image_velocity;
            (b.vs[0][n], b.vs[1][n], b.vs[2][n]) = (v.x, v.y, v.z);
        }
        if parts.sliding {
            let s = state.sliding[r];
            (b.sliding[0][n], b.sliding[1][n], b.sliding[2][n]) = (s.x, s.y, s.z);
        }
        if parts.rolling {
            let s = state.rolling[r];
            (b.rolling[0][n], b.rolling[1][n], b.rolling[2][n]) = (s.x, s.y, s.z);
        }
        if parts.torsion {
            let s = state.torsion[r];
            (b.torsion[0][n], b.torsion[1][n], b.torsion[2][n]) = (s.x, s.y, s.z);
        }
        if parts.max_overlap {
            b.max_overlap[n] = state.max_overlap[r];
        }
        if parts.bonded {
            b.bonded[n] = state.bonded[r];
        }
        n += 1;
        if n == BLOCK {
            compute::<R, S>(c, uniform.as_ref(), &mut b, n, parts);
            scatter(rotation, &b, n, parts, &mut state, &mut sink);
            n = 0;
        }
    }
    if n > 0 {
        let padded = n.div_ceil(R::LANES) * R::LANES;
        b.pad(n, padded);
        compute::<R, S>(c, uniform.as_ref(), &mut b, padded, parts);
        scatter(rotation, &b, n, parts, &mut state, &mut sink);
    }
    if let Sink::Direct { force, torque, row } = &mut sink
        && row.0 != usize::MAX
    {
        force[row.0] = row.1;
        if rotation {
            torque[row.0] = row.2;
        }
    }
    SPARE_BLOCK.with_borrow_mut(|s| *s = Some(b));
}

/// Sums every particle's slots in the serial order (see the module docs).
pub(crate) fn gather_slots(
    list: &crate::neighbors::PairList,
    force: &mut [DVec3],
    torque: &mut [DVec3],
    rotation: bool,
) {
    // Per-entry arrays of one known length, so that one test of an entry index serves all.
    let m = list.active.len();
    let active = &list.active[..m];
    let slot_f = &list.slot_force[..m];
    let (slot_ti, slot_tj) =
        if rotation { (&list.slot_torque_i[..m], &list.slot_torque_j[..m]) } else { (&[][..], &[][..]) };
    let (row_start, col_start, col_idx) = (&list.row_start, &list.col_start, &list.col_idx);
    force.par_chunks_mut(PARTICLE_CHUNK).zip(torque.par_chunks_mut(PARTICLE_CHUNK)).enumerate().for_each(
        |(ci, (fs, ts))| {
            let first = ci * PARTICLE_CHUNK;
            let rows = &row_start[first..first + fs.len() + 1];
            let cols = &col_start[first..first + fs.len() + 1];
            for (e, f) in fs.iter_mut().enumerate() {
                let mut t = if rotation { ts[e] } else { DVec3::ZERO };
                for &k in &col_idx[cols[e] as usize..cols[e + 1] as usize] {
                    let k = k as usize;
                    assert!(k < m, "column index out of the list");
                    if active[k] {
                        *f -= slot_f[k];
                        if rotation {
                            t += slot_tj[k];
                        }
                    }
                }
                let (rs, re) = (rows[e] as usize, rows[e + 1] as usize);
                for (k, (&on, &sf)) in active[rs..re].iter().zip(&slot_f[rs..re]).enumerate() {
                    if on {
                        *f += sf;
                        if rotation {
                            t += slot_ti[rs + k];
                        }
                    }
                }
                if rotation {
                    ts[e] = t;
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
