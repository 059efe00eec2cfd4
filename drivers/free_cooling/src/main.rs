//! `free_cooling`: MercuryDPM's free-cooling demos: a periodic granular gas of inelastic
//! particles that cools by collisions (Haff's law).
//!
//! - `--dim 2` (default, MercuryDPM's `FreeCoolingDemo`): 2000 disks of radius 2e-4 on a
//!   45 x 45 square lattice in a periodic [0, 0.032]^2 box, rho = 10000, k = 1e3,
//!   velocities U(-1e-3, 1e-3) per component minus the centre-of-mass velocity,
//!   dt = 5e-5, tmax = 100; the dashpot gamma = 0.25 (e = 0.61) is switched on at t = 20.
//! - `--dim 3` (`FreeCooling3DDemo`): 1000 spheres of radius 2.5e-3 on a 10^3 lattice in a
//!   periodic 0.064^3 box, rho = 2000, k = 1e3, velocities U(-2, 2), dt = 5e-5, tmax = 50;
//!   gamma = 0.232 from t = 20 (MercuryDPM's demo means to switch it on but, by a bug,
//!   never does; here it is switched on).
//!
//! `--particles N`, `--restitution E`, `--switch-time T` change the scene; the lattice
//! spacing keeps the demo's packing fraction.

use std::process::ExitCode;

use clap::Parser;
use mercury::prelude::*;
use rand::{RngExt, SeedableRng};

/// A freely cooling granular gas (Haff's law).
#[derive(Parser, Debug, Clone)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(flatten)]
    common: DriverArgs,
    /// Dimension of the demo: 2 (disks) or 3 (spheres)
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3), allow_negative_numbers = true)]
    dim: u8,
    /// Number of particles [default: the demo's, 2000 in 2D, 1000 in 3D]
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..), allow_negative_numbers = true)]
    particles: Option<u32>,
    /// Restitution after the switch [default: the demo's dashpot, e = 0.61 in 2D, 0.20 in 3D]
    #[arg(long, value_parser = driver::unit_fraction, allow_negative_numbers = true)]
    restitution: Option<f64>,
    /// Time at which the dashpot is switched on [default: 20]
    #[arg(long, value_parser = driver::non_negative_f64, allow_negative_numbers = true)]
    switch_time: Option<f64>,
    /// Seed of the initial velocities
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    seed: u64,
}

/// The demo's parameters.
#[derive(Debug, Clone, Copy)]
struct Demo {
    dim: Dimension,
    n: usize,
    side: f64,
    radius: f64,
    density: f64,
    stiffness: f64,
    dissipation: f64,
    speed: f64,
    tmax: f64,
}

impl Demo {
    fn new(a: &Args) -> Result<Self, BoxError> {
        let mut d = if a.dim == 2 {
            Self {
                dim: Dimension::Two,
                n: 2000,
                side: 0.032,
                radius: 2e-4,
                density: 1e4,
                stiffness: 1e3,
                dissipation: 0.25,
                speed: 1e-3,
                tmax: 100.0,
            }
        } else {
            Self {
                dim: Dimension::Three,
                n: 1000,
                side: 0.064,
                radius: 2.5e-3,
                density: 2000.0,
                stiffness: 1e3,
                dissipation: 0.232,
                speed: 2.0,
                tmax: 50.0,
            }
        };
        if let Some(n) = a.particles {
            // Same packing fraction: the box grows with N^(1/dim).
            let ratio = n as f64 / d.n as f64;
            d.side *= if a.dim == 2 { ratio.sqrt() } else { ratio.cbrt() };
            d.n = n as usize;
        }
        if let Some(e) = a.restitution {
            let m = particle_mass(d.density, d.radius, d.dim);
            let tc = LinearViscoelastic::new(d.stiffness, 0.0)?.collision_time(0.5 * m)?;
            // Keep k; choose gamma for e (the contact time then changes slightly).
            let ln_e = e.ln();
            let m_red = 0.5 * m;
            let w0 = (d.stiffness / m_red).sqrt();
            // e = exp(-eta pi / omega), omega^2 = w0^2 - eta^2  =>  eta = -ln(e) w0 / sqrt(pi^2 + ln(e)^2).
            let eta = -ln_e * w0 / (std::f64::consts::PI.powi(2) + ln_e * ln_e).sqrt();
            d.dissipation = 2.0 * m_red * eta;
            let _ = tc;
        }
        Ok(d)
    }
}

/// Switches the dashpot on at `switch_time` (the demo's `actionsBeforeTimeStep`).
struct Cooling {
    demo: Demo,
    switch_time: f64,
    seed: u64,
}

impl Hooks for Cooling {
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        let d = &self.demo;
        let per_row = match d.dim {
            Dimension::Two => (d.n as f64).sqrt().floor() as usize + 1,
            Dimension::Three => (d.n as f64).powf(0.33).floor() as usize + 1,
        };
        let mut rng = mercury::core::Pcg64::seed_from_u64(self.seed);
        let spacing = d.side / (per_row + 1) as f64;
        let mut placed = 0;
        'fill: for ix in 0..per_row {
            for iy in 0..per_row {
                for iz in 0..if d.dim == Dimension::Two { 1 } else { per_row } {
                    if placed == d.n {
                        break 'fill;
                    }
                    let z = if d.dim == Dimension::Two { 0.0 } else { spacing * (iz + 1) as f64 };
                    let x = DVec3::new(spacing * (ix + 1) as f64, spacing * (iy + 1) as f64, z);
                    let mut u = || d.speed * (2.0 * rng.random::<f64>() - 1.0);
                    let v = match d.dim {
                        Dimension::Two => DVec3::new(u(), u(), 0.0),
                        Dimension::Three => DVec3::new(u(), u(), u()),
                    };
                    sim.add_particle(Particle::new(x, d.radius).with_velocity(v))?;
                    placed += 1;
                }
            }
        }
        // Remove the centre-of-mass velocity.
        let n = sim.particles().len() as f64;
        let mean = sim.particles().velocity().iter().fold(DVec3::ZERO, |s, v| s + *v) / n;
        for v in sim.particles_mut().velocity_mut() {
            *v -= mean;
        }
        Ok(())
    }

    fn actions_before_time_step(&mut self, sim: &mut Simulation) {
        let on = sim.time() >= self.switch_time;
        let dissipation = if on { self.demo.dissipation } else { 0.0 };
        let current = match sim.species().get(0).map(|s| s.normal) {
            Some(NormalModel::LinearViscoelastic(l)) => l.dissipation,
            _ => return,
        };
        if current != dissipation {
            let k = self.demo.stiffness;
            let _ = sim.species_mut().update(0, |s| {
                s.normal = NormalModel::LinearViscoelastic(LinearViscoelastic { stiffness: k, dissipation });
            });
        }
    }
}

fn build(d: &Demo) -> Result<(Simulation, OutputSettings), BoxError> {
    let mut sim = Simulation::new(if d.dim == Dimension::Two { "free_cooling_2d" } else { "free_cooling_3d" });
    sim.set_dimension(d.dim);
    let hi = match d.dim {
        Dimension::Two => DVec3::new(d.side, d.side, 0.0),
        Dimension::Three => DVec3::splat(d.side),
    };
    sim.set_domain(DVec3::ZERO, hi)?;
    sim.set_periodic([true, true, d.dim == Dimension::Three])?;
    sim.set_time_step(5e-5)?;
    sim.set_time_max(d.tmax)?;
    sim.add_species(Species::linear(d.density, d.stiffness, 0.0)?);
    // For the memory guard, before `setup_initial_conditions` creates them.
    sim.plan_particles(d.n as u64);
    let mut settings = OutputSettings::every(4000);
    settings.fstat = FileSpec::none();
    Ok((sim, settings))
}

fn main() -> ExitCode {
    let args = Args::parse();
    let demo = match Demo::new(&args) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut hooks = Cooling { demo, switch_time: args.switch_time.unwrap_or(20.0), seed: args.seed };
    let options = driver::scene_options::<Args>();
    driver::run_scene("free_cooling", &args.common, &options, &[], || build(&demo), &mut hooks)
}
