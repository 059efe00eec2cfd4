//! `chute`: steady granular flow down a rough inclined plane, the setup of Silbert et al.
//! (2001, Phys. Rev. E 64, 051302) and MercuryDPM's chute demos.
//!
//! Units: particle diameter d = 1, particle mass m = 1 (density 6/pi), gravity g = 1. A
//! box `--length` x `--width` periodic in x (the flow direction) and y, a rough base of fixed
//! particles (a disordered monolayer of diameter-1 spheres at z = 0, placed at random without
//! overlaps until 500 draws in a row fail, as MercuryDPM's `MONOLAYER_DISORDERED` bottom) on a
//! flat wall at z = 0, and gravity tilted by the angle theta: g = (sin theta, 0, -cos theta).
//! The flowing particles fill the box to the height `--height` (in d, at solid fraction 0.6);
//! they are inserted at random without overlaps into a box 2.5 times as tall and settle.
//!
//! Contacts: linear spring-dashpot with restitution 0.88 and collision time `--collision-time`
//! (Silbert's k_n = 2e5 is t_c = 5e-3; the default 0.05, k_n = 2e3, keeps overlaps below 1 %
//! of d at the base of a 15 d layer), Cundall-Strack sliding friction k_t = 2/7 k_n, mu =
//! `--friction` (Silbert: 0.5). Time step t_c / 20.
//!
//! From `--average-from` on, every `--sample-interval` the depth profile (solid fraction,
//! density, velocity, stress: kinetic + contact) is added to a time average; at the end it is
//! written to `NAME.profile` (see `mercury::io::flows`) and the Bagnold fit printed (neither,
//! and no sampling, when `--files` leaves out `profile`). The restart files carry the
//! average's running sums, so a run continued with `--restart` writes the same profile as
//! an uninterrupted one.

use std::process::ExitCode;

use clap::Parser;
use mercury::check::worst;
use mercury::io::flows::{load_profile_sums, save_profile_sums, write_profile};
use mercury::post::{ProfileAccumulator, ProfileSettings, fit_bagnold};
use mercury::prelude::*;
use mercury::{InsertionBoundary, InsertionRegion, RadiusDistribution};

/// Flow down a rough inclined plane (Silbert et al. 2001).
#[derive(Parser, Debug, Clone)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(flatten)]
    common: DriverArgs,
    /// Inclination theta in degrees
    #[arg(long, default_value_t = 24.0, value_parser = driver::angle_below_90, allow_negative_numbers = true)]
    angle: f64,
    /// Height of the flowing layer, in particle diameters
    #[arg(long, default_value_t = 12.0, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    height: f64,
    /// Sliding friction coefficient mu
    #[arg(long, default_value_t = 0.5, value_parser = driver::non_negative_f64, allow_negative_numbers = true)]
    friction: f64,
    /// Length of the periodic box in the flow direction (x), in d
    #[arg(long, default_value_t = 10.0, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    length: f64,
    /// Width of the periodic box (y), in d
    #[arg(long, default_value_t = 5.0, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    width: f64,
    /// Contact duration t_c in sqrt(d/g) (Silbert et al.: 5e-3); --stiffness sets it instead
    #[arg(long, default_value_t = 0.05, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    collision_time: f64,
    /// Normal spring constant k_n in m g / d, as Silbert et al. state it (2e5): the contact
    /// duration follows from k_n and e = 0.88 (k_n = 2e3 is t_c = 0.05)
    #[arg(long, value_parser = driver::positive_f64, conflicts_with = "collision_time", allow_negative_numbers = true)]
    stiffness: Option<f64>,
    /// Start of the time average of the depth profile
    #[arg(long, default_value_t = 200.0, value_parser = driver::non_negative_f64, allow_negative_numbers = true)]
    average_from: f64,
    /// Interval between profile samples
    #[arg(long, default_value_t = 0.5, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    sample_interval: f64,
    /// Seed of the base and of the initial positions
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    seed: u64,
}

const DENSITY: f64 = 6.0 / std::f64::consts::PI;
const RESTITUTION: f64 = 0.88;

/// The contact duration: `--collision-time`, or the one `--stiffness` gives two particles of
/// mass `m` at restitution 0.88: `t_c = sqrt(m* (pi^2 + ln^2 e) / k_n)`, `m* = m/2` (the
/// inverse of `LinearViscoelastic::for_reduced_mass`).
fn contact_time(a: &Args, m: f64) -> f64 {
    match a.stiffness {
        Some(k) => (0.5 * m * (std::f64::consts::PI.powi(2) + RESTITUTION.ln().powi(2)) / k).sqrt(),
        None => a.collision_time,
    }
}
const SOLID_FRACTION: f64 = 0.6;

fn flowing_count(a: &Args) -> u64 {
    (SOLID_FRACTION * a.length * a.width * a.height / (std::f64::consts::PI / 6.0)).round() as u64
}

/// The base, the flowing particles, and the time-averaged profile (sampled only when
/// `chute.profile` is written).
struct Chute {
    args: Args,
    acc: ProfileAccumulator,
    next_sample: f64,
    profile: bool,
}

impl Hooks for Chute {
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        let a = &self.args;
        sim.seed_rng(a.seed);
        // Rough base: a disordered monolayer of fixed spheres at z = 0.
        let base =
            mercury::core::boundaries::rough_base(sim, (0.0, 0.0), (a.length, a.width), 0.0, 0.5, [true; 2], 500);
        for x in base {
            sim.add_particle(Particle::new(x, 0.5).fixed())?;
        }
        let top = 0.5 + 2.5 * a.height;
        let region = InsertionRegion::Box { min: DVec3::new(0.0, 0.0, 0.5), max: DVec3::new(a.length, a.width, top) };
        let mut fill = InsertionBoundary::new(region, RadiusDistribution::monodisperse(0.5)?, 0)?
            .up_to(flowing_count(a))
            .with_max_failed(5000)?;
        fill.insert(sim)?;
        if !fill.is_done() {
            return Err(format!(
                "could place only {} of {} particles in the fill region; lower --height or enlarge the box",
                fill.inserted(),
                flowing_count(a)
            )
            .into());
        }
        Ok(())
    }

    fn save_state(&self, _sim: &Simulation, state: &mut HookState) {
        let mut w = StateWriter::new();
        w.bool("profile", self.profile);
        if self.profile {
            w.f64("next_sample", self.next_sample);
            save_profile_sums(&mut w, "profile", &self.acc);
        }
        state.set("chute", w.into_lines());
    }

    fn restore_state(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        // A restart without the driver's state (an older mercury's): the average starts
        // again from the restart.
        let Some(r) = StateReader::open(sim.hook_state(), "chute") else { return Ok(()) };
        if r.bool("profile")? != self.profile {
            return Err(r
                .error(
                    None,
                    "profile",
                    "the restart was written with the profile on and this run has it off, or the reverse (--files)",
                )
                .into());
        }
        if self.profile {
            self.next_sample = r.f64("next_sample")?;
            self.acc = load_profile_sums(&r, "profile", self.acc.clone())?;
        }
        Ok(())
    }

    /// Samples at the start of a step, where positions, velocities and the contact forces are
    /// all those of time t (`actions_after_time_step` runs before the final half kick: there
    /// the velocities are half a step behind the positions).
    fn custom_output(&mut self, sim: &Simulation) {
        if !self.profile {
            return;
        }
        let t = sim.time();
        if t + 0.5 * sim.time_step() < self.next_sample.max(self.args.average_from) {
            return;
        }
        self.next_sample = t.max(self.args.average_from) + self.args.sample_interval;
        self.acc.add(sim);
    }
}

fn build(a: &Args) -> Result<(Simulation, OutputSettings), BoxError> {
    let mut sim = Simulation::new("chute");
    let theta = a.angle.to_radians();
    sim.set_gravity(DVec3::new(theta.sin(), 0.0, -theta.cos()))?;
    sim.set_domain(DVec3::new(0.0, 0.0, -0.5), DVec3::new(a.length, a.width, 0.5 + 2.5 * a.height))?;
    sim.set_periodic([true, true, false])?;
    let m = particle_mass(DENSITY, 0.5, Dimension::Three);
    let tc = contact_time(a, m);
    let law = LinearViscoelastic::for_equal_particles(tc, RESTITUTION, m)?;
    let species = Species::new(DENSITY, NormalModel::LinearViscoelastic(law))?.with_sliding_friction(Friction {
        stiffness: 2.0 / 7.0 * law.stiffness,
        dissipation: 0.0,
        coefficient: a.friction,
    })?;
    sim.add_species(species);
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0)?)?;
    sim.set_time_step(tc / 20.0)?;
    sim.set_time_max(300.0)?;
    // For the memory guard: the flowing particles and the base (a random monolayer covers
    // about 55 % of the plane with disks of radius 0.5).
    let base = (0.55 * a.length * a.width / (std::f64::consts::PI * 0.25)).ceil() as u64;
    sim.plan_particles(flowing_count(a) + base);
    let steps_per_unit = (1.0 / sim.time_step()).round() as u64;
    let mut settings = OutputSettings::every(10 * steps_per_unit);
    settings.fstat = FileSpec::none();
    Ok((sim, settings))
}

fn main() -> ExitCode {
    let args = Args::parse();
    // Bins of d/2 from the base to above the free surface.
    let hi = 1.2 * args.height + 4.0;
    let settings = ProfileSettings {
        axis: 2,
        lo: 0.0,
        hi,
        bins: (2.0 * hi).round() as usize,
        area: args.length * args.width,
        include_fixed: false,
    };
    let acc = match settings.validated().and_then(ProfileAccumulator::new) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let profile = args.common.writes(OutputFile::Profile);
    let mut hooks = Chute { args: args.clone(), acc, next_sample: 0.0, profile };
    let options = driver::scene_options::<Args>();
    let code = driver::run_scene("chute", &args.common, &options, &[OutputFile::Profile], || build(&args), &mut hooks);
    if code != ExitCode::SUCCESS || !profile {
        return code;
    }
    if hooks.acc.samples() == 0 {
        if !args.common.quiet {
            eprintln!("chute: the run ended before --average-from {}: no profile written", Num(args.average_from));
        }
        return ExitCode::SUCCESS;
    }
    let profile = match hooks.acc.finish() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let path = driver::output_dir("chute", &args.common).join("chute.profile");
    if let Err(e) = write_profile(&path, &profile) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    if !args.common.quiet {
        // Flow height: where the solid fraction falls to half its bulk value.
        let bulk = worst(profile.bins.iter().map(|b| b.solid_fraction));
        let h = worst(profile.bins.iter().filter(|b| b.solid_fraction > 0.5 * bulk).map(|b| b.z));
        // z from the top of the base (z = 0.5), one diameter away from the base and the
        // surface (the range of the fulltest check).
        let pts: Vec<(f64, f64)> =
            profile.bins.iter().filter(|b| b.z > 1.5 && b.z < h - 1.0).map(|b| (b.z - 0.5, b.velocity.x)).collect();
        match fit_bagnold(&pts, h - 0.5) {
            Ok(f) => eprintln!(
                "chute: {} samples, flow height {}, Bagnold fit u = {} + {} (H^a - (H - z)^a), a = {}",
                profile.samples,
                Num(h),
                Num(f.slip),
                Num(f.prefactor),
                Num(f.exponent)
            ),
            Err(e) => eprintln!("chute: no Bagnold fit: {e}"),
        }
        eprintln!("chute: wrote {}", path.display());
    }
    ExitCode::SUCCESS
}
