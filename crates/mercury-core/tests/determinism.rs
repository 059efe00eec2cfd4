//! Results are bit-identical for any thread count.

use glam::DVec3;
use mercury_contact::{Adhesion, Friction, Jkr, Species, ViscousFriction};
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
        species.with_sliding_friction(Friction { stiffness: 3e3, dissipation: 1.0, coefficient: 0.4 }).unwrap()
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

/// Every law composition the kernel knows, on two species (so that lanes gather per-pair
/// laws), with the species pair of the two kinds given a different law (so that some lane
/// groups mix kinds and run lane by lane).
fn law_scene(law: usize, mixed: bool) -> Simulation {
    let density = 1.0;
    let base = match law {
        0 => Species::linear(density, 1e4, 2.0)
            .unwrap()
            .with_sliding_friction(Friction { stiffness: 3e3, dissipation: 1.0, coefficient: 0.4 })
            .unwrap(),
        1 => Species::hertz_mindlin(density, 1e6, 0.3, 0.6, 0.4)
            .unwrap()
            .with_rolling_friction(Friction { stiffness: 2e3, dissipation: 0.5, coefficient: 0.1 })
            .unwrap()
            .with_torsion_friction(Friction { stiffness: 2e3, dissipation: 0.5, coefficient: 0.1 })
            .unwrap(),
        2 => Species::hertz_mindlin_tsuji(density, 1e6, 0.3, 0.5, 1.0, 0.5).unwrap(),
        3 => Species::linear_plastic(density, 1e4, 3e4, 2e3, 0.05, 1.0)
            .unwrap()
            .with_viscous_friction(ViscousFriction { dissipation: 1.0, coefficient: 0.3 })
            .unwrap()
            .with_irreversible_adhesion(Adhesion { max_force: 5.0, stiffness: 1e4 })
            .unwrap(),
        4 => Species::walton_braun(density, 1e4, 3e4, 0.0, 1.0, 1.0)
            .unwrap()
            .with_sliding_friction(Friction { stiffness: 3e3, dissipation: 1.0, coefficient: 0.4 })
            .unwrap()
            .with_reversible_adhesion(Adhesion { max_force: 5.0, stiffness: 1e4 })
            .unwrap(),
        _ => Species::linear(density, 1e4, 2.0)
            .unwrap()
            .with_jkr_adhesion(Jkr { surface_energy: 5.0, reach: 5e-4 })
            .unwrap(),
    };
    // A second species of the same kind with another density: lanes gather two laws.
    let mut second = base.clone();
    second.density = 1.5;
    let mut sim = Simulation::new("laws");
    let side = 16.0;
    sim.set_domain(DVec3::ZERO, DVec3::splat(side)).unwrap();
    sim.set_periodic([true, true, true]).unwrap();
    sim.set_time_step(2e-4).unwrap();
    sim.set_time_max(0.01).unwrap();
    sim.set_overlap_limit(f64::INFINITY).unwrap();
    sim.set_stability_check(false);
    let a = sim.add_species(base);
    let b = sim.add_species(second);
    if mixed {
        // The cross pair of another kind: groups of lanes mixing kinds run lane by lane.
        sim.species_mut().set_mixed(a, b, Species::linear(1.0, 2e4, 1.0).unwrap().pair_law()).unwrap();
    }
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    // 2100 spheres: above the size (2 x 1024) where the pair pass runs on several threads.
    for k in 0..2100 {
        let x = DVec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * (side * 0.9);
        let v = DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
        let p = Particle::new(x, 0.4 + 0.3 * rng.random::<f64>()).with_velocity(v);
        sim.add_particle(p.with_species(if k % 3 == 0 { b } else { a })).unwrap();
    }
    sim
}

/// Every SIMD width gives the same bits as the scalar path, for every law, on one and two
/// threads (the widths this CPU lacks are skipped; an AVX-512 machine runs that one too).
#[test]
fn every_law_is_bit_identical_across_simd_widths_and_threads() {
    for law in 0..6 {
        for mixed in [false, true] {
            let run_at = |level: mercury_core::SimdLevel, threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| {
                    let mut sim = law_scene(law, mixed);
                    sim.set_simd_level(Some(level));
                    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
                    sim
                })
            };
            let reference = run_at(mercury_core::SimdLevel::Scalar, 1);
            assert!(!reference.pair_contacts().is_empty(), "law {law}");
            for level in mercury_core::SimdLevel::ALL {
                if !level.available() {
                    continue;
                }
                for threads in [1, 2] {
                    let other = run_at(level, threads);
                    assert_eq!(
                        reference.particles(),
                        other.particles(),
                        "law {law}, mixed {mixed}, {level:?}, {threads}"
                    );
                    assert_eq!(reference.pair_contacts(), other.pair_contacts(), "law {law}, {level:?}");
                }
            }
        }
    }
}
