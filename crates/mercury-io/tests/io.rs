//! File formats: round trips, MercuryDPM's layouts, and errors that name file, line, field.

use std::path::Path;

use glam::{DQuat, DVec3};
use mercury_core::contact::{LinearViscoelastic, NormalModel, PairLaw, Species};
use mercury_core::geometry::Wall;
use mercury_core::{Dimension, NoHooks, NoOutput, Particle, Simulation};
use mercury_io::formats::{write_data_record, write_ene_header, write_ene_record, write_fstat_record};
use mercury_io::{FileOutput, FileSpec, OutputSettings, parse_data, parse_ene, parse_restart, write_restart};

/// A small 3D scene with two species (one mixed pair overridden), a wall, three particles in
/// contact (one fixed), run for a few steps so that forces and contacts exist.
fn scene() -> Simulation {
    let mut sim = Simulation::new("scene");
    sim.set_domain(DVec3::splat(-0.01), DVec3::splat(0.01)).unwrap();
    sim.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    sim.set_time_step(1e-6).unwrap();
    sim.set_time_max(2e-5).unwrap();
    sim.add_species(Species::linear(2500.0, 1e3, 0.01).unwrap());
    sim.add_species(Species::linear(1000.0, 3e3, 0.0).unwrap());
    let law = LinearViscoelastic::new(2e3, 0.005).unwrap();
    sim.species_mut().set_mixed(0, 1, PairLaw::new(NormalModel::LinearViscoelastic(law))).unwrap();
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap().with_species(1)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, 0.00099), 0.001).with_velocity(DVec3::new(0.1, 0.0, -0.2)))
        .unwrap();
    let mut p = Particle::new(DVec3::new(0.00199, 0.0, 0.001), 0.001).with_species(1).with_xi(7.0);
    p.orientation = DQuat::from_rotation_z(0.3);
    p.angular_velocity = DVec3::new(0.0, 0.0, 2.0);
    sim.add_particle(p).unwrap();
    sim.add_particle(Particle::new(DVec3::new(-0.00199, 0.0, 0.001), 0.001).fixed()).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    sim
}

#[test]
fn restart_round_trips_exactly() {
    let sim = scene();
    assert!(!sim.pair_contacts().is_empty() && !sim.wall_contacts().is_empty());
    let settings = OutputSettings::every(7);
    let text = write_restart(&sim, &settings);
    let back = parse_restart(Path::new("scene.restart"), &text).unwrap();
    assert_eq!(back.settings, settings);
    assert!(back.sim.is_restarted());
    assert_eq!(write_restart(&back.sim, &back.settings), text, "write(read(write(x))) == write(x)");
    assert_eq!(back.sim.particles(), sim.particles(), "every particle field round-trips bit for bit");
    assert_eq!(back.sim.pair_contacts(), sim.pair_contacts());
    assert_eq!(back.sim.wall_contacts(), sim.wall_contacts());
    assert!(back.sim.species().is_overridden(0, 1));
}

#[test]
fn overlap_limit_survives_a_restart() {
    let mut sim = scene();
    let default = write_restart(&sim, &OutputSettings::default());
    assert!(!default.contains("overlapLimit"), "the default is not written (layout unchanged)");
    for (limit, word) in [(0.25, "overlapLimit 0.25"), (f64::INFINITY, "overlapLimit off")] {
        sim.set_overlap_limit(limit).unwrap();
        let text = write_restart(&sim, &OutputSettings::default());
        assert!(text.contains(word), "{word} in the periodic line");
        let back = parse_restart(Path::new("x.restart"), &text).unwrap().sim;
        assert_eq!(back.overlap_limit().to_bits(), limit.to_bits());
        for bad in ["overlapLimit -1", "overlapLimit 0", "overlapLimit nan", "overlapLimit inf", "overlapLimit x"] {
            let err = parse_restart(Path::new("bad.restart"), &text.replace(word, bad)).unwrap_err().to_string();
            assert!(err.contains("overlapLimit") && err.starts_with("bad.restart"), "{bad}: {err}");
        }
    }
}

#[test]
fn continuing_from_a_restart_is_bit_identical() {
    let mut a = scene();
    a.set_time_max(6e-5).unwrap();
    let text = write_restart(&a, &OutputSettings::default());
    let mut b = parse_restart(Path::new("x.restart"), &text).unwrap().sim;
    a.solve(&mut NoHooks, &mut NoOutput).unwrap();
    b.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert_eq!(a.particles(), b.particles());
}

#[test]
fn ene_header_is_mercurydpm_s() {
    // First line of MercuryDPM's FreeFallSelfTest.ene gold file (testdata/mercurydpm).
    let gold =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../testdata/mercurydpm/FreeFallSelfTest.ene"))
            .unwrap();
    let mut ours = String::new();
    write_ene_header(&mut ours);
    assert_eq!(ours.trim_end(), gold.lines().next().unwrap().trim_end());
}

#[test]
fn records_have_mercurydpm_s_columns() {
    let mut sim = scene();
    let mut s = String::new();
    write_data_record(&mut s, &sim);
    let lines: Vec<&str> = s.lines().collect();
    assert_eq!(lines[0].split_whitespace().count(), 8, "3D header: N t xmin ymin zmin xmax ymax zmax");
    assert!(lines[1..].iter().all(|l| l.split_whitespace().count() == 14));
    let recs = parse_data(Path::new("x.data"), &s).unwrap();
    assert_eq!(recs[0].rows.len(), 3);
    assert_eq!(recs[0].rows[1][13], 7.0, "info column = xi");
    // Euler yaw of the rotated particle.
    // Euler yaw of the rotated particle: 0.3 + omega_z t = 0.3 + 2 * 2e-5.
    assert!((recs[0].rows[1][9] - 0.30004).abs() < 1e-9, "{:?}", recs[0].rows[1]);

    sim.set_dimension(Dimension::Two);
    let mut s2 = String::new();
    write_data_record(&mut s2, &sim);
    let l2: Vec<&str> = s2.lines().collect();
    assert_eq!(l2[0].split_whitespace().count(), 6, "2D header: N t xmin ymin xmax ymax");
    assert!(l2[1..].iter().all(|l| l.split_whitespace().count() == 8));
    let row: Vec<f64> = l2[2].split_whitespace().map(|t| t.parse().unwrap()).collect();
    assert_eq!(row[6], -2.0, "2D column 7 is -omega_z");

    let mut e = String::new();
    write_ene_header(&mut e);
    write_ene_record(&mut e, &sim);
    let ene = parse_ene(Path::new("x.ene"), &e).unwrap();
    assert_eq!(ene.len(), 1);
    assert!((ene[0].kinetic - sim.energies().kinetic).abs() <= 1e-9 * ene[0].kinetic);
}

#[test]
fn fstat_lists_both_sides_and_walls_flipped() {
    let sim = scene();
    let mut s = String::new();
    write_fstat_record(&mut s, &sim);
    let lines: Vec<Vec<f64>> = s
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect();
    assert!(lines.iter().all(|c| c.len() == 16));
    // Particle 2 is fixed: its side of the 0-2 contact is skipped; 0-1 gives two lines.
    let pairs: Vec<(i64, i64)> = lines.iter().map(|c| (c[1] as i64, c[2] as i64)).collect();
    assert!(pairs.contains(&(0, 1)) && pairs.contains(&(1, 0)) && pairs.contains(&(0, 2)));
    assert!(!pairs.contains(&(2, 0)));
    // Particle 0 touches the wall (index 0): j = -1, normal from the particle into the wall.
    let wall = lines.iter().find(|c| c[2] == -1.0).expect("wall line");
    assert_eq!((wall[10], wall[11], wall[12]), (0.0, 0.0, -1.0));
    assert!(wall[8] > 0.0, "repulsive normal force is positive");
    // Both sides of a pair: same overlap and force, opposite normals.
    let a = lines.iter().find(|c| (c[1], c[2]) == (0.0, 1.0)).unwrap();
    let b = lines.iter().find(|c| (c[1], c[2]) == (1.0, 0.0)).unwrap();
    assert_eq!((a[6], a[8]), (b[6], b[8]));
    assert_eq!(a[10], -b[10]);
}

#[test]
fn writers_snapshot() {
    let sim = scene();
    let mut s = String::new();
    write_data_record(&mut s, &sim);
    write_fstat_record(&mut s, &sim);
    write_ene_header(&mut s);
    write_ene_record(&mut s, &sim);
    insta::assert_snapshot!(s);
}

#[test]
fn restart_errors_name_line_and_field() {
    let text = write_restart(&scene(), &OutputSettings::default());
    let p = Path::new("bad.restart");
    let cases = [
        (text.replace("timeStep 1e-6", "timeStep -1"), ":9: timeStep"),
        (text.replace("density 2500", "density 0"), ": density: "),
        (text.replace("saveCount 500", "saveCount x"), ":2: saveCount"),
        (text.replace("Particles 3", "Particles 4"), "the Particles line says 4 particles, but the file holds 3"),
        (text.replace("Particles 3", "Particles 2"), "says 2 particles, but more 'BaseParticle' lines follow"),
        (text.replace("BaseParticle id 1 ", "BaseParticle id 0 "), "particle id 0 appears twice (particles 1 and 2)"),
        (text.replace("indSpecies 1 position", "indSpecies 9 position"), "species 9"),
        (text.replace("fileType ONE_FILE", "fileType MANY"), "expected NO_FILE or ONE_FILE"),
        (text.lines().take(5).collect::<Vec<_>>().join("\n"), "bad.restart:"),
        (String::new(), "header"),
        (text.replace("gravity 0 0 -9.81", "gravity 0 0 nan"), "gravity"),
    ];
    for (bad, expect) in cases {
        let err = parse_restart(p, &bad).unwrap_err().to_string();
        assert!(err.contains(expect), "expected '{expect}' in: {err}");
        assert!(err.starts_with("bad.restart"), "the file is named: {err}");
    }
    // An interaction with itself is refused; the two ids in either order are read (MercuryDPM
    // may write the later particle first), to the same contacts.
    let ids = text.split("particleIds ").nth(1).unwrap();
    let ids: Vec<&str> = ids.split_whitespace().take(2).collect();
    let (a, b) = (ids[0], ids[1]);
    let pair = format!("particleIds {a} {b} ");
    let err = parse_restart(p, &text.replacen(&pair, &format!("particleIds {a} {a} "), 1)).unwrap_err().to_string();
    assert!(err.contains(&format!("particle id {a} cannot be in contact with itself")), "{err}");
    let swapped = parse_restart(p, &text.replacen(&pair, &format!("particleIds {b} {a} "), 1)).unwrap();
    let straight = parse_restart(p, &text).unwrap();
    assert_eq!(swapped.sim.pair_contacts().len(), straight.sim.pair_contacts().len());
}

/// With `.data` and `.fstat` both on, `.fstat` is written with every `.data` record (MercuryCG's
/// `fstatistics` pairs the two files' records by order), whatever interval it was given.
#[test]
fn fstat_records_coincide_with_data_records() {
    let mut s = OutputSettings::every(4);
    s.fstat = FileSpec::every(10);
    assert!(!s.fstat_matches_data());
    assert_eq!(s.aligned().fstat.save_count, 4);
    let mut no_data = s;
    no_data.data = FileSpec::none();
    assert_eq!(no_data.aligned().fstat.save_count, 10, "alone, .fstat keeps its interval");
    let dir = std::env::temp_dir().join(format!("mercury-io-fstat-{}", std::process::id()));
    let mut out = FileOutput::new(&dir, "scene", s).unwrap();
    assert_eq!(out.settings().fstat.save_count, 4);
    let mut sim = scene();
    sim.set_time_max(sim.time() + 2.1e-5).unwrap();
    sim.solve(&mut NoHooks, &mut out).unwrap();
    let data = parse_data(&dir.join("scene.data"), &std::fs::read_to_string(dir.join("scene.data")).unwrap()).unwrap();
    let fstat = std::fs::read_to_string(dir.join("scene.fstat")).unwrap();
    let fstat_times: Vec<f64> = fstat
        .lines()
        .filter(|l| l.starts_with('#'))
        .step_by(3)
        .map(|l| l[2..].split(' ').next().unwrap().parse().unwrap())
        .collect();
    let data_times: Vec<f64> = data.iter().map(|d| d.time).collect();
    assert!(data_times.len() > 3);
    assert_eq!(fstat_times, data_times);
    assert_eq!(
        (out.settings().data.counter, out.settings().fstat.counter),
        (data_times.len() as u64, data_times.len() as u64)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
