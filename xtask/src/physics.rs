//! Closed-form reference solutions used by the fulltest checks. Nothing here comes from the
//! simulation code: these are the textbook formulas, written out again.

/// Exact motion of an elastic ball of mass `m` dropped from rest at height `y0` onto a
/// linear spring (stiffness `k`) that engages when the centre is below `y_contact`, under
/// gravity `g`: free fall, then `m delta'' = m g - k delta` during contact (overlap
/// `delta = y_contact - y`), then a ballistic flight back up, forever. Returns the height
/// and the vertical velocity at time `t`.
pub fn bouncing_ball(y0: f64, y_contact: f64, k: f64, m: f64, g: f64, t: f64) -> (f64, f64) {
    let w = (k / m).sqrt();
    let t1 = (2.0 * (y0 - y_contact) / g).sqrt();
    let v1 = g * t1;
    if t < t1 {
        return (y0 - 0.5 * g * t * t, -g * t);
    }
    // Contact: delta = dg (1 - cos wt) + (v1/w) sin wt, dg = g/w^2. It ends when delta = 0
    // again: tan(wT/2) = -v1 w / g.
    let theta = 2.0 * std::f64::consts::PI - 2.0 * (v1 * w / g).atan();
    let t_contact = theta / w;
    let period = t_contact + 2.0 * v1 / g;
    let s = (t - t1) % period;
    if s < t_contact {
        let dg = g / (w * w);
        let d = dg * (1.0 - (w * s).cos()) + v1 / w * (w * s).sin();
        let dd = dg * w * (w * s).sin() + v1 * (w * s).cos();
        (y_contact - d, -dd)
    } else {
        let s = s - t_contact;
        (y_contact + v1 * s - 0.5 * g * s * s, v1 - g * s)
    }
}

/// Closed forms of a binary collision with the linear spring-dashpot `f = k delta + gamma
/// delta'` (Luding 2008; contact-verification.md section 2.1): contact time, restitution and
/// maximum overlap for reduced mass `m` and approach speed `v0`.
pub fn linear_collision(k: f64, gamma: f64, m: f64, v0: f64) -> (f64, f64, f64) {
    let w0 = (k / m).sqrt();
    let eta = gamma / (2.0 * m);
    let w = (w0 * w0 - eta * eta).sqrt();
    let tc = std::f64::consts::PI / w;
    let e = (-eta * tc).exp();
    let dmax = if eta == 0.0 { v0 / w0 } else { v0 / w0 * (-(eta / w) * (w / eta).atan()).exp() };
    (tc, e, dmax)
}

/// Enskog collision frequency (collisions per particle per unit time) of a hard-sphere
/// (`dim = 3`) or hard-disk (`dim = 2`) gas of diameter `sigma`, mass `m`, solid fraction
/// `nu` and granular temperature `temperature` (`m <v_x^2>`): `(24/sigma) nu g(nu)
/// sqrt(T/(pi m))` with Carnahan-Starling's `g = (1 - nu/2)/(1 - nu)^3` in 3D,
/// `(8/sigma) nu g(nu) sqrt(T/(pi m))` with Henderson's `g = (1 - 7 nu/16)/(1 - nu)^2` in 2D.
pub fn enskog_collision_frequency(dim: u8, nu: f64, sigma: f64, m: f64, temperature: f64) -> f64 {
    let speed = (temperature / (std::f64::consts::PI * m)).sqrt();
    match dim {
        2 => 8.0 / sigma * nu * (1.0 - 7.0 * nu / 16.0) / (1.0 - nu).powi(2) * speed,
        _ => 24.0 / sigma * nu * (1.0 - 0.5 * nu) / (1.0 - nu).powi(3) * speed,
    }
}

/// Haff's law for smooth inelastic particles: `E(t) = E0 / (1 + t/tau)^2` with
/// `1/tau = (1 - e^2) omega_E(T0) / (2 dim)` (Luding et al. 1998; Brito & Ernst 1998 write
/// the same as `E ~ exp(-2 eps n_c)` with `eps = (1 - e^2)/(2d)` and `n_c` collisions per
/// particle). Returns `1/tau`.
pub fn haff_rate(dim: u8, restitution: f64, collision_frequency: f64) -> f64 {
    (1.0 - restitution * restitution) * collision_frequency / (2.0 * dim as f64)
}

/// Least-squares line `y = a + b x`; returns `(a, b)`.
pub fn fit_line(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    let (sx, sy) = points.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (sxx, sxy) = points.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x * x, b + x * y));
    let b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    ((sy - b * sx) / n, b)
}

/// Gamma function for `x >= 0.5` (Lanczos, g = 7, 9 terms; relative error about 1e-15).
pub fn gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let a = C[1..].iter().enumerate().fold(C[0], |a, (i, c)| a + c / (x + i as f64 + 1.0));
    let t = x + 7.5;
    (2.0 * std::f64::consts::PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

/// Euler's beta function `B(a, b) = Gamma(a) Gamma(b) / Gamma(a + b)`.
pub fn beta(a: f64, b: f64) -> f64 {
    gamma(a) * gamma(b) / gamma(a + b)
}

/// Effective modulus of two bodies, `E* = [(1 - nu1^2)/E1 + (1 - nu2^2)/E2]^-1`
/// (contact-verification.md section 0).
pub fn effective_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)
}

/// Effective shear modulus of two bodies, `G* = [(2 - nu1)/G1 + (2 - nu2)/G2]^-1`,
/// `G = E / (2 (1 + nu))` (contact-verification.md section 0).
pub fn effective_shear_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    let (g1, g2) = (e1 / (2.0 * (1.0 + nu1)), e2 / (2.0 * (1.0 + nu2)));
    1.0 / ((2.0 - nu1) / g1 + (2.0 - nu2) / g2)
}

/// Closed forms of an elastic Hertz impact (contact-verification.md section 1.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzImpact {
    /// Maximum overlap `(15 m* v^2 / (16 E* sqrt(R*)))^(2/5)`.
    pub max_overlap: f64,
    /// Maximum force `(4/3) E* sqrt(R*) delta_max^(3/2)`.
    pub max_force: f64,
    /// Contact time `(4/5) B(2/5, 1/2) delta_max / v` (= 2.94328 delta_max / v).
    pub contact_time: f64,
    /// Force-weighted mean overlap over the contact, `<delta>_F = int delta F dt / int F dt
    /// = B(7/5, 1/2)/2 delta_max` (0.8176 delta_max).
    pub mean_overlap: f64,
}

/// The elastic Hertz impact of a pair with effective modulus `E*`, radius `R*` and mass
/// `m*` at normal speed `v`. From the energy integral `m* delta'^2/2 + (8/15) E* sqrt(R*)
/// delta^(5/2) = m* v^2/2`: with `s = delta/delta_max`, `dt = delta_max ds / (v sqrt(1 -
/// s^(5/2)))`, so `int delta^p dt = (4/5) B((2p + 2)/5, 1/2) delta_max^(p+1) / v` over the
/// contact (p = 0: the contact time).
pub fn hertz_impact(e_star: f64, r_star: f64, m_star: f64, v: f64) -> HertzImpact {
    let k = 4.0 / 3.0 * e_star * r_star.sqrt();
    let max_overlap = (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4);
    HertzImpact {
        max_overlap,
        max_force: k * max_overlap.powf(1.5),
        contact_time: 0.8 * beta(0.4, 0.5) * max_overlap / v,
        mean_overlap: 0.5 * beta(1.4, 0.5) * max_overlap,
    }
}

/// Rigid-body theory of an oblique sphere-plane impact with Coulomb friction `mu` and
/// normal restitution `e`, gross sliding throughout the contact (contact-verification.md
/// 1.4): for incidence `theta` from the normal (radians) at speed `v` and radius `r`,
/// (tangential restitution `v_t'/v_t`, `|omega'|`, contact-point rebound angle in degrees).
/// `lever` is the mean lever arm of the friction torque relative to `r` (1 for the
/// rigid-body theory).
pub fn oblique_sliding(theta: f64, v: f64, r: f64, mu: f64, e: f64, lever: f64) -> (f64, f64, f64) {
    let e_t = 1.0 - mu * (1.0 + e) / theta.tan();
    let omega = 2.5 * mu * (1.0 + e) * v * theta.cos() / r * lever;
    let rebound = ((theta.tan() - (1.0 + e) * mu - 2.5 * mu * (1.0 + e) * lever) / e).atan().to_degrees();
    (e_t, omega, rebound)
}

/// Luding's elasto-plastic law without dissipation and cohesion (loading `k1`, maximum
/// unloading `k2`, penetration `phi`): restitution of a head-on impact at speed `v`, mass
/// `m*`, radius `R*` (Luding 2008): `delta_max = v sqrt(m*/k1)`, `delta* = k2/(k2 - k1) phi 2R*`;
/// below delta* `e^2 = k1/k2(delta_max)` with `k2(d) = k1 + (k2 - k1) d/delta*` (the
/// unloading branch returns `(k1 delta_max)^2 / (2 k2(delta_max))`); beyond it the contact
/// unloads with k2 from `(delta*, k1 delta*)` and `e^2 = 1 - k1 delta*^2 (1 - k1/k2)/(m* v^2)`.
pub fn luding_restitution(k1: f64, k2: f64, phi: f64, m: f64, r: f64, v: f64) -> f64 {
    let dmax = v * (m / k1).sqrt();
    let ds = k2 / (k2 - k1) * phi * 2.0 * r;
    if dmax <= ds {
        (k1 / (k1 + (k2 - k1) * dmax / ds)).sqrt()
    } else {
        (1.0 - k1 * ds * ds * (1.0 - k1 / k2) / (m * v * v)).sqrt()
    }
}

/// Walton and Braun's law (loading `k1`, unloading `k2`, cohesion `kc`, no dissipation) at
/// impact speed `v`, mass `m*`: the energy returned along the unloading branch
/// `k2 (s - delta_0)`, `delta_0 = (1 - k1/k2) delta_max`, down to where it meets the cohesive
/// branch `-kc s` at `delta_c = (k2 - k1) delta_max/(k2 + kc)`, minus the cohesive work:
/// `E_out = k2 (delta_max - delta_0)^2/2 - k2 (delta_0 - delta_c)^2/2 - kc delta_c^2/2`.
/// Returns the restitution `sqrt(E_out / (m* v^2/2))`, or `None` when `E_out <= 0` (the
/// pair is captured). Without cohesion `e = sqrt(k1/k2)`.
pub fn walton_braun_restitution(k1: f64, k2: f64, kc: f64, m: f64, v: f64) -> Option<f64> {
    let dmax = v * (m / k1).sqrt();
    let d0 = (1.0 - k1 / k2) * dmax;
    let dc = (k2 - k1) * dmax / (k2 + kc);
    let e_out = 0.5 * k2 * (dmax - d0).powi(2) - 0.5 * k2 * (d0 - dc).powi(2) - 0.5 * kc * dc * dc;
    (e_out > 0.0).then(|| (e_out / (0.5 * m * v * v)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silbert_units_example() {
        // Numbers computed independently in contact-verification.md section 2.1.
        let (tc, e, dmax) = linear_collision(2e5, 25.0, 0.5, 1.0);
        assert!((tc / 4.97118e-3 - 1.0).abs() < 1e-5);
        assert!((e / 0.883133 - 1.0).abs() < 1e-5);
        assert!((dmax / 1.48820e-3 - 1.0).abs() < 1e-5);
    }

    #[test]
    fn bouncing_ball_conserves_energy() {
        let (y0, yc, k, m, g) = (0.05, 0.0005, 1e4, 1.5e-3, 9.8);
        for i in 0..1000 {
            let t = i as f64 * 1e-3;
            let (y, v) = bouncing_ball(y0, yc, k, m, g, t);
            let d = (yc - y).max(0.0);
            let e = m * g * y + 0.5 * m * v * v + 0.5 * k * d * d;
            assert!((e / (m * g * y0) - 1.0).abs() < 1e-12, "t = {t}");
        }
    }

    #[test]
    fn gamma_and_hertz_factors() {
        assert!((gamma(0.5) / std::f64::consts::PI.sqrt() - 1.0).abs() < 1e-14);
        assert!((gamma(5.0) / 24.0 - 1.0).abs() < 1e-14);
        assert!((gamma(1.0) - 1.0).abs() < 1e-14);
        // The contact-time constant of contact-verification.md 1.2.
        let c = 0.8 * beta(0.4, 0.5);
        assert!((c / 2.94328 - 1.0).abs() < 2e-6, "{c}");
        // T2 Al alloy (contact-verification.md table 1.2, rigid plane).
        let e_star = effective_modulus(7.0e10, 0.3, f64::INFINITY, 0.3);
        let m = 2699.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
        let h = hertz_impact(e_star, 0.1, m, 0.2);
        assert!((h.max_overlap / 49.72e-6 - 1.0).abs() < 1e-3);
        assert!((h.max_force / 11370.0 - 1.0).abs() < 1e-3);
        assert!((h.contact_time / 731.7e-6 - 1.0).abs() < 1e-3);
        // The mean overlap constant against a direct quadrature of int s^p / sqrt(1 - s^2.5).
        let n = 2_000_000;
        let (mut a, mut b) = (0.0, 0.0);
        for k in 0..n {
            // Substitution s = 1 - u^2 removes the endpoint singularity.
            let u = (k as f64 + 0.5) / n as f64;
            let s = 1.0 - u * u;
            let w = 2.0 * u / (1.0 - s.powf(2.5)).sqrt() / n as f64;
            a += s.powf(2.5) * w;
            b += s.powf(1.5) * w;
        }
        assert!((h.mean_overlap / h.max_overlap / (a / b) - 1.0).abs() < 1e-6, "{}", a / b);
    }

    #[test]
    fn oblique_table_of_contact_verification() {
        // Section 1.4: theta = 40 and 80 deg, mu = 0.092, e = 0.98, v = 3.9, R = 2.5 mm.
        let (et, om, th) = oblique_sliding(40f64.to_radians(), 3.9, 0.0025, 0.092, 0.98, 1.0);
        assert!((et - 0.7829).abs() < 1e-4 && (om - 544.2).abs() < 0.1 && (th - 11.62).abs() < 0.01);
        let (et, om, th) = oblique_sliding(80f64.to_radians(), 3.9, 0.0025, 0.092, 0.98, 1.0);
        assert!((et - 0.9679).abs() < 1e-4 && (om - 123.4).abs() < 0.1 && (th - 78.98).abs() < 0.01);
    }

    #[test]
    fn plastic_closed_forms() {
        assert!((walton_braun_restitution(1e3, 4e3, 0.0, 1e-3, 0.1).unwrap() - 0.5).abs() < 1e-15);
        assert!(walton_braun_restitution(1e3, 5e3, 1e3, 1e-3, 0.1).is_none());
        // Continuous at delta*: both branches give sqrt(k1/k2).
        let (k1, k2, phi, m, r): (f64, f64, f64, f64, f64) = (1e3, 5e3, 0.05, 1e-6, 1e-3);
        let ds = k2 / (k2 - k1) * phi * 2.0 * r;
        let v = ds * (k1 / m).sqrt();
        let below = luding_restitution(k1, k2, phi, m, r, v * (1.0 - 1e-9));
        let above = luding_restitution(k1, k2, phi, m, r, v * (1.0 + 1e-9));
        assert!((below - (k1 / k2).sqrt()).abs() < 1e-8 && (above - below).abs() < 1e-8);
    }
}
