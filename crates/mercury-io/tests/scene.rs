//! Scene files built into simulations: particle generators, walls, pair laws, species
//! changes, output settings.

use std::path::Path;

use mercury_core::contact::NormalModel;
use mercury_core::{DVec3, Hooks, Simulation};
use mercury_io::scene::BuiltScene;
use mercury_io::{FileKind, parse_scene};

fn build(text: &str) -> BuiltScene {
    parse_scene(text, Path::new("t.toml")).unwrap_or_else(|e| panic!("{e}")).build().unwrap_or_else(|e| panic!("{e}"))
}

fn build_err(text: &str) -> String {
    match parse_scene(text, Path::new("t.toml")) {
        Err(e) => e.to_string(),
        Ok(s) => s.build().err().map(|e| e.to_string()).unwrap_or_else(|| panic!("built: {text}")),
    }
}

const HEAD: &str = r#"
name = "t"
dimension = 3
time_step = 1e-5
tmax = 0.001
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
[[species]]
name = "a"
density = 1000
normal = { law = "linear", stiffness = 100 }
"#;

/// Smallest gap `|x_i - x_j| - r_i - r_j` over all pairs, with the minimum image along
/// periodic axes of length `len`.
fn min_gap(sim: &Simulation, periodic: [bool; 3], len: DVec3) -> f64 {
    let (x, r) = (sim.particles().position(), sim.particles().radius());
    let mut gap = f64::INFINITY;
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let mut d = x[i] - x[j];
            for a in 0..3 {
                if periodic[a] {
                    d[a] -= len[a] * (d[a] / len[a]).round();
                }
            }
            gap = gap.min(d.length() - r[i] - r[j]);
        }
    }
    gap
}

#[test]
fn random_fill_places_non_overlapping_particles_inside_the_region_reproducibly() {
    let fill = |seed: u64| {
        format!(
            "{HEAD}[[random_fill]]\nmin = [0.01, 0.01, 0.01]\nmax = [0.09, 0.09, 0.05]\ncount = 300\nradius_min = 0.003\n\
             radius_max = 0.005\nseed = {seed}\n"
        )
    };
    let a = build(&fill(1)).sim;
    let p = a.particles();
    assert_eq!(p.len(), 300);
    // Solid fraction of the region: about 0.22, a dense random fill.
    assert!(min_gap(&a, [false; 3], DVec3::ONE) >= 0.0, "overlap");
    for (x, r) in p.position().iter().zip(p.radius()) {
        assert!((0.003..=0.005).contains(r), "{r}");
        let lo = DVec3::new(0.01, 0.01, 0.01) + DVec3::splat(*r);
        let hi = DVec3::new(0.09, 0.09, 0.05) - DVec3::splat(*r);
        assert!(x.cmpge(lo).all() && x.cmple(hi).all(), "{x} with r = {r} leaves the region");
    }
    let b = build(&fill(1)).sim;
    assert_eq!(a.particles().position(), b.particles().position(), "same seed, same fill");
    let c = build(&fill(2)).sim;
    assert_ne!(a.particles().position(), c.particles().position(), "another seed, another fill");
}

#[test]
fn random_fill_avoids_earlier_particles_walls_and_periodic_images() {
    let text = format!(
        "{}\n[[wall]]\nkind = \"infinite\"\nnormal = [0, 0, -1]\nposition = -0.02\n\
         [[particle]]\nposition = [0.05, 0.05, 0.05]\nradius = 0.02\n\
         [[random_fill]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\ncount = 400\nradius = 0.004\nseed = 5\n",
        HEAD.replace("max = [0.1, 0.1, 0.1]\n", "max = [0.1, 0.1, 0.1]\nperiodic = [\"x\", \"y\"]\n")
    );
    let sim = build(&text).sim;
    assert_eq!(sim.particles().len(), 401);
    assert!(min_gap(&sim, [true, true, false], DVec3::splat(0.1)) >= 0.0, "overlap (periodic images included)");
    // The wall fills z < 0.02: every centre is at least a radius above it.
    let lowest = sim.particles().position().iter().map(|x| x.z).fold(f64::INFINITY, f64::min);
    assert!(lowest >= 0.02 + 0.004, "{lowest}");
}

#[test]
fn an_impossible_fill_says_how_far_it_got() {
    let text = format!(
        "{HEAD}[[random_fill]]\nmin = [0, 0, 0]\nmax = [0.02, 0.02, 0.02]\ncount = 100\nradius = 0.005\nmax_attempts = 50\n"
    );
    let e = build_err(&text);
    assert!(e.starts_with("t.toml:") && e.contains("random_fill[0]") && e.contains("of 100 particles"), "{e}");
}

#[test]
fn lattice_points_are_evenly_spaced_inside_the_box() {
    let text = format!(
        "{HEAD}[[lattice]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\ncounts = [3, 4, 2]\nlimit = 20\nradius = 0.005\n\
         velocity = [1, 0, 0]\n"
    );
    let sim = build(&text).sim;
    let x = sim.particles().position();
    assert_eq!(x.len(), 20, "limit");
    // x slowest, z fastest; spacing 0.1 / (n + 1).
    assert_eq!(x[0], DVec3::new(0.025, 0.02, 0.1 / 3.0));
    assert_eq!(x[1], DVec3::new(0.025, 0.02, 0.1 / 3.0 * 2.0));
    assert_eq!(x[2], DVec3::new(0.025, 0.04, 0.1 / 3.0));
    assert_eq!(x[8], DVec3::new(0.05, 0.02, 0.1 / 3.0));
    assert!(sim.particles().velocity().iter().all(|v| *v == DVec3::X));
}

#[test]
fn random_lattice_velocities_have_zero_mean_when_asked() {
    let text = format!(
        "{HEAD}[[lattice]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\ncounts = [5, 5, 5]\nradius = 0.005\n\
         random_velocity = 2\nseed = 9\nsubtract_mean_velocity = true\n"
    );
    let sim = build(&text).sim;
    let v = sim.particles().velocity();
    let mean = v.iter().fold(DVec3::ZERO, |a, b| a + *b) / v.len() as f64;
    assert!(mean.length() < 1e-14, "{mean}");
    // Uniform in [-2, 2] less the mean: the spread of a uniform distribution, 4/sqrt(12).
    let sd = (v.iter().map(|x| x.x * x.x).sum::<f64>() / v.len() as f64).sqrt();
    assert!((sd - 4.0 / 12f64.sqrt()).abs() < 0.2, "{sd}");
}

#[test]
fn every_wall_kind_builds_with_its_shape() {
    let walls = r#"
[[wall]]
kind = "infinite"
normal = [0, 0, -1]
point = [0, 0, 0.01]
[[wall]]
kind = "polyhedron"
planes = [{ normal = [0, 0, -1], point = [0, 0, 0.02] }, { normal = [1, 0, 0], point = [0.03, 0, 0] }]
[[wall]]
kind = "cuboid"
min = [0.04, 0.04, 0.04]
max = [0.05, 0.05, 0.05]
[[wall]]
kind = "prism"
points = [[0.01, 0.01, 0], [0.02, 0.01, 0], [0.015, 0.02, 0]]
[[wall]]
kind = "open-prism"
points = [[0.0, 0.05, 0], [0.05, 0.1, 0], [0.1, 0.05, 0]]
[[wall]]
kind = "cylinder"
origin = [0.05, 0.05, 0]
axis = [0, 0, 1]
radius = 0.05
[[wall]]
kind = "rod"
origin = [0.05, 0.05, 0]
axis = [0, 0, 1]
radius = 0.005
[[wall]]
kind = "cone"
origin = [0.05, 0.05, 0]
axis = [0, 0, 1]
radius = 0.01
height = 0.02
[[wall]]
kind = "funnel"
origin = [0.05, 0.05, 0.05]
axis = [0, 0, 1]
outlet = [0.01, 0]
rim = [0.04, 0.04]
motion = { kind = "linear", velocity = [0, 0, -0.1], start = 0.5 }
[[wall]]
kind = "axisymmetric"
origin = [0.05, 0.05, 0]
axis = [0, 0, 1]
profile = [[0.05, 0.035], [0.025, 0.03], [0.05, 0.025]]
angular_velocity = [0, 0, 3]
pivot = [0.05, 0.05, 0]
active_until = 0.9
"#;
    let sim = build(&format!("{HEAD}{walls}")).sim;
    let names: Vec<&str> = sim.walls().iter().map(|w| w.shape.name()).collect();
    assert_eq!(names.len(), 10);
    assert_eq!(names[0], "InfiniteWall");
    assert!(names[1..5].iter().all(|n| *n == "IntersectionOfWalls"), "{names:?}");
    assert!(names[5..].iter().all(|n| *n == "AxisymmetricIntersectionOfWalls"), "{names:?}");
    // The plane through (0, 0, 0.01): distance of a point 0.03 above it.
    assert!((sim.walls()[0].shape.distance(DVec3::new(0.3, 0.2, 0.04)) - 0.03).abs() < 1e-15);
    // Inside the cylinder of radius 0.05 about (0.05, 0.05): 0.02 from the axis, 0.03 from the wall.
    assert!((sim.walls()[5].shape.distance(DVec3::new(0.07, 0.05, 0.3)) - 0.03).abs() < 1e-15);
    assert_eq!(sim.walls()[9].angular_velocity(), DVec3::new(0.0, 0.0, 3.0));
}

#[test]
fn unmixable_species_need_a_pair_table() {
    let hertz = "[[species]]\nname = \"b\"\ndensity = 1000\nnormal = { law = \"hertz\", youngs_modulus = 1e6, \
                 poisson_ratio = 0.3, restitution = 0.9 }\n";
    let e = build_err(&format!("{HEAD}{hertz}"));
    assert!(e.contains("species \"b\" and \"a\"") || e.contains("species \"a\" and \"b\""), "{e}");
    assert!(e.contains("[[pair]]"), "{e}");
    let pair = "[[pair]]\nspecies = [\"a\", \"b\"]\nnormal = { law = \"linear\", stiffness = 50, dissipation = 0.1 }\n";
    let sim = build(&format!("{HEAD}{hertz}{pair}")).sim;
    match sim.species().pair(0, 1).normal {
        NormalModel::LinearViscoelastic(l) => assert_eq!((l.stiffness, l.dissipation), (50.0, 0.1)),
        n => panic!("{n:?}"),
    }
}

#[test]
fn a_species_change_acts_from_its_time_on() {
    let text = format!("{HEAD}[[species_change]]\ntime = 0.5\nspecies = \"a\"\ndissipation = 0.3\n");
    let BuiltScene { mut sim, mut hooks, .. } = build(&text);
    let gamma = |sim: &Simulation| match sim.species().get(0).unwrap().normal {
        NormalModel::LinearViscoelastic(l) => (l.stiffness, l.dissipation),
        n => panic!("{n:?}"),
    };
    hooks.actions_before_time_step(&mut sim);
    assert_eq!(gamma(&sim), (100.0, 0.0), "before t = 0.5");
    sim.restore_clock(0.5, 50_000).unwrap();
    hooks.actions_before_time_step(&mut sim);
    assert_eq!(gamma(&sim), (100.0, 0.3), "from t = 0.5 on");
    assert_eq!(hooks.describe(), vec!["t >= 0.5: species 0: dissipation 0.3".to_string()]);
}

#[test]
fn output_files_and_intervals() {
    let text = format!(
        "{HEAD}[output]\nsave_count = 7\nfiles = [\"ene\", \"restart\"]\nrestart_save_count = 70\nvtk = true\n"
    );
    let b = build(&text);
    assert_eq!(b.settings.data.kind, FileKind::NoFile);
    assert_eq!(b.settings.fstat.kind, FileKind::NoFile);
    assert_eq!((b.settings.ene.kind, b.settings.ene.save_count), (FileKind::OneFile, 7));
    assert_eq!((b.settings.restart.kind, b.settings.restart.save_count), (FileKind::OneFile, 70));
    assert!(b.vtk.is_some());
    let e = build_err(&format!("{HEAD}[output]\nsave_count = 0\n"));
    assert!(e.contains("output.save_count") && e.contains("expected a whole number >= 1"), "{e}");
    let e = build_err(&format!("{HEAD}[output]\nfiles = [\"data\", \"log\"]\n"));
    assert!(e.contains("output.files") && e.contains("unknown variant `log`") && e.contains("`restart`"), "{e}");
}
