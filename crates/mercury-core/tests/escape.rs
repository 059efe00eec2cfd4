//! Particles leaving the domain: stopped with a typed error naming the particle, or deleted.

use glam::DVec3;
use mercury_core::contact::Species;
use mercury_core::{EscapePolicy, NoHooks, NoOutput, Particle, Simulation, SolveError};

/// One sphere flying in +x at 1 m/s from x = 0.5 in the unit-cube domain, dt = 0.01: its
/// centre passes x = 1 at t = 0.5 (x = 0.5 + t up to rounding, no forces), a second sphere at rest stays.
fn flyer(policy: EscapePolicy) -> Simulation {
    let mut sim = Simulation::new("escape");
    sim.set_domain(DVec3::ZERO, DVec3::ONE).unwrap();
    sim.set_time_step(0.01).unwrap();
    sim.set_time_max(1.0).unwrap();
    sim.add_species(Species::linear(1000.0, 10.0, 0.0).unwrap());
    sim.add_particle(Particle::new(DVec3::new(0.5, 0.5, 0.5), 0.01).with_velocity(DVec3::X)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.2, 0.2, 0.2), 0.01)).unwrap();
    sim.set_escape_policy(policy);
    sim
}

#[test]
fn an_escaping_particle_stops_the_run_with_its_id_position_and_the_domain() {
    let mut sim = flyer(EscapePolicy::Error);
    let err = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err();
    let SolveError::Escape { id, index, position, time, .. } = &err else { panic!("expected Escape, got {err}") };
    assert_eq!((*id, *index), (0, 0));
    assert!(position.x > 1.0 && position.x < 1.0 + 0.011, "x = {}", position.x);
    // x = 0.5 + t up to rounding: it passes 1 at the step ending at t = 0.50 or 0.51.
    assert!(*time > 0.5 - 1e-9 && *time < 0.51 + 1e-9, "t = {time}");
    let msg = err.to_string();
    assert!(msg.contains("particle id 0") && msg.contains("outside [0, 1]"), "{msg}");
}

#[test]
fn delete_removes_escaped_particles_and_keeps_the_others() {
    let mut sim = flyer(EscapePolicy::Delete);
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert_eq!(sim.particles().len(), 1);
    assert_eq!(sim.escaped_count(), 1);
    assert_eq!(sim.particles().id()[0], 1);
}

#[test]
fn ignore_lets_particles_go_and_periodic_axes_never_escape() {
    let mut sim = flyer(EscapePolicy::Ignore);
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert_eq!(sim.particles().len(), 2);
    let mut sim = flyer(EscapePolicy::Error);
    sim.set_periodic([true, false, false]).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert!(sim.particles().position()[0].x < 1.0);
}

#[test]
fn a_simulation_without_a_domain_confines_nothing() {
    let mut sim = Simulation::new("free");
    sim.set_time_step(0.01).unwrap();
    sim.set_time_max(1.0).unwrap();
    sim.add_species(Species::linear(1000.0, 10.0, 0.0).unwrap());
    sim.add_particle(Particle::new(DVec3::new(0.5, 0.5, 0.5), 0.01).with_velocity(DVec3::X)).unwrap();
    assert_eq!(sim.escape_policy(), EscapePolicy::Ignore);
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert!(sim.particles().position()[0].x > 1.4);
}

#[test]
fn a_particle_starting_outside_the_domain_is_a_settings_error() {
    let mut sim = flyer(EscapePolicy::Error);
    sim.add_particle(Particle::new(DVec3::new(0.5, 1.5, 0.5), 0.01)).unwrap();
    let err = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err();
    assert!(matches!(err, SolveError::Settings(_)), "{err}");
    let msg = err.to_string();
    assert!(msg.contains("particle id 2 position") && msg.contains("inside the domain"), "{msg}");
}

#[test]
fn a_time_step_too_small_to_advance_the_time_is_an_error_not_an_endless_loop() {
    let mut sim = flyer(EscapePolicy::Ignore);
    sim.set_time_step(1e-6).unwrap();
    sim.set_time_max(1e12).unwrap(); // ulp(1e12) = 1.2e-4: t += 1e-6 stalls long before tmax
    let err = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err().to_string();
    assert!(err.contains("time step") && err.contains("advance"), "{err}");
}
