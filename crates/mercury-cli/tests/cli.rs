//! The `mercury` binary, run as a user runs it, on files written by small simulations.

mod common;

use common::{fails_with, mercury, ok, stderr};
use std::path::{Path, PathBuf};

use mercury::io::fmt_g;
use mercury::prelude::*;

fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir("cli-tests", name)
}

/// A small 3D scene: a floor, two species, four spheres (two touching, one fixed).
fn scene(tmax: f64) -> Simulation {
    let mut sim = common::pile(tmax);
    sim.add_particle(Particle::new(DVec3::new(0.005, 0.005, 0.01), 0.0015)).unwrap();
    sim
}

/// Runs `scene(tmax)` writing its four files (every step) into `dir`.
fn write_run(dir: &Path, tmax: f64) -> Simulation {
    let mut sim = scene(tmax);
    let mut out = FileOutput::new(dir, "pile", OutputSettings::every(1)).unwrap();
    sim.solve(&mut NoHooks, &mut out).unwrap();
    sim
}

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes(b.try_into().unwrap());
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

#[test]
fn plot_draws_png_and_svg() {
    let dir = fresh_dir("plot");
    write_run(&dir, 2e-4);
    let ene = dir.join("pile.ene");
    let out = ok(&mercury(&[&"plot", &ene]));
    let png = dir.join("pile.png");
    assert!(out.contains("pile.png") && out.contains("records"), "{out}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(png_size(&bytes), (1000, 600));
    assert!(bytes.len() > 10_000, "a drawn picture, not a blank one: {} bytes", bytes.len());

    let svg = dir.join("plots/energy.svg");
    ok(&mercury(&[&"plot", &ene, &"--out", &svg]));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"), "{}", &text[..60.min(text.len())]);
    for label in ["pile: energies", "time", "energy", "gravitational", "kinetic", "rotational", "elastic", "total"] {
        assert!(text.contains(&format!(">\n{label}\n</text>")), "{label} missing from the SVG");
    }
    assert!(text.matches("<polyline").count() >= 5, "five curves");
}

#[test]
fn plot_errors_name_the_file() {
    let dir = fresh_dir("plot-errors");
    write_run(&dir, 5e-5);
    let missing = dir.join("nothing.ene");
    fails_with(&mercury(&[&"plot", &missing]), &["nothing.ene"]);
    let txt = dir.join("notes.txt");
    std::fs::write(&txt, "hello").unwrap();
    fails_with(&mercury(&[&"plot", &txt]), &["cannot plot a .txt file; expected .ene, .profile, .discharge, .data"]);
    fails_with(&mercury(&[&"plot", &dir.join("pile.data"), &"--y", &"speed"]), &["no column `speed`", "x, y, z, vx"]);
    fails_with(&mercury(&[&"plot", &dir.join("pile.data"), &"--record", &"99"]), &["--record 99", "0 .. 5"]);
    fails_with(&mercury(&[&"plot", &dir.join("pile.ene"), &"--record", &"1"]), &["choose a record of a .data file"]);
    let bad = dir.join("bad.ene");
    std::fs::write(&bad, "time gravitEnergy\n0 1 2 3\n").unwrap();
    fails_with(&mercury(&[&"plot", &bad]), &["bad.ene:2:"]);
    let empty = dir.join("empty.ene");
    std::fs::write(&empty, "time gravitEnergy traKineticEnergy\n").unwrap();
    fails_with(&mercury(&[&"plot", &empty]), &["no energy records"]);
    fails_with(&mercury(&[&"plot", &dir.join("pile.ene"), &"--out", &dir.join("e.pdf")]), &[".svg or .png"]);
    let blocked = dir.join("pile.ene").join("x.png");
    fails_with(&mercury(&[&"plot", &dir.join("pile.ene"), &"--out", &blocked]), &["x.png"]);
}

#[test]
fn info_summarises_every_kind_of_file() {
    let dir = fresh_dir("info");
    let sim = write_run(&dir, 2e-4);
    let records = sim.steps() + 1;

    let out = ok(&mercury(&[&"info", &dir.join("pile.data")]));
    assert!(out.contains(&format!("records: {records}")), "{out}");
    assert!(out.contains("particles: 4") && out.contains("dimension: 3D"), "{out}");
    assert!(out.contains(&format!("time: 0 .. {}", fmt_g(sim.time(), 6))), "{out}");

    let out = ok(&mercury(&[&"info", &dir.join("pile.ene")]));
    assert!(out.contains(&format!("records: {records}")) && out.contains("initial (t = 0)"), "{out}");
    assert!(out.contains("final (t = ") && out.contains("total energy change"), "{out}");

    let out = ok(&mercury(&[&"info", &dir.join("pile.fstat")]));
    assert!(out.contains(&format!("records: {records}")), "{out}");
    // Particles 0-1 and 0-2 touch, and 0, 1, 2 lie on the floor.
    let max = out.lines().find_map(|l| l.trim().strip_prefix("max contacts: ")).unwrap();
    let max: usize = max.split_whitespace().next().unwrap().parse().unwrap();
    assert!(max >= 3, "{out}");

    let out = ok(&mercury(&[&"info", &dir.join("pile.restart")]));
    for line in [
        "name: pile",
        "particles: 4",
        "species: 2",
        "walls: 1",
        "wall 0: plane n . r = 0 with n = (0, 0, -1) pointing into the wall",
        "dimension: 3D",
    ] {
        assert!(out.contains(line), "{line} missing: {out}");
    }
    assert!(out.contains(&format!("step {}", sim.steps())), "{out}");
    assert!(out.contains("pile.restart: mercury restart file"), "{out}");
    // A restart MercuryDPM wrote is named as MercuryDPM's.
    let chute =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/mercurydpm/samples/ChutePeriodicDemo.restart");
    let out = ok(&mercury(&[&"info", &chute]));
    for line in ["ChutePeriodicDemo.restart: MercuryDPM restart file", "particles: 267", "interactions: 46"] {
        assert!(out.contains(line), "{line} missing: {out}");
    }

    ok(&mercury(&[&"convert", &dir.join("pile.data"), &"--to", &"vtk"]));
    let out = ok(&mercury(&[&"info", &dir.join("vtk/pile.pvd")]));
    assert!(out.contains(&format!("data sets: {records}")) && out.contains("points per data set: 4"), "{out}");
    let out = ok(&mercury(&[&"info", &dir.join("vtk/pile_0.vtu")]));
    assert!(out.contains("points: 4") && out.contains("cells: 4") && out.contains("time: 0"), "{out}");
    assert!(out.contains("point arrays: Radius, Velocity, AngularVelocity, ID, Xi"), "{out}");
}

#[test]
fn info_errors_name_the_file() {
    let dir = fresh_dir("info-errors");
    write_run(&dir, 5e-5);
    fails_with(&mercury(&[&"info", &dir.join("nothing.data")]), &["nothing.data: no such file"]);
    let txt = dir.join("notes.txt");
    std::fs::write(&txt, "hello").unwrap();
    fails_with(&mercury(&[&"info", &txt]), &["notes.txt: unknown kind of file '.txt'"]);
    let bad = dir.join("bad.data");
    std::fs::write(&bad, "2 0 0 0 0 1 1 1\n1 2 3\n").unwrap();
    fails_with(&mercury(&[&"info", &bad]), &["bad.data:2: particle line"]);
    let bad = dir.join("bad.fstat");
    std::fs::write(&bad, "# 0 1\n# 0 0 0 1 1 1\n# 0 0 0 0 0 0\n0 1 2 3\n").unwrap();
    fails_with(&mercury(&[&"info", &bad]), &["bad.fstat:4: contact line: expected 16 columns"]);
    let text = std::fs::read_to_string(dir.join("pile.restart")).unwrap();
    let bad = dir.join("bad.restart");
    std::fs::write(&bad, text.replace("timeStep", "timeStap")).unwrap();
    fails_with(&mercury(&[&"info", &bad]), &["bad.restart:9: timeStep"]);
    let bad = dir.join("bad.vtu");
    std::fs::write(&bad, "<VTKFile type=\"UnstructuredGrid\">\n<UnstructuredGrid>").unwrap();
    fails_with(&mercury(&[&"info", &bad]), &["bad.vtu:2:"]);
    // A collection listing a file that is not there.
    ok(&mercury(&[&"convert", &dir.join("pile.data"), &"--to", &"vtk", &"--out", &dir]));
    std::fs::remove_file(dir.join("pile_1.vtu")).unwrap();
    fails_with(&mercury(&[&"info", &dir.join("pile.pvd")]), &["pile.pvd lists pile_1.vtu"]);
}

#[test]
fn convert_writes_a_series_per_record() {
    let dir = fresh_dir("convert");
    let sim = write_run(&dir, 1e-4);
    let records = sim.steps() as usize + 1;
    let out = ok(&mercury(&[&"convert", &dir.join("pile.data"), &"--to", &"vtk"]));
    assert!(out.contains(&format!("{records} records")), "{out}");
    let vtk = dir.join("vtk");
    let vtus =
        std::fs::read_dir(&vtk).unwrap().filter(|e| e.as_ref().unwrap().path().extension() == Some("vtu".as_ref()));
    assert_eq!(vtus.count(), records);
    let first = std::fs::read_to_string(vtk.join("pile_0.vtu")).unwrap();
    assert!(first.contains("format=\"ascii\"") && !first.contains("format=\"binary\""));
    let pvd = std::fs::read_to_string(vtk.join("pile.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), records);

    let bin = dir.join("binary");
    ok(&mercury(&[&"convert", &dir.join("pile.data"), &"--to", &"vtk", &"--binary", &"--out", &bin]));
    let first = std::fs::read_to_string(bin.join("pile_0.vtu")).unwrap();
    assert!(first.contains("Name=\"Radius\" format=\"binary\""), "{first}");
    assert!(bin.join(format!("pile_{}.vtu", records - 1)).exists());
}

#[test]
fn convert_errors_name_the_file() {
    let dir = fresh_dir("convert-errors");
    write_run(&dir, 5e-5);
    fails_with(&mercury(&[&"convert", &dir.join("nothing.data"), &"--to", &"vtk"]), &["nothing.data"]);
    fails_with(&mercury(&[&"convert", &dir.join("pile.ene"), &"--to", &"vtk"]), &["expected a data file (.data)"]);
    let bad = dir.join("bad.data");
    std::fs::write(&bad, "1 0 0 0 0 1 1 1\n1 2 3 4 5 6 7 8 9 10 11 12 13 x\n").unwrap();
    fails_with(
        &mercury(&[&"convert", &bad, &"--to", &"vtk"]),
        &["bad.data:2: column 14: expected a number, found 'x'"],
    );
    // An unknown target is a usage error (clap's exit code 2).
    let o = mercury(&[&"convert", &dir.join("pile.data"), &"--to", &"csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("invalid value 'csv'"), "{}", stderr(&o));
}

#[test]
fn resume_continues_a_run_bit_for_bit() {
    // Interrupted at t = 1e-4 and resumed to 2e-4, against one run to 2e-4.
    let a = fresh_dir("resume-a");
    let b = fresh_dir("resume-b");
    write_run(&a, 1e-4);
    let whole = write_run(&b, 2e-4);
    let o = mercury(&[&"resume", &a.join("pile.restart"), &"--tmax", &"2e-4"]);
    ok(&o);
    let err = stderr(&o);
    assert!(err.contains("pile: continuing from t = ") && err.contains("steps, t = "), "{err}");
    assert!(!err.contains('\r') && !err.contains('\x1b'), "no progress bar when stderr is not a terminal: {err:?}");
    for ext in ["restart", "data", "ene", "fstat"] {
        let (x, y) = (a.join(format!("pile.{ext}")), b.join(format!("pile.{ext}")));
        assert!(
            std::fs::read(&x).unwrap() == std::fs::read(&y).unwrap(),
            "{} differs from {}",
            x.display(),
            y.display()
        );
    }
    let out = ok(&mercury(&[&"info", &a.join("pile.restart")]));
    assert!(out.contains(&format!("step {}", whole.steps())), "{out}");
}

#[test]
fn resume_into_another_folder_with_paraview_output_and_quiet() {
    let dir = fresh_dir("resume-vtk");
    write_run(&dir, 5e-5);
    let out = dir.join("more");
    let o = mercury(&[&"resume", &dir.join("pile.restart"), &"--tmax", &"1e-4", &"--out", &out, &"--vtk", &"--quiet"]);
    ok(&o);
    // --quiet leaves only warnings (the pile's dt is t_c/14, below the recommended t_c/50).
    let err = stderr(&o);
    assert!(err.lines().all(|l| l.starts_with("pile: warning: ")), "--quiet: {err}");
    let ene = std::fs::read_to_string(out.join("pile.ene")).unwrap();
    assert!(ene.starts_with("            time"), "a fresh .ene starts with its header");
    let info = ok(&mercury(&[&"info", &out.join("pile.pvd")]));
    assert!(info.contains("points per data set: 4"), "{info}");
    assert!(out.join("pile_walls.pvd").exists());
}

#[test]
fn resume_errors_name_the_file() {
    let dir = fresh_dir("resume-errors");
    write_run(&dir, 5e-5);
    fails_with(&mercury(&[&"resume", &dir.join("nothing.restart")]), &["nothing.restart"]);
    fails_with(&mercury(&[&"resume", &dir.join("pile.data")]), &["expected a restart file (.restart)"]);
    let text = std::fs::read_to_string(dir.join("pile.restart")).unwrap();
    let cut = dir.join("cut.restart");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    fails_with(&mercury(&[&"resume", &cut]), &["cut.restart:"]);
    let o = mercury(&[&"resume", &dir.join("pile.restart"), &"--tmax=-1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--tmax"), "{}", stderr(&o));
}

#[test]
fn the_help_lists_the_subcommands() {
    let out = ok(&mercury(&[&"--help"]));
    for cmd in ["plot", "info", "convert", "resume", "run", "check"] {
        assert!(out.contains(cmd), "{cmd} missing: {out}");
    }
}

/// `plot` draws every file a run writes: a `.data` record (by number or time), a profile, a
/// discharge curve, a track; `--x`/`--y` pick columns.
#[test]
fn plot_draws_records_profiles_discharges_and_tracks() {
    let dir = fresh_dir("plot-kinds");
    write_run(&dir, 2e-4);
    let svg = dir.join("rec.svg");
    let out = ok(&mercury(&[
        &"plot",
        &dir.join("pile.data"),
        &"--time",
        &"1e-4",
        &"--x",
        &"x",
        &"--y",
        &"vz",
        &"--out",
        &svg,
    ]));
    assert!(out.contains("record 10 (t = 0.0001), 4 particles"), "{out}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains(">\nvz\n</text>") && text.contains(">\nx\n</text>"), "axis labels");
    assert_eq!(text.matches("<circle").count(), 4, "one marker per particle");
    let out = ok(&mercury(&[&"plot", &dir.join("pile.data"), &"--record", &"-1", &"--out", &svg]));
    assert!(out.contains("record 20 (t = 0.0002)"), "{out}");

    let profile = dir.join("run.profile");
    std::fs::write(
        &profile,
        format!(
            "# samples 3 axis 2 area 50\n{}\n0.25 0.6 1.1 0.5 0 0 1 1 1 0 0.2 0 0 0 0 0\n0.75 0.5 1 0.9 0 0 1 1 1 0 0.2 0 0 0 0 0\n\
             1.25 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n",
            mercury::io::flows::PROFILE_HEADER
        ),
    )
    .unwrap();
    // The empty top bin has no velocity: not drawn at vx = 0, but its solid fraction 0 is.
    let out = ok(&mercury(&[&"plot", &profile, &"--out", &svg]));
    assert!(out.contains("3 bins (1 empty, not drawn)"), "{out}");
    let out = ok(&mercury(&[&"plot", &profile, &"--x", &"solidFraction", &"--out", &dir.join("phi.svg")]));
    assert!(out.contains("3 bins") && !out.contains("empty"), "{out}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("run: depth profile") && text.contains(">\nvx\n</text>") && text.contains(">\nz\n</text>"));
    let out = ok(&mercury(&[&"info", &profile]));
    assert!(out.contains("samples: 3, depth axis z") && out.contains("largest solid fraction: 0.6 at 0.25"), "{out}");

    let discharge = dir.join("run.discharge");
    mercury::io::flows::write_discharge(
        &discharge,
        &[("outlet", 5.0)],
        &[
            mercury::DischargeRecord { time: 1.0, mass: 0.5, count: 1 },
            mercury::DischargeRecord { time: 3.0, mass: 2.5, count: 5 },
        ],
    )
    .unwrap();
    let out = ok(&mercury(&[&"plot", &discharge, &"--y", &"count", &"--out", &svg]));
    assert!(out.contains("2 records, t = 1 .. 3"), "{out}");
    let out = ok(&mercury(&[&"info", &discharge]));
    assert!(out.contains("outlet: 5") && out.contains("discharged: 5 particles, mass 2.5"), "{out}");
    assert!(out.contains("mean rate over the records: 1 mass per unit time"), "{out}");
}

/// An empty `.data` file is an error (not 0 records), and `convert` writes no `.pvd` for it;
/// a binary file is named as not text, once (not the OS's text twice).
#[test]
fn empty_and_binary_files_are_errors_said_once() {
    let dir = fresh_dir("empty");
    let empty = dir.join("empty.data");
    std::fs::write(&empty, "").unwrap();
    fails_with(&mercury(&[&"info", &empty]), &["empty.data:1: header: the file is empty: no records"]);
    fails_with(&mercury(&[&"convert", &empty, &"--to", &"vtk"]), &["the file is empty"]);
    assert!(!dir.join("vtk").join("empty.pvd").exists(), "no empty collection");
    let bin = dir.join("bin.ene");
    std::fs::write(&bin, b"time\n\xff\xfe\x00").unwrap();
    let line = fails_with(&mercury(&[&"info", &bin]), &["bin.ene:2: text: not UTF-8 text (byte 6 is not"]);
    assert_eq!(line.matches("UTF-8").count(), 1, "{line}");
    let missing = dir.join("nothing.ene");
    let line = fails_with(&mercury(&[&"plot", &missing]), &["nothing.ene"]);
    assert_eq!(line.matches("No such file").count() + line.matches("no such file").count(), 1, "{line}");
}
