//! The throughput figure counts the particles each step integrated (the sum of N over the
//! steps), not the final particle count: a run that loses particles as it goes reports what
//! it did.

use glam::DVec3;
use mercury_contact::Species;
use mercury_core::{Hooks, Integrator, NoHooks, NoOutput, Particle, Simulation};

/// Removes one particle before each of steps 3-11, down to 4 particles; adds one before
/// step 15.
struct Drain;
impl Hooks for Drain {
    fn actions_before_time_step(&mut self, sim: &mut Simulation) {
        if (3..12).contains(&sim.steps()) && sim.particles().len() > 4 {
            sim.remove_particle(0);
        }
        if sim.steps() == 15 {
            sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, 9.0), 0.1)).unwrap();
        }
    }
}

/// Particles integrated by step `k` of a [`Drain`] run of 10 particles.
fn stepped(k: u64) -> u64 {
    let n = 10u64.saturating_sub(k.saturating_sub(2)).max(4);
    n + u64::from(k >= 15)
}

fn scene(integrator: Integrator) -> Simulation {
    let mut sim = Simulation::new("drain");
    sim.set_domain(DVec3::splat(-10.0), DVec3::splat(10.0)).unwrap();
    sim.add_species(Species::linear(1.0, 1e3, 0.0).unwrap());
    for i in 0..10 {
        sim.add_particle(Particle::new(DVec3::new(2.0 * i as f64 - 9.0, 0.0, 0.0), 0.1)).unwrap();
    }
    sim.set_integrator(integrator);
    sim.set_time_step(1e-3).unwrap();
    sim.set_time_max(0.0195).unwrap();
    sim
}

#[test]
fn particle_steps_are_summed_step_by_step() {
    for integrator in [Integrator::VelocityVerlet, Integrator::ForestRuth] {
        let mut sim = scene(integrator);
        let s = sim.solve(&mut Drain, &mut NoOutput).unwrap();
        assert_eq!(s.steps, 20);
        let expect: u64 = (0..s.steps).map(stepped).sum();
        // 3 x 10, then 9, 8, 7, 6, 5, 4, 6 x 4 (steps 9-14), 5 x 5 (steps 15-19).
        assert_eq!(expect, 30 + 39 + 24 + 25);
        assert_eq!(s.particle_steps, expect, "{integrator:?}");
        assert_eq!(sim.particle_steps(), expect);
        // The final count (5) times the steps would be 100.
        assert_ne!(s.particle_steps, s.steps * sim.particles().len() as u64);
        let rate = s.particle_steps as f64 / s.wall_seconds;
        assert!(s.wall_seconds > 0.0 && (s.particle_steps_per_second / rate - 1.0).abs() < 1e-12);
        // A continued run counts its own steps only.
        sim.set_time_max(0.0295).unwrap();
        let more = sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        assert_eq!(more.steps, 10);
        assert_eq!(more.particle_steps, 10 * 5);
        assert_eq!(sim.particle_steps(), expect + 50);
    }
}
