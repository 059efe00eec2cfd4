//! Walls: shapes, their contact query, and their (prescribed) motion.

use glam::DVec3;

/// Errors raised when a wall is given invalid geometry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A wall normal was zero or not finite.
    #[error("wall normal must be a finite non-zero vector, got ({0}, {1}, {2})")]
    BadNormal(f64, f64, f64),
    /// A wall position was not finite.
    #[error("wall position must be finite, got {0}")]
    BadPosition(f64),
    /// A wall velocity was not finite.
    #[error("wall velocity must be finite, got ({0}, {1}, {2})")]
    BadVelocity(f64, f64, f64),
}

/// An infinite plane wall: the set of points `r` with `n . r = p`, where the unit normal `n`
/// points *into* the wall (out of the simulated region), exactly as the seed's
/// `InfiniteWall::set(normal, position)`. Particles live on the side `n . r < p`.
///
/// Example (the seed's walls at `xmin` and `xmax`):
/// `InfiniteWall::new(DVec3::new(-1.0, 0.0, 0.0), -xmin)` and
/// `InfiniteWall::new(DVec3::new(1.0, 0.0, 0.0), xmax)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InfiniteWall {
    normal: DVec3,
    position: f64,
}

impl InfiniteWall {
    /// Creates the wall `n . r = p`. A non-unit normal is normalised and the position divided
    /// by its length (so the plane is the same one), as MercuryDPM does.
    pub fn new(normal: DVec3, position: f64) -> Result<Self, GeometryError> {
        let len = normal.length();
        if !(len.is_finite() && len > 0.0) {
            return Err(GeometryError::BadNormal(normal.x, normal.y, normal.z));
        }
        if !position.is_finite() {
            return Err(GeometryError::BadPosition(position));
        }
        if len == 1.0 {
            return Ok(Self { normal, position });
        }
        Ok(Self { normal: normal / len, position: position / len })
    }

    /// Creates the wall through `point` with the given outward normal.
    pub fn through_point(normal: DVec3, point: DVec3) -> Result<Self, GeometryError> {
        let len = normal.length();
        if !(len.is_finite() && len > 0.0) {
            return Err(GeometryError::BadNormal(normal.x, normal.y, normal.z));
        }
        let n = normal / len;
        Self::new(n, n.dot(point))
    }

    /// The unit normal, pointing into the wall.
    pub fn normal(&self) -> DVec3 {
        self.normal
    }

    /// The position `p` in `n . r = p`.
    pub fn position(&self) -> f64 {
        self.position
    }

    /// Signed distance from `point` to the plane, positive on the particle side.
    pub fn distance(&self, point: DVec3) -> f64 {
        self.position - self.normal.dot(point)
    }

    /// Moves the plane by `displacement`.
    pub fn translate(&mut self, displacement: DVec3) {
        self.position += self.normal.dot(displacement);
    }
}

/// The geometric shape of a wall.
#[derive(Debug, Clone, PartialEq)]
pub enum WallShape {
    /// An infinite plane.
    Infinite(InfiniteWall),
}

/// The answer of a contact query between a sphere and a wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallContact {
    /// Distance from the sphere centre to the wall surface.
    pub distance: f64,
    /// Unit normal pointing from the particle into the wall.
    pub normal: DVec3,
}

/// A wall: a shape, the species index of its material, and its velocity (walls have infinite
/// mass; a velocity is prescribed, not integrated).
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
    /// The shape.
    pub shape: WallShape,
    /// Index of the wall's species (its material) in the simulation's species table.
    pub species: usize,
    /// Prescribed translational velocity (moves the wall each step; enters the relative
    /// velocity of contacts).
    pub velocity: DVec3,
}

impl Wall {
    /// An infinite wall `n . r = p` of species 0 at rest.
    pub fn infinite(normal: DVec3, position: f64) -> Result<Self, GeometryError> {
        Ok(Self { shape: WallShape::Infinite(InfiniteWall::new(normal, position)?), species: 0, velocity: DVec3::ZERO })
    }

    /// Sets the wall's species index (builder style).
    pub fn with_species(mut self, species: usize) -> Self {
        self.species = species;
        self
    }

    /// Sets the wall's prescribed velocity (builder style).
    pub fn with_velocity(mut self, velocity: DVec3) -> Result<Self, GeometryError> {
        if !crate::is_finite_vec(velocity) {
            return Err(GeometryError::BadVelocity(velocity.x, velocity.y, velocity.z));
        }
        self.velocity = velocity;
        Ok(self)
    }

    /// Replaces the wall by the infinite wall `n . r = p`, keeping species and velocity
    /// (the seed's `set(normal, position)`, used e.g. to move a wall at a given time).
    pub fn set_infinite(&mut self, normal: DVec3, position: f64) -> Result<(), GeometryError> {
        self.shape = WallShape::Infinite(InfiniteWall::new(normal, position)?);
        Ok(())
    }

    /// Contact query: `Some` when the sphere (`centre`, `radius`) overlaps the wall.
    #[inline]
    pub fn contact(&self, centre: DVec3, radius: f64) -> Option<WallContact> {
        self.contact_within(centre, radius, 0.0)
    }

    /// Contact query with a margin: `Some` when the centre is closer to the wall than
    /// `radius + margin` (the overlap `radius - distance` may then be negative, down to
    /// `-margin`).
    #[inline]
    pub fn contact_within(&self, centre: DVec3, radius: f64, margin: f64) -> Option<WallContact> {
        match &self.shape {
            WallShape::Infinite(w) => {
                let distance = w.distance(centre);
                (distance < radius + margin).then_some(WallContact { distance, normal: w.normal })
            }
        }
    }

    /// Advances a moving wall by one time step of its prescribed velocity.
    pub fn advance(&mut self, dt: f64) {
        if self.velocity == DVec3::ZERO {
            return;
        }
        let d = self.velocity * dt;
        match &mut self.shape {
            WallShape::Infinite(w) => w.translate(d),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_walls_bound_the_domain() {
        let xmin = 0.0;
        let xmax = 0.01;
        let left = Wall::infinite(DVec3::new(-1.0, 0.0, 0.0), -xmin).unwrap();
        let right = Wall::infinite(DVec3::new(1.0, 0.0, 0.0), xmax).unwrap();
        let p = DVec3::new(0.0003, 0.05, 0.0);
        let c = left.contact(p, 0.0005).expect("touches left wall");
        assert!((c.distance - 0.0003).abs() < 1e-15);
        assert_eq!(c.normal, DVec3::new(-1.0, 0.0, 0.0));
        assert!(right.contact(p, 0.0005).is_none());
    }

    #[test]
    fn non_unit_normal_describes_the_same_plane() {
        let a = InfiniteWall::new(DVec3::new(0.0, 2.0, 0.0), 2.0).unwrap();
        assert_eq!(a.normal(), DVec3::Y);
        assert_eq!(a.position(), 1.0);
        assert_eq!(a.distance(DVec3::new(5.0, 0.25, -3.0)), 0.75);
    }

    #[test]
    fn zero_or_nan_normal_is_an_error() {
        assert!(InfiniteWall::new(DVec3::ZERO, 1.0).is_err());
        assert!(InfiniteWall::new(DVec3::new(f64::NAN, 0.0, 1.0), 1.0).is_err());
        assert!(InfiniteWall::new(DVec3::Z, f64::INFINITY).is_err());
    }

    #[test]
    fn moving_wall_translates_along_its_normal() {
        let mut w = Wall::infinite(DVec3::NEG_Z, 0.0).unwrap().with_velocity(DVec3::new(1.0, 0.0, -2.0)).unwrap();
        w.advance(0.5);
        let WallShape::Infinite(iw) = &w.shape;
        // The plane -z = p moved to z = -1, so p = 1.
        assert_eq!(iw.position(), 1.0);
    }
}
