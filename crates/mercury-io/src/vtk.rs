//! ParaView output: VTK XML `.vtu` files (one per saved step) and `.pvd` collections.
//!
//! - [`VtkOutput`]: an [`Output`] sink with its own [`FileSpec`]. Each save writes
//!   `NAME_N.vtu` (the particles: an `UnstructuredGrid` of points, one `VTK_VERTEX` cell
//!   each, point arrays `Radius`, `Velocity`, `AngularVelocity`, `Species`, `ID`, `Xi`,
//!   `Fixed`, field data `TimeValue`) and, when the scene has walls, `NAME_walls_N.vtu`
//!   (polygons; cell arrays `WallIndex`, `Species`, `Velocity`) at the first save and
//!   whenever the walls change. `NAME.pvd` and `NAME_walls.pvd` list them with their times
//!   and are rewritten (atomically) at every save that adds to them, so a running or crashed
//!   job can be opened at any moment.
//! - [`write_data_series`]: the same files from the records of a `.data` file
//!   (`mercury convert`).
//! - [`read_pvd`] / [`read_vtu_summary`]: what a collection lists and what a `.vtu` holds.
//!
//! Arrays are written as ASCII (exact round-trip numbers) or inline base64 binary
//! (`header_type="UInt64"`: each array is the base64 encoding of its byte count as a
//! little-endian `u64` followed by its little-endian values). 2D scenes are written in the
//! plane z = 0.
//!
//! Walls become polygons by one generator per wall shape ([`wall_mesh`]); an infinite wall is
//! the polygon where its plane cuts the domain box (a segment in 2D).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;
use mercury_core::geometry::{InfiniteWall, Wall, WallShape};
use mercury_core::{BoxError, Dimension, Output, OutputEvent, Simulation};

use crate::formats::DataRecord;
use crate::num::fmt_exact;
use crate::output::{FileKind, FileSpec};
use crate::{IoError, read_text, write_atomic};

/// How data arrays are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VtkFormat {
    /// Text, every number with the fewest digits that read back exactly.
    #[default]
    Ascii,
    /// Inline base64 of little-endian binary: exact, faster to write and read, and smaller
    /// than ASCII for numbers that carry all their digits.
    Binary,
}

impl VtkFormat {
    fn attr(self) -> &'static str {
        match self {
            Self::Ascii => "ascii",
            Self::Binary => "binary",
        }
    }
}

/// VTK cell type of a vertex.
pub const VTK_VERTEX: u8 = 1;
/// VTK cell type of a line segment.
pub const VTK_LINE: u8 = 3;
/// VTK cell type of a planar polygon.
pub const VTK_POLYGON: u8 = 7;

// ----- low-level writer -----

/// The values of one data array.
enum Values<'a> {
    F64(&'a [f64]),
    Vec3(&'a [DVec3]),
    I64(&'a [i64]),
    U8(&'a [u8]),
}

impl Values<'_> {
    fn type_name(&self) -> &'static str {
        match self {
            Values::F64(_) | Values::Vec3(_) => "Float64",
            Values::I64(_) => "Int64",
            Values::U8(_) => "UInt8",
        }
    }

    fn components(&self) -> usize {
        match self {
            Values::Vec3(_) => 3,
            _ => 1,
        }
    }
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Appends the standard base64 encoding (with `=` padding) of `bytes`.
pub(crate) fn base64_encode(bytes: &[u8], out: &mut String) {
    out.reserve(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b1 = chunk.get(1).copied().unwrap_or(0);
        let b2 = chunk.get(2).copied().unwrap_or(0);
        let n = (u32::from(chunk[0]) << 16) | (u32::from(b1) << 8) | u32::from(b2);
        out.push(B64[(n >> 18) as usize & 63] as char);
        out.push(B64[(n >> 12) as usize & 63] as char);
        out.push(if chunk.len() > 1 { B64[(n >> 6) as usize & 63] as char } else { '=' });
        out.push(if chunk.len() > 2 { B64[n as usize & 63] as char } else { '=' });
    }
}

/// Decodes standard base64, ignoring whitespace; `None` on an invalid character.
fn base64_decode(text: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in text.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            b'=' | b' ' | b'\n' | b'\r' | b'\t' => continue,
            _ => return None,
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

/// Writes XML documents with data arrays in one format, reusing its buffers.
struct XmlWriter {
    format: VtkFormat,
    out: String,
    bytes: Vec<u8>,
}

impl XmlWriter {
    fn new(format: VtkFormat) -> Self {
        Self { format, out: String::new(), bytes: Vec::new() }
    }

    fn line(&mut self, indent: usize, text: &str) {
        for _ in 0..indent {
            self.out.push_str("  ");
        }
        self.out.push_str(text);
        self.out.push('\n');
    }

    fn vtu_begin(&mut self, time: f64) {
        self.out.clear();
        self.line(0, "<?xml version=\"1.0\"?>");
        self.line(
            0,
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">",
        );
        self.line(1, "<UnstructuredGrid>");
        self.line(2, "<FieldData>");
        let t = fmt_exact(time);
        self.line(
            3,
            &format!(
                "<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{t}</DataArray>"
            ),
        );
        self.line(2, "</FieldData>");
    }

    fn vtu_end(&mut self) {
        self.line(1, "</UnstructuredGrid>");
        self.line(0, "</VTKFile>");
    }

    /// One `<DataArray>` element (`name` may be empty for `Points`).
    fn array(&mut self, indent: usize, name: &str, values: &Values) {
        for _ in 0..indent {
            self.out.push_str("  ");
        }
        let _ = write!(self.out, "<DataArray type=\"{}\"", values.type_name());
        if !name.is_empty() {
            let _ = write!(self.out, " Name=\"{name}\"");
        }
        if values.components() > 1 {
            let _ = write!(self.out, " NumberOfComponents=\"{}\"", values.components());
        }
        let _ = write!(self.out, " format=\"{}\">", self.format.attr());
        match self.format {
            VtkFormat::Ascii => self.ascii_values(values),
            VtkFormat::Binary => self.binary_values(values),
        }
        self.out.push_str("</DataArray>\n");
    }

    fn ascii_values(&mut self, values: &Values) {
        const PER_LINE: usize = 12;
        let out = &mut self.out;
        let sep = |k: usize, out: &mut String| {
            if k > 0 {
                out.push(if k.is_multiple_of(PER_LINE) { '\n' } else { ' ' });
            }
        };
        match values {
            Values::F64(v) => {
                for (k, x) in v.iter().enumerate() {
                    sep(k, out);
                    out.push_str(&fmt_exact(*x));
                }
            }
            Values::Vec3(v) => {
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        out.push('\n');
                    }
                    let _ = write!(out, "{} {} {}", fmt_exact(x.x), fmt_exact(x.y), fmt_exact(x.z));
                }
            }
            Values::I64(v) => {
                for (k, x) in v.iter().enumerate() {
                    sep(k, out);
                    let _ = write!(out, "{x}");
                }
            }
            Values::U8(v) => {
                for (k, x) in v.iter().enumerate() {
                    sep(k, out);
                    let _ = write!(out, "{x}");
                }
            }
        }
    }

    fn binary_values(&mut self, values: &Values) {
        let b = &mut self.bytes;
        b.clear();
        b.extend_from_slice(&[0; 8]);
        match values {
            Values::F64(v) => v.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes())),
            Values::Vec3(v) => v.iter().for_each(|x| {
                b.extend_from_slice(&x.x.to_le_bytes());
                b.extend_from_slice(&x.y.to_le_bytes());
                b.extend_from_slice(&x.z.to_le_bytes());
            }),
            Values::I64(v) => v.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes())),
            Values::U8(v) => b.extend_from_slice(v),
        }
        let n = (b.len() - 8) as u64;
        b[..8].copy_from_slice(&n.to_le_bytes());
        base64_encode(b, &mut self.out);
    }

    /// `<Points>` and `<Cells>` of an unstructured piece.
    fn geometry(&mut self, points: &[DVec3], connectivity: &[i64], offsets: &[i64], types: &[u8]) {
        self.line(3, "<Points>");
        self.array(4, "", &Values::Vec3(points));
        self.line(3, "</Points>");
        self.line(3, "<Cells>");
        self.array(4, "connectivity", &Values::I64(connectivity));
        self.array(4, "offsets", &Values::I64(offsets));
        self.array(4, "types", &Values::U8(types));
        self.line(3, "</Cells>");
    }
}

/// The particle arrays of one `.vtu` file, gathered from a simulation or a `.data` record.
#[derive(Default)]
struct ParticleFrame {
    time: f64,
    position: Vec<DVec3>,
    radius: Vec<f64>,
    velocity: Vec<DVec3>,
    angular_velocity: Vec<DVec3>,
    species: Option<Vec<i64>>,
    id: Vec<i64>,
    xi: Vec<f64>,
    fixed: Option<Vec<u8>>,
    // Cells: one vertex per point.
    connectivity: Vec<i64>,
    offsets: Vec<i64>,
    types: Vec<u8>,
}

impl ParticleFrame {
    fn clear(&mut self) {
        self.position.clear();
        self.radius.clear();
        self.velocity.clear();
        self.angular_velocity.clear();
        self.id.clear();
        self.xi.clear();
        self.species = None;
        self.fixed = None;
    }

    fn fill_from_sim(&mut self, sim: &Simulation) {
        self.clear();
        let p = sim.particles();
        self.time = sim.time();
        let flat = sim.dimension() == Dimension::Two;
        let in_plane = |v: DVec3| if flat { DVec3::new(v.x, v.y, 0.0) } else { v };
        self.position.extend(p.position().iter().map(|&x| in_plane(x)));
        self.velocity.extend(p.velocity().iter().map(|&v| in_plane(v)));
        self.angular_velocity.extend_from_slice(p.angular_velocity());
        self.radius.extend_from_slice(p.radius());
        self.species = Some(p.species().iter().map(|&s| i64::from(s)).collect());
        self.id.extend(p.id().iter().map(|&i| i64::try_from(i).unwrap_or(i64::MAX)));
        self.xi.extend((0..p.len()).map(|i| p.info(i)));
        self.fixed = Some(p.fixed().iter().map(|&f| u8::from(f)).collect());
    }

    /// From a `.data` record: 2D rows `x y vx vy r theta -w_z xi`, 3D rows
    /// `x y z vx vy vz r alpha beta gamma wx wy wz xi`. `ID` is the row index.
    fn fill_from_data(&mut self, rec: &DataRecord, path: &Path) -> Result<(), IoError> {
        self.clear();
        self.time = rec.time;
        for (k, row) in rec.rows.iter().enumerate() {
            match row.len() {
                8 => {
                    self.position.push(DVec3::new(row[0], row[1], 0.0));
                    self.velocity.push(DVec3::new(row[2], row[3], 0.0));
                    self.radius.push(row[4]);
                    self.angular_velocity.push(DVec3::new(0.0, 0.0, -row[6]));
                    self.xi.push(row[7]);
                }
                14 => {
                    self.position.push(DVec3::new(row[0], row[1], row[2]));
                    self.velocity.push(DVec3::new(row[3], row[4], row[5]));
                    self.radius.push(row[6]);
                    self.angular_velocity.push(DVec3::new(row[10], row[11], row[12]));
                    self.xi.push(row[13]);
                }
                n => {
                    return Err(IoError::Format {
                        path: path.to_path_buf(),
                        line: 0,
                        field: "particle line".into(),
                        message: format!("record at t = {}: particle {k} has {n} columns (expected 8 or 14)", rec.time),
                    });
                }
            }
            self.id.push(k as i64);
        }
        Ok(())
    }

    fn write(&mut self, w: &mut XmlWriter) {
        let n = self.position.len();
        if self.connectivity.len() != n {
            self.connectivity = (0..n as i64).collect();
            self.offsets = (1..=n as i64).collect();
            self.types = vec![VTK_VERTEX; n];
        }
        w.vtu_begin(self.time);
        w.line(2, &format!("<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"));
        w.line(3, "<PointData Scalars=\"Radius\" Vectors=\"Velocity\">");
        w.array(4, "Radius", &Values::F64(&self.radius));
        w.array(4, "Velocity", &Values::Vec3(&self.velocity));
        w.array(4, "AngularVelocity", &Values::Vec3(&self.angular_velocity));
        if let Some(s) = &self.species {
            w.array(4, "Species", &Values::I64(s));
        }
        w.array(4, "ID", &Values::I64(&self.id));
        w.array(4, "Xi", &Values::F64(&self.xi));
        if let Some(f) = &self.fixed {
            w.array(4, "Fixed", &Values::U8(f));
        }
        w.line(3, "</PointData>");
        w.geometry(&self.position, &self.connectivity, &self.offsets, &self.types);
        w.line(2, "</Piece>");
        w.vtu_end();
    }
}

// ----- walls -----

/// Polygons (or segments) standing for walls, with the wall each cell belongs to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WallMesh {
    /// Vertices.
    pub points: Vec<DVec3>,
    /// Cells: the VTK cell type ([`VTK_POLYGON`] or [`VTK_LINE`]) and the indices of their
    /// vertices in `points`, in order around the polygon.
    pub cells: Vec<(u8, Vec<usize>)>,
    /// For each cell, the index of its wall in the simulation.
    pub wall: Vec<usize>,
}

impl WallMesh {
    fn push(&mut self, wall: usize, cell_type: u8, vertices: &[DVec3]) {
        let first = self.points.len();
        self.points.extend_from_slice(vertices);
        self.cells.push((cell_type, (first..first + vertices.len()).collect()));
        self.wall.push(wall);
    }
}

/// The cells standing for `wall` (index `index`) in a domain box `[lo, hi]`, appended to
/// `mesh`. One generator per wall shape: a new shape adds a match arm here.
pub fn wall_mesh(mesh: &mut WallMesh, index: usize, wall: &Wall, lo: DVec3, hi: DVec3) {
    match &wall.shape {
        WallShape::Infinite(plane) => {
            if let Some((cell_type, vertices)) = clip_plane_to_box(plane, lo, hi) {
                mesh.push(index, cell_type, &vertices);
            }
        }
        WallShape::Mesh(m) => {
            if wall.is_active() {
                for t in 0..m.triangles().len() {
                    mesh.push(index, VTK_POLYGON, &m.world_triangle(t));
                }
            }
        }
        WallShape::Intersection(_) | WallShape::Axisymmetric(_) => {
            for poly in wall.surface_polygons(lo, hi) {
                mesh.push(index, if poly.len() == 2 { VTK_LINE } else { VTK_POLYGON }, &poly);
            }
        }
    }
}

/// The walls' cells where they act: every wall's cells ([`wall_mesh`]) without the parts that
/// lie inside another active wall, where no particle can reach them (the hourglass neck's
/// cones beyond the cylinder, the cylinder behind the neck, a plane outside a silo). A cell
/// that crosses another wall's surface is split (its triangles bisected down to a fiftieth of
/// the box) and cut where the other wall's signed distance changes sign.
pub fn walls_mesh(walls: &[Wall], lo: DVec3, hi: DVec3) -> WallMesh {
    let scale = (hi - lo).length().max(lo.abs().max_element()).max(hi.abs().max_element()).max(f64::MIN_POSITIVE);
    let cut = Cut { h: scale / 50.0, tol: 1e-9 * scale };
    let mut mesh = WallMesh::default();
    for (i, wall) in walls.iter().enumerate() {
        // A mesh is drawn whole (its triangles are what a CAD file gave) and cuts nothing: its
        // signed distance is not a solid's (an open, one-sided surface has no inside).
        if wall.mesh().is_some() {
            wall_mesh(&mut mesh, i, wall, lo, hi);
            continue;
        }
        let others: Vec<&WallShape> = walls
            .iter()
            .enumerate()
            .filter(|(j, w)| *j != i && w.is_active() && w.mesh().is_none())
            .map(|(_, w)| &w.shape)
            .collect();
        let mut own = WallMesh::default();
        wall_mesh(&mut own, i, wall, lo, hi);
        for (t, vs) in &own.cells {
            let poly: Vec<DVec3> = vs.iter().map(|&k| own.points[k]).collect();
            let mut kept = Vec::new();
            cut.keep_outside(poly, &others, &mut kept);
            for p in kept {
                let cell_type = if p.len() == 2 { VTK_LINE } else { *t };
                mesh.push(i, cell_type, &p);
            }
        }
    }
    mesh
}

/// Resolution and tolerance of [`walls_mesh`]'s cuts.
struct Cut {
    /// Cells crossing another wall are split until their size is below this.
    h: f64,
    /// A point counts as outside a wall down to this signed distance.
    tol: f64,
}

impl Cut {
    /// Appends to `out` the parts of the convex polygon (or segment) `poly` outside every wall
    /// of `others`: exactly for planes (a convex clip), by splitting and cutting for the
    /// other shapes. A cell nothing cuts is kept whole.
    fn keep_outside(&self, poly: Vec<DVec3>, others: &[&WallShape], out: &mut Vec<Vec<DVec3>>) {
        let mut p = poly;
        let mut curved = Vec::new();
        for w in others {
            match w {
                WallShape::Infinite(plane) => {
                    // The plane's solid is `n . x > position`.
                    let (n, pos) = (plane.normal(), plane.position());
                    if p.iter().any(|&v| n.dot(v) - pos > self.tol) {
                        p = clip_half_space(&p, -n, -pos, self.tol);
                    }
                    if p.len() < 2 {
                        return;
                    }
                }
                _ => curved.push(*w),
            }
        }
        let (pieces, _) = self.cut(p, &curved);
        out.extend(pieces);
    }

    /// The parts of `poly` outside every wall of `others`, and whether anything was cut.
    /// Signed distances are 1-Lipschitz, so a cell whose centre is farther from a wall than
    /// its radius lies wholly on one side of it.
    fn cut(&self, poly: Vec<DVec3>, others: &[&WallShape]) -> (Vec<Vec<DVec3>>, bool) {
        if poly.len() < 2 {
            return (Vec::new(), true);
        }
        let c = poly.iter().copied().sum::<DVec3>() / poly.len() as f64;
        let radius = poly.iter().map(|&v| (v - c).length()).fold(0.0, f64::max);
        let mut near = Vec::new();
        for w in others {
            let d = w.distance(c);
            if d < -radius - self.tol {
                return (Vec::new(), true);
            }
            if d <= radius + self.tol {
                near.push(*w);
            }
        }
        if near.is_empty() {
            return (vec![poly], false);
        }
        if radius > self.h {
            let mut pieces = Vec::new();
            let mut touched = false;
            for piece in split(&poly) {
                let (p, t) = self.cut(piece, &near);
                pieces.extend(p);
                touched |= t;
            }
            // Nothing cut: the cell as it was, not its pieces.
            return if touched { (pieces, true) } else { (vec![poly], false) };
        }
        let mut p = poly.clone();
        for w in &near {
            p = self.clip(&p, w);
            if p.len() < 2 {
                return (Vec::new(), true);
            }
        }
        let touched = p != poly;
        (vec![p], touched)
    }

    /// The part of a small convex polygon (or segment) where `w`'s signed distance is at least
    /// `-tol` (Sutherland-Hodgman, crossings by bisection along the edges).
    fn clip(&self, poly: &[DVec3], w: &WallShape) -> Vec<DVec3> {
        let inside = |x: DVec3| w.distance(x) >= -self.tol;
        if poly.iter().all(|&v| inside(v)) {
            return poly.to_vec();
        }
        let crossing = |a: DVec3, b: DVec3| {
            // `a` kept, `b` not: the last kept point along a -> b.
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..40 {
                let m = 0.5 * (lo + hi);
                if inside(a + (b - a) * m) {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            a + (b - a) * lo
        };
        if poly.len() == 2 {
            let (a, b) = (poly[0], poly[1]);
            return match (inside(a), inside(b)) {
                (true, true) => vec![a, b],
                (true, false) => vec![a, crossing(a, b)],
                (false, true) => vec![crossing(b, a), b],
                (false, false) => Vec::new(),
            };
        }
        let mut out = Vec::with_capacity(poly.len() + 1);
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let (ia, ib) = (inside(a), inside(b));
            if ia {
                out.push(a);
            }
            if ia && !ib {
                out.push(crossing(a, b));
            } else if !ia && ib {
                out.push(crossing(b, a));
            }
        }
        if out.len() < 3 { Vec::new() } else { out }
    }
}

/// The part of a convex polygon (or segment) where `n . x >= p - tol`, cut at the plane
/// `n . x = p` itself; vertices closer than `tol` are merged.
fn clip_half_space(poly: &[DVec3], n: DVec3, p: f64, tol: f64) -> Vec<DVec3> {
    let keep = |x: DVec3| n.dot(x) - p >= -tol;
    let at = |a: DVec3, b: DVec3| {
        let (sa, sb) = (n.dot(a) - p, n.dot(b) - p);
        a + (b - a) * (sa / (sa - sb)).clamp(0.0, 1.0)
    };
    let mut out = Vec::with_capacity(poly.len() + 1);
    if poly.len() == 2 {
        let (a, b) = (poly[0], poly[1]);
        match (keep(a), keep(b)) {
            (true, true) => out.extend([a, b]),
            (true, false) => out.extend([a, at(a, b)]),
            (false, true) => out.extend([at(a, b), b]),
            (false, false) => {}
        }
    } else {
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            if keep(a) {
                out.push(a);
            }
            if keep(a) != keep(b) {
                out.push(at(a, b));
            }
        }
    }
    // A vertex on the plane is kept and also the cut there: one point, not two.
    let mut merged: Vec<DVec3> = Vec::with_capacity(out.len());
    for x in out {
        if merged.last().is_none_or(|&y: &DVec3| (x - y).length() > tol) {
            merged.push(x);
        }
    }
    while merged.len() > 2 && (merged[0] - merged[merged.len() - 1]).length() <= tol {
        merged.pop();
    }
    let least = if poly.len() == 2 { 2 } else { 3 };
    if merged.len() < least { Vec::new() } else { merged }
}

/// Splits a polygon into triangles (a fan), a triangle at the midpoint of its longest edge,
/// a segment at its midpoint; the winding is kept.
fn split(poly: &[DVec3]) -> Vec<Vec<DVec3>> {
    match poly.len() {
        2 => {
            let m = 0.5 * (poly[0] + poly[1]);
            vec![vec![poly[0], m], vec![m, poly[1]]]
        }
        3 => {
            let e = |k: usize| (poly[(k + 1) % 3] - poly[k]).length_squared();
            let k = (0..3).max_by(|&a, &b| e(a).total_cmp(&e(b))).unwrap_or(0);
            let (a, b, c) = (poly[k], poly[(k + 1) % 3], poly[(k + 2) % 3]);
            let m = 0.5 * (a + b);
            vec![vec![a, m, c], vec![m, b, c]]
        }
        n => (1..n - 1).map(|k| vec![poly[0], poly[k], poly[k + 1]]).collect(),
    }
}

/// The part of an infinite wall's plane inside the box `[lo, hi]`: a polygon with its
/// vertices in order, a segment when the box is flat (2D), or `None` when the plane misses
/// the box.
pub fn clip_plane_to_box(plane: &InfiniteWall, lo: DVec3, hi: DVec3) -> Option<(u8, Vec<DVec3>)> {
    let (n, p) = (plane.normal(), plane.position());
    let scale = (hi - lo).length().max(lo.abs().max_element()).max(hi.abs().max_element()).max(f64::MIN_POSITIVE);
    let tol = 1e-12 * scale;
    let corner = |k: usize| {
        DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let mut pts: Vec<DVec3> = Vec::new();
    let mut add = |q: DVec3| {
        if !pts.iter().any(|&r| (r - q).length() <= 1e-9 * scale) {
            pts.push(q);
        }
    };
    // The 12 edges: corner pairs differing in one bit.
    for a in 0..8usize {
        for bit in [1usize, 2, 4] {
            if a & bit != 0 {
                continue;
            }
            let (ca, cb) = (corner(a), corner(a | bit));
            let (da, db) = (n.dot(ca) - p, n.dot(cb) - p);
            if da.abs() <= tol {
                add(ca);
            }
            if db.abs() <= tol {
                add(cb);
            }
            if (da < -tol && db > tol) || (da > tol && db < -tol) {
                add(ca + (cb - ca) * (da / (da - db)));
            }
        }
    }
    if pts.len() < 2 {
        return None;
    }
    let centre = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    // Collinear points (a flat box): the segment between the two farthest apart.
    let spread = pts.iter().map(|&q| (q - centre).length()).fold(0.0, f64::max);
    let area = pts.iter().map(|&q| (q - centre).cross(pts[0] - centre).length()).fold(0.0, f64::max);
    if pts.len() == 2 || area <= 1e-9 * spread * spread {
        let far = |from: DVec3| {
            pts.iter().copied().max_by(|a, b| (*a - from).length().total_cmp(&(*b - from).length())).unwrap_or(from)
        };
        let a = far(centre);
        let b = far(a);
        return Some((VTK_LINE, vec![a, b]));
    }
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    pts.sort_by(|a, b| {
        let (qa, qb) = (*a - centre, *b - centre);
        qa.dot(v).atan2(qa.dot(u)).total_cmp(&qb.dot(v).atan2(qb.dot(u)))
    });
    Some((VTK_POLYGON, pts))
}

/// The domain box of a scene; 2D scenes are flattened to z = 0.
fn view_box(sim: &Simulation) -> (DVec3, DVec3) {
    let (mut lo, mut hi) = (sim.domain_min(), sim.domain_max());
    if sim.dimension() == Dimension::Two {
        lo.z = 0.0;
        hi.z = 0.0;
    }
    (lo, hi)
}

fn write_walls(w: &mut XmlWriter, sim: &Simulation) {
    let (lo, hi) = view_box(sim);
    let mesh = walls_mesh(sim.walls(), lo, hi);
    let mut connectivity = Vec::new();
    let mut offsets = Vec::with_capacity(mesh.cells.len());
    let mut types = Vec::with_capacity(mesh.cells.len());
    for (t, vs) in &mesh.cells {
        connectivity.extend(vs.iter().map(|&v| v as i64));
        offsets.push(connectivity.len() as i64);
        types.push(*t);
    }
    let walls = sim.walls();
    let index: Vec<i64> = mesh.wall.iter().map(|&i| i as i64).collect();
    let species: Vec<i64> = mesh.wall.iter().map(|&i| walls[i].species as i64).collect();
    let velocity: Vec<DVec3> = mesh.wall.iter().map(|&i| walls[i].velocity).collect();
    w.vtu_begin(sim.time());
    w.line(2, &format!("<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">", mesh.points.len(), mesh.cells.len()));
    w.line(3, "<CellData Scalars=\"WallIndex\">");
    w.array(4, "WallIndex", &Values::I64(&index));
    w.array(4, "Species", &Values::I64(&species));
    w.array(4, "Velocity", &Values::Vec3(&velocity));
    w.line(3, "</CellData>");
    w.geometry(&mesh.points, &connectivity, &offsets, &types);
    w.line(2, "</Piece>");
    w.vtu_end();
}

// ----- collections -----

/// One data set listed in a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Its time.
    pub time: f64,
    /// Its file, relative to the `.pvd`.
    pub file: String,
}

fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

fn xml_unescape(s: &str) -> String {
    s.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&apos;", "'").replace("&amp;", "&")
}

/// The text of a `.pvd` collection listing `entries`.
pub fn pvd_text(entries: &[PvdEntry]) -> String {
    let mut o = String::new();
    o.push_str("<?xml version=\"1.0\"?>\n");
    o.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    o.push_str("  <Collection>\n");
    for e in entries {
        let _ = writeln!(
            o,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            fmt_exact(e.time),
            xml_escape(&e.file)
        );
    }
    o.push_str("  </Collection>\n");
    o.push_str("</VTKFile>\n");
    o
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].bytes().filter(|&b| b == b'\n').count() + 1
}

/// The value of attribute `name` in the tag text `tag` (`<Tag a="1" b="2">`).
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let mut rest = tag;
    while let Some(k) = rest.find(name) {
        let before = rest[..k].chars().next_back();
        let after = &rest[k + name.len()..];
        let after_trim = after.trim_start();
        if before.is_some_and(char::is_whitespace) && after_trim.starts_with('=') {
            let v = after_trim[1..].trim_start();
            let quote = v.chars().next()?;
            if quote == '"' || quote == '\'' {
                let end = v[1..].find(quote)?;
                return Some(&v[1..1 + end]);
            }
            return None;
        }
        rest = after;
    }
    None
}

/// Each `<NAME ...>` tag in `text`: its byte offset and its text up to and excluding `>`.
fn tags<'a>(text: &'a str, name: &'a str) -> impl Iterator<Item = (usize, &'a str)> + 'a {
    let open = format!("<{name}");
    let mut pos = 0;
    std::iter::from_fn(move || {
        loop {
            let k = pos + text[pos..].find(&open)?;
            let end = k + text[k..].find('>').unwrap_or(text.len() - k);
            pos = end;
            let next = text[k + open.len()..].chars().next();
            if next.is_some_and(|c| c.is_whitespace() || c == '/' || c == '>') {
                return Some((k, &text[k..end]));
            }
        }
    })
}

/// Parses `.pvd` text (`path` for error messages).
pub fn parse_pvd(path: &Path, text: &str) -> Result<Vec<PvdEntry>, IoError> {
    let err = |offset: usize, field: &str, message: String| IoError::Format {
        path: path.to_path_buf(),
        line: line_of(text, offset),
        field: field.into(),
        message,
    };
    let (k, head) = tags(text, "VTKFile").next().ok_or_else(|| err(0, "VTKFile", "no <VTKFile> element".into()))?;
    if attribute(head, "type") != Some("Collection") {
        return Err(err(k, "type", "expected a VTKFile of type=\"Collection\"".into()));
    }
    if !text.contains("</VTKFile>") {
        return Err(err(text.len(), "VTKFile", "the file ends before </VTKFile>".into()));
    }
    let mut out = Vec::new();
    for (k, tag) in tags(text, "DataSet") {
        let t = attribute(tag, "timestep").ok_or_else(|| err(k, "timestep", "DataSet without timestep".into()))?;
        let time = t
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| err(k, "timestep", format!("expected a number, found '{t}'")))?;
        let file = attribute(tag, "file").ok_or_else(|| err(k, "file", "DataSet without file".into()))?;
        out.push(PvdEntry { time, file: xml_unescape(file) });
    }
    Ok(out)
}

/// Reads a `.pvd` collection.
pub fn read_pvd(path: &Path) -> Result<Vec<PvdEntry>, IoError> {
    let text = read_text(path)?;
    parse_pvd(path, &text)
}

/// What a `.vtu` file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct VtuSummary {
    /// Number of points.
    pub points: usize,
    /// Number of cells.
    pub cells: usize,
    /// Names of the point arrays.
    pub point_arrays: Vec<String>,
    /// Names of the cell arrays.
    pub cell_arrays: Vec<String>,
    /// The `TimeValue` field, if present.
    pub time: Option<f64>,
}

/// Summarises `.vtu` text (`path` for error messages). Reads the structure, not the values.
pub fn parse_vtu_summary(path: &Path, text: &str) -> Result<VtuSummary, IoError> {
    let err = |offset: usize, field: &str, message: String| IoError::Format {
        path: path.to_path_buf(),
        line: line_of(text, offset),
        field: field.into(),
        message,
    };
    let (k, head) = tags(text, "VTKFile").next().ok_or_else(|| err(0, "VTKFile", "no <VTKFile> element".into()))?;
    if attribute(head, "type") != Some("UnstructuredGrid") {
        return Err(err(k, "type", "expected a VTKFile of type=\"UnstructuredGrid\"".into()));
    }
    if !text.contains("</VTKFile>") {
        return Err(err(text.len(), "VTKFile", "the file ends before </VTKFile>".into()));
    }
    let (k, piece) = tags(text, "Piece").next().ok_or_else(|| err(k, "Piece", "no <Piece> element".into()))?;
    let count = |name: &str| -> Result<usize, IoError> {
        let v = attribute(piece, name).ok_or_else(|| err(k, name, format!("<Piece> without {name}")))?;
        v.parse().map_err(|_| err(k, name, format!("expected a non-negative integer, found '{v}'")))
    };
    let (points, cells) = (count("NumberOfPoints")?, count("NumberOfCells")?);
    let section = |open: &str, close: &str| -> Vec<String> {
        let Some(a) = text.find(open) else { return Vec::new() };
        let b = text[a..].find(close).map_or(text.len(), |b| a + b);
        tags(&text[a..b], "DataArray").filter_map(|(_, t)| attribute(t, "Name").map(xml_unescape)).collect()
    };
    let point_arrays = section("<PointData", "</PointData>");
    let cell_arrays = section("<CellData", "</CellData>");
    let mut time = None;
    if let Some(a) = text.find("<FieldData") {
        let b = text[a..].find("</FieldData>").map_or(text.len(), |b| a + b);
        for (k, tag) in tags(&text[a..b], "DataArray") {
            if attribute(tag, "Name") != Some("TimeValue") {
                continue;
            }
            let start = a + k + tag.len() + 1;
            let end = text[start..].find('<').map_or(text.len(), |e| start + e);
            let body = text[start..end].trim();
            let value = match attribute(tag, "format") {
                Some("binary") => base64_decode(body)
                    .filter(|b| b.len() >= 16)
                    .map(|b| f64::from_le_bytes(b[8..16].try_into().expect("8 bytes"))),
                _ => body.split_whitespace().next().and_then(|w| w.parse().ok()),
            };
            time = Some(value.ok_or_else(|| err(start, "TimeValue", format!("cannot read '{body}'")))?);
        }
    }
    Ok(VtuSummary { points, cells, point_arrays, cell_arrays, time })
}

/// Summarises a `.vtu` file.
pub fn read_vtu_summary(path: &Path) -> Result<VtuSummary, IoError> {
    let text = read_text(path)?;
    parse_vtu_summary(path, &text)
}

// ----- the sink -----

/// One series of `.vtu` files and its `.pvd`.
struct Series {
    pvd: PathBuf,
    stem: String,
    entries: Vec<PvdEntry>,
    next: u64,
    resumed: bool,
}

impl Series {
    fn new(dir: &Path, stem: String) -> Self {
        Self { pvd: dir.join(format!("{stem}.pvd")), stem, entries: Vec::new(), next: 0, resumed: false }
    }

    /// For a run continued from a restart file: keeps the entries of an existing `.pvd`
    /// before `time`, and numbers new files after the last kept one.
    fn resume(&mut self, time: f64) -> Result<(), IoError> {
        if self.resumed {
            return Ok(());
        }
        self.resumed = true;
        if !self.pvd.exists() {
            return Ok(());
        }
        let prefix = format!("{}_", self.stem);
        self.entries = read_pvd(&self.pvd)?.into_iter().filter(|e| e.time < time).collect();
        self.next = self
            .entries
            .iter()
            .filter_map(|e| e.file.strip_prefix(&prefix)?.strip_suffix(".vtu")?.parse::<u64>().ok())
            .map(|n| n + 1)
            .max()
            .unwrap_or(self.entries.len() as u64);
        Ok(())
    }

    /// Writes one `.vtu` and rewrites the `.pvd`.
    fn save(&mut self, dir: &Path, time: f64, text: &str) -> Result<PathBuf, IoError> {
        let file = format!("{}_{}.vtu", self.stem, self.next);
        let path = dir.join(&file);
        write_atomic(&path, text.as_bytes())?;
        self.next += 1;
        self.entries.push(PvdEntry { time, file });
        write_atomic(&self.pvd, pvd_text(&self.entries).as_bytes())?;
        Ok(path)
    }
}

/// Writes ParaView files into a folder: `NAME_N.vtu` per saved step and `NAME.pvd`, and for
/// scenes with walls `NAME_walls_N.vtu` and `NAME_walls.pvd`. A walls file is written at the
/// first save and then only at saves where the walls have changed (moved, say): ParaView shows
/// at each time the last data set of a collection at or before it, so static walls are one
/// file. Implements the core's [`Output`] trait; combine it with [`crate::FileOutput`]
/// through `mercury_core::Outputs`.
///
/// A run continued from a restart file (`Simulation::is_restarted`) keeps the entries of an
/// existing `NAME.pvd` before its start time and adds to them.
///
/// ```no_run
/// # use mercury_core::{Simulation, NoHooks};
/// # use mercury_io::{FileSpec, VtkFormat, VtkOutput};
/// # let mut sim = Simulation::new("run");
/// let mut vtk = VtkOutput::new("out/run", "run", FileSpec::every(1000)).unwrap().with_format(VtkFormat::Binary);
/// sim.solve(&mut NoHooks, &mut vtk).unwrap();
/// ```
pub struct VtkOutput {
    dir: PathBuf,
    spec: FileSpec,
    writer: XmlWriter,
    frame: ParticleFrame,
    particles: Series,
    walls: Series,
    /// The walls (and view box) of the last walls file.
    last_walls: Option<(Vec<Wall>, DVec3, DVec3)>,
}

impl std::fmt::Debug for VtkOutput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VtkOutput")
            .field("dir", &self.dir)
            .field("name", &self.particles.stem)
            .field("spec", &self.spec)
            .field("format", &self.writer.format)
            .finish()
    }
}

impl VtkOutput {
    /// ParaView output into `dir` (created if missing) with file names `NAME_N.vtu`, saved as
    /// `spec` says (at the start of every step that is a multiple of `spec.save_count`, and
    /// at the end). ASCII unless [`VtkOutput::with_format`] says otherwise.
    pub fn new(dir: impl Into<PathBuf>, name: &str, spec: FileSpec) -> Result<Self, IoError> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| IoError::os("cannot create output folder", &dir, e))?;
        Ok(Self {
            particles: Series::new(&dir, name.to_string()),
            walls: Series::new(&dir, format!("{name}_walls")),
            dir,
            spec,
            writer: XmlWriter::new(VtkFormat::Ascii),
            frame: ParticleFrame::default(),
            last_walls: None,
        })
    }

    /// Sets the encoding of the data arrays (builder style).
    pub fn with_format(mut self, format: VtkFormat) -> Self {
        self.writer.format = format;
        self
    }

    /// The save schedule (with the last saved step).
    pub fn spec(&self) -> &FileSpec {
        &self.spec
    }

    /// Path of the particles' collection, `NAME.pvd`.
    pub fn pvd_path(&self) -> &Path {
        &self.particles.pvd
    }

    /// Path of the walls' collection, `NAME_walls.pvd` (written once the scene has walls).
    pub fn walls_pvd_path(&self) -> &Path {
        &self.walls.pvd
    }

    /// Writes the files of the current state now, whatever the schedule.
    pub fn save(&mut self, sim: &Simulation) -> Result<(), IoError> {
        if sim.is_restarted() {
            self.particles.resume(sim.time())?;
            self.walls.resume(sim.time())?;
        }
        self.frame.fill_from_sim(sim);
        self.frame.write(&mut self.writer);
        self.particles.save(&self.dir, sim.time(), &self.writer.out)?;
        let (lo, hi) = view_box(sim);
        let changed =
            self.last_walls.as_ref().is_none_or(|(w, a, b)| w.as_slice() != sim.walls() || *a != lo || *b != hi);
        if changed && (!sim.walls().is_empty() || self.last_walls.is_some() || !self.walls.entries.is_empty()) {
            write_walls(&mut self.writer, sim);
            self.walls.save(&self.dir, sim.time(), &self.writer.out)?;
            self.last_walls = Some((sim.walls().to_vec(), lo, hi));
        }
        self.spec.last_saved = Some(sim.steps());
        Ok(())
    }

    fn due(&self, nsteps: u64, event: OutputEvent) -> bool {
        self.spec.kind == FileKind::OneFile
            && self.spec.last_saved != Some(nsteps)
            && (event == OutputEvent::Final || nsteps.is_multiple_of(self.spec.save_count.max(1)))
    }
}

impl Output for VtkOutput {
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        if self.due(sim.steps(), event) {
            self.save(sim).map_err(|e| Box::new(e) as BoxError)?;
        }
        Ok(())
    }
}

/// Writes the records of a `.data` file (read with [`crate::read_data`]; `path` names it in
/// errors) as `NAME_N.vtu` files, one per record, and `NAME.pvd` into `dir` (created if
/// missing). Returns the path of the `.pvd`. Point arrays: `Radius`, `Velocity`,
/// `AngularVelocity`, `ID` (the row index) and `Xi` (the `info` column).
pub fn write_data_series(
    records: &[DataRecord],
    path: &Path,
    dir: &Path,
    name: &str,
    format: VtkFormat,
) -> Result<PathBuf, IoError> {
    if records.is_empty() {
        // An empty collection would open in ParaView as nothing at all.
        return Err(IoError::Format {
            path: path.to_path_buf(),
            line: 1,
            field: "records".into(),
            message: "no records to convert: no .pvd written".into(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| IoError::os("cannot create output folder", dir, e))?;
    let mut series = Series::new(dir, name.to_string());
    let mut writer = XmlWriter::new(format);
    let mut frame = ParticleFrame::default();
    for rec in records {
        frame.fill_from_data(rec, path)?;
        frame.write(&mut writer);
        series.save(dir, rec.time, &writer.out)?;
    }
    if records.is_empty() {
        write_atomic(&series.pvd, pvd_text(&[]).as_bytes())?;
    }
    Ok(series.pvd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (raw, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            let mut s = String::new();
            base64_encode(raw.as_bytes(), &mut s);
            assert_eq!(s, enc);
            assert_eq!(base64_decode(enc).unwrap(), raw.as_bytes());
        }
        assert_eq!(base64_decode("Zm9v!"), None);
    }

    #[test]
    fn binary_array_is_byte_count_then_values() {
        let mut w = XmlWriter::new(VtkFormat::Binary);
        w.array(0, "x", &Values::F64(&[1.5, -2.0]));
        let body = w.out.split('>').nth(1).unwrap().split('<').next().unwrap();
        let bytes = base64_decode(body).unwrap();
        assert_eq!(u64::from_le_bytes(bytes[..8].try_into().unwrap()), 16);
        assert_eq!(f64::from_le_bytes(bytes[8..16].try_into().unwrap()), 1.5);
        assert_eq!(f64::from_le_bytes(bytes[16..24].try_into().unwrap()), -2.0);
    }

    fn plane(n: DVec3, p: f64) -> InfiniteWall {
        InfiniteWall::new(n, p).unwrap()
    }

    #[test]
    fn an_axis_plane_cuts_a_box_in_a_rectangle() {
        let (lo, hi) = (DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0));
        let (t, v) = clip_plane_to_box(&plane(DVec3::NEG_Z, -1.0), lo, hi).unwrap();
        assert_eq!(t, VTK_POLYGON);
        assert_eq!(v.len(), 4);
        assert!(v.iter().all(|q| (q.z - 1.0).abs() < 1e-15));
        // In order around: consecutive vertices are joined by edges of the rectangle.
        for k in 0..4 {
            let d = v[(k + 1) % 4] - v[k];
            assert!((d.length() - 1.0).abs() < 1e-12 || (d.length() - 2.0).abs() < 1e-12, "{v:?}");
        }
        // A wall on a face of the box.
        let (_, v) = clip_plane_to_box(&plane(DVec3::X, 1.0), lo, hi).unwrap();
        assert_eq!(v.len(), 4);
        assert!(v.iter().all(|q| q.x == 1.0));
    }

    #[test]
    fn a_diagonal_plane_through_the_centre_of_a_cube_is_a_regular_hexagon() {
        let n = DVec3::ONE.normalize();
        let (t, v) = clip_plane_to_box(&plane(n, n.dot(DVec3::splat(0.5))), DVec3::ZERO, DVec3::ONE).unwrap();
        assert_eq!(t, VTK_POLYGON);
        assert_eq!(v.len(), 6);
        let side = (0.5f64).sqrt();
        for k in 0..6 {
            assert!(((v[(k + 1) % 6] - v[k]).length() - side).abs() < 1e-12, "{v:?}");
        }
    }

    #[test]
    fn a_plane_outside_the_box_gives_nothing_and_a_flat_box_gives_a_segment() {
        assert_eq!(clip_plane_to_box(&plane(DVec3::X, 2.0), DVec3::ZERO, DVec3::ONE), None);
        let (lo, hi) = (DVec3::ZERO, DVec3::new(0.01, 0.1, 0.0));
        let (t, v) = clip_plane_to_box(&plane(DVec3::NEG_Y, 0.0), lo, hi).unwrap();
        assert_eq!(t, VTK_LINE);
        let mut xs = [v[0].x, v[1].x];
        xs.sort_by(f64::total_cmp);
        assert_eq!(xs, [0.0, 0.01]);
        assert!(v.iter().all(|q| q.y == 0.0 && q.z == 0.0));
        // A tilted wall in 2D: the segment ends on the box edges.
        let w = plane(DVec3::new(1.0, 1.0, 0.0), 0.05);
        let (t, v) = clip_plane_to_box(&w, lo, hi).unwrap();
        assert_eq!(t, VTK_LINE);
        assert!(v.iter().all(|q| w.distance(*q).abs() < 1e-15 && q.x >= 0.0 && q.x <= 0.01));
    }

    #[test]
    fn attributes_and_tags_are_found() {
        let tag = "<DataSet timestep=\"0.5\" group=\"\" part='0' file=\"a&amp;b_1.vtu\"";
        assert_eq!(attribute(tag, "timestep"), Some("0.5"));
        assert_eq!(attribute(tag, "part"), Some("0"));
        assert_eq!(attribute(tag, "step"), None);
        let text = pvd_text(&[PvdEntry { time: 0.25, file: "a&b_1.vtu".into() }]);
        let back = parse_pvd(Path::new("x.pvd"), &text).unwrap();
        assert_eq!(back, vec![PvdEntry { time: 0.25, file: "a&b_1.vtu".into() }]);
        assert_eq!(tags("<DataSetX a=\"1\"><DataSet b=\"2\"/>", "DataSet").count(), 1);
    }
}
