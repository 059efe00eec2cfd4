//! `free_fall`: the seed's free-fall scene. One disk (2D) of radius 0.5 mm falls from rest
//! under gravity in a 0.01 x 0.1 box with four walls and bounces elastically on the bottom
//! wall (k = 1e4, no dissipation, rho = 2000, dt = 1e-6, t = 0..1).
//!
//! `--mercurydpm-selftest` runs MercuryDPM 1.0's `FreeFallSelfTest` scene instead (a sphere
//! of radius 5 mm, k = 8e6, one wall), whose `.ene` MercuryDPM ships as a gold file, with
//! MercuryDPM's integrator (`velocity-verlet-half-step`), so that it reproduces that file;
//! `--integrator` still overrides it (e.g. `velocity-verlet`, mercury's more accurate scheme).

use std::process::ExitCode;

use clap::Parser;
use mercury::prelude::*;

/// The seed's free-fall scene: a disk falling onto a wall.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(flatten)]
    common: DriverArgs,
    /// Run MercuryDPM's FreeFallSelfTest scene instead, with MercuryDPM's integrator
    /// (velocity-verlet-half-step unless --integrator says otherwise), to compare with its
    /// gold file
    #[arg(long)]
    mercurydpm_selftest: bool,
}

/// Builds the walls and the particle (MercuryDPM's `setupInitialConditions`).
struct FreeFall {
    selftest: bool,
}

impl Hooks for FreeFall {
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        let (lo, hi) = (sim.domain_min(), sim.domain_max());
        if self.selftest {
            sim.add_wall(Wall::infinite(DVec3::new(0.0, -1.0, 0.0), -lo.y)?)?;
            sim.add_particle(Particle::new(DVec3::new(0.005, 0.095, 0.0), 0.005))?;
        } else {
            sim.add_wall(Wall::infinite(DVec3::new(-1.0, 0.0, 0.0), -lo.x)?)?;
            sim.add_wall(Wall::infinite(DVec3::new(1.0, 0.0, 0.0), hi.x)?)?;
            sim.add_wall(Wall::infinite(DVec3::new(0.0, -1.0, 0.0), -lo.y)?)?;
            sim.add_wall(Wall::infinite(DVec3::new(0.0, 1.0, 0.0), hi.y)?)?;
            sim.add_particle(Particle::new(DVec3::new(0.5 * (lo.x + hi.x), 0.05, 0.0), 0.0005))?;
        }
        Ok(())
    }
}

fn build(selftest: bool) -> Result<(Simulation, OutputSettings), BoxError> {
    let mut sim = Simulation::new(if selftest { "FreeFallSelfTest" } else { "free_fall" });
    sim.set_dimension(Dimension::Two);
    sim.set_domain(DVec3::ZERO, DVec3::new(0.01, 0.1, 0.0))?;
    sim.set_gravity(DVec3::new(0.0, -9.8, 0.0))?;
    sim.set_time_step(1e-6)?;
    sim.set_time_max(1.0)?;
    let mut settings = OutputSettings::every(500);
    if selftest {
        // MercuryDPM's FreeFallSelfTest: spheres in a 2D scene, fstat off, and MercuryDPM's
        // scheme (the gold file is its output; `--integrator` is applied after this).
        sim.set_particle_dimension(Dimension::Three);
        sim.set_integrator(Integrator::VelocityVerletHalfStep);
        sim.add_species(Species::linear(2000.0, 8e6, 0.0)?);
        settings.fstat = FileSpec::none();
    } else {
        sim.add_species(Species::linear(2000.0, 1e4, 0.0)?);
    }
    Ok((sim, settings))
}

fn main() -> ExitCode {
    let args = Args::parse();
    let selftest = args.mercurydpm_selftest;
    let options = driver::scene_options::<Args>();
    driver::run_scene("free_fall", &args.common, &options, &[], || build(selftest), &mut FreeFall { selftest })
}
