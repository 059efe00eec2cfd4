//! The infinite plane wall.

use glam::{DQuat, DVec3};

use crate::clip;
use crate::error::{GeometryError, check_finite, check_finite3, unit3};
use crate::wall::WallContact;

/// An infinite plane wall: the set of points `r` with `n . r = p`, where the unit normal `n`
/// points *into* the wall (out of the simulated region), exactly as the seed's
/// `InfiniteWall::set(normal, position)`. Particles live on the side `n . r < p`; the wall
/// occupies the half-space `n . r >= p`.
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
    /// by its length (so the plane is the same one), as MercuryDPM does. Errors name the field
    /// `normal` (zero or not finite) or `position` (not finite).
    pub fn new(normal: DVec3, position: f64) -> Result<Self, GeometryError> {
        let (n, len) = unit3("normal", normal)?;
        check_finite("position", position)?;
        Ok(Self { normal: n, position: position / len })
    }

    /// Creates the wall through `point` whose normal `normal` points into the wall.
    pub fn through_point(normal: DVec3, point: DVec3) -> Result<Self, GeometryError> {
        let (n, _) = unit3("normal", normal)?;
        check_finite3("point", point)?;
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

    /// Signed distance from `point` to the plane: positive on the particle side, negative
    /// inside the wall.
    #[inline]
    pub fn distance(&self, point: DVec3) -> f64 {
        self.position - self.normal.dot(point)
    }

    /// The contact query: the signed distance and the normal `n`, or `None` when the distance
    /// is at least `cutoff`.
    #[inline]
    pub fn contact(&self, point: DVec3, cutoff: f64) -> Option<WallContact> {
        let distance = self.distance(point);
        (distance < cutoff).then_some(WallContact { distance, normal: self.normal })
    }

    /// Moves the plane by `displacement`.
    pub fn translate(&mut self, displacement: DVec3) {
        self.position += self.normal.dot(displacement);
    }

    /// Rotates the plane by the unit quaternion `rotation` about `pivot`.
    pub fn rotate(&mut self, rotation: DQuat, pivot: DVec3) {
        let on_plane = self.normal * self.position;
        let n = (rotation * self.normal).normalize();
        let q = pivot + rotation * (on_plane - pivot);
        self.normal = n;
        self.position = n.dot(q);
    }

    /// The part of the plane inside the box `[lo, hi]`: a polygon (vertices in order, wound
    /// counter-clockwise seen from the particle side), a segment of two points when the box is
    /// flat, or nothing when the plane misses the box.
    pub fn surface_polygons(&self, lo: DVec3, hi: DVec3) -> Vec<Vec<DVec3>> {
        let scale = clip::box_scale(lo, hi);
        let poly = clip::plane_in_box(self.normal, self.position, lo, hi);
        clip::finish(poly, -self.normal, scale).into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_unit_normal_describes_the_same_plane() {
        let a = InfiniteWall::new(DVec3::new(0.0, 2.0, 0.0), 2.0).unwrap();
        assert_eq!(a.normal(), DVec3::Y);
        assert_eq!(a.position(), 1.0);
        assert_eq!(a.distance(DVec3::new(5.0, 0.25, -3.0)), 0.75);
    }

    #[test]
    fn a_normal_of_unit_length_to_rounding_keeps_its_bits() {
        let n = DVec3::new(1.0, 2.0, 3.0).normalize();
        let w = InfiniteWall::new(n, 0.3).unwrap();
        assert_eq!(w.normal().to_array().map(f64::to_bits), n.to_array().map(f64::to_bits));
        assert_eq!(w.position().to_bits(), 0.3f64.to_bits());
    }

    #[test]
    fn zero_or_nan_normal_is_an_error_naming_the_field() {
        match InfiniteWall::new(DVec3::ZERO, 1.0) {
            Err(GeometryError::ZeroVector { field, .. }) => assert_eq!(field, "normal"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(InfiniteWall::new(DVec3::new(f64::NAN, 0.0, 1.0), 1.0),
            Err(GeometryError::NotFinite { field, .. }) if field == "normal"));
        assert!(matches!(InfiniteWall::new(DVec3::Z, f64::INFINITY),
            Err(GeometryError::NotFinite { field, .. }) if field == "position"));
    }

    #[test]
    fn through_point_and_rotation() {
        let mut w = InfiniteWall::through_point(DVec3::new(0.0, 0.0, -3.0), DVec3::new(1.0, 2.0, 0.5)).unwrap();
        assert_eq!(w.normal(), DVec3::NEG_Z);
        assert_eq!(w.position(), -0.5);
        // A quarter turn about the x axis through (0, 0, 1): the plane z = 0.5 becomes y = 0.5.
        w.rotate(DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2), DVec3::new(0.0, 0.0, 1.0));
        assert!((w.normal() - DVec3::Y).length() < 1e-15);
        assert!((w.position() - 0.5).abs() < 1e-15);
    }

    #[test]
    fn polygon_is_the_plane_inside_the_box() {
        let w = InfiniteWall::new(DVec3::new(1.0, 1.0, 0.0), 1.0).unwrap();
        let polys = w.surface_polygons(DVec3::ZERO, DVec3::ONE);
        assert_eq!(polys.len(), 1);
        let p = &polys[0];
        assert_eq!(p.len(), 4);
        for q in p {
            assert!(w.distance(*q).abs() < 1e-15);
        }
        // The rectangle from (1,0,0) to (0,1,1): sides sqrt(2) and 1.
        let area = clip::area_vector(p).length();
        assert!((area - 2f64.sqrt()).abs() < 1e-14, "{area}");
        // Wound counter-clockwise seen from the particle side (against the normal).
        assert!(clip::area_vector(p).dot(-w.normal()) > 0.0);
        // A flat box gives a segment; a plane outside the box gives nothing.
        let flat = w.surface_polygons(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
        assert_eq!(flat.len(), 1);
        assert_eq!(flat[0].len(), 2);
        assert!(InfiniteWall::new(DVec3::X, 2.0).unwrap().surface_polygons(DVec3::ZERO, DVec3::ONE).is_empty());
    }
}
