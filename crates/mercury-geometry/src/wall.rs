//! Walls: shapes, their contact query, and their (prescribed) motion.

use glam::{DQuat, DVec3};

use crate::axisymmetric::AxisymmetricIntersectionOfWalls;
use crate::error::{GeometryError, check_finite, check_finite3};
use crate::mesh::{MeshScratch, TriangleMesh};
use crate::motion::WallMotion;
use crate::plane::InfiniteWall;
use crate::polyhedron::IntersectionOfWalls;

/// The answer of a contact query between a sphere and a wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallContact {
    /// Signed distance from the sphere centre to the wall surface: positive outside the wall,
    /// negative when the centre is inside it. The overlap is `radius - distance`.
    pub distance: f64,
    /// Unit normal pointing from the particle into the wall (the force on the particle from a
    /// repulsive contact is along `-normal`).
    pub normal: DVec3,
}

/// The geometric shape of a wall. Every shape answers the same questions (contact query,
/// translation, rotation, surface polygons); a new shape (a triangle mesh, say) is a new
/// variant with an arm in each of these methods.
#[derive(Debug, Clone, PartialEq)]
pub enum WallShape {
    /// An infinite plane.
    Infinite(InfiniteWall),
    /// A convex polyhedron, possibly unbounded (intersection of half-spaces, prisms).
    Intersection(IntersectionOfWalls),
    /// A convex profile revolved about an axis (cylinders, cones, funnels, necks).
    Axisymmetric(AxisymmetricIntersectionOfWalls),
    /// A triangle mesh (STL / OBJ geometry): one wall whose triangles are one group, so a
    /// particle gets one contact per distinct closest point, not one per triangle.
    Mesh(TriangleMesh),
}

impl From<TriangleMesh> for WallShape {
    fn from(w: TriangleMesh) -> Self {
        Self::Mesh(w)
    }
}

impl From<InfiniteWall> for WallShape {
    fn from(w: InfiniteWall) -> Self {
        Self::Infinite(w)
    }
}

impl From<IntersectionOfWalls> for WallShape {
    fn from(w: IntersectionOfWalls) -> Self {
        Self::Intersection(w)
    }
}

impl From<AxisymmetricIntersectionOfWalls> for WallShape {
    fn from(w: AxisymmetricIntersectionOfWalls) -> Self {
        Self::Axisymmetric(w)
    }
}

impl WallShape {
    /// MercuryDPM's class name of the shape (`InfiniteWall`, `IntersectionOfWalls`,
    /// `AxisymmetricIntersectionOfWalls`), also the keyword of its restart line.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Infinite(_) => "InfiniteWall",
            Self::Intersection(_) => "IntersectionOfWalls",
            Self::Axisymmetric(_) => "AxisymmetricIntersectionOfWalls",
            Self::Mesh(_) => "TriangleMeshWall",
        }
    }

    /// The shape in words and values, for people (`mercury check`, `mercury info`): `plane
    /// n . r = 2 with n = (0, 0, -1) pointing into the wall`, `convex polyhedron of 6 planes,
    /// corners (0, 0, 0) .. (1, 1, 1)`, `revolved about (0, 0, 1) through (0.05, 0.05, 0):
    /// profile (r, z) (0.05, 0.35) -> (0.025, 0.3) -> (0.05, 0.25)`.
    pub fn describe(&self) -> String {
        use mercury_fmt::{count, num, vector};
        let v = |x: DVec3| vector(&[x.x, x.y, x.z]);
        match self {
            Self::Infinite(w) => {
                format!("plane n . r = {} with n = {} pointing into the wall", num(w.position()), v(w.normal()))
            }
            Self::Intersection(w) => {
                let mut s = format!("convex polyhedron of {}", count(w.planes().len(), "plane"));
                let pts = w.vertices();
                if let Some(first) = pts.first() {
                    let (lo, hi) = pts.iter().fold((*first, *first), |(a, b), p| (a.min(*p), b.max(*p)));
                    s.push_str(&format!(", corners within {} .. {}", v(lo), v(hi)));
                } else {
                    s.push_str(" (unbounded)");
                }
                if w.planes().len() <= 6 {
                    let planes: Vec<String> =
                        w.planes().iter().map(|p| format!("{} . r >= {}", v(p.normal()), num(p.position()))).collect();
                    s.push_str(&format!(": the wall where {}", planes.join(" and ")));
                }
                s
            }
            Self::Axisymmetric(w) => {
                let pts = w.profile().vertices();
                let corners = if pts.is_empty() {
                    String::new()
                } else {
                    let list: Vec<String> = pts.iter().map(|q| vector(&[q.x, q.y])).collect();
                    format!("; profile corners (r, z) {}", list.join(", "))
                };
                let profile = {
                    let hp: Vec<String> = w
                        .profile()
                        .half_planes()
                        .iter()
                        .map(|h| {
                            let n = h.normal();
                            let term = |c: f64, x: &str| match c {
                                0.0 => String::new(),
                                1.0 => x.to_string(),
                                -1.0 => format!("-{x}"),
                                c => format!("{} {x}", num(c)),
                            };
                            let (a, b) = (term(n.x, "r"), term(n.y, "z"));
                            let lhs = match (a.is_empty(), b.is_empty()) {
                                (false, false) if b.starts_with('-') => format!("{a} - {}", &b[1..]),
                                (false, false) => format!("{a} + {b}"),
                                (false, true) => a,
                                _ => b,
                            };
                            // `-z >= 0.2` reads as `z <= -0.2`.
                            match lhs.strip_prefix('-').filter(|x| *x == "r" || *x == "z") {
                                Some(x) => format!("{x} <= {}", num(-h.position())),
                                None => format!("{lhs} >= {}", num(h.position())),
                            }
                        })
                        .collect();
                    format!("the wall where {}", hp.join(" and "))
                };
                format!("revolved about {} through {}: {profile}{corners}", v(w.axis()), v(w.origin()))
            }
            Self::Mesh(m) => {
                let (lo, hi) = m.bounds();
                format!(
                    "triangle mesh of {} ({}), corners within {} .. {}",
                    count(m.triangles().len(), "triangle"),
                    if m.two_sided() { "two-sided" } else { "one-sided: particles on the side of the facet normals" },
                    v(lo),
                    v(hi)
                )
            }
        }
    }

    /// Checks that the shape has a surface (an intersection of walls needs at least one plane).
    pub fn validate(&self) -> Result<(), GeometryError> {
        match self {
            Self::Infinite(_) | Self::Axisymmetric(_) | Self::Mesh(_) => Ok(()),
            Self::Intersection(w) => {
                if w.planes().is_empty() {
                    Err(GeometryError::invalid("planes", "an intersection of walls needs at least one plane"))
                } else {
                    Ok(())
                }
            }
        }
    }

    /// Signed distance and normal at `point`, or `None` when the distance is at least
    /// `cutoff`.
    #[inline]
    pub fn contact(&self, point: DVec3, cutoff: f64) -> Option<WallContact> {
        match self {
            Self::Infinite(w) => w.contact(point, cutoff),
            Self::Intersection(w) => w.contact(point, cutoff),
            Self::Axisymmetric(w) => w.contact(point, cutoff),
            Self::Mesh(w) => w.contact(point, cutoff),
        }
    }

    /// Signed distance from `point` to the surface (positive outside the wall).
    pub fn distance(&self, point: DVec3) -> f64 {
        self.contact(point, f64::INFINITY).map_or(f64::INFINITY, |c| c.distance)
    }

    /// Moves the shape by `displacement`.
    pub fn translate(&mut self, displacement: DVec3) {
        match self {
            Self::Infinite(w) => w.translate(displacement),
            Self::Intersection(w) => w.translate(displacement),
            Self::Axisymmetric(w) => w.translate(displacement),
            Self::Mesh(w) => w.translate(displacement),
        }
    }

    /// Rotates the shape by the unit quaternion `rotation` about `pivot`.
    pub fn rotate(&mut self, rotation: DQuat, pivot: DVec3) {
        match self {
            Self::Infinite(w) => w.rotate(rotation, pivot),
            Self::Intersection(w) => w.rotate(rotation, pivot),
            Self::Axisymmetric(w) => w.rotate(rotation, pivot),
            Self::Mesh(w) => w.rotate(rotation, pivot),
        }
    }

    /// Polygons for visualisation; see [`Wall::surface_polygons`].
    pub fn surface_polygons(&self, domain_min: DVec3, domain_max: DVec3) -> Vec<Vec<DVec3>> {
        match self {
            Self::Infinite(w) => w.surface_polygons(domain_min, domain_max),
            Self::Intersection(w) => w.surface_polygons(domain_min, domain_max),
            Self::Axisymmetric(w) => w.surface_polygons(domain_min, domain_max),
            Self::Mesh(w) => w.surface_polygons(),
        }
    }
}

/// A wall: a shape, the species index of its material, and its motion. Walls have infinite
/// mass; their motion is prescribed, never integrated.
///
/// # Motion
///
/// A wall has a clock, [`time`](Self::time) (0 unless set with [`with_time`](Self::with_time)):
/// its geometry is the geometry at that time. [`advance`](Self::advance)`(dt)` and
/// [`set_time`](Self::set_time)`(t)` move the clock and the wall:
///
/// - translation by its [`WallMotion`]: [`Free`](WallMotion::Free) (the default) moves with
///   [`velocity`](Self::velocity), which a hook may change between steps; the prescribed forms
///   ([`Linear`](WallMotion::Linear), [`Oscillation`](WallMotion::Oscillation)) move by the
///   change of their displacement function and set `velocity` to its derivative;
/// - rotation with a constant [`angular_velocity`](Self::angular_velocity) about a
///   [`pivot`](Self::pivot) that moves with the wall (a drum spinning about its own axis keeps
///   its geometry and only drags particles along);
/// - an activity window ([`with_active_window`](Self::with_active_window)): outside
///   `active_from <= time < active_until` the wall has no contacts and no polygons (the
///   hourglass's bottom that opens at a given time).
///
/// The engine advances each wall once per step to the time at which it computes forces; the
/// relative velocity of a contact is the particle's minus [`velocity_at`](Self::velocity_at)
/// the contact point. Any other motion stays possible from the solve loop's hooks, which may
/// change the shape, the velocity or the motion between steps. A wall added during a run
/// should be given the simulation's time with [`with_time`](Self::with_time), so that
/// prescribed motions and windows read the same clock.
///
/// # Equality
///
/// Two walls are equal when their shape, species, velocities, pivot, motion, window and
/// activity (whether they exist now) are equal; their clocks are not compared, so a wall at
/// rest compares equal from step to step (output sinks use this to notice that walls changed).
#[derive(Debug, Clone)]
pub struct Wall {
    /// The shape.
    pub shape: WallShape,
    /// Index of the wall's species (its material) in the simulation's species table.
    pub species: usize,
    /// Current translational velocity (of the pivot): prescribed by a [`WallMotion`] other than
    /// `Free`, otherwise the velocity the wall moves with. Enters the relative velocity of
    /// contacts.
    pub velocity: DVec3,
    angular_velocity: DVec3,
    pivot: DVec3,
    motion: WallMotion,
    active_from: Option<f64>,
    active_until: Option<f64>,
    time: f64,
}

impl PartialEq for Wall {
    fn eq(&self, other: &Self) -> bool {
        self.shape == other.shape
            && self.species == other.species
            && self.velocity == other.velocity
            && self.angular_velocity == other.angular_velocity
            && self.pivot == other.pivot
            && self.motion == other.motion
            && self.active_from == other.active_from
            && self.active_until == other.active_until
            && self.is_active() == other.is_active()
    }
}

impl Wall {
    /// A wall of species 0 at rest, with clock 0, always active. Errors: an intersection of
    /// walls without planes (`planes`).
    pub fn new(shape: impl Into<WallShape>) -> Result<Self, GeometryError> {
        let shape = shape.into();
        shape.validate()?;
        Ok(Self {
            shape,
            species: 0,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            pivot: DVec3::ZERO,
            motion: WallMotion::Free,
            active_from: None,
            active_until: None,
            time: 0.0,
        })
    }

    /// An infinite wall `n . r = p` of species 0 at rest.
    pub fn infinite(normal: DVec3, position: f64) -> Result<Self, GeometryError> {
        Self::new(InfiniteWall::new(normal, position)?)
    }

    /// Sets the wall's species index (builder style).
    pub fn with_species(mut self, species: usize) -> Self {
        self.species = species;
        self
    }

    /// Sets the wall's velocity (builder style): the velocity of a `Free` wall. Errors name
    /// `velocity`.
    pub fn with_velocity(mut self, velocity: DVec3) -> Result<Self, GeometryError> {
        self.velocity = check_finite3("velocity", velocity)?;
        Ok(self)
    }

    /// Sets the wall's translation (builder style); see [`set_motion`](Self::set_motion).
    pub fn with_motion(mut self, motion: WallMotion) -> Result<Self, GeometryError> {
        self.set_motion(motion)?;
        Ok(self)
    }

    /// Sets a constant angular velocity about `pivot` (builder style). Errors name
    /// `angular_velocity` or `pivot`.
    pub fn with_angular_velocity(mut self, angular_velocity: DVec3, pivot: DVec3) -> Result<Self, GeometryError> {
        self.pivot = check_finite3("pivot", pivot)?;
        self.set_angular_velocity(angular_velocity)?;
        Ok(self)
    }

    /// Makes the wall exist only while `active_from <= time < active_until` (either bound may
    /// be absent). Errors name `active_from` / `active_until` (not finite, or not increasing).
    ///
    /// The seed's hourglass bottom that is moved away at t = 0.9 is a bottom wall with
    /// `with_active_window(None, Some(0.9))` plus a floor below it.
    pub fn with_active_window(mut self, from: Option<f64>, until: Option<f64>) -> Result<Self, GeometryError> {
        if let Some(f) = from {
            check_finite("active_from", f)?;
        }
        if let Some(u) = until {
            check_finite("active_until", u)?;
            if from.is_some_and(|f| u <= f) {
                return Err(GeometryError::invalid("active_until", format!("must exceed active_from, got {u}")));
            }
        }
        self.active_from = from;
        self.active_until = until;
        Ok(self)
    }

    /// Sets the wall's clock without moving it: its geometry as it stands is its geometry at
    /// time `t` (builder style). Errors name `time`.
    pub fn with_time(mut self, t: f64) -> Result<Self, GeometryError> {
        self.time = check_finite("time", t)?;
        if let Some(v) = self.motion.velocity(t) {
            self.velocity = v;
        }
        Ok(self)
    }

    /// Replaces the wall's translation. A prescribed motion sets [`velocity`](Self::velocity) to
    /// its derivative at the current time; switching to `Free` keeps the current velocity.
    pub fn set_motion(&mut self, motion: WallMotion) -> Result<(), GeometryError> {
        motion.validate()?;
        self.motion = motion;
        if let Some(v) = motion.velocity(self.time) {
            self.velocity = v;
        }
        Ok(())
    }

    /// Sets the angular velocity (about the current pivot).
    pub fn set_angular_velocity(&mut self, angular_velocity: DVec3) -> Result<(), GeometryError> {
        self.angular_velocity = check_finite3("angular_velocity", angular_velocity)?;
        Ok(())
    }

    /// Replaces the wall by the infinite wall `n . r = p`, keeping species and motion (the
    /// seed's `set(normal, position)`, used e.g. to move a wall at a given time).
    pub fn set_infinite(&mut self, normal: DVec3, position: f64) -> Result<(), GeometryError> {
        self.shape = WallShape::Infinite(InfiniteWall::new(normal, position)?);
        Ok(())
    }

    /// The translation.
    pub fn motion(&self) -> &WallMotion {
        &self.motion
    }

    /// The angular velocity.
    pub fn angular_velocity(&self) -> DVec3 {
        self.angular_velocity
    }

    /// The point the wall rotates about (it moves with the wall).
    pub fn pivot(&self) -> DVec3 {
        self.pivot
    }

    /// Start of the activity window, if any.
    pub fn active_from(&self) -> Option<f64> {
        self.active_from
    }

    /// End of the activity window, if any.
    pub fn active_until(&self) -> Option<f64> {
        self.active_until
    }

    /// The wall's clock: the time its geometry and velocity belong to.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// For a 2D scene (motion in the x-y plane): the first feature of this wall that would
    /// push or carry a particle out of the plane, as (field, value): a normal with a z
    /// component (an infinite wall's, a polyhedron face's, or an axisymmetric wall's whose
    /// axis is not z or whose profile has a half-plane with an axial normal component), a
    /// velocity or prescribed motion with a z component, or a spin about x or y. `None` when
    /// the wall stays in the plane.
    pub fn out_of_plane(&self) -> Option<(String, f64)> {
        let shape = match &self.shape {
            WallShape::Infinite(w) => (w.normal().z != 0.0).then(|| ("normal z".to_string(), w.normal().z)),
            WallShape::Intersection(w) => w
                .planes()
                .iter()
                .enumerate()
                .find(|(_, p)| p.normal().z != 0.0)
                .map(|(i, p)| (format!("face {i} normal z"), p.normal().z)),
            WallShape::Axisymmetric(w) => {
                let a = w.axis();
                if a.x != 0.0 || a.y != 0.0 {
                    Some(("axis z (an axis along z)".to_string(), a.z))
                } else {
                    w.profile()
                        .half_planes()
                        .iter()
                        .enumerate()
                        .find(|(_, h)| h.normal().y != 0.0)
                        .map(|(i, h)| (format!("profile half-plane {i} axial normal component"), h.normal().y))
                }
            }
            WallShape::Mesh(m) => (0..m.triangles().len())
                .map(|t| (t, m.world_normal(t).z))
                .find(|&(_, z)| z != 0.0)
                .map(|(t, z)| (format!("triangle {t} normal z"), z)),
        };
        let moving = match self.motion {
            WallMotion::Linear { velocity, .. } if velocity.z != 0.0 => Some(("motion velocity z", velocity.z)),
            WallMotion::Oscillation { amplitude, .. } if amplitude.z != 0.0 => {
                Some(("motion amplitude z", amplitude.z))
            }
            _ if self.velocity.z != 0.0 => Some(("velocity z", self.velocity.z)),
            _ if self.angular_velocity.x != 0.0 => Some(("angular velocity x", self.angular_velocity.x)),
            _ if self.angular_velocity.y != 0.0 => Some(("angular velocity y", self.angular_velocity.y)),
            _ => None,
        };
        shape.or_else(|| moving.map(|(f, v)| (f.to_string(), v)))
    }

    /// Whether the wall exists at its current time (inside its activity window).
    #[inline]
    pub fn is_active(&self) -> bool {
        self.active_from.is_none_or(|f| self.time >= f) && self.active_until.is_none_or(|u| self.time < u)
    }

    /// Contact query: `Some` when the sphere (`centre`, `radius`) overlaps the wall.
    #[inline]
    pub fn contact(&self, centre: DVec3, radius: f64) -> Option<WallContact> {
        self.contact_within(centre, radius, 0.0)
    }

    /// Contact query with a margin: `Some` when the wall is active and the signed distance of
    /// the centre from its surface is below `radius + margin` (the overlap
    /// `radius - distance` may then be negative, down to `-margin`).
    #[inline]
    pub fn contact_within(&self, centre: DVec3, radius: f64, margin: f64) -> Option<WallContact> {
        if !self.is_active() {
            return None;
        }
        self.shape.contact(centre, radius + margin)
    }

    /// The mesh, when the wall is a triangle mesh.
    #[inline]
    pub fn mesh(&self) -> Option<&TriangleMesh> {
        match &self.shape {
            WallShape::Mesh(m) => Some(m),
            _ => None,
        }
    }

    /// Every contact of the sphere with a triangle-mesh wall (see [`TriangleMesh::contacts`]),
    /// into `scratch.contacts`: empty when the wall is inactive or not a mesh.
    pub fn mesh_contacts_within(&self, centre: DVec3, radius: f64, margin: f64, scratch: &mut MeshScratch) {
        match &self.shape {
            WallShape::Mesh(m) if self.is_active() => m.contacts(centre, radius + margin, scratch),
            _ => scratch.contacts.clear(),
        }
    }

    /// The geometry of a stored contact, recomputed for the sphere as it stands: for a mesh,
    /// of the contacts within `2 radius` the one whose normal is closest to `normal` (the
    /// contact's normal when it was made); for any other wall its one contact, at any
    /// distance. `None` when there is none (a wall moved away by a hook).
    pub fn contact_matching(&self, centre: DVec3, radius: f64, normal: DVec3) -> Option<WallContact> {
        match &self.shape {
            WallShape::Mesh(m) => m.with_contacts(centre, 2.0 * radius, |c| {
                c.iter().copied().max_by(|a, b| a.normal.dot(normal).total_cmp(&b.normal.dot(normal)))
            }),
            shape => shape.contact(centre, f64::INFINITY),
        }
    }

    /// Velocity of the wall's material at `point`: `velocity + angular_velocity x (point -
    /// pivot)`. The relative velocity of a contact at `point` is the particle's minus this.
    #[inline]
    pub fn velocity_at(&self, point: DVec3) -> DVec3 {
        self.velocity + self.angular_velocity.cross(point - self.pivot)
    }

    /// The largest speed of the wall's material within `radius` of the pivot (the translation
    /// speed plus `|angular_velocity| radius`), for bounds on how far a contact moves in a step.
    pub fn max_speed_within(&self, radius: f64) -> f64 {
        self.velocity.length() + self.angular_velocity.length() * radius
    }

    /// Advances the wall's clock by `dt` and moves it accordingly. A `Free` wall moves by
    /// `velocity * dt` exactly.
    #[inline]
    pub fn advance(&mut self, dt: f64) {
        if self.velocity == DVec3::ZERO && self.angular_velocity == DVec3::ZERO && self.motion == WallMotion::Free {
            // A wall at rest (most walls, every step; inlined): only its clock moves, as in
            // `move_to`, which would compute a zero shift and no turn.
            self.time += dt;
            return;
        }
        self.move_to(self.time + dt, dt);
    }

    /// Moves the wall to time `t` (forwards or backwards). Equivalent to
    /// [`advance`](Self::advance)`(t - time())` up to rounding.
    pub fn set_time(&mut self, t: f64) {
        let dt = t - self.time;
        self.move_to(t, dt);
    }

    fn move_to(&mut self, t: f64, dt: f64) {
        let t0 = self.time;
        let shift = match (self.motion.displacement(t0), self.motion.displacement(t)) {
            (Some(d0), Some(d1)) => {
                self.velocity = self.motion.velocity(t).unwrap_or(self.velocity);
                d1 - d0
            }
            _ => self.velocity * dt,
        };
        if shift != DVec3::ZERO {
            self.shape.translate(shift);
            self.pivot += shift;
        }
        if self.angular_velocity != DVec3::ZERO && dt != 0.0 {
            self.shape.rotate(DQuat::from_scaled_axis(self.angular_velocity * dt), self.pivot);
        }
        self.time = t;
    }

    /// Polygons standing for the wall inside the domain `[domain_min, domain_max]`, for
    /// visualisation (each a list of vertices in order; a flat domain can reduce one to a
    /// segment of two points; an inactive wall has none):
    ///
    /// - an infinite wall: the plane cut to the domain box;
    /// - an intersection of walls: its faces, wound counter-clockwise seen from outside the
    ///   solid; unbounded faces are cut to the domain box (grown to contain the solid's
    ///   vertices, so bounded faces are whole);
    /// - an axisymmetric wall: planar quads (triangles at the axis), `RING_FACETS` around the
    ///   axis per profile segment, unbounded segments cut to the domain's heights and radius.
    pub fn surface_polygons(&self, domain_min: DVec3, domain_max: DVec3) -> Vec<Vec<DVec3>> {
        if !self.is_active() {
            return Vec::new();
        }
        self.shape.surface_polygons(domain_min, domain_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_revolved_disc_reads_as_bounds() {
        use crate::{AxisymmetricIntersectionOfWalls, HalfPlane, Profile};
        use glam::DVec2;
        // The hopper's gate: r <= 3.5, -0.4 <= z <= -0.2.
        let gate = Profile::from_half_planes([
            HalfPlane::through_point(DVec2::NEG_X, DVec2::new(3.5, 0.0)).unwrap(),
            HalfPlane::through_point(DVec2::NEG_Y, DVec2::new(0.0, -0.2)).unwrap(),
            HalfPlane::through_point(DVec2::Y, DVec2::new(0.0, -0.4)).unwrap(),
        ])
        .unwrap();
        let w = WallShape::Axisymmetric(AxisymmetricIntersectionOfWalls::new(DVec3::ZERO, DVec3::Z, gate).unwrap());
        let d = w.describe();
        assert!(d.contains("the wall where r <= 3.5 and z <= -0.2 and z >= -0.4"), "{d}");
    }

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
        assert!(right.contact_within(p, 0.0005, 0.01).is_some());
    }

    #[test]
    fn moving_wall_translates_along_its_normal() {
        let mut w = Wall::infinite(DVec3::NEG_Z, 0.0).unwrap().with_velocity(DVec3::new(1.0, 0.0, -2.0)).unwrap();
        w.advance(0.5);
        let WallShape::Infinite(iw) = &w.shape else { panic!() };
        // The plane -z = p moved to z = -1, so p = 1.
        assert_eq!(iw.position(), 1.0);
        assert_eq!(w.time(), 0.5);
        assert_eq!(w.velocity_at(DVec3::new(7.0, 8.0, 9.0)), DVec3::new(1.0, 0.0, -2.0));
    }

    #[test]
    fn activity_window() {
        let mut floor = Wall::infinite(DVec3::NEG_Z, -0.3).unwrap().with_active_window(None, Some(0.9)).unwrap();
        let p = DVec3::new(0.0, 0.0, 0.305);
        assert!(floor.contact(p, 0.01).is_some());
        assert!(!floor.surface_polygons(DVec3::ZERO, DVec3::ONE).is_empty());
        floor.set_time(0.9);
        assert!(!floor.is_active());
        assert!(floor.contact(p, 0.01).is_none());
        assert!(floor.surface_polygons(DVec3::ZERO, DVec3::ONE).is_empty());
        let late = Wall::infinite(DVec3::Z, 1.0).unwrap().with_active_window(Some(1.0), None).unwrap();
        assert!(!late.is_active());
        assert!(matches!(
            Wall::infinite(DVec3::Z, 1.0).unwrap().with_active_window(Some(1.0), Some(1.0)),
            Err(GeometryError::Invalid { field, .. }) if field == "active_until"
        ));
    }

    #[test]
    fn spinning_drum_keeps_its_shape_and_drags() {
        let drum = AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::ZERO, DVec3::Z, 1.0).unwrap();
        let mut w = Wall::new(drum).unwrap().with_angular_velocity(DVec3::Z * 2.0, DVec3::ZERO).unwrap();
        let before = w.shape.distance(DVec3::new(0.3, 0.4, 0.5));
        for _ in 0..100 {
            w.advance(0.01);
        }
        assert!((w.shape.distance(DVec3::new(0.3, 0.4, 0.5)) - before).abs() < 1e-14);
        // Surface speed 2 m/s at radius 1, tangential.
        assert!((w.velocity_at(DVec3::X) - DVec3::Y * 2.0).length() < 1e-15);
        assert_eq!(w.max_speed_within(1.0), 2.0);
    }

    #[test]
    fn rotating_paddle() {
        // A box [1, 2] x [-0.1, 0.1] x [0, 1] spun about z through the origin by a quarter
        // turn ends up as [-0.1, 0.1] x [1, 2] x [0, 1].
        let paddle = IntersectionOfWalls::cuboid(DVec3::new(1.0, -0.1, 0.0), DVec3::new(2.0, 0.1, 1.0)).unwrap();
        let w_z = std::f64::consts::FRAC_PI_2;
        let mut w = Wall::new(paddle).unwrap().with_angular_velocity(DVec3::Z * w_z, DVec3::ZERO).unwrap();
        for _ in 0..1000 {
            w.advance(1e-3);
        }
        assert!((w.time() - 1.0).abs() < 1e-12);
        assert!((w.shape.distance(DVec3::new(0.0, 2.5, 0.5)) - 0.5).abs() < 1e-12);
        assert!((w.shape.distance(DVec3::new(0.3, 1.5, 0.5)) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn equality_ignores_the_clock_but_not_the_window() {
        let mut a = Wall::infinite(DVec3::NEG_Z, 0.0).unwrap().with_active_window(None, Some(1.0)).unwrap();
        let b = a.clone();
        a.advance(0.5);
        assert_eq!(a, b);
        a.advance(0.5);
        assert_ne!(a, b, "switched off at t = 1");
        let mut m = b.clone().with_velocity(DVec3::Z).unwrap();
        m.advance(0.25);
        assert_ne!(m, b.clone().with_velocity(DVec3::Z).unwrap(), "moved");
    }

    #[test]
    fn empty_intersection_is_refused() {
        assert!(
            matches!(Wall::new(IntersectionOfWalls::new()), Err(GeometryError::Invalid { field, .. }) if field == "planes")
        );
    }
}
