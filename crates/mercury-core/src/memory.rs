//! How much memory a run needs: an estimate from the number of particles and the laws, made
//! before the particles are created, so that a scene too large for the machine is refused
//! with a message instead of being killed by the kernel (the facade compares it with what
//! the machine has: `mercury::memory`).
//!
//! The model counts the engine's arrays (ARCHITECTURE.md, *Memory*): per particle the 13
//! particle arrays (197 B), the neighbour list's reference positions and row starts, the
//! drift pass's predicted velocities and the broad phase's scratch; per neighbour-list entry
//! the pair, its image, the column index, the contact flag and normal force, the tangential
//! force and sliding spring where a law uses them, the other history where a law uses it, and
//! on two or more threads the per-entry force (and torque) slots. Entries per particle are
//! those of a dense packing with the default skin; arrays that grow by doubling may hold
//! twice what they use, which the [`GROWTH`] factor covers.

use crate::Simulation;
use crate::simulation::Dimension;

/// Bytes per particle, whatever the laws: the particle arrays (id 8, species 4, position 24,
/// orientation 32, velocity 24, angular velocity 24, force 24, torque 24, radius, inverse
/// mass and inertia 8 each, user value 16 (`Option<f64>`), fixed flag 1), the neighbour list's reference
/// position (24) and row and column starts (8), the predicted velocities (48) and the broad
/// phase's copies of positions, radii, owners and cells (56).
pub const BYTES_PER_PARTICLE: u64 = 205 + 24 + 8 + 48 + 56;

/// Bytes per neighbour-list entry for every law: `i`, `j` (8), image (1), column index (4),
/// contact flag (1), normal force (8), and the broad phase's candidate pair (8).
pub const BYTES_PER_ENTRY: u64 = 30;

/// Neighbour-list entries per particle in a dense packing with the default skin (about 6
/// contacts and 2 near neighbours per sphere, each entry shared by two particles, in 3D;
/// 3 in 2D, a hexagonal layer).
pub const ENTRIES_PER_PARTICLE_3D: u64 = 4;

/// Entries per particle of a dense layer of disks.
pub const ENTRIES_PER_PARTICLE_2D: u64 = 3;

/// Arrays grown by doubling hold up to twice what they use, 1.5 times on average: the
/// estimate is the arrays' size times this factor (the particle arrays of the scene files'
/// fills are reserved at their size).
pub const GROWTH: f64 = 1.25;

/// The memory a run needs, estimated before it is allocated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryEstimate {
    /// Particles counted.
    pub particles: u64,
    /// Bytes for the particles (arrays per particle).
    pub particle_bytes: u64,
    /// Bytes for the neighbour list and the contacts' state.
    pub contact_bytes: u64,
}

impl MemoryEstimate {
    /// Everything.
    pub fn total(&self) -> u64 {
        self.particle_bytes.saturating_add(self.contact_bytes)
    }
}

impl Simulation {
    /// The memory a run of this simulation with `particles` particles needs, for its
    /// dimension, its species' laws (which contact history is stored) and the thread count
    /// (force slots on two or more threads). See the module documentation of the model.
    pub fn memory_estimate(&self, particles: u64) -> MemoryEstimate {
        let f = self.species.features();
        let rotation = f.needs_rotation() || self.full_model;
        let mut per_entry = BYTES_PER_ENTRY;
        if f.tangential || self.full_model {
            per_entry += 24; // tangential force
        }
        if f.history || self.full_model {
            per_entry += 24; // sliding spring
        }
        if f.rolling_or_torsion || self.full_model {
            per_entry += 24 + 24 + 8 + 1; // rolling and torsion springs, largest overlap, bond
        }
        if rayon::current_num_threads() > 1 {
            per_entry += 24 + if rotation { 48 } else { 0 };
        }
        let entries = match self.system_dim {
            Dimension::Two => ENTRIES_PER_PARTICLE_2D,
            Dimension::Three => ENTRIES_PER_PARTICLE_3D,
        };
        let grow = |b: u64| (b as f64 * GROWTH) as u64;
        MemoryEstimate {
            particles,
            particle_bytes: grow(particles.saturating_mul(BYTES_PER_PARTICLE)),
            contact_bytes: grow(particles.saturating_mul(entries * per_entry)),
        }
    }

    /// Declares that the run will hold about `n` particles (a driver that creates them in
    /// `setup_initial_conditions`), so that the memory they need can be checked before they
    /// exist ([`Self::memory_estimate`] of [`Self::planned_particles`]).
    pub fn plan_particles(&mut self, n: u64) {
        self.planned_particles = n;
    }

    /// The particles declared with [`Self::plan_particles`], or those present if more.
    pub fn planned_particles(&self) -> u64 {
        self.planned_particles.max(self.particles.len() as u64)
    }

    /// Reserves room for `additional` more particles (fills that know their count: no
    /// array grows by doubling while they are added).
    pub fn reserve_particles(&mut self, additional: usize) {
        self.particles.reserve(additional);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mercury_contact::Species;

    #[test]
    fn the_estimate_grows_with_particles_and_history() {
        let mut sim = Simulation::new("m");
        sim.add_species(Species::linear(1.0, 1.0, 0.0).unwrap());
        let a = sim.memory_estimate(1_000_000);
        assert_eq!(a.particles, 1_000_000);
        assert_eq!(a.particle_bytes, (1_000_000.0 * BYTES_PER_PARTICLE as f64 * GROWTH) as u64);
        assert!(a.total() > 500_000_000 && a.total() < 2_000_000_000, "{a:?}");
        assert_eq!(sim.memory_estimate(2_000_000).particle_bytes, 2 * a.particle_bytes);
        // Friction stores a tangential force and a spring per entry.
        let mut fr = Simulation::new("f");
        fr.add_species(
            Species::linear(1.0, 1.0, 0.0)
                .unwrap()
                .with_sliding_friction(mercury_contact::Friction { stiffness: 1.0, dissipation: 0.0, coefficient: 0.5 })
                .unwrap(),
        );
        assert!(fr.memory_estimate(1_000_000).contact_bytes > a.contact_bytes);
        // 2D layers have fewer neighbours.
        sim.set_dimension(Dimension::Two);
        assert!(sim.memory_estimate(1_000_000).contact_bytes < a.contact_bytes);
        // Nothing overflows.
        assert!(sim.memory_estimate(u64::MAX).total() >= sim.memory_estimate(u64::MAX / 2).total());
        sim.plan_particles(10);
        assert_eq!(sim.planned_particles(), 10);
    }
}
