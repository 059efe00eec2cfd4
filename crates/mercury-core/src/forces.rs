//! Force computation: body forces, particle-particle and particle-wall contacts.
//!
//! Summation order (fixed, whatever the thread count): every particle starts from its body
//! force, then adds its pair contacts in ascending `(i, j, image)` order (so partners with a
//! lower index first), then its wall contacts in wall order.

use glam::DVec3;
use mercury_contact::{ContactHistory, ContactInput, LawFeatures, SpeciesTable};
use rayon::prelude::*;

use crate::Simulation;
use crate::integrate::Integrator;
use crate::neighbors::{CarriedContact, WallState};
use crate::periodic::Periodicity;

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
        self.species.features().needs_rotation() || self.particles.angular_velocity.iter().any(|w| *w != DVec3::ZERO)
    }

    fn kernel_settings(&self) -> KernelSettings {
        let window = self.integrator == Integrator::VelocityVerlet;
        let vmax = self.contact_velocity.iter().fold(0.0f64, |m, v| m.max(v.length_squared())).sqrt();
        let wall_vmax = self.walls.iter().fold(0.0f64, |m, w| m.max(w.velocity.length()));
        // |v_n| dt / 2 <= (|v_i| + |v_j|) dt / 2 <= max(vmax, wall speed) dt.
        let window_reach = if window { vmax.max(wall_vmax) * self.dt } else { 0.0 };
        KernelSettings {
            features: self.species.features(),
            rotation: self.rotation_active,
            window,
            dt: self.dt,
            reach: window_reach + self.species.max_range(),
        }
    }

    /// Computes all forces for the current positions (MercuryDPM's `computeAllForces`).
    pub(crate) fn compute_forces(&mut self) {
        let n = self.particles.len();
        let half = 0.5 * self.dt;
        // Velocities seen by dissipative forces.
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
        let ks = self.kernel_settings();
        self.ensure_neighbor_list(ks.reach, ks.features);

        let p = &mut self.particles;
        let g = self.gravity;
        let body = |(f, (im, fixed)): (&mut DVec3, (&f64, &bool))| *f = if *fixed { DVec3::ZERO } else { g / *im };
        if crate::integrate::parallel(n) {
            p.force
                .par_iter_mut()
                .zip(p.inv_mass.par_iter().zip(p.fixed.par_iter()))
                .with_min_len(PARTICLE_CHUNK)
                .for_each(body);
            p.torque.par_iter_mut().with_min_len(PARTICLE_CHUNK).for_each(|t| *t = DVec3::ZERO);
        } else {
            p.force.iter_mut().zip(p.inv_mass.iter().zip(p.fixed.iter())).for_each(body);
            p.torque.iter_mut().for_each(|t| *t = DVec3::ZERO);
        }
        if rayon::current_num_threads() > 1 && n >= 2 * PARTICLE_CHUNK {
            self.pair_forces_parallel(&ks);
        } else {
            self.pair_forces_serial(&ks);
        }
        self.wall_contact_forces(&ks);
        self.forces_valid = true;
    }

    /// Rebuilds the neighbour list when it might miss a contact: a pair outside the list
    /// was at least `margin` beyond touching at the last build and has closed in by at most
    /// twice the largest displacement since.
    pub(crate) fn ensure_neighbor_list(&mut self, reach: f64, features: LawFeatures) {
        let n = self.particles.len();
        let list = &self.list;
        let stale = !list.valid
            || list.ref_pos.len() != n
            || 2.0 * list.max_displacement(&self.particles.position) + reach > list.margin;
        if !stale {
            return;
        }
        let mut carried = if self.pending_contacts.is_empty() {
            self.list.carried()
        } else {
            std::mem::take(&mut self.pending_contacts)
        };
        carried.sort_by_key(|c| c.key);
        let margin = self.skin() + 2.0 * reach;
        self.list.build(
            &self.particles.position,
            &self.particles.radius,
            margin,
            &self.periodicity,
            self.broad_phase.as_mut(),
            &mut self.build_scratch,
            &carried,
            features.history,
            features.tangential,
        );
        self.list_builds += 1;
    }

    /// Pair contacts, one thread, forces added as they are computed.
    fn pair_forces_serial(&mut self, ks: &KernelSettings) {
        let p = &mut self.particles;
        let l = &mut self.list;
        let ctx = PairCtx {
            pos: &p.position,
            radius: &p.radius,
            inv_mass: &p.inv_mass,
            species: &p.species,
            fixed: &p.fixed,
            vc: &self.contact_velocity,
            wc: &self.contact_angular_velocity,
            per: &self.periodicity,
            table: &self.species,
            ks: *ks,
        };
        let keep_hist = !l.history.is_empty();
        let keep_tan = !l.tangential_force.is_empty();
        let (force, torque) = (&mut p.force, &mut p.torque);
        for k in 0..l.i.len() {
            let (i, j) = (l.i[k] as usize, l.j[k] as usize);
            let hist = if keep_hist { l.history[k] } else { ContactHistory::default() };
            match pair_kernel(&ctx, i, j, l.image[k], hist) {
                Some(r) => {
                    l.active[k] = true;
                    l.normal_force[k] = r.normal_force;
                    if keep_tan {
                        l.tangential_force[k] = r.tangential_force;
                    }
                    if keep_hist {
                        l.history[k] = r.history;
                    }
                    force[i] += r.force;
                    force[j] -= r.force;
                    if ks.rotation {
                        torque[i] += r.torque_i;
                        torque[j] += r.torque_j;
                    }
                }
                None => {
                    if l.active[k] {
                        l.active[k] = false;
                        if keep_hist {
                            l.history[k] = ContactHistory::default();
                        }
                    }
                }
            }
        }
    }

    /// Pair contacts on several threads: each entry's result goes to its own slot, then
    /// every particle sums its slots in the same order as [`Self::pair_forces_serial`]
    /// adds them (lower partners first, ascending entry), so results are bit-identical to
    /// one thread.
    fn pair_forces_parallel(&mut self, ks: &KernelSettings) {
        let p = &mut self.particles;
        let l = &mut self.list;
        let m = l.i.len();
        let keep_hist = !l.history.is_empty();
        let keep_tan = !l.tangential_force.is_empty();
        l.slot_force.resize(m, DVec3::ZERO);
        if ks.rotation {
            l.slot_torque_i.resize(m, DVec3::ZERO);
            l.slot_torque_j.resize(m, DVec3::ZERO);
        }
        {
            let ctx = PairCtx {
                pos: &p.position,
                radius: &p.radius,
                inv_mass: &p.inv_mass,
                species: &p.species,
                fixed: &p.fixed,
                vc: &self.contact_velocity,
                wc: &self.contact_angular_velocity,
                per: &self.periodicity,
                table: &self.species,
                ks: *ks,
            };
            let (li, lj, limage) = (&l.i, &l.j, &l.image);
            let chunks = EntryChunks::split(
                &mut l.active,
                &mut l.normal_force,
                &mut l.tangential_force,
                &mut l.history,
                &mut l.slot_force,
                &mut l.slot_torque_i,
                &mut l.slot_torque_j,
                PAIR_CHUNK,
            );
            chunks.into_par_iter().for_each(|c| {
                for e in 0..c.active.len() {
                    let k = c.start + e;
                    let (i, j) = (li[k] as usize, lj[k] as usize);
                    let hist = if keep_hist { c.history[e] } else { ContactHistory::default() };
                    match pair_kernel(&ctx, i, j, limage[k], hist) {
                        Some(r) => {
                            c.active[e] = true;
                            c.normal_force[e] = r.normal_force;
                            if keep_tan {
                                c.tangential_force[e] = r.tangential_force;
                            }
                            if keep_hist {
                                c.history[e] = r.history;
                            }
                            c.slot_force[e] = r.force;
                            if ks.rotation {
                                c.slot_torque_i[e] = r.torque_i;
                                c.slot_torque_j[e] = r.torque_j;
                            }
                        }
                        None => {
                            if c.active[e] {
                                c.active[e] = false;
                                if keep_hist {
                                    c.history[e] = ContactHistory::default();
                                }
                            }
                        }
                    }
                }
            });
        }
        // Gather, in the order of the serial scatter: entries where the particle is `j`
        // (all with a lower `i`, ascending entry), then entries where it is `i`.
        let (active, slot_f, slot_ti, slot_tj) = (&l.active, &l.slot_force, &l.slot_torque_i, &l.slot_torque_j);
        let (row_start, col_start, col_idx) = (&l.row_start, &l.col_start, &l.col_idx);
        let rotation = ks.rotation;
        p.force.par_chunks_mut(PARTICLE_CHUNK).zip(p.torque.par_chunks_mut(PARTICLE_CHUNK)).enumerate().for_each(
            |(c, (fs, ts))| {
                for (e, (f, t)) in fs.iter_mut().zip(ts.iter_mut()).enumerate() {
                    let o = c * PARTICLE_CHUNK + e;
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

    /// Particle-wall contacts (after all pair contacts, per particle in wall order).
    fn wall_contact_forces(&mut self, ks: &KernelSettings) {
        for wf in &mut self.wall_force {
            *wf = DVec3::ZERO;
        }
        let old = std::mem::take(&mut self.wall_states);
        if self.walls.is_empty() {
            return;
        }
        let p = &mut self.particles;
        let vc = &self.contact_velocity;
        let wc = &self.contact_angular_velocity;
        let mut states = Vec::with_capacity(old.len());
        let mut cursor = 0;
        for i in 0..p.len() {
            if p.fixed[i] {
                continue;
            }
            for (w, wall) in self.walls.iter().enumerate() {
                let Some(c) = wall.contact_within(p.position[i], p.radius[i], ks.reach) else { continue };
                let overlap = p.radius[i] - c.distance;
                let normal = -c.normal;
                let a_i = p.radius[i] - 0.5 * overlap;
                let mut v_rel = vc[i] - wall.velocity;
                let w_rel = if ks.rotation {
                    v_rel -= (wc[i] * a_i).cross(normal);
                    wc[i]
                } else {
                    DVec3::ZERO
                };
                let v_n = v_rel.dot(normal);
                let input = ContactInput {
                    overlap,
                    normal,
                    normal_velocity: v_n,
                    tangential_velocity: v_rel - normal * v_n,
                    angular_velocity: w_rel,
                    radius: p.radius[i],
                    mass: 1.0 / p.inv_mass[i],
                    dt: ks.dt,
                    window: ks.window,
                };
                let key = (i as u32, w as u32);
                while cursor < old.len() && (old[cursor].particle, old[cursor].wall) < key {
                    cursor += 1;
                }
                let mut hist = match old.get(cursor) {
                    Some(s) if (s.particle, s.wall) == key => s.history,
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
                if ks.rotation {
                    p.torque[i] += out.torque - normal.cross(out.tangential_force) * a_i;
                }
                states.push(WallState {
                    particle: i as u32,
                    wall: w as u32,
                    normal_force: out.normal_force,
                    tangential_force: out.tangential_force,
                    history: hist,
                });
            }
        }
        self.wall_states = states;
    }

    /// Active pair contacts as carried state (used by restart and removal).
    pub(crate) fn carried_contacts(&self) -> Vec<CarriedContact> {
        if !self.pending_contacts.is_empty() {
            return self.pending_contacts.clone();
        }
        if self.list.valid { self.list.carried() } else { Vec::new() }
    }
}

/// Entries per parallel task in the pair pass (fixed: results never depend on it).
const PAIR_CHUNK: usize = 4096;
/// Particles per parallel task.
pub(crate) const PARTICLE_CHUNK: usize = 1024;

/// What the pair kernel reads.
struct PairCtx<'a> {
    pos: &'a [DVec3],
    radius: &'a [f64],
    inv_mass: &'a [f64],
    species: &'a [u32],
    fixed: &'a [bool],
    vc: &'a [DVec3],
    wc: &'a [DVec3],
    per: &'a Periodicity,
    table: &'a SpeciesTable,
    ks: KernelSettings,
}

/// What one pair contributes.
struct PairResult {
    normal_force: f64,
    tangential_force: DVec3,
    history: ContactHistory,
    /// Force on `i` (`j` gets its negative).
    force: DVec3,
    torque_i: DVec3,
    torque_j: DVec3,
}

/// One pair: `None` when it exerts no force (and does not overlap).
#[inline(always)]
fn pair_kernel(c: &PairCtx, i: usize, j: usize, code: u8, mut hist: ContactHistory) -> Option<PairResult> {
    if c.fixed[i] && c.fixed[j] {
        return None;
    }
    let d = c.pos[i] - (c.pos[j] + c.per.shift(code));
    let dist2 = d.length_squared();
    let rsum = c.radius[i] + c.radius[j];
    let cut = rsum + c.ks.reach;
    if dist2 >= cut * cut {
        return None;
    }
    let (normal, dist) = normal_and_distance(d, dist2);
    let overlap = rsum - dist;
    let law = c.table.pair(c.species[i] as usize, c.species[j] as usize);
    let mut v_rel = c.vc[i] - c.vc[j] - c.per.velocity_shift(code);
    let (a_i, a_j) = (c.radius[i] - 0.5 * overlap, c.radius[j] - 0.5 * overlap);
    let w_rel = if c.ks.rotation {
        v_rel -= (c.wc[i] * a_i + c.wc[j] * a_j).cross(normal);
        c.wc[i] - c.wc[j]
    } else {
        DVec3::ZERO
    };
    let v_n = v_rel.dot(normal);
    let input = ContactInput {
        overlap,
        normal,
        normal_velocity: v_n,
        tangential_velocity: v_rel - normal * v_n,
        angular_velocity: w_rel,
        radius: effective_radius(c.radius[i], c.radius[j]),
        mass: 1.0 / (c.inv_mass[i] + c.inv_mass[j]),
        dt: c.ks.dt,
        window: c.ks.window,
    };
    let out = law.compute(&input, &mut hist);
    if out.normal_force == 0.0 && out.tangential_force == DVec3::ZERO && out.torque == DVec3::ZERO && overlap <= 0.0 {
        return None;
    }
    let force = normal * out.normal_force + out.tangential_force;
    let (torque_i, torque_j) = if c.ks.rotation {
        let nxt = normal.cross(out.tangential_force);
        (out.torque - nxt * a_i, -out.torque - nxt * a_j)
    } else {
        (DVec3::ZERO, DVec3::ZERO)
    };
    Some(PairResult {
        normal_force: out.normal_force,
        tangential_force: out.tangential_force,
        history: hist,
        force,
        torque_i,
        torque_j,
    })
}

/// Mutable per-entry state of one parallel task.
struct EntryChunk<'a> {
    start: usize,
    active: &'a mut [bool],
    normal_force: &'a mut [f64],
    tangential_force: &'a mut [DVec3],
    history: &'a mut [ContactHistory],
    slot_force: &'a mut [DVec3],
    slot_torque_i: &'a mut [DVec3],
    slot_torque_j: &'a mut [DVec3],
}

/// Splits `s` into pieces of `chunk` (an empty slice gives empty pieces: arrays a scene does
/// not need stay empty).
fn pieces<T>(mut s: &mut [T], n_chunks: usize, chunk: usize) -> Vec<&mut [T]> {
    let mut out = Vec::with_capacity(n_chunks);
    for _ in 0..n_chunks {
        let take = chunk.min(s.len());
        let (a, b) = s.split_at_mut(take);
        out.push(a);
        s = b;
    }
    out
}

struct EntryChunks;

impl EntryChunks {
    #[allow(clippy::too_many_arguments)]
    fn split<'a>(
        active: &'a mut [bool],
        normal_force: &'a mut [f64],
        tangential_force: &'a mut [DVec3],
        history: &'a mut [ContactHistory],
        slot_force: &'a mut [DVec3],
        slot_torque_i: &'a mut [DVec3],
        slot_torque_j: &'a mut [DVec3],
        chunk: usize,
    ) -> Vec<EntryChunk<'a>> {
        let m = active.len();
        let n_chunks = m.div_ceil(chunk);
        let mut a = pieces(active, n_chunks, chunk).into_iter();
        let mut nf = pieces(normal_force, n_chunks, chunk).into_iter();
        let mut tf = pieces(tangential_force, n_chunks, chunk).into_iter();
        let mut h = pieces(history, n_chunks, chunk).into_iter();
        let mut sf = pieces(slot_force, n_chunks, chunk).into_iter();
        let mut ti = pieces(slot_torque_i, n_chunks, chunk).into_iter();
        let mut tj = pieces(slot_torque_j, n_chunks, chunk).into_iter();
        (0..n_chunks)
            .map(|c| EntryChunk {
                start: c * chunk,
                active: a.next().unwrap_or_default(),
                normal_force: nf.next().unwrap_or_default(),
                tangential_force: tf.next().unwrap_or_default(),
                history: h.next().unwrap_or_default(),
                slot_force: sf.next().unwrap_or_default(),
                slot_torque_i: ti.next().unwrap_or_default(),
                slot_torque_j: tj.next().unwrap_or_default(),
            })
            .collect()
    }
}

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
