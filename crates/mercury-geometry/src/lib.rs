//! # Brief overview
//!
//! Geometry for mercury: the vector type ([`Vec3`], glam's `DVec3`, f64) and the walls
//! particles collide with. A wall answers one question, [`Wall::contact`]: given a sphere
//! (centre, radius), does it touch the wall, how far is the centre from the surface and along
//! which unit normal. The normal points from the particle *into* the wall, as in MercuryDPM's
//! `getDistanceAndNormal`.
//!
//! Walls are geometry only: they know nothing of contact laws, species parameters or files.

#![deny(missing_docs)]

mod wall;

pub use glam::{DMat3, DQuat, DVec3};
pub use wall::{GeometryError, InfiniteWall, Wall, WallContact, WallShape};

/// The vector type used for every position, velocity and force (f64, three components).
pub type Vec3 = DVec3;

/// Returns true when every component of `v` is finite.
pub fn is_finite_vec(v: DVec3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}
