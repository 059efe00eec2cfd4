//! Scene files built into simulations: particle generators, walls, pair laws, species
//! changes, output settings.

use std::path::Path;

use mercury_core::contact::{NormalModel, TangentialModel};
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
            gap = mercury_check::nan_min(gap, d.length() - r[i] - r[j]);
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

/// The random fill's decisions are those of testing every candidate (with its periodic
/// images) against every particle placed before it: the fill's cell grid only narrows the
/// search. The reference here does the brute-force test with the fill's own draws.
#[test]
fn random_fill_places_what_a_test_against_every_particle_places() {
    use rand::{RngExt, SeedableRng};
    let text = format!(
        "{}[[particle]]\nposition = [0.05, 0.05, 0.05]\nradius = 0.01\n\
         [[wall]]\nkind = \"infinite\"\nnormal = [0, 0, -1]\nposition = -0.02\n\
         [[random_fill]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\ncount = 700\nradius_min = 0.002\nradius_max = 0.005\nseed = 9\n",
        HEAD.replace("max = [0.1, 0.1, 0.1]", "max = [0.1, 0.1, 0.1]\nperiodic = [\"x\", \"y\"]")
    );
    let b = build(&text);
    let got: Vec<(DVec3, f64)> =
        b.sim.particles().position().iter().zip(b.sim.particles().radius()).map(|(x, r)| (*x, *r)).skip(1).collect();
    // The reference: the same draws, each candidate tested against every earlier particle.
    let mut all = vec![(DVec3::splat(0.05), 0.01)];
    let mut rng = mercury_core::Pcg64::seed_from_u64(9);
    let (lo, hi, len) = (DVec3::ZERO, DVec3::splat(0.1), DVec3::splat(0.1));
    let wall = mercury_core::geometry::Wall::infinite(DVec3::NEG_Z, -0.02).unwrap();
    while all.len() < 701 {
        let r = 0.002 + (0.005 - 0.002) * rng.random::<f64>();
        let mut x = DVec3::ZERO;
        for a in 0..3 {
            x[a] = lo[a] + r + (hi[a] - lo[a] - 2.0 * r) * rng.random::<f64>();
        }
        if wall.shape.distance(x) < r {
            continue; // inside the wall (z < 0.02)
        }
        let free = all.iter().all(|&(y, s)| {
            (-1..=1).all(|i| {
                (-1..=1).all(|j| {
                    let mut img = x;
                    img.x += i as f64 * len.x;
                    img.y += j as f64 * len.y;
                    (y - img).length() >= s + r
                })
            })
        });
        if free {
            all.push((x, r));
        }
    }
    assert_eq!(got.len(), 700);
    assert!(got == all[1..], "the fill differs from the brute-force reference");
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
    let lowest = mercury_check::min_from(f64::INFINITY, sim.particles().position().iter().map(|x| x.z));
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
    assert_eq!(hooks.describe(), vec!["species change: t >= 0.5: species 0: dissipation 0.3".to_string()]);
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
    // .fstat must coincide with .data (MercuryCG pairs the records by order) when both are on.
    let e = build_err(&format!("{HEAD}[output]\nsave_count = 500\nfstat_save_count = 5000\n"));
    assert!(e.contains("output.fstat_save_count") && e.contains("fstatistics pairs"), "{e}");
    let e = build_err(&format!("{HEAD}[output]\nfstat_save_count = 500\ndata_save_count = 50\n"));
    assert!(e.contains("output.fstat_save_count") && e.contains("(500) differs from the .data interval (50)"), "{e}");
    let b = build(&format!("{HEAD}[output]\nfiles = [\"fstat\"]\nfstat_save_count = 5000\ndata_save_count = 50\n"));
    assert_eq!(b.settings.fstat.save_count, 5000, "without .data, .fstat keeps its own interval");
}

// ----- flow tables: insertion, deletion, rough_base, row_fill, wall_change, gravity, escape -----

#[test]
fn an_insertion_fills_its_box_without_overlaps_then_inserts_at_its_rate() {
    // `seed` is a top-level key: before the tables.
    let head = HEAD.replacen("tmax = 0.001\n", "tmax = 0.001\nseed = 3\n", 1);
    let text = format!(
        "{head}[[insertion]]\nkind = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.05]\n\
         radius_min = 0.004\nradius_max = 0.006\ncount = 150\nrate = 1000\nmax_failed = 1000\n"
    );
    let BuiltScene { mut sim, mut hooks, .. } = build(&text);
    // At t = 0 the rate allows floor(0 * 1000) + 1 = 1 particle.
    assert_eq!(sim.particles().len(), 1);
    sim.restore_clock(0.0995, 9950).unwrap();
    hooks.actions_before_time_step(&mut sim);
    // floor(0.0995 * 1000) + 1 = 100 due.
    assert_eq!(sim.particles().len(), 100);
    sim.restore_clock(10.0, 1_000_000).unwrap();
    hooks.actions_before_time_step(&mut sim);
    assert_eq!(sim.particles().len(), 150, "capped by count");
    let p = sim.particles();
    for (x, r) in p.position().iter().zip(p.radius()) {
        assert!((0.004..=0.006).contains(r));
        for a in 0..3 {
            let hi = if a == 2 { 0.05 } else { 0.1 };
            assert!(x[a] - r >= 0.0 && x[a] + r <= hi, "{x} r {r} inside the box");
        }
    }
    assert!(min_gap(&sim, [false; 3], DVec3::ONE) >= 0.0, "no overlaps");
    assert_eq!(hooks.boundary_totals().0, 150);
}

#[test]
fn an_insertion_needs_a_count_or_a_rate_and_may_have_to_complete() {
    let base =
        format!("{HEAD}[[insertion]]\nkind = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.1]\nradius = 0.01\n");
    let e = build_err(&base);
    assert!(e.contains("t.toml:") && e.contains("insertion[0]") && e.contains("a `count`, a `rate`, or both"), "{e}");
    let e = build_err(&format!("{base}count = 100000\nmax_failed = 5\ncomplete_at_start = true\n"));
    assert!(e.contains("insertion[0]") && e.contains("could place only"), "{e}");
    let e = build_err(&format!("{base}count = 1\ncentre = [0, 0, 0]\n"));
    assert!(e.contains("insertion[0].centre") && e.contains("kind \"box\""), "{e}");
    let e = build_err(&base.replace("kind = \"box\"", "kind = \"sphere\""));
    assert!(e.contains("insertion[0].kind") && e.contains("box") && e.contains("hopper"), "{e}");
}

#[test]
fn a_hopper_insertion_places_particles_inside_the_frustum() {
    let text = format!(
        "{HEAD}[[insertion]]\nkind = \"hopper\"\ncentre = [0.05, 0.05, 0.0]\nbottom_radius = 0.02\n\
         top_radius = 0.045\nheight = 0.1\nradius = 0.004\ncount = 60\nmax_failed = 1000\n"
    );
    let b = build(&text);
    let p = b.sim.particles();
    assert_eq!(p.len(), 60);
    for (x, r) in p.position().iter().zip(p.radius()) {
        let rho = (x.x - 0.05).hypot(x.y - 0.05);
        let radius_at = 0.02 + 0.25 * x.z;
        assert!(rho + r <= radius_at + 1e-12 && x.z >= *r && x.z <= 0.1 - r, "{x}");
    }
}

#[test]
fn a_deletion_plane_removes_from_its_start_and_writes_the_discharge() {
    let text = format!(
        "{HEAD}[[particle]]\nposition = [0.05, 0.05, 0.01]\nradius = 0.005\n[[particle]]\nposition = [0.05, 0.05, 0.05]\n\
         radius = 0.005\n[[particle]]\nposition = [0.02, 0.02, 0.02]\nradius = 0.005\nfixed = true\n\
         [[deletion]]\nkind = \"plane\"\nnormal = [0, 0, -1]\nposition = -0.03\nactive_from = 0.5\n\
         discharge = {{ outlet = 0.02, radius = 0.04 }}\nstop_count = 1\n"
    );
    let BuiltScene { mut sim, mut hooks, .. } = build(&text);
    hooks.actions_before_time_step(&mut sim);
    assert_eq!(sim.particles().len(), 3, "not active before t = 0.5");
    assert!(hooks.continue_solve(&sim));
    sim.restore_clock(0.5, 50_000).unwrap();
    let mass: f64 = (0..2).map(|i| sim.particles().mass(i)).sum();
    let m0 = sim.particles().mass(0);
    // As in the solve loop: the output at the start of the step (which measures the opening),
    // then the step's actions.
    hooks.custom_output(&sim);
    hooks.actions_before_time_step(&mut sim);
    // z < 0.03 removed, except the fixed particle.
    assert_eq!(sim.particles().len(), 2);
    assert!(!hooks.continue_solve(&sim), "stop_count reached");
    let dir = std::env::temp_dir().join(format!("mercury_scene_discharge_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = hooks.write_discharge(&dir, "t").unwrap().unwrap();
    let d = mercury_io::flows::read_discharge(&path).unwrap();
    // At the activation: 3 particles (the fixed one counted), at rest, the highest centre
    // at z = 0.05.
    let expected =
        [("outlet", 0.02), ("radius", 0.04), ("mass", mass), ("count", 3.0), ("kinetic_energy", 0.0), ("top", 0.05)];
    assert_eq!(d.meta, expected.map(|(k, v)| (k.to_string(), v)).to_vec());
    assert_eq!(d.records.len(), 1);
    assert_eq!((d.records[0].time, d.records[0].mass, d.records[0].count), (0.5, m0, 1));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn only_one_deletion_writes_the_discharge_and_a_plane_needs_its_keys() {
    let del = "[[deletion]]\nkind = \"plane\"\nnormal = [0, 0, -1]\nposition = 0\ndischarge = {}\n";
    let e = build_err(&format!("{HEAD}{del}{del}"));
    assert!(e.contains("deletion[1].discharge") && e.contains("only one"), "{e}");
    let e = build_err(&format!("{HEAD}[[deletion]]\nkind = \"plane\"\nnormal = [0, 0, -1]\n"));
    assert!(e.contains("deletion[0]") && e.contains("needs `position`"), "{e}");
    let e =
        build_err(&format!("{HEAD}[[deletion]]\nkind = \"box\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\nstop_idle = -1\n"));
    assert!(e.contains("deletion[0].stop_idle") && e.contains("> 0"), "{e}");
    let e = build_err(&format!("{HEAD}[[deletion]]\nkind = \"box\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\nlid = 1\n"));
    assert!(e.contains("unknown field `lid`") && e.contains("stop_count"), "{e}");
}

#[test]
fn a_rough_base_is_a_fixed_non_overlapping_layer_across_the_periodic_faces() {
    let head = HEAD.replacen("tmax = 0.001\n", "tmax = 0.001\nseed = 1\n", 1).replacen(
        "max = [0.1, 0.1, 0.1]\n",
        "max = [0.1, 0.1, 0.1]\nperiodic = [\"x\", \"y\"]\n",
        1,
    );
    let text = format!("{head}[[rough_base]]\nmin = [0.0, 0.0]\nmax = [0.1, 0.1]\nz = 0.0\nradius = 0.005\n");
    let b = build(&text);
    let p = b.sim.particles();
    assert!(p.fixed().iter().all(|&f| f));
    assert!(p.position().iter().all(|x| x.z == 0.0));
    assert!(min_gap(&b.sim, [true, true, false], DVec3::new(0.1, 0.1, 0.1)) >= 0.0);
    // Random sequential adsorption of disks jams at coverage 0.547 (Feder 1980).
    let coverage = p.len() as f64 * std::f64::consts::PI * 0.005 * 0.005 / 0.01;
    assert!(coverage > 0.3 && coverage < 0.547, "coverage {coverage}");
    let e = build_err(&format!("{HEAD}[[rough_base]]\nmin = [0.0, 0.0]\nmax = [0.0, 0.1]\nz = 0\nradius = 0.005\n"));
    assert!(e.contains("rough_base[0].max") && e.contains("max > min"), "{e}");
}

#[test]
fn a_row_fill_places_whole_rows_until_more_than_count() {
    let text = format!(
        "{HEAD}[[row_fill]]\nstart = [0.01, 0.05, 0.01]\nstep = [0.02, 0, 0]\nrow_step = [0, 0, 0.02]\n\
         row_end = 0.1\ncount = 7\nradius_min = 0.004\nradius_max = 0.005\n"
    );
    let b = build(&text);
    let p = b.sim.particles();
    // Rows of 5 (x = 0.01 .. 0.09): two rows give 10 > 7.
    assert_eq!(p.len(), 10);
    assert_eq!(p.position()[5], DVec3::new(0.01, 0.05, 0.03));
    assert!(p.radius().iter().all(|r| (0.004..=0.005).contains(r)));
    let e = build_err(&text.replace("step = [0.02, 0, 0]", "step = [0.02, 0.01, 0]"));
    assert!(e.contains("row_fill[0].step") && e.contains("one axis"), "{e}");
    // Outside the domain with the default escape policy.
    let e = build_err(&text.replace("count = 7", "count = 40"));
    assert!(e.contains("row_fill[0]") && e.contains("outside the domain"), "{e}");
}

#[test]
fn a_wall_change_acts_after_the_step_that_reaches_its_time() {
    let text = format!(
        "{HEAD}[[wall]]\nkind = \"infinite\"\nnormal = [0, 0, -1]\nposition = -0.05\n\
         [[wall_change]]\ntime = 0.5\nwall = 0\nnormal = [0, 0, -1]\nposition = 0\n"
    );
    let BuiltScene { mut sim, mut hooks, .. } = build(&text);
    let below = DVec3::new(0.05, 0.05, 0.03);
    assert!(sim.walls()[0].shape.distance(below) < 0.0, "inside the wall at z = 0.05");
    sim.restore_clock(0.5 - 2e-5, 49_998).unwrap();
    hooks.actions_after_time_step(&mut sim);
    assert!(sim.walls()[0].shape.distance(below) < 0.0, "t + dt < 0.5: not yet");
    sim.restore_clock(0.5 - 0.5e-5, 49_999).unwrap();
    hooks.actions_after_time_step(&mut sim);
    assert!((sim.walls()[0].shape.distance(below) - 0.03).abs() < 1e-15, "moved to z = 0");
    let e = build_err(&text.replace("wall = 0", "wall = 3"));
    assert!(e.contains("wall_change[0].wall") && e.contains("0..1"), "{e}");
}

#[test]
fn tilted_gravity_escape_half_planes_and_stiffness_ratio() {
    let text = HEAD.replacen(
        "tmax = 0.001\n",
        "tmax = 0.001\ngravity = { magnitude = 1.0, tilt = 24.0 }\nescape = \"delete\"\n",
        1,
    );
    let b = build(&text);
    let t = 24.0f64.to_radians();
    assert_eq!(b.sim.gravity(), DVec3::new(t.sin(), 0.0, -t.cos()));
    assert_eq!(b.sim.escape_policy(), mercury_core::EscapePolicy::Delete);
    let e = build_err(&text.replace("tilt = 24.0", "tilt = 95.0"));
    assert!(e.contains("gravity.tilt") && e.contains("[0, 90]"), "{e}");
    let e = build_err(&text.replace("\"delete\"", "\"explode\""));
    assert!(e.contains("escape") && e.contains("error") && e.contains("ignore"), "{e}");
    // A plate with a hole: r >= 0.02, -0.002 <= z <= 0.
    let plate = format!(
        "{HEAD}[[wall]]\nkind = \"axisymmetric\"\norigin = [0.05, 0.05, 0.05]\naxis = [0, 0, 1]\nhalf_planes = [\n\
         {{ normal = [1, 0], point = [0.02, 0] }},\n{{ normal = [0, -1], point = [0, 0] }},\n\
         {{ normal = [0, 1], point = [0, -0.002] }},\n]\n"
    );
    let b = build(&plate);
    let w = &b.sim.walls()[0].shape;
    assert!((w.distance(DVec3::new(0.08, 0.05, 0.06)) - 0.01).abs() < 1e-12, "above the plate");
    assert!(w.distance(DVec3::new(0.05, 0.05, 0.049)) > 0.019, "in the hole");
    let e = build_err(&plate.replace("half_planes = [", "closed = true\nhalf_planes = ["));
    assert!(e.contains("wall[0].half_planes") && e.contains("excludes"), "{e}");
    let fr = HEAD.replace(
        "normal = { law = \"linear\", stiffness = 100 }",
        "normal = { law = \"linear\", stiffness = 100 }\nfriction = { law = \"sliding\", stiffness_ratio = 0.25, coefficient = 0.5 }",
    );
    let b = build(&fr);
    match b.sim.species().get(0).unwrap().friction.tangential {
        mercury_core::contact::TangentialModel::Sliding(s) => assert_eq!(s.stiffness, 25.0),
        t => panic!("{t:?}"),
    }
    let e = build_err(&fr.replace("stiffness_ratio = 0.25", "stiffness_ratio = 0.25, stiffness = 3"));
    assert!(e.contains("species[0].friction.stiffness_ratio") && e.contains("exclude"), "{e}");
}

#[test]
fn a_profile_samples_from_its_start_and_is_written_at_the_end() {
    let text = format!(
        "{HEAD}[[particle]]\nposition = [0.05, 0.05, 0.02]\nradius = 0.005\n\
         [profile]\naxis = \"z\"\nmin = 0.0\nmax = 0.1\nbins = 10\nfrom = 0.5\ninterval = 0.25\n"
    );
    let BuiltScene { mut sim, mut hooks, .. } = build(&text);
    let dir = std::env::temp_dir().join(format!("mercury_scene_profile_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    hooks.custom_output(&sim);
    assert!(hooks.write_profile(&dir, "t").unwrap().is_none(), "no sample before t = 0.5");
    for (t, steps) in [(0.5, 50_000), (0.6, 60_000), (0.75, 75_000)] {
        sim.restore_clock(t, steps).unwrap();
        // Sampled at the start of a step (consistent positions and velocities), not after
        // the forces (velocities half a step behind).
        hooks.actions_after_time_step(&mut sim);
        hooks.custom_output(&sim);
    }
    // Samples at 0.5 and 0.75 (0.6 is before the next sample time).
    let (path, n) = hooks.write_profile(&dir, "t").unwrap().unwrap();
    assert_eq!(n, 2);
    let rows = mercury_io::flows::read_profile(&path).unwrap();
    assert_eq!(rows.len(), 10);
    // The particle (radius 0.005 at z = 0.02) lies in bin 1 (0.01 .. 0.03) whole: its solid
    // fraction there is its volume over the bin's 0.1 x 0.1 x 0.01.
    let phi = 4.0 / 3.0 * std::f64::consts::PI * 0.005f64.powi(3) / (0.1 * 0.1 * 0.01);
    let sum: f64 = rows.iter().map(|r| r.solid_fraction).sum();
    assert!((sum - phi).abs() < 1e-12 * phi, "{sum} vs {phi}");
    std::fs::remove_dir_all(&dir).unwrap();
    let e = build_err(&text.replace("bins = 10", "bins = 0"));
    assert!(e.contains("profile.bins") && e.contains("[1, 1e6]"), "{e}");
    let e = build_err(&text.replace("axis = \"z\"", "axis = \"w\""));
    assert!(e.contains("profile.axis") && e.contains("`x`, `y`, `z`"), "{e}");
}

#[test]
fn a_ring_fill_places_whole_layers_of_rings_with_random_velocities() {
    let text = format!(
        "{HEAD}[[ring_fill]]\ncentre = [0.05, 0.05]\nz_start = 0.01\nz_step = 0.02\nring_radius = 0.03\n\
         ring_step = 0.015\nspacing = 0.02\ncount = 10\nradius_min = 0.004\nradius_max = 0.005\n\
         velocity_min = [-1, 0, 0]\nvelocity_max = [1, 0, -1]\n"
    );
    let b = build(&text);
    let p = b.sim.particles();
    // Rings of radius 0.03 (floor(2 pi 0.03 / 0.02) = 9) and 0.015 (4): 13 per layer, one layer.
    assert_eq!(p.len(), 13);
    for (i, (x, v)) in p.position().iter().zip(p.velocity()).enumerate() {
        let rho = (x.x - 0.05).hypot(x.y - 0.05);
        let want = if i < 9 { 0.03 } else { 0.015 };
        assert!((rho - want).abs() < 1e-15 && x.z == 0.01, "{x}");
        assert!(v.x.abs() <= 1.0 && v.y == 0.0 && (-1.0..=0.0).contains(&v.z), "{v}");
    }
    let e = build_err(&text.replace("z_step = 0.02", "z_step = 0"));
    assert!(e.contains("ring_fill[0].z_step") && e.contains("> 0"), "{e}");
}

/// A 2D scene refuses out-of-plane input (the planar path integrates x, y and the spin about
/// z only) with the field and its line: a particle's position z, velocity z, spin about x
/// or y, and gravity z.
#[test]
fn a_2d_scene_refuses_out_of_plane_components_naming_field_and_line() {
    let head = HEAD
        .replace("dimension = 3", "dimension = 2")
        .replace("[0.1, 0.1, 0.1]", "[0.1, 0.1]")
        .replace("[0, 0, 0]", "[0, 0]");
    let ok = format!("{head}[[particle]]\nposition = [0.05, 0.05]\nradius = 0.005\nvelocity = [0.1, 0]\n");
    assert_eq!(build(&ok).sim.particles().len(), 1);
    for (from, to, field, what) in [
        ("position = [0.05, 0.05]", "position = [0.05, 0.05, 0.01]", "particle[0].position", "z = 0, got 0.01"),
        ("velocity = [0.1, 0]", "velocity = [0.1, 0, -2]", "particle[0].velocity", "z component -2"),
        ("velocity = [0.1, 0]", "angular_velocity = [3, 0, 1]", "particle[0].angular_velocity", "x component 3"),
        ("velocity = [0.1, 0]", "angular_velocity = [0, 4, 1]", "particle[0].angular_velocity", "y component 4"),
        ("name = \"t\"", "name = \"t\"\ngravity = [0, -9.8, -1]", "gravity", "z component -1"),
    ] {
        let e = build_err(&ok.replace(from, to));
        eprintln!("{e}");
        assert!(e.contains(field) && e.contains(what) && e.contains("2D scene"), "{e}");
        let line = e.split(':').nth(1).and_then(|l| l.parse::<usize>().ok());
        assert!(e.starts_with("t.toml:") && line.is_some(), "names the file and line: {e}");
    }
}

/// The profile samples a consistent state: positions and velocities of the same time (at
/// the start of a step), not the velocities of half a step earlier than the positions that
/// `actions_after_time_step` sees. A particle falls freely (velocity Verlet is exact for a
/// constant force: `v(t) = -g t`) through one bin covering the domain, sampled every 10 steps
/// from t = 0 to the end: the profile's velocity is `-g <t>` over the sample times and its
/// kinetic stress `m g^2 var(t) / V` (with velocities `v(t + dt/2)`: off by `g dt/2`).
#[test]
fn a_profile_samples_positions_and_velocities_of_one_time() {
    let text = HEAD.replacen("tmax = 0.001\n", "tmax = 0.001\ngravity = [0, 0, -10]\n", 1);
    let text = format!(
        "{text}[[particle]]\nposition = [0.05, 0.05, 0.09]\nradius = 0.005\n\
         [profile]\naxis = \"z\"\nmin = 0.0\nmax = 0.1\nbins = 1\nfrom = 0.0\ninterval = 1e-4\n"
    );
    let BuiltScene { mut sim, mut hooks, .. } = build(&text);
    sim.solve(&mut hooks, &mut mercury_core::NoOutput).unwrap();
    let dir = std::env::temp_dir().join(format!("mercury_scene_consistent_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (path, n) = hooks.write_profile(&dir, "t").unwrap().unwrap();
    // Samples at t = 0, 1e-4, ..., 1e-3 (the final output included).
    assert_eq!(n, 11);
    let rows = mercury_io::flows::read_profile(&path).unwrap();
    let (g, step, m) = (10.0, 1e-4, sim.particles().mass(0));
    let mean_t = 0.5 * (n - 1) as f64 * step;
    let var_t = step * step * ((n * n) as f64 - 1.0) / 12.0;
    let u = rows[0].velocity[2];
    assert!((u + g * mean_t).abs() < 1e-12 * g * mean_t, "u_z = {u}, -g <t> = {}", -g * mean_t);
    let kzz = rows[0].kinetic[2];
    let expected = m * g * g * var_t / (0.1 * 0.1 * 0.1);
    assert!((kzz - expected).abs() < 1e-9 * expected, "kinetic zz {kzz} vs {expected}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two species with every part (linear + sliding + rolling), a wall of the second, and a
/// `[[pair]]` table `pair` for them.
fn two_species(pair: &str) -> String {
    format!(
        r#"
name = "t"
dimension = 3
time_step = 1e-5
tmax = 0.001
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
[[species]]
name = "grain"
density = 2500
normal = {{ law = "linear", collision_time = 1e-3, restitution = 0.94, radius = 0.005 }}
friction = {{ law = "sliding", stiffness = 500, dissipation = 0.01, coefficient = 0.5, static_coefficient = 0.6 }}
rolling = {{ stiffness = 100, coefficient = 0.1 }}
[[species]]
name = "steel"
density = 7800
normal = {{ law = "linear", collision_time = 1e-3, restitution = 0.94, radius = 0.005 }}
friction = {{ law = "sliding", stiffness = 800, coefficient = 0.3 }}
rolling = {{ stiffness = 200, coefficient = 0.2 }}
{pair}
"#
    )
}

fn linear(law: &mercury_core::contact::PairLaw) -> mercury_core::contact::LinearViscoelastic {
    match law.normal {
        NormalModel::LinearViscoelastic(l) => l,
        n => panic!("{n:?}"),
    }
}

#[test]
fn a_pair_table_changes_only_what_it_names() {
    let mixed = *build(&two_species("")).sim.species().pair(0, 1);
    // Nothing named: the mixed law, bit for bit.
    let same = *build(&two_species("[[pair]]\nspecies = [\"grain\", \"steel\"]\n")).sim.species().pair(0, 1);
    assert_eq!(same, mixed);
    // Only the restitution against steel, for a particle of radius 5 mm on a steel wall (the
    // wall is infinitely heavy: the reduced mass is the particle's mass).
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.005f64.powi(3);
    let pair =
        format!("[[pair]]\nspecies = [\"grain\", \"steel\"]\nnormal = {{ restitution = 0.90, reduced_mass = {m} }}\n");
    let sim = build(&two_species(&pair)).sim;
    let law = *sim.species().pair(0, 1);
    assert!((linear(&law).restitution(m).unwrap() - 0.90).abs() < 1e-12);
    // The collision time is the mixed law's for that mass; friction and rolling are the mix's.
    let tc = linear(&mixed).collision_time(m).unwrap();
    assert!((linear(&law).collision_time(m).unwrap() / tc - 1.0).abs() < 1e-12);
    assert_eq!(law.friction, mixed.friction);
    assert_eq!(law.adhesion, mixed.adhesion);
    // Both orders of the pair, and the other pairs untouched.
    assert_eq!(sim.species().pair(1, 0), &law);
    assert_eq!(sim.species().pair(0, 0), build(&two_species("")).sim.species().pair(0, 0));
    // One parameter of the spring-dashpot: the mixed stiffness stays.
    let pair = "[[pair]]\nspecies = [\"steel\", \"grain\"]\nnormal = { dissipation = 0.25 }\n";
    let law = *build(&two_species(pair)).sim.species().pair(0, 1);
    assert_eq!((linear(&law).stiffness, linear(&law).dissipation), (linear(&mixed).stiffness, 0.25));
    assert_eq!(law.friction, mixed.friction);
    // One friction coefficient: the mixed spring and dashpot stay, static = dynamic = 0.8.
    let pair = "[[pair]]\nspecies = [\"grain\", \"steel\"]\nfriction = { coefficient = 0.8 }\n";
    let law = *build(&two_species(pair)).sim.species().pair(0, 1);
    let (TangentialModel::Sliding(s), TangentialModel::Sliding(ms)) =
        (law.friction.tangential, mixed.friction.tangential)
    else {
        panic!("{law:?}")
    };
    assert_eq!((s.stiffness, s.dissipation), (ms.stiffness, ms.dissipation));
    assert_eq!((s.friction_coefficient, s.friction_coefficient_static), (0.8, 0.8));
    assert_eq!(law.normal, mixed.normal);
    assert_eq!(law.friction.rolling, mixed.friction.rolling);
    // Rolling switched off for the pair, sliding friction removed.
    let pair =
        "[[pair]]\nspecies = [\"grain\", \"steel\"]\nrolling = { coefficient = 0 }\nfriction = { law = \"none\" }\n";
    let law = *build(&two_species(pair)).sim.species().pair(0, 1);
    assert_eq!(law.friction.rolling, None);
    assert_eq!(law.friction.tangential, TangentialModel::None);
    assert_eq!(law.normal, mixed.normal);
    // A part given with another law replaces it whole (the old behaviour of a pair table).
    let pair = "[[pair]]\nspecies = [\"grain\", \"steel\"]\nfriction = { law = \"viscous\", dissipation = 0.2, coefficient = 0.4 }\n";
    let law = *build(&two_species(pair)).sim.species().pair(0, 1);
    let TangentialModel::Sliding(s) = law.friction.tangential else { panic!("{law:?}") };
    assert_eq!((s.stiffness, s.dissipation, s.friction_coefficient), (0.0, 0.2, 0.4));
}

#[test]
fn a_hertz_pair_changes_its_restitution_alone() {
    let head = r#"
name = "t"
dimension = 3
time_step = 1e-6
tmax = 0.001
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
[[species]]
name = "glass"
density = 2500
normal = { law = "hertz", youngs_modulus = 6e10, poisson_ratio = 0.25, restitution = 0.94 }
friction = { law = "mindlin", coefficient = 0.3 }
rolling = { stiffness = 0, dissipation = 1e-3, coefficient = 0.05 }
[[species]]
name = "steel"
density = 7800
normal = { law = "hertz", youngs_modulus = 2e11, poisson_ratio = 0.3, restitution = 0.94 }
friction = { law = "mindlin", coefficient = 0.2 }
rolling = { stiffness = 0, dissipation = 1e-3, coefficient = 0.05 }
"#;
    let mixed = *build(head).sim.species().pair(0, 1);
    let text = format!("{head}[[pair]]\nspecies = [\"glass\", \"steel\"]\nnormal = {{ restitution = 0.90 }}\n");
    let law = *build(&text).sim.species().pair(0, 1);
    let (NormalModel::HertzianViscoelastic(h), NormalModel::HertzianViscoelastic(hm)) = (law.normal, mixed.normal)
    else {
        panic!("{law:?}")
    };
    assert_eq!(h.elastic_modulus, hm.elastic_modulus);
    assert!((h.restitution().unwrap() - 0.90).abs() < 1e-12, "{h:?}");
    assert_eq!(law.friction, mixed.friction);
    // The Mindlin friction coefficient alone.
    let text = format!("{head}[[pair]]\nspecies = [\"glass\", \"steel\"]\nfriction = {{ coefficient = 0.1 }}\n");
    let law = *build(&text).sim.species().pair(0, 1);
    let (TangentialModel::Mindlin(m), TangentialModel::Mindlin(mm)) =
        (law.friction.tangential, mixed.friction.tangential)
    else {
        panic!("{law:?}")
    };
    assert_eq!((m.shear_modulus, m.dissipation, m.friction_coefficient), (mm.shear_modulus, mm.dissipation, 0.1));
    assert_eq!(law.normal, mixed.normal);
}

#[test]
fn pair_keys_that_do_not_apply_are_refused_by_name() {
    let pair = |body: &str| two_species(&format!("[[pair]]\nspecies = [\"grain\", \"steel\"]\n{body}\n"));
    let e = build_err(&pair("normal = { youngs_modulus = 1e9 }"));
    assert!(e.contains("pair[0].normal.youngs_modulus"), "{e}");
    assert!(e.contains("does not apply to law \"linear\" (the mixed law of \"grain\" and \"steel\")"), "{e}");
    assert!(e.contains("`stiffness` and `dissipation`"), "{e}");
    let e = build_err(&pair("friction = { shear_modulus = 1e9 }"));
    assert!(e.contains("pair[0].friction.shear_modulus") && e.contains("does not apply to law \"sliding\""), "{e}");
    let e = build_err(&pair("normal = { restitution = 0.9 }"));
    assert!(e.contains("pair[0].normal") && e.contains("exactly one of `radius`"), "{e}");
    let e = build_err(&pair("normal = { radius = 0.005 }"));
    assert!(e.contains("calibrate `collision_time` or `restitution`"), "{e}");
    let e = build_err(&pair("normal = { stiffness = 100, restitution = 0.9, reduced_mass = 1e-3 }"));
    assert!(e.contains("pair[0].normal.stiffness") && e.contains("does not apply"), "{e}");
    let e = build_err(&pair("friction = { law = \"none\", coefficient = 0.3 }"));
    assert!(e.contains("pair[0].friction.coefficient") && e.contains("law \"none\""), "{e}");
    let twice = two_species("[[pair]]\nspecies = [\"grain\", \"steel\"]\n[[pair]]\nspecies = [\"steel\", \"grain\"]\n");
    let e = build_err(&twice);
    assert!(e.contains("pair[1].species") && e.contains("already set by pair[0]"), "{e}");
    // Parts the mix does not have need their law (or coefficient).
    let frictionless = format!(
        "{HEAD}[[species]]\nname = \"b\"\ndensity = 1000\nnormal = {{ law = \"linear\", stiffness = 50 }}\n\
         friction = {{ law = \"sliding\", stiffness = 1, coefficient = 0.5 }}\n[[pair]]\nspecies = [\"a\", \"b\"]\n"
    );
    let e = build_err(&format!("{frictionless}friction = {{ coefficient = 0.3 }}\n"));
    assert!(e.contains("pair[0].friction") && e.contains("has no sliding friction") && e.contains("give `law`"), "{e}");
    let e = build_err(&format!("{frictionless}rolling = {{ stiffness = 1 }}\n"));
    assert!(e.contains("pair[0].rolling") && e.contains("give `coefficient`"), "{e}");
    // A species still needs its law and coefficients.
    let e = build_err(&HEAD.replace("law = \"linear\", ", ""));
    assert!(e.contains("species[0].normal") && e.contains("missing field `law`"), "{e}");
    let e = build_err(&format!("{HEAD}friction = {{ law = \"sliding\", stiffness = 1 }}\n"));
    assert!(e.contains("species[0].friction") && e.contains("missing field `coefficient`"), "{e}");
}

#[test]
fn unmixable_parts_must_be_given_by_the_pair_table() {
    let mindlin = "[[species]]\nname = \"b\"\ndensity = 1000\nnormal = { law = \"linear\", stiffness = 50 }\n\
                   friction = { law = \"mindlin\", shear_modulus = 1e6, dissipation = 0.1, coefficient = 0.3 }\n";
    let sliding = "friction = { law = \"sliding\", stiffness = 1, coefficient = 0.5 }\n";
    let text = format!("{HEAD}{sliding}{mindlin}[[pair]]\nspecies = [\"a\", \"b\"]\nnormal = {{ stiffness = 60 }}\n");
    let e = build_err(&text);
    assert!(e.contains("pair[0]") && e.contains("tangential friction laws of different kinds"), "{e}");
    assert!(e.contains("give `friction` with its `law`"), "{e}");
    let law = *build(&format!("{text}friction = {{ law = \"viscous\", dissipation = 0.1, coefficient = 0.2 }}\n"))
        .sim
        .species()
        .pair(0, 1);
    assert_eq!(linear(&law).stiffness, 60.0);
    assert!(matches!(law.friction.tangential, TangentialModel::Sliding(s) if s.dissipation == 0.1));
}
