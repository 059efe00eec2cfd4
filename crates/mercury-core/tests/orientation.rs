//! Orientation tracking off (`Simulation::set_orientation_tracking(false)`): the same
//! translational and angular motion to the bit, the orientations left as they were, and no
//! run with an output sink that writes orientations.

use glam::{DQuat, DVec3};
use mercury_contact::{Friction, Species};
use mercury_core::{BoxError, NoHooks, NoOutput, Output, OutputEvent, Particle, Simulation, SolveError};
use rand::{RngExt, SeedableRng};

/// A periodic gas of 400 frictional spheres (so rotation is integrated), half of them
/// spinning from the start.
fn scene() -> Simulation {
    let mut sim = Simulation::new("orientation");
    let side = 10.0;
    sim.set_domain(DVec3::ZERO, DVec3::splat(side)).unwrap();
    sim.set_periodic([true, true, true]).unwrap();
    sim.set_time_step(2e-4).unwrap();
    sim.set_time_max(0.04).unwrap();
    sim.set_overlap_limit(f64::INFINITY).unwrap();
    let species = Species::linear(1.0, 1e4, 2.0)
        .unwrap()
        .with_sliding_friction(Friction { stiffness: 3e3, dissipation: 1.0, coefficient: 0.4 })
        .unwrap();
    sim.add_species(species);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    for k in 0..400 {
        let x = DVec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * side;
        let v = DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
        let w = if k % 2 == 0 { DVec3::new(0.0, 3.0, -1.0) } else { DVec3::ZERO };
        let p = Particle::new(x, 0.4 + 0.2 * rng.random::<f64>()).with_velocity(v).with_angular_velocity(w);
        sim.add_particle(p).unwrap();
    }
    sim
}

#[test]
fn motion_is_unchanged_and_orientations_stay() {
    let mut on = scene();
    on.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let mut off = scene();
    off.set_orientation_tracking(false);
    off.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let (a, b) = (on.particles(), off.particles());
    assert!(!on.pair_contacts().is_empty(), "the scene has contacts");
    assert_eq!(a.position(), b.position());
    assert_eq!(a.velocity(), b.velocity());
    assert_eq!(a.angular_velocity(), b.angular_velocity());
    assert_eq!(on.pair_contacts(), off.pair_contacts());
    assert!(a.orientation().iter().any(|q| *q != DQuat::IDENTITY), "tracked orientations turn");
    assert!(b.orientation().iter().all(|q| *q == DQuat::IDENTITY), "untracked orientations stay");
}

/// A sink with the trait's defaults (it may write orientations).
struct Writes;
impl Output for Writes {
    fn write(&mut self, _: &Simulation, _: OutputEvent) -> Result<(), BoxError> {
        Ok(())
    }
}

#[test]
fn a_sink_that_writes_orientations_is_refused() {
    let mut sim = scene();
    sim.set_orientation_tracking(false);
    let err = sim.solve(&mut NoHooks, &mut Writes).unwrap_err();
    assert!(matches!(err, SolveError::Settings(_)), "{err}");
    assert!(err.to_string().contains("orientation tracking is off"), "{err}");
    assert_eq!(sim.steps(), 0);
}
