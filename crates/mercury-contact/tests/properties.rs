//! Property tests of the contact laws: pair-swap symmetry (equal and opposite forces and
//! torques), the Coulomb caps, springs kept in their planes, no energy created by an elastic
//! frictionless collision, and angular momentum conserved by an isolated frictional pair.

mod common;

use common::{Body, Contact, Partner};
use glam::DVec3;
use mercury_contact::{
    AdhesionModel, ContactHistory, ContactInput, FrictionModel, HertzViscoelastic, JkrAdhesion, LinearAdhesion,
    LinearPlasticViscoelastic, LinearViscoelastic, MindlinFriction, NormalModel, PairLaw, RollingFriction,
    SlidingFriction, TangentialModel, TorsionFriction,
};
use proptest::prelude::*;

fn unit(v: (f64, f64, f64)) -> DVec3 {
    let d = DVec3::new(v.0, v.1, v.2);
    if d.length() < 1e-3 { DVec3::Z } else { d.normalize() }
}

fn vec3() -> impl Strategy<Value = DVec3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// A law of every composition, with parameters for a millimetre-sized contact.
fn law() -> impl Strategy<Value = PairLaw> {
    (0..4usize, 0..4usize, any::<bool>(), any::<bool>(), 0..4usize, 0.05..0.9f64, 0.2..1.0f64).prop_map(
        |(normal, tangential, rolling, torsion, adhesion, mu, e)| {
            let normal: NormalModel = match normal {
                0 => LinearViscoelastic::new(1e3, 0.02 * (1.0 - e)).unwrap().into(),
                1 => HertzViscoelastic::from_restitution(1e9, e).unwrap().into(),
                2 => HertzViscoelastic::new(1e9, 0.3 * (1.0 - e)).unwrap().with_no_tension(true).into(),
                _ => LinearPlasticViscoelastic::new(1e3, 4e3, 300.0 * e, 0.05, 0.01 * (1.0 - e)).unwrap().into(),
            };
            let tangential = match tangential {
                0 => TangentialModel::None,
                1 => TangentialModel::Sliding(
                    SlidingFriction::new(300.0, 0.005, mu).unwrap().with_static_coefficient(1.2 * mu).unwrap(),
                ),
                2 => TangentialModel::Sliding(SlidingFriction::viscous(0.01, mu).unwrap()),
                _ => TangentialModel::Mindlin(MindlinFriction::new(4e8, 0.2, mu).unwrap()),
            };
            let friction = FrictionModel {
                tangential,
                rolling: rolling.then(|| RollingFriction::new(100.0, 0.002, 0.5 * mu).unwrap()),
                torsion: torsion.then(|| {
                    TorsionFriction::new(100.0, 0.001, 0.3 * mu).unwrap().with_static_coefficient(0.4 * mu).unwrap()
                }),
            };
            let adhesion = match adhesion {
                0 => AdhesionModel::None,
                1 => AdhesionModel::Reversible(LinearAdhesion::new(1e-3, 50.0).unwrap()),
                2 => AdhesionModel::Irreversible(LinearAdhesion::new(1e-3, 50.0).unwrap()),
                _ => AdhesionModel::Jkr(JkrAdhesion::new(0.05, 2e-5).unwrap()),
            };
            PairLaw { normal, friction, adhesion }
        },
    )
}

/// A contact input with the tangential velocity in the tangent plane, and a history with the
/// springs in their planes.
fn input_and_history() -> impl Strategy<Value = (ContactInput, ContactHistory)> {
    (
        (-3e-5..2e-4f64, (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64), -1.0..1.0f64, vec3(), vec3()),
        (2e-4..2e-3f64, 1e-6..1e-3f64, 1e-7..1e-5f64, any::<bool>()),
        (vec3(), vec3(), -1.0..1.0f64, 0.0..3e-4f64, any::<bool>()),
    )
        .prop_map(|((overlap, n, v_n, v, w), (radius, mass, dt, window), (s, r, t, max_overlap, bonded))| {
            let normal = unit(n);
            let tangential = v - normal * v.dot(normal);
            let input = ContactInput {
                overlap,
                normal,
                normal_velocity: v_n,
                tangential_velocity: tangential,
                angular_velocity: w * 100.0,
                spring_velocity: tangential,
                spring_angular_velocity: w * 100.0,
                radius,
                mass,
                dt,
                window,
            };
            let plane = |x: DVec3| (x - normal * x.dot(normal)) * 1e-5;
            let history = ContactHistory {
                sliding: plane(s),
                rolling: plane(r),
                torsion: normal * (t * 1e-5),
                max_overlap,
                bonded,
            };
            (input, history)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Swapping i and j (normal -n, relative velocities and w_i - w_j negated, history
    /// reversed) gives the same normal force and energy and opposite tangential force and
    /// torque, bit for bit, and the reversed updated history.
    #[test]
    fn swapping_the_pair_is_equal_and_opposite(law in law(), (inp, hist) in input_and_history()) {
        let mut h1 = hist;
        let o1 = law.compute(&inp, &mut h1);
        let swapped = ContactInput {
            normal: -inp.normal,
            tangential_velocity: -inp.tangential_velocity,
            angular_velocity: -inp.angular_velocity,
            spring_velocity: -inp.spring_velocity,
            spring_angular_velocity: -inp.spring_angular_velocity,
            ..inp
        };
        let mut h2 = hist.reversed();
        let o2 = law.compute(&swapped, &mut h2);
        prop_assert_eq!(o1.normal_force, o2.normal_force);
        prop_assert_eq!(o1.tangential_force, -o2.tangential_force);
        prop_assert_eq!(o1.torque, -o2.torque);
        prop_assert_eq!(o1.elastic_energy, o2.elastic_energy);
        prop_assert_eq!(h1.reversed(), h2);
    }

    /// Over a random sequence of contact states the friction never exceeds its static caps:
    /// |f_t| <= mu_s |f_n|, the rolling torque <= mu_r 2R* |f_n|, the torsion torque
    /// <= mu_o 2R* |f_n|; springs stay in the tangent plane (torsion: along n); the returned
    /// energy is the energy of the updated state.
    #[test]
    fn coulomb_caps_are_never_exceeded(law in law(), steps in proptest::collection::vec(input_and_history(), 1..40)) {
        let law = law.with_adhesion(AdhesionModel::None);
        let mut h = ContactHistory::default();
        let (mu_s, mu_r, mu_o) = (
            match law.friction.tangential {
                TangentialModel::None => 0.0,
                TangentialModel::Sliding(s) => s.friction_coefficient_static,
                TangentialModel::Mindlin(m) => m.friction_coefficient_static,
            },
            law.friction.rolling.map_or(0.0, |r| r.friction_coefficient_static),
            law.friction.torsion.map_or(0.0, |t| t.friction_coefficient_static),
        );
        for (inp, _) in steps {
            let before = h;
            let out = law.compute(&inp, &mut h);
            let fnn = out.normal_force.abs();
            let tol = 1.0 + 1e-12;
            prop_assert!(out.tangential_force.length() <= mu_s * fnn * tol, "{} > {}", out.tangential_force.length(), mu_s * fnn);
            let n = inp.normal;
            let lever = 2.0 * inp.radius;
            let spin = n * out.torque.dot(n);
            let roll = out.torque - spin;
            // Splitting the torque into its parts along and off n rounds at the scale of the
            // operands it was summed from (spring and dashpot terms, each along n or off n to a
            // few ulps, which may nearly cancel): a torsion-only torque has an off-n residue of
            // order eps lever (k |s| + gamma lever |w|), not zero.
            let operands = |k: f64, g: f64, old: DVec3, new: DVec3| {
                lever * (k * (old.length() + new.length() + lever * inp.spring_angular_velocity.length() * inp.dt)
                    + g * lever * inp.angular_velocity.length())
            };
            let mut scale = out.torque.length();
            if let Some(t) = law.friction.torsion {
                scale += operands(t.stiffness, t.dissipation, before.torsion, h.torsion);
            }
            if let Some(r) = law.friction.rolling {
                scale += operands(r.stiffness, r.dissipation, before.rolling, h.rolling);
            }
            let split = 8.0 * f64::EPSILON * scale;
            prop_assert!(roll.length() <= mu_r * lever * fnn * tol + split, "roll {} > {} + {}", roll.length(), mu_r * lever * fnn, split);
            prop_assert!(spin.length() <= mu_o * lever * fnn * tol + split, "spin {} > {} + {}", spin.length(), mu_o * lever * fnn, split);
            prop_assert!(out.tangential_force.dot(n).abs() <= 1e-12 * out.tangential_force.length().max(1e-300));
            if out.normal_force != 0.0 {
                // Friction acted: the springs were carried into the current frame. Rounding is
                // relative to the operands of the last update (old spring plus increment), not
                // to the result, which can be much smaller when the two nearly cancel.
                let w = inp.angular_velocity.length() * lever * inp.dt;
                let scale = |old: DVec3, new: DVec3, rate: f64| old.length() + new.length() + rate;
                let vt = inp.tangential_velocity.length() * inp.dt;
                prop_assert!(h.sliding.dot(n).abs() <= 1e-12 * scale(before.sliding, h.sliding, vt));
                prop_assert!(h.rolling.dot(n).abs() <= 1e-12 * scale(before.rolling, h.rolling, w));
                prop_assert!(h.torsion.cross(n).length() <= 1e-12 * scale(before.torsion, h.torsion, w));
            }
            let e = law.elastic_energy_at(inp.overlap, inp.radius, &h);
            prop_assert!((out.elastic_energy - e).abs() <= 1e-12 * e.abs().max(1e-300), "{} vs {e}", out.elastic_energy);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// An elastic frictionless head-on collision never ends with more energy than it started
    /// with beyond velocity Verlet's bounded energy error, `(omega dt)^2 / 4` of the energy
    /// (omega: the largest contact frequency), whatever the phase of the contact onset.
    #[test]
    fn elastic_collisions_create_no_energy(
        hertz in any::<bool>(),
        steps in 20.0..200.0f64,
        phase in 0.0..1.0f64,
        r1 in 1e-4..1e-2f64,
        r2 in 1e-4..1e-2f64,
        v in 0.01..10.0f64,
        depth in 1e-3..0.1f64,
        half_step in any::<bool>(),
    ) {
        let rho = 2500.0;
        let (m1, m2) = (rho * 4.19 * r1.powi(3), rho * 4.19 * r2.powi(3));
        let m_star = m1 * m2 / (m1 + m2);
        let r_star = r1 * r2 / (r1 + r2);
        // Stiffness such that the maximum overlap is `depth` R* (physical overlaps only).
        let dmax = depth * r_star;
        let (law, tc, omega) = if hertz {
            let e_star = 15.0 * m_star * v * v / (16.0 * r_star.sqrt() * dmax.powf(2.5));
            let h = HertzViscoelastic::new(e_star, 0.0).unwrap();
            let c = h.collision(m_star, r_star, v).unwrap();
            let k_tan = 2.0 * e_star * (r_star * c.max_overlap).sqrt();
            (PairLaw::new(h.into()), c.time, (k_tan / m_star).sqrt())
        } else {
            let k = m_star * (v / dmax).powi(2);
            let l = LinearViscoelastic::new(k, 0.0).unwrap();
            (PairLaw::new(l.into()), l.collision_time(m_star).unwrap(), (k / m_star).sqrt())
        };
        let dt = tc / steps;
        let gap = (2.0 + phase) * dt * v;
        let a = Body::sphere(DVec3::new(-r1 - 0.5 * gap, 0.0, 0.0), r1, rho).with_velocity(DVec3::new(v * m2 / (m1 + m2), 0.0, 0.0));
        let b = Body::sphere(DVec3::new(r2 + 0.5 * gap, 0.0, 0.0), r2, rho).with_velocity(DVec3::new(-v * m1 / (m1 + m2), 0.0, 0.0));
        let mut c = Contact::new(a, Partner::Sphere(b), law, dt);
        if half_step {
            c = c.mercurydpm_scheme();
        }
        c.record = false;
        let e0 = c.kinetic_energy();
        prop_assert!(c.collide(100 * steps as usize));
        let e1 = c.kinetic_energy();
        let bound = (omega * dt).powi(2) / 4.0;
        prop_assert!(e1 <= e0 * (1.0 + bound), "energy grew by {:e} (bound {bound:e})", e1 / e0 - 1.0);
    }

    /// Total angular momentum of an isolated pair (orbital plus spin) is conserved through an
    /// oblique frictional collision with rolling and torsion resistance: the lever-arm torques
    /// and the pure torques balance exactly.
    #[test]
    fn isolated_pair_conserves_angular_momentum(
        hertz in any::<bool>(),
        r1 in 1e-3..5e-3f64,
        r2 in 1e-3..5e-3f64,
        rho2 in 1000.0..8000.0f64,
        offset in -0.8..0.8f64,
        v in vec3(),
        w1 in vec3(),
        w2 in vec3(),
        mu in 0.05..0.8f64,
    ) {
        let normal: NormalModel = if hertz {
            HertzViscoelastic::from_restitution(5e8, 0.7).unwrap().into()
        } else {
            LinearViscoelastic::new(2e3, 0.05).unwrap().into()
        };
        let tangential = if hertz {
            TangentialModel::Mindlin(MindlinFriction::new(2e8, 0.3, mu).unwrap())
        } else {
            TangentialModel::Sliding(SlidingFriction::new(600.0, 0.01, mu).unwrap())
        };
        let law = PairLaw::new(normal).with_friction(FrictionModel {
            tangential,
            rolling: Some(RollingFriction::new(300.0, 0.005, 0.3 * mu).unwrap()),
            torsion: Some(TorsionFriction::new(300.0, 0.005, 0.2 * mu).unwrap()),
        });
        let dt = 2e-7;
        let a = Body::sphere(DVec3::new(-r1 - 1e-5, offset * r2, 0.1 * offset * r1), r1, 2500.0)
            .with_velocity(DVec3::new(0.5, 0.0, 0.0) + v * 0.2)
            .with_spin(w1 * 300.0);
        let b = Body::sphere(DVec3::new(r2, 0.0, 0.0), r2, rho2).with_spin(w2 * 300.0);
        let mut c = Contact::new(a, Partner::Sphere(b), law, dt);
        c.record = false;
        let l0 = c.angular_momentum();
        let Partner::Sphere(bb) = c.b else { unreachable!() };
        let scale = (c.a.x.cross(c.a.v) * c.a.mass).length() + (c.a.w * c.a.inertia).length() + (bb.w * bb.inertia).length() + 1e-30;
        let mut touched = false;
        for _ in 0..20_000 {
            c.step();
            touched |= c.touching;
            if touched && !c.touching {
                break;
            }
        }
        let l1 = c.angular_momentum();
        prop_assert!((l1 - l0).length() <= 1e-11 * scale, "dL = {:e} of {scale:e}", (l1 - l0).length());
    }
}
