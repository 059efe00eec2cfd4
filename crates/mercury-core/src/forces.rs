//! Force computation: body forces, particle-particle and particle-wall contacts.
//!
//! Summation order (fixed, whatever the thread count): every particle starts from its body
//! force, then adds its pair contacts in ascending `(i, j, image)` order (so partners with a
//! lower index first), then its wall contacts in wall order.

use glam::DVec3;
use mercury_contact::{ContactHistory, ContactInput, LawFeatures, reduced_mass};

use crate::Simulation;
use crate::integrate::Integrator;
use crate::neighbors::{CarriedContact, WallState};

/// Unit vector from `b` to `a` and the distance, with a fixed fallback direction when the
/// centres coincide.
#[inline(always)]
pub(crate) fn normal_and_distance(d: DVec3, dist2: f64) -> (DVec3, f64) {
    let dist = dist2.sqrt();
    if dist > 0.0 { (d / dist, dist) } else { (DVec3::X, 0.0) }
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
        self.contact_velocity.clear();
        self.contact_angular_velocity.clear();
        match self.integrator {
            Integrator::VelocityVerlet => {
                self.contact_velocity
                    .extend((0..n).map(|i| p.velocity[i] + p.force[i] * (p.inv_mass[i] * half)));
                if self.rotation_active {
                    self.contact_angular_velocity.extend(
                        (0..n).map(|i| p.angular_velocity[i] + p.torque[i] * (p.inv_inertia[i] * half)),
                    );
                }
            }
            Integrator::VelocityVerletHalfStep => {
                self.contact_velocity.extend_from_slice(&p.velocity);
                if self.rotation_active {
                    self.contact_angular_velocity.extend_from_slice(&p.angular_velocity);
                }
            }
        }
        let ks = self.kernel_settings();
        self.ensure_neighbor_list(ks.reach, ks.features);

        let p = &mut self.particles;
        for i in 0..n {
            p.force[i] = if p.fixed[i] { DVec3::ZERO } else { self.gravity / p.inv_mass[i] };
            p.torque[i] = DVec3::ZERO;
        }
        self.pair_forces_serial(&ks);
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
        let vc = &self.contact_velocity;
        let wc = &self.contact_angular_velocity;
        let per = &self.periodicity;
        let keep_hist = !l.history.is_empty();
        let keep_tan = !l.tangential_force.is_empty();
        for k in 0..l.i.len() {
            let (i, j, code) = (l.i[k] as usize, l.j[k] as usize, l.image[k]);
            if p.fixed[i] && p.fixed[j] {
                l.active[k] = false;
                continue;
            }
            let d = p.position[i] - (p.position[j] + per.shift(code));
            let dist2 = d.length_squared();
            let rsum = p.radius[i] + p.radius[j];
            let cut = rsum + ks.reach;
            if dist2 >= cut * cut {
                if l.active[k] {
                    l.active[k] = false;
                    if keep_hist {
                        l.history[k] = ContactHistory::default();
                    }
                }
                continue;
            }
            let (normal, dist) = normal_and_distance(d, dist2);
            let overlap = rsum - dist;
            let law = self.species.pair(p.species[i] as usize, p.species[j] as usize);
            let mut v_rel = vc[i] - vc[j] - per.velocity_shift(code);
            let (a_i, a_j) = (p.radius[i] - 0.5 * overlap, p.radius[j] - 0.5 * overlap);
            let w_rel = if ks.rotation {
                v_rel -= (wc[i] * a_i + wc[j] * a_j).cross(normal);
                wc[i] - wc[j]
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
                radius: effective_radius(p.radius[i], p.radius[j]),
                mass: reduced_mass(1.0 / p.inv_mass[i], 1.0 / p.inv_mass[j]),
                dt: ks.dt,
                window: ks.window,
            };
            let mut hist = if keep_hist { l.history[k] } else { ContactHistory::default() };
            let out = law.compute(&input, &mut hist);
            if out.normal_force == 0.0
                && out.tangential_force == DVec3::ZERO
                && out.torque == DVec3::ZERO
                && overlap <= 0.0
            {
                if l.active[k] {
                    l.active[k] = false;
                    if keep_hist {
                        l.history[k] = ContactHistory::default();
                    }
                }
                continue;
            }
            l.active[k] = true;
            l.normal_force[k] = out.normal_force;
            if keep_tan {
                l.tangential_force[k] = out.tangential_force;
            }
            if keep_hist {
                l.history[k] = hist;
            }
            let f = normal * out.normal_force + out.tangential_force;
            p.force[i] += f;
            p.force[j] -= f;
            if ks.rotation {
                let nxt = normal.cross(out.tangential_force);
                p.torque[i] += out.torque - nxt * a_i;
                p.torque[j] += -out.torque - nxt * a_j;
            }
        }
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
