//! Restart lines for walls, in two layouts.
//!
//! **MercuryDPM 1.0's layout** (the restart body, `BaseWall::write`, read by MercuryDPM):
//!
//! ```text
//! InfiniteWall id 0 indSpecies 0 position px py pz orientation q0 q1 q2 q3 velocity vx vy vz
//!     angularVelocity wx wy wz force fx fy fz torque 0 0 0
//! IntersectionOfWalls id 1 indSpecies 0 position 0 0 0 orientation 1 0 0 0 velocity .. angularVelocity ..
//!     force .. torque .. numIntersectionOfWalls k (position px py pz orientation q0 q1 q2 q3){k}
//! AxisymmetricIntersectionOfWalls id 2 indSpecies 0 position (origin) orientation (axis) velocity ..
//!     angularVelocity .. force .. torque .. numIntersectionOfWalls k (position r 0 z orientation q){k}
//! ```
//!
//! A plane is a point on it (`position`) and its normal into the wall as the quaternion that
//! turns the x axis onto it (`Quaternion::setOrientationViaNormal`, see [`normal_quaternion`]).
//! An axisymmetric wall's `position` is a point on its axis and its `orientation` the axis;
//! its planes live in the (r, -, z) frame of the profile. Mercury writes an intersection's own
//! pose as the identity, so its planes are absolute.
//!
//! **Mercury's exact layout** (the `[walls]` section of the restart's trailing block, which
//! MercuryDPM never reads):
//!
//! ```text
//! InfiniteWall id 0 indSpecies 0 normal nx ny nz position p velocity vx vy vz force fx fy fz [tail]
//! IntersectionOfWalls id 1 indSpecies 0 numIntersectionOfWalls k (normal nx ny nz position p){k} velocity .. force .. [tail]
//! AxisymmetricIntersectionOfWalls id 2 indSpecies 0 origin ox oy oz axis ax ay az numIntersectionOfWalls k (normal nr nz position p){k} velocity .. force .. [tail]
//! ```
//!
//! Planes are written as `n . r = p` with `n` into the wall (the convention of
//! `InfiniteWall` and of MercuryDPM's `IntersectionOfWalls::addObject`); an axisymmetric wall's
//! profile normals have two components (r, z). The optional tail, each part only when it
//! differs from the default, in this order:
//!
//! ```text
//! angularVelocity wx wy wz pivot px py pz
//! motion linear velocity vx vy vz start t0 [end t1]
//! motion oscillation amplitude ax ay az angularFrequency w phase ph
//! activeFrom t
//! activeUntil t
//! time t          (the wall's clock, when it differs from the restart's time)
//! ```
//!
//! Numbers use [`fmt_exact`](crate::fmt_exact), and the derived geometry (edges, segments) is
//! rebuilt from the planes deterministically, so a restarted run continues bit for bit.

use std::fmt::Write as _;

use glam::{DQuat, DVec2, DVec3};
use mercury_core::geometry::{
    AxisymmetricIntersectionOfWalls, HalfPlane, InfiniteWall, IntersectionOfWalls, Profile, Wall, WallMotion, WallShape,
};

use crate::IoError;
use crate::num::fmt_exact as x;
use crate::parse::Tokens;

fn v3(v: DVec3) -> String {
    format!("{} {} {}", x(v.x), x(v.y), x(v.z))
}

fn v2(v: DVec2) -> String {
    format!("{} {}", x(v.x), x(v.y))
}

/// MercuryDPM's orientation of a plane with unit normal `n`: the rotation that turns the x
/// axis onto `n` (`Quaternion::setOrientationViaNormal`), `[q0, q1, q2, q3]` with the scalar
/// part first: `(1 + nx, 0, -nz, ny)` normalised, and `(0, 0, 1, 0)` for `n = -x`.
pub(crate) fn normal_quaternion(n: DVec3) -> [f64; 4] {
    if n.x <= -1.0 + 1e-14 {
        return [0.0, 0.0, 1.0, 0.0];
    }
    let q = [1.0 + n.x, 0.0, -n.z, n.y];
    let len = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    q.map(|c| c / len)
}

/// The normal a MercuryDPM orientation encodes (`Quaternion::getAxis`): the image of the x
/// axis, `(q0^2 + q1^2 - q2^2 - q3^2, 2 (q1 q2 + q0 q3), 2 (q1 q3 - q0 q2))`.
pub(crate) fn quaternion_normal(q: [f64; 4]) -> DVec3 {
    let [q0, q1, q2, q3] = q;
    DVec3::new(q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3, 2.0 * (q1 * q2 + q0 * q3), 2.0 * (q1 * q3 - q0 * q2))
}

fn q4(q: [f64; 4]) -> String {
    format!("{} {} {} {}", x(q[0]), x(q[1]), x(q[2]), x(q[3]))
}

/// A plane in MercuryDPM's layout: a point on it and the orientation of its normal.
fn plane_text(out: &mut String, point: DVec3, normal: DVec3) {
    let _ = write!(out, " position {} orientation {}", v3(point), q4(normal_quaternion(normal)));
}

/// Appends the MercuryDPM-layout line of wall `id` with the total force on it (the restart
/// body). MercuryDPM keeps no wall torque in mercury's sense: `torque` is written as zero.
///
/// A triangle mesh has no class in MercuryDPM 1.0's restart grammar (an unknown class would be
/// read as a default `InfiniteWall`, a plane pushing particles where there is none): it is
/// written as an `IntersectionOfWalls` without planes, which touches nothing, so the wall ids
/// of the body stay mercury's; the triangles are in the `[walls]` section.
pub(crate) fn write_wall_mdpm(out: &mut String, id: usize, wall: &Wall, force: DVec3) {
    let name = match &wall.shape {
        WallShape::Mesh(_) => "IntersectionOfWalls",
        shape => shape.name(),
    };
    let _ = write!(out, "{name} id {id} indSpecies {}", wall.species);
    let (position, orientation) = match &wall.shape {
        WallShape::Mesh(_) => (DVec3::ZERO, [1.0, 0.0, 0.0, 0.0]),
        WallShape::Infinite(w) => (w.normal() * w.position(), normal_quaternion(w.normal())),
        WallShape::Intersection(_) => (DVec3::ZERO, [1.0, 0.0, 0.0, 0.0]),
        WallShape::Axisymmetric(w) => (w.origin(), normal_quaternion(w.axis())),
    };
    let _ = write!(
        out,
        " position {} orientation {} velocity {} angularVelocity {} force {} torque 0 0 0",
        v3(position),
        q4(orientation),
        v3(wall.velocity),
        v3(wall.angular_velocity()),
        v3(force)
    );
    match &wall.shape {
        WallShape::Infinite(_) => {}
        WallShape::Intersection(w) => {
            let _ = write!(out, " numIntersectionOfWalls {}", w.planes().len());
            for p in w.planes() {
                plane_text(out, p.normal() * p.position(), p.normal());
            }
        }
        WallShape::Axisymmetric(w) => {
            let lines = w.profile().half_planes();
            let _ = write!(out, " numIntersectionOfWalls {}", lines.len());
            for h in lines {
                let (n, p) = (h.normal(), h.position());
                plane_text(out, DVec3::new(n.x * p, 0.0, n.y * p), DVec3::new(n.x, 0.0, n.y));
            }
        }
        WallShape::Mesh(_) => out.push_str(" numIntersectionOfWalls 0"),
    }
    out.push('\n');
}

fn kv_quat4(t: &mut Tokens, key: &str) -> Result<[f64; 4], IoError> {
    t.key(key)?;
    Ok([t.f64(key)?, t.f64(key)?, t.f64(key)?, t.f64(key)?])
}

/// A unit normal from a MercuryDPM orientation; errors name `field`.
fn normal_of(t: &Tokens, field: &str, q: [f64; 4]) -> Result<DVec3, IoError> {
    let n = quaternion_normal(q);
    let len = n.length();
    if !(len.is_finite() && len > 1e-6) {
        return Err(t.err(field, format!("orientation {} {} {} {} encodes no direction", q[0], q[1], q[2], q[3])));
    }
    Ok(n / len)
}

/// Parses a wall line in MercuryDPM's layout (the tokens of the whole line), the wall at index
/// `id`; returns the wall and the force stored with it. Follows `BaseInteractable::read` and
/// the walls' own `read` (optional `groupID`, `positionAbsolute`, `vtkVisibility`, an
/// `InfiniteWall`'s optional `normal`, intersections' older `normal n position p` groups).
/// Angular velocity turns the wall about its `position`, as in MercuryDPM.
pub(crate) fn parse_wall_mdpm(t: &mut Tokens, id: usize) -> Result<(Wall, DVec3), IoError> {
    let kind = t.word("wall type")?;
    if !matches!(kind, "InfiniteWall" | "IntersectionOfWalls" | "AxisymmetricIntersectionOfWalls") {
        return Err(t.err(
            "wall type",
            format!("expected InfiniteWall, IntersectionOfWalls or AxisymmetricIntersectionOfWalls, found '{kind}'"),
        ));
    }
    let read_id = t.kv_u64("id")?;
    if read_id != id as u64 {
        return Err(t.err("id", format!("expected wall id {id}, found {read_id}")));
    }
    if t.peek() == Some("groupID") {
        t.kv_u64("groupID")?;
    }
    let species = t.kv_u64("indSpecies")?;
    let species = usize::try_from(species).map_err(|_| t.err("indSpecies", "index too large"))?;
    let position = t.kv_vec3("position")?;
    if t.peek() == Some("positionAbsolute") {
        t.kv_vec3("positionAbsolute")?;
    }
    let orientation = kv_quat4(t, "orientation")?;
    let velocity = t.kv_vec3("velocity")?;
    let angular_velocity = t.kv_vec3("angularVelocity")?;
    let force = t.kv_vec3("force")?;
    t.kv_vec3("torque")?;
    if t.peek() == Some("vtkVisibility") {
        t.kv_u64("vtkVisibility")?;
    }
    if t.peek() == Some("renderedWalls") {
        return Err(t.err("renderedWalls", "walls drawn by other walls (renderedWalls) are not supported"));
    }
    let geo = |t: &Tokens, field: &str, e: mercury_core::geometry::GeometryError| t.err(field, e.to_string());
    let shape: WallShape = match kind {
        "InfiniteWall" => {
            let n = if t.peek() == Some("normal") {
                t.kv_vec3("normal")?
            } else {
                normal_of(t, "orientation", orientation)?
            };
            InfiniteWall::through_point(n, position).map_err(|e| geo(t, "orientation", e))?.into()
        }
        _ => {
            let k = t.kv_u64("numIntersectionOfWalls")?;
            let pose = DQuat::from_xyzw(orientation[1], orientation[2], orientation[3], orientation[0]);
            if !(pose.is_finite() && (pose.length() - 1.0).abs() < 1e-6) {
                return Err(t.err("orientation", "expected a unit quaternion"));
            }
            let mut planes = Vec::new();
            for _ in 0..k {
                let (point, normal) = if t.peek() == Some("normal") {
                    let n = t.kv_vec3("normal")?;
                    (t.kv_vec3("position")?, n)
                } else {
                    let p = t.kv_vec3("position")?;
                    let q = kv_quat4(t, "orientation")?;
                    (p, normal_of(t, "orientation", q)?)
                };
                planes.push((point, normal));
            }
            if kind == "IntersectionOfWalls" {
                // The planes are given relative to the intersection's own pose.
                let walls = planes
                    .into_iter()
                    .map(|(p, n)| InfiniteWall::through_point(pose * n, position + pose * p))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| geo(t, "numIntersectionOfWalls", e))?;
                IntersectionOfWalls::from_planes(walls).map_err(|e| geo(t, "numIntersectionOfWalls", e))?.into()
            } else {
                let mut lines = Vec::new();
                for (p, n) in planes {
                    if n.y.abs() > 1e-9 {
                        return Err(t.err(
                            "numIntersectionOfWalls",
                            format!("a profile plane's normal has a component {} out of the (r, z) plane", n.y),
                        ));
                    }
                    let n2 = DVec2::new(n.x, n.z);
                    lines.push(
                        HalfPlane::through_point(n2, DVec2::new(p.x, p.z)).map_err(|e| geo(t, "orientation", e))?,
                    );
                }
                let profile = Profile::from_half_planes(lines).map_err(|e| geo(t, "numIntersectionOfWalls", e))?;
                let axis = normal_of(t, "orientation", orientation)?;
                AxisymmetricIntersectionOfWalls::new(position, axis, profile).map_err(|e| geo(t, "position", e))?.into()
            }
        }
    };
    t.expect_end()?;
    let mut wall = Wall::new(shape).map_err(|e| geo(t, kind, e))?.with_species(species);
    wall = wall.with_velocity(velocity).map_err(|e| geo(t, "velocity", e))?;
    if angular_velocity != DVec3::ZERO {
        wall = wall.with_angular_velocity(angular_velocity, position).map_err(|e| geo(t, "angularVelocity", e))?;
    }
    Ok((wall, force))
}

/// Appends the exact (trailing-block) line of wall `id` (with the total force on it) to
/// `out`; `sim_time` is the restart's time, against which the wall's clock is compared.
pub(crate) fn write_wall(out: &mut String, id: usize, wall: &Wall, force: DVec3, torque: DVec3, sim_time: f64) {
    let _ = write!(out, "{} id {id} indSpecies {}", wall.shape.name(), wall.species);
    match &wall.shape {
        WallShape::Infinite(w) => {
            let _ = write!(out, " normal {} position {}", v3(w.normal()), x(w.position()));
        }
        WallShape::Intersection(w) => {
            let _ = write!(out, " numIntersectionOfWalls {}", w.planes().len());
            for p in w.planes() {
                let _ = write!(out, " normal {} position {}", v3(p.normal()), x(p.position()));
            }
        }
        WallShape::Axisymmetric(w) => {
            let lines = w.profile().half_planes();
            let _ =
                write!(out, " origin {} axis {} numIntersectionOfWalls {}", v3(w.origin()), v3(w.axis()), lines.len());
            for h in lines {
                let _ = write!(out, " normal {} position {}", v2(h.normal()), x(h.position()));
            }
        }
        WallShape::Mesh(m) => {
            let q = m.rotation();
            let _ = write!(
                out,
                " twoSided {} rotation {} {} {} {} translation {} numVertices {}",
                u8::from(m.two_sided()),
                x(q.x),
                x(q.y),
                x(q.z),
                x(q.w),
                v3(m.translation()),
                m.vertices().len()
            );
            for v in m.vertices() {
                let _ = write!(out, " {}", v3(*v));
            }
            let _ = write!(out, " numTriangles {}", m.triangles().len());
            for t in m.triangles() {
                let _ = write!(out, " {} {} {}", t[0], t[1], t[2]);
            }
        }
    }
    let _ = write!(out, " velocity {} force {}", v3(wall.velocity), v3(force));
    if torque != DVec3::ZERO {
        let _ = write!(out, " torque {}", v3(torque));
    }
    if wall.angular_velocity() != DVec3::ZERO || wall.pivot() != DVec3::ZERO {
        let _ = write!(out, " angularVelocity {} pivot {}", v3(wall.angular_velocity()), v3(wall.pivot()));
    }
    match *wall.motion() {
        WallMotion::Free => {}
        WallMotion::Linear { velocity, start, end } => {
            let _ = write!(out, " motion linear velocity {} start {}", v3(velocity), x(start));
            if let Some(e) = end {
                let _ = write!(out, " end {}", x(e));
            }
        }
        WallMotion::Oscillation { amplitude, angular_frequency, phase } => {
            let _ = write!(
                out,
                " motion oscillation amplitude {} angularFrequency {} phase {}",
                v3(amplitude),
                x(angular_frequency),
                x(phase)
            );
        }
    }
    if let Some(t) = wall.active_from() {
        let _ = write!(out, " activeFrom {}", x(t));
    }
    if let Some(t) = wall.active_until() {
        let _ = write!(out, " activeUntil {}", x(t));
    }
    if wall.time().to_bits() != sim_time.to_bits() {
        let _ = write!(out, " time {}", x(wall.time()));
    }
    out.push('\n');
}

/// A 2D vector `key x y`.
fn kv_vec2(t: &mut Tokens, key: &str) -> Result<DVec2, IoError> {
    t.key(key)?;
    Ok(DVec2::new(t.f64(key)?, t.f64(key)?))
}

/// Parses the exact (trailing-block) line of wall `id` (the tokens of the whole line); returns
/// the wall and the force and torque stored with it. `sim_time` is the restart's time, the wall's clock unless the line
/// says otherwise.
pub(crate) fn parse_wall(t: &mut Tokens, id: usize, sim_time: f64) -> Result<(Wall, DVec3, DVec3), IoError> {
    let kind = t.word("wall type")?;
    let read_id = t.kv_u64("id")?;
    if read_id != id as u64 {
        return Err(t.err("id", format!("expected wall id {id}, found {read_id}")));
    }
    let species = t.kv_u64("indSpecies")?;
    let species = usize::try_from(species).map_err(|_| t.err("indSpecies", "index too large"))?;
    let geo = |t: &Tokens, field: &str, e: mercury_core::geometry::GeometryError| t.err(field, e.to_string());
    let shape: WallShape = match kind {
        "InfiniteWall" => {
            let n = t.kv_vec3("normal")?;
            let p = t.kv_f64("position")?;
            InfiniteWall::new(n, p).map_err(|e| geo(t, "normal", e))?.into()
        }
        "IntersectionOfWalls" => {
            let k = t.kv_u64("numIntersectionOfWalls")?;
            let mut planes = Vec::new();
            for _ in 0..k {
                let n = t.kv_vec3("normal")?;
                let p = t.kv_f64("position")?;
                planes.push(InfiniteWall::new(n, p).map_err(|e| geo(t, "normal", e))?);
            }
            IntersectionOfWalls::from_planes(planes).map_err(|e| geo(t, "numIntersectionOfWalls", e))?.into()
        }
        "AxisymmetricIntersectionOfWalls" => {
            let origin = t.kv_vec3("origin")?;
            let axis = t.kv_vec3("axis")?;
            let k = t.kv_u64("numIntersectionOfWalls")?;
            let mut lines = Vec::new();
            for _ in 0..k {
                let n = kv_vec2(t, "normal")?;
                let p = t.kv_f64("position")?;
                lines.push(HalfPlane::new(n, p).map_err(|e| geo(t, "normal", e))?);
            }
            let profile = Profile::from_half_planes(lines).map_err(|e| geo(t, "numIntersectionOfWalls", e))?;
            AxisymmetricIntersectionOfWalls::new(origin, axis, profile).map_err(|e| geo(t, "axis", e))?.into()
        }
        "TriangleMeshWall" => {
            let two_sided = match t.kv_u64("twoSided")? {
                0 => false,
                1 => true,
                k => return Err(t.err("twoSided", format!("expected 0 or 1, found {k}"))),
            };
            t.key("rotation")?;
            let q = [t.f64("rotation")?, t.f64("rotation")?, t.f64("rotation")?, t.f64("rotation")?];
            let translation = t.kv_vec3("translation")?;
            let n = t.kv_u64("numVertices")?;
            let mut vertices = Vec::with_capacity((n as usize).min(1 << 20));
            for _ in 0..n {
                vertices.push(DVec3::new(t.f64("vertex")?, t.f64("vertex")?, t.f64("vertex")?));
            }
            let m = t.kv_u64("numTriangles")?;
            let mut triangles = Vec::with_capacity((m as usize).min(1 << 20));
            for _ in 0..m {
                let mut tri = [0u32; 3];
                for c in &mut tri {
                    let k = t.u64("triangle")?;
                    *c = u32::try_from(k).map_err(|_| t.err("triangle", format!("vertex index {k} too large")))?;
                }
                triangles.push(tri);
            }
            let rotation = DQuat::from_xyzw(q[0], q[1], q[2], q[3]);
            mercury_core::geometry::TriangleMesh::with_pose(vertices, triangles, two_sided, rotation, translation)
                .map_err(|e| geo(t, "numTriangles", e))?
                .into()
        }
        other => {
            return Err(t.err(
                "wall type",
                format!(
                    "expected InfiniteWall, IntersectionOfWalls, AxisymmetricIntersectionOfWalls or TriangleMeshWall, \
                     found '{other}'"
                ),
            ));
        }
    };
    let velocity = t.kv_vec3("velocity")?;
    let force = t.kv_vec3("force")?;
    let torque = if t.peek() == Some("torque") { t.kv_vec3("torque")? } else { DVec3::ZERO };
    let mut wall = Wall::new(shape).map_err(|e| geo(t, kind, e))?.with_species(species);
    let mut rotation = None;
    if t.peek() == Some("angularVelocity") {
        let w = t.kv_vec3("angularVelocity")?;
        let pivot = t.kv_vec3("pivot")?;
        rotation = Some((w, pivot));
    }
    let mut motion = WallMotion::Free;
    if t.peek() == Some("motion") {
        motion = match t.kv_word("motion")? {
            "linear" => {
                let velocity = t.kv_vec3("velocity")?;
                let start = t.kv_f64("start")?;
                let end = if t.peek() == Some("end") { Some(t.kv_f64("end")?) } else { None };
                WallMotion::Linear { velocity, start, end }
            }
            "oscillation" => {
                let amplitude = t.kv_vec3("amplitude")?;
                let angular_frequency = t.kv_f64("angularFrequency")?;
                let phase = t.kv_f64("phase")?;
                WallMotion::Oscillation { amplitude, angular_frequency, phase }
            }
            other => return Err(t.err("motion", format!("expected linear or oscillation, found '{other}'"))),
        };
    }
    let from = if t.peek() == Some("activeFrom") { Some(t.kv_f64("activeFrom")?) } else { None };
    let until = if t.peek() == Some("activeUntil") { Some(t.kv_f64("activeUntil")?) } else { None };
    let time = if t.peek() == Some("time") { t.kv_f64("time")? } else { sim_time };
    t.expect_end()?;
    if let Some((w, pivot)) = rotation {
        wall = wall.with_angular_velocity(w, pivot).map_err(|e| geo(t, "angularVelocity", e))?;
    }
    wall = wall.with_active_window(from, until).map_err(|e| geo(t, "activeUntil", e))?;
    wall = wall.with_time(time).map_err(|e| geo(t, "time", e))?;
    wall = wall.with_motion(motion).map_err(|e| geo(t, "motion", e))?;
    // The stored velocity, exactly (a prescribed motion would recompute it at the next step).
    wall = wall.with_velocity(velocity).map_err(|e| geo(t, "velocity", e))?;
    Ok((wall, force, torque))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use mercury_core::geometry::WallContact;

    use super::*;

    fn tokens(line: &str) -> Tokens<'_> {
        Tokens::new(Path::new("test.restart"), 7, line)
    }

    fn line_of(wall: &Wall, id: usize, force: DVec3, sim_time: f64) -> String {
        line_with_torque(wall, id, force, DVec3::ZERO, sim_time)
    }

    fn line_with_torque(wall: &Wall, id: usize, force: DVec3, torque: DVec3, sim_time: f64) -> String {
        let mut s = String::new();
        write_wall(&mut s, id, wall, force, torque, sim_time);
        s
    }

    fn shapes() -> Vec<Wall> {
        let neck =
            Profile::open_prism(&[DVec2::new(0.05, 0.35), DVec2::new(0.025, 0.30), DVec2::new(0.05, 0.25)]).unwrap();
        vec![
            Wall::infinite(DVec3::new(0.0, -1.0, 0.0), -0.0).unwrap(),
            Wall::infinite(DVec3::new(1.0, 2.0, 3.0), 0.1).unwrap().with_species(2),
            Wall::new(
                IntersectionOfWalls::cuboid(DVec3::new(-0.1, 0.0, 0.3), DVec3::new(0.7, 1.0 / 3.0, 2.0)).unwrap(),
            )
            .unwrap(),
            Wall::new(
                IntersectionOfWalls::open_prism(&[
                    DVec3::new(0.0, 0.0, 0.35),
                    DVec3::new(0.025, 0.0, 0.30),
                    DVec3::new(0.0, 0.0, 0.25),
                ])
                .unwrap(),
            )
            .unwrap()
            .with_species(1),
            Wall::new(
                IntersectionOfWalls::prism(&[
                    DVec3::new(0.1, 0.2, 0.3),
                    DVec3::new(1.0, 0.4, 0.2),
                    DVec3::new(0.3, 0.9, 0.1),
                ])
                .unwrap(),
            )
            .unwrap(),
            Wall::new(
                AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::new(0.05, 0.05, 0.0), DVec3::Z, 0.05).unwrap(),
            )
            .unwrap(),
            Wall::new(AxisymmetricIntersectionOfWalls::new(DVec3::new(0.05, 0.05, 0.0), DVec3::Z, neck).unwrap())
                .unwrap(),
            Wall::new(
                AxisymmetricIntersectionOfWalls::cone(DVec3::new(0.1, 0.2, 0.3), DVec3::new(1.0, 1.0, 0.3), 0.7, -1.1)
                    .unwrap(),
            )
            .unwrap(),
            Wall::new(
                AxisymmetricIntersectionOfWalls::funnel(
                    DVec3::ZERO,
                    DVec3::new(0.0, 0.0, -1.0),
                    DVec2::new(0.01, 0.1),
                    DVec2::new(0.2, 0.45),
                )
                .unwrap(),
            )
            .unwrap(),
            // A tetrahedron's surface, two-sided, not at the origin (motions then rotate it).
            Wall::new(
                mercury_core::geometry::TriangleMesh::new(
                    vec![
                        DVec3::new(0.1, 0.0, 0.0),
                        DVec3::new(1.0, 0.1, 0.0),
                        DVec3::new(0.0, 1.0 / 3.0, 0.0),
                        DVec3::new(0.2, 0.2, 0.7),
                    ],
                    vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
                    true,
                )
                .unwrap(),
            )
            .unwrap(),
        ]
    }

    fn motions() -> Vec<WallMotion> {
        vec![
            WallMotion::Free,
            WallMotion::Linear { velocity: DVec3::new(0.0, 0.0, -0.1), start: 0.25, end: None },
            WallMotion::Linear { velocity: DVec3::new(1e-3, 0.0, 2.5), start: 0.0, end: Some(0.9) },
            WallMotion::Oscillation { amplitude: DVec3::new(0.0, 0.01, 0.0), angular_frequency: 62.83, phase: 0.1 },
        ]
    }

    /// Every shape with every motion and every option: write, read, write again gives the same
    /// line and the same wall, and a continued motion stays identical.
    #[test]
    fn round_trip_every_shape_and_motion() {
        let sim_time = 0.375;
        let mut n = 0;
        for (i, base) in shapes().into_iter().enumerate() {
            for motion in motions() {
                for options in 0..4 {
                    let mut w = base.clone().with_time(0.125).unwrap().with_motion(motion).unwrap();
                    if options & 1 != 0 {
                        w = w
                            .with_angular_velocity(DVec3::new(0.0, 0.0, 3.0), DVec3::new(0.05, 0.05, 0.1))
                            .unwrap()
                            .with_active_window(Some(0.1), Some(0.9))
                            .unwrap();
                    }
                    if options & 2 != 0 {
                        w = w
                            .with_velocity(DVec3::new(0.3, -0.2, 0.1))
                            .unwrap()
                            .with_active_window(None, Some(2.0))
                            .unwrap();
                    }
                    // Move it, so the numbers are not round.
                    for _ in 0..7 {
                        w.advance(1.0 / 48.0);
                    }
                    let force = DVec3::new(1.5, -2.25e-7, 0.1);
                    let torque = DVec3::new(0.0, 1.0 / 3.0, -7.0);
                    let line = line_with_torque(&w, i, force, torque, sim_time);
                    let (back, f, tq) = parse_wall(&mut tokens(line.trim_end()), i, sim_time).unwrap();
                    assert_eq!((f, tq), (force, torque));
                    assert_eq!(back, w, "{line}");
                    assert_eq!(back.time().to_bits(), w.time().to_bits());
                    assert_eq!(line_with_torque(&back, i, force, torque, sim_time), line);
                    let (mut a, mut b) = (w.clone(), back);
                    for _ in 0..5 {
                        a.advance(1e-3);
                        b.advance(1e-3);
                    }
                    assert_eq!(a, b);
                    n += 1;
                }
            }
        }
        assert_eq!(n, 10 * 4 * 4);
    }

    #[test]
    fn a_wall_at_rest_keeps_the_old_line_and_old_lines_read() {
        let w = Wall::infinite(DVec3::new(0.0, -1.0, 0.0), -0.0).unwrap();
        assert_eq!(
            line_of(&w, 2, DVec3::ZERO, 0.0),
            "InfiniteWall id 2 indSpecies 0 normal 0 -1 0 position -0 velocity 0 0 0 force 0 0 0\n"
        );
        let old = "InfiniteWall id 0 indSpecies 1 normal 0 0 -1 position -0 velocity 0 0 0.5 force 0 0 3.5";
        let (w, f, _) = parse_wall(&mut tokens(old), 0, 1.25).unwrap();
        assert_eq!(w.species, 1);
        assert_eq!(w.velocity, DVec3::new(0.0, 0.0, 0.5));
        assert_eq!(w.time(), 1.25);
        assert_eq!(f, DVec3::new(0.0, 0.0, 3.5));
        assert_eq!(
            w.contact(DVec3::new(0.0, 0.0, 0.25), 0.5),
            Some(WallContact { distance: 0.25, normal: DVec3::NEG_Z })
        );
    }

    #[test]
    fn the_hourglass_lines() {
        let mut o = String::new();
        let neck =
            Profile::open_prism(&[DVec2::new(0.05, 0.35), DVec2::new(0.025, 0.30), DVec2::new(0.05, 0.25)]).unwrap();
        let w = Wall::new(AxisymmetricIntersectionOfWalls::new(DVec3::new(0.05, 0.05, 0.0), DVec3::Z, neck).unwrap())
            .unwrap();
        write_wall(&mut o, 1, &w, DVec3::ZERO, DVec3::ZERO, 0.0);
        let bottom = Wall::infinite(DVec3::NEG_Z, -0.3).unwrap().with_active_window(None, Some(0.9)).unwrap();
        write_wall(&mut o, 2, &bottom, DVec3::ZERO, DVec3::ZERO, 0.0);
        let WallShape::Axisymmetric(a) = &w.shape else { panic!() };
        let h = a.profile().half_planes();
        // Normals into the wall: (2, -1)/sqrt(5) for the upper cone, (2, 1)/sqrt(5) below.
        assert!((h[0].normal() - DVec2::new(2.0, -1.0) / 5f64.sqrt()).length() < 1e-15);
        assert!((h[1].normal() - DVec2::new(2.0, 1.0) / 5f64.sqrt()).length() < 1e-15);
        let expected = format!(
            "AxisymmetricIntersectionOfWalls id 1 indSpecies 0 origin 0.05 0.05 0 axis 0 0 1 numIntersectionOfWalls 2 \
             normal {} position {} normal {} position {} velocity 0 0 0 force 0 0 0\n\
             InfiniteWall id 2 indSpecies 0 normal 0 0 -1 position -0.3 velocity 0 0 0 force 0 0 0 activeUntil 0.9\n",
            v2(h[0].normal()),
            x(h[0].position()),
            v2(h[1].normal()),
            x(h[1].position()),
        );
        assert_eq!(o, expected);
    }

    /// A scene with a wall of every shape, each moving differently and touched by a particle:
    /// the restart file round-trips, and a run continued from it is bit-identical.
    #[test]
    fn moving_walls_restart_bit_identically() {
        use mercury_core::contact::Species;
        use mercury_core::{NoHooks, NoOutput, Particle, Simulation};

        use crate::output::OutputSettings;
        use crate::restart::{parse_restart, write_restart};

        let mut sim = Simulation::new("walls");
        sim.set_domain(DVec3::splat(-1.0), DVec3::splat(1.0)).unwrap();
        sim.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
        sim.set_time_step(1e-5).unwrap();
        sim.set_time_max(2e-3).unwrap();
        sim.add_species(Species::linear(2500.0, 1e3, 0.01).unwrap());
        let r = 0.01;
        let floor = Wall::infinite(DVec3::NEG_Z, 0.5).unwrap().with_velocity(DVec3::new(0.0, 0.0, 0.05)).unwrap();
        let cube =
            Wall::new(IntersectionOfWalls::cuboid(DVec3::new(0.3, -0.1, 0.0), DVec3::new(0.5, 0.1, 0.2)).unwrap())
                .unwrap()
                .with_motion(WallMotion::Oscillation {
                    amplitude: DVec3::X * 0.001,
                    angular_frequency: 100.0,
                    phase: 0.2,
                })
                .unwrap();
        let drum = Wall::new(AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::ZERO, DVec3::Z, 0.9).unwrap())
            .unwrap()
            .with_motion(WallMotion::Linear { velocity: DVec3::new(0.02, 0.0, 0.0), start: 5e-4, end: Some(3e-3) })
            .unwrap()
            .with_angular_velocity(DVec3::Z * 4.0, DVec3::ZERO)
            .unwrap();
        let cone =
            Wall::new(AxisymmetricIntersectionOfWalls::cone(DVec3::new(-0.4, 0.0, -0.6), DVec3::Z, 0.2, 0.3).unwrap())
                .unwrap()
                .with_active_window(None, Some(2.5e-3))
                .unwrap();
        for w in [floor, cube, drum, cone] {
            sim.add_wall(w).unwrap();
        }
        for c in [
            DVec3::new(0.0, 0.0, -0.5 + 0.6 * r),                    // on the floor
            DVec3::new(0.29 + 0.5 * r, 0.0, 0.1),                    // against the cube's face
            DVec3::new(0.5 + 0.5 * r, 0.1 + 0.5 * r, 0.2 + 0.5 * r), // at the cube's corner
            DVec3::new(0.0, 0.9 - 0.7 * r, 0.0),                     // against the drum
            DVec3::new(-0.4, 0.0, -0.3 + 0.8 * r),                   // on the cone's apex
        ] {
            sim.add_particle(Particle::new(c, r)).unwrap();
        }
        sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        let touching: Vec<u32> = sim.wall_contacts().iter().map(|c| c.wall).collect();
        assert_eq!(touching, [0, 1, 1, 2, 3], "every particle touches its wall at the restart");
        let settings = OutputSettings::every(10);
        let text = write_restart(&sim, &settings);
        let mut back = parse_restart(Path::new("walls.restart"), &text).unwrap();
        assert_eq!(write_restart(&back.sim, &back.settings), text);
        assert_eq!(back.sim.walls(), sim.walls());
        sim.set_time_max(4e-3).unwrap();
        back.sim.set_time_max(4e-3).unwrap();
        sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        back.sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        assert_eq!(back.sim.particles(), sim.particles());
        assert_eq!(back.sim.walls(), sim.walls());
        for (a, b) in back.sim.walls().iter().zip(sim.walls()) {
            assert_eq!(a.time().to_bits(), b.time().to_bits());
        }
        // The cone was switched off at 2.5e-3 and the drum stopped at 3e-3.
        assert!(!sim.walls()[3].is_active());
        assert_eq!(sim.walls()[2].velocity, DVec3::ZERO);
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let err = |line: &str| parse_wall(&mut tokens(line), 0, 0.0).unwrap_err().to_string();
        assert_eq!(
            err("InfiniteWall id 1 indSpecies 0 normal 0 0 1 position 0 velocity 0 0 0 force 0 0 0"),
            "test.restart:7: id: expected wall id 0, found 1"
        );
        let e = err("InfiniteWall id 0 indSpecies 0 normal 0 0 0 position 0 velocity 0 0 0 force 0 0 0");
        assert!(e.starts_with("test.restart:7: normal: normal must be a non-zero vector"), "{e}");
        let e = err("BoxWall id 0 indSpecies 0");
        assert!(e.starts_with("test.restart:7: wall type: expected InfiniteWall"), "{e}");
        let e = err(
            "IntersectionOfWalls id 0 indSpecies 0 numIntersectionOfWalls 2 normal 1 0 0 position 1 normal -1 0 0 \
             position 0 velocity 0 0 0 force 0 0 0",
        );
        assert!(e.starts_with("test.restart:7: numIntersectionOfWalls: planes: the half-spaces have no point"), "{e}");
        let e = err("InfiniteWall id 0 indSpecies 0 normal 0 0 1 position 0 velocity 0 0 0 force 0 0 0 motion spin 1");
        assert_eq!(e, "test.restart:7: motion: expected linear or oscillation, found 'spin'");
        let e = err("InfiniteWall id 0 indSpecies 0 normal 0 0 1 position 0 velocity 0 0 0 force 0 0 0 motion linear \
             velocity 0 0 1 start 2 end 1");
        assert!(e.starts_with("test.restart:7: motion: end: must not precede start"), "{e}");
        let e = err("InfiniteWall id 0 indSpecies 0 normal 0 0 1 position 0 velocity 0 0 0 force 0 0 0 activeUntil x");
        assert_eq!(e, "test.restart:7: activeUntil: expected a number, found 'x'");
        let e = err("InfiniteWall id 0 indSpecies 0 normal 0 0 1 position 0 velocity 0 0 0 force 0 0 0 bogus");
        assert_eq!(e, "test.restart:7: end of line: unexpected extra token 'bogus'");
        let e =
            err("AxisymmetricIntersectionOfWalls id 0 indSpecies 0 origin 0 0 0 axis 0 0 0 numIntersectionOfWalls 1 \
             normal 1 0 position 1 velocity 0 0 0 force 0 0 0");
        assert!(e.starts_with("test.restart:7: axis: axis must be a non-zero vector"), "{e}");
    }
}
