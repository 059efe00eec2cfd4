//! Closed-form and conservation checks of every law, each integrated with the rigid-body
//! integrator of `common` (the engine's default scheme). Run with `--nocapture` for the
//! table of measured errors.

mod common;

use std::f64::consts::PI;

use common::{Body, Contact, Partner, rel, report};
use glam::DVec3;
use mercury_check::{nan_max, nan_min};
use mercury_contact::{
    AdhesionModel, ContactHistory, ContactInput, HertzViscoelastic, LinearAdhesion, LinearPlasticViscoelastic,
    LinearViscoelastic, PairLaw, Species,
};

const RHO: f64 = 2500.0;
const G: f64 = 9.81;

/// Two equal spheres of radius `r` colliding head on at relative speed `v`, touching after
/// `phase` steps.
fn head_on(law: PairLaw, r: f64, v: f64, dt: f64, phase: f64) -> Contact {
    let gap = phase * dt * v;
    let a = Body::sphere(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r, RHO).with_velocity(DVec3::new(0.5 * v, 0.0, 0.0));
    let b = Body::sphere(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r, RHO).with_velocity(DVec3::new(-0.5 * v, 0.0, 0.0));
    let mut c = Contact::new(a, Partner::Sphere(b), law, dt);
    assert!(c.collide(1_000_000), "the collision did not end");
    c
}

fn relative_speed(c: &Contact) -> f64 {
    let Partner::Sphere(b) = &c.b else { unreachable!() };
    (b.v - c.a.v).x
}

fn sphere_mass(r: f64) -> f64 {
    RHO * 4.0 / 3.0 * PI * r.powi(3)
}

/// Linear spring-dashpot: contact time, restitution and maximum overlap against Luding's
/// closed forms (contact-verification.md 2.1) at dt = t_c/50, for several onset phases.
#[test]
fn linear_law_closed_forms() {
    let r = 1e-3;
    let m_star = 0.5 * sphere_mass(r);
    for e in [1.0, 0.8, 0.5] {
        let law = LinearViscoelastic::for_reduced_mass(1e-4, e, m_star).unwrap();
        let (tc, dmax) = (law.collision_time(m_star).unwrap(), law.max_overlap(0.2, m_star).unwrap());
        let (mut w_tc, mut w_e, mut w_d) = (0.0f64, 0.0f64, 0.0f64);
        for phase in [2.0, 2.25, 2.5, 2.75] {
            let c = head_on(PairLaw::new(law.into()), r, 0.2, tc / 50.0, phase);
            w_tc = nan_max(w_tc, rel(c.contact_time(), tc));
            w_e = nan_max(w_e, rel(relative_speed(&c) / 0.2, e));
            w_d = nan_max(w_d, rel(c.max_overlap(), dmax));
        }
        report(&format!("linear e={e}: t_c"), tc, tc * (1.0 + w_tc), w_tc, 2e-3);
        report(&format!("linear e={e}: restitution"), e, e * (1.0 + w_e), w_e, 2e-3);
        report(&format!("linear e={e}: delta_max"), dmax, dmax * (1.0 + w_d), w_d, 2e-3);
    }
}

/// Damped Hertz (with and without tension): restitution, contact time, maximum overlap and
/// force against the numerically exact dimensionless collision, at dt = t_c/200.
#[test]
fn damped_hertz_against_the_dimensionless_solution() {
    let r = 1e-3;
    let m_star = 0.5 * sphere_mass(r);
    for (name, h) in [
        ("tension", HertzViscoelastic::from_restitution(1e9, 0.5).unwrap()),
        ("no tension", HertzViscoelastic::from_restitution_without_tension(1e9, 0.5).unwrap()),
    ] {
        let exact = h.collision(m_star, 0.5 * r, 1.0).unwrap();
        let c = head_on(PairLaw::new(h.into()), r, 1.0, exact.time / 200.0, 2.37);
        let e = relative_speed(&c);
        report(&format!("Hertz e=0.5 {name}: restitution"), 0.5, e, (e - 0.5).abs(), 1e-3);
        report(
            &format!("Hertz e=0.5 {name}: t_c"),
            exact.time,
            c.contact_time(),
            rel(c.contact_time(), exact.time),
            1e-2,
        );
        report(
            &format!("Hertz e=0.5 {name}: delta_max"),
            exact.max_overlap,
            c.max_overlap(),
            rel(c.max_overlap(), exact.max_overlap),
            5e-3,
        );
        report(
            &format!("Hertz e=0.5 {name}: F_max"),
            exact.max_force,
            c.max_normal_force(),
            rel(c.max_normal_force(), exact.max_force),
            5e-3,
        );
    }
}

/// A sphere resting on a plane, in equilibrium under gravity, with the law `law`.
fn resting_sphere(law: PairLaw, r: f64, k: f64, v: DVec3, w: DVec3, dt: f64) -> Contact {
    let m = sphere_mass(r);
    let z = r - m * G / k;
    let a = Body::sphere(DVec3::new(0.0, 0.0, z), r, RHO).with_velocity(v).with_spin(w);
    let mut c = Contact::new(a, Partner::Wall, law, dt).with_gravity(DVec3::new(0.0, 0.0, -G));
    c.record = false;
    c
}

/// A sphere sliding on a plane decelerates at mu g and rolls from v = v0/(1 + I/(m a^2)),
/// 5/7 v0 for a = r (here a = r - delta/2, the engine's lever arm).
#[test]
fn sliding_turns_into_rolling_at_five_sevenths() {
    let (r, k, mu, v0) = (5e-3, 1e5, 0.3, 0.5);
    let m = sphere_mass(r);
    let law = Species::linear(RHO, k, 2.0 * 0.3 * (k * m).sqrt())
        .unwrap()
        .with_sliding_friction(mercury_contact::Friction {
            stiffness: 2.0 / 7.0 * k,
            dissipation: 2.0 * 0.2 * (2.0 / 7.0 * k * m / 3.5).sqrt(),
            coefficient: mu,
        })
        .unwrap()
        .pair_law();
    let dt = 1e-6;
    let mut c = resting_sphere(law, r, k, DVec3::new(v0, 0.0, 0.0), DVec3::ZERO, dt);
    let t_roll = 2.0 * v0 / (7.0 * mu * G);
    let half = (0.5 * t_roll / dt) as usize;
    for _ in 0..half {
        c.step();
    }
    let v_half = v0 - mu * G * c.t;
    report("sliding: v(t_roll/2) = v0 - mu g t", v_half, c.a.v.x, rel(c.a.v.x, v_half), 1e-4);
    while c.t < 4.0 * t_roll {
        c.step();
    }
    let a = r - 0.5 * (m * G / k);
    let expect = v0 / (1.0 + c.a.inertia / (m * a * a));
    report("sliding -> rolling: v_final (5/7 v0 for a = r)", expect, c.a.v.x, rel(c.a.v.x, expect), 1e-4);
    report(
        "rolling: contact-point slip / v",
        0.0,
        c.contact_point_velocity().x / expect,
        (c.contact_point_velocity().x / expect).abs(),
        1e-4,
    );
}

/// A rolling sphere with rolling resistance decelerates at `M / (I + m a^2)` with the torque
/// cap `M = mu_r 2R* m g` (2R* = 2r against a wall) and stops; it then stays at rest.
#[test]
fn rolling_friction_stops_a_rolling_sphere() {
    let (r, k, mu, mu_r, v0) = (5e-3, 1e5, 0.5, 0.05, 0.1);
    let m = sphere_mass(r);
    let law = Species::linear(RHO, k, 2.0 * 0.3 * (k * m).sqrt())
        .unwrap()
        .with_sliding_friction(mercury_contact::Friction {
            stiffness: 2.0 / 7.0 * k,
            dissipation: 2.0 * 0.3 * (2.0 / 7.0 * k * m / 3.5).sqrt(),
            coefficient: mu,
        })
        .unwrap()
        .with_rolling_friction(mercury_contact::Friction {
            stiffness: 2.0 / 7.0 * k,
            dissipation: 2.0 * 0.3 * (2.0 / 7.0 * k * m / 10.0).sqrt(),
            coefficient: mu_r,
        })
        .unwrap()
        .pair_law();
    let dt = 1e-6;
    let a = r - 0.5 * m * G / k;
    let mut c = resting_sphere(law, r, k, DVec3::new(v0, 0.0, 0.0), DVec3::new(0.0, v0 / a, 0.0), dt);
    let torque = mu_r * 2.0 * r * m * G;
    let t_stop = (v0 / a) * (c.a.inertia + m * a * a) / torque;
    while c.a.w.y > 0.0 && c.t < 2.0 * t_stop {
        c.step();
    }
    report("rolling friction: stopping time", t_stop, c.t, rel(c.t, t_stop), 5e-3);
    while c.t < 1.5 * t_stop {
        c.step();
    }
    let v_end = c.a.v.length();
    report("rolling friction: |v| / v0 after stopping", 0.0, v_end / v0, v_end / v0, 1e-3);
}

/// A sphere spinning about the normal on a plane is stopped by torsion resistance: torque cap
/// `mu_o 2R* m g`, so `t_stop = I w0 / (2 r mu_o m g)`.
#[test]
fn torsion_friction_stops_a_spinning_sphere() {
    let (r, k, mu_o, w0) = (5e-3, 1e5, 0.05, 20.0);
    let m = sphere_mass(r);
    let law = Species::linear(RHO, k, 2.0 * 0.3 * (k * m).sqrt())
        .unwrap()
        .with_torsion_friction(mercury_contact::Friction {
            stiffness: 2.0 / 7.0 * k,
            dissipation: 2.0 * 0.3 * (2.0 / 7.0 * k * m / 10.0).sqrt(),
            coefficient: mu_o,
        })
        .unwrap()
        .pair_law();
    let dt = 1e-6;
    let mut c = resting_sphere(law, r, k, DVec3::ZERO, DVec3::new(0.0, 0.0, w0), dt);
    let t_stop = c.a.inertia * w0 / (2.0 * r * mu_o * m * G);
    while c.a.w.z > 0.0 && c.t < 2.0 * t_stop {
        c.step();
    }
    report("torsion friction: stopping time", t_stop, c.t, rel(c.t, t_stop), 5e-3);
}

/// A sphere at rest on a plane, given a small tangential kick that the static friction holds:
/// the tangential spring oscillates without dissipation, and kinetic + gravitational + elastic
/// energy (normal and tangential springs) is conserved within velocity Verlet's bounded error,
/// `(w dt)^2/4` of the largest spring energy (+5 %); a spring advanced with the predicted
/// instead of the half-step velocity would lose `pi w dt` of its energy per period (0.55 %).
/// At its peak the spring holds the kick energy of the contact point's effective mass
/// `m_eff = (1/m + a^2/I)^-1` (2m/7 for a = r; the lever is a = r - delta/2), within 1e-4 (the
/// sampled peak and Verlet's amplitude error are below 1e-5).
#[test]
fn tangential_spring_energy_is_part_of_the_elastic_energy() {
    let (r, k) = (5e-3, 1e5);
    let m = sphere_mass(r);
    let kt = 2.0 / 7.0 * k;
    let law = Species::linear(RHO, k, 0.0)
        .unwrap()
        .with_sliding_friction(mercury_contact::Friction { stiffness: kt, dissipation: 0.0, coefficient: 0.8 })
        .unwrap()
        .pair_law();
    let dt = 2e-7;
    let mut c = resting_sphere(law, r, k, DVec3::new(1e-4, 0.0, 0.0), DVec3::ZERO, dt);
    let energy = |c: &Contact, h: &ContactHistory| {
        let (overlap, _) = c.geometry();
        c.kinetic_energy() + c.potential_energy() + c.law.elastic_energy_at(overlap, r, h)
    };
    let e0 = energy(&c, &c.history);
    let (mut drift, mut tangential) = (0.0f64, 0.0f64);
    for _ in 0..20_000 {
        c.step();
        drift = nan_max(drift, (energy(&c, &c.history) - e0).abs());
        tangential = nan_max(tangential, 0.5 * kt * c.history.sliding.length_squared());
    }
    let kick = 0.5 * m * 1e-8;
    let a = r - 0.5 * m * G / k;
    let m_eff = 1.0 / (1.0 / m + a * a / c.a.inertia);
    let w_dt = (kt / m_eff).sqrt() * dt;
    let bound = 1.05 * w_dt * w_dt / 4.0 * (m_eff / m);
    report("sticking spring: max |E - E0| / kick energy", 0.0, drift / kick, drift / kick, bound);
    report(
        "sticking spring: peak tangential spring energy / kick energy",
        m_eff / m,
        tangential / kick,
        rel(tangential / kick, m_eff / m),
        1e-4,
    );
}

/// Adhesion: a reversible pair passes through with its kinetic energy unchanged; an
/// irreversible one loses the bond energy `f_max^2 / (2 k_a)` (MercuryDPM's AdhesiveForceUnitTest).
#[test]
fn adhesion_energy_balance() {
    let (r, k, v) = (1e-3, 1e3, 0.2);
    let m_star = 0.5 * sphere_mass(r);
    let elastic = LinearViscoelastic::new(k, 0.0).unwrap();
    let tc = elastic.collision_time(m_star).unwrap();
    let (fa, ka) = (1e-3, 50.0);
    let bond = fa * fa / (2.0 * ka);
    let ke0 = 0.5 * m_star * v * v;
    assert!(ke0 > 5.0 * bond);
    for (name, adhesion, loss) in [
        ("reversible", AdhesionModel::Reversible(LinearAdhesion::new(fa, ka).unwrap()), 0.0),
        ("irreversible", AdhesionModel::Irreversible(LinearAdhesion::new(fa, ka).unwrap()), bond),
    ] {
        let law = PairLaw::new(elastic.into()).with_adhesion(adhesion);
        // Start beyond the reach.
        let gap = 2.0 * fa / ka + 2.37 * (tc / 100.0) * v;
        let a = Body::sphere(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r, RHO).with_velocity(DVec3::new(0.5 * v, 0.0, 0.0));
        let b = Body::sphere(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r, RHO).with_velocity(DVec3::new(-0.5 * v, 0.0, 0.0));
        let mut c = Contact::new(a, Partner::Sphere(b), law, tc / 100.0);
        c.record = false;
        assert!(c.collide(1_000_000));
        let ke1 = 0.5 * m_star * relative_speed(&c).powi(2);
        report(
            &format!("adhesion {name}: (KE0 - KE1) / bond energy"),
            loss / bond,
            (ke0 - ke1) / bond,
            ((ke0 - ke1) - loss).abs() / bond,
            1e-2,
        );
    }
}

/// JKR: the largest tensile force of a Hertz + JKR pair is exactly the pull-off force
/// `(3/2) pi w R*`, reached at touching.
#[test]
fn jkr_pull_off_force() {
    let (w, reach, r) = (0.05, 1e-6, 2e-3);
    let law = Species::hertz(RHO, 1e9, 0.3, 1.0)
        .unwrap()
        .with_jkr_adhesion(mercury_contact::Jkr { surface_energy: w, reach })
        .unwrap()
        .pair_law();
    let mut worst = 0.0f64;
    for i in 0..=4000 {
        let overlap = -2e-6 + i as f64 * 1e-9;
        let inp = ContactInput {
            overlap,
            normal: DVec3::Z,
            normal_velocity: 0.0,
            tangential_velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            spring_velocity: DVec3::ZERO,
            spring_angular_velocity: DVec3::ZERO,
            radius: r,
            mass: 1e-5,
            dt: 1e-7,
            window: true,
        };
        worst = nan_min(worst, law.compute(&inp, &mut ContactHistory::default()).normal_force);
    }
    let fpo = 1.5 * PI * w * r;
    report("JKR: max tensile force / (3/2 pi w R*)", 1.0, -worst / fpo, (-worst / fpo - 1.0).abs(), 1e-15);
    assert_eq!(law.range(), reach);
}

/// Luding's plastic law without dissipation or cohesion: restitution `sqrt(k1/k2(delta_max))`
/// below delta* and the fluid-branch closed form above; Walton-Braun: `sqrt(k1/k2)` and the
/// contact time `pi/2 (1/w1 + 1/w2)`.
#[test]
fn plastic_laws_closed_forms() {
    let r = 1e-3;
    let m_star = 0.5 * sphere_mass(r);
    let (k1, k2) = (1e3, 5e3);
    let luding = LinearPlasticViscoelastic::new(k1, k2, 0.0, 0.05, 0.0).unwrap();
    let ds = luding.fluid_overlap(0.5 * r);
    let v_star = ds * (k1 / m_star).sqrt();
    let dt = PI * (m_star / k2).sqrt() / 100.0;
    for (name, v) in [("below delta*", 0.5 * v_star), ("fluid branch", 2.0 * v_star)] {
        let expect = luding.restitution_at(m_star, 0.5 * r, v).unwrap();
        let c = head_on(PairLaw::new(luding.into()), r, v, dt, 2.37);
        let e = relative_speed(&c) / v;
        report(&format!("Luding {name}: restitution"), expect, e, rel(e, expect), 5e-3);
    }
    let wb = LinearPlasticViscoelastic::walton_braun(k1, k2, 0.0, 1.0, 0.0).unwrap();
    let c = head_on(PairLaw::new(wb.into()), r, 0.1, dt, 2.37);
    let e = relative_speed(&c) / 0.1;
    report("Walton-Braun: restitution sqrt(k1/k2)", (k1 / k2).sqrt(), e, rel(e, (k1 / k2).sqrt()), 5e-3);
    // Repulsive phase: from touching to the force-free overlap (the force is zero after).
    let s = &c.samples;
    let first = s.iter().position(|p| p.out.normal_force != 0.0).unwrap();
    let last = s.iter().rposition(|p| p.out.normal_force != 0.0).unwrap();
    let t_rep = s[last].t - s[first].t + dt;
    let tc = wb.collision_time(m_star).unwrap();
    report("Walton-Braun: repulsive time", tc, t_rep, rel(t_rep, tc), 2e-2);
}

/// Cohesion (Walton-Braun, no dissipation): the pair separates with the energy released along
/// the unloading branch `k2 (s - delta_0)` down to where it meets the cohesive branch
/// `-kc s` at `delta_c = (k2 - k1) delta_max / (k2 + kc)`, minus the cohesive work:
/// `E_out = k2 (delta_max - delta_0)^2/2 - k2 (delta_0 - delta_c)^2/2 - kc delta_c^2/2`, or is
/// captured when that is negative (independent of the speed). Luding's law with cohesion and
/// dissipation: 0 < e < 1.
#[test]
fn cohesion_closed_forms() {
    let r = 1e-3;
    let m_star = 0.5 * sphere_mass(r);
    let (k1, k2, v) = (1e3, 5e3, 0.05);
    let dt = PI * (m_star / k2).sqrt() / 200.0;
    let dmax = v * (m_star / k1).sqrt();
    for kc in [200.0, 1e3] {
        let law = LinearPlasticViscoelastic::walton_braun(k1, k2, kc, 1.0, 0.0).unwrap();
        let d0 = (1.0 - k1 / k2) * dmax;
        let dc = (k2 - k1) * dmax / (k2 + kc);
        let e_out = 0.5 * k2 * (dmax - d0).powi(2) - 0.5 * k2 * (d0 - dc).powi(2) - 0.5 * kc * dc * dc;
        let gap = 2.37 * dt * v;
        let a = Body::sphere(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r, RHO).with_velocity(DVec3::new(0.5 * v, 0.0, 0.0));
        let b = Body::sphere(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r, RHO).with_velocity(DVec3::new(-0.5 * v, 0.0, 0.0));
        let mut c = Contact::new(a, Partner::Sphere(b), PairLaw::new(law.into()), dt);
        c.record = false;
        let separated = c.collide(200_000);
        if e_out > 0.0 {
            assert!(separated, "kc = {kc}: expected to separate");
            let expect = (e_out / (0.5 * m_star * v * v)).sqrt();
            let e = relative_speed(&c) / v;
            report(&format!("Walton-Braun kc={kc}: restitution with cohesion"), expect, e, rel(e, expect), 1e-2);
        } else {
            let measured = f64::from(u8::from(separated));
            report(&format!("Walton-Braun kc={kc}: captured (E_out < 0)"), 0.0, measured, measured, 0.0);
        }
    }
    let luding = LinearPlasticViscoelastic::new(k1, k2, 1e3, 0.05, 1e-4).unwrap();
    let fast = head_on(PairLaw::new(luding.into()), r, 0.3, dt, 2.37);
    let e = relative_speed(&fast) / 0.3;
    report("Luding cohesive + dissipative: 0 < e < 1", 0.5, e, if e > 0.0 && e < 1.0 { 0.0 } else { 1.0 }, 0.0);
}
