//! Hertz's elastic contact with a restitution-preserving dashpot (MercuryDPM's
//! `HertzianViscoelasticNormalSpecies`), the material mixing rules and the Rayleigh time step.

use std::f64::consts::PI;

use crate::{ContactError, Mask, Real, non_negative, positive, restitution_in_range};

crate::law_params! {
    /// Hertz normal force with a velocity-dependent dashpot:
    ///
    /// `f_n = k(delta) delta - d sqrt(m* k(delta)) v_n`, with `k(delta) = (4/3) E* sqrt(R* delta)`,
    ///
    /// so the elastic part is Hertz's `(4/3) E* sqrt(R*) delta^(3/2)` and the dashpot
    /// coefficient grows as `delta^(1/4)`.
    ///
    /// - `elastic_modulus` E*: effective elastic modulus of the contact (Pa = N/m^2). For a
    ///   species, the E* of a contact between two bodies of that material, `E / (2 (1 - nu^2))`
    ///   (MercuryDPM's `setEffectiveElasticModulus`); mixing two species by their harmonic mean
    ///   gives the exact `[(1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2]^-1` ([`effective_modulus`]).
    /// - `dissipation` d: dimensionless dissipation parameter (MercuryDPM's `dissipation`).
    /// - R*: effective radius (m), m*: effective mass (kg), `v_n`: normal relative velocity
    ///   (m/s, negative while approaching), delta: overlap (m).
    ///
    /// **Restitution.** The model is scale free: with `delta = delta_0 x`, `t = T tau`,
    /// `T = (m*/K)^(2/5) v^(-1/5)`, `K = (4/3) E* sqrt(R*)`, a collision at speed `v` obeys
    /// `x'' = -x^(3/2) - d x^(1/4) x'`, `x(0) = 0`, `x'(0) = 1`, so the restitution depends on d
    /// only. The mapping used ([`Self::from_restitution`], the same as MercuryDPM's
    /// `setEffectiveElasticModulusAndRestitutionCoefficient`, after Antypov and Elliott, EPL 94
    /// (2011) 50004) is `d = sqrt(5 ln^2 e / (ln^2 e + pi^2))`. Integrating the dimensionless
    /// equation with a graded RK4 (the unit test `restitution_mapping_is_exact`) shows that this
    /// mapping reproduces the requested restitution to better than 1e-10 for every e in
    /// [0.05, 0.999]: it is exact, not an approximation. As for [`crate::LinearViscoelastic`],
    /// the force is by default not clipped at zero (MercuryDPM): near the end of a dissipative
    /// collision it is tensile (it vanishes at `delta = 0`, since both terms do).
    ///
    /// **Without tension** ([`Self::from_restitution_without_tension`], `no_tension`): the force
    /// is `max(f_n, 0)`, so the contact only pushes (Thornton, Cummins and Cleary 2013). Then the
    /// normal impulse is carried by compressive force only, which the rigid-body theory of oblique
    /// impacts assumes (friction impulse `mu (1 + e) m* v`); MercuryDPM's tensile dashpot adds a
    /// tensile phase during which friction `mu |f_n|` still acts (about 7 % of the normal impulse
    /// at e = 0.5). The clipped model is scale free too; its mapping e -> d has no closed form and
    /// is computed by bisection on the dimensionless collision (about 5 ms, accuracy 1e-10).
    pub struct HertzViscoelastic {
        /// Effective elastic modulus E* (force / area).
        pub elastic_modulus: real,
        /// Dimensionless dissipation parameter d.
        pub dissipation: real,
        ;
        /// Clip the normal force at zero (no tensile force).
        pub no_tension: flag,
    }
}

/// Closed-form (elastic) and numerically exact (damped) properties of one head-on Hertz
/// collision; see [`HertzViscoelastic::collision`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzCollision {
    /// Duration of the contact (s).
    pub time: f64,
    /// Restitution coefficient.
    pub restitution: f64,
    /// Largest overlap (m).
    pub max_overlap: f64,
    /// Largest normal force (N).
    pub max_force: f64,
}

/// Dimensionless collision of `x'' = -x^(3/2) - d x^(1/4) x'` (with `clip`: the force
/// `x^(3/2) + d x^(1/4) x'` clipped at zero), `x(0) = 0`, `x'(0) = 1`: (contact time,
/// restitution, max overlap, max force).
pub(crate) fn dimensionless_collision(d: f64, clip: bool) -> (f64, f64, f64, f64) {
    let acc = |x: f64, v: f64, d: f64| {
        let x = x.max(0.0);
        let f = x * x.sqrt() + d * x.sqrt().sqrt() * v;
        if clip { -f.max(0.0) } else { -f }
    };
    let rk4 = |x: f64, v: f64, h: f64, d: f64| {
        let (k1x, k1v) = (v, acc(x, v, d));
        let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v, d));
        let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v, d));
        let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v, d));
        (x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x), v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v))
    };
    // Series start past the x^(1/4) singularity: x = t - (16/45) d t^(9/4), x' = 1 - (4/5) d t^(5/4).
    let t0: f64 = 1e-6;
    let (mut t, mut x, mut v) = (t0, t0 - d * 16.0 / 45.0 * t0.powf(2.25), 1.0 - d * 0.8 * t0.powf(1.25));
    let force = |x: f64, v: f64| -acc(x, v, d);
    let (mut xmax, mut fmax) = (x, force(x, v));
    // State at the start of the previous step and its length, to refine the force maximum.
    let (mut prev, mut h_prev) = ((x, v), 0.0);
    let mut f_cur = fmax;
    let mut force_peak_found = false;
    let h = 5e-4;
    loop {
        // Steps graded towards the ends, where x^(1/4) is not smooth.
        let hs = h * (x / 0.05).clamp(1e-4, 1.0);
        let (xn, vn) = rk4(x, v, hs, d);
        if xn <= 0.0 {
            // Land on x = 0 by bisecting the length of the last step.
            let s = bisect(hs, |s| rk4(x, v, s, d).0 > 0.0);
            let (_, ve) = rk4(x, v, s, d);
            return (t + s, -ve, xmax, fmax);
        }
        if v > 0.0 && vn <= 0.0 {
            // Maximum overlap inside this step: where x' = 0.
            let s = bisect(hs, |s| rk4(x, v, s, d).1 > 0.0);
            xmax = xmax.max(rk4(x, v, s, d).0);
        }
        let f_new = force(xn, vn);
        if !force_peak_found && f_new < f_cur {
            // The force peaked within the last two steps: golden-section search from `prev`.
            force_peak_found = true;
            let (x0, v0) = prev;
            let f_at = |s: f64| {
                let (a, b) = rk4(x0, v0, s, d);
                force(a, b)
            };
            let g = 0.5 * (5f64.sqrt() - 1.0);
            let (mut lo, mut hi) = (0.0, h_prev + hs);
            for _ in 0..100 {
                let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                if f_at(m1) < f_at(m2) {
                    lo = m1;
                } else {
                    hi = m2;
                }
            }
            fmax = fmax.max(f_at(0.5 * (lo + hi)));
        }
        fmax = fmax.max(f_new);
        prev = (x, v);
        h_prev = hs;
        f_cur = f_new;
        x = xn;
        v = vn;
        t += hs;
        xmax = xmax.max(x);
        if t > 1e4 {
            // Overdamped beyond any practical d: the overlap never returns to zero.
            return (f64::INFINITY, 0.0, xmax, fmax);
        }
    }
}

/// The largest `s` in `[0, len]` with `above(s)` true, by bisection (`above(0)` true).
fn bisect(len: f64, above: impl Fn(f64) -> bool) -> f64 {
    let (mut lo, mut hi) = (0.0, len);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if above(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The dissipation parameter of the Hertz law without tension (`no_tension`) that gives
/// restitution `e` in (0, 1] (bisection on the dimensionless collision, accuracy 1e-10).
pub fn hertz_dissipation_without_tension(restitution: f64) -> Result<f64, ContactError> {
    let e = restitution_in_range(restitution)?;
    if e == 1.0 {
        return Ok(0.0);
    }
    let e_of = |d: f64| dimensionless_collision(d, true).1;
    let (mut lo, mut hi) = (0.0, 4.0);
    while e_of(hi) > e {
        lo = hi;
        hi *= 2.0;
        if hi > 1e3 {
            return Err(ContactError::OutOfRange {
                name: "restitution",
                value: e,
                expected: "a number in (0, 1] reachable by the Hertz dashpot (e > 1e-6)",
            });
        }
    }
    while hi - lo > 1e-12 * hi {
        let mid = 0.5 * (lo + hi);
        if e_of(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// MercuryDPM's mapping from restitution to the Hertz dissipation parameter,
/// `d = sqrt(5 ln^2 e / (ln^2 e + pi^2))` (exact for [`HertzViscoelastic`], see there).
pub fn mercurydpm_hertz_dissipation(restitution: f64) -> Result<f64, ContactError> {
    let e = restitution_in_range(restitution)?;
    let l2 = e.ln().powi(2);
    Ok((5.0 * l2 / (l2 + PI * PI)).sqrt())
}

impl<R: Real> HertzViscoelastic<R> {
    /// `K = (4/3) E* sqrt(R*)`: the Hertz force is `K delta^(3/2)`.
    #[inline(always)]
    pub fn hertz_constant(&self, radius: R) -> R {
        R::splat(4.0 / 3.0) * self.elastic_modulus * radius.sqrt()
    }

    /// Secant stiffness `k = (4/3) E* sqrt(R* delta)` (force / length).
    #[inline(always)]
    pub fn stiffness(&self, overlap: R, radius: R) -> R {
        R::splat(4.0 / 3.0) * self.elastic_modulus * (radius * overlap.max_(R::zero())).sqrt()
    }

    /// Normal force at overlap `delta > 0`: `k delta - d sqrt(m* k) v_n` (at least zero
    /// without tension).
    #[inline(always)]
    pub fn force(&self, overlap: R, v_n: R, radius: R, mass: R) -> R {
        viscoelastic_force(self.stiffness(overlap, radius), self.dissipation, overlap, v_n, mass, self.no_tension)
    }

    /// Normal force of a velocity-Verlet force sample whose window `[t - dt/2, t + dt/2]`
    /// may contain the start or end of the contact (the generalisation of
    /// [`crate::LinearViscoelastic::window_force`]): with `a = |v_n| dt` and `u = delta + a/2`,
    ///
    /// - `delta >= a/2`: [`Self::force`] (zero if `delta <= 0`);
    /// - `u <= 0`: zero;
    /// - otherwise the average over the window of the force along the locally linear path:
    ///   spring `U(u)/a = (2/5) K u^(5/2) / a`, dashpot
    ///   `-(v_n/a) int_0^u d sqrt(m* K) s^(1/4) ds = -(4/5) d sqrt(m* K) u^(5/4) v_n / a`.
    ///
    /// Unlike the linear law, the plain force at `delta = a/2` is not the window average of
    /// the nonlinear spring, so the sample jumps there by about 13 % of the (tiny) force
    /// `K (a/2)^(3/2)`: at dt = t_c/100 that is 2e-4 of the peak force for one step.
    #[inline(always)]
    pub fn window_force(&self, overlap: R, v_n: R, dt: R, radius: R, mass: R) -> R {
        let k = self.hertz_constant(radius);
        window_sample(k, self.dissipation, overlap, v_n, dt, mass, self.no_tension, |d| {
            self.force(d, v_n, radius, mass)
        })
    }

    /// The force sample of one step: [`Self::window_force`] with `window`, else the plain
    /// force in contact and zero outside.
    #[inline(always)]
    pub fn sample(&self, overlap: R, v_n: R, dt: R, radius: R, mass: R, window: bool) -> R {
        if window {
            self.window_force(overlap, v_n, dt, radius, mass)
        } else {
            R::select(overlap.gt(R::zero()), self.force(overlap, v_n, radius, mass), R::zero())
        }
    }
}

/// The Hertz spring-dashpot `k delta - d sqrt(m* k) v_n` with secant stiffness `k` (at least
/// zero with `no_tension`): the formula of [`HertzViscoelastic`], shared by every law whose
/// damping is `d sqrt(m* k)` ([`crate::HertzTsuji`]).
#[inline(always)]
pub fn viscoelastic_force<R: Real>(k: R, d: R, overlap: R, v_n: R, mass: R, no_tension: R::Bool) -> R {
    let f = k * overlap - d * (mass * k).sqrt() * v_n;
    R::select(no_tension, f.max_(R::zero()), f)
}

/// The window sample of [`viscoelastic_force`] with Hertz constant `k` (see
/// [`HertzViscoelastic::window_force`]); `plain` is the force inside the contact.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn window_sample<R: Real>(
    k: R,
    d: R,
    overlap: R,
    v_n: R,
    dt: R,
    mass: R,
    no_tension: R::Bool,
    plain: impl Fn(R) -> R,
) -> R {
    let z = R::zero();
    let a = v_n.abs() * dt;
    let half = R::splat(0.5) * a;
    let inside = overlap.ge(half);
    let inner = R::select(overlap.gt(z), plain(overlap), z);
    if inside.all() {
        return inner;
    }
    let u = overlap + half;
    let su = u.sqrt();
    let f = (R::splat(0.4) * k * u * u * su - R::splat(0.8) * d * (mass * k).sqrt() * u * su.sqrt() * v_n) / a;
    // Without tension the clipped force is zero near separation, so the boundary band of
    // a separating contact contributes nothing.
    let f = R::select(no_tension, f.max_(z), f);
    let band = R::select(u.le(z), z, f);
    R::select(inside, inner, band)
}

impl HertzViscoelastic {
    /// A law with effective modulus `E* > 0` and dissipation parameter `d >= 0`
    /// (MercuryDPM's `setEffectiveElasticModulus` and `setDissipation`).
    pub fn new(elastic_modulus: f64, dissipation: f64) -> Result<Self, ContactError> {
        Ok(Self {
            elastic_modulus: positive("elasticModulus", elastic_modulus)?,
            dissipation: non_negative("dissipation", dissipation)?,
            no_tension: false,
        })
    }

    /// The law without tensile force (`f_n = max(0, ...)`, see the type's documentation) with
    /// effective modulus `E*` and restitution `e` in (0, 1].
    pub fn from_restitution_without_tension(elastic_modulus: f64, restitution: f64) -> Result<Self, ContactError> {
        Ok(Self { no_tension: true, ..Self::new(elastic_modulus, hertz_dissipation_without_tension(restitution)?)? })
    }

    /// The same law with (`true`) or without the tensile part of the force; the dissipation
    /// parameter is kept (so the restitution changes).
    #[must_use]
    pub fn with_no_tension(mut self, no_tension: bool) -> Self {
        self.no_tension = no_tension;
        self
    }

    /// Restitution coefficient (independent of mass, radius and impact speed): closed form
    /// `exp(-pi z / sqrt(1 - z^2))`, `z = d / sqrt 5`, with tension; from the dimensionless
    /// collision without.
    pub fn restitution(&self) -> Result<f64, ContactError> {
        if self.no_tension {
            let (tau, e, _, _) = dimensionless_collision(self.dissipation, true);
            return if tau.is_finite() {
                Ok(e)
            } else {
                Err(ContactError::Overdamped { dissipation: self.dissipation, critical: f64::NAN })
            };
        }
        let z = self.dissipation / 5f64.sqrt();
        if z < 1.0 {
            Ok((-PI * z / (1.0 - z * z).sqrt()).exp())
        } else {
            Err(ContactError::Overdamped { dissipation: self.dissipation, critical: 5f64.sqrt() })
        }
    }

    /// The law with effective modulus `E*` and restitution `e` in (0, 1], independent of
    /// mass, radius and impact velocity (see the type's documentation for the mapping).
    pub fn from_restitution(elastic_modulus: f64, restitution: f64) -> Result<Self, ContactError> {
        Self::new(elastic_modulus, mercurydpm_hertz_dissipation(restitution)?)
    }

    /// The species-level law of a material with Young's modulus `E` and Poisson ratio `nu`:
    /// `E* = E / (2 (1 - nu^2))`, the effective modulus of two bodies of this material.
    pub fn from_material(youngs_modulus: f64, poisson_ratio: f64, restitution: f64) -> Result<Self, ContactError> {
        let nu = poisson(poisson_ratio)?;
        let e = positive("youngsModulus", youngs_modulus)?;
        Self::from_restitution(e / (2.0 * (1.0 - nu * nu)), restitution)
    }

    /// Elastic energy `U = (8/15) E* sqrt(R*) delta^(5/2)` (zero for `delta <= 0`).
    #[inline]
    pub fn elastic_energy(&self, overlap: f64, radius: f64) -> f64 {
        let d = overlap.max(0.0);
        0.4 * self.hertz_constant(radius) * d * d * d.sqrt()
    }

    /// The collision at normal approach speed `v > 0` of a pair with effective mass `m*` and
    /// radius `R*`: contact time, restitution, maximum overlap and maximum force, from the
    /// dimensionless solution (a graded RK4 integration, relative accuracy about 1e-10;
    /// costs about 0.1 ms). Elastic closed forms (contact-verification.md 1.2):
    /// `delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)`, `t_c = 2.94328 delta_max / v`.
    pub fn collision(&self, mass: f64, radius: f64, speed: f64) -> Result<HertzCollision, ContactError> {
        let m = positive("effective mass", mass)?;
        let r = positive("effective radius", radius)?;
        let v = positive("impact speed", speed)?;
        let k = self.hertz_constant(r);
        let t_scale = (m / k).powf(0.4) * v.powf(-0.2);
        let d_scale = v * t_scale;
        let (tau, e, xmax, fmax) = dimensionless_collision(self.dissipation, self.no_tension);
        if !tau.is_finite() {
            return Err(ContactError::Overdamped { dissipation: self.dissipation, critical: f64::NAN });
        }
        // Force scale m * d_scale / t_scale^2 = K d_scale^(3/2).
        Ok(HertzCollision {
            time: tau * t_scale,
            restitution: e,
            max_overlap: xmax * d_scale,
            max_force: fmax * m * d_scale / (t_scale * t_scale),
        })
    }

    /// Velocity-Verlet stability limit of an isolated pair at impact speed `v`: `2/omega`
    /// with `omega^2 = k_tan / m*` and the tangent stiffness `dF/ddelta = 2 E* sqrt(R* delta)`
    /// at the maximum overlap (the stiffest point of the collision).
    pub fn critical_time_step(&self, mass: f64, radius: f64, speed: f64) -> Result<f64, ContactError> {
        let c = self.collision(mass, radius, speed)?;
        let k_tan = 2.0 * self.elastic_modulus * (radius * c.max_overlap).sqrt();
        Ok(2.0 * (mass / k_tan).sqrt())
    }
}

fn poisson(nu: f64) -> Result<f64, ContactError> {
    if nu.is_finite() && (-1.0..0.5).contains(&nu) {
        Ok(nu)
    } else {
        Err(ContactError::OutOfRange { name: "poissonRatio", value: nu, expected: "a number in [-1, 0.5)" })
    }
}

/// Effective elastic modulus of two bodies, `E* = [(1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2]^-1`.
/// `E_2 = f64::INFINITY` is a rigid body (`E* = E_1 / (1 - nu_1^2)`).
pub fn effective_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> Result<f64, ContactError> {
    let (e1, nu1, nu2) = (positive("youngsModulus", e1)?, poisson(nu1)?, poisson(nu2)?);
    if e2.is_nan() || e2 <= 0.0 {
        return Err(ContactError::OutOfRange {
            name: "youngsModulus",
            value: e2,
            expected: "a number > 0 (inf: rigid)",
        });
    }
    Ok(1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2))
}

/// Effective shear modulus of two bodies (Mindlin), `G* = [(2 - nu_1)/G_1 + (2 - nu_2)/G_2]^-1`
/// with `G_i = E_i / (2 (1 + nu_i))`. `E_2 = f64::INFINITY` is a rigid body.
pub fn effective_shear_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> Result<f64, ContactError> {
    let (e1, nu1, nu2) = (positive("youngsModulus", e1)?, poisson(nu1)?, poisson(nu2)?);
    if e2.is_nan() || e2 <= 0.0 {
        return Err(ContactError::OutOfRange {
            name: "youngsModulus",
            value: e2,
            expected: "a number > 0 (inf: rigid)",
        });
    }
    let g1 = e1 / (2.0 * (1.0 + nu1));
    let g2 = e2 / (2.0 * (1.0 + nu2));
    Ok(1.0 / ((2.0 - nu1) / g1 + (2.0 - nu2) / g2))
}

/// Rayleigh time step (LIGGGHTS' `pi R sqrt(rho/G) / (0.1631 nu + 0.8766)`): the time a
/// Rayleigh surface wave takes to cross a particle of radius `R`, density `rho`, shear
/// modulus `G` and Poisson ratio `nu`. DEM codes commonly use 10-40 % of it for Hertz
/// contacts.
pub fn rayleigh_time_step(
    radius: f64,
    density: f64,
    shear_modulus: f64,
    poisson_ratio: f64,
) -> Result<f64, ContactError> {
    let r = positive("radius", radius)?;
    let rho = positive("density", density)?;
    let g = positive("shearModulus", shear_modulus)?;
    let nu = poisson(poisson_ratio)?;
    Ok(PI * r * (rho / g).sqrt() / (0.1631 * nu + 0.8766))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn restitution_mapping_is_exact() {
        for e in [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.8, 0.9, 0.98, 0.999] {
            let d = mercurydpm_hertz_dissipation(e).unwrap();
            let (_, e_out, _, _) = dimensionless_collision(d, false);
            assert!((e_out - e).abs() < 1e-10, "e = {e}: d = {d} gives {e_out}");
        }
        assert_eq!(mercurydpm_hertz_dissipation(1.0).unwrap(), 0.0);
        assert!(mercurydpm_hertz_dissipation(0.0).is_err());
        assert!(mercurydpm_hertz_dissipation(1.01).is_err());
    }

    /// Elastic dimensionless solution against the closed forms: x_max = (5/4)^(2/5),
    /// peak force x_max^(3/2), contact time 2.94328 x_max.
    #[test]
    fn elastic_dimensionless_solution() {
        let (tau, e, xmax, fmax) = dimensionless_collision(0.0, false);
        let x0 = 1.25f64.powf(0.4);
        assert!(rel(xmax, x0) < 1e-9, "{xmax}");
        assert!(rel(fmax, x0.powf(1.5)) < 1e-8, "{fmax}");
        assert!(rel(tau, 2.94328 * x0) < 3e-6, "{tau}");
        assert!((e - 1.0).abs() < 1e-10);
    }

    /// Chung & Ooi test 1 glass (contact-verification.md 1.2): E* = 2.5e10, R* = 0.005,
    /// m* = 5.8643e-3, v = 20: delta_max 274.11 um, F_max 10697 N, t_c 40.34 us.
    #[test]
    fn chung_ooi_glass_closed_forms() {
        let law = HertzViscoelastic::new(2.5e10, 0.0).unwrap();
        let c = law.collision(5.8643e-3, 0.005, 20.0).unwrap();
        assert!(rel(c.max_overlap, 274.11e-6) < 2e-5, "{}", c.max_overlap);
        assert!(rel(c.max_force, 10697.0) < 5e-5, "{}", c.max_force);
        assert!(rel(c.time, 40.34e-6) < 2e-4, "{}", c.time);
        // Closed form for delta_max.
        let dm = (15.0 * 5.8643e-3 * 400.0 / (16.0 * 2.5e10 * 0.005f64.sqrt())).powf(0.4);
        assert!(rel(c.max_overlap, dm) < 1e-9);
        assert!(rel(law.force(dm, 0.0, 0.005, 1.0), c.max_force) < 1e-8);
    }

    #[test]
    fn material_moduli() {
        // Glass against glass: E* = 4.8e10 / (2 * 0.96) = 2.5e10; rigid wall: E / (1 - nu^2).
        assert!(rel(effective_modulus(4.8e10, 0.2, 4.8e10, 0.2).unwrap(), 2.5e10) < 1e-14);
        assert!(rel(effective_modulus(7.0e10, 0.3, f64::INFINITY, 0.3).unwrap(), 7.6923e10) < 1e-5);
        let s = HertzViscoelastic::from_material(4.8e10, 0.2, 1.0).unwrap();
        assert!(rel(s.elastic_modulus, 2.5e10) < 1e-14);
        // G* = G / (2 (2 - nu)) for two equal bodies.
        let g = 7.0e10 / (2.0 * 1.33);
        assert!(rel(effective_shear_modulus(7.0e10, 0.33, 7.0e10, 0.33).unwrap(), g / (2.0 * 1.67)) < 1e-14);
        assert!(rel(effective_shear_modulus(7.0e10, 0.33, f64::INFINITY, 0.33).unwrap(), g / 1.67) < 1e-14);
        assert!(effective_modulus(1.0, 0.6, 1.0, 0.3).is_err());
        assert!(effective_modulus(-1.0, 0.3, 1.0, 0.3).is_err());
    }

    #[test]
    fn window_force_limits() {
        let law = HertzViscoelastic::from_restitution(1e9, 0.7).unwrap();
        let (r, m, v, dt): (f64, f64, f64, f64) = (0.01, 0.1, -1.0, 1e-6);
        let a = v.abs() * dt;
        assert_eq!(law.window_force(0.01, v, dt, r, m), law.force(0.01, v, r, m));
        assert_eq!(law.window_force(-a / 2.0, v, dt, r, m), 0.0);
        assert!(law.window_force(-a / 2.0 + 1e-12, v, dt, r, m) > 0.0);
        // Spring part at u = a (delta -> a/2 from below): U(a)/a = (2/5) K a^(3/2).
        let elastic = HertzViscoelastic::new(1e9, 0.0).unwrap();
        let f = elastic.window_force(a / 2.0 * (1.0 - 1e-12), v, dt, r, m);
        assert!(rel(f, 0.4 * elastic.hertz_constant(r) * a.powf(1.5)) < 1e-9);
        // No motion: sharp boundary.
        assert_eq!(law.window_force(-1e-9, 0.0, dt, r, m), 0.0);
    }

    #[test]
    fn no_tension_mapping_and_clipping() {
        for e in [0.1, 0.5, 0.9, 0.98] {
            let law = HertzViscoelastic::from_restitution_without_tension(1e9, e).unwrap();
            assert!(law.no_tension);
            let c = law.collision(1.0, 0.01, 1.0).unwrap();
            assert!((c.restitution - e).abs() < 1e-9, "{e}: {}", c.restitution);
            assert!((law.restitution().unwrap() - e).abs() < 1e-9);
            // More dissipation is needed than with tension (no tensile phase).
            assert!(law.dissipation > mercurydpm_hertz_dissipation(e).unwrap());
        }
        let law = HertzViscoelastic::from_restitution_without_tension(1e9, 0.5).unwrap();
        // Separating fast at small overlap: the dashpot would pull; clipped to zero.
        assert_eq!(law.force(1e-9, 10.0, 0.01, 1.0), 0.0);
        assert!(law.with_no_tension(false).force(1e-9, 10.0, 0.01, 1.0) < 0.0);
        assert_eq!(law.window_force(-1e-9, 10.0, 1e-9, 0.01, 1.0), 0.0);
        assert_eq!(hertz_dissipation_without_tension(1.0).unwrap(), 0.0);
        assert!(hertz_dissipation_without_tension(0.0).is_err());
    }

    #[test]
    fn rayleigh_step() {
        // Glass: R = 0.01, rho = 2800, G = 4.8e10 / 2.4 = 2e10, nu = 0.2.
        let dt = rayleigh_time_step(0.01, 2800.0, 2e10, 0.2).unwrap();
        let expect = PI * 0.01 * (2800.0f64 / 2e10).sqrt() / (0.1631 * 0.2 + 0.8766);
        assert!(rel(dt, expect) < 1e-15);
        assert!(rayleigh_time_step(0.0, 1.0, 1.0, 0.2).is_err());
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(HertzViscoelastic::new(0.0, 0.1).is_err());
        assert!(HertzViscoelastic::new(1.0, -0.1).is_err());
        assert!(HertzViscoelastic::from_restitution(1.0, 0.0).is_err());
        assert!(HertzViscoelastic::from_material(1.0, 0.5, 0.9).is_err());
        let law = HertzViscoelastic::new(1.0, 0.0).unwrap();
        assert!(law.collision(0.0, 1.0, 1.0).is_err());
        assert!(law.collision(1.0, 1.0, 0.0).is_err());
    }
}
