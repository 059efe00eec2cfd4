//! Force computation: body forces, particle-particle and particle-wall contacts.
//!
//! Summation order (fixed, whatever the thread count): every particle starts from its body
//! force, then adds its pair contacts in ascending `(i, j, image)` order (so partners with a
//! lower index first), then its wall contacts in wall order.

use glam::DVec3;
use mercury_contact::{ContactHistory, ContactInput, HistoryLayout, LawFeatures};
use rayon::prelude::*;

use crate::Simulation;
use crate::integrate::Integrator;
use crate::neighbors::{CarriedContact, PairList, WallState};
use crate::pairs::{
    AnyShape, EntryState, HertzMindlin, HertzMindlinRollingTorsion, Linear, LinearSliding, PAIR_CHUNK, PairCtx, Shape,
    Sink, gather_slots, pieces,
};
use crate::simd::{SimdLevel, WithReal};

/// Unit vector from `b` to `a` and the distance, with a fixed fallback direction when the
/// centres coincide.
#[inline(always)]
pub(crate) fn normal_and_distance(d: DVec3, dist2: f64) -> (DVec3, f64) {
    let dist = dist2.sqrt();
    if dist > 0.0 { (d * (1.0 / dist), dist) } else { (DVec3::X, 0.0) }
}

/// Effective radius of a pair.
#[inline(always)]
pub(crate) fn effective_radius(a: f64, b: f64) -> f64 {
    a * b / (a + b)
}

/// The species table's summary the force pass reads every step ([`Simulation::law_summary`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LawSummary {
    pub features: LawFeatures,
    pub layout: HistoryLayout,
    pub max_range: f64,
}

/// What the kernels need to know about the scene, computed once per force computation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KernelSettings {
    pub features: LawFeatures,
    pub rotation: bool,
    pub window: bool,
    pub dt: f64,
    /// Distance beyond touching within which a pair may feel a force this step.
    pub reach: f64,
}

impl Simulation {
    /// Whether rotation must be integrated: a law produces torques, or a particle spins.
    pub(crate) fn rotation_needed(&self) -> bool {
        self.full_model
            || self.species.features().needs_rotation()
            || self.particles.angular_velocity.iter().any(|w| *w != DVec3::ZERO)
    }

    /// The SIMD level of the pair kernel: the forced one, else the widest the CPU has
    /// (scalar with the reference kernel).
    pub(crate) fn simd_level(&self) -> SimdLevel {
        match self.simd {
            Some(l) if l.available() => l,
            _ if self.reference_kernels => SimdLevel::Scalar,
            _ => SimdLevel::detect(),
        }
    }

    /// What the force pass needs from the species table, computed once and kept until the
    /// table changes ([`Simulation::species_mut`], [`Simulation::add_species`] clear it):
    /// three passes over every pair law per step were 7 % of a one-particle step.
    fn law_summary(&mut self) -> LawSummary {
        *self.law_summary.get_or_insert_with(|| LawSummary {
            features: self.species.features(),
            layout: self.species.history_layout(),
            max_range: self.species.max_range(),
        })
    }

    fn kernel_settings(&self, vmax: f64, laws: &LawSummary) -> KernelSettings {
        let window = self.integrator == Integrator::VelocityVerlet;
        // The wall's material velocity is affine in position: over the (padded) domain box its
        // largest magnitude is at a corner. Particles outside the box see a looser bound only
        // through the skin.
        let rmax = self.particles.radius.iter().fold(0.0f64, |m, &r| m.max(r));
        let (lo, hi) = (self.domain_min - DVec3::splat(rmax), self.domain_max + DVec3::splat(rmax));
        let wall_vmax = self.walls.iter().fold(0.0f64, |m, w| {
            if w.angular_velocity() == DVec3::ZERO {
                return m.max(w.velocity.length());
            }
            (0..8).fold(m, |m, c| {
                let corner = DVec3::new(
                    if c & 1 == 0 { lo.x } else { hi.x },
                    if c & 2 == 0 { lo.y } else { hi.y },
                    if c & 4 == 0 { lo.z } else { hi.z },
                );
                m.max(w.velocity_at(corner).length())
            })
        });
        // |v_n| dt / 2 <= (|v_i| + |v_j|) dt / 2 <= max(vmax, wall speed) dt.
        let window_reach = if window { vmax.max(wall_vmax) * self.dt.abs() } else { 0.0 };
        KernelSettings {
            features: laws.features,
            rotation: self.rotation_active,
            window,
            dt: self.dt,
            reach: window_reach + laws.max_range,
        }
    }

    /// Computes all forces for the current positions (MercuryDPM's `computeAllForces`).
    pub(crate) fn compute_forces(&mut self) {
        let n = self.particles.len();
        let half = 0.5 * self.dt;
        let prepared = match self.prepared.take() {
            // The drift pass already predicted the contact velocities.
            Some(p) if self.contact_velocity.len() == n => p,
            _ => {
                // Velocities seen by dissipative forces (from the old forces, still intact).
                let p = &self.particles;
                let predicted = self.integrator == Integrator::VelocityVerlet;
                predict(&mut self.contact_velocity, &p.velocity, &p.force, &p.inv_mass, half, predicted);
                if self.rotation_active {
                    predict(
                        &mut self.contact_angular_velocity,
                        &p.angular_velocity,
                        &p.torque,
                        &p.inv_inertia,
                        half,
                        predicted,
                    );
                } else {
                    self.contact_angular_velocity.clear();
                }
                let list = &self.list;
                let fresh = list.valid && list.ref_pos.len() == n;
                crate::integrate::Prepared {
                    max_displacement: if fresh { list.max_displacement(&p.position) } else { f64::NAN },
                    vmax: self.contact_velocity.iter().fold(0.0f64, |m, v| m.max(v.length_squared())).sqrt(),
                    non_finite: None,
                }
            }
        };
        // Body forces (the old forces are used up now).
        let p = &mut self.particles;
        let g = self.gravity;
        let body = |(f, (im, fixed)): (&mut DVec3, (&f64, &bool))| *f = if *fixed { DVec3::ZERO } else { g / *im };
        if crate::integrate::parallel(n) {
            p.force
                .par_iter_mut()
                .zip(p.inv_mass.par_iter().zip(p.fixed.par_iter()))
                .with_min_len(PARTICLE_CHUNK)
                .for_each(body);
            if self.rotation_active {
                p.torque.par_iter_mut().with_min_len(PARTICLE_CHUNK).for_each(|t| *t = DVec3::ZERO);
            }
        } else {
            p.force.iter_mut().zip(p.inv_mass.iter().zip(p.fixed.iter())).for_each(body);
            if self.rotation_active {
                p.torque.iter_mut().for_each(|t| *t = DVec3::ZERO);
            }
        }
        let laws = self.law_summary();
        let ks = self.kernel_settings(prepared.vmax, &laws);
        self.ensure_neighbor_list(ks.reach, ks.features, laws.layout, prepared.max_displacement);
        self.pair_forces(&ks);
        self.wall_contact_forces(&ks);
        self.forces_valid = true;
    }

    /// Rebuilds the neighbour list when it might miss a contact: a pair outside the list
    /// was at least `margin` beyond touching at the last build and has closed in by at most
    /// twice the largest displacement since.
    pub(crate) fn ensure_neighbor_list(
        &mut self,
        reach: f64,
        features: LawFeatures,
        parts: HistoryLayout,
        max_displacement: f64,
    ) {
        if self.list.valid && self.list.history.layout != parts {
            // The laws changed (e.g. a hook switched friction on): the stored history parts
            // differ, so rebuild, carrying every contact over.
            self.list.valid = false;
        }
        let n = self.particles.len();
        let list = &self.list;
        // NaN (no fresh list) compares false: stale.
        let fits = 2.0 * max_displacement + reach <= list.margin;
        let stale = !list.valid || list.ref_pos.len() != n || !fits;
        if !stale {
            return;
        }
        let mut carried = if self.pending_contacts.is_empty() {
            self.list.carried()
        } else {
            std::mem::take(&mut self.pending_contacts)
        };
        carried.sort_by_key(|c| c.key);
        self.choose_broad_phase();
        let margin = self.skin() + 2.0 * reach;
        self.list.build(
            &self.particles.position,
            &self.particles.radius,
            margin,
            &self.periodicity,
            self.broad_phase.as_mut(),
            &mut self.build_scratch,
            &carried,
            parts,
            features.tangential,
        );
        self.list_builds += 1;
    }

    /// The particle-particle pass (one kernel for every law, see [`crate::pairs`]).
    fn pair_forces(&mut self, ks: &KernelSettings) {
        if self.list.i.is_empty() {
            // No pair within reach (one particle, a dilute gas between rebuilds): the kernel
            // would only set up its context and block buffer (63 % of the free fall's
            // instructions per step, measured with callgrind) to visit no entry.
            return;
        }
        let level = self.simd_level();
        let p = &mut self.particles;
        let ctx = PairCtx {
            pos: &p.position,
            radius: &p.radius,
            inv_mass: &p.inv_mass,
            species: &p.species,
            fixed: &p.fixed,
            vc: &self.contact_velocity,
            wc: &self.contact_angular_velocity,
            images: crate::periodic::ImageTable::new(&self.periodicity),
            vh: &p.velocity,
            wh: &p.angular_velocity,
            table: &self.species,
            uniform: self.species.uniform_law().copied(),
            any_fixed: self.any_fixed,
            ks: *ks,
        };
        let par = rayon::current_num_threads() > 1 && p.position.len() >= 2 * PARTICLE_CHUNK;
        run_pairs(&mut self.list, &mut p.force, &mut p.torque, &ctx, level, par);
    }

    /// Particle-wall contacts (after all pair contacts, per particle in wall order).
    fn wall_contact_forces(&mut self, ks: &KernelSettings) {
        for wf in &mut self.wall_force {
            *wf = DVec3::ZERO;
        }
        for wt in &mut self.wall_torque {
            *wt = DVec3::ZERO;
        }
        let mut old = std::mem::take(&mut self.wall_states);
        if self.walls.is_empty() {
            return;
        }
        let p = &mut self.particles;
        let vc = &self.contact_velocity;
        let wc = &self.contact_angular_velocity;
        // Last step's buffer is reused: no allocation per step while a contact lasts.
        let mut states = std::mem::take(&mut self.wall_states_spare);
        states.clear();
        let mut cursor = 0;
        // Coincident contacts (two walls, one surface) count once: crate::coincident.
        let seen = &mut self.seen_wall_contacts;
        let scratch = &mut self.mesh_scratch;
        for i in 0..p.len() {
            if p.fixed[i] {
                continue;
            }
            seen.clear();
            for (w, wall) in self.walls.iter().enumerate() {
                // A mesh may touch a particle at several points (a concave corner); any other
                // wall at one.
                let one;
                let found: &[mercury_geometry::WallContact] = if wall.mesh().is_some() {
                    wall.mesh_contacts_within(p.position[i], p.radius[i], ks.reach, scratch);
                    &scratch.contacts
                } else {
                    one = wall.contact_within(p.position[i], p.radius[i], ks.reach);
                    one.as_slice()
                };
                let key = (i as u32, w as u32);
                while cursor < old.len() && (old[cursor].particle, old[cursor].wall) < key {
                    cursor += 1;
                }
                let run = old[cursor..].iter().take_while(|s| (s.particle, s.wall) == key).count();
                // Which old state each contact continues (history per mesh, matched by normal).
                let assigned = crate::coincident::match_histories(&old[cursor..cursor + run], found);
                for (k, &c) in found.iter().enumerate() {
                    if seen.coincides(w as u32, c.normal, c.distance, p.radius[i], i) {
                        continue;
                    }
                    let overlap = p.radius[i] - c.distance;
                    let normal = -c.normal;
                    let a_i = p.radius[i] - 0.5 * overlap;
                    let contact_point = p.position[i] + c.normal * (p.radius[i] - 0.5 * overlap);
                    let wall_velocity = wall.velocity_at(contact_point);
                    let mut v_rel = vc[i] - wall_velocity;
                    // Half-step velocities advance the springs (see ContactInput::spring_velocity).
                    let mut v_spring = p.velocity[i] - wall_velocity;
                    let (w_rel, w_spring) = if ks.rotation {
                        v_rel -= (wc[i] * a_i).cross(normal);
                        v_spring -= (p.angular_velocity[i] * a_i).cross(normal);
                        (wc[i], p.angular_velocity[i])
                    } else {
                        (DVec3::ZERO, DVec3::ZERO)
                    };
                    let v_n = v_rel.dot(normal);
                    let input = ContactInput {
                        overlap,
                        normal,
                        normal_velocity: v_n,
                        tangential_velocity: v_rel - normal * v_n,
                        angular_velocity: w_rel,
                        spring_velocity: v_spring - normal * v_spring.dot(normal),
                        spring_angular_velocity: w_spring,
                        radius: p.radius[i],
                        mass: 1.0 / p.inv_mass[i],
                        dt: ks.dt,
                        window: ks.window,
                    };
                    // The history of this particle and wall (of a mesh: the old state assigned
                    // to this contact; it follows the particle across triangles).
                    let mut hist = match assigned.get(k) {
                        Some(&Some(o)) => old[cursor + o as usize].history,
                        _ => ContactHistory::default(),
                    };
                    let law = self.species.pair(p.species[i] as usize, wall.species);
                    let out = law.compute(&input, &mut hist);
                    if out.normal_force == 0.0
                        && out.tangential_force == DVec3::ZERO
                        && out.torque == DVec3::ZERO
                        && overlap <= 0.0
                    {
                        continue;
                    }
                    let f = normal * out.normal_force + out.tangential_force;
                    p.force[i] += f;
                    self.wall_force[w] -= f;
                    // About the wall's pivot: the force at the contact point and the couple.
                    self.wall_torque[w] -= (contact_point - wall.pivot()).cross(f) + out.torque;
                    if ks.rotation {
                        p.torque[i] += out.torque - normal.cross(out.tangential_force) * a_i;
                    }
                    states.push(WallState {
                        particle: i as u32,
                        wall: w as u32,
                        normal_force: out.normal_force,
                        tangential_force: out.tangential_force,
                        history: hist,
                        normal: c.normal,
                    });
                }
            }
        }
        self.wall_states = states;
        old.clear();
        self.wall_states_spare = old;
        if self.seen_wall_contacts.found_any() {
            self.note_coincident_walls();
        }
    }

    /// Active pair contacts as carried state (used by restart and removal).
    pub(crate) fn carried_contacts(&self) -> Vec<CarriedContact> {
        if !self.pending_contacts.is_empty() {
            return self.pending_contacts.clone();
        }
        if self.list.valid { self.list.carried() } else { Vec::new() }
    }
}

/// Particles per parallel task.
pub(crate) const PARTICLE_CHUNK: usize = 1024;

/// `out = v + (F * inv_m) * half` (the predicted velocity), or `out = v`.
fn predict(out: &mut Vec<DVec3>, v: &[DVec3], f: &[DVec3], inv_m: &[f64], half: f64, predicted: bool) {
    out.resize(v.len(), DVec3::ZERO);
    if !predicted {
        out.copy_from_slice(v);
        return;
    }
    let one = |(o, (v, (f, im))): (&mut DVec3, (&DVec3, (&DVec3, &f64)))| *o = *v + *f * (*im * half);
    if crate::integrate::parallel(v.len()) {
        out.par_iter_mut()
            .zip(v.par_iter().zip(f.par_iter().zip(inv_m.par_iter())))
            .with_min_len(PARTICLE_CHUNK)
            .for_each(one);
    } else {
        out.iter_mut().zip(v.iter().zip(f.iter().zip(inv_m.iter()))).for_each(one);
    }
}

/// One run of the pair kernel over a range of entries, for [`dispatch`], compiled for the
/// law composition `S`.
struct KernelRun<'a, 'b, S> {
    ctx: &'a PairCtx<'b>,
    lists: (&'a [u32], &'a [u32], &'a [u8]),
    state: EntryState<'a>,
    sink: Sink<'a>,
    shape: std::marker::PhantomData<S>,
}

impl<S: Shape> WithReal for KernelRun<'_, '_, S> {
    type Output = ();
    #[inline(always)]
    fn run<R: mercury_contact::Real>(self) {
        crate::pairs::run::<R, S>(self.ctx, self.lists, self.state, self.sink);
    }
}

/// The one place the kernel is instantiated: once per SIMD level with the general law
/// composition, and on the AVX2 x4 and AVX-512 levels once more per common composition of a
/// uniform law (the scalar and AVX2 x8 levels, for machines without AVX2 and for tests, run
/// the general code: the same formulas, so the same bits).
#[inline(never)]
fn run_range(level: SimdLevel, ctx: &PairCtx, lists: (&[u32], &[u32], &[u8]), state: EntryState, sink: Sink) {
    fn go<S: Shape>(level: SimdLevel, ctx: &PairCtx, lists: (&[u32], &[u32], &[u8]), state: EntryState, sink: Sink) {
        let run = KernelRun::<S> { ctx, lists, state, sink, shape: std::marker::PhantomData };
        S::dispatch(level, run);
    }
    let specialised = cfg!(target_arch = "x86_64") && matches!(level, SimdLevel::Avx2 | SimdLevel::Avx512);
    match ctx.uniform.as_ref().filter(|_| specialised) {
        Some(l) if Linear::matches(l) => go::<Linear>(level, ctx, lists, state, sink),
        Some(l) if LinearSliding::matches(l) => go::<LinearSliding>(level, ctx, lists, state, sink),
        Some(l) if HertzMindlin::matches(l) => go::<HertzMindlin>(level, ctx, lists, state, sink),
        Some(l) if HertzMindlinRollingTorsion::matches(l) => {
            go::<HertzMindlinRollingTorsion>(level, ctx, lists, state, sink)
        }
        _ => go::<AnyShape>(level, ctx, lists, state, sink),
    }
}

/// Runs the pair kernel on one or several threads.
fn run_pairs(
    list: &mut PairList,
    force: &mut [DVec3],
    torque: &mut [DVec3],
    c: &PairCtx,
    level: SimdLevel,
    parallel: bool,
) {
    let lists = (&list.i[..], &list.j[..], &list.image[..]);
    let h = &mut list.history;
    if !parallel {
        let state = EntryState {
            offset: 0,
            active: &mut list.active,
            normal_force: &mut list.normal_force,
            tangential_force: &mut list.tangential_force,
            sliding: &mut h.sliding,
            rolling: &mut h.rolling,
            torsion: &mut h.torsion,
            max_overlap: &mut h.max_overlap,
            bonded: &mut h.bonded,
        };
        run_range(level, c, lists, state, Sink::Direct { force, torque, row: (usize::MAX, DVec3::ZERO, DVec3::ZERO) });
        return;
    }
    let m = list.i.len();
    let rotation = c.ks.rotation;
    list.slot_force.resize(m, DVec3::ZERO);
    if rotation {
        list.slot_torque_i.resize(m, DVec3::ZERO);
        list.slot_torque_j.resize(m, DVec3::ZERO);
    }
    {
        let n_chunks = m.div_ceil(PAIR_CHUNK);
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
        chunks.into_par_iter().for_each(|(ci, ((((((((((active, nf), tf), sl), ro), to), mo), bo), sf), ti), tj))| {
            let state = EntryState {
                offset: ci * PAIR_CHUNK,
                active,
                normal_force: nf,
                tangential_force: tf,
                sliding: sl,
                rolling: ro,
                torsion: to,
                max_overlap: mo,
                bonded: bo,
            };
            // Dispatched per task: the target features do not cross into rayon's closures.
            let sink = Sink::Slots { force: sf, torque_i: ti, torque_j: tj };
            run_range(level, c, lists, state, sink);
        });
    }
    gather_slots(list, force, torque, rotation);
}
