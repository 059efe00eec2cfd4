//! The blocked pair kernel for linear spring-dashpot contacts (with or without Cundall-Strack
//! sliding friction): pairs are processed in blocks whose data is first gathered into
//! per-lane arrays, then computed in a branch-free loop the compiler turns into vector
//! instructions (AVX2: four pairs at a time), then scattered in list order.
//!
//! Every lane performs exactly the operations of [`crate::pairs::linear_kernel`] and
//! [`crate::pairs::linear_sliding_kernel`] in the same order (vector square roots and
//! divisions are exactly rounded), so the results are bit-identical to them; branches are
//! replaced by selects whose unused side is discarded.

use glam::DVec3;
use mercury_contact::{LinearViscoelastic, SlidingFriction};

use crate::pairs::PairCtx;

/// Pairs per block.
pub(crate) const BLOCK: usize = 32;

/// Inputs and outputs of one block, one array entry per lane.
pub(crate) struct Block {
    pub n: usize,
    // Inputs.
    dx: [f64; BLOCK],
    dy: [f64; BLOCK],
    dz: [f64; BLOCK],
    ri: [f64; BLOCK],
    rj: [f64; BLOCK],
    vx: [f64; BLOCK],
    vy: [f64; BLOCK],
    vz: [f64; BLOCK],
    wix: [f64; BLOCK],
    wiy: [f64; BLOCK],
    wiz: [f64; BLOCK],
    wjx: [f64; BLOCK],
    wjy: [f64; BLOCK],
    wjz: [f64; BLOCK],
    // Half-step relative velocity and spins (advance the sliding spring).
    hx: [f64; BLOCK],
    hy: [f64; BLOCK],
    hz: [f64; BLOCK],
    hix: [f64; BLOCK],
    hiy: [f64; BLOCK],
    hiz: [f64; BLOCK],
    hjx: [f64; BLOCK],
    hjy: [f64; BLOCK],
    hjz: [f64; BLOCK],
    valid: [bool; BLOCK],
    // Law parameters per lane (used when the table has several species).
    k: [f64; BLOCK],
    g: [f64; BLOCK],
    kt: [f64; BLOCK],
    gt: [f64; BLOCK],
    mus: [f64; BLOCK],
    mud: [f64; BLOCK],
    // History in, history out.
    pub sx: [f64; BLOCK],
    pub sy: [f64; BLOCK],
    pub sz: [f64; BLOCK],
    // Outputs.
    pub active: [bool; BLOCK],
    pub fnorm: [f64; BLOCK],
    pub ftx: [f64; BLOCK],
    pub fty: [f64; BLOCK],
    pub ftz: [f64; BLOCK],
    pub fx: [f64; BLOCK],
    pub fy: [f64; BLOCK],
    pub fz: [f64; BLOCK],
    pub tix: [f64; BLOCK],
    pub tiy: [f64; BLOCK],
    pub tiz: [f64; BLOCK],
    pub tjx: [f64; BLOCK],
    pub tjy: [f64; BLOCK],
    pub tjz: [f64; BLOCK],
}

impl Default for Block {
    fn default() -> Self {
        let z = [0.0; BLOCK];
        Self {
            n: 0,
            dx: z,
            dy: z,
            dz: z,
            ri: z,
            rj: z,
            vx: z,
            vy: z,
            vz: z,
            wix: z,
            wiy: z,
            wiz: z,
            wjx: z,
            wjy: z,
            wjz: z,
            hx: z,
            hy: z,
            hz: z,
            hix: z,
            hiy: z,
            hiz: z,
            hjx: z,
            hjy: z,
            hjz: z,
            valid: [false; BLOCK],
            k: z,
            g: z,
            kt: z,
            gt: z,
            mus: z,
            mud: z,
            sx: z,
            sy: z,
            sz: z,
            active: [false; BLOCK],
            fnorm: z,
            ftx: z,
            fty: z,
            ftz: z,
            fx: z,
            fy: z,
            fz: z,
            tix: z,
            tiy: z,
            tiz: z,
            tjx: z,
            tjy: z,
            tjz: z,
        }
    }
}

/// The laws of a blocked run: one (normal, sliding) pair per species pair.
pub(crate) struct BlockLaws<'a> {
    pub normal: &'a [LinearViscoelastic],
    pub sliding: &'a [SlidingFriction],
}

impl Block {
    /// Gathers entries `entries` (indices into the list arrays `li`, `lj`, `limage`) with
    /// their sliding springs `spring[k - offset]`.
    #[inline(always)]
    pub fn gather<const SLIDING: bool, const ROTATION: bool>(
        &mut self,
        c: &PairCtx,
        laws: &BlockLaws,
        entries: std::ops::Range<usize>,
        li: &[u32],
        lj: &[u32],
        limage: &[u8],
        spring: &[DVec3],
        offset: usize,
    ) {
        self.n = entries.len();
        let one_species = c.n_species == 1;
        for (e, k) in entries.enumerate() {
            let (i, j, code) = (li[k] as usize, lj[k] as usize, limage[k]);
            let d = c.pos[i] - (c.pos[j] + c.per.shift(code));
            self.dx[e] = d.x;
            self.dy[e] = d.y;
            self.dz[e] = d.z;
            self.ri[e] = c.radius[i];
            self.rj[e] = c.radius[j];
            let v = c.vc[i] - c.vc[j] - c.per.velocity_shift(code);
            self.vx[e] = v.x;
            self.vy[e] = v.y;
            self.vz[e] = v.z;
            self.valid[e] = !(c.fixed[i] && c.fixed[j]);
            if ROTATION {
                let (wi, wj) = (c.wc[i], c.wc[j]);
                self.wix[e] = wi.x;
                self.wiy[e] = wi.y;
                self.wiz[e] = wi.z;
                self.wjx[e] = wj.x;
                self.wjy[e] = wj.y;
                self.wjz[e] = wj.z;
            }
            if SLIDING {
                let s = spring[k - offset];
                self.sx[e] = s.x;
                self.sy[e] = s.y;
                self.sz[e] = s.z;
                let h = c.vh[i] - c.vh[j] - c.per.velocity_shift(code);
                self.hx[e] = h.x;
                self.hy[e] = h.y;
                self.hz[e] = h.z;
                if ROTATION {
                    let (hi, hj) = (c.wh[i], c.wh[j]);
                    self.hix[e] = hi.x;
                    self.hiy[e] = hi.y;
                    self.hiz[e] = hi.z;
                    self.hjx[e] = hj.x;
                    self.hjy[e] = hj.y;
                    self.hjz[e] = hj.z;
                }
            }
            if !one_species {
                let p = c.species[i] as usize * c.n_species + c.species[j] as usize;
                let (n, s) = (&laws.normal[p], laws.sliding.get(p));
                self.k[e] = n.stiffness;
                self.g[e] = n.dissipation;
                if let Some(s) = s {
                    self.kt[e] = s.stiffness;
                    self.gt[e] = s.dissipation;
                    self.mus[e] = s.friction_coefficient_static;
                    self.mud[e] = s.friction_coefficient;
                }
            }
        }
        if one_species {
            let (n, s) = (&laws.normal[0], laws.sliding.first());
            self.k = [n.stiffness; BLOCK];
            self.g = [n.dissipation; BLOCK];
            if let Some(s) = s {
                self.kt = [s.stiffness; BLOCK];
                self.gt = [s.dissipation; BLOCK];
                self.mus = [s.friction_coefficient_static; BLOCK];
                self.mud = [s.friction_coefficient; BLOCK];
            }
        }
    }

    /// Computes every lane (see the module documentation).
    #[inline(never)]
    pub fn compute<const SLIDING: bool, const ROTATION: bool, const WINDOW: bool>(&mut self, reach: f64, dt: f64) {
        for e in 0..BLOCK {
            let d = DVec3::new(self.dx[e], self.dy[e], self.dz[e]);
            let dist2 = d.length_squared();
            let rsum = self.ri[e] + self.rj[e];
            let cut = rsum + reach;
            let in_reach = self.valid[e] && dist2 < cut * cut;
            // normal_and_distance
            let dist = dist2.sqrt();
            let positive = dist > 0.0;
            let inv = 1.0 / dist;
            let normal = if positive { d * inv } else { DVec3::X };
            let dist = if positive { dist } else { 0.0 };
            let overlap = rsum - dist;
            let mut v_rel = DVec3::new(self.vx[e], self.vy[e], self.vz[e]);
            let (a_i, a_j) = (self.ri[e] - 0.5 * overlap, self.rj[e] - 0.5 * overlap);
            if ROTATION {
                let wi = DVec3::new(self.wix[e], self.wiy[e], self.wiz[e]);
                let wj = DVec3::new(self.wjx[e], self.wjy[e], self.wjz[e]);
                v_rel -= (wi * a_i + wj * a_j).cross(normal);
            }
            let v_n = v_rel.dot(normal);
            // LinearViscoelastic::force / window_force
            let (k, g) = (self.k[e], self.g[e]);
            let full = k * overlap - g * v_n;
            let f = if WINDOW {
                let a = v_n.abs() * dt;
                let half = 0.5 * a;
                let u = overlap + half;
                let w = u / a;
                let part = 0.5 * k * u * w - w * g * v_n;
                if overlap >= half {
                    full
                } else if u <= 0.0 {
                    0.0
                } else {
                    part
                }
            } else if overlap > 0.0 {
                full
            } else {
                0.0
            };
            let mut ft = DVec3::ZERO;
            if SLIDING {
                let fn_abs = f.abs();
                let spring0 = DVec3::new(self.sx[e], self.sy[e], self.sz[e]);
                // rotate_into_plane
                let len2 = spring0.length_squared();
                let p = spring0 - normal * spring0.dot(normal);
                let p2 = p.length_squared();
                let rotated = p * (len2 / p2).sqrt();
                let rotated = if p2 == 0.0 { DVec3::ZERO } else { rotated };
                let rotated = if len2 == 0.0 { spring0 } else { rotated };
                // coulomb (k_t > 0 for this kernel)
                let (kt, gt, mus, mud) = (self.kt[e], self.gt[e], self.mus[e], self.mud[e]);
                let v_t = v_rel - normal * v_n;
                // pairs::spring_velocity: the half-step velocities advance the spring.
                let mut v_s = DVec3::new(self.hx[e], self.hy[e], self.hz[e]);
                if ROTATION {
                    let hi = DVec3::new(self.hix[e], self.hiy[e], self.hiz[e]);
                    let hj = DVec3::new(self.hjx[e], self.hjy[e], self.hjz[e]);
                    v_s -= (hi * a_i + hj * a_j).cross(normal);
                }
                let v_ts = v_s - normal * v_s.dot(normal);
                let spring = rotated + v_ts * dt;
                let f0 = -kt * spring - gt * v_t;
                let f2 = f0.length_squared();
                let cap = mus * fn_abs;
                let stick = f2 <= cap * cap;
                let slid = f0 * (mud * fn_abs / f2.sqrt());
                // Luding's truncation; the spring is emptied when the dashpot alone exceeds the
                // cap (mercury_contact::coulomb).
                let elastic = slid + gt * v_t;
                let slid_spring = if elastic.dot(slid) >= 0.0 { -elastic / kt } else { DVec3::ZERO };
                let (force_t, spring) = if stick { (f0, spring) } else { (slid, slid_spring) };
                let touching = fn_abs != 0.0;
                ft = if touching { force_t } else { DVec3::ZERO };
                let spring = if touching { spring } else { spring0 };
                let active = in_reach && !(f == 0.0 && ft == DVec3::ZERO && overlap <= 0.0);
                let spring = if active { spring } else { DVec3::ZERO };
                self.sx[e] = spring.x;
                self.sy[e] = spring.y;
                self.sz[e] = spring.z;
            }
            let active = in_reach && !(f == 0.0 && ft == DVec3::ZERO && overlap <= 0.0);
            self.active[e] = active;
            self.fnorm[e] = f;
            self.ftx[e] = ft.x;
            self.fty[e] = ft.y;
            self.ftz[e] = ft.z;
            let force = normal * f + ft;
            self.fx[e] = force.x;
            self.fy[e] = force.y;
            self.fz[e] = force.z;
            if ROTATION {
                let nxt = normal.cross(ft);
                let ti = DVec3::ZERO - nxt * a_i;
                let tj = -DVec3::ZERO - nxt * a_j;
                self.tix[e] = ti.x;
                self.tiy[e] = ti.y;
                self.tiz[e] = ti.z;
                self.tjx[e] = tj.x;
                self.tjy[e] = tj.y;
                self.tjz[e] = tj.z;
            }
        }
    }
}

/// Where one block's per-entry results go.
struct EntryOut<'a> {
    active: &'a mut [bool],
    normal_force: &'a mut [f64],
    tangential_force: &'a mut [DVec3],
    spring: &'a mut [DVec3],
}

impl Block {
    /// Stores lane results into entries `start..start + n` of `out` (indices relative to
    /// `out`).
    #[inline(always)]
    fn store<const SLIDING: bool>(&self, out: &mut EntryOut, start: usize) {
        for e in 0..self.n {
            let k = start + e;
            out.active[k] = self.active[e];
            if self.active[e] {
                out.normal_force[k] = self.fnorm[e];
            }
            if SLIDING {
                if self.active[e] {
                    out.tangential_force[k] = DVec3::new(self.ftx[e], self.fty[e], self.ftz[e]);
                }
                out.spring[k] = DVec3::new(self.sx[e], self.sy[e], self.sz[e]);
            }
        }
    }
}

/// The blocked kernel over the whole list on one thread, adding forces in list order.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_blocked_serial<const SLIDING: bool, const ROTATION: bool, const WINDOW: bool>(
    list: &mut crate::neighbors::PairList,
    force: &mut [DVec3],
    torque: &mut [DVec3],
    c: &PairCtx,
    laws: &BlockLaws,
) {
    let m = list.i.len();
    let mut b = Box::<Block>::default();
    let (li, lj, limage) = (&list.i, &list.j, &list.image);
    let mut out = EntryOut {
        active: &mut list.active,
        normal_force: &mut list.normal_force,
        tangential_force: &mut list.tangential_force,
        spring: &mut list.history.sliding,
    };
    let mut start = 0;
    while start < m {
        let end = (start + BLOCK).min(m);
        b.gather::<SLIDING, ROTATION>(c, laws, start..end, li, lj, limage, out.spring, 0);
        b.compute::<SLIDING, ROTATION, WINDOW>(c.ks.reach, c.ks.dt);
        for e in 0..b.n {
            if b.active[e] {
                let k = start + e;
                let (i, j) = (li[k] as usize, lj[k] as usize);
                let f = DVec3::new(b.fx[e], b.fy[e], b.fz[e]);
                force[i] += f;
                force[j] -= f;
                if ROTATION {
                    torque[i] += DVec3::new(b.tix[e], b.tiy[e], b.tiz[e]);
                    torque[j] += DVec3::new(b.tjx[e], b.tjy[e], b.tjz[e]);
                }
            }
        }
        b.store::<SLIDING>(&mut out, start);
        start = end;
    }
}

/// The blocked kernel on the rayon pool: each task computes blocks of its chunk into the
/// slots; the gather (in `pairs`) sums them in the serial order.
pub(crate) fn run_blocked_chunk<const SLIDING: bool, const ROTATION: bool, const WINDOW: bool>(
    c: &PairCtx,
    laws: &BlockLaws,
    chunk_start: usize,
    list_ijc: (&[u32], &[u32], &[u8]),
    out: (&mut [bool], &mut [f64], &mut [DVec3], &mut [DVec3]),
    slots: (&mut [DVec3], &mut [DVec3], &mut [DVec3]),
) {
    let (li, lj, limage) = list_ijc;
    let (active, normal_force, tangential_force, spring) = out;
    let (sf, ti, tj) = slots;
    let n = active.len();
    let mut b = Box::<Block>::default();
    let mut out = EntryOut { active, normal_force, tangential_force, spring };
    let mut s = 0;
    while s < n {
        let e_end = (s + BLOCK).min(n);
        let (g0, g1) = (chunk_start + s, chunk_start + e_end);
        b.gather::<SLIDING, ROTATION>(c, laws, g0..g1, li, lj, limage, out.spring, chunk_start);
        b.compute::<SLIDING, ROTATION, WINDOW>(c.ks.reach, c.ks.dt);
        for e in 0..b.n {
            if b.active[e] {
                sf[s + e] = DVec3::new(b.fx[e], b.fy[e], b.fz[e]);
                if ROTATION {
                    ti[s + e] = DVec3::new(b.tix[e], b.tiy[e], b.tiz[e]);
                    tj[s + e] = DVec3::new(b.tjx[e], b.tjy[e], b.tjz[e]);
                }
            }
        }
        b.store::<SLIDING>(&mut out, s);
        s = e_end;
    }
}
