//! Force computation: body forces, particle-particle and particle-wall contacts.

use glam::DVec3;
use mercury_contact::NormalModel;

use crate::Simulation;
use crate::contacts::{PairContact, WallContactRecord};
use crate::integrate::Integrator;

/// Normal force magnitude (positive = repulsive) for a law at overlap `delta` and normal
/// relative velocity `v_n`. With `window = Some(dt)` the sample is the window average of
/// [`mercury_contact::LinearViscoelastic::window_force`] (non-zero down to overlap
/// `-|v_n| dt / 2`); with `None`, the plain law for positive overlap only (MercuryDPM).
#[inline(always)]
fn normal_force(law: &NormalModel, overlap: f64, v_n: f64, window: Option<f64>) -> f64 {
    match (law, window) {
        (NormalModel::LinearViscoelastic(l), Some(dt)) => l.window_force(overlap, v_n, dt),
        (NormalModel::LinearViscoelastic(l), None) => {
            if overlap > 0.0 {
                l.force(overlap, v_n)
            } else {
                0.0
            }
        }
    }
}

/// Unit vector from `b` to `a` and the distance, with a fixed fallback direction when the
/// centres coincide.
#[inline(always)]
pub(crate) fn normal_and_distance(d: DVec3, dist2: f64) -> (DVec3, f64) {
    let dist = dist2.sqrt();
    if dist > 0.0 { (d / dist, dist) } else { (DVec3::X, 0.0) }
}

impl Simulation {
    /// Computes all forces for the current positions (MercuryDPM's `computeAllForces`).
    ///
    /// Every force on a particle is summed in a fixed order: body force, then its
    /// particle contacts in ascending `(i, j)` order, then its wall contacts in wall order.
    pub(crate) fn compute_forces(&mut self) {
        let n = self.particles.len();
        let half = 0.5 * self.dt;
        // Velocity seen by dissipative forces.
        self.contact_velocity.clear();
        let p = &self.particles;
        match self.integrator {
            Integrator::VelocityVerlet => {
                self.contact_velocity.extend((0..n).map(|i| p.velocity[i] + p.force[i] * (p.inv_mass[i] * half)))
            }
            Integrator::VelocityVerletHalfStep => self.contact_velocity.extend_from_slice(&p.velocity),
        }

        let p = &mut self.particles;
        for i in 0..n {
            p.force[i] = if p.fixed[i] { DVec3::ZERO } else { self.gravity / p.inv_mass[i] };
            p.torque[i] = DVec3::ZERO;
        }

        // Contact boundaries are resolved within the force window (see
        // `LinearViscoelastic::window_force`): pairs up to |v_n| dt / 2 apart may feel a force.
        let window = match self.integrator {
            Integrator::VelocityVerlet => Some(self.dt),
            Integrator::VelocityVerletHalfStep => None,
        };
        let vc = &self.contact_velocity;
        let vmax = vc.iter().fold(0.0f64, |m, v| m.max(v.length_squared())).sqrt();
        let wall_vmax = self.walls.iter().fold(0.0f64, |m, w| m.max(w.velocity.length()));
        // |v_n| <= 2 vmax between particles, <= vmax + wall_vmax against walls.
        let (margin, wall_margin) = match window {
            Some(dt) => (vmax * dt, 0.5 * (vmax + wall_vmax) * dt),
            None => (0.0, 0.0),
        };
        self.broad_phase.find_pairs(&p.position, &p.radius, margin, &mut self.candidates);
        self.pair_contacts.clear();
        for &[i, j] in &self.candidates {
            let (iu, ju) = (i as usize, j as usize);
            if p.fixed[iu] && p.fixed[ju] {
                continue;
            }
            let d = p.position[iu] - p.position[ju];
            let dist2 = d.length_squared();
            let rsum = p.radius[iu] + p.radius[ju];
            let reach = rsum + margin;
            if dist2 >= reach * reach {
                continue;
            }
            let (normal, dist) = normal_and_distance(d, dist2);
            let overlap = rsum - dist;
            let law = self.species.pair(p.species[iu] as usize, p.species[ju] as usize);
            let v_n = (vc[iu] - vc[ju]).dot(normal);
            let fnorm = normal_force(&law.normal, overlap, v_n, window);
            if fnorm == 0.0 && overlap <= 0.0 {
                continue;
            }
            let f = normal * fnorm;
            p.force[iu] += f;
            p.force[ju] -= f;
            self.pair_contacts.push(PairContact { i, j, normal_force: fnorm, tangential_force: DVec3::ZERO });
        }

        self.wall_contacts.clear();
        for wf in &mut self.wall_force {
            *wf = DVec3::ZERO;
        }
        if !self.walls.is_empty() {
            for i in 0..n {
                if p.fixed[i] {
                    continue;
                }
                for (w, wall) in self.walls.iter().enumerate() {
                    let Some(c) = wall.contact_within(p.position[i], p.radius[i], wall_margin) else {
                        continue;
                    };
                    let overlap = p.radius[i] - c.distance;
                    let normal = -c.normal;
                    let law = self.species.pair(p.species[i] as usize, wall.species);
                    let v_n = (vc[i] - wall.velocity).dot(normal);
                    let fnorm = normal_force(&law.normal, overlap, v_n, window);
                    if fnorm == 0.0 && overlap <= 0.0 {
                        continue;
                    }
                    let f = normal * fnorm;
                    p.force[i] += f;
                    self.wall_force[w] -= f;
                    self.wall_contacts.push(WallContactRecord {
                        particle: i as u32,
                        wall: w as u32,
                        normal_force: fnorm,
                        tangential_force: DVec3::ZERO,
                    });
                }
            }
        }
        self.forces_valid = true;
    }
}
