//! The time-step analysis sees the particles an insertion boundary adds during the run:
//! declared before the run (`InsertionBoundary::announce`) they are analysed at the start;
//! undeclared, their first appearance triggers a re-check that refuses or warns the same
//! way.

use std::f64::consts::PI;

use glam::DVec3;
use mercury_contact::Species;
use mercury_core::{
    CoreError, Hooks, InsertionBoundary, InsertionRegion, Integrator, NoOutput, Particle, RadiusDistribution,
    STABILITY_SAFETY, Simulation, SolveError,
};

const K: f64 = 1e3;
const RHO: f64 = 1000.0;
const R_BIG: f64 = 0.5;
const R_SMALL: f64 = 0.05;

/// Undamped linear contact time of two equal spheres of radius `r`: `pi sqrt(m*/k)`,
/// `m* = m/2`.
fn tc(r: f64) -> f64 {
    let m = RHO * 4.0 / 3.0 * PI * r.powi(3);
    PI * (0.5 * m / K).sqrt()
}

/// Two large spheres (species 0) at rest, far apart, and an insertion boundary adding two
/// small spheres (species 1, radius 0.05: t_c 31.6 times shorter) at `t >= 10 dt`.
fn scene(dt: f64) -> (Simulation, InsertionBoundary) {
    let mut sim = Simulation::new("insert");
    sim.set_domain(DVec3::splat(-5.0), DVec3::splat(5.0)).unwrap();
    sim.add_species(Species::linear(RHO, K, 0.0).unwrap());
    sim.add_species(Species::linear(RHO, K, 0.0).unwrap());
    sim.add_particle(Particle::new(DVec3::new(-3.0, 0.0, 0.0), R_BIG)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(3.0, 0.0, 0.0), R_BIG)).unwrap();
    sim.set_time_step(dt).unwrap();
    sim.set_time_max(100.0 * dt).unwrap();
    let region = InsertionRegion::Box { min: DVec3::new(-1.0, -1.0, -1.0), max: DVec3::new(1.0, 1.0, 1.0) };
    let b = InsertionBoundary::new(region, RadiusDistribution::monodisperse(R_SMALL).unwrap(), 1).unwrap().up_to(2);
    (sim, b)
}

struct Insert(InsertionBoundary);
impl Hooks for Insert {
    fn actions_before_time_step(&mut self, sim: &mut Simulation) {
        if sim.time() >= 10.0 * sim.time_step() {
            self.0.insert(sim).unwrap();
        }
    }
}

/// The refusal's limit: safety x critical ratio (e = 1) x t_c of the small pair.
fn small_limit() -> f64 {
    STABILITY_SAFETY * Integrator::VelocityVerlet.critical_ratio(1.0) * tc(R_SMALL)
}

#[test]
fn announced_insertions_are_refused_before_the_run() {
    // dt = 0.1 t_c of the large pair = 3.16 t_c of the small one.
    let dt = 0.1 * tc(R_BIG);
    let (mut sim, b) = scene(dt);
    b.announce(&mut sim).unwrap();
    assert_eq!(sim.expected_particles(), &[(1, R_SMALL)]);
    let err = sim.solve(&mut Insert(b), &mut NoOutput).unwrap_err();
    println!("{err}");
    let SolveError::Settings(CoreError::TimeStepTooLarge { limit, pair, .. }) = &err else { panic!("{err}") };
    assert_eq!(sim.steps(), 0);
    assert_eq!(pair, "species 1 - species 1");
    assert!((limit / small_limit() - 1.0).abs() < 1e-12, "{limit} vs {}", small_limit());
}

#[test]
fn undeclared_insertions_are_refused_when_they_appear() {
    let dt = 0.1 * tc(R_BIG);
    let (mut sim, b) = scene(dt);
    let err = sim.solve(&mut Insert(b), &mut NoOutput).unwrap_err();
    println!("{err}");
    let SolveError::Settings(CoreError::TimeStepTooLarge { limit, pair, detail, .. }) = &err else { panic!("{err}") };
    assert_eq!(pair, "species 1 - species 1");
    assert!((limit / small_limit() - 1.0).abs() < 1e-12, "{limit} vs {}", small_limit());
    assert!(detail.contains(&format!("particles inserted at t = {}", mercury_fmt::num(sim.time()))), "{detail}");
    // Stopped after the step that inserted them (the 11th, starting at t = 10 dt, or the
    // 12th when the summed time falls short of 10 dt by a rounding).
    assert!((11..=12).contains(&sim.steps()), "{}", sim.steps());
    assert_eq!(sim.particles().len(), 4);
}

#[test]
fn undeclared_insertions_draw_the_accuracy_warning_when_they_appear() {
    // dt = 0.3 t_c of the small pair: stable (below 0.8 x 0.6365), but above the dense-packing
    // ratio 0.26; the large pair alone is at 0.3 / 31.6 t_c, no warning at the start. (The
    // accuracy warning needs dissipation: these contacts are elastic.)
    let dt = 0.3 * tc(R_SMALL);
    let (mut sim, b) = scene(dt);
    struct Notes(Insert, Vec<String>);
    impl Hooks for Notes {
        fn actions_before_time_step(&mut self, sim: &mut Simulation) {
            self.0.actions_before_time_step(sim);
        }
        fn actions_after_time_step(&mut self, sim: &mut Simulation) {
            self.1.extend(sim.take_late_notes());
        }
    }
    let mut h = Notes(Insert(b), Vec::new());
    sim.solve(&mut h, &mut NoOutput).unwrap();
    assert!(!sim.run_notes().is_empty());
    println!("{:?}", h.1);
    assert_eq!(h.1.len(), 1, "{:?}", h.1);
    assert!(h.1[0].contains("after inserting smaller particles") && h.1[0].contains("is 0.3 t_c of"), "{:?}", h.1);
    assert!(h.1[0].contains("species 1 - species 1"), "{:?}", h.1);
    assert!(sim.run_notes().iter().any(|n| n.contains("is 0.3 t_c of")), "{:?}", sim.run_notes());
    // Continuing with two more of the same size: warned at the start (they are present
    // now), nothing new during the run.
    let (_, b2) = scene(dt);
    sim.set_time_max(sim.time() + 20.0 * dt).unwrap();
    let mut h2 = Notes(Insert(b2.with_inserted(2).up_to(4)), Vec::new());
    sim.solve(&mut h2, &mut NoOutput).unwrap();
    assert_eq!(sim.particles().len(), 6);
    assert!(sim.run_notes().iter().any(|n| n.contains("is 0.3 t_c of")), "{:?}", sim.run_notes());
    assert!(h2.1.is_empty(), "{:?}", h2.1);
}

#[test]
fn expected_particles_are_validated() {
    let (mut sim, _) = scene(1e-3);
    assert!(matches!(sim.expect_particles(2, 0.1), Err(CoreError::NoSuchSpecies { index: 2, .. })));
    for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(sim.expect_particles(0, r), Err(CoreError::OutOfRange { .. })), "{r}");
    }
}
