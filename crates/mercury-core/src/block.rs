//! The blocked pair kernel for linear spring-dashpot contacts (with or without Cundall-Strack
//! sliding friction): pairs are processed in blocks whose data is first gathered into
//! per-lane arrays, then computed in a branch-free loop the compiler turns into vector
//! instructions (AVX2: four pairs at a time), then scattered in list order.
//!
//! Every lane performs exactly the operations of [`crate::pairs::linear_kernel`] and
//! [`crate::pairs::linear_sliding_kernel`] in the same order (vector square roots and
//! divisions are exactly rounded), so the results are bit-identical to them; branches are
//! replaced by selects whose unused side is discarded.
//!
//! In a 2D scene (`PLANAR`) only the x and y lanes (and the spins about z) are gathered and
//! computed; the z lanes stay zero, and every value is the one the 3D formulas give on them.

use glam::DVec3;
use mercury_contact::{LinearViscoelastic, SlidingFriction, coulomb, rotate_into_plane};

use crate::pairs::PairCtx;

/// Pairs per block.
pub(crate) const BLOCK: usize = 32;

/// Inputs and outputs of one block, one array entry per lane. Only pairs within reach are
/// gathered, so every lane is a contact candidate that needs the full computation.
pub(crate) struct Block {
    pub n: usize,
    /// The list entry of each lane.
    entry: [usize; BLOCK],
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
    // Law parameters per lane (constant when the table has one species).
    k: [f64; BLOCK],
    g: [f64; BLOCK],
    kt: [f64; BLOCK],
    gt: [f64; BLOCK],
    mus: [f64; BLOCK],
    mud: [f64; BLOCK],
    // History in (kept for the scalar pass), history out.
    spring_in: [DVec3; BLOCK],
    sx: [f64; BLOCK],
    sy: [f64; BLOCK],
    sz: [f64; BLOCK],
    // Outputs.
    active: [bool; BLOCK],
    fnorm: [f64; BLOCK],
    ftx: [f64; BLOCK],
    fty: [f64; BLOCK],
    ftz: [f64; BLOCK],
    fx: [f64; BLOCK],
    fy: [f64; BLOCK],
    fz: [f64; BLOCK],
    tix: [f64; BLOCK],
    tiy: [f64; BLOCK],
    tiz: [f64; BLOCK],
    tjx: [f64; BLOCK],
    tjy: [f64; BLOCK],
    tjz: [f64; BLOCK],
}

impl Default for Block {
    fn default() -> Self {
        let z = [0.0; BLOCK];
        Self {
            n: 0,
            entry: [0; BLOCK],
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
            k: z,
            g: z,
            kt: z,
            gt: z,
            mus: z,
            mud: z,
            spring_in: [DVec3::ZERO; BLOCK],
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

/// The per-entry state a run reads and writes (whole list, or one parallel task's piece
/// starting at entry `offset`).
pub(crate) struct EntryState<'a> {
    pub offset: usize,
    pub active: &'a mut [bool],
    pub normal_force: &'a mut [f64],
    pub tangential_force: &'a mut [DVec3],
    pub spring: &'a mut [DVec3],
}

impl EntryState<'_> {
    /// Entry `k` (absolute index) is out of reach: inactive, history dropped, as the scalar
    /// loops do for `None`.
    #[inline(always)]
    fn deactivate<const SLIDING: bool>(&mut self, k: usize) {
        let k = k - self.offset;
        if self.active[k] {
            self.active[k] = false;
            if SLIDING {
                self.spring[k] = DVec3::ZERO;
            }
        }
    }
}

impl Block {
    /// Fills the block with the next in-reach entries from `*cursor` (below `end`); the
    /// entries passed over are out of reach (the caller deactivates them, see
    /// [`Self::finish_range`]). The reach test is the scalar kernels' (`kinematics`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn gather<const SLIDING: bool, const ROTATION: bool, const PLANAR: bool>(
        &mut self,
        c: &PairCtx,
        laws: &BlockLaws,
        cursor: &mut usize,
        end: usize,
        lists: (&[u32], &[u32], &[u8]),
        state: &EntryState,
    ) {
        let (li, lj, limage) = lists;
        let one_species = c.n_species == 1;
        let mut e = 0;
        while e < BLOCK && *cursor < end {
            let k = *cursor;
            *cursor += 1;
            let (i, j, code) = (li[k] as usize, lj[k] as usize, limage[k]);
            if c.any_fixed && c.fixed[i] && c.fixed[j] {
                continue;
            }
            let (pi, pj, shift) = (c.pos[i], c.pos[j], c.images.shift[code as usize]);
            // In 2D the z terms are zero: x and y give the same distance.
            let d = if PLANAR {
                DVec3::new(pi.x - (pj.x + shift.x), pi.y - (pj.y + shift.y), 0.0)
            } else {
                pi - (pj + shift)
            };
            let dist2 = if PLANAR { d.x * d.x + d.y * d.y } else { d.length_squared() };
            let cut = c.radius[i] + c.radius[j] + c.ks.reach;
            if dist2 >= cut * cut {
                continue;
            }
            self.entry[e] = k;
            self.dx[e] = d.x;
            self.dy[e] = d.y;
            if !PLANAR {
                self.dz[e] = d.z;
            }
            self.ri[e] = c.radius[i];
            self.rj[e] = c.radius[j];
            let (vi, vj, vimg) = (c.vc[i], c.vc[j], c.images.velocity[code as usize]);
            if PLANAR {
                self.vx[e] = vi.x - vj.x - vimg.x;
                self.vy[e] = vi.y - vj.y - vimg.y;
            } else {
                let v = vi - vj - vimg;
                self.vx[e] = v.x;
                self.vy[e] = v.y;
                self.vz[e] = v.z;
            }
            if ROTATION {
                let (wi, wj) = (c.wc[i], c.wc[j]);
                if !PLANAR {
                    self.wix[e] = wi.x;
                    self.wiy[e] = wi.y;
                    self.wjx[e] = wj.x;
                    self.wjy[e] = wj.y;
                }
                self.wiz[e] = wi.z;
                self.wjz[e] = wj.z;
            }
            if SLIDING {
                let s = state.spring[k - state.offset];
                self.spring_in[e] = s;
                self.sx[e] = s.x;
                self.sy[e] = s.y;
                let (hi, hj, himg) = (c.vh[i], c.vh[j], c.images.velocity[code as usize]);
                self.hx[e] = hi.x - hj.x - himg.x;
                self.hy[e] = hi.y - hj.y - himg.y;
                if !PLANAR {
                    self.sz[e] = s.z;
                    self.hz[e] = hi.z - hj.z - himg.z;
                }
                if ROTATION {
                    let (hi, hj) = (c.wh[i], c.wh[j]);
                    if !PLANAR {
                        self.hix[e] = hi.x;
                        self.hiy[e] = hi.y;
                        self.hjx[e] = hj.x;
                        self.hjy[e] = hj.y;
                    }
                    self.hiz[e] = hi.z;
                    self.hjz[e] = hj.z;
                }
            }
            if !one_species {
                let p = c.species[i] as usize * c.n_species + c.species[j] as usize;
                self.k[e] = laws.normal[p].stiffness;
                self.g[e] = laws.normal[p].dissipation;
                if let Some(s) = laws.sliding.get(p) {
                    self.kt[e] = s.stiffness;
                    self.gt[e] = s.dissipation;
                    self.mus[e] = s.friction_coefficient_static;
                    self.mud[e] = s.friction_coefficient;
                }
            }
            e += 1;
        }
        self.n = e;
        if one_species {
            self.k = [laws.normal[0].stiffness; BLOCK];
            self.g = [laws.normal[0].dissipation; BLOCK];
            if let Some(s) = laws.sliding.first() {
                self.kt = [s.stiffness; BLOCK];
                self.gt = [s.dissipation; BLOCK];
                self.mus = [s.friction_coefficient_static; BLOCK];
                self.mud = [s.friction_coefficient; BLOCK];
            }
        }
    }

    /// Computes every lane (see the module documentation): a vector pass that takes the
    /// branch almost every contact is on (in contact for the whole step, and sticking), then
    /// a scalar pass that recomputes, with the complete formula, the lanes that are not.
    #[inline(never)]
    fn compute<const SLIDING: bool, const ROTATION: bool, const WINDOW: bool, const PLANAR: bool>(&mut self, dt: f64) {
        let mut slow = [false; BLOCK];
        if PLANAR {
            for (e, s) in slow.iter_mut().enumerate() {
                *s = !self.fast_lane_planar::<SLIDING, ROTATION, WINDOW>(e, dt);
            }
        }
        for e in 0..if PLANAR { 0 } else { BLOCK } {
            let g = self.geometry::<ROTATION>(e);
            // LinearViscoelastic::force (window_force inside the band is the slow path).
            let (k, gam) = (self.k[e], self.g[e]);
            let f = k * g.overlap - gam * g.v_n;
            let plain = if WINDOW { g.overlap >= 0.5 * (g.v_n.abs() * dt) } else { g.overlap > 0.0 };
            let mut ft = DVec3::ZERO;
            let mut fast = plain;
            if SLIDING {
                let fn_abs = f.abs();
                let spring0 = DVec3::new(self.sx[e], self.sy[e], self.sz[e]);
                let rotated = rotate_into_plane_lane(spring0, g.normal);
                let (kt, gt, mus) = (self.kt[e], self.gt[e], self.mus[e]);
                let v_t = g.v_rel - g.normal * g.v_n;
                let spring = rotated + self.spring_velocity::<ROTATION>(e, &g) * dt;
                let f0 = -kt * spring - gt * v_t;
                let f2 = f0.length_squared();
                let cap = mus * fn_abs;
                // Sticking (and touching): the trial force stands, the spring is kept.
                fast = fast && f2 <= cap * cap && fn_abs != 0.0;
                ft = f0;
                self.sx[e] = spring.x;
                self.sy[e] = spring.y;
                self.sz[e] = spring.z;
            }
            slow[e] = !fast;
            self.write_lane::<ROTATION>(e, &g, f, ft);
        }
        for e in 0..self.n {
            if slow[e] {
                self.compute_lane_complete::<SLIDING, ROTATION, WINDOW>(e, dt);
            }
        }
    }

    /// The vector pass of [`Self::compute`] for lane `e` of a 2D scene: the x and y lanes
    /// only, and spins about z (the gather left every other lane zero). Each value is the
    /// one the 3D formulas give when the z lanes are zero (they only add zero terms), so the
    /// results stay bit-identical to the reference kernels. Returns whether the lane is on
    /// the fast path (see [`Self::compute`]); the slow path reruns it in 3D on the zero lanes.
    #[inline(always)]
    fn fast_lane_planar<const SLIDING: bool, const ROTATION: bool, const WINDOW: bool>(
        &mut self,
        e: usize,
        dt: f64,
    ) -> bool {
        let (dx, dy) = (self.dx[e], self.dy[e]);
        let dist2 = dx * dx + dy * dy;
        let rsum = self.ri[e] + self.rj[e];
        let dist = dist2.sqrt();
        let positive = dist > 0.0;
        let inv = 1.0 / dist;
        let (nx, ny) = if positive { (dx * inv, dy * inv) } else { (1.0, 0.0) };
        let dist = if positive { dist } else { 0.0 };
        let overlap = rsum - dist;
        let (mut vx, mut vy) = (self.vx[e], self.vy[e]);
        let (a_i, a_j) = (self.ri[e] - 0.5 * overlap, self.rj[e] - 0.5 * overlap);
        if ROTATION {
            // (w_i a_i + w_j a_j) x n with both spins along z.
            let s = self.wiz[e] * a_i + self.wjz[e] * a_j;
            vx += ny * s;
            vy -= s * nx;
        }
        let v_n = vx * nx + vy * ny;
        let (k, gam) = (self.k[e], self.g[e]);
        let f = k * overlap - gam * v_n;
        let mut fast = if WINDOW { overlap >= 0.5 * (v_n.abs() * dt) } else { overlap > 0.0 };
        let (mut ftx, mut fty) = (0.0, 0.0);
        if SLIDING {
            let fn_abs = f.abs();
            // rotate_into_plane_lane in the plane.
            let (s0x, s0y) = (self.sx[e], self.sy[e]);
            let len2 = s0x * s0x + s0y * s0y;
            let sn = s0x * nx + s0y * ny;
            let (px, py) = (s0x - nx * sn, s0y - ny * sn);
            let p2 = px * px + py * py;
            let r = (len2 / p2).sqrt();
            let (rx, ry) = if p2 == 0.0 { (0.0, 0.0) } else { (px * r, py * r) };
            let (rx, ry) = if len2 == 0.0 { (s0x, s0y) } else { (rx, ry) };
            // spring_velocity in the plane.
            let (mut hx, mut hy) = (self.hx[e], self.hy[e]);
            if ROTATION {
                let s = self.hiz[e] * a_i + self.hjz[e] * a_j;
                hx += ny * s;
                hy -= s * nx;
            }
            let hn = hx * nx + hy * ny;
            let (hx, hy) = (hx - nx * hn, hy - ny * hn);
            let (kt, gt, mus) = (self.kt[e], self.gt[e], self.mus[e]);
            let (vtx, vty) = (vx - nx * v_n, vy - ny * v_n);
            let (spx, spy) = (rx + hx * dt, ry + hy * dt);
            ftx = -kt * spx - gt * vtx;
            fty = -kt * spy - gt * vty;
            let f2 = ftx * ftx + fty * fty;
            let cap = mus * fn_abs;
            fast = fast && f2 <= cap * cap && fn_abs != 0.0;
            self.sx[e] = spx;
            self.sy[e] = spy;
        }
        // write_lane in the plane.
        self.active[e] = !(f == 0.0 && ftx == 0.0 && fty == 0.0 && overlap <= 0.0);
        self.fnorm[e] = f;
        self.ftx[e] = ftx;
        self.fty[e] = fty;
        self.fx[e] = nx * f + ftx;
        self.fy[e] = ny * f + fty;
        if ROTATION {
            let nxt = nx * fty - ftx * ny;
            self.tiz[e] = 0.0 - nxt * a_i;
            self.tjz[e] = -0.0 - nxt * a_j;
        }
        fast
    }

    /// Geometry and relative motion of lane `e` (as `pairs::kinematics`).
    #[inline(always)]
    fn geometry<const ROTATION: bool>(&self, e: usize) -> LaneGeometry {
        let d = DVec3::new(self.dx[e], self.dy[e], self.dz[e]);
        let dist2 = d.length_squared();
        let rsum = self.ri[e] + self.rj[e];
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
        LaneGeometry { normal, overlap, a_i, a_j, v_rel, v_n }
    }

    /// Tangential relative velocity of lane `e` from the half-step velocities (as
    /// `pairs::spring_velocity`): it advances the spring.
    #[inline(always)]
    fn spring_velocity<const ROTATION: bool>(&self, e: usize, g: &LaneGeometry) -> DVec3 {
        let mut v = DVec3::new(self.hx[e], self.hy[e], self.hz[e]);
        if ROTATION {
            let hi = DVec3::new(self.hix[e], self.hiy[e], self.hiz[e]);
            let hj = DVec3::new(self.hjx[e], self.hjy[e], self.hjz[e]);
            v -= (hi * g.a_i + hj * g.a_j).cross(g.normal);
        }
        v - g.normal * v.dot(g.normal)
    }

    /// Writes lane `e`'s force, torques and activity (as `pairs::finish`).
    #[inline(always)]
    fn write_lane<const ROTATION: bool>(&mut self, e: usize, g: &LaneGeometry, f: f64, ft: DVec3) {
        self.active[e] = !(f == 0.0 && ft == DVec3::ZERO && g.overlap <= 0.0);
        self.fnorm[e] = f;
        self.ftx[e] = ft.x;
        self.fty[e] = ft.y;
        self.ftz[e] = ft.z;
        let force = g.normal * f + ft;
        self.fx[e] = force.x;
        self.fy[e] = force.y;
        self.fz[e] = force.z;
        if ROTATION {
            let nxt = g.normal.cross(ft);
            let ti = DVec3::ZERO - nxt * g.a_i;
            let tj = -DVec3::ZERO - nxt * g.a_j;
            self.tix[e] = ti.x;
            self.tiy[e] = ti.y;
            self.tiz[e] = ti.z;
            self.tjx[e] = tj.x;
            self.tjy[e] = tj.y;
            self.tjz[e] = tj.z;
        }
    }

    /// Lane `e` with the complete formulas of `pairs::linear_kernel` /
    /// `pairs::linear_sliding_kernel` (window band, sliding, zero normal force). The input
    /// spring is the one the gather stored (the vector pass left its trial spring in the lane:
    /// recomputed from `spring_in`).
    #[inline(never)]
    fn compute_lane_complete<const SLIDING: bool, const ROTATION: bool, const WINDOW: bool>(
        &mut self,
        e: usize,
        dt: f64,
    ) {
        let g = self.geometry::<ROTATION>(e);
        let l = LinearViscoelastic { stiffness: self.k[e], dissipation: self.g[e] };
        let f = if WINDOW {
            l.window_force(g.overlap, g.v_n, dt)
        } else if g.overlap > 0.0 {
            l.force(g.overlap, g.v_n)
        } else {
            0.0
        };
        let mut ft = DVec3::ZERO;
        if SLIDING {
            let fn_abs = f.abs();
            let mut spring = self.spring_in[e];
            if fn_abs != 0.0 {
                let v_t = g.v_rel - g.normal * g.v_n;
                spring = rotate_into_plane(spring, g.normal);
                let v_s = self.spring_velocity::<ROTATION>(e, &g);
                ft = coulomb(&mut spring, v_s, v_t, self.kt[e], self.gt[e], self.mus[e], self.mud[e], fn_abs, dt);
            }
            let active = !(f == 0.0 && ft == DVec3::ZERO && g.overlap <= 0.0);
            let spring = if active { spring } else { DVec3::ZERO };
            self.sx[e] = spring.x;
            self.sy[e] = spring.y;
            self.sz[e] = spring.z;
        }
        self.write_lane::<ROTATION>(e, &g, f, ft);
    }

    /// Stores the lanes into their entries and deactivates the entries of `range` the
    /// gather passed over.
    #[inline(always)]
    fn finish_range<const SLIDING: bool>(&self, state: &mut EntryState, range: std::ops::Range<usize>) {
        let mut lane = 0;
        for k in range {
            if lane < self.n && self.entry[lane] == k {
                let (e, r) = (lane, k - state.offset);
                state.active[r] = self.active[e];
                if self.active[e] {
                    state.normal_force[r] = self.fnorm[e];
                }
                if SLIDING {
                    if self.active[e] {
                        state.tangential_force[r] = DVec3::new(self.ftx[e], self.fty[e], self.ftz[e]);
                    }
                    state.spring[r] = DVec3::new(self.sx[e], self.sy[e], self.sz[e]);
                }
                lane += 1;
            } else {
                state.deactivate::<SLIDING>(k);
            }
        }
    }

    /// Lane `e`'s force on `i` (in 2D, the x and y lanes: z is zero).
    #[inline(always)]
    fn lane_force<const PLANAR: bool>(&self, e: usize) -> DVec3 {
        if PLANAR { DVec3::new(self.fx[e], self.fy[e], 0.0) } else { DVec3::new(self.fx[e], self.fy[e], self.fz[e]) }
    }

    /// Lane `e`'s torques on `i` and `j` (in 2D, the z lanes: x and y are zero).
    #[inline(always)]
    fn lane_torques<const PLANAR: bool>(&self, e: usize) -> (DVec3, DVec3) {
        if PLANAR {
            (DVec3::new(0.0, 0.0, self.tiz[e]), DVec3::new(0.0, 0.0, self.tjz[e]))
        } else {
            (DVec3::new(self.tix[e], self.tiy[e], self.tiz[e]), DVec3::new(self.tjx[e], self.tjy[e], self.tjz[e]))
        }
    }
}

/// The blocked kernel over entries `state.offset..state.offset + len` of the list. With
/// `force`/`torque` (one thread) the forces are added to the particles in list order; with
/// `slots` (a parallel task) each active entry's force and torques go to its slot.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_blocked<const SLIDING: bool, const ROTATION: bool, const WINDOW: bool, const PLANAR: bool>(
    c: &PairCtx,
    laws: &BlockLaws,
    lists: (&[u32], &[u32], &[u8]),
    mut state: EntryState,
    mut direct: Option<(&mut [DVec3], &mut [DVec3])>,
    mut slots: Option<(&mut [DVec3], &mut [DVec3], &mut [DVec3])>,
) {
    let (li, lj, _) = lists;
    let start = state.offset;
    let end = start + state.active.len();
    let mut b = Box::<Block>::default();
    let mut cursor = start;
    // One thread: the force and torque on the row's particle `i` are summed in registers
    // along the row (the same additions in the same order as adding to memory; `j > i`
    // never writes to it meanwhile).
    let mut row: Option<(usize, DVec3, DVec3)> = None;
    while cursor < end {
        let from = cursor;
        b.gather::<SLIDING, ROTATION, PLANAR>(c, laws, &mut cursor, end, lists, &state);
        if b.n > 0 {
            b.compute::<SLIDING, ROTATION, WINDOW, PLANAR>(c.ks.dt);
        }
        for e in 0..b.n {
            if !b.active[e] {
                continue;
            }
            let k = b.entry[e];
            if let Some((force, torque)) = direct.as_mut() {
                let (i, j) = (li[k] as usize, lj[k] as usize);
                let f = b.lane_force::<PLANAR>(e);
                let (fi, ti_acc) = match &mut row {
                    Some((r, fi, ti)) if *r == i => (fi, ti),
                    _ => {
                        if let Some((r, fi, ti)) = row {
                            force[r] = fi;
                            torque[r] = ti;
                        }
                        row = Some((i, force[i], torque[i]));
                        let Some((_, fi, ti)) = &mut row else { unreachable!() };
                        (fi, ti)
                    }
                };
                if PLANAR {
                    // Only the in-plane components (and the torque about z) change.
                    fi.x += f.x;
                    fi.y += f.y;
                    force[j].x -= f.x;
                    force[j].y -= f.y;
                    if ROTATION {
                        ti_acc.z += b.tiz[e];
                        torque[j].z += b.tjz[e];
                    }
                } else {
                    *fi += f;
                    force[j] -= f;
                    if ROTATION {
                        let (ti, tj) = b.lane_torques::<PLANAR>(e);
                        *ti_acc += ti;
                        torque[j] += tj;
                    }
                }
            }
            if let Some((sf, ti, tj)) = slots.as_mut() {
                let r = k - start;
                sf[r] = b.lane_force::<PLANAR>(e);
                if ROTATION {
                    (ti[r], tj[r]) = b.lane_torques::<PLANAR>(e);
                }
            }
        }
        b.finish_range::<SLIDING>(&mut state, from..cursor);
    }
    if let (Some((r, fi, ti)), Some((force, torque))) = (row, direct.as_mut()) {
        force[r] = fi;
        torque[r] = ti;
    }
}

/// Geometry and relative motion of one lane.
struct LaneGeometry {
    normal: DVec3,
    overlap: f64,
    a_i: f64,
    a_j: f64,
    v_rel: DVec3,
    v_n: f64,
}

/// `mercury_contact::rotate_into_plane` with selects instead of early returns (the same
/// operations and results).
#[inline(always)]
fn rotate_into_plane_lane(spring: DVec3, n: DVec3) -> DVec3 {
    let len2 = spring.length_squared();
    let p = spring - n * spring.dot(n);
    let p2 = p.length_squared();
    let rotated = p * (len2 / p2).sqrt();
    let rotated = if p2 == 0.0 { DVec3::ZERO } else { rotated };
    if len2 == 0.0 { spring } else { rotated }
}
