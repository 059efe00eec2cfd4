//! Periodic boundaries and Lees-Edwards images.

use glam::DVec3;
use mercury_contact::Species;
use mercury_core::{Hooks, NoHooks, NoOutput, Particle, Simulation};

fn periodic_box(axes: [bool; 3]) -> Simulation {
    let mut sim = Simulation::new("p");
    sim.set_domain(DVec3::ZERO, DVec3::ONE).unwrap();
    sim.set_periodic(axes).unwrap();
    sim.set_time_step(1e-4).unwrap();
    sim.add_species(Species::linear(1.0, 1e3, 0.0).unwrap());
    sim
}

#[test]
fn contacts_act_through_a_periodic_face() {
    let mut sim = periodic_box([true, false, false]);
    sim.add_particle(Particle::new(DVec3::new(0.05, 0.5, 0.5), 0.1)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.95, 0.5, 0.5), 0.1)).unwrap();
    sim.set_time_max(1e-4).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let c = sim.pair_contacts();
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].image, [-1, 0, 0], "particle 1's image at x = -0.05");
    let f = sim.particles().force();
    // Overlap 0.1: particle 0 pushed to +x, particle 1 to -x, k delta = 100.
    assert!((f[0].x - 100.0).abs() < 1.0 && (f[1].x + 100.0).abs() < 1.0, "{f:?}");
}

/// Records the overlap of contact 0 at every step.
#[derive(Default)]
struct Overlaps(Vec<(f64, f64, DVec3)>);

impl Hooks for Overlaps {
    fn custom_output(&mut self, sim: &Simulation) {
        if let Some(c) = sim.contact_details().first() {
            self.0.push((sim.time(), c.overlap, sim.particles().position()[1]));
        }
    }
}

#[test]
fn a_contact_is_continuous_while_a_partner_wraps() {
    // Two touching particles (a soft spring pushing them slowly apart) drift together in +x
    // across the periodic face. The overlap must evolve smoothly through the wrap.
    let mut sim = periodic_box([true, false, false]);
    sim.species_mut().update(0, |s| *s = Species::linear(1.0, 1.0, 0.0).unwrap()).unwrap();
    let v = DVec3::new(2.0, 0.0, 0.0);
    sim.add_particle(Particle::new(DVec3::new(0.9, 0.4, 0.5), 0.1).with_velocity(v)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.95, 0.59, 0.5), 0.1).with_velocity(v)).unwrap();
    sim.set_time_max(0.1).unwrap();
    let mut rec = Overlaps::default();
    sim.solve(&mut rec, &mut NoOutput).unwrap();
    let wrapped = rec.0.windows(2).any(|w| w[1].2.x < w[0].2.x);
    assert!(wrapped, "particle 1 crossed the face");
    // The overlap follows a smooth curve: its second difference per step is of order
    // (relative acceleration) dt^2 ~ 2e-8, also at the step of the wrap (a wrong image
    // would make it jump by up to a box length).
    let worst = mercury_check::worst(rec.0.windows(3).map(|w| (w[2].1 - 2.0 * w[1].1 + w[0].1).abs()));
    assert!(worst < 1e-7, "largest second difference of the overlap {worst}");
    assert!(rec.0.len() > 300, "the contact lasted beyond the wrap (step 250)");
}

#[test]
fn momentum_is_conserved_across_periodic_contacts() {
    let mut sim = periodic_box([true, true, true]);
    for (i, x) in [0.02, 0.2, 0.38, 0.56, 0.74, 0.92].iter().enumerate() {
        let vx = if i % 2 == 0 { 3.0 } else { -2.0 };
        sim.add_particle(Particle::new(DVec3::new(*x, 0.97, 0.03), 0.08).with_velocity(DVec3::new(vx, 1.0, -1.0)))
            .unwrap();
    }
    let p0: DVec3 = sim.particles().velocity().iter().copied().sum();
    sim.set_time_max(0.5).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let p1: DVec3 = sim.particles().velocity().iter().copied().sum();
    assert!((p1 - p0).length() < 1e-9, "{p0} -> {p1}");
    let inside = sim.particles().position().iter().all(|x| x.cmpge(DVec3::ZERO).all() && x.cmplt(DVec3::ONE).all());
    assert!(inside, "all particles wrapped into the cell");
}

#[test]
fn lees_edwards_crossing_and_contact_across_the_sheared_face() {
    let mut sim = periodic_box([true, true, false]);
    sim.set_lees_edwards(0.5).unwrap();
    // A particle leaving through the top re-enters at the bottom, shifted by the offset and
    // slowed by the image velocity.
    sim.add_particle(Particle::new(DVec3::new(0.3, 0.999, 0.5), 0.05).with_velocity(DVec3::new(0.0, 1.0, 0.0)))
        .unwrap();
    sim.set_time_max(0.01).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let shift = sim.periodicity().lees_edwards.unwrap().shift;
    assert!((shift - 0.5 * sim.time()).abs() < 1e-12);
    let p = sim.particles();
    assert!(p.position()[0].y < 0.1, "wrapped to the bottom: {}", p.position()[0]);
    assert!((p.velocity()[0].x + 0.5).abs() < 1e-12, "lost the image velocity: {}", p.velocity()[0]);
    // x moved by -shift at the crossing time (shift at crossing ~ 0.5 * 0.001).
    assert!((p.position()[0].x - (0.3 - 0.5 * 0.001)).abs() < 0.01, "{}", p.position()[0]);
}

#[test]
fn lees_edwards_contacts_see_the_image_velocity() {
    // Two particles at rest touching through the sheared y face: their image moves at 0.5
    // in x, so a dashpot sees the relative velocity. With a normal-only law and the pair
    // aligned in y the normal velocity is zero at first: the contact still exists.
    let mut sim = periodic_box([true, true, false]);
    sim.set_lees_edwards(0.5).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.5, 0.02, 0.5), 0.05)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.5, 0.95, 0.5), 0.05)).unwrap();
    sim.set_time_max(1e-4).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let c = sim.pair_contacts();
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].image, [0, -1, 0]);
}

/// A particle thrown across many periodic cells in one step (a blown-up state) stops the run
/// with a blow-up error instead of looping in the periodic wrap; so does an infinite one.
#[test]
fn a_particle_jumping_many_cells_is_a_blow_up_not_a_hang() {
    for speed in [1e30, f64::MAX] {
        let mut sim = periodic_box([true, true, true]);
        sim.add_particle(Particle::new(DVec3::new(0.5, 0.5, 0.5), 0.1).with_velocity(DVec3::new(speed, speed, 0.0)))
            .unwrap();
        sim.set_time_max(1e-3).unwrap();
        let err = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err();
        assert!(matches!(err, mercury_core::SolveError::BlowUp { .. }), "{speed}: {err}");
    }
}
