//! The overlap blow-up criterion: a contact overlapping more than a fraction of the smaller
//! radius stops the run with `SolveError::BlowUp` naming the time, the pair and the likely
//! cause; a sane dense run never triggers it.

use std::f64::consts::PI;

use glam::DVec3;
use mercury_contact::Species;
use mercury_core::geometry::Wall;
use mercury_core::{CoreError, Hooks, NoHooks, NoOutput, OVERLAP_LIMIT, Particle, Partner, Simulation, SolveError};

const R: f64 = 0.5;
const K: f64 = 1e4;

/// Density giving a unit-mass sphere of radius `R`.
fn unit_density() -> f64 {
    1.0 / (4.0 / 3.0 * PI * R * R * R)
}

/// Two unit-mass spheres meeting head on at relative speed `v` on an undamped linear spring
/// `K`, at `dt = t_c/50` (accepted by the stability check), first touching at `t = 0.01`.
/// Closed form: the overlap is `delta_max sin(omega (t - 0.01))` with `omega = sqrt(K/m*)`,
/// `m* = 1/2` and `delta_max = v / omega`.
fn head_on(v: f64) -> (Simulation, f64, f64) {
    let mut sim = Simulation::new("soft");
    sim.set_domain(DVec3::splat(-50.0), DVec3::splat(50.0)).unwrap();
    sim.add_species(Species::linear(unit_density(), K, 0.0).unwrap());
    let omega = (K / 0.5).sqrt();
    let tc = PI / omega;
    let gap = v * 0.01;
    let x = R + 0.5 * gap;
    sim.add_particle(Particle::new(DVec3::new(-x, 0.0, 0.0), R).with_velocity(DVec3::new(0.5 * v, 0.0, 0.0))).unwrap();
    sim.add_particle(Particle::new(DVec3::new(x, 0.0, 0.0), R).with_velocity(DVec3::new(-0.5 * v, 0.0, 0.0))).unwrap();
    sim.set_time_step(tc / 50.0).unwrap();
    sim.set_time_max(0.01 + 2.0 * tc).unwrap();
    (sim, omega, 0.01)
}

/// Records the largest overlap fraction seen at any output.
#[derive(Default)]
struct Largest(f64, Option<Partner>);
impl Hooks for Largest {
    fn custom_output(&mut self, sim: &Simulation) {
        if let Some((f, _, p)) = sim.largest_overlap()
            && f > self.0
        {
            *self = Largest(f, Some(p));
        }
    }
}

#[test]
fn largest_overlap_follows_the_closed_form_of_a_linear_collision() {
    // delta_max = 0.8 R: below a limit of 0.85 the run completes, and the largest overlap
    // seen equals the closed form (sampling at omega dt = pi/50 misses the peak by at most
    // 1 - cos(pi/100) = 5e-4 of it; velocity Verlet's amplitude error is ~(omega dt)^2/24).
    let omega = (K / 0.5).sqrt();
    let v = 0.8 * R * omega;
    let (mut sim, _, _) = head_on(v);
    sim.set_overlap_limit(0.85).unwrap();
    let mut l = Largest::default();
    sim.solve(&mut l, &mut NoOutput).unwrap();
    println!("largest overlap {:.6} R, closed form 0.8", l.0);
    assert!((l.0 / 0.8 - 1.0).abs() < 2e-3, "{}", l.0);
    assert_eq!(l.1, Some(Partner::Particle(1)));
}

#[test]
fn a_law_too_soft_for_the_impact_speed_stops_on_the_overlap_criterion() {
    // A faster collision, delta_max = 1.2 R, default limit 1 R: the overlap crosses R at
    // t = 0.01 + asin(1/1.2)/omega; the check runs every OVERLAP_CHECK_INTERVAL steps.
    let omega = (K / 0.5).sqrt();
    let v = 1.2 * R * omega;
    let (mut sim, _, touch) = head_on(v);
    assert_eq!(sim.overlap_limit(), OVERLAP_LIMIT);
    let dt = sim.time_step();
    let err = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err();
    println!("{err}");
    let SolveError::BlowUp { time, step, particles, cause } = &err else { panic!("unexpected error {err}") };
    let cross = touch + (1.0f64 / 1.2).asin() / omega;
    let window = mercury_core::OVERLAP_CHECK_INTERVAL as f64 * dt;
    assert!(*time >= cross && *time <= cross + window + dt, "t = {time}, crossing {cross}");
    assert_eq!(*step, (time / dt).round() as u64);
    assert_eq!(particles, &vec![0, 1]);
    assert!(cause.contains("id 0 and id 1") && cause.contains("overlap limit 1 "), "{cause}");
    assert!(cause.contains("too soft for the impact speed"), "{cause}");
    // The fraction named lies between the limit and the closed-form maximum.
    let f: f64 = cause.split("overlap by ").nth(1).and_then(|s| s.split(' ').next()).unwrap().parse().unwrap();
    assert!(f > 1.0 && f <= 1.2 * 1.002, "{f}");
}

#[test]
fn overlap_limit_is_validated() {
    let mut sim = Simulation::new("v");
    for bad in [0.0, -0.5, f64::NAN, f64::NEG_INFINITY] {
        let e = sim.set_overlap_limit(bad).unwrap_err();
        assert!(matches!(e, CoreError::OutOfRange { .. }), "{e}");
        assert!(e.to_string().contains("overlap limit"), "{e}");
    }
    sim.set_overlap_limit(0.2).unwrap();
    assert_eq!(sim.overlap_limit(), 0.2);
    // Infinity switches the check off: the too-soft collision completes.
    let omega = (K / 0.5).sqrt();
    let (mut sim, _, _) = head_on(1.2 * R * omega);
    sim.set_overlap_limit(f64::INFINITY).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
}

#[test]
fn a_time_step_too_large_for_two_contacts_stops_on_the_overlap_criterion() {
    // A sphere squeezed between floor and ceiling, each overlapping it by 0.2 R: two undamped
    // springs in parallel, unstable above dt/t_c = 2/(pi sqrt 2) = 0.45016 of one contact's
    // t_c (an isolated contact's limit is 0.8 x 0.6366). At dt = 0.4502 t_c the run is
    // accepted with the dense-packing warning, and the oscillation grows slowly. The
    // velocity of this mode grows faster than its amplitude (the overlap wanders between
    // 0.2 and 0.45 R before a step moves the sphere by R, which the travel criterion
    // catches first), so the overlap limit is set to 0.25 R here, above the 0.2 R at rest:
    // the run stops on the overlap criterion, naming the cause.
    let mut sim = Simulation::new("sandwich");
    sim.set_domain(DVec3::splat(-2.0), DVec3::splat(2.0)).unwrap();
    sim.add_species(Species::linear(unit_density(), K, 0.0).unwrap());
    let d = 0.2 * R;
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    sim.add_wall(Wall::infinite(DVec3::Z, 2.0 * (R - d)).unwrap()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, R - d), R).with_velocity(DVec3::new(0.0, 0.0, 0.01))).unwrap();
    let tc = PI / K.sqrt();
    sim.set_time_step(0.4502 * tc).unwrap();
    sim.set_time_max(1e4 * tc).unwrap();
    sim.set_overlap_limit(0.25).unwrap();
    let err = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err();
    println!("{err}");
    assert!(sim.run_notes().iter().any(|n| n.contains("dense packings")), "{:?}", sim.run_notes());
    let SolveError::BlowUp { time, particles, cause, .. } = &err else { panic!("unexpected error {err}") };
    assert!(*time > 0.0 && particles == &vec![0], "{err}");
    assert!(cause.contains("particle id 0 (index 0) overlaps wall") && cause.contains("limit 0.25"), "{cause}");
    assert!(cause.contains("time step too large for particles in several contacts"), "{cause}");
}

/// A simple cubic stack of 4 x 4 columns of 8 spheres on the floor between side walls,
/// settling under gravity on a damped linear spring (e = 0.1) at dt = t_c/50: the bottom
/// contact carries the weight of its column, `delta = 8 m g / k` (1 % of the radius).
#[test]
fn a_dense_settling_run_never_triggers_the_overlap_criterion() {
    let (g, n_high) = (10.0, 8usize);
    let k = n_high as f64 * g / (0.01 * R);
    let mut sim = Simulation::new("stack");
    sim.set_domain(DVec3::new(0.0, 0.0, 0.0), DVec3::new(4.0, 4.0, 10.0)).unwrap();
    let law = mercury_contact::LinearViscoelastic::for_reduced_mass(PI * (0.5 / k).sqrt(), 0.1, 0.5).unwrap();
    sim.add_species(Species::linear(unit_density(), law.stiffness, law.dissipation).unwrap());
    sim.set_gravity(DVec3::new(0.0, 0.0, -g)).unwrap();
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    for (n, p) in [(DVec3::NEG_X, 0.0), (DVec3::X, 4.0), (DVec3::NEG_Y, 0.0), (DVec3::Y, 4.0)] {
        sim.add_wall(Wall::infinite(n, p * n.dot(DVec3::ONE)).unwrap()).unwrap();
    }
    for x in 0..4 {
        for y in 0..4 {
            for z in 0..n_high {
                let c = DVec3::new(0.5 + x as f64, 0.5 + y as f64, 0.5 + 1.001 * z as f64);
                sim.add_particle(Particle::new(c, R)).unwrap();
            }
        }
    }
    sim.set_time_step_auto();
    sim.set_time_max(3.0).unwrap();
    let mut l = Largest::default();
    sim.solve(&mut l, &mut NoOutput).unwrap();
    let (f, _, _) = sim.largest_overlap().unwrap();
    let closed = n_high as f64 * g / law.stiffness / R;
    println!("largest overlap during the run {:.4} R, at rest {f:.5} R (closed form {closed:.5})", l.0);
    assert!(l.0 < 0.1 * OVERLAP_LIMIT, "{}", l.0);
    assert!((f / closed - 1.0).abs() < 0.01, "{f}");
}
