//! Two walls touching a particle at the same point with the same normal (coincident
//! surfaces: a plane and the top face of a box in it) count once, as the lower-index wall's
//! contact, with a warning naming the walls; walls meeting at a concave corner keep both
//! contacts.

use glam::DVec3;
use mercury_contact::Species;
use mercury_core::geometry::{IntersectionOfWalls, Wall};
use mercury_core::{NoHooks, NoOutput, Particle, Simulation};

const K: f64 = 1e4;
const K_OTHER: f64 = 3e4;
const DELTA: f64 = 1e-3;
const R: f64 = 0.5;

/// Species 0 (k = 1e4) and 1 (k = 3e4, mixed with 0: 1.5e4); a floor plane z = 0, a box
/// [-1, 1] x [-1, 1] x [-1, 0] whose top face lies in that plane, a side wall x = -5; walls
/// in the order given by `box_first`. Particles overlapping the floor by `DELTA`: on the box
/// (both floors), beside it (the plane only), in the corner of the plane and the side wall.
fn scene(box_first: bool) -> Simulation {
    let mut sim = Simulation::new("coincident");
    sim.set_domain(DVec3::splat(-6.0), DVec3::splat(6.0)).unwrap();
    sim.add_species(Species::linear(1.0, K, 0.0).unwrap());
    sim.add_species(Species::linear(1.0, K_OTHER, 0.0).unwrap());
    let plane = Wall::infinite(DVec3::NEG_Z, 0.0).unwrap();
    let cuboid = IntersectionOfWalls::cuboid(DVec3::new(-1.0, -1.0, -1.0), DVec3::new(1.0, 1.0, 0.0)).unwrap();
    let cuboid = Wall::new(cuboid).unwrap().with_species(1);
    let side = Wall::infinite(DVec3::NEG_X, 5.0).unwrap();
    let walls = if box_first { [cuboid, plane, side] } else { [plane, cuboid, side] };
    for w in walls {
        sim.add_wall(w).unwrap();
    }
    let z = R - DELTA;
    for x in [DVec3::new(0.0, 0.0, z), DVec3::new(3.0, 0.0, z), DVec3::new(-5.0 + z, 0.0, z)] {
        sim.add_particle(Particle::new(x, R)).unwrap();
    }
    sim.set_time_step(1e-4).unwrap();
    sim.set_time_max(0.0).unwrap();
    // The forces of the initial state only (tmax = 0).
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    sim
}

/// `(wall, normal force)` of each wall contact of particle `i`.
fn contacts(sim: &Simulation, i: u32) -> Vec<(u32, f64)> {
    sim.wall_contacts().iter().filter(|c| c.particle == i).map(|c| (c.wall, c.normal_force)).collect()
}

fn close(a: f64, b: f64) -> bool {
    (a / b - 1.0).abs() < 1e-12
}

#[test]
fn a_plane_and_a_box_face_in_it_push_once_with_the_lower_index_law() {
    let sim = scene(false);
    // On the box: one contact, the plane's (wall 0, k = 1e4), not the box's (1.5e4) and not both.
    let on_box = contacts(&sim, 0);
    assert_eq!(on_box.len(), 1, "{on_box:?}");
    assert_eq!(on_box[0].0, 0);
    assert!(close(on_box[0].1, K * DELTA), "{on_box:?}");
    // Beside the box: the plane only.
    let beside = contacts(&sim, 1);
    assert_eq!(beside.len(), 1);
    assert!(close(beside[0].1, K * DELTA), "{beside:?}");
    // In the corner of two walls (normals -z and -x): two distinct contacts, each k delta.
    let corner = contacts(&sim, 2);
    assert_eq!(corner.iter().map(|c| c.0).collect::<Vec<_>>(), vec![0, 2], "{corner:?}");
    assert!(corner.iter().all(|c| close(c.1, K * DELTA)), "{corner:?}");
    // The net force on the particle on the box is one contact's (body force zero).
    let f = sim.particles().force()[0];
    assert!(close(f.z, K * DELTA) && f.x == 0.0 && f.y == 0.0, "{f}");
    // The contact list of the output files and the overlap check see one contact too.
    let on_box_details = sim.contact_details().iter().filter(|d| d.i == 0).count();
    assert_eq!(on_box_details, 1);
}

#[test]
fn the_kept_contact_is_the_first_in_wall_order_and_the_warning_names_both_walls() {
    let mut sim = scene(true);
    // The box is wall 0 now: its law (mixed k = 1.5e4) is the one kept.
    let k_mixed = 2.0 / (1.0 / K + 1.0 / K_OTHER);
    let on_box = contacts(&sim, 0);
    assert_eq!(on_box.len(), 1, "{on_box:?}");
    assert_eq!(on_box[0].0, 0);
    assert!(close(on_box[0].1, k_mixed * DELTA), "{on_box:?}");
    let notes = sim.take_late_notes();
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(notes[0].contains("walls 0 and 1") && notes[0].contains("particle id 0"), "{notes:?}");
    assert!(notes[0].contains("counted once, as wall 0's contact"), "{notes:?}");
    // Reported once per wall pair: a second force computation adds no note.
    sim.set_time_max(10.0 * sim.time_step()).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert!(sim.take_late_notes().is_empty());
    assert_eq!(contacts(&sim, 0).len(), 1);
}
