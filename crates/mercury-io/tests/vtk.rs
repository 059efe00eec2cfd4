//! ParaView output, checked with the real VTK reader (`read_vtk.py` with the `vtk` Python
//! package; skipped with a message when it is not installed, unless `MERCURY_REQUIRE_VTK=1`),
//! and the parts that need no reader: schedules, collections, restarts, conversion.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use glam::DVec2;
use glam::{DQuat, DVec3};
use mercury_check::worst;
use mercury_core::contact::Species;
use mercury_core::geometry::Wall;
use mercury_core::{BoxError, Dimension, NoHooks, Output, OutputEvent, Outputs, Particle, Simulation};
use mercury_io::vtk::{
    PvdEntry, VTK_LINE, VTK_POLYGON, VTK_VERTEX, WallMesh, read_pvd, read_vtu_summary, wall_mesh, walls_mesh,
    write_data_series,
};
use mercury_io::{FileOutput, FileSpec, OutputSettings, VtkFormat, VtkOutput, read_data, read_restart};
use serde_json::{Value, json};

fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vtk-tests").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 3D box with a floor, a tilted side wall, a moving lid and five particles of two species (one fixed,
/// one spinning, one with a user value), some in contact.
fn scene_3d() -> Simulation {
    let mut sim = Simulation::new("box3d");
    sim.set_domain(DVec3::new(-0.01, -0.01, 0.0), DVec3::new(0.01, 0.01, 0.02)).unwrap();
    sim.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    sim.set_time_step(1e-5).unwrap();
    sim.set_time_max(2e-4).unwrap();
    // A file-format scene: particle 3 starts 1.7 radii deep in the inclined wall (exercising
    // the writers, not the physics), beyond the overlap blow-up criterion.
    sim.set_overlap_limit(f64::INFINITY).unwrap();
    sim.add_species(Species::linear(2500.0, 1e3, 0.01).unwrap());
    sim.add_species(Species::linear(1000.0, 3e3, 0.0).unwrap());
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    sim.add_wall(Wall::infinite(DVec3::new(1.0, 0.0, 0.5), 0.006).unwrap().with_species(1)).unwrap();
    // A lid coming down: the walls change at every step.
    sim.add_wall(Wall::infinite(DVec3::Z, 0.02).unwrap().with_velocity(DVec3::new(0.0, 0.0, -1.0)).unwrap()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, 0.00099), 0.001).with_velocity(DVec3::new(0.1, 0.0, -0.2)))
        .unwrap();
    let mut p = Particle::new(DVec3::new(0.00199, 0.0, 0.001), 0.001).with_species(1).with_xi(7.0);
    p.orientation = DQuat::from_rotation_z(0.3);
    p.angular_velocity = DVec3::new(0.0, 1.0, 2.0);
    sim.add_particle(p).unwrap();
    sim.add_particle(Particle::new(DVec3::new(-0.00199, 0.0, 0.001), 0.001).fixed()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.003, 0.004, 0.01), 0.0015).with_velocity(DVec3::new(0.0, -0.3, 0.0)))
        .unwrap();
    sim.add_particle(Particle::new(DVec3::new(-0.005, -0.005, 0.015), 0.0005).with_species(1)).unwrap();
    sim
}

/// The seed's 2D box (four walls, z range 0..0) with two disks.
fn scene_2d() -> Simulation {
    let mut sim = Simulation::new("box2d");
    sim.set_dimension(Dimension::Two);
    sim.set_domain(DVec3::ZERO, DVec3::new(0.01, 0.1, 0.0)).unwrap();
    sim.set_gravity(DVec3::new(0.0, -9.8, 0.0)).unwrap();
    sim.set_time_step(1e-5).unwrap();
    sim.set_time_max(1e-4).unwrap();
    sim.add_species(Species::linear(2000.0, 1e4, 0.0).unwrap());
    sim.add_wall(Wall::infinite(DVec3::NEG_X, 0.0).unwrap()).unwrap();
    sim.add_wall(Wall::infinite(DVec3::X, 0.01).unwrap()).unwrap();
    sim.add_wall(Wall::infinite(DVec3::NEG_Y, 0.0).unwrap()).unwrap();
    sim.add_wall(Wall::infinite(DVec3::Y, 0.1).unwrap()).unwrap();
    let mut p = Particle::new(DVec3::new(0.005, 0.05, 0.0), 0.0005).with_velocity(DVec3::new(0.1, 0.0, 0.0));
    p.angular_velocity = DVec3::new(0.0, 0.0, 3.0);
    sim.add_particle(p).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.002, 0.0004, 0.0), 0.0005)).unwrap();
    sim
}

/// What a saved step must contain, taken from the simulation when the sink saved it.
struct Saved {
    time: f64,
    particles: Value,
    /// When the walls file was written (the walls changed).
    walls: Option<Value>,
}

fn vec3s(v: &[DVec3]) -> Vec<f64> {
    v.iter().flat_map(|x| [x.x, x.y, x.z]).collect()
}

fn array(components: usize, values: Vec<f64>) -> Value {
    json!({ "components": components, "values": values })
}

impl Saved {
    fn of(sim: &Simulation, walls_changed: bool) -> Self {
        let p = sim.particles();
        let n = p.len();
        let flat = sim.dimension() == Dimension::Two;
        let plane = |v: DVec3| if flat { DVec3::new(v.x, v.y, 0.0) } else { v };
        let coords: Vec<[f64; 3]> = p.position().iter().map(|&x| plane(x).to_array()).collect();
        let velocity: Vec<DVec3> = p.velocity().iter().map(|&v| plane(v)).collect();
        let particles = json!({
            "points": n,
            "cells": n,
            "cell_types": vec![VTK_VERTEX; n],
            "cell_points": (0..n).map(|i| vec![i]).collect::<Vec<_>>(),
            "coordinates": coords,
            "scalars": if n > 0 { "Radius" } else { "" },
            "point_arrays": [
                ["Radius", array(1, p.radius().to_vec())],
                ["Velocity", array(3, vec3s(&velocity))],
                ["AngularVelocity", array(3, vec3s(p.angular_velocity()))],
                ["Species", array(1, p.species().iter().map(|&s| f64::from(s)).collect())],
                ["ID", array(1, p.id().iter().map(|&i| i as f64).collect())],
                ["Xi", array(1, (0..n).map(|i| p.info(i)).collect())],
                ["Fixed", array(1, p.fixed().iter().map(|&f| f64::from(u8::from(f))).collect())],
            ],
            "cell_arrays": [],
            "time": sim.time(),
        });
        let (mut lo, mut hi) = (sim.domain_min(), sim.domain_max());
        if flat {
            (lo.z, hi.z) = (0.0, 0.0);
        }
        let mesh = walls_mesh(sim.walls(), lo, hi);
        let walls = sim.walls();
        let c = mesh.cells.len();
        let walls = json!({
            "points": mesh.points.len(),
            "cells": c,
            "cell_types": mesh.cells.iter().map(|(t, _)| *t).collect::<Vec<_>>(),
            "cell_points": mesh.cells.iter().map(|(_, v)| v.clone()).collect::<Vec<_>>(),
            "coordinates": mesh.points.iter().map(|x| x.to_array()).collect::<Vec<_>>(),
            "scalars": if c > 0 { "WallIndex" } else { "" },
            "point_arrays": [],
            "cell_arrays": [
                ["WallIndex", array(1, mesh.wall.iter().map(|&i| i as f64).collect())],
                ["Species", array(1, mesh.wall.iter().map(|&i| walls[i].species as f64).collect())],
                ["Velocity", array(3, vec3s(&mesh.wall.iter().map(|&i| walls[i].velocity).collect::<Vec<_>>()))],
            ],
            "time": sim.time(),
        });
        Self { time: sim.time(), particles, walls: walls_changed.then_some(walls) }
    }
}

/// Passes everything to the VTK sink and records the state at each of its saves.
struct Recorder {
    vtk: VtkOutput,
    saved: Vec<Saved>,
    walls: Option<Vec<Wall>>,
}

impl Recorder {
    fn new(vtk: VtkOutput) -> Self {
        Self { vtk, saved: Vec::new(), walls: None }
    }
}

impl Output for Recorder {
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        let before = self.vtk.spec().last_saved;
        self.vtk.write(sim, event)?;
        if self.vtk.spec().last_saved != before {
            let changed = !sim.walls().is_empty() && self.walls.as_deref() != Some(sim.walls());
            self.walls = Some(sim.walls().to_vec());
            self.saved.push(Saved::of(sim, changed));
        }
        Ok(())
    }
}

fn run(mut sim: Simulation, dir: &Path, every: u64, format: VtkFormat) -> (Simulation, Vec<Saved>) {
    let vtk = VtkOutput::new(dir, sim.name(), FileSpec::every(every)).unwrap().with_format(format);
    let mut rec = Recorder::new(vtk);
    sim.solve(&mut NoHooks, &mut rec).unwrap();
    (sim, rec.saved)
}

/// The checks for the files of one run: every `.vtu` and both collections.
fn checks(dir: &Path, name: &str, saved: &[Saved], out: &mut Value) {
    let mut particle_files = Vec::new();
    let (mut wall_files, mut wall_times, mut wall_points) = (Vec::new(), Vec::new(), Vec::new());
    for (k, s) in saved.iter().enumerate() {
        let f = format!("{name}_{k}.vtu");
        let mut c = s.particles.clone();
        c["path"] = json!(dir.join(&f));
        out["vtu"].as_array_mut().unwrap().push(c);
        particle_files.push(f);
        if let Some(w) = &s.walls {
            let f = format!("{name}_walls_{}.vtu", wall_files.len());
            let mut c = w.clone();
            c["path"] = json!(dir.join(&f));
            out["vtu"].as_array_mut().unwrap().push(c);
            wall_files.push(f);
            wall_times.push(s.time);
            wall_points.push(w["points"].clone());
        }
    }
    let times: Vec<f64> = saved.iter().map(|s| s.time).collect();
    let points: Vec<Value> = saved.iter().map(|s| s.particles["points"].clone()).collect();
    let pvd = out["pvd"].as_array_mut().unwrap();
    pvd.push(
        json!({ "path": dir.join(format!("{name}.pvd")), "times": times, "files": particle_files, "points": points }),
    );
    let walls_pvd = dir.join(format!("{name}_walls.pvd"));
    if wall_files.is_empty() {
        assert!(!walls_pvd.exists(), "no walls, no walls collection");
    } else {
        pvd.push(json!({ "path": walls_pvd, "times": wall_times, "files": wall_files, "points": wall_points }));
    }
}

fn say(msg: &str) {
    // Straight to stderr, past the test harness's capture, so a skip is always visible.
    let _ = writeln!(std::io::stderr(), "{msg}");
}

/// Runs `read_vtk.py` on the checks with `python3` (and with ParaView's `pvpython` where it is
/// installed). Returns false (after saying why) when the `vtk` package cannot be imported.
fn read_with_vtk(dir: &Path, checks: &Value) -> bool {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/read_vtk.py");
    let probe = Command::new("python3").arg(script).arg("--probe").output();
    let version = match probe {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).trim().to_string(),
        other => {
            let why = match other {
                Err(e) => format!("python3 cannot be started ({e})"),
                Ok(o) => {
                    let err = String::from_utf8_lossy(&o.stderr);
                    match err.trim().lines().last() {
                        Some(last) => format!("python3 cannot import vtk ({last})"),
                        None => format!("python3 cannot import vtk ({})", o.status),
                    }
                }
            };
            let required = std::env::var("MERCURY_REQUIRE_VTK").is_ok_and(|v| !v.is_empty() && v != "0");
            assert!(!required, "MERCURY_REQUIRE_VTK is set but {why}; install it with `pip install vtk`");
            say(&format!(
                "SKIPPED: the VTK reader check of {}: {why}. Install it with `pip install --quiet vtk`.",
                dir.display()
            ));
            return false;
        }
    };
    let path = dir.join("checks.json");
    std::fs::write(&path, serde_json::to_string_pretty(checks).unwrap()).unwrap();
    let out = Command::new("python3").arg(script).arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "VTK {version} rejected the files:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("checks passed"), "{stdout}");
    say(&format!("VTK {version} read {}: {}", dir.display(), stdout.lines().last().unwrap_or("")));
    match Command::new("pvpython").arg(script).arg("--paraview").arg(&path).output() {
        Ok(o) => {
            let text = String::from_utf8_lossy(&o.stdout);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success(), "ParaView's PVDReader rejected the files:\n{text}\n{err}");
            say(&format!("ParaView read {}: {}", dir.display(), text.trim().replace('\n', "; ")));
        }
        Err(_) => {
            say("(the check with ParaView's own PVDReader is skipped: no pvpython; apt-get install paraview adds it)")
        }
    }
    true
}

fn new_checks() -> Value {
    json!({ "vtu": [], "pvd": [] })
}

#[test]
fn the_vtk_reader_reads_3d_ascii_and_binary_runs_exactly() {
    for (format, tag) in [(VtkFormat::Ascii, "ascii"), (VtkFormat::Binary, "binary")] {
        let dir = fresh_dir(&format!("box3d-{tag}"));
        let (sim, saved) = run(scene_3d(), &dir, 7, format);
        // Steps 0, 7, 14 and the final state at step 20.
        assert_eq!(saved.len(), 4);
        assert_eq!(sim.steps(), 20);
        let mut c = new_checks();
        checks(&dir, "box3d", &saved, &mut c);
        // The tilted wall cuts the box in a polygon; the floor is the bottom face. The lid
        // moves, so every save writes the walls.
        let walls = saved[0].walls.as_ref().unwrap();
        assert_eq!(walls["cell_types"], json!([VTK_POLYGON, VTK_POLYGON, VTK_POLYGON]));
        assert!(saved.iter().all(|s| s.walls.is_some()));
        let lid = |s: &Saved| {
            s.walls.as_ref().unwrap()["coordinates"].as_array().unwrap().last().unwrap()[2].as_f64().unwrap()
        };
        assert!(lid(&saved[3]) < lid(&saved[0]), "the lid came down");
        read_with_vtk(&dir, &c);
    }
}

#[test]
fn binary_files_say_so_in_every_array() {
    let a = fresh_dir("size-ascii");
    let b = fresh_dir("size-binary");
    run(scene_3d(), &a, 1000, VtkFormat::Ascii);
    run(scene_3d(), &b, 1000, VtkFormat::Binary);
    let ascii = std::fs::read_to_string(a.join("box3d_1.vtu")).unwrap();
    let binary = std::fs::read_to_string(b.join("box3d_1.vtu")).unwrap();
    assert!(ascii.contains("format=\"ascii\"") && !ascii.contains("format=\"binary\""));
    assert!(binary.contains("Name=\"Velocity\" NumberOfComponents=\"3\" format=\"binary\""));
    assert!(binary.contains("header_type=\"UInt64\""));
    // Every array but the one-number TimeValue is binary.
    assert_eq!(binary.matches("format=\"binary\"").count(), binary.matches("<DataArray").count() - 1);
}

#[test]
fn two_d_runs_lie_in_the_plane_z_0_with_walls_as_segments() {
    let dir = fresh_dir("box2d");
    let (_, saved) = run(scene_2d(), &dir, 4, VtkFormat::Binary);
    assert_eq!(saved.len(), 4, "steps 0, 4, 8 and the final 10");
    let w = saved[0].walls.as_ref().unwrap();
    assert_eq!(w["cell_types"], json!(vec![VTK_LINE; 4]));
    // Static walls: one walls file for the whole run.
    assert!(saved[1..].iter().all(|s| s.walls.is_none()));
    // The four walls are the four sides of the box.
    let pts: Vec<Vec<f64>> = serde_json::from_value(w["coordinates"].clone()).unwrap();
    let mut sides: Vec<[f64; 4]> = pts
        .chunks(2)
        .map(|s| {
            let (a, b) = if (s[0][0], s[0][1]) <= (s[1][0], s[1][1]) { (&s[0], &s[1]) } else { (&s[1], &s[0]) };
            assert_eq!((a[2], b[2]), (0.0, 0.0));
            [a[0], a[1], b[0], b[1]]
        })
        .collect();
    sides.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(sides, vec![[0.0, 0.0, 0.0, 0.1], [0.0, 0.0, 0.01, 0.0], [0.0, 0.1, 0.01, 0.1], [0.01, 0.0, 0.01, 0.1]]);
    let mut c = new_checks();
    checks(&dir, "box2d", &saved, &mut c);
    // The VTK check also confirms z = 0 and the in-plane velocity in the files.
    assert!(c["vtu"][0]["coordinates"].as_array().unwrap().iter().all(|p| p[2] == 0.0));
    read_with_vtk(&dir, &c);
}

#[test]
fn a_scene_without_particles_or_walls_gives_empty_readable_files() {
    let dir = fresh_dir("empty");
    let mut sim = Simulation::new("empty");
    sim.set_time_step(1e-3).unwrap();
    sim.set_time_max(2e-3).unwrap();
    sim.add_species(Species::linear(1000.0, 1.0, 0.0).unwrap());
    let (_, saved) = run(sim, &dir, 1, VtkFormat::Binary);
    assert_eq!(saved.len(), 3);
    let mut c = new_checks();
    checks(&dir, "empty", &saved, &mut c);
    read_with_vtk(&dir, &c);
}

#[test]
fn the_collection_is_rewritten_at_every_save() {
    let dir = fresh_dir("every-save");
    let mut sim = scene_3d();
    sim.set_time_max(5e-5).unwrap();
    struct Check<'a> {
        vtk: VtkOutput,
        dir: &'a Path,
        seen: Vec<usize>,
    }
    impl Output for Check<'_> {
        fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
            self.vtk.write(sim, event)?;
            let entries = read_pvd(&self.dir.join("box3d.pvd")).unwrap_or_default();
            assert!(!self.dir.join("box3d.pvd.tmp").exists(), "written through a temporary file and renamed");
            self.seen.push(entries.len());
            Ok(())
        }
    }
    let vtk = VtkOutput::new(&dir, "box3d", FileSpec::every(2)).unwrap();
    let mut check = Check { vtk, dir: &dir, seen: Vec::new() };
    sim.solve(&mut NoHooks, &mut check).unwrap();
    // Steps 0..4 and the final call: saves at 0, 2, 4 and the final step 5.
    assert_eq!(check.seen, vec![1, 1, 2, 2, 3, 4]);
    let entries = read_pvd(&dir.join("box3d.pvd")).unwrap();
    assert_eq!(entries[3], PvdEntry { time: sim.time(), file: "box3d_3.vtu".into() });
    let s = read_vtu_summary(&dir.join("box3d_3.vtu")).unwrap();
    assert_eq!((s.points, s.cells, s.time), (5, 5, Some(sim.time())));
    assert_eq!(s.point_arrays, ["Radius", "Velocity", "AngularVelocity", "Species", "ID", "Xi", "Fixed"]);
    let w = read_vtu_summary(&dir.join("box3d_walls_3.vtu")).unwrap();
    assert_eq!((w.cells, w.cell_arrays.len()), (3, 3));
}

#[test]
fn a_continued_run_extends_the_collection() {
    let dir = fresh_dir("continued");
    let mut sim = scene_3d();
    sim.set_time_max(1e-4).unwrap();
    let mut files = FileOutput::new(&dir, "box3d", OutputSettings::every(5)).unwrap();
    let mut vtk = VtkOutput::new(&dir, "box3d", FileSpec::every(5)).unwrap().with_format(VtkFormat::Binary);
    sim.solve(&mut NoHooks, &mut Outputs(vec![&mut files, &mut vtk])).unwrap();
    let first = read_pvd(&dir.join("box3d.pvd")).unwrap();
    assert_eq!(first.len(), 3, "steps 0, 5, 10");

    let mut restarted = read_restart(&dir.join("box3d.restart")).unwrap().sim;
    restarted.set_time_max(2e-4).unwrap();
    let vtk = VtkOutput::new(&dir, "box3d", FileSpec::every(5)).unwrap().with_format(VtkFormat::Binary);
    let mut rec = Recorder::new(vtk);
    restarted.solve(&mut NoHooks, &mut rec).unwrap();
    let all = read_pvd(&dir.join("box3d.pvd")).unwrap();
    // The restart is at step 10: its state is saved again (same time, same file number
    // dropped and rewritten), then steps 15 and 20.
    let times: Vec<f64> = all.iter().map(|e| e.time).collect();
    assert_eq!(all.len(), 5, "{all:?}");
    assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
    assert_eq!(all[..2], first[..2]);
    let names: Vec<&str> = all.iter().map(|e| e.file.as_str()).collect();
    assert_eq!(names, ["box3d_0.vtu", "box3d_1.vtu", "box3d_2.vtu", "box3d_3.vtu", "box3d_4.vtu"]);
    assert_eq!(read_pvd(&dir.join("box3d_walls.pvd")).unwrap().len(), 5);

    // The reader sees the continued collection, and the new files hold the continued run.
    let mut c = new_checks();
    for (k, s) in rec.saved.iter().enumerate() {
        let mut v = s.particles.clone();
        v["path"] = json!(dir.join(format!("box3d_{}.vtu", k + 2)));
        c["vtu"].as_array_mut().unwrap().push(v);
    }
    let n: Vec<usize> = vec![5; all.len()];
    c["pvd"] = json!([{ "path": dir.join("box3d.pvd"), "times": times, "files": names, "points": n }]);
    read_with_vtk(&dir, &c);
}

#[test]
fn a_data_file_converts_to_a_readable_series() {
    for (sim, name, every) in [(scene_3d(), "box3d", 5), (scene_2d(), "box2d", 3)] {
        let dir = fresh_dir(&format!("convert-{name}"));
        let mut files = FileOutput::new(&dir, name, OutputSettings::every(every)).unwrap();
        let mut sim = sim;
        sim.solve(&mut NoHooks, &mut files).unwrap();
        drop(files);
        let data = dir.join(format!("{name}.data"));
        let records = read_data(&data).unwrap();
        let out = dir.join("vtk");
        let pvd = write_data_series(&records, &data, &out, name, VtkFormat::Ascii).unwrap();
        assert_eq!(pvd, out.join(format!("{name}.pvd")));
        let entries = read_pvd(&pvd).unwrap();
        assert_eq!(entries.len(), records.len());
        let mut c = new_checks();
        for (k, r) in records.iter().enumerate() {
            let n = r.rows.len();
            let two_d = r.rows[0].len() == 8;
            let col = |j: usize| r.rows.iter().map(|row| row[j]).collect::<Vec<f64>>();
            let (coords, vel, omega, radius, xi): (Vec<[f64; 3]>, Vec<f64>, Vec<f64>, _, _) = if two_d {
                (
                    r.rows.iter().map(|w| [w[0], w[1], 0.0]).collect(),
                    r.rows.iter().flat_map(|w| [w[2], w[3], 0.0]).collect(),
                    r.rows.iter().flat_map(|w| [0.0, 0.0, -w[6]]).collect(),
                    col(4),
                    col(7),
                )
            } else {
                (
                    r.rows.iter().map(|w| [w[0], w[1], w[2]]).collect(),
                    r.rows.iter().flat_map(|w| [w[3], w[4], w[5]]).collect(),
                    r.rows.iter().flat_map(|w| [w[10], w[11], w[12]]).collect(),
                    col(6),
                    col(13),
                )
            };
            c["vtu"].as_array_mut().unwrap().push(json!({
                "path": out.join(format!("{name}_{k}.vtu")),
                "points": n, "cells": n,
                "cell_types": vec![VTK_VERTEX; n],
                "coordinates": coords,
                "scalars": "Radius",
                "point_arrays": [
                    ["Radius", array(1, radius)],
                    ["Velocity", array(3, vel)],
                    ["AngularVelocity", array(3, omega)],
                    ["ID", array(1, (0..n).map(|i| i as f64).collect())],
                    ["Xi", array(1, xi)],
                ],
                "cell_arrays": [],
                "time": r.time,
            }));
        }
        let times: Vec<f64> = records.iter().map(|r| r.time).collect();
        let files: Vec<String> = (0..records.len()).map(|k| format!("{name}_{k}.vtu")).collect();
        let points: Vec<usize> = records.iter().map(|r| r.rows.len()).collect();
        c["pvd"] = json!([{ "path": pvd, "times": times, "files": files, "points": points }]);
        read_with_vtk(&out, &c);
    }
}

#[test]
fn broken_collections_and_grids_name_the_file_and_line() {
    let p = Path::new("run.pvd");
    let e = mercury_io::vtk::parse_pvd(p, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\">\n<Collection>\n")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("run.pvd:4: VTKFile:") && e.contains("ends before"), "{e}");
    let text = "<VTKFile type=\"Collection\">\n<Collection>\n<DataSet timestep=\"x\" file=\"a.vtu\"/>\n</Collection></VTKFile>";
    let e = mercury_io::vtk::parse_pvd(p, text).unwrap_err().to_string();
    assert!(e.starts_with("run.pvd:3: timestep:") && e.contains("'x'"), "{e}");
    let e = mercury_io::vtk::parse_vtu_summary(Path::new("a.vtu"), "<VTKFile type=\"PolyData\"></VTKFile>")
        .unwrap_err()
        .to_string();
    assert!(e.contains("a.vtu:1: type:") && e.contains("UnstructuredGrid"), "{e}");
    let e = read_pvd(Path::new("/nonexistent/run.pvd")).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/run.pvd"), "{e}");
}

#[test]
fn ascii_files_snapshot() {
    // No steps (tmax = 0): the files hold the state as set, independent of the contact laws.
    let dir = fresh_dir("snapshot");
    let mut sim = Simulation::new("snap");
    sim.set_time_step(0.25).unwrap();
    sim.add_species(Species::linear(1000.0, 1.0, 0.0).unwrap());
    sim.add_species(Species::linear(2000.0, 1.0, 0.0).unwrap());
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    sim.add_wall(
        Wall::infinite(DVec3::new(1.0, 1.0, 0.0), 1.0).unwrap().with_velocity(DVec3::X).unwrap().with_species(1),
    )
    .unwrap();
    let mut p = Particle::new(DVec3::new(0.5, 0.25, 0.5), 0.1).with_velocity(DVec3::new(1.0, 0.0, -0.5));
    p.angular_velocity = DVec3::new(0.0, 2.0, 0.125);
    sim.add_particle(p).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.25, 0.5, 0.5), 0.2).with_xi(3.0).with_species(1).fixed()).unwrap();
    run(sim, &dir, 1, VtkFormat::Ascii);
    insta::assert_snapshot!("snap_0.vtu", std::fs::read_to_string(dir.join("snap_0.vtu")).unwrap());
    insta::assert_snapshot!("snap_walls_0.vtu", std::fs::read_to_string(dir.join("snap_walls_0.vtu")).unwrap());
    insta::assert_snapshot!("snap.pvd", std::fs::read_to_string(dir.join("snap.pvd")).unwrap());
}

/// The seed's 3D hourglass (examples/hourglass_3d.toml): a cylinder of radius 0.05 and a neck
/// revolved from (0.05, 0.35) -> (0.025, 0.3) -> (0.05, 0.25) in a 0.1 x 0.1 x 0.6 box. Drawn
/// alone, the neck's cones reach the box's corners (r = 0.0707); drawn where the walls act,
/// nothing lies inside another wall: the cones end at the cylinder, the cylinder has a gap
/// behind the neck, and the bottom at the neck (z = 0.3, solid below) is a disk of the
/// neck's radius there, 0.025.
#[test]
fn walls_are_drawn_where_they_act() {
    use mercury_core::geometry::{AxisymmetricIntersectionOfWalls, Profile};
    let c = DVec3::new(0.05, 0.05, 0.0);
    let cylinder = AxisymmetricIntersectionOfWalls::outer_cylinder(c, DVec3::Z, 0.05).unwrap();
    let profile =
        Profile::open_prism(&[DVec2::new(0.05, 0.35), DVec2::new(0.025, 0.3), DVec2::new(0.05, 0.25)]).unwrap();
    let neck = AxisymmetricIntersectionOfWalls::new(c, DVec3::Z, profile).unwrap();
    let walls =
        vec![Wall::new(cylinder).unwrap(), Wall::new(neck).unwrap(), Wall::infinite(DVec3::NEG_Z, -0.3).unwrap()];
    let (lo, hi) = (DVec3::ZERO, DVec3::new(0.1, 0.1, 0.6));
    let r = |x: DVec3| ((x.x - 0.05).powi(2) + (x.y - 0.05).powi(2)).sqrt();
    // Alone, the neck reaches the corners.
    let mut alone = WallMesh::default();
    wall_mesh(&mut alone, 1, &walls[1], lo, hi);
    let widest = worst(alone.points.iter().map(|&x| r(x)));
    assert!(widest > 0.07, "the neck alone reaches r = {widest}");
    let mesh = walls_mesh(&walls, lo, hi);
    let tol = 1e-6;
    for (k, (_, cell)) in mesh.cells.iter().enumerate() {
        let own = mesh.wall[k];
        // Every vertex, and every cell's centre, lies outside every other wall.
        let centre = cell.iter().map(|&v| mesh.points[v]).sum::<DVec3>() / cell.len() as f64;
        for x in cell.iter().map(|&v| mesh.points[v]).chain([centre]) {
            for (j, w) in walls.iter().enumerate().filter(|(j, _)| *j != own) {
                let d = w.shape.distance(x);
                assert!(d >= -tol, "wall {own}'s cell {k} has a point {x} inside wall {j} (distance {d})");
            }
        }
    }
    let of = |w: usize| -> Vec<DVec3> {
        mesh.cells
            .iter()
            .enumerate()
            .filter(|(k, _)| mesh.wall[*k] == w)
            .flat_map(|(_, (_, c))| c.iter().map(|&v| mesh.points[v]))
            .collect()
    };
    let neck_r = worst(of(1).into_iter().map(r));
    assert!((neck_r - 0.05).abs() < 1e-3, "the neck ends at the cylinder: r <= {neck_r}");
    // The neck's lower cone is below the closed bottom: only the upper half is drawn.
    let neck_z = of(1).into_iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x.z), b.max(x.z)));
    assert!((neck_z.0 - 0.3).abs() < 1e-3 && (neck_z.1 - 0.35).abs() < 1e-3, "neck z range {neck_z:?}");
    let bottom_r = worst(of(2).into_iter().map(r));
    assert!((bottom_r - 0.025).abs() < 2e-3, "the bottom is the neck's opening: r <= {bottom_r}");
    // The cylinder is drawn above the neck only (below the bottom nothing acts).
    let cyl_z: Vec<f64> = of(0).into_iter().map(|x| x.z).collect();
    assert!(
        cyl_z.iter().all(|&z| z >= 0.35 - 1e-3),
        "cylinder below the neck: {:?}",
        cyl_z.iter().copied().fold(f64::INFINITY, f64::min)
    );
    assert!(cyl_z.iter().any(|&z| (z - 0.6).abs() < 1e-9), "cylinder up to the top");
}
