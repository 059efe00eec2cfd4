//! Derived quantities: energies, centre of mass, contact details.

use glam::DVec3;

use crate::Simulation;
use crate::contacts::{ContactDetail, Partner};
use crate::forces::{effective_radius, normal_and_distance};

/// The energies and centre of mass MercuryDPM writes to `.ene`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energies {
    /// Gravitational energy `-g . sum m x` over non-fixed particles.
    pub gravitational: f64,
    /// Translational kinetic energy `sum m v^2 / 2` over non-fixed particles.
    pub kinetic: f64,
    /// Rotational kinetic energy `sum I w^2 / 2` over non-fixed particles.
    pub rotational: f64,
    /// Elastic energy stored in all contacts (including contacts with fixed particles and
    /// walls).
    pub elastic: f64,
    /// Centre of mass of the non-fixed particles (NaN components when there are none).
    pub center_of_mass: DVec3,
    /// Total mass of the non-fixed particles.
    pub mass: f64,
}

impl Energies {
    /// Sum of gravitational, kinetic, rotational and elastic energy.
    pub fn total(&self) -> f64 {
        self.gravitational + self.kinetic + self.rotational + self.elastic
    }
}

impl Simulation {
    /// Energies and centre of mass of the current state (sums in particle-index order).
    pub fn energies(&self) -> Energies {
        let p = &self.particles;
        let (mut mx, mut mass, mut kin, mut rot) = (DVec3::ZERO, 0.0, 0.0, 0.0);
        for i in 0..p.len() {
            if p.fixed[i] {
                continue;
            }
            let m = 1.0 / p.inv_mass[i];
            mass += m;
            mx += p.position[i] * m;
            kin += 0.5 * m * p.velocity[i].length_squared();
            if p.inv_inertia[i] > 0.0 {
                rot += 0.5 / p.inv_inertia[i] * p.angular_velocity[i].length_squared();
            }
        }
        let elastic = self.contact_details().iter().fold(0.0, |acc, c| acc + c.elastic_energy);
        Energies {
            gravitational: 0.0 - self.gravity.dot(mx),
            kinetic: kin,
            rotational: rot,
            elastic,
            center_of_mass: if mass > 0.0 { mx / mass } else { DVec3::splat(f64::NAN) },
            mass,
        }
    }

    /// Details of every contact of the last force computation: particle pairs in
    /// `(i, j, image)` order, then particle-wall contacts in (particle, wall) order.
    /// Geometry is evaluated at the current positions (the positions the forces were computed
    /// at, unless a hook moved particles since).
    pub fn contact_details(&self) -> Vec<ContactDetail> {
        let p = &self.particles;
        let carried = self.carried_contacts();
        let mut out = Vec::with_capacity(carried.len() + self.wall_states.len());
        for c in &carried {
            let (i, j, code) = (c.key.0 as usize, c.key.1 as usize, c.key.2);
            let d = p.position[i] - (p.position[j] + self.periodicity.shift(code));
            let (normal, dist) = normal_and_distance(d, d.length_squared());
            let overlap = p.radius[i] + p.radius[j] - dist;
            let law = self.species.pair(p.species[i] as usize, p.species[j] as usize);
            let r_eff = effective_radius(p.radius[i], p.radius[j]);
            out.push(ContactDetail {
                i: c.key.0,
                partner: Partner::Particle(c.key.1),
                contact_point: p.position[i] - normal * (p.radius[i] - 0.5 * overlap),
                overlap,
                tangential_overlap: c.history.sliding.length(),
                normal,
                normal_force: c.normal_force,
                tangential_force: c.tangential_force,
                elastic_energy: law.elastic_energy_at(overlap, r_eff, &c.history),
            });
        }
        for c in &self.wall_states {
            let i = c.particle as usize;
            let wall = &self.walls[c.wall as usize];
            // Recompute the geometry; a wall moved by a hook since may no longer touch.
            // The shape's query answers at any distance (also for a wall switched off since).
            let (overlap, normal) = match wall.contact_matching(p.position[i], p.radius[i], c.normal) {
                Some(wc) => (p.radius[i] - wc.distance, -wc.normal),
                None => (0.0, DVec3::ZERO),
            };
            let law = self.species.pair(p.species[i] as usize, wall.species);
            out.push(ContactDetail {
                i: c.particle,
                partner: Partner::Wall(c.wall),
                contact_point: p.position[i] - normal * (p.radius[i] - 0.5 * overlap),
                overlap,
                tangential_overlap: c.history.sliding.length(),
                normal,
                normal_force: c.normal_force,
                tangential_force: c.tangential_force,
                elastic_energy: law.elastic_energy_at(overlap, p.radius[i], &c.history),
            });
        }
        out
    }

    /// Smallest and largest particle radius (NaN when there are no particles).
    pub fn radius_range(&self) -> (f64, f64) {
        let r = self.particles.radius();
        if r.is_empty() {
            return (f64::NAN, f64::NAN);
        }
        r.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)))
    }
}
