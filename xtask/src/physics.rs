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
}
