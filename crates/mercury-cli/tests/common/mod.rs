//! Helpers shared by the `mercury` binary's integration tests (`cli.rs`, `scene_cli.rs`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use mercury::prelude::*;

/// An empty folder `GROUP/NAME` under Cargo's temporary folder for integration tests.
pub fn fresh_dir(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(group).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the `mercury` binary with `args`.
pub fn mercury(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mercury"));
    for a in args {
        cmd.arg(a);
    }
    cmd.output().unwrap()
}

/// Its standard output, as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Its standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A success; returns the standard output.
#[track_caller]
pub fn ok(o: &Output) -> String {
    assert!(o.status.success(), "exit {:?}\nstdout: {}\nstderr: {}", o.status, stdout(o), stderr(o));
    stdout(o)
}

/// A failure: exit code 1, nothing on stdout, one line `error: ...` containing every needle.
/// Returns that line.
#[track_caller]
pub fn fails_with(o: &Output, needles: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stdout: {}\nstderr: {err}", stdout(o));
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
    assert!(stdout(o).is_empty());
    err
}

/// The tests' small 3D pile: a floor, two species, three spheres (two touching the first,
/// one of them fixed), dt = 1e-5, up to `tmax`. `scene_cli.rs` writes it as a scene file.
pub fn pile(tmax: f64) -> Simulation {
    let mut sim = Simulation::new("pile");
    sim.set_domain(DVec3::new(-0.01, -0.01, 0.0), DVec3::new(0.01, 0.01, 0.02)).unwrap();
    sim.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    sim.set_time_step(1e-5).unwrap();
    sim.set_time_max(tmax).unwrap();
    sim.add_species(Species::linear(2500.0, 1e3, 0.01).unwrap());
    sim.add_species(Species::linear(1000.0, 3e3, 0.0).unwrap());
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, 0.00099), 0.001).with_velocity(DVec3::new(0.1, 0.0, -0.2)))
        .unwrap();
    let p = Particle::new(DVec3::new(0.00199, 0.0, 0.001), 0.001)
        .with_species(1)
        .with_angular_velocity(DVec3::new(0.0, 0.0, 2.0));
    sim.add_particle(p).unwrap();
    sim.add_particle(Particle::new(DVec3::new(-0.00199, 0.0, 0.001), 0.001).fixed()).unwrap();
    sim
}
