//! Hertz with Tsuji's damping (Tsuji, Tanaka and Ishida, Powder Technol. 71 (1992) 239; the
//! `damping tsuji` of LAMMPS' `pair granular`, EDEM's and LIGGGHTS' Hertz-Mindlin), with
//! Mindlin's tangential spring.
//!
//! The normal force is Hertz's spring with the dashpot `alpha sqrt(m* k) v_n` on the secant
//! stiffness `k = (4/3) E* sqrt(R* delta)`: exactly the formula of [`HertzViscoelastic`] with
//! the dissipation `d = alpha` (so it is not written again: the law is a Hertz law, and it
//! runs on the vectorised kernel like every law). What Tsuji's law adds is the map from the
//! restitution coefficient `e` to the damping, the polynomial fit LAMMPS uses
//! (`pair_granular.cpp`):
//!
//! `alpha(e) = 1.2728 - 4.2783 e + 11.087 e^2 - 22.348 e^3 + 27.467 e^4 - 18.022 e^5 + 4.8218 e^6`.
//!
//! **Accuracy of the fit.** The restitution a Hertz contact with dashpot `d sqrt(m* k)`
//! actually has depends on `d` only, `e(d) = exp(-pi z / sqrt(1 - z^2))` with `z = d / sqrt 5`
//! (exact, see [`HertzViscoelastic`]; [`HertzViscoelastic::from_restitution`] inverts it).
//! With `d = alpha(e)` the realised restitution is not the one asked for: 0.928 for 0.9,
//! 0.778 for 0.7, 0.616 for 0.5, 0.440 for 0.3, 0.235 for 0.1 (the unit test
//! `fit_accuracy` tabulates it). LAMMPS measures the same (0.6161 at 0.5 on a two-sphere
//! impact, `testdata/lammps/tsuji_impact.csv`), so Tsuji's fit is accurate only near e = 1:
//! within 1 % of e for e >= 0.97, 3.2 % at 0.9. [`HertzViscoelastic::restitution`] of the
//! law returns the realised value; [`tsuji_restitution`] computes it.

use crate::{ContactError, HertzViscoelastic, MindlinFriction, Species, TangentialModel, restitution_in_range};

/// Tsuji's damping coefficient `alpha(e)` for restitution `e` in (0, 1] (LAMMPS' polynomial).
pub fn tsuji_damping(restitution: f64) -> Result<f64, ContactError> {
    let e = restitution_in_range(restitution)?;
    Ok(1.2728 - 4.2783 * e + 11.087 * e.powi(2) - 22.348 * e.powi(3) + 27.467 * e.powi(4) - 18.022 * e.powi(5)
        + 4.8218 * e.powi(6))
}

/// The restitution a Hertz-Tsuji contact set for `restitution` actually has (see the module
/// documentation).
pub fn tsuji_restitution(restitution: f64) -> Result<f64, ContactError> {
    HertzViscoelastic::new(1.0, tsuji_damping(restitution)?)?.restitution()
}

impl HertzViscoelastic {
    /// Hertz with Tsuji's damping for restitution `e` (effective modulus `E*`): the dashpot
    /// `alpha(e) sqrt(m* k)` of LAMMPS' `damping tsuji` ([`tsuji_damping`]).
    pub fn tsuji(elastic_modulus: f64, restitution: f64) -> Result<Self, ContactError> {
        Self::new(elastic_modulus, tsuji_damping(restitution)?)
    }
}

impl Species {
    /// Hertz-Mindlin with Tsuji's damping, as LAMMPS' `pair granular hertz/material E e nu
    /// tangential mindlin NULL x mu damping tsuji`: material Young's modulus `E` and Poisson
    /// ratio `nu` (`E* = E / (2 (1 - nu^2))`, `G* = G / (2 (2 - nu))`), normal dashpot
    /// `alpha(e) sqrt(m* k_n)`, Mindlin spring `k_t = 8 G* sqrt(R* delta)` with the tangential
    /// dashpot `x alpha(e) sqrt(m* k_n)` (LAMMPS: `x` times the normal damping), Coulomb `mu`.
    /// mercury's Mindlin dashpot is `d_t sqrt(m* k_t)`, so `d_t = x alpha sqrt(k_n / k_t) =
    /// x alpha sqrt(E* / (6 G*))` (the ratio of the two stiffnesses is a constant).
    pub fn hertz_mindlin_tsuji(
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
        restitution: f64,
        tangential_damping_ratio: f64,
        friction_coefficient: f64,
    ) -> Result<Self, ContactError> {
        let normal = HertzViscoelastic::from_material(youngs_modulus, poisson_ratio, 1.0)?;
        let normal = HertzViscoelastic::tsuji(normal.elastic_modulus, restitution)?;
        let g_star = crate::effective_shear_modulus(youngs_modulus, poisson_ratio, youngs_modulus, poisson_ratio)?;
        let d_t = crate::non_negative("tangentialDampingRatio", tangential_damping_ratio)?
            * normal.dissipation
            * (normal.elastic_modulus / (6.0 * g_star)).sqrt();
        let mindlin = MindlinFriction::new(g_star, d_t, friction_coefficient)?;
        Ok(Self::new(density, normal.into())?.with_tangential(TangentialModel::Mindlin(mindlin)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The realised restitution of Tsuji's fit, against the closed form of the Hertz dashpot
    /// and the numerically exact dimensionless collision.
    #[test]
    fn fit_accuracy() {
        for (e, realised) in [(0.1, 0.2350), (0.3, 0.4396), (0.5, 0.6161), (0.7, 0.7777), (0.9, 0.9284)] {
            let r = tsuji_restitution(e).unwrap();
            assert!((r - realised).abs() < 1e-4, "e = {e}: {r}");
            let d = tsuji_damping(e).unwrap();
            let (_, exact, _, _) = crate::hertz::dimensionless_collision(d, false);
            assert!((exact - r).abs() < 1e-9, "{exact} vs {r}");
        }
        assert!((tsuji_restitution(0.97).unwrap() / 0.97 - 1.0).abs() < 0.01);
        assert!(tsuji_damping(0.0).is_err());
    }

    /// LAMMPS' tangential dashpot `x alpha sqrt(m k_n)` equals mercury's Mindlin
    /// `d_t sqrt(m k_t)` at every overlap.
    #[test]
    fn tangential_damping_matches_lammps() {
        let s = Species::hertz_mindlin_tsuji(1.909859, 2.5e6, 0.3, 0.5, 1.0, 0.5).unwrap();
        let (crate::NormalModel::HertzianViscoelastic(h), TangentialModel::Mindlin(m)) =
            (s.normal, s.friction.tangential)
        else {
            panic!("Hertz-Mindlin expected");
        };
        let (r, mass) = (0.25, 0.5);
        for delta in [1e-4, 3e-3] {
            let kn = h.stiffness(delta, r);
            let kt = m.stiffness(delta, r);
            let lammps = 1.0 * h.dissipation * (mass * kn).sqrt();
            let mercury = m.dissipation * (mass * kt).sqrt();
            assert!((lammps / mercury - 1.0).abs() < 1e-12, "{lammps} vs {mercury}");
        }
        assert!((h.elastic_modulus - 2.5e6 / (2.0 * 0.91)).abs() < 1e-6);
    }
}
