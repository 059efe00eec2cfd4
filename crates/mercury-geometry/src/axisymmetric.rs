//! Axisymmetric walls: a convex profile in the (r, z) half-plane revolved about an axis
//! (MercuryDPM's `AxisymmetricIntersectionOfWalls`, the seed's `FiniteAxisSymmetricWall`).

use glam::{DQuat, DVec2, DVec3};

use crate::clip;
use crate::error::{GeometryError, check_finite, check_finite2, check_finite3, unit2, unit3};
use crate::wall::WallContact;

/// A half-plane `{ q : n . q >= p }` of the (r, z) plane (`q.x` = r, `q.y` = z) with the unit
/// normal `n` pointing into the wall; `p - n . q` is the signed distance, positive outside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    normal: DVec2,
    position: f64,
}

impl HalfPlane {
    /// The half-plane `n . q >= p` (normal into the wall; a non-unit normal is normalised and
    /// the position scaled with it). Errors name `normal` or `position`.
    pub fn new(normal: DVec2, position: f64) -> Result<Self, GeometryError> {
        let (n, len) = unit2("normal", normal)?;
        check_finite("position", position)?;
        Ok(Self { normal: n, position: position / len })
    }

    /// The half-plane bounded by the line through `point` with `normal` into the wall.
    pub fn through_point(normal: DVec2, point: DVec2) -> Result<Self, GeometryError> {
        let (n, _) = unit2("normal", normal)?;
        check_finite2("point", point)?;
        Self::new(n, n.dot(point))
    }

    /// The unit normal (r, z), pointing into the wall.
    pub fn normal(&self) -> DVec2 {
        self.normal
    }

    /// The position `p` in `n . q = p`.
    pub fn position(&self) -> f64 {
        self.position
    }

    /// Signed distance from `q` to the line, positive outside the half-plane.
    #[inline]
    pub fn distance(&self, q: DVec2) -> f64 {
        self.position - self.normal.dot(q)
    }
}

/// A part of a profile line on the boundary: `point + t dir`, `t0 <= t <= t1`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    line: usize,
    point: DVec2,
    dir: DVec2,
    t0: f64,
    t1: f64,
}

const REL_TOL: f64 = 1e-12;

/// The profile of an axisymmetric wall: a convex region of the (r, z) plane, given as an
/// intersection of half-planes (normals into the wall, the same convention as
/// [`IntersectionOfWalls`](crate::IntersectionOfWalls)), restricted to r >= 0. `r` is the
/// distance from the axis and `z` the coordinate along it; in MercuryDPM's and the seed's
/// terms the profile is a wall in the xz plane with x = r.
///
/// Its revolution about the axis is the solid. Profile lines lying on the axis (`r >= 0`
/// itself, as in a triangle with one side on the axis) bound the profile but are not
/// surfaces of the solid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Profile {
    lines: Vec<HalfPlane>,
    segments: Vec<Segment>,
    vertices: Vec<DVec2>,
    scale: f64,
}

impl Profile {
    /// A profile without half-planes, to be filled with [`add_half_plane`](Self::add_half_plane)
    /// or [`add_finite_wall`](Self::add_finite_wall).
    pub fn new() -> Self {
        Self::default()
    }

    /// The intersection of `half_planes` with r >= 0. Errors (`half_planes`): none given, an
    /// empty region, or a region without surface (all of r >= 0).
    pub fn from_half_planes(half_planes: impl IntoIterator<Item = HalfPlane>) -> Result<Self, GeometryError> {
        let mut p = Self { lines: half_planes.into_iter().collect(), ..Self::default() };
        p.rebuild();
        p.check("half_planes")?;
        Ok(p)
    }

    /// Adds the half-plane `{ q : normal . (q - point) >= 0 }`, `normal` into the wall
    /// (MercuryDPM's `addObject(Vec3D(nr, 0, nz), Vec3D(r, 0, z))`). The region must stay
    /// non-empty.
    pub fn add_half_plane(&mut self, normal: DVec2, point: DVec2) -> Result<&mut Self, GeometryError> {
        let h = HalfPlane::through_point(normal, point)?;
        self.push(h)
    }

    /// The seed's `add_finite_wall(normal, point)` in the (r, z) plane: the half-plane
    /// `normal . (q - point) <= 0`, `normal` pointing out of the wall (the same reading as
    /// [`IntersectionOfWalls::add_finite_wall`](crate::IntersectionOfWalls::add_finite_wall)).
    pub fn add_finite_wall(&mut self, normal: DVec2, point: DVec2) -> Result<&mut Self, GeometryError> {
        let (n, _) = unit2("normal", normal)?;
        self.add_half_plane(-n, point)
    }

    /// The seed's `add_finite_wall(normal, position)`: the half-plane `normal . q <= position`.
    /// The seed's `add_finite_wall(Vec3D(-1,0,0), -r)` is `add_finite_wall_at((-1, 0), -r)`:
    /// the wall `r >= R`, a cylinder of radius R with the particles inside.
    pub fn add_finite_wall_at(&mut self, normal: DVec2, position: f64) -> Result<&mut Self, GeometryError> {
        let h = HalfPlane::new(-normal, -position)?;
        self.push(h)
    }

    fn push(&mut self, h: HalfPlane) -> Result<&mut Self, GeometryError> {
        let mut next = self.clone();
        next.lines.push(h);
        next.rebuild();
        if next.segments.is_empty() && next.is_empty_region() {
            return Err(GeometryError::invalid(
                "normal",
                "this half-plane has no point in common with the others at r >= 0 (empty wall)",
            ));
        }
        *self = next;
        Ok(self)
    }

    /// The profile bounded by a convex chain of (r, z) points, without a closing side
    /// (MercuryDPM's `createOpenPrism(points)` on a profile): the wall is on the side the
    /// chain turns to. The hourglass neck is `open_prism(&[(0.05, 0.35), (0.025, 0.30),
    /// (0.05, 0.25)])`. Errors name the point (`points[i]`).
    pub fn open_prism(points: &[DVec2]) -> Result<Self, GeometryError> {
        Self::prism_impl(points, false)
    }

    /// The convex polygon through `points` (in order, either way round), MercuryDPM's
    /// `createPrism(points)` on a profile.
    pub fn prism(points: &[DVec2]) -> Result<Self, GeometryError> {
        Self::prism_impl(points, true)
    }

    fn prism_impl(points: &[DVec2], closed: bool) -> Result<Self, GeometryError> {
        for (i, p) in points.iter().enumerate() {
            check_finite2(&format!("points[{i}]"), *p)?;
        }
        let n = points.len();
        if n < 3 {
            return Err(GeometryError::invalid("points", format!("needs at least 3 points, got {n}")));
        }
        let nseg = if closed { n } else { n - 1 };
        let seg = |i: usize| points[(i + 1) % n] - points[i];
        for i in 0..nseg {
            if seg(i) == DVec2::ZERO {
                return Err(GeometryError::invalid(
                    format!("points[{}]", (i + 1) % n),
                    format!("coincides with points[{i}]"),
                ));
            }
        }
        let size = points.iter().map(|p| (*p - points[0]).length()).fold(0.0, f64::max);
        let sign = if closed {
            let area: f64 = (1..n - 1).map(|i| (points[i] - points[0]).perp_dot(points[i + 1] - points[0])).sum();
            area
        } else {
            (0..nseg - 1).map(|i| seg(i).perp_dot(seg(i + 1))).find(|c| c.abs() > 1e-12 * size * size).unwrap_or(0.0)
        };
        if sign.abs() <= 1e-12 * size * size {
            return Err(GeometryError::invalid("points", "all points lie on one line: the wall side is undefined"));
        }
        let s = sign.signum();
        let corners = if closed { n } else { n - 2 };
        let mut turning = 0.0;
        for c in 0..corners {
            let (a, b) = (seg(c), seg((c + 1) % nseg));
            let cross = s * a.perp_dot(b);
            if cross < -1e-12 * a.length() * b.length() {
                return Err(GeometryError::invalid(
                    format!("points[{}]", (c + 1) % n),
                    "the chain turns the other way here: the points must bound a convex region",
                ));
            }
            turning += cross.atan2(a.dot(b));
        }
        let full = std::f64::consts::TAU;
        if closed && (turning - full).abs() > 1e-6 {
            return Err(GeometryError::invalid(
                "points",
                format!("the polygon winds {:.3} times around its inside: not a simple convex polygon", turning / full),
            ));
        }
        if !closed && turning >= full - 1e-9 {
            return Err(GeometryError::invalid("points", "the chain turns by a full circle or more: not convex"));
        }
        let mut lines = Vec::with_capacity(nseg);
        for i in 0..nseg {
            // The wall is on the side the chain turns to.
            let e = seg(i);
            let normal = if s > 0.0 { DVec2::new(-e.y, e.x) } else { DVec2::new(e.y, -e.x) };
            lines.push(HalfPlane::through_point(normal, points[i])?);
        }
        let mut p = Self { lines, ..Self::default() };
        p.rebuild();
        p.check("points")?;
        Ok(p)
    }

    /// The half-planes.
    pub fn half_planes(&self) -> &[HalfPlane] {
        &self.lines
    }

    /// The corners of the region (including those on the axis).
    pub fn vertices(&self) -> &[DVec2] {
        &self.vertices
    }

    fn check(&self, field: &str) -> Result<(), GeometryError> {
        if self.lines.is_empty() {
            return Err(GeometryError::invalid(field, "a profile needs at least one half-plane"));
        }
        if self.segments.is_empty() {
            let why = if self.is_empty_region() {
                "the half-planes have no point in common at r >= 0 (empty wall)"
            } else {
                "the region is all of r >= 0: the wall would have no surface"
            };
            return Err(GeometryError::invalid(field, why));
        }
        Ok(())
    }

    /// Without boundary segments the region is either empty or all of r >= 0; this tells which
    /// (the region then contains (1, 0) scaled up if it is everything).
    fn is_empty_region(&self) -> bool {
        // A region without boundary in r > 0 contains a point of r > 0 iff it contains all of
        // them; probe one far from every line's influence.
        let probe = DVec2::new(1.0 + self.scale, 0.0);
        !self.lines.iter().all(|l| l.distance(probe) <= 0.0)
    }

    fn rebuild(&mut self) {
        let lines = &self.lines;
        let scale = lines.iter().map(|l| l.position().abs()).fold(f64::MIN_POSITIVE, f64::max);
        let axis = HalfPlane { normal: DVec2::X, position: 0.0 };
        let mut segments = Vec::new();
        let mut vertices: Vec<DVec2> = Vec::new();
        for (k, l) in lines.iter().enumerate() {
            let n = l.normal();
            let tol = REL_TOL * scale;
            // Lines on the axis bound the profile but are no surface of the solid.
            if n.y.abs() <= REL_TOL && l.position().abs() <= tol {
                continue;
            }
            let point = n * l.position();
            let dir = DVec2::new(-n.y, n.x);
            let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
            let mut feasible = true;
            for (m, other) in lines.iter().enumerate().filter(|&(m, _)| m != k).chain([(usize::MAX, &axis)]) {
                let _ = m;
                let g0 = -other.distance(point);
                let slope = other.normal().dot(dir);
                if slope.abs() <= REL_TOL {
                    if g0 < -tol {
                        feasible = false;
                        break;
                    }
                } else if slope > 0.0 {
                    t0 = t0.max(-g0 / slope);
                } else {
                    t1 = t1.min(-g0 / slope);
                }
            }
            if !feasible {
                continue;
            }
            if t0 > t1 {
                if t0 - t1 > tol {
                    continue;
                }
                let mid = 0.5 * (t0 + t1);
                (t0, t1) = (mid, mid);
            }
            for t in [t0, t1] {
                if t.is_finite() {
                    let v = point + dir * t;
                    if !vertices.iter().any(|w| (*w - v).length() <= 1e-9 * scale) {
                        vertices.push(v);
                    }
                }
            }
            segments.push(Segment { line: k, point, dir, t0, t1 });
        }
        self.scale = vertices.iter().map(|v| v.abs().max_element()).fold(scale, f64::max);
        self.segments = segments;
        self.vertices = vertices;
    }

    /// Signed distance from the profile point `q` (r >= 0) to the profile's surface segments
    /// and the unit normal into the wall, or `None` when the distance is at least `cutoff`.
    /// Outside the region this is the distance to the region; inside it is minus the distance
    /// to the nearest surface segment.
    pub fn contact(&self, q: DVec2, cutoff: f64) -> Option<(f64, DVec2)> {
        let mut dmax = f64::NEG_INFINITY;
        for l in &self.lines {
            dmax = dmax.max(l.distance(q));
        }
        if dmax >= cutoff || self.segments.is_empty() {
            return None;
        }
        let inside = dmax <= 0.0 && q.x >= 0.0;
        let mut best = (f64::INFINITY, 0usize, false, q);
        for (i, s) in self.segments.iter().enumerate() {
            let t_free = (q - s.point).dot(s.dir);
            let t = t_free.clamp(s.t0, s.t1);
            let c = s.point + s.dir * t;
            let d2 = (q - c).length_squared();
            if d2 < best.0 {
                best = (d2, i, s.t0 < t_free && t_free < s.t1, c);
            }
        }
        let (d2, i, interior, c) = best;
        let line = &self.lines[self.segments[i].line];
        let (distance, normal) = if interior {
            // The foot lies inside the segment: the exact distance to the line.
            (line.distance(q), line.normal())
        } else {
            let d = d2.sqrt();
            if d == 0.0 {
                (0.0, line.normal())
            } else if inside {
                (-d, (q - c) / d)
            } else {
                (d, (c - q) / d)
            }
        };
        (distance < cutoff).then_some((distance, normal))
    }

    /// Signed distance from `q` to the profile's surface (see [`contact`](Self::contact)).
    pub fn distance(&self, q: DVec2) -> f64 {
        self.contact(q, f64::INFINITY).map_or(f64::INFINITY, |c| c.0)
    }

    /// The surface segments cut to the rectangle `[0, rmax] x [zlo, zhi]` grown to contain the
    /// profile's vertices, with each segment's normal into the wall.
    fn segments_in(&self, rmax: f64, zlo: f64, zhi: f64) -> Vec<(DVec2, DVec2, DVec2)> {
        let (mut lo, mut hi) = (DVec2::new(0.0, zlo), DVec2::new(rmax, zhi));
        for v in &self.vertices {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        let mut out = Vec::new();
        for s in &self.segments {
            let (mut t0, mut t1) = (s.t0, s.t1);
            // Liang-Barsky against the rectangle.
            for (d, p, a, b) in [(s.dir.x, s.point.x, lo.x, hi.x), (s.dir.y, s.point.y, lo.y, hi.y)] {
                if d == 0.0 {
                    if p < a || p > b {
                        t1 = f64::NEG_INFINITY;
                    }
                } else {
                    let (u, v) = ((a - p) / d, (b - p) / d);
                    t0 = t0.max(u.min(v));
                    t1 = t1.min(u.max(v));
                }
            }
            if t0 < t1 {
                out.push((s.point + s.dir * t0, s.point + s.dir * t1, self.lines[s.line].normal()));
            }
        }
        out
    }
}

/// Number of facets around the axis in [`AxisymmetricIntersectionOfWalls::surface_polygons`].
pub const RING_FACETS: usize = 72;

/// A wall with rotational symmetry: the [`Profile`] (a convex region of the (r, z) plane)
/// revolved about the axis through `origin` along `axis`; `z` is measured from `origin` along
/// `axis` and `r` is the distance from the axis.
///
/// Contact: for a centre at (r, z) the distance and normal are those of the closest point of
/// the profile's surface in the (r, z) plane through the centre; this is the exact distance to
/// the revolved surface (a point at angle phi from that plane is never closer). The normal is
/// `n_r e_r + n_z axis` with `e_r` the radial direction of the centre. A centre exactly on the
/// axis has no radial direction; one perpendicular to the axis is used.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisymmetricIntersectionOfWalls {
    origin: DVec3,
    axis: DVec3,
    profile: Profile,
}

impl AxisymmetricIntersectionOfWalls {
    /// The profile revolved about the axis through `origin` along `axis` (normalised). Errors
    /// name `origin`, `axis` or `profile`.
    pub fn new(origin: DVec3, axis: DVec3, profile: Profile) -> Result<Self, GeometryError> {
        check_finite3("origin", origin)?;
        let (axis, _) = unit3("axis", axis)?;
        profile.check("profile")?;
        Ok(Self { origin, axis, profile })
    }

    /// A cylindrical container: the wall is `r >= radius`, the particles are inside (the
    /// hourglass's outer wall, MercuryDPM's `addObject(Vec3D(1,0,0), Vec3D(radius,0,0))`).
    pub fn outer_cylinder(origin: DVec3, axis: DVec3, radius: f64) -> Result<Self, GeometryError> {
        let radius = positive("radius", radius)?;
        let mut p = Profile::new();
        p.add_half_plane(DVec2::X, DVec2::new(radius, 0.0))?;
        Self::new(origin, axis, p)
    }

    /// A solid rod: the wall is `r <= radius`, the particles are outside.
    pub fn inner_cylinder(origin: DVec3, axis: DVec3, radius: f64) -> Result<Self, GeometryError> {
        let radius = positive("radius", radius)?;
        let mut p = Profile::new();
        p.add_half_plane(DVec2::NEG_X, DVec2::new(radius, 0.0))?;
        Self::new(origin, axis, p)
    }

    /// A solid cone (particles outside): base disc of `radius` at `z = 0`, apex on the axis at
    /// `z = height` (either sign).
    pub fn cone(origin: DVec3, axis: DVec3, radius: f64, height: f64) -> Result<Self, GeometryError> {
        let radius = positive("radius", radius)?;
        check_finite("height", height)?;
        if height == 0.0 {
            return Err(GeometryError::invalid("height", "must be non-zero"));
        }
        let p = Profile::prism(&[DVec2::ZERO, DVec2::new(radius, 0.0), DVec2::new(0.0, height)])?;
        Self::new(origin, axis, p)
    }

    /// A funnel (hopper) with the particles inside: the conical surface from the circle
    /// `outlet = (r, z)` to the circle `rim = (r, z)`; the wall fills everything outside the
    /// cone between the heights of the two circles (its flat ends are the annuli beyond them).
    pub fn funnel(origin: DVec3, axis: DVec3, outlet: DVec2, rim: DVec2) -> Result<Self, GeometryError> {
        check_finite2("outlet", outlet)?;
        check_finite2("rim", rim)?;
        if outlet.x < 0.0 {
            return Err(GeometryError::invalid("outlet", "the radius must be >= 0"));
        }
        if rim.x < 0.0 {
            return Err(GeometryError::invalid("rim", "the radius must be >= 0"));
        }
        if outlet.y == rim.y {
            return Err(GeometryError::invalid("rim", "must be at a different height than the outlet"));
        }
        let e = rim - outlet;
        // The perpendicular pointing away from the axis.
        let n = if e.y > 0.0 { DVec2::new(e.y, -e.x) } else { DVec2::new(-e.y, e.x) };
        let (zlo, zhi) = (outlet.y.min(rim.y), outlet.y.max(rim.y));
        let p = Profile::from_half_planes([
            HalfPlane::through_point(n, outlet)?,
            HalfPlane::new(DVec2::Y, zlo)?,
            HalfPlane::new(DVec2::NEG_Y, -zhi)?,
        ])?;
        Self::new(origin, axis, p)
    }

    /// A point on the axis, where `z = 0`.
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The unit axis.
    pub fn axis(&self) -> DVec3 {
        self.axis
    }

    /// The profile.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// Profile coordinates (r, z) of `x` and its radial unit vector.
    fn to_profile(&self, x: DVec3) -> (DVec2, DVec3) {
        let w = x - self.origin;
        let z = w.dot(self.axis);
        let radial = w - self.axis * z;
        let r = radial.length();
        let e_r = if r > 0.0 { radial / r } else { self.axis.any_orthonormal_vector() };
        (DVec2::new(r, z), e_r)
    }

    /// Signed distance from `x` to the surface (positive outside the wall).
    pub fn distance(&self, x: DVec3) -> f64 {
        self.contact(x, f64::INFINITY).map_or(f64::INFINITY, |c| c.distance)
    }

    /// The contact query: signed distance and unit normal into the wall, or `None` when the
    /// distance is at least `cutoff`.
    pub fn contact(&self, x: DVec3, cutoff: f64) -> Option<WallContact> {
        let (q, e_r) = self.to_profile(x);
        let (distance, n) = self.profile.contact(q, cutoff)?;
        Some(WallContact { distance, normal: e_r * n.x + self.axis * n.y })
    }

    /// Moves the wall by `displacement`.
    pub fn translate(&mut self, displacement: DVec3) {
        self.origin += displacement;
    }

    /// Rotates the wall by the unit quaternion `rotation` about `pivot` (a rotation about its
    /// own axis leaves it unchanged up to rounding).
    pub fn rotate(&mut self, rotation: DQuat, pivot: DVec3) {
        self.origin = pivot + rotation * (self.origin - pivot);
        self.axis = (rotation * self.axis).normalize();
    }

    /// The surface as [`RING_FACETS`] planar quads (triangles at the axis) per profile
    /// segment, wound counter-clockwise seen from outside the wall. Unbounded segments are cut
    /// to the heights and the largest radius of the box `[lo, hi]` (grown to contain the
    /// profile's corners).
    pub fn surface_polygons(&self, lo: DVec3, hi: DVec3) -> Vec<Vec<DVec3>> {
        let (mut zlo, mut zhi, mut rmax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            let (q, _) = self.to_profile(c);
            zlo = zlo.min(q.y);
            zhi = zhi.max(q.y);
            rmax = rmax.max(q.x);
        }
        let e1 = self.axis.any_orthonormal_vector();
        let e2 = self.axis.cross(e1);
        let ring: Vec<DVec3> = (0..=RING_FACETS)
            .map(|i| {
                let phi = std::f64::consts::TAU * (i % RING_FACETS) as f64 / RING_FACETS as f64;
                e1 * phi.cos() + e2 * phi.sin()
            })
            .collect();
        let at = |q: DVec2, e: DVec3| self.origin + self.axis * q.y + e * q.x;
        let scale = clip::box_scale(lo.min(hi), lo.max(hi)).max(self.profile.scale);
        let mut out = Vec::new();
        for (a, b, n) in self.profile.segments_in(rmax, zlo, zhi) {
            for i in 0..RING_FACETS {
                let quad = vec![at(a, ring[i]), at(b, ring[i]), at(b, ring[i + 1]), at(a, ring[i + 1])];
                let mid = (ring[i] + ring[i + 1]).normalize();
                let outward = -(mid * n.x + self.axis * n.y);
                if let Some(p) = clip::finish(quad, outward, scale) {
                    out.push(p);
                }
            }
        }
        out
    }
}

fn positive(field: &str, x: f64) -> Result<f64, GeometryError> {
    check_finite(field, x)?;
    if x > 0.0 { Ok(x) } else { Err(GeometryError::invalid(field, format!("must be > 0, got {x}"))) }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = 1e-14;

    fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
        (a - b).length() < tol
    }

    #[test]
    fn outer_cylinder_of_the_hourglass() {
        // Radius 0.05 about the z axis through (0.05, 0.05).
        let c = AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::new(0.05, 0.05, 0.0), DVec3::Z, 0.05).unwrap();
        let k = c.contact(DVec3::new(0.08, 0.05, 0.4), 1.0).unwrap();
        assert!((k.distance - 0.02).abs() < EPS);
        assert!(close(k.normal, DVec3::X, EPS));
        let k = c.contact(DVec3::new(0.05, 0.01, 0.1), 1.0).unwrap();
        assert!((k.distance - 0.01).abs() < EPS);
        assert!(close(k.normal, DVec3::NEG_Y, EPS));
        // Outside the cylinder is inside the wall.
        let k = c.contact(DVec3::new(0.05, 0.12, 0.1), 1.0).unwrap();
        assert!((k.distance + 0.02).abs() < EPS);
        assert!(close(k.normal, DVec3::Y, EPS));
        assert!(c.contact(DVec3::new(0.06, 0.05, 0.0), 0.03).is_none());
    }

    #[test]
    fn seed_axisymmetric_example_and_rod() {
        // The seed: add_finite_wall(Vec3D(-1,0,0), -r) with the axis z through the origin.
        let r = 0.3;
        let mut p = Profile::new();
        p.add_finite_wall_at(DVec2::NEG_X, -r).unwrap();
        let w = AxisymmetricIntersectionOfWalls::new(DVec3::ZERO, DVec3::Z, p).unwrap();
        let k = w.contact(DVec3::new(0.0, 0.1, 5.0), 1.0).unwrap();
        assert!((k.distance - 0.2).abs() < EPS);
        assert!(close(k.normal, DVec3::Y, EPS));
        // A rod of radius 0.3: the particles are outside.
        let rod = AxisymmetricIntersectionOfWalls::inner_cylinder(DVec3::ZERO, DVec3::X, r).unwrap();
        let k = rod.contact(DVec3::new(2.0, 0.0, -0.5), 1.0).unwrap();
        assert!((k.distance - 0.2).abs() < EPS);
        assert!(close(k.normal, DVec3::Z, EPS));
        // Inside the rod, 0.1 below its surface, pushed out radially.
        let k = rod.contact(DVec3::new(2.0, 0.2, 0.0), 1.0).unwrap();
        assert!((k.distance + 0.1).abs() < EPS);
        assert!(close(k.normal, DVec3::NEG_Y, EPS));
    }

    /// Anchor 5.4: the neck is the open prism (0.05, 0.35) -> (0.025, 0.30) -> (0.05, 0.25)
    /// revolved about the z axis through (0.05, 0.05).
    #[test]
    fn hourglass_neck() {
        let profile =
            Profile::open_prism(&[DVec2::new(0.05, 0.35), DVec2::new(0.025, 0.30), DVec2::new(0.05, 0.25)]).unwrap();
        let centre = DVec3::new(0.05, 0.05, 0.0);
        let neck = AxisymmetricIntersectionOfWalls::new(centre, DVec3::Z, profile).unwrap();
        // At the waist, 0.005 inside the opening radius 0.025: the tip circle. (The tip's z is
        // 0.30 to an ulp, which tilts the normal by up to 1.1e-14 at this distance.)
        let k = neck.contact(centre + DVec3::new(0.0, 0.02, 0.30), 1.0).unwrap();
        assert!((k.distance - 0.005).abs() < EPS);
        assert!(close(k.normal, DVec3::Y, 2e-14), "{:?}", k.normal);
        // Above the waist, facing the upper cone: the line through (0.025, 0.30) and
        // (0.05, 0.35) has normal (2, -1)/sqrt(5) into the wall.
        let q = DVec2::new(0.02, 0.33);
        let n = DVec2::new(2.0, -1.0) / 5f64.sqrt();
        let expected = -(q - DVec2::new(0.025, 0.30)).dot(n);
        let x = centre + DVec3::new(-q.x, 0.0, q.y);
        let k = neck.contact(x, 1.0).unwrap();
        assert!((k.distance - expected).abs() < EPS && expected > 0.0);
        assert!(close(k.normal, DVec3::new(-n.x, 0.0, n.y), EPS), "{:?}", k.normal);
        // On the axis the distance is the tip's.
        assert!((neck.distance(centre + DVec3::Z * 0.30) - 0.025).abs() < EPS);
        // The open prism is unbounded: far above, the upper cone keeps widening.
        assert!(neck.distance(centre + DVec3::new(0.0, 0.0, 0.6)) > 0.1);
    }

    #[test]
    fn cone_and_funnel() {
        // Solid cone: base radius 1 at z = 0, apex at z = 2.
        let c = AxisymmetricIntersectionOfWalls::cone(DVec3::ZERO, DVec3::Z, 1.0, 2.0).unwrap();
        // Straight above the apex.
        assert!((c.distance(DVec3::new(0.0, 0.0, 2.5)) - 0.5).abs() < EPS);
        // Below the base.
        let k = c.contact(DVec3::new(0.3, 0.4, -0.25), 1.0).unwrap();
        assert!((k.distance - 0.25).abs() < EPS);
        assert!(close(k.normal, DVec3::Z, EPS));
        // Beyond the rim circle (1, 0): radial offset 0.6 at height -0.8 from the rim.
        let k = c.contact(DVec3::new(0.0, -1.6, -0.8), 2.0).unwrap();
        assert!((k.distance - 1.0).abs() < EPS);
        assert!(close(k.normal, DVec3::new(0.0, 0.6, 0.8), EPS));
        // Inside, on the axis at z = 0.1: nearest is the base (0.1), not the axis.
        let k = c.contact(DVec3::new(0.0, 0.0, 0.1), 1.0).unwrap();
        assert!((k.distance + 0.1).abs() < EPS);
        assert!(close(k.normal, DVec3::Z, EPS));
        // Funnel: outlet radius 0.1 at z = 0, rim radius 0.5 at z = 0.4 (45 degrees).
        let f =
            AxisymmetricIntersectionOfWalls::funnel(DVec3::ZERO, DVec3::Z, DVec2::new(0.1, 0.0), DVec2::new(0.5, 0.4))
                .unwrap();
        let x = DVec3::new(0.2, 0.0, 0.3);
        let k = f.contact(x, 1.0).unwrap();
        // Distance to the line r - z = 0.1 from (0.2, 0.3): |0.2 - 0.3 - 0.1|/sqrt(2).
        assert!((k.distance - 0.2 / 2f64.sqrt()).abs() < EPS);
        assert!(close(k.normal, DVec3::new(1.0, 0.0, -1.0) / 2f64.sqrt(), EPS));
        // Below the outlet, on the axis: the outlet circle.
        assert!((f.distance(DVec3::new(0.0, 0.0, -0.1)) - 0.02f64.sqrt()).abs() < EPS);
    }

    /// Revolving a convex profile can give a solid with a conical dent (here the wall is
    /// z <= r above z = -1: a slab with a cone cut out of its top). Inside the wall, the depth
    /// below the nearest *line* would be wrong where that line's foot falls beyond the axis;
    /// the distance is the one to the nearest surface segment.
    #[test]
    fn inside_a_dented_solid() {
        let p = Profile::from_half_planes([
            HalfPlane::new(DVec2::new(1.0, -1.0), 0.0).unwrap(),
            HalfPlane::new(DVec2::Y, -1.0).unwrap(),
        ])
        .unwrap();
        let w = AxisymmetricIntersectionOfWalls::new(DVec3::ZERO, DVec3::Z, p).unwrap();
        // At (r, z) = (0.1, -0.5): 0.5 above the bottom, 0.51 from the apex; the line z = r is
        // 0.42 away but only beyond the axis.
        let k = w.contact(DVec3::new(0.0, 0.1, -0.5), 1.0).unwrap();
        assert!((k.distance + 0.5).abs() < EPS, "{}", k.distance);
        assert!(close(k.normal, DVec3::Z, EPS));
        // Near the dent's surface the line is the nearest.
        let k = w.contact(DVec3::new(0.1, 0.0, -0.05), 1.0).unwrap();
        assert!((k.distance + 0.15 / 2f64.sqrt()).abs() < EPS);
        assert!(close(k.normal, DVec3::new(1.0, 0.0, -1.0) / 2f64.sqrt(), EPS));
        // On the axis above the apex, outside: the cone surface z = r, 0.25/sqrt(2) away.
        assert!((w.distance(DVec3::new(0.0, 0.0, 0.25)) - 0.25 / 2f64.sqrt()).abs() < EPS);
    }

    #[test]
    fn invalid_profiles_name_the_field() {
        let field = |r: Result<AxisymmetricIntersectionOfWalls, GeometryError>| match r {
            Err(GeometryError::Invalid { field, .. })
            | Err(GeometryError::ZeroVector { field, .. })
            | Err(GeometryError::NotFinite { field, .. }) => field,
            other => panic!("expected an error, got {other:?}"),
        };
        assert_eq!(field(AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::ZERO, DVec3::ZERO, 1.0)), "axis");
        assert_eq!(field(AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::ZERO, DVec3::Z, -1.0)), "radius");
        assert_eq!(field(AxisymmetricIntersectionOfWalls::new(DVec3::ZERO, DVec3::Z, Profile::new())), "profile");
        assert_eq!(
            field(AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::new(0.0, f64::NAN, 0.0), DVec3::Z, 1.0)),
            "origin"
        );
        // r <= -1 has no point at r >= 0; r >= -1 is everything.
        let mut p = Profile::new();
        assert!(p.add_half_plane(DVec2::NEG_X, DVec2::new(-1.0, 0.0)).is_err());
        p.add_half_plane(DVec2::X, DVec2::new(-1.0, 0.0)).unwrap();
        assert_eq!(field(AxisymmetricIntersectionOfWalls::new(DVec3::ZERO, DVec3::Z, p)), "profile");
        assert!(Profile::open_prism(&[DVec2::ZERO, DVec2::X]).is_err());
        let zigzag = [DVec2::ZERO, DVec2::new(1.0, 1.0), DVec2::new(2.0, 0.0), DVec2::new(3.0, 1.0)];
        match Profile::open_prism(&zigzag) {
            Err(GeometryError::Invalid { field, .. }) => assert_eq!(field, "points[2]"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn polygons_of_a_cylinder_and_a_cone() {
        let c = AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::new(0.05, 0.05, 0.0), DVec3::Z, 0.05).unwrap();
        let polys = c.surface_polygons(DVec3::ZERO, DVec3::new(0.1, 0.1, 0.6));
        assert_eq!(polys.len(), RING_FACETS);
        let area: f64 = polys.iter().map(|p| clip::area_vector(p).length()).sum();
        // A 72-gon prism of circumradius 0.05 and height 0.6.
        let side = 2.0 * 0.05 * (std::f64::consts::PI / RING_FACETS as f64).sin();
        assert!((area - RING_FACETS as f64 * side * 0.6).abs() < 1e-14, "{area}");
        for p in &polys {
            assert_eq!(p.len(), 4);
            // Seen from inside (the particles' side), counter-clockwise: the area vector points
            // to the axis.
            let centre = p.iter().copied().sum::<DVec3>() / 4.0;
            let a = clip::area_vector(p);
            assert!(a.dot(DVec3::new(0.05, 0.05, centre.z) - centre) > 0.0);
        }
        // A cone: 72 quads for the base (triangles at the axis) and 72 for the side.
        let cone = AxisymmetricIntersectionOfWalls::cone(DVec3::ZERO, DVec3::Z, 1.0, 2.0).unwrap();
        let polys = cone.surface_polygons(DVec3::splat(-0.1), DVec3::splat(0.1));
        assert_eq!(polys.len(), 2 * RING_FACETS);
        assert!(polys.iter().all(|p| p.len() == 3));
    }
}
