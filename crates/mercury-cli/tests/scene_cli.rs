//! `mercury run` and `mercury check` on scene files, as a user runs them.

mod common;

use common::{fails_with, mercury, ok, stderr, stdout};
use std::path::{Path, PathBuf};
use std::process::Output;

use mercury::prelude::*;

fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir("scene-cli-tests", name)
}

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// A small 3D scene: two species, a floor, three spheres (one fixed), in TOML.
const PILE: &str = r#"
name = "pile"
dimension = 3
gravity = [0, 0, -9.81]
time_step = 1e-5
tmax = 2e-4

[domain]
min = [-0.01, -0.01, 0]
max = [0.01, 0.01, 0.02]

[[species]]
name = "sand"
density = 2500
normal = { law = "linear", stiffness = 1e3, dissipation = 0.01 }

[[species]]
name = "light"
density = 1000
normal = { law = "linear", stiffness = 3e3 }

[[wall]]
kind = "infinite"
normal = [0, 0, -1]
position = 0

[[particle]]
position = [0, 0, 0.00099]
radius = 0.001
velocity = [0.1, 0, -0.2]

[[particle]]
position = [0.00199, 0, 0.001]
radius = 0.001
species = "light"
angular_velocity = [0, 0, 2]

[[particle]]
position = [-0.00199, 0, 0.001]
radius = 0.001
fixed = true

[output]
save_count = 1
"#;

/// The same scene built in Rust.
fn pile_in_rust() -> Simulation {
    common::pile(2e-4)
}

#[test]
fn run_writes_what_the_same_scene_built_in_rust_writes() {
    let dir = fresh_dir("run-pile");
    let scene = dir.join("pile.toml");
    std::fs::write(&scene, PILE).unwrap();
    let o = mercury(&[&"run", &scene, &"--out", &dir.join("toml")]);
    ok(&o);
    let err = stderr(&o);
    assert!(err.contains("pile: 3 particles, 1 wall, starting, running to t = 0.0002"), "{err}");
    assert!(err.contains("steps, t = ") && err.contains("particle-steps/s"), "{err}");
    assert!(!err.contains('\r') && !err.contains('\x1b'), "no progress bar when stderr is not a terminal: {err:?}");
    let rust = dir.join("rust");
    let mut sim = pile_in_rust();
    let mut out = FileOutput::new(&rust, "pile", OutputSettings::every(1)).unwrap();
    sim.solve(&mut NoHooks, &mut out).unwrap();
    drop(out);
    for ext in ["data", "fstat", "ene", "restart"] {
        let (a, b) = (dir.join("toml").join(format!("pile.{ext}")), rust.join(format!("pile.{ext}")));
        let (mut x, y) = (std::fs::read_to_string(&a).unwrap(), std::fs::read_to_string(&b).unwrap());
        if ext == "restart" {
            // After mercury's own sections of the trailing block the scene run's restart
            // holds its hooks' sections: who wrote it, the state of its actions, the scene
            // file (lines the layout cannot hold as they are quoted).
            let at = x.find("\n[run]\n").expect("the scene run's sections") + 1;
            let tail = x.split_off(at);
            assert!(tail.starts_with("[run]\nwriter scene\npath "), "{tail}");
            assert!(tail.contains("\n[scene.actions]\nprofile off\n[scene.toml]\n"), "{tail}");
            assert!(tail.contains("\nname = \"pile\"\n") && tail.contains("\n\"[domain]\"\n"), "{tail}");
        }
        assert!(x == y, "{} differs from {}", a.display(), b.display());
    }
}

#[test]
fn run_quiet_tmax_and_paraview_output() {
    let dir = fresh_dir("run-quiet");
    let scene = dir.join("pile.toml");
    std::fs::write(&scene, PILE.replace("save_count = 1", "save_count = 5\nvtk = true")).unwrap();
    let o = mercury(&[&"run", &scene, &"--out", &dir, &"--quiet", &"--tmax", &"1e-4"]);
    ok(&o);
    // --quiet leaves only warnings (the pile's dt is t_c/14, below the recommended t_c/50).
    let err = stderr(&o);
    assert!(err.lines().all(|l| l.starts_with("pile: warning: ")), "--quiet: {err}");
    let info = ok(&mercury(&[&"info", &dir.join("pile.restart")]));
    assert!(info.contains("step 10"), "--tmax 1e-4 at dt 1e-5 is 10 steps: {info}");
    let info = ok(&mercury(&[&"info", &dir.join("pile.pvd")]));
    assert!(info.contains("points per data set: 3"), "{info}");
    // Records at steps 0, 5 and 10.
    assert!(dir.join("pile_2.vtu").exists() && !dir.join("pile_3.vtu").exists());
}

/// The names of the files in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

#[test]
fn run_writes_the_files_asked_for_and_no_other() {
    let dir = fresh_dir("files");
    let scene = dir.join("pile.toml");
    std::fs::write(&scene, PILE.replace("save_count = 1", "save_count = 5\nvtk = true")).unwrap();
    // The scene's default: the four files and ParaView's, said when the run starts and ends.
    let out = dir.join("default");
    let err = stderr(&mercury(&[&"run", &scene, &"--out", &out, &"--tmax", &"1e-4"]));
    assert!(
        err.contains(
            "pile: output: .data every 5 steps, .fstat every 5 steps, .ene every 5 steps, .restart every 5 steps, \
             .vtu/.pvd every 5 steps"
        ),
        "{err}"
    );
    assert!(err.contains(".data, .fstat, .ene, .restart and pile.pvd (ParaView)"), "{err}");
    let mut want = vec!["pile.data", "pile.ene", "pile.fstat", "pile.pvd", "pile.restart", "pile_walls.pvd"];
    want.extend(["pile_0.vtu", "pile_1.vtu", "pile_2.vtu", "pile_walls_0.vtu"]);
    want.sort_unstable();
    assert_eq!(listing(&out), want);
    // Everything off but ParaView's files: only those.
    let out = dir.join("vtk-only");
    let err = stderr(&mercury(&[&"run", &scene, &"--out", &out, &"--tmax", &"1e-4", &"--files", &"none"]));
    assert!(err.contains("pile: output: .vtu/.pvd every 5 steps"), "{err}");
    assert!(listing(&out).iter().all(|f| f.ends_with(".vtu") || f.ends_with(".pvd")), "{:?}", listing(&out));
    // Everything off: an empty folder.
    std::fs::write(&scene, PILE).unwrap();
    let out = dir.join("none");
    let err = stderr(&mercury(&[&"run", &scene, &"--out", &out, &"--tmax", &"1e-4", &"--files", &"none"]));
    assert!(err.contains("pile: output: no files") && err.contains("pile: wrote no files"), "{err}");
    assert_eq!(listing(&out), Vec::<String>::new());
    // A subset, a file switched on at the interval of the others.
    let out = dir.join("ene");
    ok(&mercury(&[&"run", &scene, &"--out", &out, &"--tmax", &"1e-4", &"--files", &"ene,data", &"--quiet"]));
    assert_eq!(listing(&out), ["pile.data", "pile.ene"]);
    // Files this scene does not write, and `none` with a file.
    fails_with(
        &mercury(&[&"run", &scene, &"--out", &out, &"--files", &"profile"]),
        &[
            "--files: this run writes no profile file; expected some of data, fstat, ene, restart, xyz, dump, mbin, none",
        ],
    );
    fails_with(
        &mercury(&[&"run", &scene, &"--out", &out, &"--files", &"none,ene"]),
        &["`none` cannot be combined with other files"],
    );
}

#[test]
fn check_prints_what_will_be_simulated() {
    let dir = fresh_dir("check");
    let scene = dir.join("pile.toml");
    std::fs::write(&scene, PILE).unwrap();
    let out = ok(&mercury(&[&"check", &scene]));
    assert!(out.contains("valid scene \"pile\""), "{out}");
    assert!(out.contains("particles: 3 (1 fixed)"), "{out}");
    assert!(out.contains("walls: 1"), "{out}");
    assert!(out.contains("kernel: linear (vectorised") || out.contains("kernel: linear (scalar)"), "{out}");
    assert!(out.contains("broad phase: brute force"), "{out}");
    // Pair sand-sand (two free sand spheres of radius 1 mm: reduced mass m/2), against the
    // closed form of the linear spring-dashpot.
    let m = 0.5 * 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-9;
    let (k, g) = (1e3, 0.01);
    let w = (k / m - (g / (2.0 * m)).powi(2)).sqrt();
    let tc = std::f64::consts::PI / w;
    let e = (-g / (2.0 * m) * tc).exp();
    let line = out.lines().find(|l| l.contains("sand-sand:")).unwrap_or_else(|| panic!("{out}"));
    // As printed: four significant digits (three for t_c/dt), the helper every message uses.
    let (tc_s, e_s, r_s) = (mercury::fmt::num(tc), mercury::fmt::num(e), mercury::fmt::sig(tc / 1e-5, 3));
    assert!(line.contains(&format!("t_c = {tc_s}, e = {e_s}, t_c/dt = {r_s};")), "{tc_s} {e_s} {r_s}: {line}");
    assert_eq!((tc_s.as_str(), e_s.as_str(), r_s.as_str()), ("0.0002279", "0.8044", "22.8"), "{line}");
    // Species 1 is elastic.
    let line = out.lines().find(|l| l.contains("light-light:")).unwrap_or_else(|| panic!("{out}"));
    assert!(line.contains("e = 1,"), "{line}");
    assert!(out.contains("sand-wall(sand):"), "{out}");
    assert!(out.contains("output: .data every 1 steps"), "{out}");
}

#[test]
fn every_example_checks() {
    let mut n = 0;
    for entry in std::fs::read_dir(examples()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let o = mercury(&[&"check", &path]);
            let out = ok(&o);
            assert!(out.contains("valid scene"), "{}: {out}", path.display());
            // A shipped scene never warns about itself at its own defaults: its restitution
            // error bound is within the tolerance, named by species as the contact lines are.
            let all = format!("{out}{}", stderr(&o));
            assert!(!all.to_lowercase().contains("warning"), "{}: {all}", path.display());
            let acc = out.lines().find(|l| l.contains("restitution error at most")).unwrap_or("");
            assert!(acc.ends_with("tolerance 1 %): ok") && !acc.contains("species 0"), "{}: {out}", path.display());
            n += 1;
        }
    }
    assert!(n >= 8, "the seven drivers' scenes (hourglass in 2D and 3D) at least: {n}");
    let out = ok(&mercury(&[&"check", &examples().join("free_cooling.toml")]));
    assert!(out.contains("particles: 2000 (0 fixed)"), "{out}");
    assert!(out.contains("periodic: x, y"), "{out}");
    let out = ok(&mercury(&[&"check", &examples().join("hourglass.toml")]));
    assert!(out.contains("rolling mu_r = 0.2, torsion mu_o = 0.1 (lever arm 2R*)"), "{out}");
    assert!(out.contains("(grain-grain, t_c/50.4;"), "{out}");
    let out = ok(&mercury(&[&"check", &examples().join("elastic_collision.toml")]));
    // t_c = 2e-5 by construction, dt = t_c / 50.
    assert!(out.contains("t_c = 2e-5") && out.contains("t_c/dt = 50;"), "{out}");
}

/// Writes `PILE` with `from` replaced by `to` and runs `mercury check` on it.
fn check_edited(dir: &Path, from: &str, to: &str) -> Output {
    assert!(PILE.contains(from), "{from}");
    let path = dir.join("edited.toml");
    std::fs::write(&path, PILE.replacen(from, to, 1)).unwrap();
    mercury(&[&"check", &path])
}

/// 1-based line of the first occurrence of `needle` in `PILE` after the edit.
fn line_in(text: &str, needle: &str) -> usize {
    text[..text.find(needle).unwrap()].matches('\n').count() + 1
}

#[test]
fn scene_errors_name_the_line_the_field_and_the_accepted_values() {
    let dir = fresh_dir("errors");
    // An unknown key: the line, the table and the keys it accepts.
    let text = PILE.replacen("density = 2500", "densty = 2500", 1);
    let l = line_in(&text, "densty");
    fails_with(
        &check_edited(&dir, "density = 2500", "densty = 2500"),
        &[&format!("edited.toml:{l}:"), "species[0].densty", "unknown field `densty`", "`density`", "`normal`"],
    );
    // An unknown law: the accepted names.
    let l = line_in(PILE, "law = \"linear\", stiffness = 1e3");
    fails_with(
        &check_edited(&dir, "law = \"linear\", stiffness = 1e3", "law = \"lineer\", stiffness = 1e3"),
        &[
            &format!(":{l}:"),
            "species[0].normal.law",
            "unknown variant `lineer`",
            "`linear`",
            "`hertz`",
            "`walton-braun`",
        ],
    );
    // A value out of range.
    let l = line_in(PILE, "stiffness = 3e3");
    fails_with(
        &check_edited(&dir, "stiffness = 3e3", "stiffness = -3e3"),
        &[&format!(":{l}:"), "species[1].normal.stiffness", "expected a finite number > 0, got -3000"],
    );
    // A wrong type.
    let l = line_in(PILE, "density = 1000");
    fails_with(
        &check_edited(&dir, "density = 1000", "density = \"heavy\""),
        &[&format!(":{l}:"), "species[1].density", "invalid type: string \"heavy\", expected f64"],
    );
    // A parameter the law does not take: what it does take.
    fails_with(
        &check_edited(&dir, "stiffness = 3e3 }", "stiffness = 3e3, youngs_modulus = 1e9 }"),
        &["species[1].normal.youngs_modulus", "does not apply to law \"linear\"", "`stiffness` and `dissipation`"],
    );
    // Restitution out of (0, 1].
    fails_with(
        &check_edited(&dir, "stiffness = 3e3 }", "collision_time = 1e-3, restitution = 1.5, radius = 1e-3 }"),
        &["species[1].normal.restitution", "expected a number in (0, 1], got 1.5"],
    );
    // Not finite.
    fails_with(
        &check_edited(&dir, "time_step = 1e-5", "time_step = nan"),
        &["time_step", "expected a finite number > 0, got NaN"],
    );
    // A time step that is neither a number nor "auto".
    fails_with(
        &check_edited(&dir, "time_step = 1e-5", "time_step = \"fast\""),
        &["time_step", "invalid value: string \"fast\", expected a number > 0 or \"auto\""],
    );
    // "auto" is accepted and `check` says what it picks.
    let text = ok(&check_edited(&dir, "time_step = 1e-5", "time_step = \"auto\""));
    assert!(text.contains("(auto: t_c/50 of the shortest contact)"), "{text}");
    // A zero wall normal.
    let l = line_in(PILE, "normal = [0, 0, -1]");
    fails_with(
        &check_edited(&dir, "normal = [0, 0, -1]", "normal = [0, 0, 0]"),
        &[&format!(":{l}:"), "wall[0].normal", "non-zero vector"],
    );
    // A particle outside the domain.
    let l = line_in(PILE, "position = [0.00199, 0, 0.001]");
    fails_with(
        &check_edited(&dir, "position = [0.00199, 0, 0.001]", "position = [0.02, 0, 0.001]"),
        &[&format!(":{l}:"), "particle[1].position", "outside the domain: x must lie in [-0.01, 0.01]"],
    );
    // A species that does not exist: the defined ones.
    fails_with(
        &check_edited(&dir, "species = \"light\"", "species = \"heavy\""),
        &["particle[1].species", "species \"heavy\" does not exist; defined: \"light\", \"sand\""],
    );
    // A vector of the wrong length.
    fails_with(
        &check_edited(&dir, "gravity = [0, 0, -9.81]", "gravity = [0]"),
        &["gravity", "expected 2 or 3 numbers"],
    );
    // A missing key.
    fails_with(&check_edited(&dir, "tmax = 2e-4\n", "\n"), &["missing field `tmax`"]);
    // TOML syntax.
    let l = line_in(PILE, "tmax = 2e-4");
    fails_with(&check_edited(&dir, "tmax = 2e-4", "tmax = = 2e-4"), &[&format!(":{l}:"), "tmax"]);
    // The same errors from `mercury run`, which then writes nothing.
    let path = dir.join("bad.toml");
    std::fs::write(&path, PILE.replacen("dimension = 3", "dimension = 4", 1)).unwrap();
    let out = dir.join("nothing");
    fails_with(&mercury(&[&"run", &path, &"--out", &out]), &["bad.toml:3:", "dimension", "expected 2 or 3, got 4"]);
    assert!(!out.exists(), "no output folder for a bad scene");
}

#[test]
fn missing_and_misnamed_files() {
    let dir = fresh_dir("missing");
    fails_with(&mercury(&[&"check", &dir.join("nothing.toml")]), &["cannot read", "nothing.toml"]);
    fails_with(&mercury(&[&"run", &dir.join("nothing.toml")]), &["cannot read", "nothing.toml"]);
    std::fs::write(dir.join("scene.txt"), PILE).unwrap();
    fails_with(&mercury(&[&"check", &dir.join("scene.txt")]), &["expected a scene file (.toml)"]);
    let o = mercury(&[&"run", &dir.join("scene.toml"), &"--tmax=-1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--tmax"), "{}", stderr(&o));
}

/// `mercury run SCENE --restart FILE` continues a run: a run stopped at t = 0.5 and
/// continued to t = 1 writes the same `.data` and `.ene` files as a run straight to t = 1,
/// plus the first run's final record (a run always writes its final state): the restart
/// records the files' lengths, the resumed run cuts them back to them and appends.
#[test]
fn run_continues_from_a_restart_identically() {
    let scene = examples().join("free_fall.toml");
    let straight = fresh_dir("restart-straight");
    ok(&mercury(&[&"run", &scene, &"--quiet", &"--out", &straight, &"--tmax", &"1.0"]));
    let split = fresh_dir("restart-split");
    ok(&mercury(&[&"run", &scene, &"--quiet", &"--out", &split, &"--tmax", &"0.5"]));
    let restart = split.join("free_fall.restart");
    // No --tmax: the scene's tmax (1.0) applies, not the 0.5 the restart was written with.
    ok(&mercury(&[&"run", &scene, &"--quiet", &"--restart", &restart]));
    // (extension, lines of one record: .data has a header and one line per particle)
    for (ext, record_lines) in [("data", 2), ("ene", 1)] {
        let read = |d: &Path| std::fs::read_to_string(d.join(format!("free_fall.{ext}"))).unwrap();
        let (a, b) = (read(&straight), read(&split));
        let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
        assert!(a.len() > 100);
        assert_eq!(b.len(), a.len() + record_lines, ".{ext}: one extra record");
        // The extra record is where the two files first differ; without it they are equal.
        let at = a.iter().zip(&b).position(|(x, y)| x != y).expect("the files differ");
        let extra = &b[at..at + record_lines];
        let first = extra[0].split_whitespace().collect::<Vec<_>>();
        let time: f64 = first[if ext == "data" { 1 } else { 0 }].parse().unwrap();
        assert!((0.5..0.5 + 1e-3).contains(&time), ".{ext}: the extra record is at t = {time}");
        let without: Vec<&str> = b[..at].iter().chain(&b[at + record_lines..]).copied().collect();
        assert!(without == a, ".{ext} differs after the restart");
    }
}

/// `--set KEY=VALUE` overrides a scene key and is checked exactly like the file: the run
/// writes the same bytes as a copy of the file saying so, and errors in an overridden value
/// name the override (not a line of the file).
#[test]
fn set_overrides_keys_and_errors_name_the_override() {
    let dir = fresh_dir("set");
    let scene = dir.join("pile.toml");
    std::fs::write(&scene, PILE).unwrap();
    let out = ok(&mercury(&[&"check", &scene, &"--set", &"species.sand.density=3000", &"--set", &"tmax=1e-4"]));
    assert!(out.contains("--set species.sand.density=3000") && out.contains("density 3000"), "{out}");
    assert!(out.contains("tmax = 0.0001 (10 steps)"), "{out}");
    // The same as the edited file, byte for byte.
    let a = dir.join("set");
    ok(&mercury(&[
        &"run",
        &scene,
        &"--quiet",
        &"--out",
        &a,
        &"--set",
        &"species[0].density=3000",
        &"--set",
        &"wall.0.position=-1e-4",
    ]));
    let edited = dir.join("edited.toml");
    std::fs::write(
        &edited,
        PILE.replacen("density = 2500", "density = 3000", 1).replacen("position = 0\n", "position = -1e-4\n", 1),
    )
    .unwrap();
    let b = dir.join("edited");
    ok(&mercury(&[&"run", &edited, &"--quiet", &"--out", &b]));
    for ext in ["data", "fstat", "ene"] {
        let read = |d: &Path| std::fs::read(d.join(format!("pile.{ext}"))).unwrap();
        assert!(read(&a) == read(&b), ".{ext} differs between --set and the edited file");
    }
    // Errors name the override, the field and what is accepted.
    fails_with(
        &mercury(&[&"check", &scene, &"--set", &"species.sand.normal.stiffness=-1"]),
        &[
            "pile.toml: --set species.sand.normal.stiffness=-1: species[0].normal.stiffness:",
            "expected a finite number > 0, got -1",
        ],
    );
    fails_with(
        &mercury(&[&"check", &scene, &"--set", &"species.rock.density=1"]),
        &["--set species.rock.density=1", "species has no entry named `rock`; its names are `sand`, `light`"],
    );
    fails_with(
        &mercury(&[&"check", &scene, &"--set", &"densty=1"]),
        &["--set densty=1: densty: unknown field `densty`"],
    );
    fails_with(&mercury(&[&"check", &scene, &"--set", &"tmax"]), &["--set tmax: expected KEY=VALUE"]);
    fails_with(&mercury(&[&"check", &scene, &"--set", &"tmax=\"long\""]), &["--set tmax=\"long\": tmax: invalid type"]);
    // A table's missing key that the override caused is still reported at the file's line,
    // with the override named.
    fails_with(
        &mercury(&[&"check", &scene, &"--set", &"species.sand.normal.law=hertz"]),
        &["--set species.sand.normal.law=hertz"],
    );
}

/// `mercury run` takes the drivers' options (`--dt`, `--integrator`, `--escape`,
/// `--vtk-format`, `--track`, `--threads`) and `check` the ones that change the analysis.
#[test]
fn run_and_check_take_the_drivers_options() {
    let dir = fresh_dir("options");
    let scene = dir.join("pile.toml");
    std::fs::write(&scene, PILE).unwrap();
    let out = ok(&mercury(&[&"check", &scene, &"--tmax", &"1e-4", &"--dt", &"2e-6", &"--integrator", &"forest-ruth"]));
    assert!(out.contains("dt = 2e-6; tmax = 0.0001 (50 steps); integrator forest-ruth"), "{out}");
    let o = mercury(&[
        &"run",
        &scene,
        &"--out",
        &dir.join("a"),
        &"--dt",
        &"auto",
        &"--integrator",
        &"velocity-verlet-half-step",
        &"--escape",
        &"delete",
        &"--vtk-format",
        &"binary",
        &"--track",
        &"0,2",
        &"--track-every",
        &"5",
        &"--threads",
        &"1",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("dt auto: dt = "), "{err}");
    assert!(err.contains(".track every 5 steps (particles id 0, 2)"), "{err}");
    assert!(err.contains("integrator velocity-verlet-half-step"), "{err}");
    let vtu = std::fs::read_to_string(dir.join("a").join("pile_0.vtu")).unwrap();
    assert!(vtu.contains("format=\"binary\""), "--vtk-format binary implies --vtk");
    let track = mercury::io::read_track(&dir.join("a").join("pile.track")).unwrap();
    assert!(track.len() >= 4 && track.iter().all(|r| r.id == 0 || r.id == 2), "{track:?}");
    assert_eq!(track[0].position, DVec3::new(0.0, 0.0, 0.00099), "particle 0 at the start");
    // Negative numbers are read as numbers and refused as such.
    let o = mercury(&[&"run", &scene, &"--tmax", &"-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("invalid value '-1' for '--tmax <T>': must be zero or positive"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("-- -1"), "no clap tip about '--': {}", stderr(&o));
}

/// A scene's `[track]`: ids checked against the particles, records every N steps.
#[test]
fn scene_tracks_particles() {
    let dir = fresh_dir("track");
    let scene = dir.join("pile.toml");
    std::fs::write(&scene, format!("{PILE}\n[track]\nids = [1]\nevery = 4\n")).unwrap();
    let out = ok(&mercury(&[&"check", &scene]));
    assert!(out.contains("track: particles id 1 every 4 steps"), "{out}");
    ok(&mercury(&[&"run", &scene, &"--quiet", &"--out", &dir]));
    let rows = mercury::io::read_track(&dir.join("pile.track")).unwrap();
    // Steps 0, 4, ..., 20: six records of particle 1.
    assert_eq!(rows.len(), 6, "{rows:?}");
    assert!(rows.iter().all(|r| r.id == 1));
    let info = ok(&mercury(&[&"info", &dir.join("pile.track")]));
    assert!(info.contains("particles: 1 (id 1)") && info.contains("id 1: 6 records"), "{info}");
    std::fs::write(&scene, format!("{PILE}\n[track]\nids = [7]\n")).unwrap();
    fails_with(
        &mercury(&[&"check", &scene]),
        &["track.ids[0]: no particle has id 7: the scene's 3 particles have ids 0 .. 2"],
    );
    // `--files` leaves it out like any other file.
    std::fs::write(&scene, format!("{PILE}\n[track]\nids = [1]\n")).unwrap();
    let d2 = dir.join("none");
    ok(&mercury(&[&"run", &scene, &"--quiet", &"--out", &d2, &"--files", &"ene"]));
    assert!(!d2.join("pile.track").exists());
}

#[test]
fn check_and_run_cover_the_rolling_dashpot() {
    let dir = fresh_dir("rolling_dashpot");
    // A viscous rolling resistance on sand: beta = 10 gamma_r / m on the wall, beta dt = 0.9,
    // above 0.8 x the velocity Verlet limit beta dt = 1 (the normal spring alone is stable).
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-9;
    let gamma = 0.9 / 1e-5 * m / 10.0;
    let from = "normal = { law = \"linear\", stiffness = 1e3, dissipation = 0.01 }\n";
    let to = format!("{from}rolling = {{ dissipation = {gamma}, coefficient = 0.1 }}\n");
    // `check` prints the analysis and, like `run`, refuses the scene (exit 1).
    let o = check_edited(&dir, from, &to);
    assert_eq!(o.status.code(), Some(1), "check refuses what run refuses: {}", stderr(&o));
    assert!(stderr(&o).contains("rolling dashpot"), "{}", stderr(&o));
    let out = stdout(&o);
    // Rolling without torsion: labelled by its parts (MercuryDPM's class would be
    // LinearViscoelasticFrictionSpecies, with torsion zero).
    assert!(out.contains("\"sand\": LinearViscoelasticRollingSpecies"), "{out}");
    let line = out.lines().find(|l| l.contains("sand-wall(sand):")).unwrap_or_else(|| panic!("{out}"));
    assert!(line.contains("set by the rolling dashpot"), "{line}");
    assert!(out.contains("UNSTABLE: dt exceeds the limit"), "{out}");
    let scene = dir.join("edited.toml");
    fails_with(
        &mercury(&[&"run", &scene, &"--quiet", &"--out", &dir.join("out")]),
        &["stability limit", "rolling dashpot"],
    );
}

/// Writes `PILE` with `edits` applied into `dir/NAME.toml` and returns its path.
fn pile_with(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = PILE.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// `mercury check` exits 1 on the scenes `mercury run` refuses before its first step (the
/// three a new user met: a time step `check` itself printed as UNSTABLE, a particle inside a
/// wall, two particles at the same point), with the same message; `mercury run` refuses
/// them as bad input (exit 1, before any step) instead of stopping at step 10.
#[test]
fn check_fails_where_run_would_refuse() {
    let dir = fresh_dir("check-refuses");
    type Case<'a> = (&'a str, &'a [(&'a str, &'a str)], &'a [&'a str]);
    let cases: [Case; 3] = [
        ("unstable", &[("time_step = 1e-5", "time_step = 2e-4")], &["time step 0.0002 is above the stability limit"]),
        (
            "in_wall",
            &[(
                "[[particle]]\nposition = [0, 0, 0.00099]",
                "[[wall]]\nkind = \"cuboid\"\nmin = [-0.004, -0.004, 0.008]\nmax = [0.004, 0.004, 0.016]\n\n\
                 [[particle]]\nposition = [0, 0, 0.012]\nradius = 0.001\n\n[[particle]]\nposition = [0, 0, 0.00099]",
            )],
            &["before the first step", "overlaps wall 1"],
        ),
        (
            "same_point",
            &[("position = [-0.00199, 0, 0.001]", "position = [0.00199, 0, 0.001]")],
            &["before the first step", "particles id 1 and id 2", "overlap by 2 of the smaller radius"],
        ),
    ];
    for (name, edits, needles) in cases {
        let scene = pile_with(&dir, name, edits);
        let o = mercury(&[&"check", &scene]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{name}: check must fail\n{}\n{err}", stdout(&o));
        assert!(err.contains("`mercury run` would refuse this scene"), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: '{n}' not in {err}");
        }
        assert!(!stdout(&o).contains("pre-run checks: passed"), "{name}");
        if name == "unstable" {
            assert!(stdout(&o).contains("UNSTABLE"), "check prints it as unstable: {}", stdout(&o));
        }
        let out = dir.join(format!("{name}-run"));
        let o = mercury(&[&"run", &scene, &"--out", &out, &"--quiet"]);
        let run_err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{name}: run refuses as bad input: {run_err}");
        for n in needles {
            assert!(run_err.contains(n), "{name}: run: '{n}' not in {run_err}");
        }
    }
    // The scene as it is passes.
    let out = ok(&mercury(&[&"check", &pile_with(&dir, "fine", &[])]));
    assert!(out.contains("pre-run checks: passed"), "{out}");
}

/// The memory guard: a scene whose particles need more memory than the machine has (here
/// `MERCURY_MEMORY_LIMIT`) is refused before they are created, with the estimate and the
/// limit; the same scene passes with room for it.
#[test]
fn scenes_too_large_for_memory_are_refused_before_allocating() {
    let dir = fresh_dir("memory");
    let scene = pile_with(
        &dir,
        "big",
        &[(
            "[output]",
            "[[random_fill]]\nmin = [-0.01, -0.01, 0.003]\nmax = [0.01, 0.01, 0.02]\ncount = 50000000\nradius = 1e-5\n\n[output]",
        )],
    );
    let run = |cmd: &str, limit: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_mercury"))
            .args([cmd, scene.to_str().unwrap(), "--quiet"].iter().filter(|a| cmd == "run" || **a != "--quiet"))
            .env("MERCURY_MEMORY_LIMIT", limit)
            .output()
            .unwrap()
    };
    for cmd in ["check", "run"] {
        let o = run(cmd, "1G");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert!(err.contains("50000003 particles need about"), "{cmd}: {err}");
        assert!(err.contains("more than the 1.074 GB this machine has (MERCURY_MEMORY_LIMIT=1G)"), "{cmd}: {err}");
        assert!(err.contains("refused before allocating them"), "{cmd}: {err}");
    }
}

/// `mercury resume` continues a scene's run with its actions still to come and their state
/// (here a wall that drops after the restart and a depth profile sampled on both sides of
/// it), from the restart file alone: the scene file may be gone. The profile equals the
/// uninterrupted run's, byte for byte, and so do the final positions.
#[test]
fn resume_rebuilds_the_scene_actions_from_the_restart() {
    let dir = fresh_dir("resume-actions");
    let scene = pile_with(
        &dir,
        "drop",
        &[
            ("tmax = 2e-4", "tmax = 4e-3"),
            (
                "[output]",
                "[[wall_change]]\ntime = 3e-3\nwall = 0\nnormal = [0, 0, -1]\nposition = -0.0005\n\n[profile]\naxis = \"z\"\nmin = 0\nmax = 0.004\nbins = 4\nfrom = 1e-3\ninterval = 2e-4\n\n[output]",
            ),
            ("save_count = 1", "save_count = 20"),
        ],
    );
    let straight = dir.join("straight");
    ok(&mercury(&[&"run", &scene, &"--out", &straight, &"--quiet"]));
    let split = dir.join("split");
    ok(&mercury(&[&"run", &scene, &"--out", &split, &"--quiet", &"--tmax", &"2e-3"]));
    std::fs::remove_file(&scene).unwrap();
    let o = mercury(&[&"resume", &split.join("pile.restart"), &"--tmax", &"4e-3"]);
    ok(&o);
    assert!(stderr(&o).contains("wrote") && stderr(&o).contains("pile.profile"), "{}", stderr(&o));
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(read(&split, "pile.profile"), read(&straight, "pile.profile"), "the profile continues its average");
    let last = |d: &Path| {
        let data = mercury::io::read_data(&d.join("pile.data")).unwrap();
        let r = data.last().unwrap().clone();
        (r.time, r.rows)
    };
    assert_eq!(last(&split), last(&straight), "the wall dropped at t = 3e-3 in the resumed run too");
    // A --tmax at or before the restart's time runs nothing: refused.
    let o = mercury(&[&"resume", &split.join("pile.restart"), &"--tmax", &"1e-3"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("--tmax 0.001 is not after the time of") && err.contains("nothing would run"), "{err}");
}
