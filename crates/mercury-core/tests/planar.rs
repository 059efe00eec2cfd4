//! 2D scenes: the planar integration path (two translational degrees of freedom and the
//! spin about z) against closed forms, against the 3D path on the same planar scene, and
//! its refusal of out-of-plane input.

use glam::DVec3;
use mercury_contact::{LinearViscoelastic, Species};
use mercury_core::geometry::Wall;
use mercury_core::{CoreError, Dimension, NoHooks, NoOutput, Particle, Simulation, SolveError};
use rand::{RngExt, SeedableRng};

mod common;
use common::Recorder;

/// A 2D scene with one disk and a time step, ready to run.
fn one_disk() -> Simulation {
    let mut sim = Simulation::new("planar");
    sim.set_dimension(Dimension::Two);
    sim.set_domain(DVec3::splat(-1.0), DVec3::splat(1.0)).unwrap();
    sim.set_time_step(1e-5).unwrap();
    sim.set_time_max(1e-4).unwrap();
    sim.add_species(Species::linear(1000.0, 1e3, 0.1).unwrap());
    sim.add_particle(Particle::new(DVec3::ZERO, 1e-3)).unwrap();
    sim
}

/// A 2D scene refuses, before the first step, what the planar path cannot integrate, with
/// an error naming the particle and the field; the same input is accepted in 3D.
#[test]
fn out_of_plane_input_is_refused_naming_the_particle_and_the_field() {
    type Edit = fn(&mut Simulation);
    let cases: [(Edit, &str); 5] = [
        (|s| s.particles_mut().position_mut()[1].z = 1e-4, "particle id 1 (index 1) position z = 0.0001"),
        (|s| s.particles_mut().velocity_mut()[1].z = -0.5, "particle id 1 (index 1) velocity z = -0.5"),
        (|s| s.particles_mut().angular_velocity_mut()[1].x = 2.0, "particle id 1 (index 1) angular velocity x = 2"),
        (|s| s.particles_mut().angular_velocity_mut()[1].y = 3.0, "particle id 1 (index 1) angular velocity y = 3"),
        (|s| s.set_gravity(DVec3::new(0.0, -9.8, -1.0)).unwrap(), "gravity z = -1"),
    ];
    for (edit, expected) in cases {
        let mut sim = one_disk();
        sim.add_particle(Particle::new(DVec3::new(0.5, 0.0, 0.0), 1e-3)).unwrap();
        edit(&mut sim);
        let err = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err();
        let msg = err.to_string();
        eprintln!("{msg}");
        assert!(matches!(err, SolveError::Settings(CoreError::OutOfRange { .. })), "{msg}");
        assert!(msg.starts_with(expected), "{msg}");
        assert!(msg.contains("2D scene"), "{msg}");
        let mut sim3 = one_disk();
        sim3.add_particle(Particle::new(DVec3::new(0.5, 0.0, 0.0), 1e-3)).unwrap();
        sim3.set_dimension(Dimension::Three);
        edit(&mut sim3);
        sim3.solve(&mut NoHooks, &mut NoOutput).unwrap();
    }
    // An in-plane scene runs, and the summary names the planar model.
    let mut sim = one_disk();
    assert!(sim.is_planar());
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    assert!(sim.model_summary().contains("2D: two translational DOF, one rotational"), "{}", sim.model_summary());
}

/// Walls that would push or carry disks out of the x-y plane are refused before the first
/// step (naming the wall and the field); in-plane walls run. A particle added to a 2D scene
/// after the start (as a hook or an insertion would) is refused by `add_particle` itself.
#[test]
fn out_of_plane_walls_and_late_particles_are_refused() {
    use mercury_core::geometry::{AxisymmetricIntersectionOfWalls, IntersectionOfWalls};
    let tilted = Wall::infinite(DVec3::new(0.0, -1.0, 0.5), 0.5).unwrap();
    let prism = [DVec3::new(0.5, 0.0, 0.1), DVec3::new(0.6, 0.0, 0.0), DVec3::new(0.5, 0.0, -0.1)];
    let mut moving = Wall::infinite(DVec3::NEG_Y, 0.5).unwrap();
    moving.velocity = DVec3::new(0.0, 0.0, 0.1);
    let cases: Vec<(Wall, &str)> = vec![
        (tilted, "wall 0 normal z"),
        (Wall::new(IntersectionOfWalls::open_prism(&prism).unwrap()).unwrap(), "wall 0 face"),
        (
            Wall::new(AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::ZERO, DVec3::X, 0.8).unwrap()).unwrap(),
            "wall 0 axis z",
        ),
        (moving, "wall 0 velocity z = 0.1"),
    ];
    for (wall, expected) in cases {
        let mut sim = one_disk();
        sim.add_wall(wall).unwrap();
        let msg = sim.solve(&mut NoHooks, &mut NoOutput).unwrap_err().to_string();
        eprintln!("{msg}");
        assert!(msg.starts_with(expected) && msg.contains("2D scene"), "{msg}");
    }
    // In-plane walls: a line (infinite wall with an x-y normal) and a circle (a cylinder about z).
    let mut sim = one_disk();
    sim.add_wall(Wall::infinite(DVec3::NEG_Y, 0.5).unwrap()).unwrap();
    sim.add_wall(
        Wall::new(AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::ZERO, DVec3::Z, 0.8).unwrap()).unwrap(),
    )
    .unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let err = sim.add_particle(Particle::new(DVec3::new(0.3, 0.0, 1e-3), 1e-3)).unwrap_err().to_string();
    assert!(err.starts_with("particle 1 position z = 0.001") && err.contains("2D scene"), "{err}");
    let err = sim
        .add_particle(Particle::new(DVec3::new(0.3, 0.0, 0.0), 1e-3).with_velocity(DVec3::new(0.0, 0.0, 1.0)))
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("particle 1 velocity z = 1"), "{err}");
    assert_eq!(sim.particles().len(), 1, "nothing was added");
    sim.add_particle(Particle::new(DVec3::new(0.3, 0.0, 0.0), 1e-3)).unwrap();
}

/// An oblique head-on collision of two disks (line of centres at 30 degrees to x) with the
/// linear spring-dashpot, on the planar path: contact time and restitution against the closed
/// forms `t_c = pi / sqrt(k/m* - (gamma/2m*)^2)`, `e = exp(-gamma t_c / 2m*)`
/// (contact-verification.md section 2.1), within 0.2 % at dt = t_c/50; z stays exactly zero.
#[test]
fn disk_collision_matches_the_closed_form() {
    let (r, v0, rho) = (1e-3, 0.3, 1000.0);
    let m = rho * std::f64::consts::PI * r * r;
    let m_red = 0.5 * m;
    let (tc0, e0) = (1e-4, 0.8);
    let law = LinearViscoelastic::for_reduced_mass(tc0, e0, m_red).unwrap();
    let (tc, e) = (law.collision_time(m_red).unwrap(), law.restitution(m_red).unwrap());
    let mut sim = Simulation::new("disks");
    sim.set_dimension(Dimension::Two);
    sim.set_domain(DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 0.0)).unwrap();
    sim.add_species(Species::linear(rho, law.stiffness, law.dissipation).unwrap());
    let dt = tc / 50.3;
    sim.set_time_step(dt).unwrap();
    let dir = DVec3::new(30f64.to_radians().cos(), 30f64.to_radians().sin(), 0.0);
    let gap0 = v0 * dt * 20.37;
    let x = dir * (r + 0.5 * gap0);
    sim.add_particle(Particle::new(-x, r).with_velocity(dir * (0.5 * v0))).unwrap();
    sim.add_particle(Particle::new(x, r).with_velocity(dir * (-0.5 * v0))).unwrap();
    assert!((1.0 / sim.particles().inv_mass()[0] - m).abs() < 1e-15 * m, "disk mass rho pi r^2");
    sim.set_time_max(gap0 / v0 + 3.0 * tc).unwrap();
    let mut rec = Recorder::default();
    sim.solve(&mut rec, &mut NoOutput).unwrap();
    let (tc_m, e_m) = rec.contact_time_and_restitution().expect("a complete contact");
    eprintln!("contact time {tc_m:e} (closed form {tc:e}), restitution {e_m} (closed form {e})");
    assert!((tc_m / tc - 1.0).abs() < 2e-3, "contact time {tc_m:e} vs {tc:e}");
    assert!((e_m / e - 1.0).abs() < 2e-3, "restitution {e_m} vs {e}");
    let p = sim.particles();
    assert!(p.position().iter().chain(p.velocity()).all(|v| v.z == 0.0), "z components stay exactly zero");
    // Momentum along the line of centres is conserved, nothing moves across it.
    let total = p.velocity()[0] + p.velocity()[1];
    assert!(total.length() < 1e-15, "{total}");
}

/// A disk launched sliding without spin on a frictional floor (gravity along -y): Coulomb
/// friction slows it and spins it up until it rolls, `v = omega r`, at `v = v0 / (1 + I/(m
/// r^2)) = 2/3 v0` for a disk (`I = m r^2 / 2`; 5/7 for a sphere), after `t = v0 / (3 mu g)`.
/// The orientation stays a unit rotation about z whose angle is the integrated spin.
#[test]
fn sliding_disk_rolls_at_two_thirds_of_its_launch_speed() {
    let (r, rho, v0, mu, g) = (1e-3, 2000.0, 0.1, 0.5, 9.81);
    let m = rho * std::f64::consts::PI * r * r;
    // Contact time 1e-4 s (e = 0.9) for the disk on the wall (reduced mass m).
    let law = LinearViscoelastic::for_reduced_mass(1e-4, 0.9, m).unwrap();
    let species = Species::linear(rho, law.stiffness, law.dissipation)
        .unwrap()
        .with_sliding_friction(mercury_contact::Friction {
            stiffness: 2.0 / 7.0 * law.stiffness,
            dissipation: 2.0 / 7.0 * law.dissipation,
            coefficient: mu,
        })
        .unwrap();
    let mut sim = Simulation::new("rolling");
    sim.set_dimension(Dimension::Two);
    sim.set_domain(DVec3::new(-0.1, -0.01, 0.0), DVec3::new(0.1, 0.01, 0.0)).unwrap();
    sim.set_gravity(DVec3::new(0.0, -g, 0.0)).unwrap();
    sim.add_species(species);
    sim.add_wall(Wall::infinite(DVec3::NEG_Y, 0.0).unwrap()).unwrap();
    // Resting on the floor at its static overlap m g / k.
    let y = r - m * g / law.stiffness;
    sim.add_particle(Particle::new(DVec3::new(0.0, y, 0.0), r).with_velocity(DVec3::new(v0, 0.0, 0.0))).unwrap();
    sim.set_time_step(2e-6).unwrap();
    let t_roll = v0 / (3.0 * mu * g);
    sim.set_time_max(3.0 * t_roll).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    let p = sim.particles();
    let (v, w) = (p.velocity()[0], p.angular_velocity()[0]);
    eprintln!("v = {v}, omega = {w}, v/v0 = {} (closed form 2/3), -omega r / v = {}", v.x / v0, -w.z * r / v.x);
    assert!((v.x / v0 - 2.0 / 3.0).abs() < 1e-4, "v/v0 = {}", v.x / v0);
    assert!((-w.z * r / v.x - 1.0).abs() < 1e-4, "rolling: -omega r / v = {}", -w.z * r / v.x);
    assert!(v.z == 0.0 && w.x == 0.0 && w.y == 0.0 && p.position()[0].z == 0.0);
    // Rotation angle: omega_z grows linearly to -v_f / r over t_roll, then stays.
    let q = p.orientation()[0];
    assert!((q.length() - 1.0).abs() < 1e-14, "|q| = {}", q.length());
    assert!(q.x == 0.0 && q.y == 0.0, "a rotation about z: {q}");
    let w_f = -2.0 / 3.0 * v0 / r;
    let angle = 0.5 * w_f * t_roll + w_f * (3.0 * t_roll - t_roll);
    let (axis, measured) = q.to_axis_angle();
    let measured = if axis.z < 0.0 { -measured } else { measured };
    // Compare modulo 2 pi.
    let diff = (measured - angle).rem_euclid(2.0 * std::f64::consts::PI);
    let diff = diff.min(2.0 * std::f64::consts::PI - diff);
    eprintln!("rotation angle {measured} vs closed form {angle} (mod 2 pi), diff {diff:e}");
    assert!(diff < 1e-3 * angle.abs(), "angle {measured} vs {angle}");
}

/// A dense, dissipative, periodic 2D packing of 2500 polydisperse disks (above the size of
/// one parallel task), optionally with sliding friction (and so rotation).
fn packing(friction: bool, dim_path: Dimension) -> Simulation {
    let mut sim = Simulation::new("det2d");
    let side = 40.0;
    sim.set_dimension(Dimension::Two);
    sim.set_domain(DVec3::ZERO, DVec3::new(side, side, 0.0)).unwrap();
    sim.set_periodic([true, true, false]).unwrap();
    sim.set_time_step(2e-4).unwrap();
    // Random positions overlap by up to a diameter on purpose (a stress test of the
    // kernels' order of additions, as in determinism.rs): no overlap blow-up criterion.
    sim.set_overlap_limit(f64::INFINITY).unwrap();
    sim.set_time_max(0.04).unwrap();
    let species = Species::linear(1.0, 1e4, 2.0).unwrap();
    let species = if friction {
        species
            .with_sliding_friction(mercury_contact::Friction { stiffness: 3e3, dissipation: 1.0, coefficient: 0.4 })
            .unwrap()
    } else {
        species
    };
    sim.add_species(species);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
    for _ in 0..2500 {
        let x = DVec3::new(rng.random::<f64>(), rng.random::<f64>(), 0.0) * side;
        let v = DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, 0.0);
        sim.add_particle(Particle::new(x, 0.4 + 0.3 * rng.random::<f64>()).with_velocity(v)).unwrap();
    }
    // The same disks (masses, inertia) integrated by the 3D path: z stays zero there too.
    if dim_path == Dimension::Three {
        sim.set_dimension(Dimension::Three);
        sim.set_particle_dimension(Dimension::Two);
    }
    sim
}

fn run_packing(threads: usize, friction: bool, reference: bool, dim_path: Dimension) -> Simulation {
    run_packing_with(threads, friction, reference, false, dim_path)
}

/// `full`: rotation integrated whatever the laws need (the model reduction off).
fn run_packing_with(threads: usize, friction: bool, reference: bool, full: bool, dim_path: Dimension) -> Simulation {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = packing(friction, dim_path);
        sim.set_reference_kernels(reference);
        sim.set_full_model(full);
        sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
        sim
    })
}

/// The planar path computes exactly what the 3D path computes on the same planar scene
/// (the z terms it leaves out are zero): the states agree bit for bit, with and without
/// friction (spin about z, 2-component sliding springs), and the blocked planar kernels
/// equal the scalar reference kernels on one and on two threads; so does the general
/// kernel (model reduction off) in 2D and in 3D.
#[test]
fn planar_path_equals_the_3d_path_and_the_reference_kernels_on_any_thread_count() {
    for friction in [false, true] {
        let three = run_packing(1, friction, true, Dimension::Three);
        assert!(!three.pair_contacts().is_empty());
        assert!(!three.model_summary().contains("2D"));
        if friction {
            assert!(three.pair_contacts().iter().any(|c| c.history.sliding != DVec3::ZERO));
            assert!(three.particles().angular_velocity().iter().any(|w| w.z != 0.0));
        }
        for (threads, reference) in [(1, true), (1, false), (2, false), (2, true)] {
            let planar = run_packing(threads, friction, reference, Dimension::Two);
            assert!(planar.model_summary().contains("2D: two translational DOF"));
            let what = format!("friction {friction}, {threads} thread(s), reference kernels {reference}");
            assert_eq!(three.particles(), planar.particles(), "{what}: positions, velocities, forces bit for bit");
            assert_eq!(three.pair_contacts(), planar.pair_contacts(), "{what}");
            assert!(planar.particles().orientation().iter().all(|q| (q.length() - 1.0).abs() < 1e-14));
        }
        let full3 = run_packing_with(1, friction, false, true, Dimension::Three);
        assert!(full3.model_summary().contains("rotation on (model reduction off)"), "{}", full3.model_summary());
        for threads in [1, 2] {
            let full2 = run_packing_with(threads, friction, false, true, Dimension::Two);
            assert_eq!(
                full3.particles(),
                full2.particles(),
                "general kernel, friction {friction}, {threads} thread(s)"
            );
            assert_eq!(full3.pair_contacts(), full2.pair_contacts());
        }
    }
}
