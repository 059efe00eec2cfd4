//! Triangle meshes from CAD files: binary and ASCII STL (`stl_io`) and Wavefront OBJ
//! (`tobj`), with a transform (scale, then rotate about the origin, then translate) into a
//! [`TriangleMesh`] wall shape.
//!
//! A triangle's facet normal is taken from the right-hand order of its vertices (the CAD
//! convention, and what STL's own normal field is meant to repeat; that field is often zero or
//! stale in exported files, so it is not used). Every error names the file and, where it
//! concerns one, the triangle (0-based, in file order; OBJ triangles after fan triangulation of
//! each face, counted over all objects of the file).

use std::path::Path;

use glam::{DQuat, DVec3};
use mercury_core::geometry::{GeometryError, TriangleMesh};

use crate::IoError;

/// Scale, rotation and translation applied to a mesh file's coordinates:
/// `world = rotate * (scale * file) + translate`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshTransform {
    /// Uniform scale (> 0; 0.001 turns millimetres into metres).
    pub scale: f64,
    /// Rotation about the origin (a unit quaternion).
    pub rotate: DQuat,
    /// Translation.
    pub translate: DVec3,
}

impl Default for MeshTransform {
    fn default() -> Self {
        Self { scale: 1.0, rotate: DQuat::IDENTITY, translate: DVec3::ZERO }
    }
}

impl MeshTransform {
    /// The transformed point.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        let s = p * self.scale;
        let r = if self.rotate == DQuat::IDENTITY { s } else { self.rotate * s };
        r + self.translate
    }
}

/// The file formats mesh walls read, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// `.stl`, binary or ASCII (told apart by content).
    Stl,
    /// `.obj`, Wavefront OBJ (faces with more than three corners are fanned into triangles).
    Obj,
}

impl MeshFormat {
    /// The format of `path` from its extension (case-insensitive), or an error naming it.
    pub fn of(path: &Path) -> Result<Self, IoError> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("stl") => Ok(Self::Stl),
            Some("obj") => Ok(Self::Obj),
            _ => Err(mesh_err(path, "unknown mesh format: expected a file ending in .stl (binary or ASCII) or .obj")),
        }
    }
}

fn mesh_err(path: &Path, message: impl Into<String>) -> IoError {
    IoError::Mesh { path: path.to_path_buf(), message: message.into() }
}

/// The triangles of a mesh file as corner triples, in file coordinates.
pub fn read_mesh_triangles(path: &Path) -> Result<Vec<[DVec3; 3]>, IoError> {
    match MeshFormat::of(path)? {
        MeshFormat::Stl => read_stl(path),
        MeshFormat::Obj => read_obj(path),
    }
}

/// Reads a mesh file and transforms it into a mesh wall shape. Errors name the file and, for a
/// broken or degenerate triangle, its index.
pub fn read_mesh(path: &Path, transform: &MeshTransform, two_sided: bool) -> Result<TriangleMesh, IoError> {
    if !(transform.scale.is_finite() && transform.scale > 0.0) {
        return Err(mesh_err(path, format!("scale must be a finite number > 0, got {}", transform.scale)));
    }
    let tris = read_mesh_triangles(path)?;
    if tris.is_empty() {
        return Err(mesh_err(path, "the file holds no triangles"));
    }
    let moved: Vec<[DVec3; 3]> = tris.iter().map(|t| t.map(|p| transform.apply(p))).collect();
    TriangleMesh::from_triangles(&moved, two_sided).map_err(|e| match e {
        GeometryError::Invalid { field, reason } => {
            let which = field.strip_prefix("triangles[").and_then(|f| f.strip_suffix(']'));
            match which {
                Some(k) => mesh_err(path, format!("triangle {k}: {reason}")),
                None => mesh_err(path, format!("{field}: {reason}")),
            }
        }
        e => mesh_err(path, e.to_string()),
    })
}

fn read_stl(path: &Path) -> Result<Vec<[DVec3; 3]>, IoError> {
    let file = std::fs::File::open(path).map_err(|e| IoError::os("cannot read", path, e))?;
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut reader = std::io::BufReader::new(file);
    let iter = stl_io::create_stl_reader(&mut reader).map_err(|e| {
        mesh_err(path, format!("not a readable STL file (neither ASCII 'solid ... endsolid' nor binary): {e}"))
    })?;
    let mut out = Vec::new();
    for (k, t) in iter.enumerate() {
        let t = t.map_err(|e| mesh_err(path, format!("triangle {k}: {e} (a truncated or malformed file?)")))?;
        let c = t.vertices.map(|v| DVec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2])));
        if !c.iter().all(|p| p.is_finite()) {
            return Err(mesh_err(path, format!("triangle {k}: a corner is not finite")));
        }
        out.push(c);
    }
    // A binary file says how many triangles follow (bytes 80..84); stl_io stops at the end of
    // the data, so a file cut short is caught here.
    if len >= 84 && out.len() as u64 * 50 + 84 != len && is_binary_stl(path) {
        return Err(mesh_err(
            path,
            format!("binary STL of {len} bytes holds {} whole triangles: truncated or padded", out.len()),
        ));
    }
    Ok(out)
}

/// Whether the file does not start with `solid` followed by an ASCII facet (the test stl_io
/// applies).
fn is_binary_stl(path: &Path) -> bool {
    let Ok(text) = std::fs::read(path) else { return true };
    let head = &text[..text.len().min(512)];
    !(head.starts_with(b"solid") && head.windows(5).any(|w| w == b"facet" || w == b"endso"))
}

fn read_obj(path: &Path) -> Result<Vec<[DVec3; 3]>, IoError> {
    let opts = tobj::LoadOptions { triangulate: true, single_index: false, ignore_points: true, ignore_lines: true };
    let file = std::fs::File::open(path).map_err(|e| IoError::os("cannot read", path, e))?;
    let mut reader = std::io::BufReader::new(file);
    // Materials are not used: a missing .mtl file must not fail the geometry.
    let (models, _) = tobj::load_obj_buf(&mut reader, &opts, |_| Ok(Default::default()))
        .map_err(|e| mesh_err(path, format!("not a readable OBJ file: {e}")))?;
    let mut out = Vec::new();
    for m in &models {
        let pos = &m.mesh.positions;
        let idx = &m.mesh.indices;
        if idx.len() % 3 != 0 {
            return Err(mesh_err(path, format!("object '{}': faces are not triangles after triangulation", m.name)));
        }
        for c in idx.chunks_exact(3) {
            let k = out.len();
            let mut tri = [DVec3::ZERO; 3];
            for (corner, &i) in tri.iter_mut().zip(c) {
                let i = i as usize;
                let Some(p) = pos.get(3 * i..3 * i + 3) else {
                    return Err(mesh_err(
                        path,
                        format!(
                            "triangle {k} (object '{}'): vertex {} does not exist ({} vertices)",
                            m.name,
                            i + 1,
                            pos.len() / 3
                        ),
                    ));
                };
                *corner = DVec3::new(p[0], p[1], p[2]);
                if !corner.is_finite() {
                    return Err(mesh_err(path, format!("triangle {k}: a corner is not finite")));
                }
            }
            out.push(tri);
        }
    }
    Ok(out)
}

/// Writes triangles as an ASCII STL file (for tests and generated example geometry).
pub fn write_ascii_stl(path: &Path, name: &str, triangles: &[[DVec3; 3]]) -> Result<(), IoError> {
    use std::fmt::Write as _;
    let mut s = format!("solid {name}\n");
    for t in triangles {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        let _ = writeln!(s, "  facet normal {:e} {:e} {:e}\n    outer loop", n.x, n.y, n.z);
        for p in t {
            let _ = writeln!(s, "      vertex {:e} {:e} {:e}", p.x, p.y, p.z);
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    let _ = writeln!(s, "endsolid {name}");
    crate::output::write_atomic(path, s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("mercury-mesh-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    const TETRA_ASCII: &str = "solid t
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 0 1 0
  vertex 1 0 0
 endloop
endfacet
facet normal 0 0 0
 outer loop
  vertex 0 0 0
  vertex 1 0 0
  vertex 0 0 1
 endloop
endfacet
endsolid t
";

    #[test]
    fn ascii_and_binary_stl_and_obj_give_the_same_triangles() {
        let d = dir("formats");
        let a = d.join("t.stl");
        std::fs::write(&a, TETRA_ASCII).unwrap();
        let ta = read_mesh_triangles(&a).unwrap();
        assert_eq!(ta.len(), 2);
        // Binary: header, count, then per triangle normal + 3 corners (f32) + attribute.
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&(ta.len() as u32).to_le_bytes());
        for t in &ta {
            for _ in 0..3 {
                b.extend_from_slice(&0f32.to_le_bytes());
            }
            for p in t {
                for c in [p.x, p.y, p.z] {
                    b.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
            b.extend_from_slice(&[0, 0]);
        }
        let bp = d.join("t_bin.STL");
        std::fs::write(&bp, &b).unwrap();
        assert_eq!(read_mesh_triangles(&bp).unwrap(), ta);
        // Truncated binary: the count says 2, one triangle follows.
        std::fs::write(&bp, &b[..84 + 50 + 10]).unwrap();
        let e = read_mesh_triangles(&bp).unwrap_err().to_string();
        assert!(e.contains("t_bin.STL") && e.contains("triangle"), "{e}");
        let o = d.join("t.obj");
        std::fs::write(&o, "v 0 0 0\nv 0 1 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n").unwrap();
        assert_eq!(read_mesh_triangles(&o).unwrap(), ta);
        // A quad is fanned into two triangles.
        std::fs::write(&o, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        assert_eq!(read_mesh_triangles(&o).unwrap().len(), 2);
    }

    #[test]
    fn broken_files_name_the_file_and_the_triangle() {
        let d = dir("broken");
        let s = d.join("flat.stl");
        // Triangle 1 is a sliver: three corners on a line.
        std::fs::write(&s, TETRA_ASCII.replace("vertex 0 0 1", "vertex 2 0 0")).unwrap();
        let e = read_mesh(&s, &MeshTransform::default(), false).unwrap_err().to_string();
        assert!(e.contains("flat.stl") && e.contains("triangle 1") && e.contains("degenerate"), "{e}");
        let g = d.join("garbage.stl");
        std::fs::write(&g, "solid x\nfacet normal 0 0 1\n outer loop\n  vertex 0 0\n").unwrap();
        let e = read_mesh(&g, &MeshTransform::default(), false).unwrap_err().to_string();
        assert!(e.contains("garbage.stl"), "{e}");
        let o = d.join("bad.obj");
        std::fs::write(&o, "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
        let e = read_mesh(&o, &MeshTransform::default(), false).unwrap_err().to_string();
        assert!(e.contains("bad.obj"), "{e}");
        let e = read_mesh(&d.join("none.stl"), &MeshTransform::default(), false).unwrap_err().to_string();
        assert!(e.contains("none.stl"), "{e}");
        let e = read_mesh(&d.join("x.ply"), &MeshTransform::default(), false).unwrap_err().to_string();
        assert!(e.contains("x.ply") && e.contains(".stl"), "{e}");
        let t = MeshTransform { scale: 0.0, ..Default::default() };
        assert!(read_mesh(&s, &t, false).unwrap_err().to_string().contains("scale"));
    }

    #[test]
    fn the_transform_scales_then_rotates_then_translates() {
        let t = MeshTransform {
            scale: 2.0,
            rotate: DQuat::from_axis_angle(DVec3::Z, std::f64::consts::FRAC_PI_2),
            translate: DVec3::new(0.0, 0.0, 1.0),
        };
        assert!((t.apply(DVec3::X) - DVec3::new(0.0, 2.0, 1.0)).length() < 1e-15);
    }
}
