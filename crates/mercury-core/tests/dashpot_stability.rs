//! The time-step check covers the friction dashpots: a sphere spinning on a floor with a
//! viscous rolling resistance (no rolling spring) decays at 0.97 times the derived dashpot
//! limit `beta dt = dashpot_limit(integrator)` (`beta = 10 gamma_r / m` for a sphere on a
//! wall) and grows at 1.03 times it, for every integrator; the engine refuses a time step
//! above 0.8 of that limit and names the rolling dashpot.

use glam::DVec3;
use mercury_contact::{Friction, Species};
use mercury_core::{
    CoreError, Integrator, NoHooks, NoOutput, Particle, STABILITY_SAFETY, Simulation, SolveError, dashpot_limit,
};

const DT: f64 = 1e-3;
const R: f64 = 0.5;
/// Density of a sphere of radius 0.5 and mass 1.
const RHO: f64 = 6.0 / std::f64::consts::PI;
/// Normal stiffness: omega_n dt = 0.1, far inside the normal limit.
const K: f64 = 1e4;

/// Initial spin: small, so that a growing spin stays far below the Coulomb cap of the rolling
/// torque (`mu_r f_n 2R* = 1e6`) for the 400 steps (a capped torque makes a bounded cycle).
const W0: f64 = 1e-6;

/// A unit-mass sphere resting on the floor z = 0 under g = 1, spinning at `W0` about x, with
/// a rolling dashpot `gamma_r` (and no spring, no sliding friction).
fn spinning(integrator: Integrator, gamma_r: f64, steps: u32) -> Simulation {
    with_rolling(integrator, 0.0, gamma_r, steps)
}

/// [`spinning`] with a rolling spring `k_r` as well.
fn with_rolling(integrator: Integrator, k_r: f64, gamma_r: f64, steps: u32) -> Simulation {
    let mut sim = Simulation::new("dashpot");
    sim.set_domain(DVec3::splat(-2.0), DVec3::splat(2.0)).unwrap();
    sim.set_gravity(DVec3::new(0.0, 0.0, -1.0)).unwrap();
    sim.add_species(
        Species::linear(RHO, K, 0.0)
            .unwrap()
            .with_rolling_friction(Friction { stiffness: k_r, dissipation: gamma_r, coefficient: 1e6 })
            .unwrap(),
    );
    sim.add_wall(mercury_core::geometry::Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    let mut p = Particle::new(DVec3::new(0.0, 0.0, R - 1.0 / K), R);
    p.angular_velocity = DVec3::X * W0;
    sim.add_particle(p).unwrap();
    sim.set_integrator(integrator);
    sim.set_time_step(DT).unwrap();
    sim.set_time_max((f64::from(steps) - 0.5) * DT).unwrap();
    sim
}

/// `gamma_r` for `beta dt = x`.
fn gamma_for(x: f64) -> f64 {
    x / DT / 10.0
}

#[test]
fn the_rolling_dashpot_is_stable_below_the_derived_limit_and_not_above() {
    for integrator in Integrator::ALL {
        let d = dashpot_limit(integrator);
        let spin = |x: f64| {
            let mut sim = spinning(integrator, gamma_for(x * d), 400);
            sim.set_stability_check(false);
            sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
            sim.particles().angular_velocity()[0].length() / W0
        };
        // Per step the spin is multiplied by 0.96 (0.94, 0.92) at 0.97 x the limit and by 1.04
        // (1.06, 1.09) at 1.03 x.
        let (below, above) = (spin(0.97), spin(1.03));
        assert!(below < 1e-3, "{integrator:?}: |w| / w0 = {below} after 400 steps at 0.97 x the limit {d}");
        assert!(above > 1e3, "{integrator:?}: |w| / w0 = {above} after 400 steps at 1.03 x the limit {d}");
    }
}

#[test]
fn the_engine_refuses_a_time_step_the_rolling_dashpot_cannot_take() {
    for integrator in Integrator::ALL {
        let d = dashpot_limit(integrator);
        // Accepted at 0.79 of the limit (below the safety factor 0.8) ...
        let mut sim = spinning(integrator, gamma_for(0.79 * d), 20);
        sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        let a = sim.time_step_analysis();
        let p = a.stiffest().unwrap();
        assert!(p.binding.starts_with("rolling dashpot"), "{integrator:?}: {}", p.binding);
        let beta = 10.0 * gamma_for(0.79 * d);
        assert!((p.limit / (STABILITY_SAFETY * d / beta) - 1.0).abs() < 1e-12, "{integrator:?}: {}", p.limit);
        // ... refused at 0.81, naming the rolling dashpot.
        let mut sim = spinning(integrator, gamma_for(0.81 * d), 20);
        let err = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err();
        let SolveError::Settings(CoreError::TimeStepTooLarge { detail, pair, .. }) = &err else { panic!("{err}") };
        assert_eq!(pair, "species 0 - wall (species 0)");
        assert!(detail.contains("rolling dashpot"), "{err}");
    }
}

#[test]
fn a_rolling_spring_stiffer_than_the_normal_one_sets_the_limit() {
    // k_r = 2/7 k: omega_r^2 = 10 k_r / m = 2.86 k/m against the normal k/m, undamped.
    let sim = with_rolling(Integrator::VelocityVerlet, 2.0 / 7.0 * K, 0.0, 1);
    let a = sim.time_step_analysis();
    let p = a.stiffest().unwrap();
    assert!(p.binding.starts_with("rolling spring"), "{}", p.binding);
    let tc = std::f64::consts::PI / (10.0 * 2.0 / 7.0 * K).sqrt();
    let expect = STABILITY_SAFETY * Integrator::VelocityVerlet.critical_ratio(1.0) * tc;
    assert!((p.limit / expect - 1.0).abs() < 1e-12, "{} vs {expect}", p.limit);
}
