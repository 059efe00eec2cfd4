//! Triangle-mesh walls (CAD geometry from STL / OBJ): one wall, one group of triangles.
//!
//! # Which contacts a sphere gets
//!
//! The distance from a sphere's centre `p` to the mesh surface has, in general, several local
//! minima (a sphere in a concave corner touches two or three faces); every local minimum
//! closer than the cut-off is one contact, and nothing else is. A local minimum lies
//!
//! - inside a face (the centre projects into the triangle): a *face contact*, normal the
//!   facet normal;
//! - inside an edge, when moving from the closest point `q` into any face that shares the
//!   edge does not bring `q` closer to `p` (`(p - q) . m_F <= 0`, `m_F` the unit direction in
//!   face `F` perpendicular to the edge and into `F`): an *edge contact*, normal `q - p`;
//! - at a vertex, when moving along every edge of every face at the vertex does not come
//!   closer (`(p - v) . u <= 0` for both edge directions `u` of each face there): a *vertex
//!   contact*.
//!
//! Each edge and vertex is examined once, as a feature of the mesh (not of a triangle), so a
//! seam shared by two triangles cannot contribute twice; an edge or vertex contact in a flat
//! region never passes the test (moving into the neighbouring face comes closer), so a flat
//! seam or vertex gives the one face contact an infinite wall gives. Where the test is
//! decided by rounding (the centre over a seam to 1e-16) two candidates for the same point
//! can both pass; contacts whose normals and distances agree within [`MESH_COINCIDENCE`] are
//! then one contact (faces before edges before vertices, lower index first), which is exact:
//! the same normal and distance is the same closest point. A convex edge gives the edge
//! contact of the closed form (distance to the edge line), a concave corner one contact per
//! face it touches.
//!
//! This is the rule of "one contact per distinct local closest point", not MercuryDPM's
//! (keep only the deepest contact of a wall group), which drops real contacts in concave
//! corners (a particle in a V groove of a hopper would feel one face only).
//!
//! # Sides
//!
//! A triangle's facet normal follows the right-hand order of its vertices and points to the
//! side particles live on (the CAD convention for the inside of a container). A one-sided mesh
//! acts only on centres in front of a face (`(p - a) . n > 0`); an edge or vertex contact
//! needs the centre in front of every face sharing the feature. A two-sided mesh acts on both
//! sides.
//!
//! # Motion and the broad phase
//!
//! The triangles are stored in the mesh's own (body) frame with a uniform grid of cells over
//! them; the pose (a rotation and a translation) maps them to the world. A query transforms
//! the centre into the body frame, visits the cells within the cut-off and transforms the
//! normals back, so a moving mesh never rebuilds its grid and its triangles never accumulate
//! rounding from the motion. A mesh at rest has the identity pose and skips the transform.

use std::sync::Arc;

use glam::{DQuat, DVec3};

use crate::error::GeometryError;
use crate::wall::WallContact;

/// Contacts of one sphere with one mesh whose unit normals differ by at most this and whose
/// distances differ by at most this times the cut-off are one contact (the same closest point
/// found as a face, an edge and a vertex when the centre is over a seam to rounding). As the
/// wall pass's `COINCIDENT_TOLERANCE`: rounding is ~1e-16; two real contacts that close would
/// be one surface point.
pub const MESH_COINCIDENCE: f64 = 1e-9;

/// Slack of the edge and vertex tests, relative to the distance: a feature is kept when
/// moving into a face brings the closest point nearer by at most this fraction (rounding),
/// and the coincidence rule then merges it with the face contact it duplicates.
const FEATURE_SLACK: f64 = 1e-12;

/// A triangle whose area is below this times its longest edge squared is degenerate (a
/// sliver with no defined normal).
const DEGENERATE_AREA: f64 = 1e-12;

/// Largest number of grid cells per triangle.
const CELLS_PER_TRIANGLE: usize = 4;

/// Per face: the corners, the unit normal, the three inward edge normals `n x (b - a)` (not
/// normalised; only their signs are used), and a bounding circle in the face's plane (centre
/// `c`, radius `rad`) that rules out most triangles of a query with one test.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Face {
    a: [DVec3; 3],
    n: DVec3,
    c: DVec3,
    rad: f64,
    m: [DVec3; 3],
}

/// Per edge: the end points (vertex ids, lower first), the direction `b - a` and `1 / |b -
/// a|^2`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Edge {
    v: [u32; 2],
    d: DVec3,
    inv_len2: f64,
}

/// A triangle-mesh wall: vertices and triangles (indices into the vertices, right-hand
/// order = facet normal towards the particles), in a body frame with a pose. The geometry is
/// shared (cloning a mesh, as output sinks do every record, copies a pointer).
#[derive(Debug, Clone)]
pub struct TriangleMesh {
    data: Arc<MeshData>,
    rotation: DQuat,
    translation: DVec3,
}

impl PartialEq for TriangleMesh {
    fn eq(&self, other: &Self) -> bool {
        self.rotation == other.rotation
            && self.translation == other.translation
            && (Arc::ptr_eq(&self.data, &other.data) || self.data == other.data)
    }
}

/// The body-frame geometry of a mesh and what is derived from it.
#[derive(Debug, Clone, PartialEq)]
struct MeshData {
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    two_sided: bool,
    // Derived (rebuilt deterministically from the above).
    faces: Vec<Face>,
    edges: Vec<Edge>,
    tri_edges: Vec<[u32; 3]>,
    /// CSR: faces of edge `e` are `edge_faces[edge_start[e]..edge_start[e + 1]]`, each with the
    /// unit direction in the face perpendicular to the edge, into the face.
    edge_start: Vec<u32>,
    edge_faces: Vec<(u32, DVec3)>,
    /// CSR: faces at vertex `v`, each with the unit directions of its two edges from `v`.
    vertex_start: Vec<u32>,
    vertex_faces: Vec<(u32, DVec3, DVec3)>,
    grid: Grid,
}

/// A uniform grid of cells over the body-frame bounding box; each cell lists the triangles
/// whose bounding box overlaps it.
#[derive(Debug, Clone, PartialEq)]
struct Grid {
    lo: DVec3,
    inv_h: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
    /// Per cell, the box of what it holds (its triangles' boxes cut to the cell): a flat
    /// floor's cells are flat, so a sphere resting on it reaches the few cells below it.
    content: Vec<(DVec3, DVec3)>,
}

/// Scratch space of mesh queries (reused so the wall pass does not allocate). Triangles,
/// edges and vertices met in a query are marked with the query's number, so each is examined
/// once without sorting (in the order the cells are visited, which is fixed).
#[derive(Debug, Clone, Default)]
pub struct MeshScratch {
    candidates: Vec<u32>,
    features: Vec<u32>,
    query: u32,
    seen_tri: Vec<u32>,
    seen_edge: Vec<u32>,
    seen_vertex: Vec<u32>,
    /// The contacts found by the last [`TriangleMesh::contacts`] call.
    pub contacts: Vec<WallContact>,
}

impl TriangleMesh {
    /// A mesh from vertices and triangles (vertex indices, right-hand order towards the
    /// particles). Vertices at exactly equal positions are merged (STL files repeat each
    /// vertex per triangle), so triangles sharing them are neighbours.
    ///
    /// Errors (`Invalid`, field `triangles[k]` or `vertices[k]`): no triangles, a vertex
    /// index out of range, a non-finite vertex, a degenerate triangle (two equal vertices or
    /// area below 1e-12 of its longest edge squared).
    pub fn new(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>, two_sided: bool) -> Result<Self, GeometryError> {
        Self::with_pose(vertices, triangles, two_sided, DQuat::IDENTITY, DVec3::ZERO)
    }

    /// A mesh from triangles given by their corners (an STL file's facets).
    pub fn from_triangles(corners: &[[DVec3; 3]], two_sided: bool) -> Result<Self, GeometryError> {
        let vertices: Vec<DVec3> = corners.iter().flatten().copied().collect();
        let triangles = (0..corners.len() as u32).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
        Self::new(vertices, triangles, two_sided)
    }

    /// A mesh with body-frame vertices and a pose (world = rotation * body + translation):
    /// what a restart file stores. Errors as [`new`](Self::new), and `rotation` (not a
    /// finite unit quaternion) or `translation` (not finite).
    pub fn with_pose(
        vertices: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
        two_sided: bool,
        rotation: DQuat,
        translation: DVec3,
    ) -> Result<Self, GeometryError> {
        if triangles.is_empty() {
            return Err(GeometryError::invalid("triangles", "a mesh needs at least one triangle"));
        }
        if !(rotation.is_finite() && (rotation.length() - 1.0).abs() < 1e-12) {
            return Err(GeometryError::invalid("rotation", format!("expected a unit quaternion, got {rotation}")));
        }
        crate::error::check_finite3("translation", translation)?;
        for (k, v) in vertices.iter().enumerate() {
            if !v.is_finite() {
                return Err(GeometryError::invalid(
                    format!("vertices[{k}]"),
                    format!("must be finite, got ({}, {}, {})", v.x, v.y, v.z),
                ));
            }
        }
        // Merge equal vertices (keeping the first occurrence's order) and renumber.
        let mut order: Vec<u32> = (0..vertices.len() as u32).collect();
        let key = |v: DVec3| [v.x, v.y, v.z].map(|c| (c + 0.0).to_bits());
        order.sort_by_key(|&i| (key(vertices[i as usize]), i));
        let mut first_of = vec![0u32; vertices.len()];
        let mut k = 0;
        while k < order.len() {
            let mut e = k;
            while e < order.len() && key(vertices[order[e] as usize]) == key(vertices[order[k] as usize]) {
                first_of[order[e] as usize] = order[k];
                e += 1;
            }
            k = e;
        }
        let mut new_index = vec![u32::MAX; vertices.len()];
        let mut merged = Vec::new();
        for (i, &f) in first_of.iter().enumerate() {
            if f as usize == i {
                new_index[i] = merged.len() as u32;
                merged.push(vertices[i]);
            }
        }
        let mut tris = Vec::with_capacity(triangles.len());
        for (t, tri) in triangles.iter().enumerate() {
            let mut out = [0u32; 3];
            for (c, &i) in tri.iter().enumerate() {
                if i as usize >= vertices.len() {
                    return Err(GeometryError::invalid(
                        format!("triangles[{t}]"),
                        format!("vertex index {i} out of range (there are {} vertices)", vertices.len()),
                    ));
                }
                out[c] = new_index[first_of[i as usize] as usize];
            }
            tris.push(out);
        }
        let mut data = MeshData {
            vertices: merged,
            triangles: tris,
            two_sided,
            faces: Vec::new(),
            edges: Vec::new(),
            tri_edges: Vec::new(),
            edge_start: Vec::new(),
            edge_faces: Vec::new(),
            vertex_start: Vec::new(),
            vertex_faces: Vec::new(),
            grid: Grid {
                lo: DVec3::ZERO,
                inv_h: 0.0,
                dims: [0; 3],
                start: Vec::new(),
                items: Vec::new(),
                content: Vec::new(),
            },
        };
        data.derive()?;
        Ok(Self { data: Arc::new(data), rotation, translation })
    }

    /// The body-frame vertices (merged).
    pub fn vertices(&self) -> &[DVec3] {
        &self.data.vertices
    }

    /// The triangles (indices into [`vertices`](Self::vertices)).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.data.triangles
    }

    /// Whether particles on both sides are touched.
    pub fn two_sided(&self) -> bool {
        self.data.two_sided
    }

    /// The rotation of the pose (world = rotation * body + translation).
    pub fn rotation(&self) -> DQuat {
        self.rotation
    }

    /// The translation of the pose.
    pub fn translation(&self) -> DVec3 {
        self.translation
    }

    /// Number of edges (distinct vertex pairs).
    pub fn edge_count(&self) -> usize {
        self.data.edges.len()
    }

    fn identity(&self) -> bool {
        self.rotation == DQuat::IDENTITY && self.translation == DVec3::ZERO
    }

    /// A body-frame point in the world.
    #[inline]
    pub fn to_world(&self, p: DVec3) -> DVec3 {
        if self.identity() { p } else { self.rotation * p + self.translation }
    }

    /// The world-frame corners of triangle `t`.
    pub fn world_triangle(&self, t: usize) -> [DVec3; 3] {
        self.data.triangles[t].map(|i| self.to_world(self.data.vertices[i as usize]))
    }

    /// The world-frame unit facet normal of triangle `t` (towards the particle side).
    pub fn world_normal(&self, t: usize) -> DVec3 {
        let n = self.data.faces[t].n;
        if self.identity() { n } else { self.rotation * n }
    }

    /// Moves the mesh by `displacement`.
    pub fn translate(&mut self, displacement: DVec3) {
        self.translation += displacement;
    }

    /// Rotates the mesh by the unit quaternion `rotation` about `pivot`.
    pub fn rotate(&mut self, rotation: DQuat, pivot: DVec3) {
        self.rotation = (rotation * self.rotation).normalize();
        self.translation = pivot + rotation * (self.translation - pivot);
    }

    /// Every contact of the sphere centred at `point` closer than `cutoff` (see the module
    /// documentation), into `scratch.contacts`, in a fixed order.
    pub fn contacts(&self, point: DVec3, cutoff: f64, scratch: &mut MeshScratch) {
        scratch.contacts.clear();
        let identity = self.identity();
        let p = if identity { point } else { self.rotation.inverse() * (point - self.translation) };
        // A new query number (marks of earlier queries, of any mesh, then differ from it).
        scratch.query = scratch.query.wrapping_add(1);
        if scratch.query == 0 {
            scratch.seen_tri.iter_mut().for_each(|x| *x = 0);
            scratch.seen_edge.iter_mut().for_each(|x| *x = 0);
            scratch.seen_vertex.iter_mut().for_each(|x| *x = 0);
            scratch.query = 1;
        }
        let q = scratch.query;
        let d = &self.data;
        for (v, n) in [
            (&mut scratch.seen_tri, d.faces.len()),
            (&mut scratch.seen_edge, d.edges.len()),
            (&mut scratch.seen_vertex, d.vertices.len()),
        ] {
            if v.len() < n {
                v.resize(n, 0);
            }
        }
        let mut cand = std::mem::take(&mut scratch.candidates);
        self.data.grid.candidates(p, cutoff, self.data.faces.len(), &mut cand, &mut scratch.seen_tri, q);
        let out = &mut scratch.contacts;
        // Faces. Only triangles whose plane is within the cut-off (on the particle side, for a
        // one-sided mesh) can have a face, edge or vertex that close: the others are dropped
        // from the candidates (a feature shared with a dropped back-facing face fails the
        // facing test anyway).
        let mut near = 0;
        for k in 0..cand.len() {
            let t = cand[k];
            let f = &self.data.faces[t as usize];
            let s = (p - f.a[0]).dot(f.n);
            let (dist, normal) = if s >= 0.0 {
                (s, -f.n)
            } else if self.data.two_sided {
                (-s, f.n)
            } else {
                continue;
            };
            if dist >= cutoff {
                continue;
            }
            // No point of the triangle within the cut-off: the projection of the centre is
            // farther from the bounding circle than sqrt(cutoff^2 - s^2).
            let reach = (cutoff * cutoff - s * s).max(0.0).sqrt() + f.rad;
            if (p - f.n * s - f.c).length_squared() >= reach * reach {
                continue;
            }
            cand[near] = t;
            near += 1;
            if dist > 0.0 && (0..3).all(|k| (p - f.a[k]).dot(f.m[k]) >= 0.0) {
                out.push(WallContact { distance: dist, normal });
            }
        }
        cand.truncate(near);
        // Edges, each once.
        let mut feats = std::mem::take(&mut scratch.features);
        feats.clear();
        for &t in &cand {
            for e in self.data.tri_edges[t as usize] {
                let mark = &mut scratch.seen_edge[e as usize];
                if *mark != q {
                    *mark = q;
                    feats.push(e);
                }
            }
        }
        for &e in &feats {
            let edge = &self.data.edges[e as usize];
            let a = self.data.vertices[edge.v[0] as usize];
            let t = (p - a).dot(edge.d) * edge.inv_len2;
            if !(t > 0.0 && t < 1.0) {
                continue;
            }
            let q = a + edge.d * t;
            let r = p - q;
            let dist = r.length();
            if !(dist < cutoff && dist > 0.0) {
                continue;
            }
            let adj = &self.data.edge_faces
                [self.data.edge_start[e as usize] as usize..self.data.edge_start[e as usize + 1] as usize];
            let slack = FEATURE_SLACK * dist;
            if adj.iter().all(|&(f, m)| r.dot(m) <= slack && self.facing(f, p)) {
                out.push(WallContact { distance: dist, normal: -r / dist });
            }
        }
        // Vertices, each once.
        feats.clear();
        for &t in &cand {
            for i in self.data.triangles[t as usize] {
                let mark = &mut scratch.seen_vertex[i as usize];
                if *mark != q {
                    *mark = q;
                    feats.push(i);
                }
            }
        }
        for &i in &feats {
            let r = p - self.data.vertices[i as usize];
            let dist = r.length();
            if !(dist < cutoff && dist > 0.0) {
                continue;
            }
            let adj = &self.data.vertex_faces
                [self.data.vertex_start[i as usize] as usize..self.data.vertex_start[i as usize + 1] as usize];
            let slack = FEATURE_SLACK * dist;
            if adj.iter().all(|&(f, u1, u2)| r.dot(u1) <= slack && r.dot(u2) <= slack && self.facing(f, p)) {
                out.push(WallContact { distance: dist, normal: -r / dist });
            }
        }
        scratch.candidates = cand;
        scratch.features = feats;
        // Coincident candidates (one point found twice at a seam, to rounding): keep the first.
        if out.len() > 1 {
            let (tol_d, tol_n2) = (MESH_COINCIDENCE * cutoff, MESH_COINCIDENCE * MESH_COINCIDENCE);
            let mut kept = 0;
            for k in 0..out.len() {
                let c = out[k];
                let dup = out[..kept].iter().any(|o| {
                    (o.distance - c.distance).abs() <= tol_d && (o.normal - c.normal).length_squared() <= tol_n2
                });
                if !dup {
                    out[kept] = c;
                    kept += 1;
                }
            }
            out.truncate(kept);
        }
        if !identity {
            for c in out.iter_mut() {
                c.normal = self.rotation * c.normal;
            }
        }
    }

    /// Whether the body-frame point `p` is on the particle side of face `f` (always, for a
    /// two-sided mesh).
    #[inline]
    fn facing(&self, f: u32, p: DVec3) -> bool {
        self.data.two_sided || {
            let f = &self.data.faces[f as usize];
            (p - f.a[0]).dot(f.n) >= 0.0
        }
    }

    /// The deepest contact closer than `cutoff` (MercuryDPM's choice for a wall group; used
    /// where one distance is asked for: restart normals, insertion overlap tests, pictures).
    pub fn contact(&self, point: DVec3, cutoff: f64) -> Option<WallContact> {
        self.with_contacts(point, cutoff, |c| c.iter().copied().min_by(|a, b| a.distance.total_cmp(&b.distance)))
    }

    /// Runs `f` on the contacts of the sphere at `point` (a query with a per-thread scratch,
    /// for callers outside the wall pass).
    pub fn with_contacts<T>(&self, point: DVec3, cutoff: f64, f: impl FnOnce(&[WallContact]) -> T) -> T {
        thread_local! {
            static SCRATCH: std::cell::RefCell<MeshScratch> = std::cell::RefCell::new(MeshScratch::default());
        }
        SCRATCH.with(|s| match s.try_borrow_mut() {
            Ok(mut s) => {
                self.contacts(point, cutoff, &mut s);
                f(&s.contacts)
            }
            // Re-entered from `f` (never in this crate): a scratch of its own.
            Err(_) => {
                let mut own = MeshScratch::default();
                self.contacts(point, cutoff, &mut own);
                f(&own.contacts)
            }
        })
    }

    /// The world-frame triangles as polygons, wound counter-clockwise seen from the particle
    /// side.
    pub fn surface_polygons(&self) -> Vec<Vec<DVec3>> {
        (0..self.data.triangles.len()).map(|t| self.world_triangle(t).to_vec()).collect()
    }

    /// World-frame bounding box of the vertices.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for v in &self.data.vertices {
            let w = self.to_world(*v);
            lo = lo.min(w);
            hi = hi.max(w);
        }
        (lo, hi)
    }
}

impl MeshData {
    fn derive(&mut self) -> Result<(), GeometryError> {
        let v = &self.vertices;
        let mut faces = Vec::with_capacity(self.triangles.len());
        for (t, tri) in self.triangles.iter().enumerate() {
            let p = tri.map(|i| v[i as usize]);
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                return Err(GeometryError::invalid(
                    format!("triangles[{t}]"),
                    format!("degenerate: two corners coincide at {}", fmt_points(&p)),
                ));
            }
            let cross = (p[1] - p[0]).cross(p[2] - p[0]);
            let longest =
                (p[1] - p[0]).length_squared().max((p[2] - p[1]).length_squared()).max((p[0] - p[2]).length_squared());
            let area2 = cross.length();
            // NaN-safe: a non-finite area is degenerate too.
            if area2.is_nan() || area2 <= DEGENERATE_AREA * longest {
                return Err(GeometryError::invalid(
                    format!("triangles[{t}]"),
                    format!("degenerate: corners {} are (nearly) on one line, no facet normal", fmt_points(&p)),
                ));
            }
            let n = cross / area2;
            let m = [0, 1, 2].map(|k| n.cross(p[(k + 1) % 3] - p[k]));
            let c = (p[0] + p[1] + p[2]) / 3.0;
            // Slightly larger than the farthest corner: the test must never drop a triangle.
            let rad = p.iter().map(|x| (*x - c).length()).fold(0.0, f64::max) * (1.0 + 1e-12);
            faces.push(Face { a: p, n, c, rad, m });
        }
        // Edges: (lo, hi) vertex pairs, numbered in sorted order.
        let mut all: Vec<([u32; 2], u32, u8)> = Vec::with_capacity(3 * self.triangles.len());
        for (t, tri) in self.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                all.push(([a.min(b), a.max(b)], t as u32, k as u8));
            }
        }
        all.sort_unstable();
        let mut edges = Vec::new();
        let mut tri_edges = vec![[0u32; 3]; self.triangles.len()];
        let mut edge_start = vec![0u32];
        let mut edge_faces = Vec::with_capacity(all.len());
        let mut k = 0;
        while k < all.len() {
            let key = all[k].0;
            let (a, b) = (v[key[0] as usize], v[key[1] as usize]);
            let d = b - a;
            let id = edges.len() as u32;
            edges.push(Edge { v: key, d, inv_len2: 1.0 / d.length_squared() });
            while k < all.len() && all[k].0 == key {
                let (t, c) = (all[k].1, all[k].2 as usize);
                tri_edges[t as usize][c] = id;
                let f = &faces[t as usize];
                // Into the face, perpendicular to the edge: the direction of the inward edge
                // normal (n x (b - a) for the face's own order).
                edge_faces.push((t, f.m[c].normalize()));
                k += 1;
            }
            edge_start.push(edge_faces.len() as u32);
        }
        // Faces at each vertex, with their two edge directions from it.
        let mut at: Vec<(u32, u32, u8)> = Vec::with_capacity(3 * self.triangles.len());
        for (t, tri) in self.triangles.iter().enumerate() {
            for (c, &i) in tri.iter().enumerate() {
                at.push((i, t as u32, c as u8));
            }
        }
        at.sort_unstable();
        let mut vertex_start = vec![0u32; v.len() + 1];
        let mut vertex_faces = Vec::with_capacity(at.len());
        for &(i, t, c) in &at {
            let tri = self.triangles[t as usize];
            let (c, p) = (c as usize, v[i as usize]);
            let u1 = (v[tri[(c + 1) % 3] as usize] - p).normalize();
            let u2 = (v[tri[(c + 2) % 3] as usize] - p).normalize();
            vertex_faces.push((t, u1, u2));
            vertex_start[i as usize + 1] += 1;
        }
        for i in 0..v.len() {
            vertex_start[i + 1] += vertex_start[i];
        }
        self.grid = Grid::build(&faces);
        self.faces = faces;
        self.edges = edges;
        self.tri_edges = tri_edges;
        self.edge_start = edge_start;
        self.edge_faces = edge_faces;
        self.vertex_start = vertex_start;
        self.vertex_faces = vertex_faces;
        Ok(())
    }
}

fn fmt_points(p: &[DVec3; 3]) -> String {
    let v = |x: DVec3| mercury_fmt::vector(&[x.x, x.y, x.z]);
    format!("{}, {}, {}", v(p[0]), v(p[1]), v(p[2]))
}

impl Grid {
    fn build(faces: &[Face]) -> Self {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut size = 0.0;
        for f in faces {
            let (a, b) = (f.a[0].min(f.a[1]).min(f.a[2]), f.a[0].max(f.a[1]).max(f.a[2]));
            lo = lo.min(a);
            hi = hi.max(b);
            size += (b - a).max_element();
        }
        let extent = (hi - lo).max(DVec3::splat(1e-300));
        // Cells about the size of a triangle, at most CELLS_PER_TRIANGLE per triangle.
        let mut h = (size / faces.len() as f64).max(extent.max_element() * 1e-6);
        let cells = |h: f64| (0..3).map(|a| ((extent[a] / h).ceil() as usize).max(1)).product::<usize>();
        while cells(h) > CELLS_PER_TRIANGLE * faces.len() + 8 {
            h *= 1.25;
        }
        let dims = [0, 1, 2].map(|a| ((extent[a] / h).ceil() as usize).max(1));
        let inv_h = 1.0 / h;
        let cell_of =
            |x: DVec3| [0, 1, 2].map(|a| (((x[a] - lo[a]) * inv_h).floor().max(0.0) as usize).min(dims[a] - 1));
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for (t, f) in faces.iter().enumerate() {
            let (a, b) = (cell_of(f.a[0].min(f.a[1]).min(f.a[2])), cell_of(f.a[0].max(f.a[1]).max(f.a[2])));
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    for z in a[2]..=b[2] {
                        pairs.push((((x * dims[1] + y) * dims[2] + z) as u32, t as u32));
                    }
                }
            }
        }
        pairs.sort_unstable();
        let n = dims[0] * dims[1] * dims[2];
        let mut start = vec![0u32; n + 1];
        for &(c, _) in &pairs {
            start[c as usize + 1] += 1;
        }
        for c in 0..n {
            start[c + 1] += start[c];
        }
        let mut content = vec![(DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)); n];
        for &(c, t) in &pairs {
            let f = &faces[t as usize];
            let (a, b) = (f.a[0].min(f.a[1]).min(f.a[2]), f.a[0].max(f.a[1]).max(f.a[2]));
            let c = c as usize;
            let idx = [c / (dims[1] * dims[2]), (c / dims[2]) % dims[1], c % dims[2]];
            let cell_lo = DVec3::new(lo.x + idx[0] as f64 * h, lo.y + idx[1] as f64 * h, lo.z + idx[2] as f64 * h);
            // The cell's bounds grown by a hair, so rounding never cuts a triangle off.
            let pad = 1e-9 * h;
            let (cl, ch) = (cell_lo - DVec3::splat(pad), cell_lo + DVec3::splat(h + pad));
            let (x0, x1) = (a.max(cl), b.min(ch));
            let e = &mut content[c];
            e.0 = e.0.min(x0);
            e.1 = e.1.max(x1);
        }
        Self { lo, inv_h, dims, start, items: pairs.into_iter().map(|p| p.1).collect(), content }
    }

    /// The triangles in the cells the sphere `(p, cutoff)` reaches (every triangle when its
    /// box spans more cells than there are triangles), each once (marked `q` in `seen`), in
    /// cell order.
    fn candidates(&self, p: DVec3, cutoff: f64, n_faces: usize, out: &mut Vec<u32>, seen: &mut [u32], q: u32) {
        out.clear();
        let dims = self.dims;
        let mut range = [(0usize, 0usize); 3];
        let mut visits = 1.0f64;
        for a in 0..3 {
            let lo = ((p[a] - cutoff - self.lo[a]) * self.inv_h).floor();
            let hi = ((p[a] + cutoff - self.lo[a]) * self.inv_h).floor();
            if !(hi >= 0.0 && lo < dims[a] as f64) {
                // NaN or outside the grid: no triangle is that close.
                if !(lo.is_nan() || hi.is_nan()) {
                    return;
                }
                return;
            }
            let (l, h) = (lo.max(0.0) as usize, (hi as usize).min(dims[a] - 1));
            range[a] = (l, h);
            visits *= (h - l + 1) as f64;
        }
        if visits > n_faces as f64 {
            out.extend(0..n_faces as u32);
            return;
        }
        // Only the cells whose content the sphere of radius `cutoff` reaches: the triangles lie
        // on a surface, so of a box of cells around a sphere much larger than the cells only
        // those along the surface near its closest point are visited.
        let c2 = cutoff * cutoff;
        for x in range[0].0..=range[0].1 {
            for y in range[1].0..=range[1].1 {
                let row = (x * dims[1] + y) * dims[2];
                for z in range[2].0..=range[2].1 {
                    let cell = row + z;
                    let (s, e) = (self.start[cell] as usize, self.start[cell + 1] as usize);
                    if s == e {
                        continue;
                    }
                    let (lo, hi) = self.content[cell];
                    let gap = (lo - p).max(p - hi).max(DVec3::ZERO);
                    if gap.length_squared() >= c2 {
                        continue;
                    }
                    for &t in &self.items[s..e] {
                        let mark = &mut seen[t as usize];
                        if *mark != q {
                            *mark = q;
                            out.push(t);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(two_sided: bool) -> TriangleMesh {
        // The unit square in z = 0, normal +z, split along its diagonal.
        let v = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        TriangleMesh::new(v, vec![[0, 1, 2], [0, 2, 3]], two_sided).unwrap()
    }

    #[test]
    fn face_seam_and_vertex_of_a_flat_square_give_one_contact() {
        let m = square(false);
        let mut s = MeshScratch::default();
        for p in
            [DVec3::new(0.3, 0.1, 0.4), DVec3::new(0.5, 0.5, 0.4), DVec3::new(0.0, 0.0, 0.4), DVec3::new(0.7, 0.7, 0.4)]
        {
            m.contacts(p, 0.5, &mut s);
            assert_eq!(s.contacts.len(), 1, "{p}: {:?}", s.contacts);
            let c = s.contacts[0];
            assert!((c.distance - 0.4).abs() < 1e-15 && (c.normal - DVec3::NEG_Z).length() < 1e-15, "{c:?}");
        }
        // Behind a one-sided mesh: nothing; two-sided: the mirror contact.
        m.contacts(DVec3::new(0.3, 0.1, -0.4), 0.5, &mut s);
        assert!(s.contacts.is_empty());
        square(true).contacts(DVec3::new(0.3, 0.1, -0.4), 0.5, &mut s);
        assert_eq!(s.contacts, vec![WallContact { distance: 0.4, normal: DVec3::Z }]);
    }

    #[test]
    fn outside_an_edge_and_a_corner_the_feature_is_touched() {
        let m = square(false);
        let mut s = MeshScratch::default();
        // Beyond the edge y = 0: distance to the edge line.
        m.contacts(DVec3::new(0.5, -0.3, 0.4), 1.0, &mut s);
        assert_eq!(s.contacts.len(), 1);
        assert!((s.contacts[0].distance - 0.5).abs() < 1e-15);
        assert!((s.contacts[0].normal - DVec3::new(0.0, 0.6, -0.8)).length() < 1e-15);
        // Beyond the corner (1, 1, 0).
        m.contacts(DVec3::new(1.2, 1.1, 0.2), 1.0, &mut s);
        assert_eq!(s.contacts.len(), 1);
        assert!((s.contacts[0].distance - 0.3).abs() < 1e-15);
    }

    #[test]
    fn a_concave_corner_gives_one_contact_per_face() {
        // Floor z = 0 (normal +z) and wall x = 0 (normal +x) meeting along the y axis.
        let v = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y, DVec3::Z, DVec3::new(0.0, 1.0, 1.0)];
        let m = TriangleMesh::new(v, vec![[0, 1, 2], [0, 2, 3], [0, 3, 5], [0, 5, 4]], false).unwrap();
        let mut s = MeshScratch::default();
        m.contacts(DVec3::new(0.2, 0.5, 0.3), 0.5, &mut s);
        let mut d: Vec<f64> = s.contacts.iter().map(|c| c.distance).collect();
        d.sort_by(f64::total_cmp);
        assert_eq!(s.contacts.len(), 2, "{:?}", s.contacts);
        assert!((d[0] - 0.2).abs() < 1e-15 && (d[1] - 0.3).abs() < 1e-15);
    }

    #[test]
    fn degenerate_and_out_of_range_triangles_are_named() {
        let v = vec![DVec3::ZERO, DVec3::X, DVec3::new(2.0, 0.0, 0.0), DVec3::Y];
        let e = TriangleMesh::new(v.clone(), vec![[0, 1, 3], [0, 1, 2]], false).unwrap_err();
        assert!(matches!(&e, GeometryError::Invalid { field, .. } if field == "triangles[1]"), "{e}");
        let e = TriangleMesh::new(v.clone(), vec![[0, 1, 7]], false).unwrap_err();
        assert!(e.to_string().contains("triangles[0]") && e.to_string().contains("out of range"), "{e}");
        let e = TriangleMesh::new(v, vec![[0, 1, 1]], false).unwrap_err();
        assert!(e.to_string().contains("coincide"), "{e}");
        assert!(TriangleMesh::new(vec![], vec![], false).is_err());
    }

    #[test]
    fn a_posed_mesh_answers_as_the_moved_one() {
        let mut m = square(false);
        let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let pivot = DVec3::new(0.3, -0.2, 0.5);
        m.rotate(q, pivot);
        m.translate(DVec3::new(0.1, 0.2, 0.3));
        let p_body = DVec3::new(0.3, 0.6, 0.25);
        let p = m.to_world(p_body);
        let c = m.contact(p, 0.5).unwrap();
        assert!((c.distance - 0.25).abs() < 1e-14);
        assert!((c.normal - q * DVec3::NEG_Z).length() < 1e-14);
    }
}
