//! Results are bit-identical for any thread count.

use glam::DVec3;
use mercury_contact::Species;
use mercury_core::{NoHooks, NoOutput, Particle, Simulation};
use rand::{RngExt, SeedableRng};

/// A dense, dissipative, periodic random packing of 3000 polydisperse spheres.
fn scene() -> Simulation {
    scene_with(false)
}

/// The same packing, optionally with Cundall-Strack sliding friction (and so rotation).
fn scene_with(friction: bool) -> Simulation {
    let mut sim = Simulation::new("det");
    let side = 16.0;
    sim.set_domain(DVec3::ZERO, DVec3::splat(side)).unwrap();
    sim.set_periodic([true, true, true]).unwrap();
    sim.set_time_step(2e-4).unwrap();
    sim.set_time_max(0.04).unwrap();
    // Random positions overlap by up to a diameter on purpose (a stress test of the
    // kernels' order of additions, not a physical scene): no overlap blow-up criterion.
    sim.set_overlap_limit(f64::INFINITY).unwrap();
    let species = Species::linear(1.0, 1e4, 2.0).unwrap();
    let species = if friction {
        species
            .with_sliding_friction(mercury_contact::Friction { stiffness: 3e3, dissipation: 1.0, coefficient: 0.4 })
            .unwrap()
    } else {
        species
    };
    sim.add_species(species);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    for _ in 0..3000 {
        let x = DVec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * side;
        let v = DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
        sim.add_particle(Particle::new(x, 0.4 + 0.3 * rng.random::<f64>()).with_velocity(v)).unwrap();
    }
    sim
}

fn run(threads: usize) -> Simulation {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = scene();
        sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        sim
    })
}

#[test]
fn one_and_two_threads_give_identical_states() {
    let (a, b) = (run(1), run(2));
    assert!(!a.pair_contacts().is_empty());
    assert_eq!(a.particles(), b.particles(), "positions, velocities, forces bit for bit");
    assert_eq!(a.pair_contacts(), b.pair_contacts());
}

fn run_kernels(threads: usize, friction: bool, reference: bool) -> Simulation {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = scene_with(friction);
        sim.set_reference_kernels(reference);
        sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        sim
    })
}

/// The blocked (vectorised) kernels compute exactly what the scalar reference kernels
/// compute, on one and on two threads, with and without friction.
#[test]
fn blocked_kernels_equal_the_reference_kernels() {
    for friction in [false, true] {
        let reference = run_kernels(1, friction, true);
        assert!(!reference.pair_contacts().is_empty());
        if friction {
            assert!(reference.pair_contacts().iter().any(|c| c.history.sliding != glam::DVec3::ZERO));
            assert!(reference.particles().angular_velocity().iter().any(|w| *w != glam::DVec3::ZERO));
        }
        for threads in [1, 2] {
            let blocked = run_kernels(threads, friction, false);
            assert_eq!(reference.particles(), blocked.particles(), "friction {friction}, {threads} thread(s)");
            assert_eq!(reference.pair_contacts(), blocked.pair_contacts());
        }
    }
}

/// The Verlet skin is exact: no contact is missed and none is added, whatever the skin.
/// Skin 0 rebuilds the candidate list at every step (the broad phase alone decides); the
/// default and a large skin reuse it over many steps. The states after the run (with
/// friction: tangential history carried through list rebuilds) are bit-identical, and the
/// runs did rebuild a different number of times.
#[test]
fn results_do_not_depend_on_the_skin() {
    let run_skin = |skin: Option<f64>| {
        let mut sim = scene_with(true);
        if let Some(s) = skin {
            sim.set_skin(s).unwrap();
        }
        sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        sim
    };
    let every_step = run_skin(Some(0.0));
    let default = run_skin(None);
    let large = run_skin(Some(0.5));
    assert!(!every_step.pair_contacts().is_empty());
    assert!(every_step.neighbor_list_builds() > default.neighbor_list_builds());
    assert!(default.neighbor_list_builds() > large.neighbor_list_builds());
    for other in [&default, &large] {
        assert_eq!(every_step.particles(), other.particles(), "positions, velocities, forces bit for bit");
        assert_eq!(every_step.pair_contacts(), other.pair_contacts());
    }
}
