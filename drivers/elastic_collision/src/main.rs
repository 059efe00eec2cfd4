//! `elastic_collision`: two equal spheres colliding head on, without gravity.
//!
//! Radius 0.5 mm, density 2000, approach speed 0.2 m/s (each moving at 0.1 m/s), a linear
//! spring-dashpot set from a collision time (default 2e-5 s) and a restitution coefficient
//! (default 1: elastic), time step t_c / 50. `.data` is written every step so that the
//! contact can be analysed: contact time, restitution, maximum overlap.

use std::process::ExitCode;

use clap::Parser;
use mercury::prelude::*;

/// Two spheres colliding head on.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(flatten)]
    common: DriverArgs,
    /// Restitution coefficient, in (0, 1]
    #[arg(long, default_value_t = 1.0, value_parser = driver::unit_fraction, allow_negative_numbers = true)]
    restitution: f64,
    /// Collision time t_c in seconds
    #[arg(long, default_value_t = 2e-5, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    collision_time: f64,
    /// Time steps per collision: dt = t_c / N
    #[arg(long, default_value_t = 50.0, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    steps_per_collision: f64,
}

const RADIUS: f64 = 5e-4;
const DENSITY: f64 = 2000.0;
const SPEED: f64 = 0.1;

struct Collision;

impl Hooks for Collision {
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        // Centres 2r + 1e-5 apart: first touch after 5e-5 s.
        let x = RADIUS + 5e-6;
        sim.add_particle(Particle::new(DVec3::new(-x, 0.0, 0.0), RADIUS).with_velocity(DVec3::new(SPEED, 0.0, 0.0)))?;
        sim.add_particle(Particle::new(DVec3::new(x, 0.0, 0.0), RADIUS).with_velocity(DVec3::new(-SPEED, 0.0, 0.0)))?;
        Ok(())
    }
}

fn build(args: &Args) -> Result<(Simulation, OutputSettings), BoxError> {
    let mut sim = Simulation::new("elastic_collision");
    sim.set_domain(DVec3::splat(-2e-3), DVec3::splat(2e-3))?;
    let mass = particle_mass(DENSITY, RADIUS, Dimension::Three);
    let law = LinearViscoelastic::for_reduced_mass(args.collision_time, args.restitution, reduced_mass(mass, mass))?;
    sim.add_species(Species::linear(DENSITY, law.stiffness, law.dissipation)?);
    sim.set_time_step(args.collision_time / args.steps_per_collision)?;
    sim.set_time_max(5e-5 + 5.0 * args.collision_time)?;
    let mut settings = OutputSettings::every(1);
    settings.restart = FileSpec::every(100);
    Ok((sim, settings))
}

fn main() -> ExitCode {
    let args = Args::parse();
    let options = driver::scene_options::<Args>();
    driver::run_scene("elastic_collision", &args.common, &options, &[], || build(&args), &mut Collision)
}
