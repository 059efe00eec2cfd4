//! Friction: sliding (Cundall-Strack spring, viscous-Coulomb, Hertz-Mindlin no-slip), rolling
//! and torsion resistance (MercuryDPM's `SlidingFrictionInteraction`, `MindlinInteraction`
//! and `FrictionInteraction`, after Luding 2008).
//!
//! **Springs.** Every spring is a displacement vector stored in [`ContactHistory`]; its force
//! is `-k * spring`. Each step a spring is first carried into the current contact frame
//! (sliding and rolling: the normal component projected out and the vector rescaled to its
//! old length; torsion: turned onto the current normal, keeping length and sense), then
//! integrated `spring += rate_s dt` with the displacement rate `rate_s` over the step (from
//! [`ContactInput::spring_velocity`] and [`ContactInput::spring_angular_velocity`], velocity
//! Verlet's half-step velocities), so that the spring is the relative displacement and an
//! elastic spring conserves energy. The dashpot sees `rate`, from the velocities the integrator
//! gives dissipative forces ([`ContactInput::tangential_velocity`],
//! [`ContactInput::angular_velocity`]). The trial force `f0 = -k spring - gamma rate` is used
//! while `|f0| <= mu_s |f_n|` (sticking); otherwise the force is `mu_d |f_n| f0/|f0|` and the
//! spring is truncated to `-(f + gamma rate)/k`, so that it reproduces exactly that force
//! (Luding 2008) -- except when the dashpot alone exceeds the cap (typically at the onset of a
//! fast sliding contact, where `|f_n|` is still tiny): Luding's spring would then point against
//! the friction force and, once the dashpot force drops, push the contact along its slip; the
//! spring is emptied instead (a deviation from MercuryDPM, which keeps the reversed spring). `|f_n|` is the magnitude of the normal law's force, before adhesion
//! (MercuryDPM's `getAbsoluteNormalForce`); without normal force there is no friction and the
//! springs are left as they are.
//!
//! **Lever arm of rolling and torsion: the effective diameter `a = 2R*`**, as in MercuryDPM
//! (`effectiveDiameter = 2 getEffectiveRadius()`, Luding's reduced radius `a_ij`): rolling
//! velocity `v_r = -2R* n x (w_i - w_j)`, torsion velocity `v_o = 2R* ((w_i - w_j) . n) n`,
//! torques `2R* n x f_r` and `2R* f_o` on `i` (minus on `j`), so the torques are capped at
//! `mu_r 2R* |f_n|` and `mu_o 2R* |f_n|`. Why: this is MercuryDPM's model, which mercury
//! re-implements (same coefficients give the same torques, e.g. MercuryDPM's
//! `RollingFrictionSelfTest`: two equal spheres of radius `r`, `2R* = r`, torque capped at
//! `mu_r r f_n`, as `mercurydpm-anchor.md` 4.4 states). Note that against a flat wall
//! `R* = r`, so the cap is `2 mu_r r f_n`: a rolling-resistance coefficient defined as
//! torque / (r f_n) for a sphere on a plane is `2 mu_r` here.

use glam::DVec3;

use crate::interaction::{ContactHistory, ContactInput, ContactOutput};
use crate::{ContactError, harmonic_mean, non_negative, positive};

fn friction_coefficients(name_d: &'static str, mu: f64) -> Result<f64, ContactError> {
    non_negative(name_d, mu)
}

fn check_static(name: &'static str, mu_s: f64, mu_d: f64) -> Result<f64, ContactError> {
    let mu_s = non_negative(name, mu_s)?;
    if mu_s < mu_d {
        return Err(ContactError::OutOfRange {
            name,
            value: mu_s,
            expected: "a number >= the dynamic friction coefficient",
        });
    }
    Ok(mu_s)
}

fn spring_or_dashpot(k_name: &'static str, k: f64, g_name: &'static str, g: f64) -> Result<(f64, f64), ContactError> {
    let k = non_negative(k_name, k)?;
    let g = non_negative(g_name, g)?;
    if k == 0.0 && g == 0.0 {
        return Err(ContactError::OutOfRange {
            name: k_name,
            value: k,
            expected: "a number > 0 (or a dissipation > 0 for the purely viscous model)",
        });
    }
    Ok((k, g))
}

/// Cundall-Strack sliding friction (MercuryDPM's `SlidingFrictionSpecies`): a tangential
/// spring-dashpot `f_t0 = -k_t xi - gamma_t v_t` capped by Coulomb's `mu_s |f_n|` (static) and
/// `mu_d |f_n|` (sliding), with the spring `xi` truncated on sliding (see the module
/// documentation). `xi` is integrated from the tangential relative displacement rate at the
/// contact point, `xi += v_t,s dt` ([`ContactInput::spring_velocity`]), after being rotated
/// into the current tangent plane.
///
/// - `stiffness` k_t (N/m, MercuryDPM's `slidingStiffness`); zero gives the purely viscous
///   model `f_t = -gamma_t v_t` capped at `mu |f_n|` (no history);
/// - `dissipation` gamma_t (N s/m, `slidingDissipation`);
/// - `friction_coefficient` mu_d (`slidingFrictionCoefficient`) and
///   `friction_coefficient_static` mu_s >= mu_d (`slidingFrictionCoefficientStatic`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlidingFriction {
    /// Tangential spring stiffness k_t (force / length).
    pub stiffness: f64,
    /// Tangential dashpot gamma_t (force / velocity).
    pub dissipation: f64,
    /// Dynamic (sliding) friction coefficient mu_d.
    pub friction_coefficient: f64,
    /// Static friction coefficient mu_s (>= mu_d).
    pub friction_coefficient_static: f64,
}

impl SlidingFriction {
    /// Sliding friction with `k_t >= 0`, `gamma_t >= 0` (not both zero) and `mu >= 0` (static
    /// and dynamic coefficient equal).
    pub fn new(stiffness: f64, dissipation: f64, friction_coefficient: f64) -> Result<Self, ContactError> {
        let (k, g) = spring_or_dashpot("slidingStiffness", stiffness, "slidingDissipation", dissipation)?;
        let mu = friction_coefficients("slidingFrictionCoefficient", friction_coefficient)?;
        Ok(Self { stiffness: k, dissipation: g, friction_coefficient: mu, friction_coefficient_static: mu })
    }

    /// The purely viscous-Coulomb model `f_t = -gamma_t v_t`, capped (no spring, no history).
    pub fn viscous(dissipation: f64, friction_coefficient: f64) -> Result<Self, ContactError> {
        Self::new(0.0, dissipation, friction_coefficient)
    }

    /// Sets a static coefficient `mu_s >= mu_d`.
    pub fn with_static_coefficient(mut self, mu_s: f64) -> Result<Self, ContactError> {
        self.friction_coefficient_static =
            check_static("slidingFrictionCoefficientStatic", mu_s, self.friction_coefficient)?;
        Ok(self)
    }

    /// Whether the law can produce a force (`mu_s > 0`).
    pub fn active(&self) -> bool {
        self.friction_coefficient_static > 0.0
    }

    fn mix(&self, o: &Self) -> Option<Self> {
        let m = Self {
            stiffness: harmonic_mean(self.stiffness, o.stiffness),
            dissipation: harmonic_mean(self.dissipation, o.dissipation),
            friction_coefficient: harmonic_mean(self.friction_coefficient, o.friction_coefficient),
            friction_coefficient_static: harmonic_mean(self.friction_coefficient_static, o.friction_coefficient_static),
        };
        (m.active() && (m.stiffness > 0.0 || m.dissipation > 0.0)).then_some(m)
    }
}

/// Hertz-Mindlin no-slip tangential law (MercuryDPM's `MindlinSpecies`; Di Renzo and
/// Di Maio 2005): the sliding spring of [`SlidingFriction`] with the overlap-dependent
/// stiffness `k_t = 8 G* sqrt(R* delta)` and dashpot `gamma_t = d_t sqrt(m* k_t)`, in total
/// form `f_t0 = -k_t xi - gamma_t v_t` (as LIGGGHTS and MercuryDPM; MercuryDPM additionally
/// scales its spring force by 2/3, mercury follows the no-slip `8 G* sqrt(R* delta)` of Chung
/// and Ooi's benchmark).
///
/// - `shear_modulus` G* (Pa, MercuryDPM's `shearModulus`): for a species, the G* of two bodies
///   of that material, `G / (2 (2 - nu))`, `G = E / (2 (1 + nu))`; mixing two species by the
///   harmonic mean gives the exact `[(2 - nu_1)/G_1 + (2 - nu_2)/G_2]^-1`;
/// - `dissipation` d_t (dimensionless, `slidingDissipation`);
/// - `friction_coefficient` mu_d and `friction_coefficient_static` mu_s >= mu_d.
///
/// At zero or negative overlap (the boundary band of the integrator's window) `k_t = 0`: no
/// tangential force, and the spring is not integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MindlinFriction {
    /// Effective shear modulus G* (force / area).
    pub shear_modulus: f64,
    /// Dimensionless tangential dissipation d_t.
    pub dissipation: f64,
    /// Dynamic friction coefficient mu_d.
    pub friction_coefficient: f64,
    /// Static friction coefficient mu_s (>= mu_d).
    pub friction_coefficient_static: f64,
}

impl MindlinFriction {
    /// Mindlin friction with `G* > 0`, `d_t >= 0`, `mu >= 0`.
    pub fn new(shear_modulus: f64, dissipation: f64, friction_coefficient: f64) -> Result<Self, ContactError> {
        let mu = friction_coefficients("slidingFrictionCoefficient", friction_coefficient)?;
        Ok(Self {
            shear_modulus: positive("shearModulus", shear_modulus)?,
            dissipation: non_negative("slidingDissipation", dissipation)?,
            friction_coefficient: mu,
            friction_coefficient_static: mu,
        })
    }

    /// The species-level law of a material with Young's modulus `E` and Poisson ratio `nu`:
    /// `G* = G / (2 (2 - nu))` with `G = E / (2 (1 + nu))`.
    pub fn from_material(
        youngs_modulus: f64,
        poisson_ratio: f64,
        dissipation: f64,
        friction_coefficient: f64,
    ) -> Result<Self, ContactError> {
        let g_star = crate::effective_shear_modulus(youngs_modulus, poisson_ratio, youngs_modulus, poisson_ratio)?;
        Self::new(g_star, dissipation, friction_coefficient)
    }

    /// Sets a static coefficient `mu_s >= mu_d`.
    pub fn with_static_coefficient(mut self, mu_s: f64) -> Result<Self, ContactError> {
        self.friction_coefficient_static =
            check_static("slidingFrictionCoefficientStatic", mu_s, self.friction_coefficient)?;
        Ok(self)
    }

    /// Tangential stiffness `8 G* sqrt(R* delta)` (zero for `delta <= 0`).
    #[inline]
    pub fn stiffness(&self, overlap: f64, radius: f64) -> f64 {
        8.0 * self.shear_modulus * (radius * overlap.max(0.0)).sqrt()
    }

    fn active(&self) -> bool {
        self.friction_coefficient_static > 0.0
    }

    fn mix(&self, o: &Self) -> Option<Self> {
        let m = Self {
            shear_modulus: harmonic_mean(self.shear_modulus, o.shear_modulus),
            dissipation: harmonic_mean(self.dissipation, o.dissipation),
            friction_coefficient: harmonic_mean(self.friction_coefficient, o.friction_coefficient),
            friction_coefficient_static: harmonic_mean(self.friction_coefficient_static, o.friction_coefficient_static),
        };
        m.active().then_some(m)
    }
}

macro_rules! spin_friction {
    ($name:ident, $what:literal, $k:literal, $g:literal, $mu:literal, $mus:literal, $doc:literal) => {
        #[doc = $doc]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name {
            #[doc = concat!("Spring stiffness (force / length, MercuryDPM's `", $k, "`).")]
            pub stiffness: f64,
            #[doc = concat!("Dashpot constant (force / velocity, `", $g, "`).")]
            pub dissipation: f64,
            #[doc = concat!("Dynamic coefficient (`", $mu, "`).")]
            pub friction_coefficient: f64,
            #[doc = concat!("Static coefficient, >= the dynamic one (`", $mus, "`).")]
            pub friction_coefficient_static: f64,
        }

        impl $name {
            #[doc = concat!("The ", $what, " law with stiffness `k >= 0` and dissipation `gamma >= 0` (not both zero; zero stiffness is purely viscous) and coefficient `mu >= 0` (static = dynamic).")]
            pub fn new(stiffness: f64, dissipation: f64, friction_coefficient: f64) -> Result<Self, ContactError> {
                let (k, g) = spring_or_dashpot($k, stiffness, $g, dissipation)?;
                let mu = friction_coefficients($mu, friction_coefficient)?;
                Ok(Self { stiffness: k, dissipation: g, friction_coefficient: mu, friction_coefficient_static: mu })
            }

            /// Sets a static coefficient `mu_s >= mu_d`.
            pub fn with_static_coefficient(mut self, mu_s: f64) -> Result<Self, ContactError> {
                self.friction_coefficient_static = check_static($mus, mu_s, self.friction_coefficient)?;
                Ok(self)
            }

            fn active(&self) -> bool {
                self.friction_coefficient_static > 0.0
            }

            fn mix(&self, o: &Self) -> Option<Self> {
                let m = Self {
                    stiffness: harmonic_mean(self.stiffness, o.stiffness),
                    dissipation: harmonic_mean(self.dissipation, o.dissipation),
                    friction_coefficient: harmonic_mean(self.friction_coefficient, o.friction_coefficient),
                    friction_coefficient_static: harmonic_mean(
                        self.friction_coefficient_static,
                        o.friction_coefficient_static,
                    ),
                };
                (m.active() && (m.stiffness > 0.0 || m.dissipation > 0.0)).then_some(m)
            }
        }
    };
}

spin_friction!(
    RollingFriction,
    "rolling",
    "rollingStiffness",
    "rollingDissipation",
    "rollingFrictionCoefficient",
    "rollingFrictionCoefficientStatic",
    "Rolling resistance (Luding 2008; MercuryDPM's `FrictionSpecies`): a spring-dashpot on the \
     rolling displacement, integrated from the rolling velocity `v_r = -2R* n x (w_i - w_j)`, \
     capped at `mu_r |f_n|` like [`SlidingFriction`]; the rolling 'force' `f_r` acts as the torque \
     `2R* n x f_r` on `i` (minus on `j`), see the lever-arm convention in the module documentation. \
     The spring lives in the tangent plane and does not change sign when `i` and `j` are swapped."
);

spin_friction!(
    TorsionFriction,
    "torsion",
    "torsionStiffness",
    "torsionDissipation",
    "torsionFrictionCoefficient",
    "torsionFrictionCoefficientStatic",
    "Torsion (twisting) resistance (Luding 2008; MercuryDPM's `FrictionSpecies`): a spring-dashpot \
     along the normal, integrated from `v_o = 2R* ((w_i - w_j) . n) n`, capped at `mu_o |f_n|` like \
     [`SlidingFriction`]; the torque on `i` is `2R* f_o` (minus on `j`)."
);

/// The tangential (sliding) part of a friction law.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum TangentialModel {
    /// Frictionless.
    #[default]
    None,
    /// Spring-dashpot (or viscous) Coulomb friction, see [`SlidingFriction`].
    Sliding(SlidingFriction),
    /// Hertz-Mindlin no-slip stiffness, see [`MindlinFriction`].
    Mindlin(MindlinFriction),
}

impl TangentialModel {
    /// MercuryDPM's name of the kind ("", "SlidingFriction", "Mindlin").
    pub fn kind(&self) -> &'static str {
        match self {
            Self::None => "",
            Self::Sliding(_) => "SlidingFriction",
            Self::Mindlin(_) => "Mindlin",
        }
    }
}

/// The friction part of a species or pair: sliding, rolling and torsion resistance, each
/// optional. The default is frictionless.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionModel {
    /// Sliding friction.
    pub tangential: TangentialModel,
    /// Rolling resistance.
    pub rolling: Option<RollingFriction>,
    /// Torsion resistance.
    pub torsion: Option<TorsionFriction>,
}

/// Carries a tangent-plane spring into the plane normal to `n`, keeping its length (Luding
/// 2008): project out the normal component and rescale to the old length.
#[inline]
pub fn rotate_into_plane(spring: DVec3, n: DVec3) -> DVec3 {
    let len2 = spring.length_squared();
    if len2 == 0.0 {
        return spring;
    }
    let p = spring - n * spring.dot(n);
    let p2 = p.length_squared();
    if p2 == 0.0 { DVec3::ZERO } else { p * (len2 / p2).sqrt() }
}

/// Turns a spring along the old normal onto `n`, keeping its length and sense.
#[inline]
fn align_with_normal(spring: DVec3, n: DVec3) -> DVec3 {
    let s = spring.dot(n);
    if s == 0.0 { DVec3::ZERO } else { n * (spring.length() * s.signum()) }
}

/// Integrates a spring (`spring += spring_rate dt` when `k > 0`: `spring_rate` is the
/// displacement rate over the step, [`ContactInput::spring_velocity`]) and applies the Coulomb
/// cap (see the module documentation): the trial force `-k spring - gamma rate` (`rate`: the
/// velocity the dashpot sees, [`ContactInput::tangential_velocity`]) is returned when its
/// length is at most `mu_s |f_n|`; otherwise it is scaled to `mu_d |f_n|` and the spring is
/// reset so that it produces exactly that force.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn coulomb(
    spring: &mut DVec3,
    spring_rate: DVec3,
    rate: DVec3,
    k: f64,
    gamma: f64,
    mu_s: f64,
    mu_d: f64,
    fn_abs: f64,
    dt: f64,
) -> DVec3 {
    if k > 0.0 {
        *spring += spring_rate * dt;
    }
    let f0 = -k * *spring - gamma * rate;
    let f2 = f0.length_squared();
    let cap = mu_s * fn_abs;
    if f2 <= cap * cap {
        return f0;
    }
    let f = f0 * (mu_d * fn_abs / f2.sqrt());
    if k > 0.0 {
        // Luding's truncation: the spring holds the part of the force the dashpot does not.
        // When the dashpot alone exceeds the cap that part would point against the friction
        // force (a spring pushing along the slip); the spring is emptied instead.
        let elastic = f + gamma * rate;
        *spring = if elastic.dot(f) >= 0.0 { -elastic / k } else { DVec3::ZERO };
    }
    f
}

impl FrictionModel {
    /// Frictionless.
    pub const NONE: Self = Self { tangential: TangentialModel::None, rolling: None, torsion: None };

    /// Whether any part can produce a force or torque.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.tangential_active() || self.spin_active()
    }

    /// Whether the sliding part can produce a force.
    #[inline]
    pub fn tangential_active(&self) -> bool {
        match &self.tangential {
            TangentialModel::None => false,
            TangentialModel::Sliding(s) => s.active(),
            TangentialModel::Mindlin(m) => m.active(),
        }
    }

    /// Whether rolling or torsion resistance can produce a torque.
    #[inline]
    pub fn spin_active(&self) -> bool {
        self.rolling.is_some_and(|r| r.active()) || self.torsion.is_some_and(|t| t.active())
    }

    /// Whether the law keeps springs between steps.
    pub fn has_history(&self) -> bool {
        let tangential = match &self.tangential {
            TangentialModel::None => false,
            TangentialModel::Sliding(s) => s.active() && s.stiffness > 0.0,
            TangentialModel::Mindlin(m) => m.active(),
        };
        tangential
            || self.rolling.is_some_and(|r| r.active() && r.stiffness > 0.0)
            || self.torsion.is_some_and(|t| t.active() && t.stiffness > 0.0)
    }

    /// MercuryDPM's name of the friction part of a species ("", "SlidingFriction",
    /// "Friction", "Mindlin", "MindlinRollingTorsion").
    pub fn kind(&self) -> &'static str {
        let spin = self.rolling.is_some() || self.torsion.is_some();
        match (&self.tangential, spin) {
            (TangentialModel::Mindlin(_), true) => "MindlinRollingTorsion",
            (TangentialModel::Mindlin(_), false) => "Mindlin",
            (_, true) => "Friction",
            (TangentialModel::Sliding(_), false) => "SlidingFriction",
            (TangentialModel::None, false) => "",
        }
    }

    /// The friction part of [`crate::PairLaw::label`]: [`Self::kind`] where MercuryDPM's
    /// class holds exactly the parts present, otherwise the parts present by name. MercuryDPM's
    /// `Friction` (sliding) and `MindlinRollingTorsion` carry both rolling and torsion
    /// resistance, so a law with only one of them is `SlidingFrictionRolling`,
    /// `MindlinRolling`, `SlidingFrictionTorsion`, ... (MercuryDPM has no class for those: it
    /// would use the full class with the missing part zero, which [`Self::kind`] names).
    pub fn label(&self) -> String {
        let (rolling, torsion) = (self.rolling.is_some(), self.torsion.is_some());
        if rolling == torsion {
            return self.kind().to_string();
        }
        format!(
            "{}{}{}",
            self.tangential.kind(),
            if rolling { "Rolling" } else { "" },
            if torsion { "Torsion" } else { "" }
        )
    }

    /// Mixes two friction laws with MercuryDPM's harmonic means. A part that is missing (or
    /// has a zero coefficient) in either species is missing in the mix (the harmonic mean with
    /// zero is zero). Mixing spring-dashpot sliding with Mindlin is not defined:
    /// `Err((kind_a, kind_b))`.
    pub fn mix(&self, o: &Self) -> Result<Self, (&'static str, &'static str)> {
        let tangential = match (&self.tangential, &o.tangential) {
            (TangentialModel::None, _) | (_, TangentialModel::None) => TangentialModel::None,
            (TangentialModel::Sliding(a), TangentialModel::Sliding(b)) => {
                a.mix(b).map_or(TangentialModel::None, TangentialModel::Sliding)
            }
            (TangentialModel::Mindlin(a), TangentialModel::Mindlin(b)) => {
                a.mix(b).map_or(TangentialModel::None, TangentialModel::Mindlin)
            }
            (a, b) => return Err((a.kind(), b.kind())),
        };
        let rolling = match (&self.rolling, &o.rolling) {
            (Some(a), Some(b)) => a.mix(b),
            _ => None,
        };
        let torsion = match (&self.torsion, &o.torsion) {
            (Some(a), Some(b)) => a.mix(b),
            _ => None,
        };
        Ok(Self { tangential, rolling, torsion })
    }

    /// Elastic energy of the springs: `k_t |xi|^2/2 + k_r |xi_r|^2/2 + k_o |xi_o|^2/2` (Mindlin:
    /// `k_t = 8 G* sqrt(R* delta)`).
    #[inline]
    pub fn elastic_energy(&self, overlap: f64, radius: f64, history: &ContactHistory) -> f64 {
        let mut e = match &self.tangential {
            TangentialModel::None => 0.0,
            TangentialModel::Sliding(s) => 0.5 * s.stiffness * history.sliding.length_squared(),
            TangentialModel::Mindlin(m) => 0.5 * m.stiffness(overlap, radius) * history.sliding.length_squared(),
        };
        if let Some(r) = &self.rolling {
            e += 0.5 * r.stiffness * history.rolling.length_squared();
        }
        if let Some(t) = &self.torsion {
            e += 0.5 * t.stiffness * history.torsion.length_squared();
        }
        e
    }

    /// Adds the friction force and torques of one contact to `out` (normal law's force
    /// magnitude `fn_abs`), updating the springs in `history`; returns the springs' energy.
    #[inline(never)]
    pub(crate) fn apply(
        &self,
        inp: &ContactInput,
        fn_abs: f64,
        history: &mut ContactHistory,
        out: &mut ContactOutput,
    ) -> f64 {
        if fn_abs == 0.0 {
            return self.elastic_energy(inp.overlap, inp.radius, history);
        }
        let n = inp.normal;
        let dt = inp.dt;
        let mut energy = 0.0;
        match &self.tangential {
            TangentialModel::None => {}
            TangentialModel::Sliding(s) => {
                if s.active() {
                    if s.stiffness > 0.0 {
                        history.sliding = rotate_into_plane(history.sliding, n);
                    }
                    out.tangential_force = coulomb(
                        &mut history.sliding,
                        inp.spring_velocity,
                        inp.tangential_velocity,
                        s.stiffness,
                        s.dissipation,
                        s.friction_coefficient_static,
                        s.friction_coefficient,
                        fn_abs,
                        dt,
                    );
                    energy += 0.5 * s.stiffness * history.sliding.length_squared();
                }
            }
            TangentialModel::Mindlin(m) if m.active() => {
                history.sliding = rotate_into_plane(history.sliding, n);
                let k = m.stiffness(inp.overlap, inp.radius);
                if k > 0.0 {
                    let gamma = m.dissipation * (inp.mass * k).sqrt();
                    out.tangential_force = coulomb(
                        &mut history.sliding,
                        inp.spring_velocity,
                        inp.tangential_velocity,
                        k,
                        gamma,
                        m.friction_coefficient_static,
                        m.friction_coefficient,
                        fn_abs,
                        dt,
                    );
                    energy += 0.5 * k * history.sliding.length_squared();
                }
            }
            TangentialModel::Mindlin(_) => {}
        }
        let lever = 2.0 * inp.radius;
        if let Some(r) = self.rolling.as_ref().filter(|r| r.active()) {
            let rate = -lever * n.cross(inp.angular_velocity);
            let spring_rate = -lever * n.cross(inp.spring_angular_velocity);
            if r.stiffness > 0.0 {
                history.rolling = rotate_into_plane(history.rolling, n);
            }
            let f = coulomb(
                &mut history.rolling,
                spring_rate,
                rate,
                r.stiffness,
                r.dissipation,
                r.friction_coefficient_static,
                r.friction_coefficient,
                fn_abs,
                dt,
            );
            out.torque += lever * n.cross(f);
            energy += 0.5 * r.stiffness * history.rolling.length_squared();
        }
        if let Some(t) = self.torsion.as_ref().filter(|t| t.active()) {
            let rate = n * (lever * inp.angular_velocity.dot(n));
            let spring_rate = n * (lever * inp.spring_angular_velocity.dot(n));
            if t.stiffness > 0.0 {
                history.torsion = align_with_normal(history.torsion, n);
            }
            let f = coulomb(
                &mut history.torsion,
                spring_rate,
                rate,
                t.stiffness,
                t.dissipation,
                t.friction_coefficient_static,
                t.friction_coefficient,
                fn_abs,
                dt,
            );
            out.torque += lever * f;
            energy += 0.5 * t.stiffness * history.torsion.length_squared();
        }
        energy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(v_t: DVec3, w: DVec3) -> ContactInput {
        ContactInput {
            overlap: 1e-4,
            normal: DVec3::Z,
            normal_velocity: 0.0,
            tangential_velocity: v_t,
            angular_velocity: w,
            spring_velocity: v_t,
            spring_angular_velocity: w,
            radius: 0.5e-3,
            mass: 1e-6,
            dt: 1e-5,
            window: true,
        }
    }

    #[test]
    fn sticking_spring_then_coulomb_cap_and_truncation() {
        let s = SlidingFriction::new(100.0, 0.0, 0.5).unwrap().with_static_coefficient(0.6).unwrap();
        let f = FrictionModel { tangential: TangentialModel::Sliding(s), ..FrictionModel::NONE };
        let mut h = ContactHistory::default();
        let inp = input(DVec3::new(0.1, 0.0, 0.0), DVec3::ZERO);
        let fn_abs = 1e-3;
        let mut out = ContactOutput::default();
        // One step: xi = 1e-6, f = -1e-4 < 0.6e-3: sticking.
        f.apply(&inp, fn_abs, &mut h, &mut out);
        assert!((out.tangential_force - DVec3::new(-1e-4, 0.0, 0.0)).length() < 1e-18);
        // Keep pushing until the static cap (6e-4) is exceeded at xi = 7e-6.
        for _ in 0..6 {
            out = ContactOutput::default();
            f.apply(&inp, fn_abs, &mut h, &mut out);
        }
        // Sliding: |f| = mu_d f_n, spring truncated so that -k xi = f.
        assert!((out.tangential_force.length() - 0.5e-3).abs() < 1e-15, "{}", out.tangential_force);
        assert!((h.sliding * -100.0 - out.tangential_force).length() < 1e-15);
        assert!(out.tangential_force.x < 0.0);
    }

    #[test]
    fn spring_rotation_keeps_length() {
        let xi = DVec3::new(3.0, 0.0, 4.0);
        let n = DVec3::new(0.0, 0.6, 0.8);
        let r = rotate_into_plane(xi, n);
        assert!((r.length() - 5.0).abs() < 1e-14);
        assert!(r.dot(n).abs() < 1e-14);
        assert_eq!(rotate_into_plane(DVec3::ZERO, n), DVec3::ZERO);
        let t = align_with_normal(DVec3::new(0.0, 0.0, -2.0), n);
        assert!((t - n * -2.0).length() < 1e-15);
    }

    #[test]
    fn viscous_friction_has_no_history() {
        let s = SlidingFriction::viscous(2.0, 0.3).unwrap();
        let f = FrictionModel { tangential: TangentialModel::Sliding(s), ..FrictionModel::NONE };
        assert!(!f.has_history());
        let mut h = ContactHistory::default();
        let mut out = ContactOutput::default();
        f.apply(&input(DVec3::new(1e-4, 0.0, 0.0), DVec3::ZERO), 1.0, &mut h, &mut out);
        assert!((out.tangential_force.x + 2e-4).abs() < 1e-18);
        assert_eq!(h, ContactHistory::default());
        // Cap: 0.3 N at f_n = 1.
        let mut out = ContactOutput::default();
        f.apply(&input(DVec3::new(10.0, 0.0, 0.0), DVec3::ZERO), 1.0, &mut h, &mut out);
        assert!((out.tangential_force.x + 0.3).abs() < 1e-15);
    }

    /// Rolling: the torque is capped at mu_r 2R* f_n (MercuryDPM's RollingFrictionSelfTest:
    /// `mu_r r f_n` for two spheres of radius r).
    #[test]
    fn rolling_and_torsion_caps() {
        let r = RollingFriction::new(1e3, 0.0, 0.1).unwrap();
        let t = TorsionFriction::new(1e3, 0.0, 0.2).unwrap();
        let f = FrictionModel { rolling: Some(r), torsion: Some(t), ..FrictionModel::NONE };
        let inp = input(DVec3::ZERO, DVec3::new(50.0, 0.0, 80.0));
        let mut h = ContactHistory::default();
        let fn_abs = 2.0;
        let mut out = ContactOutput::default();
        for _ in 0..1000 {
            out = ContactOutput::default();
            f.apply(&inp, fn_abs, &mut h, &mut out);
        }
        let lever = 2.0 * inp.radius;
        // Rolling torque along -x (opposing w_x), torsion along -z.
        assert!((out.torque.x + 0.1 * lever * fn_abs).abs() < 1e-15, "{}", out.torque);
        assert!((out.torque.z + 0.2 * lever * fn_abs).abs() < 1e-15, "{}", out.torque);
        assert!(out.torque.y.abs() < 1e-18);
        assert!(h.rolling.dot(DVec3::Z).abs() < 1e-18);
        assert!(h.torsion.cross(DVec3::Z).length() < 1e-18);
    }

    #[test]
    fn mixing_rules() {
        let a = SlidingFriction::new(100.0, 1.0, 0.5).unwrap();
        let b = SlidingFriction::new(300.0, 3.0, 0.3).unwrap();
        let fa = FrictionModel { tangential: TangentialModel::Sliding(a), ..FrictionModel::NONE };
        let fb = FrictionModel { tangential: TangentialModel::Sliding(b), ..FrictionModel::NONE };
        let m = fa.mix(&fb).unwrap();
        let TangentialModel::Sliding(s) = m.tangential else { panic!("sliding expected") };
        assert_eq!(s.stiffness, 150.0);
        assert_eq!(s.dissipation, 1.5);
        assert!((s.friction_coefficient - 0.375).abs() < 1e-15);
        assert_eq!(fa.mix(&FrictionModel::NONE).unwrap(), FrictionModel::NONE);
        let mind = FrictionModel {
            tangential: TangentialModel::Mindlin(MindlinFriction::new(1e9, 0.0, 0.3).unwrap()),
            ..FrictionModel::NONE
        };
        assert_eq!(fa.mix(&mind), Err(("SlidingFriction", "Mindlin")));
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(SlidingFriction::new(-1.0, 0.0, 0.5).is_err());
        assert!(SlidingFriction::new(0.0, 0.0, 0.5).is_err());
        assert!(SlidingFriction::new(1.0, 0.0, -0.5).is_err());
        assert!(SlidingFriction::new(1.0, 0.0, 0.5).unwrap().with_static_coefficient(0.4).is_err());
        assert!(MindlinFriction::new(0.0, 0.0, 0.5).is_err());
        assert!(RollingFriction::new(1.0, f64::NAN, 0.1).is_err());
        assert!(TorsionFriction::new(1.0, 0.0, f64::INFINITY).is_err());
        let e = SlidingFriction::new(1.0, 0.0, -1.0).unwrap_err();
        assert!(e.to_string().contains("slidingFrictionCoefficient"), "{e}");
    }
}
