//! Adhesion: MercuryDPM's linear reversible and irreversible laws and a linear JKR law.

use std::f64::consts::PI;

use crate::interaction::ContactHistory;
use crate::{ContactError, Mask, Real, harmonic_mean, positive};

crate::law_params! {
    /// Linear short-range adhesion (MercuryDPM's `ReversibleAdhesiveSpecies` and
    /// `IrreversibleAdhesiveSpecies`), added to the normal force:
    ///
    /// - in contact (`delta >= 0`): `f_a = -f_max`;
    /// - within reach (`-f_max/k_a < delta < 0`): `f_a = -(k_a delta + f_max)`, which falls
    ///   linearly from `-f_max` at touching to zero at `delta = -f_max/k_a`;
    /// - beyond: zero.
    ///
    /// `max_force` f_max (N, MercuryDPM's `adhesionForceMax`), `stiffness` k_a (N/m,
    /// `adhesionStiffness`). The reversible law acts whenever the pair is within reach; the
    /// irreversible one only after the pair has touched once (`ContactHistory::bonded`), so a pair
    /// that approaches from far feels nothing until contact, and separating it costs the bond
    /// energy `f_max^2 / (2 k_a)`.
    ///
    /// Elastic energy (the potential, zero when separated): `-(k_a/2)(delta + f_max/k_a)^2` within
    /// reach and `-f_max delta - f_max^2/(2 k_a)` in contact (MercuryDPM's
    /// `IrreversibleAdhesiveInteraction::getElasticEnergy`).
    pub struct LinearAdhesion {
        /// Largest adhesive force f_max (force).
        pub max_force: real,
        /// Adhesive stiffness k_a (force / length).
        pub stiffness: real,
    }
}

impl<R: Real> LinearAdhesion<R> {
    /// Adhesive force (negative = attractive) at `overlap`.
    #[inline(always)]
    pub fn force(&self, overlap: R) -> R {
        linear_tail(self.max_force, self.stiffness, overlap)
    }
}

impl LinearAdhesion {
    /// Adhesion with `f_max > 0`, `k_a > 0`.
    pub fn new(max_force: f64, stiffness: f64) -> Result<Self, ContactError> {
        Ok(Self {
            max_force: positive("adhesionForceMax", max_force)?,
            stiffness: positive("adhesionStiffness", stiffness)?,
        })
    }

    /// Reach beyond touching, `f_max / k_a` (length).
    #[inline]
    pub fn reach(&self) -> f64 {
        self.max_force / self.stiffness
    }

    /// Potential energy at `overlap` (zero when separated).
    #[inline]
    pub fn elastic_energy(&self, overlap: f64) -> f64 {
        linear_potential(self.max_force, self.stiffness, overlap)
    }

    fn mix(&self, o: &Self) -> Self {
        Self {
            max_force: harmonic_mean(self.max_force, o.max_force),
            stiffness: harmonic_mean(self.stiffness, o.stiffness),
        }
    }
}

#[inline(always)]
fn linear_tail<R: Real>(fa: R, ka: R, overlap: R) -> R {
    let z = R::zero();
    R::select(overlap.ge(z), -fa, (-(ka * overlap + fa)).min_(z))
}

// ----- onset treatment of the adhesive laws (issue 16) -----
//
// Velocity Verlet applies each force sample for one step, the window `[t - dt/2, t + dt/2]`.
// `LinearViscoelastic::window_force` charges a contact that begins or ends inside the window
// only for the part of it that is in contact: the average of the force over the window along
// the locally linear path `delta(t') = delta + |v_n| (t' - t)`. The functions below do the
// same for the adhesive force, whose profile has kinks at touching (`delta = 0`) and at the
// reach (`delta = -f_max/k_a`), and (irreversible law, before the first contact) a jump of
// `-f_max` at touching. Without it the error of an adhesive collision depends on where in a
// step these points fall (first order in dt for the jump, an irregular second order for the
// kinks). The adhesive force is conservative, `f_a = dV/d delta` with the potential `V` of
// `linear_potential`, so the window average is `(V(delta + a/2) - V(delta - a/2)) / a`,
// `a = |v_n| dt`; away from the kinks the force is linear in delta and the average equals
// the plain force at the window's centre, which is used there (no cancellation for small a).
// Self-contained on purpose: the contact-kernel rewrite (issue 18) calls the same
// `AdhesionModel::apply` with the same `window` argument.

/// The average of the linear adhesive force over the window `[delta - a/2, delta + a/2]`
/// (the plain force where the window holds no kink, or where `a <= 0`).
#[inline(always)]
fn linear_tail_window<R: Real>(fa: R, ka: R, overlap: R, a: R) -> R {
    let z = R::zero();
    let half = R::splat(0.5) * a;
    let reach = fa / ka;
    let (lo, hi) = (overlap - half, overlap + half);
    let straddles = |kink: R| lo.lt(kink) & hi.gt(kink);
    let average = a.gt(z) & (straddles(z) | straddles(-reach));
    let plain = linear_tail(fa, ka, overlap);
    if !average.any() {
        return plain;
    }
    let a = R::select(average, a, R::splat(1.0));
    R::select(average, (linear_potential(fa, ka, hi) - linear_potential(fa, ka, lo)) / a, plain)
}

#[inline(always)]
fn linear_potential<R: Real>(fa: R, ka: R, overlap: R) -> R {
    let z = R::zero();
    let reach = fa / ka;
    let t = overlap + reach;
    let within = R::select(overlap.gt(-reach), R::splat(-0.5) * ka * (t * t), z);
    R::select(overlap.ge(z), -fa * overlap - R::splat(0.5) * fa * reach, within)
}

crate::law_params! {
    /// Linear JKR adhesion (MercuryDPM's `JKRAdhesiveSpecies`, "simplified linear JKR"): the law of
    /// [`LinearAdhesion`] (reversible) with the pull-off force of Johnson, Kendall and Roberts,
    ///
    /// `f_max = (3/2) pi w R*`,
    ///
    /// so that the largest tensile force the pair can sustain is exactly the JKR pull-off force
    /// (with an elastic normal law the repulsive part vanishes at touching, where the total force
    /// is `-f_max`). The tail stiffness is `k_a = f_max / delta_c`, so the reach `delta_c` is a
    /// material parameter independent of the particle size (MercuryDPM instead keeps `k_a` fixed,
    /// so its reach grows with R*; a fixed reach is what lets [`crate::PairLaw::range`] bound the
    /// interaction distance without knowing the radii).
    ///
    /// - `surface_energy` w (J/m^2 = N/m, MercuryDPM's `surfaceEnergy`): the work of adhesion;
    /// - `reach` delta_c (m): the separation at which the attraction vanishes.
    ///
    /// Energy as for [`LinearAdhesion`]: the bond energy is `f_max delta_c / 2`.
    pub struct JkrAdhesion {
        /// Work of adhesion w (energy / area).
        pub surface_energy: real,
        /// Reach delta_c (length).
        pub reach: real,
    }
}

impl<R: Real> JkrAdhesion<R> {
    /// Pull-off force `(3/2) pi w R*`.
    #[inline(always)]
    pub fn pull_off_force(&self, radius: R) -> R {
        R::splat(1.5 * PI) * self.surface_energy * radius
    }

    /// Adhesive force at `overlap` for effective radius `R*`.
    #[inline(always)]
    pub fn force(&self, overlap: R, radius: R) -> R {
        let fa = self.pull_off_force(radius);
        linear_tail(fa, fa / self.reach, overlap)
    }
}

impl JkrAdhesion {
    /// JKR adhesion with `w > 0` and reach `delta_c > 0`.
    pub fn new(surface_energy: f64, reach: f64) -> Result<Self, ContactError> {
        Ok(Self {
            surface_energy: positive("surfaceEnergy", surface_energy)?,
            reach: positive("adhesionReach", reach)?,
        })
    }

    /// Potential energy at `overlap` (zero when separated).
    #[inline]
    pub fn elastic_energy(&self, overlap: f64, radius: f64) -> f64 {
        let fa = self.pull_off_force(radius);
        linear_potential(fa, fa / self.reach, overlap)
    }

    fn mix(&self, o: &Self) -> Self {
        Self {
            surface_energy: harmonic_mean(self.surface_energy, o.surface_energy),
            reach: harmonic_mean(self.reach, o.reach),
        }
    }
}

/// The adhesive part of a species or pair.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AdhesionModel<R: Real = f64> {
    /// No adhesion.
    #[default]
    None,
    /// [`LinearAdhesion`], acting whenever within reach (MercuryDPM's `ReversibleAdhesive`).
    Reversible(LinearAdhesion<R>),
    /// [`LinearAdhesion`], the tail acting only after first contact (`IrreversibleAdhesive`).
    Irreversible(LinearAdhesion<R>),
    /// [`JkrAdhesion`] (`JKRAdhesive`), reversible.
    Jkr(JkrAdhesion<R>),
}

impl<R: Real> AdhesionModel<R> {
    /// Adhesive force of one contact sample, updating the bond. `window` is `a = |v_n| dt`
    /// when the integrator resolves the contact boundary within the step (mercury's default;
    /// `None`, or lanes with `a <= 0`, reproduce MercuryDPM): the force is then the average
    /// over the window `[delta - a/2, delta + a/2]` wherever it contains a kink of the law
    /// (touching, the reach), and an unbonded irreversible pair feels `-f_max` for the
    /// fraction of the window it is in contact, `(delta + a/2)/a` clamped to `[0, 1]`, and
    /// is bonded from the sample whose window reaches contact.
    #[inline(always)]
    pub fn force(&self, overlap: R, radius: R, window: Option<R>, bonded: &mut R::Bool) -> R {
        let z = R::zero();
        match self {
            Self::None => z,
            Self::Reversible(a) => match window {
                Some(w) => linear_tail_window(a.max_force, a.stiffness, overlap, w),
                None => a.force(overlap),
            },
            Self::Jkr(j) => match window {
                Some(w) => {
                    let fa = j.pull_off_force(radius);
                    linear_tail_window(fa, fa / j.reach, overlap, w)
                }
                None => j.force(overlap, radius),
            },
            Self::Irreversible(a) => {
                let was = *bonded;
                match window {
                    None => {
                        *bonded = was | overlap.ge(z);
                        R::select(*bonded, a.force(overlap), z)
                    }
                    Some(w) => {
                        let one = R::splat(1.0);
                        let has = w.gt(z);
                        // Not yet bonded: nothing before touching, -f_max after; the window's
                        // in-contact fraction of it (also when this sample's centre is already
                        // past touching, which the bond alone would charge in full).
                        let inside = overlap / R::select(has, w, one) + R::splat(0.5);
                        let inside = R::select(inside.lt(z), z, inside);
                        let inside = R::select(inside.gt(one), one, inside);
                        *bonded = was | (has & inside.gt(z)) | (!has & overlap.ge(z));
                        let windowed = linear_tail_window(a.max_force, a.stiffness, overlap, w);
                        let unbonded = R::select(has, -a.max_force * inside, R::select(*bonded, a.force(overlap), z));
                        R::select(was, windowed, unbonded)
                    }
                }
            }
        }
    }
}

impl AdhesionModel {
    /// MercuryDPM's name of the kind ("", "ReversibleAdhesive", "IrreversibleAdhesive",
    /// "JKRAdhesive").
    pub fn kind(&self) -> &'static str {
        match self {
            Self::None => "",
            Self::Reversible(_) => "ReversibleAdhesive",
            Self::Irreversible(_) => "IrreversibleAdhesive",
            Self::Jkr(_) => "JKRAdhesive",
        }
    }

    /// How far beyond touching (as a positive distance) the law attracts.
    pub fn range(&self) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Reversible(a) | Self::Irreversible(a) => a.reach(),
            Self::Jkr(j) => j.reach,
        }
    }

    /// Whether the law keeps state between steps (the irreversible bond).
    pub fn has_history(&self) -> bool {
        matches!(self, Self::Irreversible(_))
    }

    /// Mixes two adhesion laws of the same kind (harmonic means); with no adhesion on either
    /// side there is none; different kinds: `Err((kind_a, kind_b))`.
    pub fn mix(&self, o: &Self) -> Result<Self, (&'static str, &'static str)> {
        Ok(match (self, o) {
            (Self::None, _) | (_, Self::None) => Self::None,
            (Self::Reversible(a), Self::Reversible(b)) => Self::Reversible(a.mix(b)),
            (Self::Irreversible(a), Self::Irreversible(b)) => Self::Irreversible(a.mix(b)),
            (Self::Jkr(a), Self::Jkr(b)) => Self::Jkr(a.mix(b)),
            (a, b) => return Err((a.kind(), b.kind())),
        })
    }

    /// Potential energy at `overlap` with `history` (zero for an unbonded irreversible pair).
    #[inline]
    pub fn elastic_energy(&self, overlap: f64, radius: f64, history: &ContactHistory) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Reversible(a) => a.elastic_energy(overlap),
            Self::Irreversible(a) => {
                if history.bonded {
                    a.elastic_energy(overlap)
                } else {
                    0.0
                }
            }
            Self::Jkr(j) => j.elastic_energy(overlap, radius),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Force and energy of one sample (the force updates the bond first).
    trait Apply {
        fn apply(&self, d: f64, r: f64, w: Option<f64>, h: &mut ContactHistory) -> (f64, f64);
    }

    impl Apply for AdhesionModel {
        fn apply(&self, d: f64, r: f64, w: Option<f64>, h: &mut ContactHistory) -> (f64, f64) {
            let f = self.force(d, r, w, &mut h.bonded);
            (f, self.elastic_energy(d, r, h))
        }
    }

    #[test]
    fn reversible_force_and_potential() {
        let a = LinearAdhesion::new(2.0, 100.0).unwrap();
        assert_eq!(a.reach(), 0.02);
        assert_eq!(a.force(0.01), -2.0);
        assert_eq!(a.force(0.0), -2.0);
        assert!((a.force(-0.01) + 1.0).abs() < 1e-15);
        assert_eq!(a.force(-0.03), 0.0);
        // Potential: continuous, derivative = force, bond energy f^2/(2k) = 0.02.
        assert!((a.elastic_energy(0.0) + 0.02).abs() < 1e-15);
        assert_eq!(a.elastic_energy(-0.02), 0.0);
        let h = 1e-7;
        for d in [-0.015, -0.005, 0.003] {
            let num = (a.elastic_energy(d + h) - a.elastic_energy(d - h)) / (2.0 * h);
            assert!((num - a.force(d)).abs() < 1e-6, "{d}: {num} vs {}", a.force(d));
        }
    }

    #[test]
    fn jkr_pull_off_force_is_exact() {
        let j = JkrAdhesion::new(0.05, 1e-6).unwrap();
        let r = 2e-3;
        let fpo = 1.5 * PI * 0.05 * r;
        assert_eq!(j.pull_off_force(r), fpo);
        assert_eq!(j.force(0.0, r), -fpo);
        assert_eq!(j.force(-1e-6, r), 0.0);
        // The largest tensile force over the whole law is the pull-off force.
        let worst = (0..=2000).map(|k| j.force(-1.5e-6 + k as f64 * 1e-9, r)).fold(0.0f64, f64::min);
        assert_eq!(worst, -fpo);
        assert_eq!(AdhesionModel::Jkr(j).range(), 1e-6);
    }

    #[test]
    fn irreversible_needs_a_first_contact() {
        let m = AdhesionModel::Irreversible(LinearAdhesion::new(1.0, 10.0).unwrap());
        let mut h = ContactHistory::default();
        assert_eq!(m.force(-0.05, 1.0, None, &mut h.bonded), 0.0);
        assert!(!h.bonded);
        let f = m.force(0.0, 1.0, None, &mut h.bonded);
        assert_eq!(f, -1.0);
        assert!(h.bonded);
        let f = m.force(-0.05, 1.0, None, &mut h.bonded);
        assert!((f + 0.5).abs() < 1e-15);
        assert!(m.elastic_energy(-0.05, 1.0, &h) < 0.0);
        // Window band before the first contact: the in-contact fraction of -f_max, and the
        // window reached contact, so the pair is bonded.
        let mut h = ContactHistory::default();
        let f = m.force(-0.25e-3, 1.0, Some(1e-3), &mut h.bonded);
        assert!((f + 0.25).abs() < 1e-12);
        assert!(h.bonded);
        // A first sample whose centre is already past touching still charges only the
        // in-contact fraction (0.7 of the window here), not the whole -f_max.
        let mut h = ContactHistory::default();
        let (f, _) = m.apply(0.2e-3, 1.0, Some(1e-3), &mut h);
        assert!((f + 0.7).abs() < 1e-12, "{f}");
        assert!(h.bonded);
        // A window that does not reach contact: nothing, and no bond.
        let mut h = ContactHistory::default();
        assert_eq!(m.apply(-0.6e-3, 1.0, Some(1e-3), &mut h).0, 0.0);
        assert!(!h.bonded);
    }

    /// The windowed adhesive force is the average of the force over the window along the
    /// linear path (midpoint rule with many points), wherever the window holds a kink
    /// (touching at 0, the reach at -0.1), and the plain force elsewhere.
    #[test]
    fn window_force_is_the_window_average() {
        let (fa, ka) = (2.0, 20.0);
        let laws = [
            (AdhesionModel::Reversible(LinearAdhesion::new(fa, ka).unwrap()), 1.0),
            (AdhesionModel::Jkr(JkrAdhesion::new(fa / (1.5 * PI * 0.3), fa / ka).unwrap()), 0.3),
        ];
        for (law, radius) in laws {
            for a in [1e-3, 0.02, 0.3] {
                for k in 0..=200 {
                    let d = -0.25 + 0.3 * k as f64 / 200.0;
                    let (f, _) = law.apply(d, radius, Some(a), &mut ContactHistory::default());
                    let n = 20_000;
                    let avg = (0..n)
                        .map(|i| {
                            let x = d - 0.5 * a + a * (i as f64 + 0.5) / n as f64;
                            law.apply(x, radius, None, &mut ContactHistory::default()).0
                        })
                        .sum::<f64>()
                        / n as f64;
                    assert!((f - avg).abs() < 1e-6 * fa, "{law:?} a = {a}, delta = {d}: {f} vs {avg}");
                }
            }
        }
        // The bonded irreversible pair leaves through the same windowed tail.
        let m = AdhesionModel::Irreversible(LinearAdhesion::new(fa, ka).unwrap());
        let bonded = ContactHistory { bonded: true, ..ContactHistory::default() };
        let rev = AdhesionModel::Reversible(LinearAdhesion::new(fa, ka).unwrap());
        for d in [-0.11, -0.1, -0.05, 0.0, 0.004] {
            let mut h = bonded;
            let f = m.apply(d, 1.0, Some(0.02), &mut h).0;
            assert_eq!(f, rev.apply(d, 1.0, Some(0.02), &mut ContactHistory::default()).0);
        }
    }

    #[test]
    fn mixing() {
        let a = AdhesionModel::Reversible(LinearAdhesion::new(1.0, 10.0).unwrap());
        let b = AdhesionModel::Reversible(LinearAdhesion::new(3.0, 30.0).unwrap());
        assert_eq!(a.mix(&b).unwrap(), AdhesionModel::Reversible(LinearAdhesion { max_force: 1.5, stiffness: 15.0 }));
        assert_eq!(a.mix(&AdhesionModel::None).unwrap(), AdhesionModel::None);
        let c = AdhesionModel::Irreversible(LinearAdhesion::new(1.0, 10.0).unwrap());
        assert_eq!(a.mix(&c), Err(("ReversibleAdhesive", "IrreversibleAdhesive")));
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(LinearAdhesion::new(0.0, 1.0).is_err());
        assert!(LinearAdhesion::new(1.0, 0.0).is_err());
        assert!(JkrAdhesion::new(-1.0, 1.0).is_err());
        assert!(JkrAdhesion::new(1.0, f64::NAN).is_err());
    }
}
