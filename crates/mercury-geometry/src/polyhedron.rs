//! Convex polyhedral walls: intersections of half-spaces (MercuryDPM's `IntersectionOfWalls`,
//! the seed's `FiniteWall`), and prisms built from a list of points.

use glam::{DQuat, DVec3};

use crate::clip;
use crate::error::{GeometryError, check_finite3, unit3};
use crate::plane::InfiniteWall;
use crate::wall::WallContact;

/// A convex polyhedral wall: the solid is the intersection of the wall sides of its planes.
///
/// # Convention
///
/// Each plane is an [`InfiniteWall`] with its normal pointing **into the wall** (the solid),
/// exactly as for a single infinite wall and as in MercuryDPM's
/// `IntersectionOfWalls::addObject(normal, point)`: the solid is
///
/// ```text
/// S = { r : n_k . (r - p_k) >= 0 for every plane k }
/// ```
///
/// so a polyhedron with one plane is that infinite wall. [`add_plane`](Self::add_plane) takes
/// a normal in this convention.
///
/// [`add_finite_wall`](Self::add_finite_wall) takes the normal the other way round, pointing
/// **out of the wall, towards the particles**, because that is what the seed's example means:
/// for A, B, C (in either order) and `D = (B - C) x (A - B)`,
///
/// ```text
/// w1.add_finite_wall(Cross(A-B, D), A);
/// w1.add_finite_wall(Cross(B-C, D), B);
/// w1.add_finite_wall(Cross(C-A, D), C);
/// ```
///
/// gives normals that point away from the triangle (`(A-B) x D . (C - A) = -|D|^2 < 0`
/// whatever the order of the points), so only the outward reading makes that wall the
/// triangular prism through A, B, C (with normals into the wall it would be empty). The prism
/// constructors ([`prism`](Self::prism), [`open_prism`](Self::open_prism)) need no normals.
///
/// # Contact
///
/// For a centre outside the solid the distance and normal are those of the closest point of
/// the solid's surface: a face (normal = the face's normal), an edge (normal along the
/// perpendicular from the centre to the edge) or a vertex (normal along centre to vertex).
/// This is computed exactly, for bounded and unbounded solids alike (MercuryDPM's own search
/// looks at no more than the three nearest planes). For a centre inside the solid the distance
/// is minus the depth below the nearest face and the normal is that face's normal, as in
/// MercuryDPM (the face of least penetration); for a convex solid that face does contain the
/// closest surface point, so the signed distance is continuous across the surface.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IntersectionOfWalls {
    planes: Vec<InfiniteWall>,
    // Derived from `planes` by `rebuild` (a pure function of them, so a restart file holding
    // only the planes continues bit for bit).
    edges: Vec<Edge>,
    vertices: Vec<DVec3>,
    scale: f64,
}

/// The part of the line where two planes meet that lies on the solid: `point + t dir`,
/// `t0 <= t <= t1` (either bound may be infinite).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Edge {
    point: DVec3,
    dir: DVec3,
    t0: f64,
    t1: f64,
}

/// Planes whose normals make an angle below this (radians) count as parallel.
const PARALLEL: f64 = 1e-10;
/// Relative tolerance of the feasibility tests.
const REL_TOL: f64 = 1e-12;

impl IntersectionOfWalls {
    /// A polyhedron without planes, to be filled with [`add_plane`](Self::add_plane) or
    /// [`add_finite_wall`](Self::add_finite_wall) (it has no surface until then, and a
    /// [`Wall`](crate::Wall) refuses it).
    pub fn new() -> Self {
        Self::default()
    }

    /// The intersection of the wall sides of `planes` (normals into the wall). Errors: no
    /// plane (`planes`), or planes without a common point (`planes`).
    pub fn from_planes(planes: impl IntoIterator<Item = InfiniteWall>) -> Result<Self, GeometryError> {
        let mut s = Self { planes: planes.into_iter().collect(), ..Self::default() };
        if s.planes.is_empty() {
            return Err(GeometryError::invalid("planes", "an intersection of walls needs at least one plane"));
        }
        s.rebuild();
        if !s.has_points() {
            return Err(GeometryError::invalid("planes", "the half-spaces have no point in common (empty wall)"));
        }
        Ok(s)
    }

    /// Adds the half-space `{ r : normal . (r - point) >= 0 }`: `normal` points **into** the
    /// wall, as for an [`InfiniteWall`] (MercuryDPM's `addObject(normal, point)`). Fails
    /// (leaving the wall unchanged) when the normal is zero, a value is not finite, or the new
    /// half-space leaves no common point with the others.
    pub fn add_plane(&mut self, normal: DVec3, point: DVec3) -> Result<&mut Self, GeometryError> {
        let plane = InfiniteWall::through_point(normal, point)?;
        self.push_plane(plane)
    }

    /// The seed's `add_finite_wall(normal, point)`: adds the half-space
    /// `{ r : normal . (r - point) <= 0 }`, i.e. `normal` points **out of** the wall, towards
    /// the particles (see the type's documentation for why). Equivalent to
    /// `add_plane(-normal, point)`.
    pub fn add_finite_wall(&mut self, normal: DVec3, point: DVec3) -> Result<&mut Self, GeometryError> {
        let (n, _) = unit3("normal", normal)?;
        self.add_plane(-n, point)
    }

    /// The seed's `add_finite_wall(normal, position)`: the half-space `normal . r <= position`
    /// (normal out of the wall; a non-unit normal scales the position as in
    /// [`InfiniteWall::new`]).
    pub fn add_finite_wall_at(&mut self, normal: DVec3, position: f64) -> Result<&mut Self, GeometryError> {
        let plane = InfiniteWall::new(-normal, -position)?;
        self.push_plane(plane)
    }

    fn push_plane(&mut self, plane: InfiniteWall) -> Result<&mut Self, GeometryError> {
        let mut next = self.clone();
        next.planes.push(plane);
        next.rebuild();
        if !next.has_points() {
            return Err(GeometryError::invalid(
                "normal",
                "this half-space has no point in common with the others (empty wall)",
            ));
        }
        *self = next;
        Ok(self)
    }

    /// The axis-aligned box `[min, max]` as a solid (particles outside). Errors name `min` /
    /// `max` (not finite, or `min` not below `max` in every component).
    pub fn cuboid(min: DVec3, max: DVec3) -> Result<Self, GeometryError> {
        check_finite3("min", min)?;
        check_finite3("max", max)?;
        if !(min.x < max.x && min.y < max.y && min.z < max.z) {
            return Err(GeometryError::invalid("max", format!("must exceed min in every component: {min} vs {max}")));
        }
        let mut planes = Vec::with_capacity(6);
        for a in [DVec3::X, DVec3::Y, DVec3::Z] {
            planes.push(InfiniteWall::through_point(a, min)?);
            planes.push(InfiniteWall::through_point(-a, max)?);
        }
        Self::from_planes(planes)
    }

    /// The closed prism through a convex polygon (the seed's `create_prism_wall(points)`,
    /// MercuryDPM's `createPrism(points)`): all points must lie in one plane and form a convex
    /// polygon, listed in order around it (clockwise or counter-clockwise: the solid is the
    /// polygon's inside either way), extruded infinitely both ways along the polygon's normal.
    /// Errors name the offending point (`points[i]`).
    pub fn prism(points: &[DVec3]) -> Result<Self, GeometryError> {
        Self::prism_impl(points, None, true)
    }

    /// The open prism through a convex chain of points (MercuryDPM's `createOpenPrism(points)`):
    /// one face per segment `points[i] -> points[i+1]`, no face closing the chain, infinite
    /// along the normal of the points' plane. The solid is on the side the chain turns to (the
    /// side of `points[2]` seen from the first segment), so the chain bounds a convex region
    /// that is open where the chain is. Needs at least three points, not all on one line, all
    /// in one plane, turning one way only.
    pub fn open_prism(points: &[DVec3]) -> Result<Self, GeometryError> {
        Self::prism_impl(points, None, false)
    }

    /// [`prism`](Self::prism) with the extrusion direction given (MercuryDPM's
    /// `createPrism(points, prismAxis)`). Face `i` has the normal
    /// `(points[i] - points[i+1]) x axis` into the wall: the solid is on the left of each
    /// segment seen from the tip of `axis`, so the points must go counter-clockwise around
    /// the polygon seen from there. The points need not lie in a plane normal to `axis`.
    pub fn prism_with_axis(points: &[DVec3], axis: DVec3) -> Result<Self, GeometryError> {
        Self::prism_impl(points, Some(axis), true)
    }

    /// [`open_prism`](Self::open_prism) with the extrusion direction given (MercuryDPM's
    /// `createOpenPrism(points, prismAxis)`): the solid is on the left of each segment seen from
    /// the tip of `axis` (two points suffice: a single face).
    pub fn open_prism_with_axis(points: &[DVec3], axis: DVec3) -> Result<Self, GeometryError> {
        Self::prism_impl(points, Some(axis), false)
    }

    fn prism_impl(points: &[DVec3], axis: Option<DVec3>, closed: bool) -> Result<Self, GeometryError> {
        for (i, p) in points.iter().enumerate() {
            check_finite3(&format!("points[{i}]"), *p)?;
        }
        let n = points.len();
        let min = if closed || axis.is_none() { 3 } else { 2 };
        if n < min {
            return Err(GeometryError::invalid("points", format!("needs at least {min} points, got {n}")));
        }
        let nseg = if closed { n } else { n - 1 };
        let seg = |i: usize| points[(i + 1) % n] - points[i];
        for i in 0..nseg {
            if seg(i) == DVec3::ZERO {
                return Err(GeometryError::invalid(
                    format!("points[{}]", (i + 1) % n),
                    format!("coincides with points[{i}]"),
                ));
            }
        }
        let size = points.iter().map(|p| (*p - points[0]).length()).fold(0.0, f64::max);
        let axis = match axis {
            Some(a) => unit3("axis", a)?.0,
            None => {
                // The plane of the first corner that is not straight.
                let corner = (0..n - 2).find(|&i| seg(i).cross(seg(i + 1)).length() > 1e-12 * size * size);
                let Some(c) = corner else {
                    return Err(GeometryError::invalid(
                        "points",
                        "all points lie on one line: the wall side is undefined",
                    ));
                };
                let a = seg(c).cross(seg(c + 1)).normalize();
                for (i, p) in points.iter().enumerate() {
                    let d = (*p - points[c]).dot(a);
                    if d.abs() > 1e-9 * size {
                        return Err(GeometryError::invalid(
                            format!("points[{i}]"),
                            format!(
                                "lies {d} off the plane of the other points (a prism needs all points in one plane)"
                            ),
                        ));
                    }
                }
                if closed {
                    // Newell's normal: the points run counter-clockwise around it.
                    let newell: DVec3 =
                        (1..n - 1).map(|i| (points[i] - points[0]).cross(points[i + 1] - points[0])).sum();
                    if newell.dot(a) < 0.0 { -a } else { a }
                } else {
                    a
                }
            }
        };
        // Segments projected on the plane normal to the axis.
        let flat = |v: DVec3| v - axis * v.dot(axis);
        for i in 0..nseg {
            if flat(seg(i)).length() <= 1e-12 * seg(i).length() {
                return Err(GeometryError::invalid(
                    format!("points[{}]", (i + 1) % n),
                    format!("the segment from points[{i}] is parallel to the prism axis"),
                ));
            }
        }
        let corners = if closed { n } else { n - 2 };
        let mut turning = 0.0;
        for c in 0..corners {
            let (a, b) = (flat(seg(c)), flat(seg((c + 1) % nseg)));
            let cross = a.cross(b).dot(axis);
            if cross < -1e-12 * a.length() * b.length() {
                return Err(GeometryError::invalid(
                    format!("points[{}]", (c + 1) % n),
                    "the chain turns the other way here: the points must bound a convex region on the left of each \
                     segment seen from the tip of the axis",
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
        let mut planes = Vec::with_capacity(nseg);
        for i in 0..nseg {
            planes.push(InfiniteWall::through_point(axis.cross(seg(i)), points[i])?);
        }
        Self::from_planes(planes)
    }

    /// The planes (normals into the wall).
    pub fn planes(&self) -> &[InfiniteWall] {
        &self.planes
    }

    /// The vertices of the solid (points where three or more faces meet), in no particular
    /// order; empty for prisms, wedges and slabs.
    pub fn vertices(&self) -> &[DVec3] {
        &self.vertices
    }

    /// Recomputes edges and vertices from the planes.
    fn rebuild(&mut self) {
        let planes = &self.planes;
        let scale = planes.iter().map(|p| p.position().abs()).fold(f64::MIN_POSITIVE, f64::max);
        let mut edges = Vec::new();
        let mut vertices: Vec<DVec3> = Vec::new();
        for a in 0..planes.len() {
            for b in a + 1..planes.len() {
                let (na, nb) = (planes[a].normal(), planes[b].normal());
                let u = na.cross(nb);
                let ul = u.length();
                if ul < PARALLEL {
                    continue;
                }
                let dir = u / ul;
                let c = na.dot(nb);
                let den = ul * ul;
                let (pa, pb) = (planes[a].position(), planes[b].position());
                let point = na * ((pa - c * pb) / den) + nb * ((pb - c * pa) / den);
                let tol = REL_TOL * scale.max(point.abs().max_element());
                let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
                let mut feasible = true;
                for (m, pm) in planes.iter().enumerate() {
                    if m == a || m == b {
                        continue;
                    }
                    // Inside the solid where g(t) = n_m . (point + t dir) - p_m >= 0.
                    let g0 = -pm.distance(point);
                    let slope = pm.normal().dot(dir);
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
                        if !vertices.iter().any(|w| (*w - v).length() <= 1e-9 * scale.max(v.abs().max_element())) {
                            vertices.push(v);
                        }
                    }
                }
                edges.push(Edge { point, dir, t0, t1 });
            }
        }
        let scale = vertices.iter().map(|v| v.abs().max_element()).fold(scale, f64::max);
        self.edges = edges;
        self.vertices = vertices;
        self.scale = scale;
    }

    /// Whether the solid has at least one point (after `rebuild`).
    fn has_points(&self) -> bool {
        if self.planes.is_empty() {
            return false;
        }
        if !self.edges.is_empty() {
            return true;
        }
        // Two non-parallel planes always meet on the boundary of a non-empty solid, so without
        // edges the solid is empty unless all planes are parallel (a half-space or a slab).
        let n0 = self.planes[0].normal();
        if self.planes.iter().any(|p| p.normal().cross(n0).length() >= PARALLEL) {
            return false;
        }
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for p in &self.planes {
            // Along n0: s n0 . r >= p with s = +-1.
            if p.normal().dot(n0) > 0.0 { lo = lo.max(p.position()) } else { hi = hi.min(-p.position()) }
        }
        lo <= hi + REL_TOL * self.scale
    }

    /// Signed distance from `point` to the surface: positive outside the solid, negative
    /// inside (minus the depth below the nearest face).
    pub fn distance(&self, point: DVec3) -> f64 {
        self.contact(point, f64::INFINITY).map_or(f64::INFINITY, |c| c.distance)
    }

    /// The contact query: signed distance to the surface and unit normal pointing from the
    /// point into the wall, or `None` when the distance is at least `cutoff` (or the
    /// polyhedron has no plane). See the type's documentation.
    pub fn contact(&self, x: DVec3, cutoff: f64) -> Option<WallContact> {
        let mut dmax = f64::NEG_INFINITY;
        let mut kmax = usize::MAX;
        for (k, p) in self.planes.iter().enumerate() {
            let d = p.distance(x);
            if d > dmax {
                dmax = d;
                kmax = k;
            }
        }
        if kmax == usize::MAX || dmax >= cutoff {
            // The solid lies inside each half-space, so its distance is at least dmax.
            return None;
        }
        if dmax <= 0.0 {
            return Some(WallContact { distance: dmax, normal: self.planes[kmax].normal() });
        }
        // Outside. A face whose plane separates x from the solid and contains the foot of the
        // perpendicular from x holds the closest point.
        for (k, p) in self.planes.iter().enumerate() {
            let d = p.distance(x);
            if d <= 0.0 {
                continue;
            }
            let foot = x + p.normal() * d;
            let tol = REL_TOL * (self.scale + foot.abs().max_element());
            if self.planes.iter().enumerate().all(|(m, q)| m == k || q.distance(foot) <= tol) {
                return Some(WallContact { distance: d, normal: p.normal() });
            }
        }
        // Otherwise it lies on an edge or at a vertex (an end of an edge).
        let mut best = f64::INFINITY;
        let mut closest = x;
        for e in &self.edges {
            let t = (x - e.point).dot(e.dir).clamp(e.t0, e.t1);
            let c = e.point + e.dir * t;
            let d2 = (x - c).length_squared();
            if d2 < best {
                best = d2;
                closest = c;
            }
        }
        let d = best.sqrt();
        if !d.is_finite() || d == 0.0 {
            // Degenerate (a solid without edges is a half-space or slab, handled above).
            return Some(WallContact { distance: dmax, normal: self.planes[kmax].normal() });
        }
        (d < cutoff).then(|| WallContact { distance: d, normal: (closest - x) / d })
    }

    /// Moves the solid by `displacement`.
    pub fn translate(&mut self, displacement: DVec3) {
        for p in &mut self.planes {
            p.translate(displacement);
        }
        self.rebuild();
    }

    /// Rotates the solid by the unit quaternion `rotation` about `pivot`.
    pub fn rotate(&mut self, rotation: DQuat, pivot: DVec3) {
        for p in &mut self.planes {
            p.rotate(rotation, pivot);
        }
        self.rebuild();
    }

    /// The faces as polygons, wound counter-clockwise seen from outside the solid. Faces that
    /// are unbounded are cut to the box spanned by `[lo, hi]` and the solid's vertices, so
    /// bounded faces are always whole. A face cut by a flat box degenerates to a segment.
    pub fn surface_polygons(&self, lo: DVec3, hi: DVec3) -> Vec<Vec<DVec3>> {
        let (mut blo, mut bhi) = (lo.min(hi), lo.max(hi));
        for v in &self.vertices {
            blo = blo.min(*v);
            bhi = bhi.max(*v);
        }
        let scale = clip::box_scale(blo, bhi);
        let tol = REL_TOL * scale;
        let mut out = Vec::new();
        for (k, p) in self.planes.iter().enumerate() {
            let mut poly = clip::plane_in_box(p.normal(), p.position(), blo, bhi);
            for (m, q) in self.planes.iter().enumerate() {
                if m != k {
                    poly = clip::clip_keep(&poly, q.normal(), q.position(), tol);
                }
            }
            if let Some(poly) = clip::finish(poly, -p.normal(), scale) {
                out.push(poly);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = 1e-14;

    fn unit_cube() -> IntersectionOfWalls {
        IntersectionOfWalls::cuboid(DVec3::ZERO, DVec3::ONE).unwrap()
    }

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < EPS
    }

    #[test]
    fn cube_faces_edges_vertices_and_inside() {
        let c = unit_cube();
        assert_eq!(c.vertices().len(), 8);
        // Face.
        let k = c.contact(DVec3::new(0.5, 0.25, 1.3), 1.0).unwrap();
        assert!((k.distance - 0.3).abs() < EPS);
        assert_eq!(k.normal, DVec3::NEG_Z);
        // Edge x = 1, z = 1: offsets (0.3, 0.4) give 0.5.
        let k = c.contact(DVec3::new(1.3, 0.5, 1.4), 1.0).unwrap();
        assert!((k.distance - 0.5).abs() < EPS);
        assert!(close(k.normal, DVec3::new(-0.6, 0.0, -0.8)), "{:?}", k.normal);
        // Vertex (1, 1, 1): offsets (0.1, 0.2, 0.2) give 0.3.
        let k = c.contact(DVec3::new(1.1, 1.2, 1.2), 1.0).unwrap();
        assert!((k.distance - 0.3).abs() < EPS);
        assert!(close(k.normal, -DVec3::new(1.0, 2.0, 2.0) / 3.0));
        // Inside: the face of least penetration (x = 0, depth 0.2); the normal points into
        // the wall, so the force -normal pushes the particle out through that face.
        let k = c.contact(DVec3::new(0.2, 0.5, 0.6), 1.0).unwrap();
        assert!((k.distance + 0.2).abs() < EPS);
        assert_eq!(k.normal, DVec3::X);
        // Cutoff: the vertex contact at 0.3 is reported only for a larger cutoff.
        assert!(c.contact(DVec3::new(1.1, 1.2, 1.2), 0.29999).is_none());
        assert!(c.contact(DVec3::new(1.1, 1.2, 1.2), 0.30001).is_some());
    }

    /// The seed's recipe for the wall between A, B, C: `D = Cross(B-C, A-B)` and one
    /// `add_finite_wall(Cross(X-Y, D), X)` per side.
    fn seed_triangle(a: DVec3, b: DVec3, c: DVec3) -> IntersectionOfWalls {
        let d = (b - c).cross(a - b);
        let mut w = IntersectionOfWalls::new();
        w.add_finite_wall((a - b).cross(d), a).unwrap();
        w.add_finite_wall((b - c).cross(d), b).unwrap();
        w.add_finite_wall((c - a).cross(d), c).unwrap();
        w
    }

    #[test]
    fn seed_finite_wall_example_is_the_triangle_prism() {
        let (a, b, cc) = (DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(-1.0, 0.0, 0.0));
        // Clockwise seen from +z, as the seed asks.
        assert!((b - a).cross(cc - a).z < 0.0);
        let w = seed_triangle(a, b, cc);
        let centroid = (a + b + cc) / 3.0;
        for z in [-5.0, 0.0, 7.0] {
            let at = centroid + DVec3::Z * z;
            // Inside, 1/3 below the nearest face (the base B-C).
            assert!((w.distance(at) + 1.0 / 3.0).abs() < EPS, "{}", w.distance(at));
        }
        // Below the base B-C (y = 0): distance 0.5 to the face, normal +y into the wall.
        let k = w.contact(DVec3::new(0.2, -0.5, 3.0), 1.0).unwrap();
        assert!((k.distance - 0.5).abs() < EPS);
        assert!(close(k.normal, DVec3::Y));
        // Beyond the apex A: the closest point is on the edge through A (a line along z).
        let k = w.contact(DVec3::new(0.0, 1.5, -2.0), 1.0).unwrap();
        assert!((k.distance - 0.5).abs() < EPS);
        assert!(close(k.normal, DVec3::NEG_Y));
        // The same solid from the points in the other (counter-clockwise) order, and from the
        // prism constructor in either order.
        let queries = [centroid, DVec3::new(0.2, -0.5, 3.0), DVec3::new(0.0, 1.5, -2.0), DVec3::new(3.0, 3.0, 1.0)];
        let others = [
            seed_triangle(a, cc, b),
            IntersectionOfWalls::prism(&[a, b, cc]).unwrap(),
            IntersectionOfWalls::prism(&[cc, b, a]).unwrap(),
        ];
        for o in &others {
            for q in queries {
                assert!((o.distance(q) - w.distance(q)).abs() < EPS);
            }
        }
        // The MercuryDPM convention (normals into the wall) reads the same normals as an empty
        // solid, and says so.
        let d = (b - cc).cross(a - b);
        let mut m = IntersectionOfWalls::new();
        m.add_plane((a - b).cross(d), a).unwrap();
        m.add_plane((b - cc).cross(d), b).unwrap();
        assert!(m.add_plane((cc - a).cross(d), cc).is_err());
        assert_eq!(m.planes().len(), 2);
    }

    #[test]
    fn seed_scalar_form_and_single_plane() {
        // add_finite_wall_at(n, p): the wall is n . r <= p.
        let mut w = IntersectionOfWalls::new();
        w.add_finite_wall_at(DVec3::new(0.0, 0.0, 2.0), 2.0).unwrap();
        // The wall is z <= 1: a point at z = 1.25 is 0.25 above it, normal -z.
        let k = w.contact(DVec3::new(3.0, 4.0, 1.25), 1.0).unwrap();
        assert!((k.distance - 0.25).abs() < EPS);
        assert_eq!(k.normal, DVec3::NEG_Z);
        // One plane = that infinite wall.
        let plane = InfiniteWall::new(DVec3::new(1.0, -2.0, 0.5), 0.3).unwrap();
        let w = IntersectionOfWalls::from_planes([plane]).unwrap();
        for q in [DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0), DVec3::new(-4.0, 0.1, 0.0)] {
            let k = w.contact(q, f64::INFINITY).unwrap();
            assert_eq!(k.distance, plane.distance(q));
            assert_eq!(k.normal, plane.normal());
        }
    }

    /// MercuryDPM's HourGlass2DDemo wedge: createOpenPrism((xmin, 0, zc + 0.05),
    /// (xmin + 0.025, 0, zc), (xmin, 0, zc - 0.05)) with xmin = 0, zc = 0.3.
    #[test]
    fn hourglass_2d_wedge() {
        let pts = [DVec3::new(0.0, 0.0, 0.35), DVec3::new(0.025, 0.0, 0.30), DVec3::new(0.0, 0.0, 0.25)];
        let w = IntersectionOfWalls::open_prism(&pts).unwrap();
        assert_eq!(w.planes().len(), 2);
        assert!(w.vertices().is_empty());
        // Right of the tip at the same height: the edge through the tip (a line along y). The
        // tip's z is 0.30 to an ulp (5.6e-17), which tilts the normal by up to 1.1e-14 at this
        // distance.
        let k = w.contact(DVec3::new(0.03, 0.7, 0.30), 1.0).unwrap();
        assert!((k.distance - 0.005).abs() < EPS);
        assert!((k.normal - DVec3::NEG_X).length() < 2e-14, "{:?}", k.normal);
        // Facing the upper face: the face normal (0.05, 0, 0.025)/|.| points up-right out of
        // the wall, so into the wall it is (-2, 0, -1)/sqrt(5).
        let q = DVec3::new(0.02, 0.0, 0.35);
        let n_in = DVec3::new(-2.0, 0.0, -1.0) / 5f64.sqrt();
        let k = w.contact(q, 1.0).unwrap();
        let expected = (q - pts[0]).dot(-n_in);
        assert!((k.distance - expected).abs() < EPS && expected > 0.0);
        assert!(close(k.normal, n_in));
        // Deep in the wedge at x < 0 the nearest face is 0.1/sqrt(5) below the surface.
        let k = w.contact(DVec3::new(-0.1, 0.0, 0.30), 1.0).unwrap();
        let depth = (DVec3::new(-0.1, 0.0, 0.30) - pts[0]).dot(n_in);
        assert!((k.distance + depth).abs() < EPS, "{} {}", k.distance, depth);
        // The same wedge with the axis given: the points turn left about +y.
        let v = IntersectionOfWalls::open_prism_with_axis(&pts, DVec3::Y).unwrap();
        assert_eq!(v.planes(), w.planes());
        // About -y the chain turns right: the solid on the left would not be convex, refused.
        assert!(IntersectionOfWalls::open_prism_with_axis(&pts, DVec3::NEG_Y).is_err());
    }

    #[test]
    fn invalid_prisms_name_the_point() {
        let field = |r: Result<IntersectionOfWalls, GeometryError>| match r {
            Err(GeometryError::Invalid { field, .. }) | Err(GeometryError::NotFinite { field, .. }) => field,
            other => panic!("expected an error, got {other:?}"),
        };
        let sq = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        assert!(IntersectionOfWalls::prism(&sq).is_ok());
        assert_eq!(field(IntersectionOfWalls::prism(&sq[..2])), "points");
        let mut bent = sq;
        bent[3].z = 0.1;
        assert_eq!(field(IntersectionOfWalls::prism(&bent)), "points[3]");
        let dart = [DVec3::ZERO, DVec3::new(1.0, 0.5, 0.0), DVec3::new(0.0, 1.0, 0.0), DVec3::new(0.3, 0.5, 0.0)];
        assert_eq!(field(IntersectionOfWalls::prism(&dart)), "points[3]");
        let dup = [DVec3::ZERO, DVec3::X, DVec3::X, DVec3::Y];
        assert_eq!(field(IntersectionOfWalls::prism(&dup)), "points[2]");
        let line = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
        assert_eq!(field(IntersectionOfWalls::open_prism(&line)), "points");
        let nan = [DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 0.0), DVec3::Y];
        assert_eq!(field(IntersectionOfWalls::prism(&nan)), "points[1]");
        // Clockwise about the given axis.
        let cw: Vec<DVec3> = sq.iter().rev().copied().collect();
        assert!(IntersectionOfWalls::prism_with_axis(&cw, DVec3::Z).is_err());
        assert!(IntersectionOfWalls::prism_with_axis(&sq, DVec3::Z).is_ok());
        assert_eq!(field(IntersectionOfWalls::cuboid(DVec3::ONE, DVec3::ZERO)), "max");
        assert_eq!(field(IntersectionOfWalls::from_planes([])), "planes");
        let slab = [InfiniteWall::new(DVec3::X, 1.0).unwrap(), InfiniteWall::new(DVec3::NEG_X, 0.0).unwrap()];
        assert_eq!(field(IntersectionOfWalls::from_planes(slab)), "planes");
        // A slab (x between 0 and 1 as the wall) is fine.
        let slab = [InfiniteWall::new(DVec3::X, 0.0).unwrap(), InfiniteWall::new(DVec3::NEG_X, -1.0).unwrap()];
        let s = IntersectionOfWalls::from_planes(slab).unwrap();
        assert!((s.distance(DVec3::new(1.5, 2.0, 3.0)) - 0.5).abs() < EPS);
        assert!((s.distance(DVec3::new(0.25, 2.0, 3.0)) + 0.25).abs() < EPS);
    }

    #[test]
    fn moved_and_rotated_cube() {
        let mut c = unit_cube();
        c.translate(DVec3::new(1.0, 0.0, 0.0));
        assert!((c.distance(DVec3::new(2.5, 0.5, 0.5)) - 0.5).abs() < EPS);
        // A quarter turn about z through (1, 0, 0) maps [1,2]x[0,1] to [0,1]x[0,1].
        c.rotate(DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2), DVec3::X);
        assert!((c.distance(DVec3::new(0.5, 0.5, 1.25)) - 0.25).abs() < 1e-14);
        assert!((c.distance(DVec3::new(-0.5, 0.5, 0.5)) - 0.5).abs() < 1e-14);
        assert_eq!(c.vertices().len(), 8);
    }

    #[test]
    fn polygons_of_a_cube_and_a_wedge() {
        let c = unit_cube();
        // A domain smaller than the cube does not cut bounded faces.
        let polys = c.surface_polygons(DVec3::splat(0.2), DVec3::splat(0.4));
        assert_eq!(polys.len(), 6);
        let mut total = 0.0;
        for p in &polys {
            assert_eq!(p.len(), 4);
            let a = clip::area_vector(p);
            total += a.length();
            // Wound counter-clockwise seen from outside: the area vector points outward.
            let centre = p.iter().copied().sum::<DVec3>() / 4.0;
            assert!(a.dot(centre - DVec3::splat(0.5)) > 0.0);
        }
        assert!((total - 6.0).abs() < 1e-13);
        // The 2D hourglass wedge in the box [0, 0.1] x [0, 0.1] x [0, 0.6]: two faces, each the
        // slanted strip of length sqrt(0.025^2 + 0.05^2) across the y extent 0.1.
        let pts = [DVec3::new(0.0, 0.0, 0.35), DVec3::new(0.025, 0.0, 0.30), DVec3::new(0.0, 0.0, 0.25)];
        let w = IntersectionOfWalls::open_prism(&pts).unwrap();
        let polys = w.surface_polygons(DVec3::ZERO, DVec3::new(0.1, 0.1, 0.6));
        assert_eq!(polys.len(), 2);
        for p in &polys {
            let area = clip::area_vector(p).length();
            assert!((area - 0.1 * (0.025f64.powi(2) + 0.05f64.powi(2)).sqrt()).abs() < 1e-15, "{area}");
        }
    }
}
