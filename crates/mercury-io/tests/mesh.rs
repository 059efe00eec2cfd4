//! Mesh walls from files: the scene's `kind = "mesh"` (file relative to the scene, transform,
//! sides), errors naming the scene line, the mesh file and the triangle, and restarts of a
//! moving mesh that continue bit for bit.

use std::path::{Path, PathBuf};

use mercury_core::{DVec3, NoHooks, NoOutput};
use mercury_io::mesh_file::write_ascii_stl;
use mercury_io::{OutputSettings, parse_restart, read_scene, write_restart};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mercury-mesh-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("parts")).unwrap();
    d
}

/// The unit cube's surface as 12 triangles whose facet normals point inwards (a container).
fn cube_inward() -> Vec<[DVec3; 3]> {
    let c = |i: u32| DVec3::new(f64::from(i & 1), f64::from((i >> 1) & 1), f64::from((i >> 2) & 1));
    // Faces as corner indices counter-clockwise seen from inside.
    let quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
    let mut t = Vec::new();
    for q in quads {
        t.push([c(q[0]), c(q[1]), c(q[2])]);
        t.push([c(q[0]), c(q[2]), c(q[3])]);
    }
    t
}

const HEAD: &str = r#"
name = "box"
dimension = 3
time_step = 2e-5
tmax = 0.004
gravity = [0, 0, -9.81]
[domain]
min = [-0.1, -0.1, -0.1]
max = [0.1, 0.1, 0.1]
[[species]]
name = "grain"
density = 2500
normal = { law = "linear", stiffness = 2000, dissipation = 1.0 }
friction = { law = "sliding", stiffness = 600, dissipation = 0.01, coefficient = 0.4 }
"#;

fn write_scene(dir: &Path, walls: &str, particles: &str) -> PathBuf {
    write_ascii_stl(&dir.join("parts/box.stl"), "box", &cube_inward()).unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, format!("{HEAD}{walls}{particles}")).unwrap();
    path
}

/// A 0.1 m box (the unit cube scaled by 0.1), turned a quarter about z and moved to be centred
/// on the origin, spinning about its own centre.
const BOX: &str = r#"
[[wall]]
kind = "mesh"
file = "parts/box.stl"
scale = 0.1
rotate = { axis = [0, 0, 1], degrees = 90 }
translate = [0.05, -0.05, -0.05]
angular_velocity = [0, 0, 20]
pivot = [0, 0, 0]
"#;

/// Particles pressed 2e-4 into the floor of the box, the outer ones into its sides too.
const GRAINS: &str = r#"
[[lattice]]
min = [-0.073667, -0.073667, -0.0447]
max = [0.073667, 0.073667, -0.0437]
counts = [4, 4, 1]
radius = 0.006
"#;

#[test]
fn a_mesh_wall_reads_its_file_relative_to_the_scene_with_its_transform() {
    let dir = temp_dir("build");
    let path = write_scene(&dir, BOX, GRAINS);
    let scene = read_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let sim = scene.build().unwrap_or_else(|e| panic!("{e}")).sim;
    let w = &sim.walls()[0];
    let m = w.mesh().expect("a mesh wall");
    assert_eq!((m.triangles().len(), m.vertices().len(), m.edge_count()), (12, 8, 18));
    assert!(!m.two_sided());
    // The corner (1, 0, 0) of the file: scaled to (0.1, 0, 0), turned to (0, 0.1, 0), moved
    // by (0.05, -0.05, -0.05).
    let want = DVec3::new(0.05, 0.05, -0.05);
    assert!(m.vertices().iter().any(|v| (m.to_world(*v) - want).length() < 1e-15), "{:?}", m.vertices());
    // Inside the box: a point 0.01 above its floor is 0.01 from the mesh; outside, nothing.
    let d = w.shape.distance(DVec3::new(0.01, 0.02, -0.04));
    assert!((d - 0.01).abs() < 1e-15, "{d}");
    // Below the floor, outside the box: the floor (seen from behind) does not act; the lid
    // (whose normal points down) does.
    assert!((w.shape.distance(DVec3::new(0.0, 0.0, -0.06)) - 0.11).abs() < 1e-15);
    assert!(w.shape.describe().contains("triangle mesh of 12 triangles"), "{}", w.shape.describe());
}

#[test]
fn mesh_errors_name_the_scene_line_the_mesh_file_and_the_triangle() {
    let dir = temp_dir("errors");
    let path = write_scene(&dir, &BOX.replace("parts/box.stl", "parts/none.stl"), GRAINS);
    let e = read_scene(&path).unwrap().build().err().unwrap().to_string();
    assert!(e.contains("scene.toml") && e.contains("wall[0].file") && e.contains("none.stl"), "{e}");
    // A degenerate triangle (three corners on a line) in the file: its index.
    let mut tris = cube_inward();
    tris[5] = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
    write_ascii_stl(&dir.join("parts/flat.stl"), "flat", &tris).unwrap();
    std::fs::write(&path, format!("{HEAD}{}{GRAINS}", BOX.replace("parts/box.stl", "parts/flat.stl"))).unwrap();
    let e = read_scene(&path).unwrap().build().err().unwrap().to_string();
    assert!(e.contains("flat.stl") && e.contains("triangle 5") && e.contains("degenerate"), "{e}");
    // A bad scale and a key that meshes do not take.
    for (bad, key) in [("scale = 0.1", "scale = -1"), ("scale = 0.1", "scale = 0.1\nradius = 2")] {
        std::fs::write(&path, format!("{HEAD}{}{GRAINS}", BOX.replace(bad, key))).unwrap();
        let e = read_scene(&path).unwrap().build().err().unwrap().to_string();
        assert!(e.contains("scene.toml") && (e.contains("scale") || e.contains("radius")), "{e}");
    }
    std::fs::write(&path, format!("{HEAD}{}{GRAINS}", BOX.replace("degrees = 90", "degrees = 90, turns = 1"))).unwrap();
    let e = read_scene(&path).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("turns"), "{e}");
}

#[test]
fn a_spinning_mesh_restarts_exactly_and_continues_bit_for_bit() {
    let dir = temp_dir("restart");
    let path = write_scene(&dir, BOX, GRAINS);
    let mut a = read_scene(&path).unwrap().build().unwrap().sim;
    a.set_time_max(0.002).unwrap();
    a.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let contacts = a.wall_contacts();
    assert!(contacts.len() >= 16, "grains on the floor: {} wall contacts", contacts.len());
    // Corner grains touch the floor and two side faces: several contacts of one mesh.
    let most = (0..a.particles().len() as u32).map(|i| contacts.iter().filter(|c| c.particle == i).count()).max();
    assert!(most >= Some(2), "no grain touches two faces");
    assert!(a.wall_torques()[0].z.abs() > 0.0, "the spinning box drags the grains");
    let settings = OutputSettings::default();
    let text = write_restart(&a, &settings);
    let mut b = parse_restart(Path::new("box.restart"), &text).unwrap().sim;
    assert_eq!(write_restart(&b, &settings), text, "write(read(write(x))) == write(x)");
    assert_eq!(b.wall_contacts(), a.wall_contacts());
    assert_eq!(b.walls(), a.walls());
    a.set_time_max(0.004).unwrap();
    b.set_time_max(0.004).unwrap();
    a.solve(&mut NoHooks, &mut NoOutput).unwrap();
    b.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert_eq!(a.particles(), b.particles());
    assert_eq!(a.wall_torques(), b.wall_torques());
    assert_eq!(a.wall_forces(), b.wall_forces());
    assert_eq!(a.walls(), b.walls());
}
