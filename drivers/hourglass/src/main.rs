//! `hourglass`: the seed's HourGlass (MercuryDPM's `HourGlass2DDemo` / `HourGlass3DDemo`): a
//! funnel that holds particles on a bottom which opens at `--open-time`, after which they
//! drain through the neck under gravity. Friction decides whether they flow or jam.
//!
//! Common to both (anchor 5.4): domain x, y in [0, 0.1], z in [0, 0.6]; the neck narrows the
//! container by 0.025 on each side over a height of 0.05 above and below z_c = 0.3; radii
//! U(6e-3, 10e-3); gravity 9.8 down z; rho = 2000, k = 1e5, gamma = 0.63; sliding friction
//! mu = `--friction` (seed 0.5), k_t = 1.2e4, gamma_t = 0.063; rolling friction
//! mu_r = `--rolling-friction` (seed 0.2; lever arm 2R*, half of a `torque / (R* F_n)`
//! coefficient), k_r = 1.2e4, gamma_r = 0.063; torsion mu_o = 0.1 (same lever arm),
//! k_o = 1.2e4 (both dropped when `--friction 0`); dt = t_c(m_min) / 50.
//!
//! The bottom is the 3D demo's: an `InfiniteWall` at the neck (z = 0.3) that moves to the
//! floor z = 0 at the open time (MercuryDPM: t = 0.9), in both dimensions.
//!
//! - `--dim 2` (`HourGlass2DDemo`): particles at y = 0 (a planar scene of spheres), walls at
//!   x = 0 and x = 0.1 and two open-prism wedges; rows from z = 0.35 upward (step 0.02), x
//!   from 0.01 in steps of 0.01999 while x < 0.1, until more than `--particles` (default 100,
//!   giving 105). tmax 2.
//! - `--dim 3` (`HourGlass3DDemo`): an outer cylinder of radius 0.05 about z through (0.05,
//!   0.05) and the neck revolved from (0.05, 0.35) -> (0.025, 0.30) -> (0.05, 0.25); particles
//!   on rings of radius 0.04, 0.04 - 0.01999, ..., arc spacing 0.02, layers from z = 0.35
//!   (step 0.02), initial velocity (U(-1, 1), 0, U(-1, 0)), until more than `--particles`
//!   (default 600, giving 612). tmax 10.
//!
//! At the end the driver prints how many particles have passed the neck's narrowest section.

use std::process::ExitCode;

use clap::Parser;
use mercury::geometry::{AxisymmetricIntersectionOfWalls, DVec2, IntersectionOfWalls, Profile};
use mercury::prelude::*;
use rand::RngExt;

/// The seed's hourglass: a funnel whose bottom opens, draining under gravity.
#[derive(Parser, Debug, Clone)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(flatten)]
    common: DriverArgs,
    /// 2 (HourGlass2D, a planar scene) or 3 (HourGlass3D)
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3), allow_negative_numbers = true)]
    dim: u8,
    /// Sliding friction coefficient (0: frictionless, no rolling or torsion friction either)
    #[arg(long, default_value_t = 0.5, value_parser = driver::non_negative_f64, allow_negative_numbers = true)]
    friction: f64,
    /// Rolling friction coefficient mu_r; lever arm 2R* (MercuryDPM's): half of a
    /// torque / (R* F_n) coefficient
    #[arg(long, default_value_t = 0.2, value_parser = driver::non_negative_f64, allow_negative_numbers = true)]
    rolling_friction: f64,
    /// Time at which the bottom opens
    #[arg(long, default_value_t = 0.9, value_parser = driver::non_negative_f64, allow_negative_numbers = true)]
    open_time: f64,
    /// Stop filling once more than this many particles are placed [default: 100 in 2D, 600 in 3D]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), allow_negative_numbers = true)]
    particles: Option<u32>,
    /// Seed of the radii and initial velocities
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    seed: u64,
}

const NECK_Z: f64 = 0.3;
const R_MIN: f64 = 6e-3;
const R_MAX: f64 = 10e-3;

struct HourGlass {
    args: Args,
    opened: bool,
    /// (particles below the neck, all particles) at the end.
    drained: (usize, usize),
}

impl HourGlass {
    fn fill_count(&self) -> usize {
        self.args.particles.map_or(if self.args.dim == 2 { 100 } else { 600 }, |n| n as usize)
    }
}

impl Hooks for HourGlass {
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        sim.seed_rng(self.args.seed);
        let n = self.fill_count();
        let mut placed = 0;
        let mut z = 0.35;
        if self.args.dim == 2 {
            while placed <= n {
                let mut x = 0.01;
                while x < 0.1 {
                    let r = R_MIN + (R_MAX - R_MIN) * sim.rng().random::<f64>();
                    sim.add_particle(Particle::new(DVec3::new(x, 0.0, z), r))?;
                    placed += 1;
                    x += 0.01999;
                }
                z += 0.02;
            }
        } else {
            while placed <= n {
                let mut rho = 0.04;
                while rho > 0.0 {
                    let count = ((std::f64::consts::TAU * rho / 0.02).floor() as usize).max(1);
                    for k in 0..count {
                        let phi = std::f64::consts::TAU * k as f64 / count as f64;
                        let r = R_MIN + (R_MAX - R_MIN) * sim.rng().random::<f64>();
                        let v = DVec3::new(2.0 * sim.rng().random::<f64>() - 1.0, 0.0, -sim.rng().random::<f64>());
                        let x = DVec3::new(0.05 + rho * phi.cos(), 0.05 + rho * phi.sin(), z);
                        sim.add_particle(Particle::new(x, r).with_velocity(v))?;
                        placed += 1;
                    }
                    rho -= 0.01999;
                }
                z += 0.02;
            }
        }
        Ok(())
    }

    fn save_state(&self, _sim: &Simulation, state: &mut HookState) {
        let mut w = StateWriter::new();
        w.bool("opened", self.opened);
        state.set("hourglass", w.into_lines());
    }

    fn restore_state(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        match StateReader::open(sim.hook_state(), "hourglass") {
            Some(r) => self.opened = r.bool("opened")?,
            // A restart without the driver's state (an older mercury's): the bottom opened
            // after the step that reached the open time.
            None => self.opened = sim.time() >= self.args.open_time,
        }
        Ok(())
    }

    fn actions_after_time_step(&mut self, sim: &mut Simulation) {
        if !self.opened && sim.time() + sim.time_step() > self.args.open_time {
            // The bottom (the last wall) drops from the neck to the floor.
            if let Some(w) = sim.walls_mut().last_mut() {
                // A finite normal and position: cannot fail.
                let _ = w.set_infinite(DVec3::NEG_Z, 0.0);
            }
            self.opened = true;
        }
    }

    fn actions_after_solve(&mut self, sim: &mut Simulation) {
        let below = sim.particles().position().iter().filter(|x| x.z < NECK_Z).count();
        self.drained = (below, sim.particles().len());
    }
}

fn species(a: &Args) -> Result<Species, BoxError> {
    let s = Species::linear(2000.0, 1e5, 0.63)?;
    if a.friction == 0.0 {
        return Ok(s);
    }
    let mut s = s.with_sliding_friction(Friction { stiffness: 1.2e4, dissipation: 0.063, coefficient: a.friction })?;
    if a.rolling_friction > 0.0 {
        s = s.with_rolling_friction(Friction {
            stiffness: 1.2e4,
            dissipation: 0.063,
            coefficient: a.rolling_friction,
        })?;
    }
    Ok(s.with_torsion_friction(Friction { stiffness: 1.2e4, dissipation: 0.0, coefficient: 0.1 })?)
}

fn build(a: &Args) -> Result<(Simulation, OutputSettings), BoxError> {
    let mut sim = Simulation::new(if a.dim == 2 { "hourglass_2d" } else { "hourglass_3d" });
    sim.set_domain(DVec3::ZERO, DVec3::new(0.1, 0.1, 0.6))?;
    sim.set_gravity(DVec3::new(0.0, 0.0, -9.8))?;
    // The seed's fill starts inside the funnel and stacks its rows above the domain's top
    // (z up to 0.61 in 2D, 0.99 in 3D): they fall in. The container is closed, so nothing
    // leaves otherwise; the domain only bounds output and neighbour search.
    sim.set_escape_policy(EscapePolicy::Ignore);
    let s = species(a)?;
    let m_min = particle_mass(2000.0, R_MIN, Dimension::Three);
    let tc = s.pair_law().collision_time(0.5 * m_min)?;
    sim.add_species(s);
    if a.dim == 2 {
        sim.add_wall(Wall::infinite(DVec3::NEG_X, 0.0)?)?;
        sim.add_wall(Wall::infinite(DVec3::X, 0.1)?)?;
        let zc = NECK_Z;
        let left = [DVec3::new(0.0, 0.0, zc + 0.05), DVec3::new(0.025, 0.0, zc), DVec3::new(0.0, 0.0, zc - 0.05)];
        let right = [DVec3::new(0.1, 0.0, zc - 0.05), DVec3::new(0.075, 0.0, zc), DVec3::new(0.1, 0.0, zc + 0.05)];
        sim.add_wall(Wall::new(IntersectionOfWalls::open_prism(&left)?)?)?;
        sim.add_wall(Wall::new(IntersectionOfWalls::open_prism(&right)?)?)?;
    } else {
        let origin = DVec3::new(0.05, 0.05, 0.0);
        sim.add_wall(Wall::new(AxisymmetricIntersectionOfWalls::outer_cylinder(origin, DVec3::Z, 0.05)?)?)?;
        let neck = Profile::open_prism(&[DVec2::new(0.05, 0.35), DVec2::new(0.025, 0.30), DVec2::new(0.05, 0.25)])?;
        sim.add_wall(Wall::new(AxisymmetricIntersectionOfWalls::new(origin, DVec3::Z, neck)?)?)?;
    }
    // The bottom, at the neck until it opens.
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, -NECK_Z)?)?;
    sim.set_time_step(tc / 50.0)?;
    sim.set_time_max(if a.dim == 2 { 2.0 } else { 10.0 })?;
    // For the memory guard: the fill stops after the layer that passes the count.
    let fill = a.particles.map_or(if a.dim == 2 { 100 } else { 600 }, u64::from);
    sim.plan_particles(fill + fill / 10 + 100);
    // .fstat with every .data record: MercuryCG's fstatistics pairs the two files' records by
    // their order.
    Ok((sim, OutputSettings::every(500)))
}

fn main() -> ExitCode {
    let args = Args::parse();
    let mut hooks = HourGlass { args: args.clone(), opened: false, drained: (0, 0) };
    let name = if args.dim == 2 { "hourglass_2d" } else { "hourglass_3d" };
    let options = driver::scene_options::<Args>();
    let code = driver::run_scene(name, &args.common, &options, &[], || build(&args), &mut hooks);
    if code == ExitCode::SUCCESS && !args.common.quiet {
        let (below, all) = hooks.drained;
        eprintln!("{name}: {below} of {all} particles through the neck (z < 0.3) at the end");
    }
    code
}
