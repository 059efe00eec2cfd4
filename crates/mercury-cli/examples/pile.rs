//! A pile of 320 spheres poured into a box: the scene behind the pictures in
//! `docs/images/` (ParaView screenshot and energy plot).
//!
//! ```sh
//! cargo run --release -p mercury-cli --example pile -- out/pile
//! cargo run --release --bin mercury -- plot out/pile/pile.ene --out docs/images/pile_energy.png
//! xvfb-run -a pvbatch docs/images/render_paraview.py out/pile/pile.pvd docs/images/pile_paraview.png 0.07
//! ```

use std::path::PathBuf;

use mercury::core::Outputs;
use mercury::prelude::*;

fn main() -> Result<(), BoxError> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out/pile".into()));
    let mut sim = Simulation::new("pile");
    let (lo, hi) = (DVec3::ZERO, DVec3::new(0.06, 0.04, 0.12));
    sim.set_domain(lo, hi)?;
    sim.set_gravity(DVec3::new(0.0, 0.0, -9.81))?;
    sim.set_time_step(2e-5)?;
    sim.set_time_max(0.4)?;
    sim.add_species(Species::linear(2000.0, 2e3, 0.3)?);
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, -lo.z)?)?;
    sim.add_wall(Wall::infinite(DVec3::NEG_X, -lo.x)?)?;
    sim.add_wall(Wall::infinite(DVec3::X, hi.x)?)?;
    sim.add_wall(Wall::infinite(DVec3::NEG_Y, -lo.y)?)?;
    sim.add_wall(Wall::infinite(DVec3::Y, hi.y)?)?;
    // A loose lattice with small deterministic offsets and radii between 2.2 and 3 mm.
    let mut k = 0u32;
    for iz in 0..8 {
        for iy in 0..5 {
            for ix in 0..8 {
                let jitter = |s: f64| 0.0008 * (f64::from(k) * s).sin();
                let c = DVec3::new(
                    0.0045 + 0.0073 * f64::from(ix) + jitter(1.7),
                    0.0045 + 0.0077 * f64::from(iy) + jitter(2.3),
                    0.02 + 0.0115 * f64::from(iz) + jitter(3.1),
                );
                let r = 0.0026 + 0.0004 * (f64::from(k) * 0.9).sin();
                sim.add_particle(Particle::new(c, r).with_velocity(DVec3::new(jitter(5.0), jitter(7.0), -0.2)))?;
                k += 1;
            }
        }
    }
    let mut settings = OutputSettings::every(500);
    settings.ene = FileSpec::every(50);
    let mut files = FileOutput::new(&dir, "pile", settings)?;
    let mut vtk = VtkOutput::new(&dir, "pile", FileSpec::every(500))?.with_format(VtkFormat::Binary);
    let summary = sim.solve(&mut NoHooks, &mut Outputs(vec![&mut files, &mut vtk]))?;
    eprintln!(
        "pile: {} particles, {} steps in {:.1} s; wrote {}",
        k,
        summary.steps,
        summary.wall_seconds,
        dir.display()
    );
    Ok(())
}
