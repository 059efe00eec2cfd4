//! Order of accuracy of the integrators on a harmonic oscillator with a closed form, the
//! time-step analysis, `dt auto`, the stability refusal and blow-up detection.

use glam::DVec3;
use mercury_check::nan_max;
use mercury_contact::{HertzViscoelastic, LinearViscoelastic, NormalModel, Species};
use mercury_core::geometry::Wall;
use mercury_core::{CoreError, Hooks, Integrator, NoOutput, Particle, Simulation, SolveError};

const R: f64 = 0.5;
const K: f64 = 1e4;
const G: f64 = 10.0;

/// Density giving a unit-mass sphere of radius `R`.
fn unit_density() -> f64 {
    1.0 / (4.0 / 3.0 * std::f64::consts::PI * R * R * R)
}

/// A unit-mass sphere resting on the floor `z = 0` under gravity, on an undamped linear spring
/// (`omega = sqrt(k/m) = 100`), started at rest `A` below the equilibrium height (overlap
/// `g/omega^2 + A`), `A` half the equilibrium overlap: it never leaves the floor, so
/// `z(t) = z_eq - A cos(omega t)` exactly.
fn oscillator(integrator: Integrator, dt: f64, tmax: f64) -> Simulation {
    let mut sim = Simulation::new("oscillator");
    sim.set_domain(DVec3::splat(-2.0), DVec3::splat(2.0)).unwrap();
    sim.add_species(Species::linear(unit_density(), K, 0.0).unwrap());
    sim.set_gravity(DVec3::new(0.0, 0.0, -G)).unwrap();
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    let delta = G / K;
    let a = 0.5 * delta;
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, R - delta - a), R)).unwrap();
    sim.set_time_step(dt).unwrap();
    sim.set_time_max(tmax).unwrap();
    sim.set_integrator(integrator);
    sim
}

/// Largest position error over a run against the closed form.
fn error(integrator: Integrator, dt: f64) -> f64 {
    struct MaxError(f64);
    impl Hooks for MaxError {
        fn custom_output(&mut self, sim: &Simulation) {
            let (omega, delta) = (K.sqrt(), G / K);
            let exact = R - delta - 0.5 * delta * (omega * sim.time()).cos();
            self.0 = nan_max(self.0, (sim.particles().position()[0].z - exact).abs());
        }
    }
    let mut sim = oscillator(integrator, dt, 0.1);
    let mut e = MaxError(0.0);
    sim.solve(&mut e, &mut NoOutput).unwrap();
    e.0
}

#[test]
fn integrators_reach_their_order_on_a_harmonic_oscillator() {
    // omega dt = 0.2, 0.1, 0.05 over 10 radians.
    for integrator in Integrator::ALL {
        let e: Vec<f64> = [2e-3, 1e-3, 5e-4].iter().map(|&dt| error(integrator, dt)).collect();
        let p1 = (e[0] / e[1]).log2();
        let p2 = (e[1] / e[2]).log2();
        let want = integrator.order() as f64;
        println!("{}: errors {e:?}, observed orders {p1:.3}, {p2:.3} (expected {want})", integrator.name());
        assert!((p2 - want).abs() < 0.15, "{}: observed order {p2} (expected {want})", integrator.name());
    }
}

#[test]
fn symplectic_euler_and_forest_ruth_bounce_an_elastic_ball_with_energy_bounded() {
    // A free ball bouncing on the floor: over 20 bounces the energy stays within the
    // integrators' bounded-error envelope (symplectic: no drift).
    for integrator in [Integrator::SymplecticEuler, Integrator::ForestRuth] {
        let mut sim = Simulation::new("bounce");
        sim.set_domain(DVec3::splat(-2.0), DVec3::splat(2.0)).unwrap();
        sim.add_species(Species::linear(unit_density(), K, 0.0).unwrap());
        sim.set_gravity(DVec3::new(0.0, 0.0, -G)).unwrap();
        sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
        sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, R + 0.05), R)).unwrap();
        let tc = std::f64::consts::PI / K.sqrt();
        sim.set_time_step(tc / 50.0).unwrap();
        sim.set_time_max(4.0).unwrap();
        sim.set_integrator(integrator);
        sim.solve(&mut mercury_core::NoHooks, &mut NoOutput).unwrap();
        let p = sim.particles();
        let z = p.position()[0].z;
        let v = p.velocity()[0].z;
        let overlap = (R - z).max(0.0);
        let e = 0.5 * v * v + G * z + 0.5 * K * overlap * overlap;
        let e0 = G * (R + 0.05);
        println!("{}: energy {e} vs {e0}", integrator.name());
        assert!((e / e0 - 1.0).abs() < 0.02, "{}: energy {e} vs {e0}", integrator.name());
    }
}

#[test]
fn linear_pair_contact_time_matches_the_closed_form() {
    let sim = oscillator(Integrator::VelocityVerlet, 1e-3, 1.0);
    let a = sim.time_step_analysis();
    let p = a.pairs.iter().find(|p| p.pair.contains("wall")).unwrap();
    let tc = std::f64::consts::PI / K.sqrt();
    assert!((p.contact_time / tc - 1.0).abs() < 1e-12, "{} vs {tc}", p.contact_time);
    let limit = mercury_core::STABILITY_SAFETY * Integrator::VelocityVerlet.critical_ratio(1.0) * tc;
    assert!((p.limit / limit - 1.0).abs() < 1e-12);
}

#[test]
fn hertz_contact_time_is_the_elastic_collision_time_at_the_impact_speed() {
    let mut sim = Simulation::new("hertz");
    sim.set_domain(DVec3::splat(-1.0), DVec3::splat(1.0)).unwrap();
    let h = HertzViscoelastic::new(1e7, 0.0).unwrap();
    sim.add_species(Species::new(2000.0, NormalModel::HertzianViscoelastic(h)).unwrap());
    let v = 0.7;
    sim.add_particle(Particle::new(DVec3::new(-0.1, 0.0, 0.0), 0.01).with_velocity(DVec3::new(v, 0.0, 0.0))).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.1, 0.0, 0.0), 0.01)).unwrap();
    let a = sim.time_step_analysis();
    assert_eq!(a.impact_speed, v);
    let m = 0.5 / sim.particles().inv_mass()[0];
    let rs: f64 = 0.005;
    // contact-verification.md 1.2: delta_max = (15 m v^2 / (16 E* sqrt(R*)))^(2/5),
    // t_c = 2.94328 delta_max / v.
    let dmax = (15.0 * m * v * v / (16.0 * 1e7 * rs.sqrt())).powf(0.4);
    let tc = 2.94328 * dmax / v;
    let p = &a.pairs[0];
    assert!((p.contact_time / tc - 1.0).abs() < 1e-4, "{} vs {tc}", p.contact_time);
    let k_t = 2.0 * 1e7 * (rs * dmax).sqrt();
    let stiff = std::f64::consts::PI * (m / k_t).sqrt();
    assert!((p.stiffness_time / stiff - 1.0).abs() < 1e-4, "{} vs {stiff}", p.stiffness_time);
}

#[test]
fn too_large_a_time_step_is_refused_with_value_limit_and_pair() {
    let tc = std::f64::consts::PI / K.sqrt();
    let mut sim = oscillator(Integrator::VelocityVerlet, 0.6 * tc, 1.0);
    let err = sim.solve(&mut mercury_core::NoHooks, &mut NoOutput).unwrap_err();
    let SolveError::Settings(CoreError::TimeStepTooLarge { dt, limit, pair, .. }) = &err else {
        panic!("unexpected error {err}")
    };
    assert_eq!(*dt, 0.6 * tc);
    assert!(*limit < *dt && pair.contains("species 0 - wall"));
    let msg = err.to_string();
    println!("{msg}");
    let (dt_s, limit_s) = (mercury_fmt::exact(*dt), mercury_fmt::num(*limit));
    assert!(msg.contains(&dt_s) && msg.contains(&limit_s) && msg.contains("species 0"), "{msg}");
}

#[test]
fn dt_auto_picks_a_fiftieth_of_the_contact_time_and_says_so() {
    let mut sim = oscillator(Integrator::VelocityVerlet, 1.0, 0.01);
    sim.set_time_step_auto();
    sim.solve(&mut mercury_core::NoHooks, &mut NoOutput).unwrap();
    let tc = std::f64::consts::PI / K.sqrt();
    assert!((sim.time_step() / (tc / 50.0) - 1.0).abs() < 1e-12, "{}", sim.time_step());
    assert!(sim.run_notes()[0].starts_with("dt auto"), "{:?}", sim.run_notes());
    assert!(sim.run_notes().iter().any(|n| n.contains("rotation off")), "{:?}", sim.run_notes());
}

/// The accuracy warning follows the measured bound on the restitution error
/// (`restitution_error_bound`), not a fixed t_c/50: e = 0.5 at t_c/10 (bound 5.1 %) warns and
/// says which step keeps the error within 1 %; e = 0.88 at t_c/20 (the chute's default,
/// bound 0.25 %) and e = 1 at t_c/20 do not.
#[test]
fn accuracy_warning_follows_the_measured_restitution_bound() {
    let notes = |e: f64, steps: f64| {
        let tc = 0.01;
        // The sphere's mass is 1 (unit density), a wall contact's reduced mass too.
        let law = LinearViscoelastic::for_reduced_mass(tc, e, 1.0).unwrap();
        let mut sim = oscillator(Integrator::VelocityVerlet, tc / steps, 0.01);
        sim.species_mut().update(0, |s| s.normal = NormalModel::LinearViscoelastic(law)).unwrap();
        sim.solve(&mut mercury_core::NoHooks, &mut NoOutput).unwrap();
        sim.run_notes().iter().filter(|n| n.starts_with("warning")).cloned().collect::<Vec<_>>()
    };
    let w = notes(0.5, 10.0);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("t_c/10") && w[0].contains("e = 0.5") && w[0].contains("off by up to 5.13 %"), "{w:?}");
    // (7.3 ln 2 + 0.07) / 0.01 = 513: the fewest whole steps per contact within 1 % are 23.
    assert!(w[0].contains("within 1 % from dt <= t_c/23"), "{w:?}");
    assert!(notes(0.88, 20.0).is_empty(), "{:?}", notes(0.88, 20.0));
    assert!(notes(1.0, 20.0).is_empty(), "{:?}", notes(1.0, 20.0));
}

#[test]
fn a_run_past_the_stability_limit_stops_with_blow_up_naming_time_and_particle() {
    // A sphere squeezed between floor and ceiling (two springs in parallel: it cannot leave
    // the contacts), at 0.7 t_c: unstable.
    let tc = std::f64::consts::PI / K.sqrt();
    let mut sim = oscillator(Integrator::VelocityVerlet, 0.7 * tc, 100.0);
    sim.set_gravity(DVec3::ZERO).unwrap();
    sim.add_wall(Wall::infinite(DVec3::Z, 2.0 * R - 2e-3).unwrap()).unwrap();
    sim.set_stability_check(false);
    struct Count(u64);
    impl Hooks for Count {
        fn actions_after_time_step(&mut self, _: &mut Simulation) {
            self.0 += 1;
        }
    }
    let mut c = Count(0);
    let err = sim.solve(&mut c, &mut NoOutput).unwrap_err();
    let SolveError::BlowUp { time, particles, cause, .. } = &err else { panic!("unexpected error {err}") };
    println!("{err}");
    assert!(*time > 0.0 && *time < 100.0 && particles == &vec![0] && cause.contains("time step too large"));
}

#[test]
fn model_summary_reports_the_reduced_model() {
    let sim = oscillator(Integrator::VelocityVerlet, 1e-3, 1.0);
    let s = sim.model_summary();
    assert!(s.contains("rotation off") && s.contains("no contact history"), "{s}");
    let mut sim = oscillator(Integrator::VelocityVerlet, 1e-3, 1.0);
    let law = LinearViscoelastic::new(K, 0.0).unwrap();
    *sim.species_mut() = mercury_contact::SpeciesTable::new();
    sim.add_species(
        Species::new(unit_density(), NormalModel::LinearViscoelastic(law))
            .unwrap()
            .with_sliding_friction(mercury_contact::Friction { stiffness: K, dissipation: 0.0, coefficient: 0.5 })
            .unwrap(),
    );
    let s = sim.model_summary();
    assert!(s.contains("rotation on") && s.contains("sliding spring"), "{s}");
}

/// The Rayleigh time of a Hertz-Mindlin species equals the closed form from the material's
/// own E, nu and rho (performance-anchors.md 3: glass beads d = 1 mm, E = 70 GPa, nu = 0.25,
/// rho = 2500: t_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) = 5.1e-7 s, G = E / (2 (1 + nu))),
/// recovered by the engine from the effective moduli E* and G*; a step above 0.2 t_R draws a
/// warning. A plain Hertz species (E* = E / (2 (1 - nu^2)) only) reports the nu = 0 lower
/// bound pi R sqrt(rho/E*) / 0.8766, labelled as such, below the material's own value, or
/// the material's own value when its Poisson ratio is recorded (as scene files do).
#[test]
fn hertz_mindlin_rayleigh_time_matches_the_material_closed_form() {
    let (e, nu, rho, r): (f64, f64, f64, f64) = (70e9, 0.25, 2500.0, 5e-4);
    let g = e / (2.0 * (1.0 + nu));
    let closed = std::f64::consts::PI * r * (rho / g).sqrt() / (0.1631 * nu + 0.8766);
    assert!((closed / 5.1e-7 - 1.0).abs() < 0.01, "{closed}");
    let e_star = e / (2.0 * (1.0 - nu * nu));
    let bound = std::f64::consts::PI * r * (rho / e_star).sqrt() / 0.8766;
    println!("glass: t_R = {closed:e}, plain Hertz lower bound {bound:e} ({:.3} of it)", bound / closed);
    assert!(bound < closed);
    // Hertz-Mindlin; plain Hertz; plain Hertz with the material's nu recorded.
    for (mindlin, expect, lower, known_nu) in
        [(true, closed, false, None), (false, bound, true, None), (false, closed, false, Some(nu))]
    {
        let mut sim = Simulation::new("glass");
        sim.set_domain(DVec3::splat(-0.01), DVec3::splat(0.01)).unwrap();
        let s = if mindlin {
            Species::hertz_mindlin(rho, e, nu, 0.9, 0.5).unwrap()
        } else {
            Species::hertz(rho, e, nu, 0.9).unwrap()
        };
        sim.add_species(s);
        if let Some(nu) = known_nu {
            sim.set_poisson_ratio(0, nu).unwrap();
            assert!(sim.set_poisson_ratio(0, 0.5).is_err() && sim.set_poisson_ratio(1, nu).is_err());
        }
        sim.add_particle(Particle::new(DVec3::new(-0.002, 0.0, 0.0), r).with_velocity(DVec3::new(0.5, 0.0, 0.0)))
            .unwrap();
        sim.add_particle(Particle::new(DVec3::new(0.002, 0.0, 0.0), r)).unwrap();
        sim.set_time_step(0.3 * closed).unwrap();
        let a = sim.time_step_analysis();
        let t = a.pairs[0].rayleigh_time.unwrap();
        assert!((t / expect - 1.0).abs() < 1e-12, "{t} vs {expect}");
        assert_eq!(a.pairs[0].rayleigh_lower_bound, lower);
        let w: Vec<String> = a.warnings().into_iter().filter(|w| w.contains("Rayleigh time")).collect();
        assert_eq!(w.len(), 1, "{:?}", a.warnings());
        assert_eq!(w[0].contains("a lower bound: nu = 0"), lower, "{w:?}");
    }
}

/// The plain Hertz bound: over nu in [0, 0.5], t_R(nu) = pi R sqrt(rho/(E* (1 - nu))) /
/// (0.1631 nu + 0.8766) at fixed E* is smallest at nu = 0 (scanned every 0.001), where it is
/// pi R sqrt(rho/E*) / 0.8766.
#[test]
fn plain_hertz_rayleigh_bound_is_the_minimum_over_poisson_ratios() {
    let (r, rho, e_star) = (1e-3, 2600.0, 3e9);
    let at = |nu: f64| mercury_core::rayleigh_time_of(r, rho, e_star, nu).unwrap();
    let closed = std::f64::consts::PI * r * (rho / e_star).sqrt() / 0.8766;
    assert!((at(0.0) / closed - 1.0).abs() < 1e-14);
    let (mut min, mut at_min) = (f64::INFINITY, f64::NAN);
    for k in 0..500 {
        let nu = k as f64 * 0.001;
        if at(nu) < min {
            (min, at_min) = (at(nu), nu);
        }
    }
    println!("min t_R over nu in [0, 0.499] at nu = {at_min}, t_R(0.499) / t_R(0) = {:.4}", at(0.499) / at(0.0));
    assert_eq!(at_min, 0.0);
    assert!(mercury_core::rayleigh_time_of(r, rho, e_star, 0.5).is_none());
}
