//! Binary collisions against the closed forms of the linear spring-dashpot
//! (contact-verification.md section 2.1), over many contact-onset phases.

use glam::DVec3;
use mercury_check::nan_max;
use mercury_contact::{LinearViscoelastic, Species};
use mercury_core::{Integrator, NoOutput, Particle, Simulation};

mod common;
use common::Recorder;

struct Measured {
    tc: f64,
    e: f64,
}

/// Runs a head-on collision of two equal spheres (reduced mass `m_red`) with approach speed
/// `v0`, starting `offset` steps plus a fraction `phase` of a step before first touch.
fn collide(law: LinearViscoelastic, dt: f64, phase: f64, integrator: Integrator) -> Measured {
    let (r, v0) = (1e-3, 0.3);
    let mut sim = Simulation::new("collision");
    sim.set_domain(DVec3::splat(-1.0), DVec3::splat(1.0)).unwrap();
    sim.add_species(Species::linear(1000.0, law.stiffness, law.dissipation).unwrap());
    sim.set_time_step(dt).unwrap();
    sim.set_integrator(integrator);
    let gap0 = v0 * dt * (20.0 + phase);
    let x = r + 0.5 * gap0;
    sim.add_particle(Particle::new(DVec3::new(-x, 0.0, 0.0), r).with_velocity(DVec3::new(0.5 * v0, 0.0, 0.0))).unwrap();
    sim.add_particle(Particle::new(DVec3::new(x, 0.0, 0.0), r).with_velocity(DVec3::new(-0.5 * v0, 0.0, 0.0))).unwrap();
    let m_red = 0.5 / sim.particles().inv_mass()[0];
    let tc = law.collision_time(m_red).unwrap();
    sim.set_time_max(gap0 / v0 + 3.0 * tc).unwrap();
    let mut rec = Recorder::default();
    sim.solve(&mut rec, &mut NoOutput).unwrap();
    let (tc, e) = rec.contact_time_and_restitution().expect("a complete contact");
    Measured { tc, e }
}

fn law_for(tc: f64, e: f64) -> (LinearViscoelastic, f64) {
    let m = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-9;
    (LinearViscoelastic::for_reduced_mass(tc, e, 0.5 * m).unwrap(), 0.5 * m)
}

/// At dt = t_c/50 (any fraction of a step at contact onset, any non-integer t_c/dt), contact
/// time and restitution are within 0.2 % of the closed forms (issue requirement).
#[test]
fn restitution_and_contact_time_within_0_2_percent_at_tc_over_50() {
    let mut worst = (0.0f64, 0.0f64);
    for &e in &[1.0, 0.9, 0.8, 0.6] {
        let (law, m_red) = law_for(1e-4, e);
        let tc = law.collision_time(m_red).unwrap();
        for k in 0..16 {
            let phase = (k as f64 + 0.37) / 16.0;
            let ratio = 50.0 + 0.61 * k as f64 / 16.0;
            let m = collide(law, tc / ratio, phase, Integrator::VelocityVerlet);
            worst.0 = nan_max(worst.0, (m.tc / tc - 1.0).abs());
            worst.1 = nan_max(worst.1, (m.e / law.restitution(m_red).unwrap() - 1.0).abs());
        }
    }
    eprintln!("worst over 64 collisions: contact time {:.3e}, restitution {:.3e}", worst.0, worst.1);
    assert!(worst.0 < 2e-3, "contact time error {:.3e}", worst.0);
    assert!(worst.1 < 2e-3, "restitution error {:.3e}", worst.1);
}

/// The window treatment makes the restitution error second order in dt: halving dt divides
/// the worst error over onset phases by about four (first order would give two).
#[test]
fn restitution_error_is_second_order() {
    let (law, m_red) = law_for(1e-4, 0.7);
    let tc = law.collision_time(m_red).unwrap();
    let e = law.restitution(m_red).unwrap();
    let worst =
        |ratio: f64| {
            mercury_check::worst((0..12).map(|k| {
                (collide(law, tc / ratio, (k as f64 + 0.5) / 12.0, Integrator::VelocityVerlet).e / e - 1.0).abs()
            }))
        };
    let (a, b) = (worst(40.3), worst(80.6));
    eprintln!("worst restitution error: {a:.3e} at t_c/40.3, {b:.3e} at t_c/80.6");
    assert!(a / b > 3.0, "error ratio {:.2} ({a:.3e} at tc/40, {b:.3e} at tc/80)", a / b);
}

/// MercuryDPM's scheme (half-step velocity, sharp contact boundary) is first order: its
/// worst-case restitution error at t_c/50 is several times mercury's.
#[test]
fn half_step_scheme_is_less_accurate() {
    let (law, m_red) = law_for(1e-4, 0.8);
    let tc = law.collision_time(m_red).unwrap();
    let e = law.restitution(m_red).unwrap();
    let worst = |integ| {
        mercury_check::worst(
            (0..12).map(|k| (collide(law, tc / 50.3, (k as f64 + 0.5) / 12.0, integ).e / e - 1.0).abs()),
        )
    };
    let (ours, mdpm) = (worst(Integrator::VelocityVerlet), worst(Integrator::VelocityVerletHalfStep));
    eprintln!("worst restitution error at t_c/50.3: mercury {ours:.3e}, half-step {mdpm:.3e}");
    assert!(mdpm > 4.0 * ours, "half-step {mdpm:.3e} vs default {ours:.3e}");
}
