//! The linear spring-dashpot normal law (Luding 2008; MercuryDPM's
//! `LinearViscoelasticNormalSpecies`).

use crate::{ContactError, Mask, Real, non_negative, positive};

crate::law_params! {
    /// Linear spring-dashpot normal force `f_n = k delta - gamma v_n`.
    ///
    /// - `stiffness` k: force per unit overlap (N/m).
    /// - `dissipation` gamma: force per unit normal relative velocity (N s/m).
    ///
    /// With reduced mass `m`, `omega0 = sqrt(k/m)`, `eta0 = gamma/(2m)` and
    /// `omega = sqrt(omega0^2 - eta0^2)`, a binary collision lasts `t_c = pi/omega` and has
    /// restitution `e = exp(-eta0 t_c)`. The force is not clipped at zero: at the end of a
    /// dissipative contact the dashpot is briefly tensile, which is what makes these closed forms
    /// exact (MercuryDPM's convention).
    ///
    /// The parameters are generic over [`Real`] so that the same formulas serve one contact
    /// (`f64`) and several side by side (lanes); the user-facing type is `LinearViscoelastic`
    /// (`f64`).
    pub struct LinearViscoelastic {
        /// Spring constant k (force / length).
        pub stiffness: real,
        /// Dashpot constant gamma (force / velocity).
        pub dissipation: real,
    }
}

impl<R: Real> LinearViscoelastic<R> {
    /// Normal force (positive = repulsive) at overlap `delta` and normal relative velocity
    /// `v_n` (negative while approaching).
    #[inline(always)]
    pub fn force(&self, overlap: R, v_n: R) -> R {
        self.stiffness * overlap - self.dissipation * v_n
    }

    /// Normal force of a velocity-Verlet force sample whose window `[t - dt/2, t + dt/2]`
    /// may contain the start or end of the contact.
    ///
    /// Velocity Verlet applies each force sample for one time step. When a contact begins or
    /// ends inside that window, charging the whole window (or none of it) makes an error of
    /// order dt in the collision: the dashpot's force jumps at the contact boundary. Here the
    /// sample is instead the average over the window of the force along the locally linear
    /// path `delta(t') = delta + |v_n| (t' - t)`: with `a = |v_n| dt` and `u = delta + a/2`
    /// (the overlap at the end of the window),
    ///
    /// - `delta >= a/2`: the whole window is in contact: [`Self::force`];
    /// - `u <= 0`: none of it is: zero;
    /// - otherwise: spring `k u^2 / (2a)` (the elastic energy at `u` over `a`) plus dashpot
    ///   `-(u/a) gamma v_n` (the dashpot acting for the fraction `u/a` of the window).
    ///
    /// The sample can therefore be non-zero at a small negative overlap (`delta > -a/2`). At
    /// dt = t_c/50 this makes the restitution error second order in dt and independent of
    /// where the contact starts within a step: 0.04 % instead of up to 0.9 % for e = 0.8.
    #[inline(always)]
    pub fn window_force(&self, overlap: R, v_n: R, dt: R) -> R {
        let z = R::zero();
        let a = v_n.abs() * dt;
        let half = R::splat(0.5) * a;
        let inside = overlap.ge(half);
        if inside.all() {
            // Every lane is in contact for the whole window (the common case).
            return self.force(overlap, v_n);
        }
        let u = overlap + half;
        // In the band a > 0 (u > 0 and overlap < a/2 imply it); elsewhere the band's value
        // is discarded.
        let w = u / a;
        let band = R::splat(0.5) * self.stiffness * u * w - w * self.dissipation * v_n;
        let band = R::select(u.le(z), z, band);
        R::select(inside, self.force(overlap, v_n), band)
    }

    /// The force sample of one step: [`Self::window_force`] with `window`, else the plain
    /// force in contact (`delta > 0`) and zero outside.
    #[inline(always)]
    pub fn sample(&self, overlap: R, v_n: R, dt: R, window: bool) -> R {
        if window {
            self.window_force(overlap, v_n, dt)
        } else {
            R::select(overlap.gt(R::zero()), self.force(overlap, v_n), R::zero())
        }
    }
}

impl LinearViscoelastic {
    /// A law with stiffness `k > 0` and dissipation `gamma >= 0`.
    pub fn new(stiffness: f64, dissipation: f64) -> Result<Self, ContactError> {
        Ok(Self {
            stiffness: positive("stiffness", stiffness)?,
            dissipation: non_negative("dissipation", dissipation)?,
        })
    }

    /// The law that gives a pair of **reduced mass** `m* = m1 m2 / (m1 + m2)` the collision
    /// time `tc` and restitution `e`: `gamma = -2 m* ln(e) / tc`, `k = m* ((pi/tc)^2 +
    /// (ln(e)/tc)^2)`. For two equal particles of mass `m`, `m* = m/2`: use
    /// [`Self::for_equal_particles`] with `m` itself rather than halving by hand.
    pub fn for_reduced_mass(tc: f64, restitution: f64, reduced_mass: f64) -> Result<Self, ContactError> {
        let tc = positive("collision time", tc)?;
        let m = positive("reduced mass", reduced_mass)?;
        if !(restitution > 0.0 && restitution <= 1.0) {
            return Err(ContactError::OutOfRange {
                name: "restitution",
                value: restitution,
                expected: "a number in (0, 1]",
            });
        }
        let ln_e = restitution.ln();
        let gamma = -2.0 * m * ln_e / tc;
        let k = m * ((std::f64::consts::PI / tc).powi(2) + (ln_e / tc).powi(2));
        Self::new(k, gamma)
    }

    /// The law that gives **two equal particles of mass `particle_mass`** the collision time
    /// `tc` and restitution `e` (reduced mass `particle_mass / 2`, [`Self::for_reduced_mass`]).
    /// This is MercuryDPM's `setCollisionTimeAndRestitutionCoefficient(tc, e, mass)`, whose
    /// `mass` is the harmonic-mean mass `2 m1 m2 / (m1 + m2)`: the particle mass for equal
    /// particles, twice the reduced mass in general.
    pub fn for_equal_particles(tc: f64, restitution: f64, particle_mass: f64) -> Result<Self, ContactError> {
        let m = positive("particle mass", particle_mass)?;
        Self::for_reduced_mass(tc, restitution, 0.5 * m)
    }

    /// [`Self::for_reduced_mass`] under its old name, which did not say which mass it takes.
    #[deprecated(note = "use `for_reduced_mass` (same arguments) or `for_equal_particles` (the particle mass)")]
    pub fn from_collision_time_and_restitution(
        tc: f64,
        restitution: f64,
        reduced_mass: f64,
    ) -> Result<Self, ContactError> {
        Self::for_reduced_mass(tc, restitution, reduced_mass)
    }

    /// [`Self::for_equal_particles`] under its old name, which hid the factor two between its
    /// mass and [`Self::for_reduced_mass`]'s.
    #[deprecated(note = "use `for_equal_particles` (same arguments)")]
    pub fn from_collision_time_restitution_and_mass(
        tc: f64,
        restitution: f64,
        mass: f64,
    ) -> Result<Self, ContactError> {
        Self::for_equal_particles(tc, restitution, mass)
    }

    /// Damped angular frequency `omega` for reduced mass `m`, or an error when overdamped.
    pub fn angular_frequency(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        let m = positive("reduced mass", reduced_mass)?;
        let eta = self.dissipation / (2.0 * m);
        let w2 = self.stiffness / m - eta * eta;
        if w2 > 0.0 {
            Ok(w2.sqrt())
        } else {
            Err(ContactError::Overdamped { dissipation: self.dissipation, critical: 2.0 * (self.stiffness * m).sqrt() })
        }
    }

    /// Collision time `t_c = pi / omega` of a pair with reduced mass `m`.
    pub fn collision_time(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        Ok(std::f64::consts::PI / self.angular_frequency(reduced_mass)?)
    }

    /// Restitution coefficient `e = exp(-eta0 t_c)` of a pair with reduced mass `m`.
    pub fn restitution(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        let tc = self.collision_time(reduced_mass)?;
        Ok((-self.dissipation / (2.0 * reduced_mass) * tc).exp())
    }

    /// Maximum overlap of a head-on collision with normal approach speed `v0`:
    /// `delta_max = (v0/omega0) exp(-(eta0/omega) atan(omega/eta0))`.
    pub fn max_overlap(&self, v0: f64, reduced_mass: f64) -> Result<f64, ContactError> {
        let w = self.angular_frequency(reduced_mass)?;
        let w0 = (self.stiffness / reduced_mass).sqrt();
        let eta = self.dissipation / (2.0 * reduced_mass);
        if eta == 0.0 {
            return Ok(v0 / w0);
        }
        Ok(v0 / w0 * (-(eta / w) * (w / eta).atan()).exp())
    }

    /// Stability limit of velocity Verlet for an isolated undamped pair, `2/omega0 =
    /// 2 sqrt(m/k)` (= 0.64 t_c). Dense packings are unstable well below it (about 0.26 t_c
    /// with 12 contacts per particle); use [`Self::recommended_time_step`] for production.
    pub fn critical_time_step(&self, reduced_mass: f64) -> f64 {
        2.0 * (reduced_mass / self.stiffness).sqrt()
    }

    /// MercuryDPM's recommended time step, `t_c / 50`.
    pub fn recommended_time_step(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        Ok(self.collision_time(reduced_mass)? / 50.0)
    }

    /// Elastic energy stored in the spring, `k delta^2 / 2`.
    #[inline]
    pub fn elastic_energy(&self, overlap: f64) -> f64 {
        0.5 * self.stiffness * overlap * overlap
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Silbert units example of contact-verification.md section 2.1 (values computed there
    /// independently): k = 2e5, gamma = 25, m_ij = 0.5.
    #[test]
    fn silbert_example_closed_forms() {
        let law = LinearViscoelastic::new(2e5, 25.0).unwrap();
        assert!(rel(law.collision_time(0.5).unwrap(), 4.97118e-3) < 1e-5);
        assert!(rel(law.restitution(0.5).unwrap(), 0.883133) < 1e-5);
        assert!(rel(law.max_overlap(1.0, 0.5).unwrap(), 1.48820e-3) < 1e-5);
    }

    #[test]
    fn helpers_round_trip() {
        let law = LinearViscoelastic::for_reduced_mass(1e-3, 0.8, 0.25).unwrap();
        assert!(rel(law.collision_time(0.25).unwrap(), 1e-3) < 1e-12);
        assert!(rel(law.restitution(0.25).unwrap(), 0.8) < 1e-12);
        let mdpm = LinearViscoelastic::for_equal_particles(1e-3, 0.8, 0.5).unwrap();
        assert_eq!(law, mdpm);
    }

    /// MercuryDPM's chute demo: tc = 2.5e-3, e = 0.8, mass of r = 1 mm at rho = 2000 gives
    /// k = 6.648, gamma = 7.48e-4 (mercurydpm-anchor.md section 5.3, derived there).
    #[test]
    fn chute_demo_parameters() {
        let m = 2000.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-9;
        let law = LinearViscoelastic::for_equal_particles(2.5e-3, 0.8, m).unwrap();
        assert!(rel(law.stiffness, 6.648) < 1e-3, "{}", law.stiffness);
        assert!(rel(law.dissipation, 7.48e-4) < 1e-3, "{}", law.dissipation);
    }

    #[test]
    fn window_force_is_continuous_and_exact_inside() {
        let law = LinearViscoelastic::new(100.0, 2.0).unwrap();
        let (v, dt) = (-0.5, 0.01);
        let a = 0.5 * 0.01;
        // Deep inside: plain law.
        assert_eq!(law.window_force(0.1, v, dt), law.force(0.1, v));
        // Continuous at both ends of the boundary band.
        let inner = law.window_force(a / 2.0, v, dt);
        let just_below = law.window_force(a / 2.0 - 1e-12, v, dt);
        assert!((inner - just_below).abs() < 1e-8);
        assert_eq!(law.window_force(-a / 2.0, v, dt), 0.0);
        assert!(law.window_force(-a / 2.0 + 1e-9, v, dt) > 0.0);
        // At zero overlap half the window is in contact: spring k (a/2)^2/(2a) = k a/8, half
        // the dashpot.
        let f0 = law.window_force(0.0, v, dt);
        assert!((f0 - (100.0 * a / 8.0 + 0.5 * 2.0 * 0.5)).abs() < 1e-12);
        // No relative motion: the plain law with the sharp boundary.
        assert_eq!(law.window_force(-1e-9, 0.0, dt), 0.0);
        assert_eq!(law.window_force(1e-9, 0.0, dt), law.force(1e-9, 0.0));
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(LinearViscoelastic::new(0.0, 0.0).is_err());
        assert!(LinearViscoelastic::new(1.0, -1.0).is_err());
        assert!(LinearViscoelastic::new(f64::NAN, 0.0).is_err());
        assert!(LinearViscoelastic::for_reduced_mass(1e-3, 0.0, 1.0).is_err());
        assert!(LinearViscoelastic::for_reduced_mass(1e-3, 1.5, 1.0).is_err());
        let over = LinearViscoelastic::new(1.0, 10.0).unwrap();
        assert!(matches!(over.collision_time(1.0), Err(ContactError::Overdamped { .. })));
    }
}
