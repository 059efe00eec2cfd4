//! Bad values through the Rust API: every constructor and setter returns a typed error that
//! names the field and what was expected; nothing panics.

use mercury::SolveError;
use mercury::prelude::*;

fn message<T: std::fmt::Debug, E: std::fmt::Display>(r: Result<T, E>) -> String {
    match r {
        Ok(v) => panic!("expected an error, got {v:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn constructors_and_setters_reject_bad_values_with_a_message() {
    let mut sim = Simulation::new("api");
    let cases: Vec<(String, &str)> = vec![
        (message(sim.set_time_step(0.0)), "time step"),
        (message(sim.set_time_step(-1e-3)), "time step"),
        (message(sim.set_time_step(f64::NAN)), "time step"),
        (message(sim.set_time_max(f64::INFINITY)), "finite"),
        (message(sim.set_gravity(DVec3::new(0.0, f64::NAN, 0.0))), "gravity"),
        (message(sim.set_domain(DVec3::ONE, DVec3::ZERO)), "min <= max"),
        (message(sim.set_skin(-1.0)), "skin"),
        (message(Species::linear(-1.0, 1e3, 0.0)), "density"),
        (message(Species::linear(1000.0, 0.0, 0.0)), "stiffness"),
        (message(Species::linear(1000.0, 1e3, -1.0)), "dissipation"),
        (message(Species::linear(1000.0, f64::NAN, 0.0)), "stiffness"),
        (message(LinearViscoelastic::for_reduced_mass(1e-3, 1.5, 1.0)), "restitution"),
        (message(LinearViscoelastic::for_reduced_mass(1e-3, 0.0, 1.0)), "restitution"),
        (message(LinearViscoelastic::for_reduced_mass(-1e-3, 0.5, 1.0)), "collision"),
        (message(Wall::infinite(DVec3::ZERO, 0.0)), "normal"),
        (message(Wall::infinite(DVec3::new(f64::NAN, 0.0, 1.0), 0.0)), "normal"),
        (message(sim.add_particle(Particle::new(DVec3::ZERO, 0.001))), "species 0"),
    ];
    sim.add_species(Species::linear(1000.0, 1e3, 0.0).unwrap());
    let more: Vec<(String, &str)> = vec![
        (message(sim.add_particle(Particle::new(DVec3::ZERO, -0.001))), "radius"),
        (message(sim.add_particle(Particle::new(DVec3::ZERO, 0.0))), "radius"),
        (message(sim.add_particle(Particle::new(DVec3::new(f64::INFINITY, 0.0, 0.0), 0.001))), "position"),
        (message(sim.add_particle(Particle::new(DVec3::ZERO, 0.001).with_velocity(DVec3::NAN))), "velocity"),
        (message(sim.add_particle(Particle::new(DVec3::ZERO, 0.001).with_species(4))), "species 4"),
        (message(sim.add_wall(Wall::infinite(DVec3::Z, 0.0).unwrap().with_species(9))), "species 9"),
    ];
    for (msg, expect) in cases.iter().chain(&more) {
        assert!(msg.contains(expect), "'{msg}' should mention '{expect}'");
    }
}

#[test]
fn a_particle_outside_the_domain_is_rejected_before_the_run() {
    let mut sim = Simulation::new("outside");
    sim.set_domain(DVec3::ZERO, DVec3::ONE).unwrap();
    sim.set_time_step(1e-3).unwrap();
    sim.set_time_max(1e-2).unwrap();
    sim.add_species(Species::linear(1000.0, 1e3, 0.0).unwrap());
    sim.add_particle(Particle::new(DVec3::new(2.0, 0.5, 0.5), 0.01)).unwrap();
    let err = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err();
    assert!(matches!(err, SolveError::Settings(_)));
    assert!(err.to_string().contains("inside the domain"), "{err}");
    sim.set_escape_policy(EscapePolicy::Ignore);
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
}

/// The prelude has the sink that writes nothing next to the hooks that do nothing, and the
/// two linear-law constructors agree once their masses are read as named: for two equal
/// particles of mass m, `for_equal_particles(m)` is `for_reduced_mass(m / 2)`.
#[test]
fn prelude_and_named_masses() {
    let mut sim = Simulation::new("quiet");
    sim.set_time_step(1e-3).unwrap();
    sim.set_time_max(1e-2).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let m = particle_mass(2500.0, 1e-3, Dimension::Three);
    let a = LinearViscoelastic::for_equal_particles(1e-4, 0.7, m).unwrap();
    let b = LinearViscoelastic::for_reduced_mass(1e-4, 0.7, 0.5 * m).unwrap();
    assert_eq!(a, b);
    assert!((a.collision_time(reduced_mass(m, m)).unwrap() / 1e-4 - 1.0).abs() < 1e-12);
    // Named parameters: leaving out the dashpot leaves it zero.
    let s = Species::linear(2500.0, 1e3, 0.0)
        .unwrap()
        .with_sliding_friction(Friction { stiffness: 300.0, coefficient: 0.4, ..Friction::default() })
        .unwrap();
    let e = Species::linear(2500.0, 1e3, 0.0).unwrap().with_sliding_friction(Friction::default()).unwrap_err();
    assert!(e.to_string().contains("stiffness") || e.to_string().contains("dissipation"), "{e}");
    assert_eq!(s.kind(), "LinearViscoelasticSlidingFrictionSpecies");
}
