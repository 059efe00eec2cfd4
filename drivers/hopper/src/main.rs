//! `hopper`: a flat-bottomed cylindrical silo filled by an insertion boundary and drained
//! through a circular outlet by a deletion boundary, writing the discharge curve (the
//! setup of Beverloo's law, W = C rho_b sqrt(g) (D - k d)^(5/2)).
//!
//! Units: mean diameter d = 1, density 6/pi (a particle of diameter 1 has mass 1), g = 1.
//! Radii uniform in [0.45, 0.55] (the seed's polydispersity helper). A cylinder of radius
//! `--radius` about the z axis; at z = 0 a bottom plate (thickness 0.2) with a central hole of
//! diameter `--outlet`, closed from below by a gate (a disc under the plate, touching only the
//! particles in the orifice) that is switched off at `--open-time`.
//! `--particles` particles are inserted without overlaps into the cylinder above the plate
//! (a hopper-shaped insertion region, seeded from the simulation's generator; whatever does
//! not fit at first is inserted as the packing settles) and settle under gravity. After the
//! opening, particles falling below z = -2 are deleted; the cumulative mass and count removed
//! against time is `NAME.discharge` (with, in its comment lines, the outlet size, the silo
//! radius, and at the opening: the bulk density of the settled packing, the mass and number
//! of the particles, their kinetic energy per particle in m g d (translational plus
//! rotational: how much the packing is still moving) and the highest particle centre). The run stops when `--drain-fraction` of the particles
//! have left, when nothing has left for 20 time units after the opening (a jam), or at tmax.
//!
//! Contacts as in `chute`: linear spring-dashpot, restitution 0.88, collision time
//! `--collision-time` (default 0.05), sliding friction k_t = 2/7 k_n, mu = `--friction`;
//! rolling friction (off by default) k_r = 2/7 k_n, mu_r = `--rolling-friction`; walls
//! have the particles' species. Time step t_c / 20.
//!
//! The Beverloo sweep (`cargo xtask cases --long hopper_beverloo`) scales the scene with the
//! outlet: radius 1.25 D + 4 d (silo diameter > 2.5 D, the first of Nedderman's conditions
//! for a rate independent of the wall; the second, diameter > D + 30 d, holds only from
//! D = 22 d on), enough particles that the fill height stays above 2 D while the
//! rate is measured, and an opening time long enough for the packing to come to rest (the
//! kinetic energy at the opening is in the discharge file); it runs at `--friction 0.2`
//! (at the default 0.5 the fitted exponent is 2.9 over 6-20 d: see the README).

use std::process::ExitCode;

use clap::Parser;
use mercury::core::boundaries::core_bulk_density;
use mercury::geometry::{AxisymmetricIntersectionOfWalls, DVec2, Profile};
use mercury::io::flows::{load_deletion, load_opening, save_deletion, save_opening, write_discharge};
use mercury::prelude::*;
use mercury::{DeletionBoundary, InsertionBoundary, InsertionRegion, OpeningSnapshot, RadiusDistribution};

/// A silo filled by insertion and drained through an outlet, writing its discharge curve.
#[derive(Parser, Debug, Clone)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(flatten)]
    common: DriverArgs,
    /// Outlet diameter D, in mean particle diameters
    #[arg(long, default_value_t = 5.0, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    outlet: f64,
    /// Silo radius, in mean particle diameters
    #[arg(long, default_value_t = 6.0, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    radius: f64,
    /// Number of particles inserted
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..), allow_negative_numbers = true)]
    particles: u64,
    /// Sliding friction coefficient mu
    #[arg(long, default_value_t = 0.5, value_parser = driver::non_negative_f64, allow_negative_numbers = true)]
    friction: f64,
    /// Rolling friction coefficient mu_r (0: none; rolling stiffness 2/7 k_n, no dashpot);
    /// lever arm 2R* (MercuryDPM's): half of a torque / (R* F_n) coefficient
    #[arg(long, default_value_t = 0.0, value_parser = driver::non_negative_f64, allow_negative_numbers = true)]
    rolling_friction: f64,
    /// Time at which the outlet opens
    #[arg(long, default_value_t = 25.0, value_parser = driver::non_negative_f64, allow_negative_numbers = true)]
    open_time: f64,
    /// Stop once this fraction of the particles has left
    #[arg(long, default_value_t = 0.8, value_parser = driver::unit_fraction, allow_negative_numbers = true)]
    drain_fraction: f64,
    /// Contact duration t_c in sqrt(d/g)
    #[arg(long, default_value_t = 0.05, value_parser = driver::positive_f64, allow_negative_numbers = true)]
    collision_time: f64,
    /// Seed of the radii and positions
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    seed: u64,
}

const DENSITY: f64 = 6.0 / std::f64::consts::PI;

/// Height of the insertion region: room for all particles at solid fraction 0.3.
fn fill_height(a: &Args) -> f64 {
    a.particles as f64 * (std::f64::consts::PI / 6.0) / (0.3 * std::f64::consts::PI * a.radius * a.radius)
}

struct Hopper {
    args: Args,
    fill: InsertionBoundary,
    drain: DeletionBoundary,
    last_removal: f64,
    bulk_density: Option<f64>,
    /// The silo at the opening (mass, count, kinetic energy per particle, top).
    opening: Option<OpeningSnapshot>,
    /// The state was read back from a restart file.
    restored: bool,
}

impl Hooks for Hopper {
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        sim.seed_rng(self.args.seed);
        // The time-step analysis at the start includes the fill's smallest radius, which
        // may arrive only as the packing settles.
        self.fill.announce(sim)?;
        self.fill.insert(sim)?;
        Ok(())
    }

    fn save_state(&self, _sim: &Simulation, state: &mut HookState) {
        let mut w = StateWriter::new();
        w.u64("fill_inserted", self.fill.inserted()).f64("last_removal", self.last_removal);
        match self.bulk_density {
            Some(b) => w.f64("bulk_density", b),
            None => w.words("bulk_density", &["none"]),
        };
        save_opening(&mut w, "opening", self.opening);
        save_deletion(&mut w, "drain", &self.drain);
        state.set("hopper", w.into_lines());
    }

    fn restore_state(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        let Some(r) = StateReader::open(sim.hook_state(), "hopper") else { return Ok(()) };
        self.fill = self.fill.clone().with_inserted(r.u64("fill_inserted")?);
        self.last_removal = r.f64("last_removal")?;
        self.bulk_density = if r.words("bulk_density")? == ["none"] { None } else { Some(r.f64("bulk_density")?) };
        self.opening = load_opening(&r, "opening")?;
        self.drain = load_deletion(&r, "drain", self.drain.clone())?;
        // The time-step analysis of the continued run includes the fill, as the first one did.
        self.fill.announce(sim)?;
        self.restored = true;
        Ok(())
    }

    fn actions_on_restart(&mut self, sim: &mut Simulation) {
        if self.restored {
            return;
        }
        // A restart without the driver's state (an older mercury's): the fill is complete
        // when the restart was written after it (the common case); particles already
        // removed are counted from the restart's particle count.
        let n = sim.particles().len() as u64;
        self.fill = self.fill.clone().with_inserted(self.args.particles.max(n));
        // Opened before the restart: the bulk density and mass are not known again.
        if sim.time() >= self.args.open_time {
            self.bulk_density = Some(f64::NAN);
            // Idle time (the jam test) counts from the restart, not from t = 0.
            self.last_removal = sim.time();
        }
    }

    fn actions_before_time_step(&mut self, sim: &mut Simulation) {
        let t = sim.time();
        if !self.fill.is_done() && t < self.args.open_time {
            // Only an invalid species can fail, and species 0 exists.
            let _ = self.fill.insert(sim);
        }
        if t >= self.args.open_time && self.drain.apply(sim) > 0 {
            self.last_removal = t;
        }
    }

    /// The packing at the opening, measured at the start of the step that opens the outlet,
    /// where positions and velocities are both those of time t (in `actions_before_time_step`
    /// the positions have drifted a step while the velocities are half a step behind).
    fn custom_output(&mut self, sim: &Simulation) {
        let t = sim.time();
        if t >= self.args.open_time && self.bulk_density.is_none() {
            // The settled packing's core: r < R - 1, 2 < z < top - 2 (by particle centres).
            self.bulk_density = core_bulk_density(sim, 2.0, 2.0, self.args.radius - 1.0).or(Some(f64::NAN));
            self.opening = Some(OpeningSnapshot::take(sim));
            self.last_removal = t;
        }
    }

    fn continue_solve(&mut self, sim: &Simulation) -> bool {
        let t = sim.time();
        let left = self.drain.removed_count() as f64 >= self.args.drain_fraction * self.args.particles as f64;
        let jammed = t > self.args.open_time + 20.0 && t - self.last_removal > 20.0;
        !(left || jammed)
    }
}

/// Radial margin by which the gate overlaps the plate beyond the outlet's rim.
const GATE_MARGIN: f64 = 1.0;

/// The gate that closes the outlet until the opening: a disc of radius D/2 + 1 and thickness
/// 0.2 under the plate (its top face at the plate's bottom face, z = -0.2), as a slide gate
/// closes a silo. It touches only particles inside the orifice: a lid in the plane of the
/// plate's top face would touch every particle resting on the plate as well (two walls, one
/// surface), and a plug flush with it would meet the plate along the rim, where a particle
/// straddling the rim touches the face of one and the edge of the other.
fn outlet_gate(a: &Args) -> Result<Wall, BoxError> {
    let gate = Profile::from_half_planes([
        mercury::geometry::HalfPlane::through_point(DVec2::NEG_X, DVec2::new(0.5 * a.outlet + GATE_MARGIN, 0.0))?,
        mercury::geometry::HalfPlane::through_point(DVec2::NEG_Y, DVec2::new(0.0, -0.2))?,
        mercury::geometry::HalfPlane::through_point(DVec2::Y, DVec2::new(0.0, -0.4))?,
    ])?;
    Ok(Wall::new(AxisymmetricIntersectionOfWalls::new(DVec3::ZERO, DVec3::Z, gate)?)?)
}

fn build(a: &Args) -> Result<(Simulation, OutputSettings), BoxError> {
    let mut sim = Simulation::new("hopper");
    let top = 1.0 + fill_height(a);
    sim.set_domain(DVec3::new(-a.radius, -a.radius, -3.0), DVec3::new(a.radius, a.radius, top))?;
    sim.set_gravity(DVec3::new(0.0, 0.0, -1.0))?;
    let m = particle_mass(DENSITY, 0.5, Dimension::Three);
    let law = LinearViscoelastic::for_equal_particles(a.collision_time, 0.88, m)?;
    // Sliding and rolling springs: 2/7 of the normal stiffness.
    let k_t = 2.0 / 7.0 * law.stiffness;
    let mut species = Species::new(DENSITY, NormalModel::LinearViscoelastic(law))?.with_sliding_friction(Friction {
        stiffness: k_t,
        dissipation: 0.0,
        coefficient: a.friction,
    })?;
    if a.rolling_friction > 0.0 {
        species = species.with_rolling_friction(Friction {
            stiffness: k_t,
            dissipation: 0.0,
            coefficient: a.rolling_friction,
        })?;
    }
    sim.add_species(species);
    if 0.5 * a.outlet >= a.radius {
        return Err(format!("--outlet {} must be smaller than the silo's diameter {}", a.outlet, 2.0 * a.radius).into());
    }
    sim.add_wall(Wall::new(AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::ZERO, DVec3::Z, a.radius)?)?)?;
    // The plate: r >= D/2 and -0.2 <= z <= 0 (a thin-walled orifice, as Beverloo's: a thick
    // plate is a short pipe and slows the discharge).
    let plate = Profile::from_half_planes([
        mercury::geometry::HalfPlane::through_point(DVec2::X, DVec2::new(0.5 * a.outlet, 0.0))?,
        mercury::geometry::HalfPlane::through_point(DVec2::NEG_Y, DVec2::ZERO)?,
        mercury::geometry::HalfPlane::through_point(DVec2::Y, DVec2::new(0.0, -0.2))?,
    ])?;
    sim.add_wall(Wall::new(AxisymmetricIntersectionOfWalls::new(DVec3::ZERO, DVec3::Z, plate)?)?)?;
    sim.add_wall(outlet_gate(a)?.with_active_window(None, Some(a.open_time))?)?;
    sim.set_time_step(a.collision_time / 20.0)?;
    sim.set_time_max(a.open_time + 400.0)?;
    // For the memory guard, before the fill creates them.
    sim.plan_particles(a.particles);
    let steps_per_unit = (1.0 / sim.time_step()).round() as u64;
    let mut settings = OutputSettings::every(5 * steps_per_unit);
    settings.fstat = FileSpec::none();
    Ok((sim, settings))
}

fn main() -> ExitCode {
    let args = Args::parse();
    let region = InsertionRegion::Hopper {
        centre: DVec3::new(0.0, 0.0, 0.0),
        bottom_radius: args.radius,
        top_radius: args.radius,
        height: fill_height(&args),
    };
    let boundaries = RadiusDistribution::uniform(0.45, 0.55).and_then(|radii| {
        Ok((
            InsertionBoundary::new(region, radii, 0)?.up_to(args.particles).with_max_failed(2000)?,
            DeletionBoundary::plane(DVec3::NEG_Z, 2.0)?,
        ))
    });
    let (fill, drain) = match boundaries {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut hooks = Hopper {
        args: args.clone(),
        fill,
        drain,
        last_removal: 0.0,
        bulk_density: None,
        opening: None,
        restored: false,
    };
    let options = driver::scene_options::<Args>();
    let code =
        driver::run_scene("hopper", &args.common, &options, &[OutputFile::Discharge], || build(&args), &mut hooks);
    if code != ExitCode::SUCCESS {
        return code;
    }
    if !args.common.writes(OutputFile::Discharge) {
        return ExitCode::SUCCESS;
    }
    let path = driver::output_dir("hopper", &args.common).join("hopper.discharge");
    let opening = hooks.opening.unwrap_or(OpeningSnapshot::UNKNOWN);
    let meta = [
        ("outlet", args.outlet),
        ("radius", args.radius),
        ("bulk_density", hooks.bulk_density.unwrap_or(f64::NAN)),
        ("mass", opening.mass),
        ("count", opening.count),
        ("kinetic_energy", opening.kinetic_energy),
        ("top", opening.top),
    ];
    if let Err(e) = write_discharge(&path, &meta, hooks.drain.history()) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    if !args.common.quiet {
        let h = hooks.drain.history();
        let removed = match (hooks.drain.removed_count(), h.last()) {
            (0, _) | (_, None) => "none removed".to_string(),
            (n, Some(last)) => {
                format!("{n} removed (mass {}) by t = {}", Num(hooks.drain.removed_mass()), Num(last.time))
            }
        };
        let density = match hooks.bulk_density {
            Some(x) if x.is_finite() => format!("bulk density {}", Num(x)),
            Some(_) if hooks.opening.is_none() => "bulk density not measured (opened before the restart)".into(),
            Some(_) => "bulk density not measured (no particles in the silo's core at the opening)".into(),
            None => format!("bulk density not measured (the outlet opens at t = {})", Num(args.open_time)),
        };
        eprintln!("hopper: {} inserted, {removed}; {density}; wrote {}", hooks.fill.inserted(), path.display());
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the resting particles go: `(r, azimuth, floor height)`: on the plate far from the
    /// outlet and just outside its rim, on the gate at the axis and next to the rim.
    const SPOTS: [(f64, f64, f64); 4] = [(4.0, 0.0, 0.0), (3.01, 1.5, 0.0), (0.0, 0.0, -0.2), (2.0, 3.0, -0.2)];

    /// Places one particle of radius 0.5 (mass 1) touching the floor at each of [`SPOTS`] in
    /// `sim` (emptied first), lets them come to rest for 15 time units (the contacts' damping
    /// time is 0.8), and checks each: exactly one wall contact, with the floor (`floors[k]`),
    /// whose normal force equals the particle's weight m g (its whole weight share) and whose
    /// overlap equals m g / k, the static deflection of the linear spring. Two walls in the
    /// floor's plane would give two contacts of m g / 2 each and half the overlap; no
    /// coincident walls may have been merged either.
    fn one_floor_contact_carries_the_weight(mut sim: Simulation, floors: [u32; 4]) {
        while !sim.particles().is_empty() {
            sim.remove_particle(0);
        }
        for &(r, phi, z) in &SPOTS {
            let p = Particle::new(DVec3::new(r * f64::cos(phi), r * f64::sin(phi), z + 0.5), 0.5);
            sim.add_particle(p).unwrap();
        }
        sim.set_time_max(15.0).unwrap();
        sim.solve(&mut mercury::NoHooks, &mut mercury::NoOutput).unwrap();
        assert!(sim.take_late_notes().is_empty(), "no coincident walls expected");
        let NormalModel::LinearViscoelastic(law) = sim.species().pair(0, 0).normal else { panic!("linear law") };
        let (m, g) = (particle_mass(DENSITY, 0.5, Dimension::Three), 1.0);
        assert!((m - 1.0).abs() < 1e-12);
        let walls = sim.wall_contacts();
        let details = sim.contact_details();
        for (k, &(r, _, z)) in SPOTS.iter().enumerate() {
            let mine: Vec<_> = walls.iter().filter(|c| c.particle as usize == k).collect();
            assert_eq!(mine.len(), 1, "particle at r = {r}: wall contacts {mine:?}");
            assert_eq!(mine[0].wall, floors[k], "particle at r = {r}");
            let f = mine[0].normal_force;
            assert!((f / (m * g) - 1.0).abs() < 1e-6, "particle at r = {r}: floor force {f}, weight {}", m * g);
            let d = details.iter().find(|d| d.i as usize == k).unwrap();
            let delta = m * g / law.stiffness;
            assert!(
                (d.overlap / delta - 1.0).abs() < 1e-6,
                "particle at r = {r}: overlap {} vs m g / k {delta}",
                d.overlap
            );
            let height = sim.particles().position()[k].z - z;
            assert!((height - (0.5 - delta)).abs() < 1e-9, "particle at r = {r}: centre {height} above the floor");
        }
    }

    /// The driver's silo: plate (wall 1) and gate (wall 2) before the opening.
    #[test]
    fn the_driver_floor_carries_a_resting_particle_once() {
        let (sim, _) = build(&Args::parse_from(["hopper"])).unwrap();
        one_floor_contact_carries_the_weight(sim, [1, 1, 2, 2]);
    }

    /// `examples/hopper.toml`, the same scene as a scene file (its fill removed).
    #[test]
    fn the_example_scene_floor_carries_a_resting_particle_once() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/hopper.toml");
        let scene = mercury::io::read_scene(&path).unwrap().build().unwrap();
        one_floor_contact_carries_the_weight(scene.sim, [1, 1, 2, 2]);
    }
}
