//! mercury's binary file and the snapshot writers: exact round trips, and errors for
//! damaged files.

use std::path::Path;

use glam::DVec3;
use mercury_cg::Snapshot;
use mercury_core::contact::{Friction, Species};
use mercury_core::geometry::Wall;
use mercury_core::{NoHooks, NoOutput, Particle, Simulation};
use mercury_io::binary::{file_header, parse_binary, write_record};
use mercury_io::formats::{write_data_record, write_fstat_record};
use mercury_io::snapshots::{write_data_snapshot, write_fstat_snapshot};

/// A few overlapping spheres with friction on a floor, one fixed, after ten steps: contacts
/// between particles, with the fixed particle and with the wall.
fn scene() -> Simulation {
    let mut sim = Simulation::new("bin");
    sim.set_domain(DVec3::ZERO, DVec3::new(3.0, 3.0, 5.0)).unwrap();
    sim.set_periodic([true, false, false]).unwrap();
    sim.set_gravity(DVec3::new(0.3, 0.0, -1.0)).unwrap();
    sim.add_species(
        Species::linear(1.9, 1e4, 5.0)
            .unwrap()
            .with_sliding_friction(Friction { stiffness: 2e3, dissipation: 0.0, coefficient: 0.5 })
            .unwrap(),
    );
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(1.0, 1.5, 0.5), 0.5).fixed()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(1.95, 1.5, 0.52), 0.5).with_xi(2.5)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(1.5, 1.5, 1.3), 0.45)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(2.95, 1.4, 0.48), 0.5)).unwrap();
    sim.set_time_step(2e-4).unwrap();
    // Ten steps: the starting overlaps (three pairs and one wall contact) still touch.
    sim.set_time_max(0.002).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    sim
}

#[test]
fn a_record_reads_back_bit_for_bit() {
    let sim = scene();
    let s = Snapshot::from_simulation(&sim);
    assert!(s.contacts.len() >= 3, "{} contacts", s.contacts.len());
    let mut bytes = file_header().to_vec();
    write_record(&mut bytes, &s);
    write_record(&mut bytes, &s);
    let back = parse_binary(Path::new("x.mbin"), &bytes).unwrap();
    assert_eq!(back.len(), 2);
    for b in &back {
        // Equality of every f64 (none is NaN here) is equality of the bits.
        assert_eq!(b, &s);
    }
    let mut again = file_header().to_vec();
    back.iter().for_each(|b| write_record(&mut again, b));
    assert_eq!(again, bytes);
}

#[test]
fn snapshot_text_equals_the_run_writers() {
    let sim = scene();
    let s = Snapshot::from_simulation(&sim);
    let (mut a, mut b) = (String::new(), String::new());
    write_data_record(&mut a, &sim);
    write_data_snapshot(&mut b, &s);
    assert_eq!(a, b);
    let (mut a, mut b) = (String::new(), String::new());
    write_fstat_record(&mut a, &sim);
    write_fstat_snapshot(&mut b, &s);
    assert_eq!(a, b);
}

#[test]
fn damaged_files_are_errors_naming_the_file() {
    let sim = scene();
    let mut bytes = file_header().to_vec();
    write_record(&mut bytes, &Snapshot::from_simulation(&sim));
    let p = Path::new("run.mbin");
    // (16 bytes, the header alone, is a valid file without records.)
    for cut in [3, 12, 20, 40, bytes.len() - 1] {
        let e = parse_binary(p, &bytes[..cut]).unwrap_err().to_string();
        assert!(e.starts_with("run.mbin"), "{e}");
    }
    let e = parse_binary(p, &bytes[..bytes.len() - 1]).unwrap_err().to_string();
    assert!(e.contains("truncated"), "{e}");
    let mut bad = bytes.clone();
    bad[0] = b'X';
    assert!(parse_binary(p, &bad).unwrap_err().to_string().contains("not a mercury binary file"));
    let mut bad = bytes.clone();
    bad[12..16].copy_from_slice(&0x0403_0201u32.to_le_bytes());
    assert!(parse_binary(p, &bad).unwrap_err().to_string().contains("byte-order mark"));
    // A particle count that does not match the record length.
    let mut bad = bytes;
    bad[16 + 80] ^= 1;
    assert!(parse_binary(p, &bad).is_err());
}

#[test]
fn restart_file_lengths_name_the_trajectories() {
    use mercury_io::{FileLengths, OutputSettings, parse_restart, write_restart_with_lengths};
    let sim = scene();
    let lengths = FileLengths { data: 10, fstat: 20, ene: 30, others: vec![("xyz".into(), 40), ("mbin".into(), 16)] };
    let text = write_restart_with_lengths(&sim, &OutputSettings::every(5), Some(lengths.clone()));
    assert!(text.contains("\nfileLengths 10 20 30 xyz 40 mbin 16\n"), "{text}");
    let back = parse_restart(Path::new("r.restart"), &text).unwrap();
    assert_eq!(back.file_lengths, Some(lengths));
    for (bad, says) in [("xyz 40 mbin 16", "pdb 40 mbin 16"), ("xyz 40 mbin 16", "xyz 40 xyz 16")] {
        let err = parse_restart(Path::new("r.restart"), &text.replace(bad, says)).unwrap_err().to_string();
        assert!(err.contains("r.restart") && err.contains("fileLengths") && err.contains("xyz, dump or mbin"), "{err}");
    }
}
