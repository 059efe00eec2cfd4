//! Engine-core behaviour: masses, fixed particles, walls, removal, validation.

use glam::DVec3;
use mercury_contact::Species;
use mercury_core::{Dimension, NoHooks, NoOutput, Particle, Simulation, particle_mass};
use mercury_geometry::Wall;

fn sim_with_species() -> Simulation {
    let mut sim = Simulation::new("t");
    sim.add_species(Species::linear(2000.0, 1e4, 0.0).unwrap());
    sim.set_time_step(1e-5).unwrap();
    sim
}

#[test]
fn masses_follow_the_particle_dimension() {
    let mut sim = sim_with_species();
    sim.set_dimension(Dimension::Two);
    sim.add_particle(Particle::new(DVec3::ZERO, 0.0005)).unwrap();
    // The seed's free_fall.restart: invMass 636.61977 for a disk of r = 0.5 mm, rho = 2000.
    assert!((sim.particles().inv_mass()[0] - 636.61977).abs() < 1e-5);
    sim.set_particle_dimension(Dimension::Three);
    // MercuryDPM's FreeFallSelfTest.restart: invMass 954.929658551372 for r = 5 mm spheres.
    sim.add_particle(Particle::new(DVec3::X, 0.005)).unwrap();
    assert!((sim.particles().inv_mass()[1] - 954.929658551372).abs() < 1e-9);
    assert_eq!(particle_mass(1.0, 1.0, Dimension::Two), std::f64::consts::PI);
}

#[test]
fn fixed_particles_do_not_move_but_push() {
    let mut sim = sim_with_species();
    sim.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    sim.set_time_max(0.02).unwrap();
    sim.add_particle(Particle::new(DVec3::ZERO, 0.001).fixed()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, 0.0019), 0.001)).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let p = sim.particles();
    assert_eq!(p.position()[0], DVec3::ZERO);
    assert_eq!(p.inv_mass()[0], 0.0);
    // The free particle rests on (bounces on) the fixed one instead of falling through.
    assert!(p.position()[1].z > 0.0015, "z = {}", p.position()[1].z);
}

#[test]
fn wall_stops_a_particle() {
    let mut sim = sim_with_species();
    sim.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    sim.set_time_max(0.1).unwrap();
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, 0.01), 0.001)).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert!(sim.particles().position()[0].z > 0.0);
}

#[test]
fn removing_a_particle_keeps_ids_and_contacts_consistent() {
    let mut sim = sim_with_species();
    sim.set_time_max(1e-5).unwrap();
    for i in 0..4 {
        sim.add_particle(Particle::new(DVec3::new(0.0019 * i as f64, 0.0, 0.0), 0.001)).unwrap();
    }
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert_eq!(sim.pair_contacts().len(), 3);
    sim.remove_particle(1);
    let p = sim.particles();
    assert_eq!(p.id(), &[0, 3, 2]);
    // Only the contact between old particles 2 and 3 (now indices 2 and 1) survives.
    let c = sim.pair_contacts();
    assert_eq!(c.len(), 1);
    assert_eq!((c[0].i, c[0].j), (1, 2));
    // Old particle 3 (now index 1) sits at +x of old particle 2: still repulsive.
    assert!(c[0].normal_force > 0.0);
    let next = sim.add_particle(Particle::new(DVec3::new(1.0, 0.0, 0.0), 0.001)).unwrap();
    assert_eq!(sim.particles().id()[next], 4, "ids are never reused");
}

#[test]
fn invalid_input_is_rejected_with_the_field_named() {
    let mut sim = sim_with_species();
    let err = sim.add_particle(Particle::new(DVec3::ZERO, -1.0)).unwrap_err().to_string();
    assert!(err.contains("radius"), "{err}");
    let err = sim.add_particle(Particle::new(DVec3::new(f64::NAN, 0.0, 0.0), 1.0)).unwrap_err().to_string();
    assert!(err.contains("position"), "{err}");
    let err = sim.add_particle(Particle::new(DVec3::ZERO, 1.0).with_species(3)).unwrap_err().to_string();
    assert!(err.contains("species 3"), "{err}");
    assert!(sim.set_time_step(0.0).is_err());
    assert!(sim.set_time_step(f64::INFINITY).is_err());
    assert!(sim.set_time_max(-1.0).is_err());
    assert!(sim.set_domain(DVec3::ONE, DVec3::ZERO).is_err());
    assert!(sim.set_gravity(DVec3::new(0.0, f64::NAN, 0.0)).is_err());
    let mut empty = Simulation::new("e");
    assert!(empty.solve(&mut NoHooks, &mut NoOutput).is_err(), "no time step set");
}

#[test]
fn energies_match_their_definitions() {
    let mut sim = sim_with_species();
    sim.set_gravity(DVec3::new(0.0, -9.8, 0.0)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.0, 2.0, 0.0), 0.1).with_velocity(DVec3::new(3.0, 0.0, 0.0))).unwrap();
    sim.add_particle(Particle::new(DVec3::new(5.0, 1.0, 0.0), 0.1).fixed()).unwrap();
    let m = 1.0 / sim.particles().inv_mass()[0];
    let e = sim.energies();
    assert!((e.gravitational - m * 9.8 * 2.0).abs() < 1e-12);
    assert!((e.kinetic - 0.5 * m * 9.0).abs() < 1e-12);
    assert_eq!(e.center_of_mass, DVec3::new(0.0, 2.0, 0.0), "fixed particles are excluded");
}
