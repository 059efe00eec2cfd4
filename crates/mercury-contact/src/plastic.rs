//! Luding's elasto-plastic, adhesive normal law (MercuryDPM's
//! `LinearPlasticViscoelasticNormalSpecies`) and its Walton-Braun variant.

use std::f64::consts::PI;

use crate::{ContactError, Real, non_negative, positive};

crate::law_params! {
    /// Luding's hysteretic spring (Luding 2008, Granular Matter 10:235) with a linear dashpot.
    ///
    /// Parameters (MercuryDPM's names in brackets):
    ///
    /// - `loading_stiffness` k1 (`loadingStiffness`, N/m): virgin loading, `f = k1 delta`;
    /// - `max_unloading_stiffness` k2 (`maxUnloadingStiffness`, N/m, `k2 >= k1`);
    /// - `cohesion_stiffness` kc (`cohesionStiffness`, N/m): the attractive branch `f = -kc delta`;
    /// - `max_penetration` phi (`maxPenetration`, dimensionless in (0, 1]): the overlap
    ///   `delta* = k2/(k2 - k1) phi 2R*` beyond which the unloading stiffness stays k2 ("fluid
    ///   branch");
    /// - `dissipation` gamma (`dissipation`, N s/m): `-gamma v_n` added to every branch;
    /// - `constant_unloading_stiffness` (`doConstantUnloadingStiffness`): Walton and Braun's law,
    ///   the unloading stiffness is k2 whatever the maximum overlap.
    ///
    /// With `delta_max` the largest overlap so far (history, capped at delta*), the unloading
    /// stiffness is `k2(delta_max) = k1 + (k2 - k1) delta_max / delta*` (Walton-Braun: k2), the
    /// force-free overlap `delta_0 = (1 - k1/k2(delta_max)) delta_max`, and the spring force
    ///
    /// `f = k2(delta_max) (delta - delta_0)`, but at least `-kc delta`.
    ///
    /// Reaching the cohesive limit moves `delta_max` (and so `delta_0`) so that the unloading
    /// branch passes through the current point, `delta_max = (k2 + kc)/(k2 - k1) delta`
    /// (MercuryDPM's update, with the current `k2(delta_max)`). At zero or negative overlap the
    /// force is zero. Energy: [`Self::elastic_energy`].
    pub struct LinearPlasticViscoelastic {
        /// Loading stiffness k1 (force / length).
        pub loading_stiffness: real,
        /// Maximum unloading stiffness k2 (force / length).
        pub max_unloading_stiffness: real,
        /// Cohesion stiffness kc (force / length).
        pub cohesion_stiffness: real,
        /// Dimensionless penetration depth phi at which k2 is reached.
        pub max_penetration: real,
        /// Dashpot constant gamma (force / velocity).
        pub dissipation: real,
        ;
        /// Walton-Braun: the unloading stiffness is always k2.
        pub constant_unloading_stiffness: flag,
    }
}

/// The current reversible branch of a plastic contact.
#[derive(Debug, Clone, Copy)]
struct Branch<R> {
    /// Unloading stiffness.
    k2: R,
    /// Force-free overlap.
    delta0: R,
}

impl<R: Real> LinearPlasticViscoelastic<R> {
    /// The overlap `delta* = k2/(k2 - k1) phi 2R*` at which the unloading stiffness reaches
    /// k2 (infinite when `k2 = k1`).
    #[inline(always)]
    pub fn fluid_overlap(&self, radius: R) -> R {
        let (k1, k2) = (self.loading_stiffness, self.max_unloading_stiffness);
        let ds = k2 / (k2 - k1) * self.max_penetration * R::splat(2.0) * radius;
        R::select(k2.gt(k1), ds, R::splat(f64::INFINITY))
    }

    #[inline(always)]
    fn branch(&self, max_overlap: R, radius: R) -> Branch<R> {
        let (k1, k2max) = (self.loading_stiffness, self.max_unloading_stiffness);
        let ds = self.fluid_overlap(radius);
        let variable = R::select(k2max.gt(k1), k1 + (k2max - k1) * (max_overlap / ds), k1);
        let k2 = R::select(self.constant_unloading_stiffness, k2max, variable);
        Branch { k2, delta0: (k2 - k1) / k2 * max_overlap }
    }

    /// Potential of the current reversible path, zero when separated:
    /// `U(delta) = int_0^delta f_rev(s) ds` with `f_rev = k2 (s - delta_0)` above the kink
    /// `delta_c = k2 delta_0 / (k2 + kc)` and `-kc s` below it.
    #[inline(always)]
    fn path_potential(&self, b: Branch<R>, overlap: R) -> R {
        let kc = self.cohesion_stiffness;
        let h = R::splat(0.5);
        let d = overlap.max_(R::zero());
        let dc = b.k2 * b.delta0 / (b.k2 + kc);
        let (e, ec) = (d - b.delta0, dc - b.delta0);
        let upper = -h * kc * dc * dc + h * b.k2 * (e * e - ec * ec);
        R::select(d.le(dc), -h * kc * d * d, upper)
    }

    /// Normal force, updating the maximum overlap in `max_overlap` (MercuryDPM's
    /// `computeNormalForce`; zero at non-positive overlap).
    #[inline(always)]
    pub fn force(&self, overlap: R, v_n: R, radius: R, max_overlap: &mut R) -> R {
        let touching = overlap.gt(R::zero());
        let mut mo = *max_overlap;
        let f = self.spring(overlap, radius, &mut mo) - self.dissipation * v_n;
        *max_overlap = R::select(touching, mo, *max_overlap);
        R::select(touching, f, R::zero())
    }

    #[inline(always)]
    fn spring(&self, overlap: R, radius: R, max_overlap: &mut R) -> R {
        let k1 = self.loading_stiffness;
        *max_overlap = R::select(overlap.gt(*max_overlap), overlap.min_(self.fluid_overlap(radius)), *max_overlap);
        let b = self.branch(*max_overlap, radius);
        let f = b.k2 * (overlap - b.delta0);
        let cohesive = -self.cohesion_stiffness * overlap;
        // On the cohesive branch k2 > k1 (on the virgin branch f = k1 delta >= -kc delta).
        let on_cohesive = f.lt(cohesive);
        let moved = (b.k2 + self.cohesion_stiffness) / (b.k2 - k1) * overlap;
        *max_overlap = R::select(on_cohesive, moved, *max_overlap);
        R::select(on_cohesive, cohesive, f)
    }

    /// Force sample of a velocity-Verlet window `[t - dt/2, t + dt/2]` that may contain the
    /// start or end of the contact (see [`crate::LinearViscoelastic::window_force`]): with
    /// `a = |v_n| dt`, `u = delta + a/2`, for `delta < a/2` the spring part is `W(u)/a`, the work
    /// of the spring along the path the window covers (approaching: reloading along the
    /// current branch up to `delta_max`, then virgin loading `k1`; separating: the current
    /// unloading path, [`LinearPlasticViscoelastic::elastic_energy`]), and the dashpot acts for the fraction `u/a`.
    #[inline(always)]
    pub fn window_force(&self, overlap: R, v_n: R, dt: R, radius: R, max_overlap: &mut R) -> R {
        let z = R::zero();
        let a = v_n.abs() * dt;
        let half = R::splat(0.5) * a;
        let inside = overlap.ge(half);
        let mut mo_in = *max_overlap;
        let f_in = self.force(overlap, v_n, radius, &mut mo_in);
        let u = overlap + half;
        let in_band = !inside & u.gt(z);
        let mo0 = *max_overlap;
        let mo = R::select(overlap.gt(mo0), overlap.min_(self.fluid_overlap(radius)), mo0);
        let b = self.branch(mo, radius);
        let reload = self.path_potential(b, mo) + R::splat(0.5) * self.loading_stiffness * (u * u - mo * mo);
        let work = R::select(v_n.lt(z) & u.gt(mo), reload, self.path_potential(b, u));
        let f_band = (work - u * self.dissipation * v_n) / a;
        *max_overlap = R::select(inside, mo_in, R::select(in_band, mo, mo0));
        R::select(inside, f_in, R::select(in_band, f_band, z))
    }

    /// The force sample of one step (see [`crate::LinearViscoelastic::sample`]).
    #[inline(always)]
    pub fn sample(&self, overlap: R, v_n: R, dt: R, radius: R, window: bool, max_overlap: &mut R) -> R {
        if window {
            self.window_force(overlap, v_n, dt, radius, max_overlap)
        } else {
            self.force(overlap, v_n, radius, max_overlap)
        }
    }
}

impl LinearPlasticViscoelastic {
    /// Luding's law (variable unloading stiffness). Requires `k1 > 0`, `k2 >= k1`, `kc >= 0`,
    /// `0 < phi <= 1`, `gamma >= 0`.
    pub fn new(
        loading_stiffness: f64,
        max_unloading_stiffness: f64,
        cohesion_stiffness: f64,
        max_penetration: f64,
        dissipation: f64,
    ) -> Result<Self, ContactError> {
        let k1 = positive("loadingStiffness", loading_stiffness)?;
        let k2 = positive("maxUnloadingStiffness", max_unloading_stiffness)?;
        if k2 < k1 {
            return Err(ContactError::OutOfRange {
                name: "maxUnloadingStiffness",
                value: k2,
                expected: "a number >= loadingStiffness",
            });
        }
        let phi = positive("maxPenetration", max_penetration)?;
        if phi > 1.0 {
            return Err(ContactError::OutOfRange {
                name: "maxPenetration",
                value: phi,
                expected: "a number in (0, 1]",
            });
        }
        Ok(Self {
            loading_stiffness: k1,
            max_unloading_stiffness: k2,
            cohesion_stiffness: non_negative("cohesionStiffness", cohesion_stiffness)?,
            max_penetration: phi,
            dissipation: non_negative("dissipation", dissipation)?,
            constant_unloading_stiffness: false,
        })
    }

    /// Walton and Braun's law: the same parameters, unloading always with k2 (MercuryDPM's
    /// `doConstantUnloadingStiffness`). `phi` still caps the maximum overlap at delta*, as
    /// in MercuryDPM; with `phi = 1` the cap is beyond any physical overlap.
    pub fn walton_braun(
        loading_stiffness: f64,
        unloading_stiffness: f64,
        cohesion_stiffness: f64,
        max_penetration: f64,
        dissipation: f64,
    ) -> Result<Self, ContactError> {
        let mut law =
            Self::new(loading_stiffness, unloading_stiffness, cohesion_stiffness, max_penetration, dissipation)?;
        law.constant_unloading_stiffness = true;
        Ok(law)
    }

    /// Elastic (recoverable) energy at `overlap` given the maximum overlap so far: the work
    /// the contact returns when unloaded from `overlap` to separation along its current path,
    /// `U = int_0^delta f_rev(s) ds` (`f_rev`: the unloading branch `k2 (s - delta_0)` down
    /// to where it meets the cohesive branch `-kc s`). Negative where the cohesive branch
    /// makes separating cost energy; zero when separated. (MercuryDPM reports
    /// `k1 delta^2 / 2`, which its source marks as not correct.)
    #[inline]
    pub fn elastic_energy(&self, overlap: f64, radius: f64, max_overlap: f64) -> f64 {
        self.path_potential(self.branch(max_overlap, radius), overlap)
    }

    /// Closed-form restitution of an undamped collision (`gamma = 0`, `kc = 0`) at impact
    /// speed `v`: `delta_max = v sqrt(m*/k1)`; below delta* `e = sqrt(k1 / k2(delta_max))`;
    /// beyond it (fluid branch) `e^2 = 1 - k1 delta*^2 (1 - k1/k2) / (m* v^2)`.
    pub fn restitution_at(&self, mass: f64, radius: f64, speed: f64) -> Result<f64, ContactError> {
        let m = positive("effective mass", mass)?;
        let r = positive("effective radius", radius)?;
        let v = positive("impact speed", speed)?;
        if self.dissipation != 0.0 || self.cohesion_stiffness != 0.0 {
            return Err(ContactError::NotApplicable {
                quantity: "closed-form restitution",
                law: "LinearPlasticViscoelastic",
                missing: "dissipation = 0 and cohesionStiffness = 0",
            });
        }
        let (k1, k2) = (self.loading_stiffness, self.max_unloading_stiffness);
        let dmax = v * (m / k1).sqrt();
        let ds = self.fluid_overlap(r);
        if dmax <= ds {
            Ok((k1 / self.branch(dmax, r).k2).sqrt())
        } else {
            // Virgin loading reaches delta*; the loss is the area between the k1 line and
            // the k2 branch through (delta*, k1 delta*).
            Ok((1.0 - k1 * ds * ds * (1.0 - k1 / k2) / (m * v * v)).sqrt())
        }
    }

    /// Duration of the repulsive phase of an undamped, non-cohesive Walton-Braun collision
    /// whose maximum overlap stays below delta*, `pi/2 (1/omega_1 + 1/omega_2)` with
    /// `omega_i = sqrt(k_i/m*)` (loading quarter period with k1, unloading with k2 down to the
    /// force-free overlap `delta_0 > 0`, where the particles separate with restitution
    /// `sqrt(k1/k2)`); other cases depend on the impact velocity or have no closed form.
    pub fn collision_time(&self, mass: f64) -> Result<f64, ContactError> {
        let m = positive("effective mass", mass)?;
        if !self.constant_unloading_stiffness || self.dissipation != 0.0 || self.cohesion_stiffness != 0.0 {
            return Err(ContactError::NotApplicable {
                quantity: "collision time",
                law: "LinearPlasticViscoelastic",
                missing: "constant unloading stiffness, dissipation = 0 and cohesionStiffness = 0",
            });
        }
        Ok(0.5 * PI * ((m / self.loading_stiffness).sqrt() + (m / self.max_unloading_stiffness).sqrt()))
    }

    /// Velocity-Verlet stability limit of an isolated pair, `2 sqrt(m*/k2)` (the stiffest
    /// branch).
    pub fn critical_time_step(&self, mass: f64) -> f64 {
        2.0 * (mass / self.max_unloading_stiffness).sqrt()
    }

    /// MercuryDPM's `computeTimeStep`: a fiftieth of the collision time of the stiffest
    /// branch, `0.02 pi / sqrt(k2/m* - (gamma/(2 m*))^2)`.
    pub fn recommended_time_step(&self, mass: f64) -> Result<f64, ContactError> {
        let m = positive("effective mass", mass)?;
        let w2 = self.max_unloading_stiffness / m - (self.dissipation / (2.0 * m)).powi(2);
        if w2 > 0.0 {
            Ok(0.02 * PI / w2.sqrt())
        } else {
            Err(ContactError::Overdamped {
                dissipation: self.dissipation,
                critical: 2.0 * (self.max_unloading_stiffness * m).sqrt(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> LinearPlasticViscoelastic {
        LinearPlasticViscoelastic::new(1e3, 5e3, 500.0, 0.05, 0.0).unwrap()
    }

    #[test]
    fn loading_unloading_cohesion_branches() {
        let l = law();
        let r = 0.5e-3;
        let ds = l.fluid_overlap(r);
        assert!((ds - 5.0 / 4.0 * 0.05 * 1e-3).abs() < 1e-18);
        let mut dmax = 0.0;
        // Virgin loading: k1 delta.
        let d1 = 0.4 * ds;
        assert!((l.force(d1, 0.0, r, &mut dmax) - 1e3 * d1).abs() < 1e-12);
        assert_eq!(dmax, d1);
        // Unloading with k2(dmax) = k1 + (k2 - k1) 0.4 = 2600.
        let k2 = 1e3 + 4e3 * 0.4;
        let d0 = (k2 - 1e3) / k2 * d1;
        let d = 0.9 * d1;
        assert!((l.force(d, 0.0, r, &mut dmax) - k2 * (d - d0)).abs() < 1e-12);
        assert_eq!(dmax, d1);
        // Below the kink: cohesive branch -kc delta, and dmax moves.
        let d = 0.3 * d1;
        let f = l.force(d, 0.0, r, &mut dmax);
        assert!((f + 500.0 * d).abs() < 1e-15);
        assert!((dmax - (k2 + 500.0) / (k2 - 1e3) * d).abs() < 1e-15);
        // Beyond delta*: dmax capped, stiffness k2.
        let mut dmax = 0.0;
        let f = l.force(2.0 * ds, 0.0, r, &mut dmax);
        assert_eq!(dmax, ds);
        let d0 = (5e3 - 1e3) / 5e3 * ds;
        assert!((f - 5e3 * (2.0 * ds - d0)).abs() < 1e-9);
        // Zero overlap: nothing.
        assert_eq!(l.force(0.0, -1.0, r, &mut dmax), 0.0);
    }

    #[test]
    fn energy_is_the_integral_of_the_unloading_path() {
        let l = law();
        let r = 0.5e-3;
        let dmax = 0.6 * l.fluid_overlap(r);
        // Integrate f_rev from 0 to delta numerically (no history change while integrating).
        let delta = 0.95 * dmax;
        let n = 200_000;
        let mut w = 0.0;
        for k in 0..n {
            let s = (k as f64 + 0.5) / n as f64 * delta;
            let mut m = dmax;
            w += l.spring(s, r, &mut m) * delta / n as f64;
        }
        let u = l.elastic_energy(delta, r, dmax);
        assert!((w - u).abs() < 1e-6 * u.abs().max(1e-30), "{w} vs {u}");
        assert_eq!(l.elastic_energy(0.0, r, dmax), 0.0);
    }

    #[test]
    fn closed_forms() {
        let wb = LinearPlasticViscoelastic::walton_braun(1e3, 4e3, 0.0, 1.0, 0.0).unwrap();
        let m = 1e-3;
        let tc = wb.collision_time(m).unwrap();
        assert!((tc - 0.5 * PI * ((m / 1e3f64).sqrt() + (m / 4e3f64).sqrt())).abs() < 1e-15);
        assert!((wb.restitution_at(m, 1e-3, 0.1).unwrap() - 0.5).abs() < 1e-15);
        assert!(law().collision_time(m).is_err());
        assert!(
            LinearPlasticViscoelastic::new(1.0, 2.0, 1.0, 0.1, 0.0).unwrap().restitution_at(1.0, 1.0, 1.0).is_err()
        );
        assert!(wb.recommended_time_step(m).unwrap() > 0.0);
        assert_eq!(wb.critical_time_step(m), 2.0 * (m / 4e3f64).sqrt());
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(LinearPlasticViscoelastic::new(0.0, 1.0, 0.0, 0.1, 0.0).is_err());
        assert!(LinearPlasticViscoelastic::new(2.0, 1.0, 0.0, 0.1, 0.0).is_err());
        assert!(LinearPlasticViscoelastic::new(1.0, 2.0, -1.0, 0.1, 0.0).is_err());
        assert!(LinearPlasticViscoelastic::new(1.0, 2.0, 0.0, 0.0, 0.0).is_err());
        assert!(LinearPlasticViscoelastic::new(1.0, 2.0, 0.0, 1.5, 0.0).is_err());
        assert!(LinearPlasticViscoelastic::new(1.0, 2.0, 0.0, 0.5, -1.0).is_err());
        let e = LinearPlasticViscoelastic::new(2.0, 1.0, 0.0, 0.1, 0.0).unwrap_err();
        assert!(e.to_string().contains("maxUnloadingStiffness"));
    }
}
