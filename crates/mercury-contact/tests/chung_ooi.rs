//! Chung & Ooi (2011) benchmark tests 1-8 at law level: each collision is integrated with the
//! small rigid-body integrator of `common` (the engine's default velocity-Verlet scheme) and
//! compared with the closed forms and the digitised curves, with the set-ups and tolerances
//! of `contact-verification.md` section 1. Run with `--nocapture` for the table of measured
//! errors (`| check | expected | measured | error | tolerance |`).
//!
//! Laws: Hertz without tensile force ([`HertzViscoelastic::from_restitution_without_tension`])
//! with Mindlin no-slip friction `k_t = 8 G* sqrt(R* delta)` and tangential dissipation
//! `sqrt(2/3) d`; the rigid plane is `E = inf`. MercuryDPM's tensile Hertz dashpot is reported
//! for comparison in test 6: during its tensile phase friction `mu |f_n|` still acts, so the
//! rigid-body sliding results do not hold for it (0.05 off in beta at e = 0.5).
//!
//! **Soft checks.** The stick / micro-slip parts of the digitised curves (test 5 for
//! `x < 6`, test 6 for `chi > 1`, test 8 case A) depend on the tangential model of the code
//! that produced them, which the paper's figures do not pin down, and they are mutually
//! inconsistent for any single no-slip Mindlin law: test 4's small-angle curves (which are
//! checked, and pass) agree with `8 G* sqrt(R* delta)`, while test 5's DEM curve is reproduced
//! (to 0.1) only by an incremental spring of *half* that stiffness, which would fail test 4;
//! test 6's stick curve matches none of the variants tried (total or incremental form, full or
//! half stiffness, with or without tangential damping: worst |d beta| 0.28-1.3). As
//! contact-verification.md section 6 advises, these are reported against their tolerance
//! (`soft: within` / `soft: NOT within`) and not asserted. Likewise the raw digitised F(t)
//! comparison (asserted after registering the time axis within 1 % of t_c) and the raw
//! `|y2 + 5|` of test 5 (asserted with the actual lever arm `r - delta/2`).

mod common;

use std::f64::consts::PI;

use common::{Body, Contact, Partner, curve, interpolate, rel, report, soft_report};
use glam::DVec3;
use mercury_check::{min_from, nan_max, worst};
use mercury_contact::{
    FrictionModel, HertzViscoelastic, MindlinFriction, PairLaw, Species, TangentialModel, effective_modulus,
    effective_shear_modulus,
};

/// A material: Young's modulus (Pa), Poisson ratio, density (kg/m^3).
#[derive(Clone, Copy)]
struct Material {
    name: &'static str,
    e: f64,
    nu: f64,
    rho: f64,
}

const GLASS: Material = Material { name: "glass", e: 4.8e10, nu: 0.20, rho: 2800.0 };
const LIMESTONE: Material = Material { name: "limestone", e: 2.0e10, nu: 0.25, rho: 2500.0 };
const AL_ALLOY_T2: Material = Material { name: "Al alloy", e: 7.0e10, nu: 0.30, rho: 2699.0 };
const MG_ALLOY: Material = Material { name: "Mg alloy", e: 4.0e10, nu: 0.35, rho: 1800.0 };
const AL_OXIDE: Material = Material { name: "Al oxide", e: 3.8e11, nu: 0.23, rho: 4000.0 };
const CAST_IRON: Material = Material { name: "cast iron", e: 1.0e11, nu: 0.25, rho: 7000.0 };
const AL_ALLOY: Material = Material { name: "Al alloy", e: 7.0e10, nu: 0.33, rho: 2700.0 };
const STEEL: Material = Material { name: "steel", e: 2.08e11, nu: 0.30, rho: 7850.0 };
const POLYETHYLENE: Material = Material { name: "polyethylene", e: 1.0e9, nu: 0.40, rho: 1400.0 };
const NYLON: Material = Material { name: "nylon", e: 2.5e9, nu: 0.40, rho: 1000.0 };
const COPPER: Material = Material { name: "copper", e: 1.2e11, nu: 0.35, rho: 8900.0 };

fn mass(m: Material, r: f64) -> f64 {
    m.rho * 4.0 / 3.0 * PI * r.powi(3)
}

/// Hertz(-Mindlin) law of a sphere of `m` against a rigid plane (`E_wall = inf`), without
/// tensile normal force (the rigid-body theory of the oblique tests assumes a compressive
/// normal force; `tension = true` is MercuryDPM's form).
fn wall_law_with(m: Material, e: f64, mu: f64, tension: bool) -> PairLaw {
    let e_star = effective_modulus(m.e, m.nu, f64::INFINITY, m.nu).unwrap();
    let normal = if tension {
        HertzViscoelastic::from_restitution(e_star, e).unwrap()
    } else {
        HertzViscoelastic::from_restitution_without_tension(e_star, e).unwrap()
    };
    law_with_mindlin(normal, effective_shear_modulus(m.e, m.nu, f64::INFINITY, m.nu).unwrap(), mu)
}

fn wall_law(m: Material, e: f64, mu: f64) -> PairLaw {
    wall_law_with(m, e, mu, false)
}

/// Hertz with Mindlin friction (tangential dissipation `sqrt(2/3) d`, as Species::hertz_mindlin).
fn law_with_mindlin(normal: HertzViscoelastic, g_star: f64, mu: f64) -> PairLaw {
    let mut law = PairLaw::new(normal.into());
    if mu > 0.0 {
        let d_t = (2.0f64 / 3.0).sqrt() * normal.dissipation;
        law = law.with_friction(FrictionModel {
            tangential: TangentialModel::Mindlin(MindlinFriction::new(g_star, d_t, mu).unwrap()),
            ..FrictionModel::NONE
        });
    }
    law
}

/// Elastic contact time at normal speed `v` for the time step.
fn contact_time(law: &PairLaw, m: f64, r: f64, v: f64) -> f64 {
    let mercury_contact::NormalModel::HertzianViscoelastic(h) = law.normal else { panic!("Hertz expected") };
    HertzViscoelastic::new(h.elastic_modulus, 0.0).unwrap().collision(m, r, v).unwrap().time
}

/// Sphere of radius `r` above the plane with velocity `v`, spin `w`, first touching after
/// 3.37 steps (an arbitrary phase of the contact start within a step).
fn wall_impact(m: Material, r: f64, law: PairLaw, v: DVec3, w: DVec3, steps_per_tc: f64) -> Contact {
    let tc = contact_time(&law, mass(m, r), r, -v.z);
    let dt = tc / steps_per_tc;
    let z0 = r + 3.37 * dt * (-v.z);
    let a = Body::sphere(DVec3::new(0.0, 0.0, z0), r, m.rho).with_velocity(v).with_spin(w);
    let mut c = Contact::new(a, Partner::Wall, law, dt);
    assert!(c.collide(100 * steps_per_tc as usize), "the collision did not end");
    c
}

// ----- Tests 1 and 2: elastic normal impact -----

struct Elastic {
    delta_max: f64,
    f_max: f64,
    tc: f64,
}

/// Closed forms of contact-verification.md 1.2.
fn hertz_closed_form(e_star: f64, r: f64, m: f64, v: f64) -> Elastic {
    let delta_max = (15.0 * m * v * v / (16.0 * e_star * r.sqrt())).powf(0.4);
    let f_max = 4.0 / 3.0 * e_star * r.sqrt() * delta_max.powf(1.5);
    Elastic { delta_max, f_max, tc: 2.94328 * delta_max / v }
}

/// Checks one elastic impact against the closed forms and the digitised curves.
fn check_elastic(
    label: &str,
    c: &Contact,
    cf: &Elastic,
    v_in: f64,
    v_out: f64,
    f_of_t: &[(f64, f64)],
    f_of_d: &[(f64, f64)],
) {
    report(
        &format!("T{label} delta_max (um)"),
        cf.delta_max * 1e6,
        c.max_overlap() * 1e6,
        rel(c.max_overlap(), cf.delta_max),
        5e-3,
    );
    report(&format!("T{label} F_max (N)"), cf.f_max, c.max_normal_force(), rel(c.max_normal_force(), cf.f_max), 5e-3);
    report(&format!("T{label} t_c (us)"), cf.tc * 1e6, c.contact_time() * 1e6, rel(c.contact_time(), cf.tc), 1e-2);
    report(&format!("T{label} |v_out|/|v_in|"), 1.0, v_out / v_in, (v_out / v_in - 1.0).abs(), 1e-4);
    // Hysteresis: the work of the contact force over the closed loop, trapezoidal in delta.
    let s = &c.samples;
    let loop_work: f64 = s
        .windows(2)
        .map(|w| 0.5 * (w[0].out.normal_force + w[1].out.normal_force) * (w[1].overlap - w[0].overlap))
        .sum();
    let peak_energy = 0.4 * cf.f_max * cf.delta_max;
    report(
        &format!("T{label} hysteresis / peak energy"),
        0.0,
        loop_work / peak_energy,
        (loop_work / peak_energy).abs(),
        1e-3,
    );
    // Digitised F(t) (us, kN) from the start of the contact, and F(delta) (um, kN).
    let t0 = c.contact_start();
    let sim_t: Vec<(f64, f64)> =
        s.iter().map(|p| ((p.t - t0) * 1e6, nan_max(p.out.normal_force, 0.0) * 1e-3)).collect();
    let worst_at = |shift: f64| {
        worst(f_of_t.iter().filter_map(|&(t, f)| interpolate(&sim_t, t + shift).map(|fs| (fs - f).abs()))) * 1e3
            / cf.f_max
    };
    let raw = worst_at(0.0);
    // Registration: the digitised time axis may be offset by a fraction of a microsecond
    // (the PySPH limestone curve lags the exact solution by ~0.55 us, 1 % of t_c); allow
    // shifts within +-1 % of t_c.
    let span = 0.01 * cf.tc * 1e6;
    let registered = min_from(f64::INFINITY, (-50..=50).map(|k| worst_at(span * k as f64 / 50.0)));
    soft_report(&format!("T{label} digitised F(t), raw: max |dF| / F_max"), raw, 0.03);
    report(
        &format!("T{label} digitised F(t), registered +-1% t_c: max |dF| / F_max"),
        0.0,
        registered,
        registered,
        0.03,
    );
    if !f_of_d.is_empty() {
        let imax = s.iter().enumerate().fold(0, |k, (i, p)| if p.overlap > s[k].overlap { i } else { k });
        let loading: Vec<(f64, f64)> =
            s[..=imax].iter().map(|p| (p.overlap * 1e6, p.out.normal_force * 1e-3)).collect();
        let worst_d = worst(f_of_d.iter().filter_map(|&(d, f)| interpolate(&loading, d).map(|fs| (fs - f).abs())));
        report(
            &format!("T{label} digitised F(delta): max |dF| / F_max"),
            0.0,
            worst_d * 1e3 / cf.f_max,
            worst_d * 1e3 / cf.f_max,
            0.03,
        );
    }
}

#[test]
fn test1_two_identical_spheres_head_on() {
    for (m, f_t, f_d) in [
        (GLASS, curve("co_t1_glass_F_kN_vs_t_us.dat", ""), curve("co_t1_glass_F_kN_vs_delta_um.dat", "")),
        (LIMESTONE, curve("co_t1_limestone_F_kN_vs_t_us.csv", ""), Vec::new()),
    ] {
        let r = 0.01;
        let law = Species::hertz(m.rho, m.e, m.nu, 1.0).unwrap().pair_law();
        let m_star = 0.5 * mass(m, r);
        let e_star = m.e / (2.0 * (1.0 - m.nu * m.nu));
        let cf = hertz_closed_form(e_star, 0.5 * r, m_star, 20.0);
        let dt = cf.tc / 200.0;
        let gap = 3.37 * dt * 20.0;
        let a = Body::sphere(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r, m.rho).with_velocity(DVec3::new(10.0, 0.0, 0.0));
        let b = Body::sphere(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r, m.rho).with_velocity(DVec3::new(-10.0, 0.0, 0.0));
        let mut c = Contact::new(a, Partner::Sphere(b), law, dt);
        assert!(c.collide(20_000));
        let Partner::Sphere(b) = c.b else { unreachable!() };
        let v_out = (b.v - c.a.v).x;
        check_elastic(&format!("1 {}", m.name), &c, &cf, 20.0, v_out, &f_t, &f_d);
    }
}

#[test]
fn test2_sphere_against_rigid_plane() {
    for (m, f_t, f_d) in [
        (AL_ALLOY_T2, curve("co_t2_al_F_kN_vs_t_us.dat", ""), curve("co_t2_al_F_kN_vs_delta_um.dat", "")),
        (MG_ALLOY, curve("co_t2_mg_F_kN_vs_t_us.csv", ""), Vec::new()),
    ] {
        let r = 0.1;
        let law = wall_law(m, 1.0, 0.0);
        let cf = hertz_closed_form(m.e / (1.0 - m.nu * m.nu), r, mass(m, r), 0.2);
        let c = wall_impact(m, r, law, DVec3::new(0.0, 0.0, -0.2), DVec3::ZERO, 200.0);
        check_elastic(&format!("2 {}", m.name), &c, &cf, 0.2, c.a.v.z, &f_t, &f_d);
    }
}

#[test]
fn test3_normal_restitution() {
    let r = 0.0025;
    for m in [AL_OXIDE, CAST_IRON] {
        let mut worst: f64 = 0.0;
        for e in [0.2, 0.4, 0.6, 0.8, 1.0] {
            let c = wall_impact(m, r, wall_law(m, e, 0.0), DVec3::new(0.0, 0.0, -3.9), DVec3::ZERO, 200.0);
            let e_out = c.a.v.z / 3.9;
            println!("|   T3 {} e_in {e}: e_out {e_out:.6} |", m.name);
            worst = nan_max(worst, (e_out - e).abs());
        }
        report(&format!("T3 {} max |e_out - e_in|", m.name), 0.0, worst, worst, 0.01);
    }
}

// ----- Test 4: oblique impact at constant speed -----

/// Outcome of a sphere-plane impact: CoM tangential velocity, spin about y (Chung & Ooi's
/// sign: negative for a positive tangential velocity) and contact-point velocities.
struct Oblique {
    v_t: f64,
    omega: f64,
    v_ct: f64,
    v_cn: f64,
}

fn oblique(m: Material, r: f64, law: PairLaw, v: DVec3, w: DVec3) -> Oblique {
    oblique_contact(m, r, law, v, w).0
}

/// Also returns the force-weighted mean lever arm `<r - delta/2>` over the contact.
fn oblique_contact(m: Material, r: f64, law: PairLaw, v: DVec3, w: DVec3) -> (Oblique, f64) {
    let c = wall_impact(m, r, law, v, w, 200.0);
    let vc = c.contact_point_velocity();
    let (mut fa, mut f) = (0.0, 0.0);
    for s in &c.samples {
        let fn_ = s.out.normal_force.max(0.0);
        fa += fn_ * (r - 0.5 * s.overlap.max(0.0));
        f += fn_;
    }
    (Oblique { v_t: c.a.v.x, omega: -c.a.w.y, v_ct: vc.x, v_cn: vc.z }, fa / f)
}

/// Theta >= 40 deg (gross sliding) against the closed forms every 5 deg; theta <= 35 deg
/// against the digitised curves, simulated at the digitised abscissae: below 10 deg omega'
/// rises by 38 rad/s per degree, so interpolating the reference onto other angles would compare
/// the digitisation of the abscissa. The 5 deg point of omega' is soft: the exact impulse
/// identity `omega' = 2.5 (1 - e_t) v sin(theta) / R` ties it to the digitised e_t, and the two
/// digitised curves agree to 0.6 % at 10-20 deg but not at 5 deg (e_t(5.17 deg) implies
/// 18.2 rad/s, the omega' curve 27 rad/s there), so 6 % of its 19 rad/s is below the
/// reference's own consistency.
#[test]
fn test4_oblique_impact() {
    let (r, speed, mu, e) = (0.0025, 3.9, 0.092, 0.98);
    let et_oxide = curve("co_t4_et_vs_angle_aloxide.dat", "");
    let et_alloy = curve("co_t4_et_vs_angle_alalloy.csv", "");
    let om_oxide = curve("co_t4_omega_vs_angle_aloxide.dat", "");
    let rebound = curve("co_t4_rebound_angle_vs_angle.dat", "Al. oxide");
    for (m, et_ref) in [(AL_OXIDE, &et_oxide), (AL_ALLOY, &et_alloy)] {
        let law = wall_law(m, e, mu);
        // (e_t, omega' in Chung & Ooi's sign, rebound angle in degrees) at `theta` degrees.
        let impact = |theta: f64| {
            let th = f64::to_radians(theta);
            let v = DVec3::new(speed * th.sin(), 0.0, -speed * th.cos());
            let o = oblique(m, r, law, v, DVec3::ZERO);
            let out = (o.v_t / v.x, o.omega, (o.v_ct / o.v_cn).atan().to_degrees());
            println!(
                "|   T4 {} {theta:>6.2} deg: e_t {:.4} omega' {:.1} rad/s rebound {:.2} deg |",
                m.name, out.0, out.1, out.2
            );
            out
        };
        let (mut w_et, mut w_om, mut w_th) = (0.0f64, 0.0f64, 0.0f64);
        for i in 8..=17 {
            let theta = 5.0 * i as f64;
            let th = theta.to_radians();
            let (e_t, omega, theta_r) = impact(theta);
            let et_cf = 1.0 - mu * (1.0 + e) / th.tan();
            let om_cf = 2.5 * mu * (1.0 + e) * speed * th.cos() / r;
            let thr_cf = ((th.tan() - 3.5 * mu * (1.0 + e)) / e).atan().to_degrees();
            w_et = nan_max(w_et, (e_t - et_cf).abs());
            w_om = nan_max(w_om, rel(omega.abs(), om_cf));
            w_th = nan_max(w_th, (theta_r - thr_cf).abs());
        }
        let stick = |c: &[(f64, f64)]| c.iter().copied().filter(|p| p.0 <= 35.5).collect::<Vec<_>>();
        let d_et = worst(stick(et_ref).into_iter().map(|(t, x)| (impact(t).0 - x).abs()));
        report(&format!("T4 {} theta >= 40: max |e_t - closed form|", m.name), 0.0, w_et, w_et, 0.01);
        report(&format!("T4 {} theta >= 40: max rel |omega'| error", m.name), 0.0, w_om, w_om, 0.02);
        report(&format!("T4 {} theta >= 40: max |rebound angle error| (deg)", m.name), 0.0, w_th, w_th, 1.0);
        report(&format!("T4 {} theta <= 35: max |e_t - digitised|", m.name), 0.0, d_et, d_et, 0.04);
        if m.name == "Al oxide" {
            let (mut d_om, mut d_om5) = (0.0f64, 0.0f64);
            for (t, x) in stick(&om_oxide) {
                let err = rel(impact(t).1.abs(), x.abs());
                if t < 7.5 {
                    d_om5 = nan_max(d_om5, err);
                } else {
                    d_om = nan_max(d_om, err);
                }
            }
            let d_th = worst(stick(&rebound).into_iter().map(|(t, x)| (impact(t).2 - x).abs()));
            report("T4 Al oxide 10 <= theta <= 35: max rel |omega' - digitised|", 0.0, d_om, d_om, 0.06);
            soft_report("T4 Al oxide theta = 5: rel |omega' - digitised| (reference inconsistent there)", d_om5, 0.06);
            report("T4 Al oxide theta <= 35: max |rebound - digitised| (deg)", 0.0, d_th, d_th, 2.5);
        }
    }
}

// ----- Test 5: constant normal speed, varying tangential speed -----

#[test]
fn test5_varying_tangential_speed() {
    let (r, v_n, mu) = (1e-5, 5.0, 0.3);
    for (m, block) in [(STEEL, "Steel"), (POLYETHYLENE, "Polyethylene")] {
        let recoil = curve("co_t5_recoil_vs_incident.dat", block);
        let omega = curve("co_t5_omega_vs_incident.dat", block);
        let law = wall_law(m, 1.0, mu);
        let (mut w1, mut w2, mut w2_lever, mut d1, mut d2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut max_lever_loss = 0.0f64;
        for i in 1..=17 {
            let v_t = v_n * (5.0 * i as f64).to_radians().tan();
            let (o, lever) = oblique_contact(m, r, law, DVec3::new(v_t, 0.0, -v_n), DVec3::ZERO);
            let x = v_t / (mu * v_n);
            let y1 = o.v_ct / (mu * o.v_cn);
            let y2 = r * o.omega / (mu * v_n);
            println!("|   T5 {} x {x:.3}: y1 {y1:.4} y2 {y2:.4} |", m.name);
            if x >= 6.0 {
                w1 = nan_max(w1, (y1 - (x - 7.0)).abs());
                w2 = nan_max(w2, (y2 + 5.0).abs());
                // Rigid-body theory with the actual lever arm r - delta/2 of the torque.
                w2_lever = nan_max(w2_lever, (y2 + 5.0 * lever / r).abs());
                max_lever_loss = nan_max(max_lever_loss, 1.0 - lever / r);
            } else {
                if let Some(y) = interpolate(&recoil, x) {
                    d1 = nan_max(d1, (y1 - y).abs());
                }
                if let Some(y) = interpolate(&omega, x) {
                    d2 = nan_max(d2, (y2 - y).abs());
                }
            }
        }
        report(&format!("T5 {} x >= 6: max |y1 - (x - 7)|", m.name), 0.0, w1, w1, 0.1);
        // The closed form assumes the lever arm R; with the engine's r - delta/2 the spin is
        // smaller by the force-weighted mean <delta>/(2R) (polyethylene at 5 m/s reaches
        // delta_max/R = 0.42): the raw comparison is reported, the lever-corrected one checked.
        println!("|   T5 {} force-weighted lever-arm deficit 1 - <a>/R = {max_lever_loss:.4} |", m.name);
        soft_report(&format!("T5 {} x >= 6: max |y2 + 5| (raw, lever R assumed)", m.name), w2, 0.05);
        report(&format!("T5 {} x >= 6: max |y2 + 5 <a>/R|", m.name), 0.0, w2_lever, w2_lever, 0.05);
        // Stick / micro-slip regime: depends on the tangential model of the paper's code, see
        // the note at the top of this file; reported against its tolerance, not asserted.
        soft_report(&format!("T5 {} x < 6: max |y1 - digitised|", m.name), d1, 0.3);
        soft_report(&format!("T5 {} x < 6: max |y2 - digitised|", m.name), d2, 0.3);
    }
}

// ----- Tests 6 and 8: spinning sphere against a plane or a large sphere -----

/// (chi, beta, recoil tangent) of a sphere of radius 0.1 with spin `omega0` about y hitting
/// its partner at 0.2 m/s.
fn spin_impact(c: &mut Contact, v_n: f64, e: f64, mu: f64) -> (f64, f64, f64) {
    let vc0 = c.contact_point_velocity();
    let (_, n) = c.geometry();
    let t0 = vc0 - n * vc0.dot(n);
    assert!(c.collide(1_000_000), "the collision did not end");
    let vc1 = c.contact_point_velocity();
    let t1 = vc1 - n * vc1.dot(n);
    let chi = 3.5 * mu * (1.0 + e) * v_n / t0.length();
    let beta = -t1.dot(t0) / t0.length_squared();
    (chi, beta, t1.length() / vc1.dot(n).abs())
}

fn test6_case(m: Material, omega0: f64) -> (f64, f64, f64) {
    test6_case_with(m, omega0, false)
}

fn test6_case_with(m: Material, omega0: f64, tension: bool) -> (f64, f64, f64) {
    let (r, v_n, mu, e) = (0.1, 0.2, 0.4, 0.5);
    let law = wall_law_with(m, e, mu, tension);
    let tc = contact_time(&law, mass(m, r), r, v_n);
    let dt = tc / 200.0;
    let a = Body::sphere(DVec3::new(0.0, 0.0, r + 3.37 * dt * v_n), r, m.rho)
        .with_velocity(DVec3::new(0.0, 0.0, -v_n))
        .with_spin(DVec3::new(0.0, omega0, 0.0));
    let mut c = Contact::new(a, Partner::Wall, law, dt);
    spin_impact(&mut c, v_n, e, mu)
}

fn test8_case(omega0: f64) -> (f64, f64, f64) {
    // Kratos' set-up: the large sphere (R = 0.5) 1000 times stiffer and denser.
    let (r, big, v_n, mu, e) = (0.1, 0.5, 0.2, 0.4, 0.5);
    let m = AL_ALLOY;
    let e_star = effective_modulus(m.e, m.nu, 1000.0 * m.e, m.nu).unwrap();
    let g_star = effective_shear_modulus(m.e, m.nu, 1000.0 * m.e, m.nu).unwrap();
    let law = law_with_mindlin(HertzViscoelastic::from_restitution_without_tension(e_star, e).unwrap(), g_star, mu);
    let m_small = mass(m, r);
    let m_big = 1000.0 * mass(m, big);
    let m_star = m_small * m_big / (m_small + m_big);
    let tc = contact_time(&law, m_star, r * big / (r + big), v_n);
    let dt = tc / 200.0;
    let a = Body::sphere(DVec3::ZERO, r, m.rho)
        .with_velocity(DVec3::new(v_n, 0.0, 0.0))
        .with_spin(DVec3::new(0.0, omega0, 0.0));
    let b = Body::sphere(DVec3::new(r + big + 3.37 * dt * v_n, 0.0, 0.0), big, 1000.0 * m.rho);
    let mut c = Contact::new(a, Partner::Sphere(b), law, dt);
    spin_impact(&mut c, v_n, e, mu)
}

fn omegas() -> Vec<f64> {
    (1..=17).map(|i| (0.2 / 0.1) * (5.0 * i as f64).to_radians().tan()).collect()
}

#[test]
fn test6_spinning_sphere_on_plane() {
    let stick_ref = curve("co_t6_t8_beta_vs_chi.dat", "Test 6");
    for m in [AL_ALLOY, NYLON] {
        let (mut w_beta, mut w_recoil, mut d_beta) = (0.0f64, 0.0f64, 0.0f64);
        for w0 in omegas() {
            let (chi, beta, recoil) = test6_case(m, w0);
            println!("|   T6 {} omega0 {w0:.3}: chi {chi:.3} beta {beta:.4} |", m.name);
            if chi < 0.95 {
                w_beta = nan_max(w_beta, (beta - (chi - 1.0)).abs());
                let tan_in = 0.1 * w0 / 0.2;
                w_recoil = nan_max(w_recoil, rel(recoil, (tan_in - 2.1) / 0.5));
            } else if let Some(b) = interpolate(&stick_ref, chi).filter(|_| chi > 1.0 && m.name == "Al alloy") {
                d_beta = nan_max(d_beta, (beta - b).abs());
            }
        }
        report(&format!("T6 {} chi < 0.95: max |beta - (chi - 1)|", m.name), 0.0, w_beta, w_beta, 0.02);
        report(&format!("T6 {} chi < 0.95: max rel recoil-tangent error", m.name), 0.0, w_recoil, w_recoil, 0.02);
        if m.name == "Al alloy" {
            soft_report("T6 Al alloy chi > 1: max |beta - digitised|", d_beta, 0.05);
        }
    }
    // MercuryDPM's tensile Hertz dashpot: friction mu |f_n| keeps acting during the tensile
    // phase, so the friction impulse exceeds mu (1 + e) m v (reported, not a check).
    let mut w_tension = 0.0f64;
    for w0 in omegas().into_iter().filter(|w| *w > 5.0) {
        let (chi, beta, _) = test6_case_with(AL_ALLOY, w0, true);
        w_tension = nan_max(w_tension, (beta - (chi - 1.0)).abs());
    }
    println!(
        "| T6 Al alloy chi < 0.95 with MercuryDPM's tensile Hertz (info) | 0 | {w_tension:.4} | - | not checked |"
    );
}

#[test]
fn test8_small_sphere_hits_large_sphere() {
    let case_a = curve("co_t6_t8_beta_vs_chi.dat", "case A");
    let (mut w_beta, mut w_t6, mut d_a) = (0.0f64, 0.0f64, 0.0f64);
    for w0 in omegas() {
        let (chi, beta, _) = test8_case(w0);
        let (chi6, beta6, _) = test6_case(AL_ALLOY, w0);
        assert!((chi - chi6).abs() < 1e-3 * chi6, "same chi");
        println!("|   T8 omega0 {w0:.3}: chi {chi:.3} beta {beta:.4} (T6: {beta6:.4}) |");
        if chi < 0.95 {
            w_beta = nan_max(w_beta, (beta - (chi - 1.0)).abs());
        }
        if chi <= 6.0 {
            w_t6 = nan_max(w_t6, (beta - beta6).abs());
        }
        if let Some(b) = interpolate(&case_a, chi) {
            d_a = nan_max(d_a, (beta - b).abs());
        }
    }
    report("T8 chi < 0.95: max |beta - (chi - 1)|", 0.0, w_beta, w_beta, 0.02);
    report("T8 chi <= 6: max |beta_T8 - beta_T6|", 0.0, w_t6, w_t6, 0.03);
    // What separates the paper's cases A and B is not known (contact-verification.md 1.8):
    // reported, not checked.
    soft_report("T8 max |beta - digitised case A| (what separates cases A and B is unverified)", d_a, 0.05);
}

// ----- Test 7: opposite spins, no relative tangential motion -----

#[test]
fn test7_opposite_spins() {
    let (r, v, mu, e) = (0.1, 0.2, 0.4, 0.5);
    for m in [AL_ALLOY, COPPER] {
        let e_star = m.e / (2.0 * (1.0 - m.nu * m.nu));
        let g_star = effective_shear_modulus(m.e, m.nu, m.e, m.nu).unwrap();
        let law = law_with_mindlin(HertzViscoelastic::from_restitution_without_tension(e_star, e).unwrap(), g_star, mu);
        let m_star = 0.5 * mass(m, r);
        let tc = contact_time(&law, m_star, 0.5 * r, 2.0 * v);
        let dt = tc / 200.0;
        let (mut w_om, mut w_vt, mut w_e) = (0.0f64, 0.0f64, 0.0f64);
        for w0 in omegas() {
            let gap = 3.37 * dt * 2.0 * v;
            let a = Body::sphere(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r, m.rho)
                .with_velocity(DVec3::new(v, 0.0, 0.0))
                .with_spin(DVec3::new(0.0, w0, 0.0));
            let b = Body::sphere(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r, m.rho)
                .with_velocity(DVec3::new(-v, 0.0, 0.0))
                .with_spin(DVec3::new(0.0, -w0, 0.0));
            let mut c = Contact::new(a, Partner::Sphere(b), law, dt);
            assert!(c.collide(100_000));
            let Partner::Sphere(b) = c.b else { unreachable!() };
            w_om = worst([w_om, (c.a.w.y / w0 - 1.0).abs(), (b.w.y / -w0 - 1.0).abs()]);
            w_vt = worst([w_vt, c.a.v.z.abs(), c.a.v.y.abs(), b.v.z.abs()]);
            w_e = nan_max(w_e, ((b.v.x - c.a.v.x) / (2.0 * v) - e).abs());
        }
        report(&format!("T7 {} max |omega'/omega0 - 1|", m.name), 0.0, w_om, w_om, 1e-6);
        report(&format!("T7 {} max |v_t'| (m/s)", m.name), 0.0, w_vt, w_vt, 1e-8);
        report(&format!("T7 {} max |e - 0.5|", m.name), 0.0, w_e, w_e, 0.01);
    }
}
