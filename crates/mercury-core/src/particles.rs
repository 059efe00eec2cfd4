//! The particle store: one contiguous array per quantity (structure of arrays).

use glam::{DQuat, DVec3};

/// A particle to be added to a simulation (the seed's `BaseParticle` template). Mass and
/// inertia are not given: they follow from the species density, the radius and the particle
/// dimension when the particle is added.
#[derive(Debug, Clone, PartialEq)]
pub struct Particle {
    /// Centre position.
    pub position: DVec3,
    /// Translational velocity.
    pub velocity: DVec3,
    /// Radius (> 0).
    pub radius: f64,
    /// Species index.
    pub species: usize,
    /// Orientation (unit quaternion).
    pub orientation: DQuat,
    /// Angular velocity (space frame).
    pub angular_velocity: DVec3,
    /// Fixed particles have infinite mass: no force moves them (they keep their velocity,
    /// zero by default), yet they exert forces on others.
    pub fixed: bool,
    /// Free user value, written as the last `.data` column (MercuryDPM's `info`) instead of
    /// the species index when set.
    pub xi: Option<f64>,
}

impl Particle {
    /// A particle of species 0 at rest.
    pub fn new(position: DVec3, radius: f64) -> Self {
        Self {
            position,
            velocity: DVec3::ZERO,
            radius,
            species: 0,
            orientation: DQuat::IDENTITY,
            angular_velocity: DVec3::ZERO,
            fixed: false,
            xi: None,
        }
    }

    /// Sets the velocity (builder style).
    pub fn with_velocity(mut self, velocity: DVec3) -> Self {
        self.velocity = velocity;
        self
    }

    /// Sets the species (builder style).
    pub fn with_species(mut self, species: usize) -> Self {
        self.species = species;
        self
    }

    /// Sets the angular velocity (builder style).
    pub fn with_angular_velocity(mut self, omega: DVec3) -> Self {
        self.angular_velocity = omega;
        self
    }

    /// Makes the particle fixed (builder style; the seed's `fixParticle()`).
    pub fn fixed(mut self) -> Self {
        self.fixed = true;
        self
    }

    /// Sets the user value (builder style), written in the `.data` info column in place of
    /// the species index.
    pub fn with_xi(mut self, xi: f64) -> Self {
        self.xi = Some(xi);
        self
    }
}

/// The complete dynamic state of one stored particle (what a restart file holds).
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleState {
    /// Stable identifier (never reused; indices change when particles are removed).
    pub id: u64,
    /// Species index.
    pub species: u32,
    /// Position.
    pub position: DVec3,
    /// Orientation.
    pub orientation: DQuat,
    /// Velocity.
    pub velocity: DVec3,
    /// Angular velocity.
    pub angular_velocity: DVec3,
    /// Force of the last force computation.
    pub force: DVec3,
    /// Torque of the last force computation.
    pub torque: DVec3,
    /// Radius.
    pub radius: f64,
    /// Inverse mass (0 for fixed particles).
    pub inv_mass: f64,
    /// Inverse moment of inertia (0 for fixed particles).
    pub inv_inertia: f64,
    /// Whether the particle is fixed.
    pub fixed: bool,
    /// User value (`None`: not set, the `.data` info column holds the species index).
    pub xi: Option<f64>,
}

/// All particles, stored as parallel arrays indexed by particle index.
///
/// Indices are positions in these arrays; they change when particles are removed (the last
/// particle moves into the freed slot, as in MercuryDPM). Ids never change.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles {
    pub(crate) id: Vec<u64>,
    pub(crate) species: Vec<u32>,
    pub(crate) position: Vec<DVec3>,
    pub(crate) orientation: Vec<DQuat>,
    pub(crate) velocity: Vec<DVec3>,
    pub(crate) angular_velocity: Vec<DVec3>,
    pub(crate) force: Vec<DVec3>,
    pub(crate) torque: Vec<DVec3>,
    pub(crate) radius: Vec<f64>,
    pub(crate) inv_mass: Vec<f64>,
    pub(crate) inv_inertia: Vec<f64>,
    pub(crate) fixed: Vec<bool>,
    pub(crate) xi: Vec<Option<f64>>,
    pub(crate) next_id: u64,
}

macro_rules! accessors {
    ($($name:ident, $name_mut:ident: $ty:ty, $doc:literal;)*) => {
        $(
            #[doc = concat!("All ", $doc, ", by particle index.")]
            #[inline]
            pub fn $name(&self) -> &[$ty] {
                &self.$name
            }
            #[doc = concat!("Mutable ", $doc, ", by particle index.")]
            #[inline]
            pub fn $name_mut(&mut self) -> &mut [$ty] {
                &mut self.$name
            }
        )*
    };
}

impl Particles {
    accessors! {
        position, position_mut: DVec3, "positions";
        velocity, velocity_mut: DVec3, "velocities";
        orientation, orientation_mut: DQuat, "orientations";
        angular_velocity, angular_velocity_mut: DVec3, "angular velocities";
        force, force_mut: DVec3, "forces of the last force computation";
        torque, torque_mut: DVec3, "torques of the last force computation";
        xi, xi_mut: Option<f64>, "user values (`None` where not set)";
    }

    /// Radii by index.
    #[inline]
    pub fn radius(&self) -> &[f64] {
        &self.radius
    }

    /// Inverse masses by index (0 for fixed particles).
    #[inline]
    pub fn inv_mass(&self) -> &[f64] {
        &self.inv_mass
    }

    /// Inverse moments of inertia by index (0 for fixed particles).
    #[inline]
    pub fn inv_inertia(&self) -> &[f64] {
        &self.inv_inertia
    }

    /// Species indices by particle index.
    #[inline]
    pub fn species(&self) -> &[u32] {
        &self.species
    }

    /// Ids by particle index.
    #[inline]
    pub fn id(&self) -> &[u64] {
        &self.id
    }

    /// Fixed flags by particle index.
    #[inline]
    pub fn fixed(&self) -> &[bool] {
        &self.fixed
    }

    /// The `.data` info value of particle `i` (MercuryDPM's `BaseParticle::getInfo`): its
    /// user value where set, otherwise its species index.
    #[inline]
    pub fn info(&self, i: usize) -> f64 {
        self.xi[i].unwrap_or(f64::from(self.species[i]))
    }

    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no particles.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Mass of particle `i` (infinite for fixed particles).
    pub fn mass(&self, i: usize) -> f64 {
        if self.inv_mass[i] == 0.0 { f64::INFINITY } else { 1.0 / self.inv_mass[i] }
    }

    /// The id the next added particle receives.
    pub fn next_id(&self) -> u64 {
        self.next_id
    }

    /// The full state of particle `i`.
    pub fn state(&self, i: usize) -> ParticleState {
        ParticleState {
            id: self.id[i],
            species: self.species[i],
            position: self.position[i],
            orientation: self.orientation[i],
            velocity: self.velocity[i],
            angular_velocity: self.angular_velocity[i],
            force: self.force[i],
            torque: self.torque[i],
            radius: self.radius[i],
            inv_mass: self.inv_mass[i],
            inv_inertia: self.inv_inertia[i],
            fixed: self.fixed[i],
            xi: self.xi[i],
        }
    }

    /// Reserves room for `additional` more particles in every array.
    pub(crate) fn reserve(&mut self, additional: usize) {
        self.id.reserve(additional);
        self.species.reserve(additional);
        self.position.reserve(additional);
        self.orientation.reserve(additional);
        self.velocity.reserve(additional);
        self.angular_velocity.reserve(additional);
        self.force.reserve(additional);
        self.torque.reserve(additional);
        self.radius.reserve(additional);
        self.inv_mass.reserve(additional);
        self.inv_inertia.reserve(additional);
        self.fixed.reserve(additional);
        self.xi.reserve(additional);
    }

    /// Appends a particle with a given full state (used when reading restart files); returns
    /// its index. Validation is the caller's job (see `Simulation::restore_particle`).
    pub(crate) fn push_state(&mut self, s: ParticleState) -> usize {
        self.next_id = self.next_id.max(s.id.saturating_add(1));
        self.id.push(s.id);
        self.species.push(s.species);
        self.position.push(s.position);
        self.orientation.push(s.orientation);
        self.velocity.push(s.velocity);
        self.angular_velocity.push(s.angular_velocity);
        self.force.push(s.force);
        self.torque.push(s.torque);
        self.radius.push(s.radius);
        self.inv_mass.push(s.inv_mass);
        self.inv_inertia.push(s.inv_inertia);
        self.fixed.push(s.fixed);
        self.xi.push(s.xi);
        self.len() - 1
    }

    /// Removes particle `i`; the last particle takes its index (MercuryDPM's
    /// `removeObject`). Returns the removed state.
    pub(crate) fn swap_remove(&mut self, i: usize) -> ParticleState {
        let s = self.state(i);
        self.id.swap_remove(i);
        self.species.swap_remove(i);
        self.position.swap_remove(i);
        self.orientation.swap_remove(i);
        self.velocity.swap_remove(i);
        self.angular_velocity.swap_remove(i);
        self.force.swap_remove(i);
        self.torque.swap_remove(i);
        self.radius.swap_remove(i);
        self.inv_mass.swap_remove(i);
        self.inv_inertia.swap_remove(i);
        self.fixed.swap_remove(i);
        self.xi.swap_remove(i);
        s
    }
}
