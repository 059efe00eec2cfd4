//! Contacts (MercuryDPM's interactions) and what output needs to know about them.

use glam::DVec3;
use mercury_contact::ContactHistory;

/// A particle-particle contact of the last force computation. `i < j` are particle indices
/// and `image` the periodic image of `j` it is with (`[0, 0, 0]` without periodicity). The
/// force on `i` is `normal_force * n + tangential_force`, with `n` the unit vector from
/// (the image of) `j` to `i`; the force on `j` is its negative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairContact {
    /// Lower particle index.
    pub i: u32,
    /// Higher particle index.
    pub j: u32,
    /// Periodic image of `j`: shifts in units of the cell lengths.
    pub image: [i8; 3],
    /// Normal force, positive when repulsive.
    pub normal_force: f64,
    /// Tangential force on `i` (zero without friction).
    pub tangential_force: DVec3,
    /// The contact's history (springs as seen from `i`).
    pub history: ContactHistory,
}

/// A particle-wall contact of the last force computation. The force on the particle is
/// `normal_force * n + tangential_force`, with `n` the unit normal from the wall to the
/// particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallContactRecord {
    /// Particle index.
    pub particle: u32,
    /// Wall index.
    pub wall: u32,
    /// Normal force, positive when repulsive.
    pub normal_force: f64,
    /// Tangential force on the particle (zero without friction).
    pub tangential_force: DVec3,
    /// The contact's history.
    pub history: ContactHistory,
    /// Unit normal from the particle into the wall at this contact: which contact it is when
    /// a triangle mesh touches the particle at several points (a history follows the contact
    /// whose normal is closest).
    pub normal: DVec3,
}

/// Partner of a contact: another particle or a wall.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Partner {
    /// A particle index.
    Particle(u32),
    /// A wall index.
    Wall(u32),
}

/// Everything `.fstat` reports about one contact, computed from the current state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactDetail {
    /// Particle index `i` (MercuryDPM's `P`).
    pub i: u32,
    /// The partner (`I`).
    pub partner: Partner,
    /// Contact point: `x_i - (r_i - delta/2) n`.
    pub contact_point: DVec3,
    /// Normal overlap.
    pub overlap: f64,
    /// Length of the tangential spring (0 without tangential history).
    pub tangential_overlap: f64,
    /// Unit normal from the partner to particle `i`.
    pub normal: DVec3,
    /// Normal force on `i`, positive when repulsive.
    pub normal_force: f64,
    /// Tangential force on `i`.
    pub tangential_force: DVec3,
    /// Elastic energy stored in the contact.
    pub elastic_energy: f64,
}

impl ContactDetail {
    /// Total force on `i`.
    pub fn force(&self) -> DVec3 {
        self.normal_force * self.normal + self.tangential_force
    }
}
