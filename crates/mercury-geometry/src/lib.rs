//! # Brief overview
//!
//! Geometry for mercury: the vector type ([`Vec3`], glam's `DVec3`, f64) and the walls
//! particles collide with. A wall answers one question, [`Wall::contact_within`]: given a
//! sphere (centre, radius), does it touch the wall, how far is the centre from the surface and
//! along which unit normal. The normal points from the particle *into* the wall, as in
//! MercuryDPM's `getDistanceAndNormal`.
//!
//! Shapes ([`WallShape`]):
//!
//! - [`InfiniteWall`]: the plane `n . r = p`, `n` into the wall (the seed's `InfiniteWall`);
//! - [`IntersectionOfWalls`]: a convex polyhedron, the intersection of half-spaces (the seed's
//!   `FiniteWall` and MercuryDPM's `IntersectionOfWalls`), with prisms from a list of points;
//!   contacts with faces, edges and vertices are exact;
//! - [`AxisymmetricIntersectionOfWalls`]: a convex [`Profile`] in the (r, z) plane revolved
//!   about an axis (the seed's `FiniteAxisSymmetricWall`): cylinders, cones, funnels, necks;
//! - [`TriangleMesh`]: triangles from CAD files (STL, OBJ), one- or two-sided, with one contact
//!   per distinct closest point (faces, edges, vertices; no double contacts on seams).
//!
//! Walls move by prescription ([`WallMotion`]: free with a velocity, linear, oscillating; a
//! constant angular velocity; an activity window), see [`Wall`]. [`Wall::surface_polygons`]
//! turns a wall into polygons for visualisation.
//!
//! Walls are geometry only: they know nothing of contact laws, species parameters or files.

#![deny(missing_docs)]

mod axisymmetric;
mod clip;
mod error;
mod mesh;
mod motion;
mod plane;
mod polyhedron;
mod wall;

pub use axisymmetric::{AxisymmetricIntersectionOfWalls, HalfPlane, Profile, RING_FACETS};
pub use error::GeometryError;
pub use glam::{DMat3, DQuat, DVec2, DVec3};
pub use mesh::{MESH_COINCIDENCE, MeshScratch, TriangleMesh};
pub use motion::WallMotion;
pub use plane::InfiniteWall;
pub use polyhedron::IntersectionOfWalls;
pub use wall::{Wall, WallContact, WallShape};

/// The vector type used for every position, velocity and force (f64, three components).
pub type Vec3 = DVec3;

/// Returns true when every component of `v` is finite.
pub fn is_finite_vec(v: DVec3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}
