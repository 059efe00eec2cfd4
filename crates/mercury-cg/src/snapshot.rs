//! One saved state of a run: particles and contacts, the input of coarse-graining and the
//! content of one record of mercury's binary file.

use glam::{DQuat, DVec3};
use mercury_core::contact::TangentialModel;
use mercury_core::{Dimension, Partner, Simulation, particle_mass};

/// One particle of a [`Snapshot`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapParticle {
    /// The particle's id (never changes).
    pub id: u64,
    /// Species index.
    pub species: u32,
    /// Fixed (not integrated).
    pub fixed: bool,
    /// Centre.
    pub position: DVec3,
    /// Velocity.
    pub velocity: DVec3,
    /// Angular velocity.
    pub angular_velocity: DVec3,
    /// Orientation.
    pub orientation: DQuat,
    /// Radius.
    pub radius: f64,
    /// Mass (for a fixed particle: the mass its species and radius give).
    pub mass: f64,
    /// The user value (`.data`'s info column).
    pub xi: f64,
}

/// One contact of a [`Snapshot`]: a particle pair once, or a particle-wall contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapContact {
    /// Particle index (into [`Snapshot::particles`]).
    pub i: u32,
    /// The partner: another particle's index or a wall index.
    pub partner: Partner,
    /// Contact point.
    pub contact_point: DVec3,
    /// Unit normal from the partner to particle `i`.
    pub normal: DVec3,
    /// Normal overlap.
    pub overlap: f64,
    /// Length of the tangential spring as `.fstat` writes it: negative for spring-dashpot
    /// sliding friction (MercuryDPM's `SlidingFrictionInteraction::getTangentialOverlap`).
    pub tangential_overlap: f64,
    /// Normal force on `i`, positive when repulsive.
    pub normal_force: f64,
    /// Tangential force on `i`.
    pub tangential_force: DVec3,
}

impl SnapContact {
    /// Total force on `i` (the partner feels its negative).
    pub fn force(&self) -> DVec3 {
        self.normal_force * self.normal + self.tangential_force
    }
}

/// One saved state: time, domain, particles and contacts.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Simulated time.
    pub time: f64,
    /// Step number (0 when unknown, as for `.data` files).
    pub step: u64,
    /// System dimension (2: the x-y plane).
    pub dimension: Dimension,
    /// Particle dimension (2: disks, masses per unit length of z).
    pub particle_dimension: Dimension,
    /// Domain minimum.
    pub domain_min: DVec3,
    /// Domain maximum.
    pub domain_max: DVec3,
    /// Periodic axes (the periodic cell is the domain box along them).
    pub periodic: [bool; 3],
    /// The particles, in index order.
    pub particles: Vec<SnapParticle>,
    /// The contacts.
    pub contacts: Vec<SnapContact>,
}

impl Snapshot {
    /// The current state of a simulation: particles, and the contacts of its last force
    /// computation (`Simulation::contact_details`).
    pub fn from_simulation(sim: &Simulation) -> Self {
        Self::build(sim, true)
    }

    /// The particles of a simulation's current state, without its contacts (for files
    /// that hold particles only).
    pub fn particles_of(sim: &Simulation) -> Self {
        Self::build(sim, false)
    }

    fn build(sim: &Simulation, with_contacts: bool) -> Self {
        let p = sim.particles();
        let pd = sim.particle_dimension();
        let particles = (0..p.len())
            .map(|i| {
                let mass = if p.fixed()[i] || p.inv_mass()[i] == 0.0 {
                    let rho = sim.species().get(p.species()[i] as usize).map_or(0.0, |s| s.density);
                    particle_mass(rho, p.radius()[i], pd)
                } else {
                    1.0 / p.inv_mass()[i]
                };
                SnapParticle {
                    id: p.id()[i],
                    species: p.species()[i],
                    fixed: p.fixed()[i],
                    position: p.position()[i],
                    velocity: p.velocity()[i],
                    angular_velocity: p.angular_velocity()[i],
                    orientation: p.orientation()[i],
                    radius: p.radius()[i],
                    mass,
                    xi: p.info(i),
                }
            })
            .collect();
        let details = if with_contacts { sim.contact_details() } else { Vec::new() };
        let species = p.species();
        // The sign `.fstat` gives the tangential spring (mercury_io::formats::write_fstat_record).
        let deltat = |i: u32, partner: Partner, length: f64| {
            let other = match partner {
                Partner::Particle(j) => species[j as usize] as usize,
                Partner::Wall(w) => sim.walls()[w as usize].species,
            };
            match sim.species().pair(species[i as usize] as usize, other).friction.tangential {
                TangentialModel::Sliding(_) => -length,
                _ => length,
            }
        };
        let contacts = details
            .iter()
            .map(|c| SnapContact {
                i: c.i,
                partner: c.partner,
                contact_point: c.contact_point,
                normal: c.normal,
                overlap: c.overlap,
                tangential_overlap: deltat(c.i, c.partner, c.tangential_overlap),
                normal_force: c.normal_force,
                tangential_force: c.tangential_force,
            })
            .collect();
        let per = sim.periodicity();
        Self {
            time: sim.time(),
            step: sim.steps(),
            dimension: sim.dimension(),
            particle_dimension: pd,
            domain_min: sim.domain_min(),
            domain_max: sim.domain_max(),
            periodic: per.periodic,
            particles,
            contacts,
        }
    }

    /// The branch vector of contact `c`: from the partner's centre (a particle, across the
    /// periodic boundary when need be) to particle `i`'s, `n (r_i + r_j - delta)`; for a wall
    /// the vector from the contact point to the centre, `n (r_i - delta / 2)`.
    pub fn branch(&self, c: &SnapContact) -> DVec3 {
        let ri = self.particles[c.i as usize].radius;
        match c.partner {
            Partner::Particle(j) => c.normal * (ri + self.particles[j as usize].radius - c.overlap),
            Partner::Wall(_) => c.normal * (ri - 0.5 * c.overlap),
        }
    }

    /// Smallest and largest radius (NaN without particles).
    pub fn radius_range(&self) -> (f64, f64) {
        if self.particles.is_empty() {
            return (f64::NAN, f64::NAN);
        }
        self.particles.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.radius), b.max(p.radius)))
    }
}
