//! `free_fall_fixed_particle`: the seed's free fall with the bottom wall replaced by a fixed
//! particle at (xmax/2, 0). The falling disk (radius 0.5 mm, from (0.005, 0.05) at rest)
//! first touches the fixed disk when its centre reaches y = 0.001, at t = 0.1 exactly.

use std::process::ExitCode;

use clap::Parser;
use mercury::prelude::*;

/// Free fall onto a fixed particle.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(flatten)]
    common: DriverArgs,
}

struct FreeFallFixed;

impl Hooks for FreeFallFixed {
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        let (lo, hi) = (sim.domain_min(), sim.domain_max());
        // The seed's replacement for the bottom wall.
        sim.add_particle(Particle::new(DVec3::new(hi.x / 2.0, 0.0, 0.0), 0.0005).fixed())?;
        sim.add_wall(Wall::infinite(DVec3::new(-1.0, 0.0, 0.0), -lo.x)?)?;
        sim.add_wall(Wall::infinite(DVec3::new(1.0, 0.0, 0.0), hi.x)?)?;
        sim.add_wall(Wall::infinite(DVec3::new(0.0, 1.0, 0.0), hi.y)?)?;
        sim.add_particle(Particle::new(DVec3::new(0.5 * (lo.x + hi.x), 0.05, 0.0), 0.0005))?;
        Ok(())
    }
}

fn build() -> Result<(Simulation, OutputSettings), BoxError> {
    let mut sim = Simulation::new("free_fall_fixed_particle");
    sim.set_dimension(Dimension::Two);
    sim.set_domain(DVec3::ZERO, DVec3::new(0.01, 0.1, 0.0))?;
    sim.set_gravity(DVec3::new(0.0, -9.8, 0.0))?;
    sim.set_time_step(1e-6)?;
    sim.set_time_max(1.0)?;
    sim.add_species(Species::linear(2000.0, 1e4, 0.0)?);
    Ok((sim, OutputSettings::every(500)))
}

fn main() -> ExitCode {
    let args = Args::parse();
    let options = driver::scene_options::<Args>();
    driver::run_scene("free_fall_fixed_particle", &args.common, &options, &[], build, &mut FreeFallFixed)
}
