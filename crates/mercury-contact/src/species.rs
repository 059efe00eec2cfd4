//! Species (materials), species pairs and mixing.

use crate::adhesion::{AdhesionModel, JkrAdhesion, LinearAdhesion};
use crate::friction::{
    FrictionModel, MindlinFriction, RollingFriction, SlidingFriction, TangentialModel, TorsionFriction,
};
use crate::hertz::HertzViscoelastic;
use crate::interaction::{
    ContactHistory, ContactInput, ContactOutput, Forces, HistoryLayout, Kinematics, LawFeatures, Springs,
};
use crate::plastic::LinearPlasticViscoelastic;
use crate::real::{Params, Real, V3};
use crate::{ContactError, LinearViscoelastic, positive};

/// The normal contact law of a species or species pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalModel<R: Real = f64> {
    /// Linear spring-dashpot, see [`LinearViscoelastic`].
    LinearViscoelastic(LinearViscoelastic<R>),
    /// Hertz with a restitution-preserving dashpot, see [`HertzViscoelastic`].
    HertzianViscoelastic(HertzViscoelastic<R>),
    /// Luding's elasto-plastic law (or Walton-Braun), see [`LinearPlasticViscoelastic`].
    LinearPlasticViscoelastic(LinearPlasticViscoelastic<R>),
}

impl<R: Real> NormalModel<R> {
    /// Normal force of one contact sample (the law's force, before adhesion), updating the
    /// history.
    #[inline(always)]
    pub fn force(&self, inp: &Kinematics<R>, history: &mut Springs<R>) -> R {
        let (d, v, dt) = (inp.overlap, inp.normal_velocity, inp.dt);
        match self {
            Self::LinearViscoelastic(l) => l.sample(d, v, dt, inp.window),
            Self::HertzianViscoelastic(l) => l.sample(d, v, dt, inp.radius, inp.mass, inp.window),
            Self::LinearPlasticViscoelastic(l) => l.sample(d, v, dt, inp.radius, inp.window, &mut history.max_overlap),
        }
    }
}

impl From<LinearViscoelastic> for NormalModel {
    fn from(l: LinearViscoelastic) -> Self {
        Self::LinearViscoelastic(l)
    }
}

impl From<HertzViscoelastic> for NormalModel {
    fn from(l: HertzViscoelastic) -> Self {
        Self::HertzianViscoelastic(l)
    }
}

impl From<LinearPlasticViscoelastic> for NormalModel {
    fn from(l: LinearPlasticViscoelastic) -> Self {
        Self::LinearPlasticViscoelastic(l)
    }
}

fn velocity_dependent(quantity: &'static str, law: &'static str) -> ContactError {
    ContactError::NotApplicable { quantity, law, missing: "an effective radius and impact speed (use the _at variant)" }
}

impl NormalModel {
    /// MercuryDPM's name of the law ("LinearViscoelastic", "HertzianViscoelastic",
    /// "LinearPlasticViscoelastic").
    pub fn kind(&self) -> &'static str {
        match self {
            Self::LinearViscoelastic(_) => "LinearViscoelastic",
            Self::HertzianViscoelastic(_) => "HertzianViscoelastic",
            Self::LinearPlasticViscoelastic(_) => "LinearPlasticViscoelastic",
        }
    }

    /// Mixes two laws of the same kind with MercuryDPM's harmonic means (every parameter;
    /// for Hertz the effective modulus, which is exact for species moduli
    /// `E / (2 (1 - nu^2))`, see [`HertzViscoelastic`]). Different kinds, or plastic laws
    /// that disagree on Walton-Braun, cannot be mixed: `Err((kind_a, kind_b))`.
    pub fn mix(&self, other: &Self) -> Result<Self, (&'static str, &'static str)> {
        use crate::harmonic_mean as h;
        Ok(match (self, other) {
            (Self::LinearViscoelastic(a), Self::LinearViscoelastic(b)) => {
                Self::LinearViscoelastic(LinearViscoelastic {
                    stiffness: h(a.stiffness, b.stiffness),
                    dissipation: h(a.dissipation, b.dissipation),
                })
            }
            (Self::HertzianViscoelastic(a), Self::HertzianViscoelastic(b)) if a.no_tension == b.no_tension => {
                Self::HertzianViscoelastic(HertzViscoelastic {
                    elastic_modulus: h(a.elastic_modulus, b.elastic_modulus),
                    dissipation: h(a.dissipation, b.dissipation),
                    no_tension: a.no_tension,
                })
            }
            (Self::HertzianViscoelastic(_), Self::HertzianViscoelastic(_)) => {
                return Err(("HertzianViscoelastic (with tension)", "HertzianViscoelastic (no tension)"));
            }
            (Self::LinearPlasticViscoelastic(a), Self::LinearPlasticViscoelastic(b))
                if a.constant_unloading_stiffness == b.constant_unloading_stiffness =>
            {
                Self::LinearPlasticViscoelastic(LinearPlasticViscoelastic {
                    loading_stiffness: h(a.loading_stiffness, b.loading_stiffness),
                    max_unloading_stiffness: h(a.max_unloading_stiffness, b.max_unloading_stiffness),
                    cohesion_stiffness: h(a.cohesion_stiffness, b.cohesion_stiffness),
                    max_penetration: h(a.max_penetration, b.max_penetration),
                    dissipation: h(a.dissipation, b.dissipation),
                    constant_unloading_stiffness: a.constant_unloading_stiffness,
                })
            }
            (Self::LinearPlasticViscoelastic(_), Self::LinearPlasticViscoelastic(_)) => {
                return Err(("LinearPlasticViscoelastic (Luding)", "LinearPlasticViscoelastic (Walton-Braun)"));
            }
            (a, b) => return Err((a.kind(), b.kind())),
        })
    }

    /// Elastic energy at `overlap` for effective radius `radius` and `history`.
    pub fn elastic_energy(&self, overlap: f64, radius: f64, history: &ContactHistory) -> f64 {
        match self {
            Self::LinearViscoelastic(l) => l.elastic_energy(overlap.max(0.0)),
            Self::HertzianViscoelastic(l) => l.elastic_energy(overlap, radius),
            Self::LinearPlasticViscoelastic(l) => l.elastic_energy(overlap, radius, history.max_overlap),
        }
    }

    /// Collision time for a pair of reduced mass `m` (linear law; Walton-Braun without
    /// dissipation and cohesion); other laws need the impact speed: [`PairLaw::collision_time_at`].
    pub fn collision_time(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        match self {
            Self::LinearViscoelastic(l) => l.collision_time(reduced_mass),
            Self::HertzianViscoelastic(_) => Err(velocity_dependent("collision time", "HertzianViscoelastic")),
            Self::LinearPlasticViscoelastic(l) => l.collision_time(reduced_mass),
        }
    }

    /// Restitution coefficient for a pair of reduced mass `m` (linear law; Hertz, whose
    /// restitution depends only on its dissipation parameter, [`HertzViscoelastic::restitution`]).
    pub fn restitution(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        match self {
            Self::LinearViscoelastic(l) => l.restitution(reduced_mass),
            Self::HertzianViscoelastic(l) => {
                positive("reduced mass", reduced_mass)?;
                l.restitution()
            }
            Self::LinearPlasticViscoelastic(_) => Err(velocity_dependent("restitution", "LinearPlasticViscoelastic")),
        }
    }

    /// Velocity-Verlet stability limit of an isolated pair of reduced mass `m`, normal
    /// spring only (`2 sqrt(m/k)`, plastic: the stiffest branch k2); Hertz needs the impact
    /// speed.
    pub fn critical_time_step(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        match self {
            Self::LinearViscoelastic(l) => Ok(l.critical_time_step(reduced_mass)),
            Self::HertzianViscoelastic(_) => Err(velocity_dependent("critical time step", "HertzianViscoelastic")),
            Self::LinearPlasticViscoelastic(l) => Ok(l.critical_time_step(reduced_mass)),
        }
    }
}

/// Parameters of a spring-dashpot friction law with a Coulomb cap, by name (sliding, rolling
/// and torsion friction: [`Species::with_sliding_friction`], [`Species::with_rolling_friction`],
/// [`Species::with_torsion_friction`]). Fields left out with `..Friction::default()` are zero.
/// For rolling and torsion the coefficient uses MercuryDPM's lever arm `2R*` (half the
/// coefficient of a `torque / (R* F_n)` definition).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Friction {
    /// Spring constant (sliding: N/m; rolling and torsion: N/m of the lever-arm displacement).
    pub stiffness: f64,
    /// Dashpot constant (N s/m).
    pub dissipation: f64,
    /// Coulomb coefficient `mu` (`>= 0`).
    pub coefficient: f64,
}

/// Parameters of viscous-Coulomb sliding friction ([`Species::with_viscous_friction`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViscousFriction {
    /// Dashpot constant (N s/m, `> 0`).
    pub dissipation: f64,
    /// Coulomb coefficient `mu` (`>= 0`).
    pub coefficient: f64,
}

/// Parameters of Hertz-Mindlin no-slip friction ([`Species::with_mindlin_friction`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Mindlin {
    /// Effective shear modulus `G*` (Pa, `> 0`).
    pub shear_modulus: f64,
    /// Tangential dissipation (`>= 0`).
    pub dissipation: f64,
    /// Coulomb coefficient `mu` (`>= 0`).
    pub coefficient: f64,
}

/// Parameters of linear adhesion ([`Species::with_reversible_adhesion`],
/// [`Species::with_irreversible_adhesion`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Adhesion {
    /// Largest attractive force `f_max` (N, `> 0`), reached at contact.
    pub max_force: f64,
    /// Stiffness `k_a` of the attraction's decay with the gap (N/m, `> 0`).
    pub stiffness: f64,
}

/// Parameters of linear JKR adhesion ([`Species::with_jkr_adhesion`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jkr {
    /// Surface energy `w` (J/m^2, `> 0`).
    pub surface_energy: f64,
    /// Reach `delta_c` (m, `> 0`): the gap at which the attraction vanishes.
    pub reach: f64,
}

/// A material: density and the three parts of its contact law.
///
/// Build one with [`Species::linear`], [`Species::hertz`], [`Species::hertz_mindlin`],
/// [`Species::linear_plastic`] or [`Species::walton_braun`], then add friction and adhesion:
///
/// ```
/// use mercury_contact::{Friction, Species};
/// let s = Species::linear(2000.0, 1e5, 0.63)?
///     .with_sliding_friction(Friction { stiffness: 1.2e4, dissipation: 0.16, coefficient: 0.5 })?
///     .with_rolling_friction(Friction { stiffness: 1.2e4, dissipation: 6.3e-2, coefficient: 0.2 })?
///     .with_torsion_friction(Friction { stiffness: 1.2e4, dissipation: 0.0, coefficient: 0.1 })?;
/// assert_eq!(s.kind(), "LinearViscoelasticFrictionSpecies");
/// # Ok::<(), mercury_contact::ContactError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Species {
    /// Mass per volume for spheres, per area for 2D disks.
    pub density: f64,
    /// Normal contact law.
    pub normal: NormalModel,
    /// Friction (sliding, rolling, torsion); frictionless by default.
    pub friction: FrictionModel,
    /// Adhesion; none by default.
    pub adhesion: AdhesionModel,
}

impl Species {
    /// A linear spring-dashpot species (MercuryDPM's `LinearViscoelasticSpecies`): stiffness
    /// `k > 0` (N/m), dissipation `gamma >= 0` (N s/m), frictionless.
    pub fn linear(density: f64, stiffness: f64, dissipation: f64) -> Result<Self, ContactError> {
        Self::new(density, NormalModel::LinearViscoelastic(LinearViscoelastic::new(stiffness, dissipation)?))
    }

    /// A species with the given density and normal law, frictionless and without adhesion.
    pub fn new(density: f64, normal: NormalModel) -> Result<Self, ContactError> {
        Ok(Self {
            density: positive("density", density)?,
            normal,
            friction: FrictionModel::NONE,
            adhesion: AdhesionModel::None,
        })
    }

    /// A frictionless Hertz species of a material with Young's modulus `E` (Pa), Poisson
    /// ratio `nu` and restitution `e` (MercuryDPM's `HertzianViscoelasticSpecies`, effective
    /// modulus `E / (2 (1 - nu^2))`, see [`HertzViscoelastic::from_material`]).
    pub fn hertz(
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
        restitution: f64,
    ) -> Result<Self, ContactError> {
        Self::new(density, HertzViscoelastic::from_material(youngs_modulus, poisson_ratio, restitution)?.into())
    }

    /// A Hertz-Mindlin species (MercuryDPM's `HertzianViscoelasticMindlinSpecies`): the Hertz
    /// law of [`Species::hertz`] and the no-slip tangential law [`MindlinFriction`] with
    /// `G* = G / (2 (2 - nu))`, friction coefficient `mu` and tangential dissipation
    /// `d_t = sqrt(2/3) d` (the damping ratio of the normal dashpot relative to its stiffness,
    /// LIGGGHTS' and EDEM's `2 sqrt(5/6) beta sqrt(m* S)` for both directions).
    pub fn hertz_mindlin(
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
        restitution: f64,
        friction_coefficient: f64,
    ) -> Result<Self, ContactError> {
        let normal = HertzViscoelastic::from_material(youngs_modulus, poisson_ratio, restitution)?;
        let d_t = (2.0f64 / 3.0).sqrt() * normal.dissipation;
        let mindlin = MindlinFriction::from_material(youngs_modulus, poisson_ratio, d_t, friction_coefficient)?;
        Ok(Self::new(density, normal.into())?.with_tangential(TangentialModel::Mindlin(mindlin)))
    }

    /// Luding's elasto-plastic species (MercuryDPM's `LinearPlasticViscoelasticSpecies`), see
    /// [`LinearPlasticViscoelastic::new`].
    pub fn linear_plastic(
        density: f64,
        loading_stiffness: f64,
        max_unloading_stiffness: f64,
        cohesion_stiffness: f64,
        max_penetration: f64,
        dissipation: f64,
    ) -> Result<Self, ContactError> {
        let law = LinearPlasticViscoelastic::new(
            loading_stiffness,
            max_unloading_stiffness,
            cohesion_stiffness,
            max_penetration,
            dissipation,
        )?;
        Self::new(density, law.into())
    }

    /// Walton and Braun's species (constant unloading stiffness), see
    /// [`LinearPlasticViscoelastic::walton_braun`].
    pub fn walton_braun(
        density: f64,
        loading_stiffness: f64,
        unloading_stiffness: f64,
        cohesion_stiffness: f64,
        max_penetration: f64,
        dissipation: f64,
    ) -> Result<Self, ContactError> {
        let law = LinearPlasticViscoelastic::walton_braun(
            loading_stiffness,
            unloading_stiffness,
            cohesion_stiffness,
            max_penetration,
            dissipation,
        )?;
        Self::new(density, law.into())
    }

    /// Replaces the friction part.
    #[must_use]
    pub fn with_friction(mut self, friction: FrictionModel) -> Self {
        self.friction = friction;
        self
    }

    /// Replaces the sliding part of the friction.
    #[must_use]
    pub fn with_tangential(mut self, tangential: TangentialModel) -> Self {
        self.friction.tangential = tangential;
        self
    }

    /// Adds Cundall-Strack sliding friction ([`SlidingFriction::new`]): a tangential spring
    /// `k_t >= 0` (N/m) and dashpot `gamma_t >= 0` (N s/m), not both zero, capped by Coulomb's
    /// `mu F_n`, `mu >= 0`:
    ///
    /// ```
    /// # use mercury_contact::{Species, Friction};
    /// let s = Species::linear(2500.0, 1e4, 0.5)?
    ///     .with_sliding_friction(Friction { stiffness: 2e3, coefficient: 0.5, ..Friction::default() })?;
    /// # Ok::<(), mercury_contact::ContactError>(())
    /// ```
    pub fn with_sliding_friction(self, f: Friction) -> Result<Self, ContactError> {
        let law = SlidingFriction::new(f.stiffness, f.dissipation, f.coefficient)?;
        Ok(self.with_tangential(TangentialModel::Sliding(law)))
    }

    /// Adds viscous-Coulomb sliding friction (no spring, [`SlidingFriction::viscous`]): the
    /// dashpot `gamma_t > 0` (N s/m) capped by `mu F_n`.
    pub fn with_viscous_friction(self, f: ViscousFriction) -> Result<Self, ContactError> {
        Ok(self.with_tangential(TangentialModel::Sliding(SlidingFriction::viscous(f.dissipation, f.coefficient)?)))
    }

    /// Adds Hertz-Mindlin no-slip friction ([`MindlinFriction::new`]: `G* > 0` Pa, `d_t >= 0`,
    /// `mu >= 0`).
    pub fn with_mindlin_friction(self, f: Mindlin) -> Result<Self, ContactError> {
        let law = MindlinFriction::new(f.shear_modulus, f.dissipation, f.coefficient)?;
        Ok(self.with_tangential(TangentialModel::Mindlin(law)))
    }

    /// Sets the static sliding friction coefficient (`>=` the dynamic one) of the sliding or
    /// Mindlin part.
    pub fn with_static_friction(mut self, mu_s: f64) -> Result<Self, ContactError> {
        self.friction.tangential = match self.friction.tangential {
            TangentialModel::Sliding(s) => TangentialModel::Sliding(s.with_static_coefficient(mu_s)?),
            TangentialModel::Mindlin(m) => TangentialModel::Mindlin(m.with_static_coefficient(mu_s)?),
            TangentialModel::None => {
                return Err(ContactError::NotApplicable {
                    quantity: "static friction coefficient",
                    law: "frictionless",
                    missing: "a sliding friction law (with_sliding_friction or with_mindlin_friction first)",
                });
            }
        };
        Ok(self)
    }

    /// Adds rolling resistance ([`RollingFriction::new`]: `k_r >= 0` N/m, `gamma_r >= 0`
    /// N s/m, not both zero, `mu_r >= 0`).
    ///
    /// **Lever arm 2R\*:** the coefficient caps the rolling torque at `mu_r F_n 2R*`, with the
    /// effective radius `R* = R1 R2 / (R1 + R2)` (`R` against a wall), as MercuryDPM's
    /// `FrictionInteraction` does (its "effective diameter"). The common definition `mu_r =
    /// torque / (R F_n)` with the rolling radius `R = R*` (LIGGGHTS' rolling models, Ai et al.
    /// 2011) gives the same torque with twice the coefficient: `mu_r` here is half of theirs.
    /// (A sphere on a wall: `R* = R`, their coefficient is `2 mu_r`; two equal spheres with `R`
    /// the particle radius: `2R* = R`, the two agree.)
    pub fn with_rolling_friction(mut self, f: Friction) -> Result<Self, ContactError> {
        self.friction.rolling = Some(RollingFriction::new(f.stiffness, f.dissipation, f.coefficient)?);
        Ok(self)
    }

    /// Adds torsion resistance ([`TorsionFriction::new`], same ranges as rolling). **Lever arm
    /// 2R\*** as for [`Self::with_rolling_friction`]: the torque about the normal is capped at
    /// `mu_o F_n 2R*`, half the coefficient of a `torque / (R* F_n)` definition.
    pub fn with_torsion_friction(mut self, f: Friction) -> Result<Self, ContactError> {
        self.friction.torsion = Some(TorsionFriction::new(f.stiffness, f.dissipation, f.coefficient)?);
        Ok(self)
    }

    /// Replaces the adhesion part.
    #[must_use]
    pub fn with_adhesion(mut self, adhesion: AdhesionModel) -> Self {
        self.adhesion = adhesion;
        self
    }

    /// Adds reversible linear adhesion ([`LinearAdhesion::new`]: `f_max > 0` N, `k_a > 0` N/m).
    pub fn with_reversible_adhesion(self, a: Adhesion) -> Result<Self, ContactError> {
        Ok(self.with_adhesion(AdhesionModel::Reversible(LinearAdhesion::new(a.max_force, a.stiffness)?)))
    }

    /// Adds irreversible linear adhesion (acts after first contact; same parameters).
    pub fn with_irreversible_adhesion(self, a: Adhesion) -> Result<Self, ContactError> {
        Ok(self.with_adhesion(AdhesionModel::Irreversible(LinearAdhesion::new(a.max_force, a.stiffness)?)))
    }

    /// Adds linear JKR adhesion ([`JkrAdhesion::new`]: surface energy `w > 0` J/m^2, reach
    /// `delta_c > 0` m; pull-off force `(3/2) pi w R*`).
    pub fn with_jkr_adhesion(self, a: Jkr) -> Result<Self, ContactError> {
        Ok(self.with_adhesion(AdhesionModel::Jkr(JkrAdhesion::new(a.surface_energy, a.reach)?)))
    }

    /// The law between two particles of this species.
    pub fn pair_law(&self) -> PairLaw {
        PairLaw { normal: self.normal, friction: self.friction, adhesion: self.adhesion }
    }

    /// MercuryDPM's class name of the species, normal + friction + adhesion + "Species"
    /// (e.g. `LinearViscoelasticSlidingFrictionSpecies`, `HertzianViscoelasticMindlinSpecies`).
    pub fn kind(&self) -> String {
        self.pair_law().kind() + "Species"
    }

    /// A name for messages that lists exactly the parts the species has: [`Self::kind`]
    /// (MercuryDPM's class, which restart files use) unless that class holds a part the
    /// species lacks (rolling without torsion: `HertzianViscoelasticMindlinRollingSpecies`,
    /// see [`FrictionModel::label`]).
    pub fn label(&self) -> String {
        self.pair_law().label() + "Species"
    }

    /// The law between this species and `other` with MercuryDPM's harmonic means, part by
    /// part (see [`NormalModel::mix`], [`FrictionModel::mix`], [`AdhesionModel::mix`]); a
    /// species is its own mix. Laws of different kinds cannot be mixed
    /// ([`ContactError::Unmixable`], with `a = b = usize::MAX`).
    pub fn mix(&self, other: &Self) -> Result<PairLaw, ContactError> {
        mix_laws(usize::MAX, self, usize::MAX, other)
    }

    /// Rayleigh time step of a particle of `radius` of this species
    /// ([`crate::rayleigh_time_step`]); needs a Hertz-Mindlin species, whose `E*/G*` ratio
    /// `2 (2 - nu)/(1 - nu)` gives back the Poisson ratio and the shear modulus.
    pub fn rayleigh_time_step(&self, radius: f64) -> Result<f64, ContactError> {
        let not_applicable = ContactError::NotApplicable {
            quantity: "Rayleigh time step",
            law: "this species",
            missing: "a Hertz normal law with Mindlin friction built from one material (Species::hertz_mindlin)",
        };
        let (NormalModel::HertzianViscoelastic(h), TangentialModel::Mindlin(m)) =
            (&self.normal, &self.friction.tangential)
        else {
            return Err(not_applicable);
        };
        let r = h.elastic_modulus / m.shear_modulus;
        if !(3.0..6.0).contains(&r) {
            return Err(not_applicable);
        }
        let nu = (r - 4.0) / (r - 2.0);
        let g = 2.0 * (2.0 - nu) * m.shear_modulus;
        crate::rayleigh_time_step(radius, self.density, g, nu)
    }
}

fn mix_laws(ia: usize, a: &Species, ib: usize, b: &Species) -> Result<PairLaw, ContactError> {
    let err = |part, (law_a, law_b): (&'static str, &'static str)| ContactError::Unmixable {
        a: ia,
        b: ib,
        part,
        law_a,
        law_b,
    };
    Ok(PairLaw {
        normal: a.normal.mix(&b.normal).map_err(|k| err("normal", k))?,
        friction: a.friction.mix(&b.friction).map_err(|k| err("tangential friction", k))?,
        adhesion: a.adhesion.mix(&b.adhesion).map_err(|k| err("adhesion", k))?,
    })
}

/// The law of one species pair: what a contact between those two materials obeys.
///
/// [`PairLaw::compute`] evaluates, in MercuryDPM's order, the normal law (force `f_n`), the
/// friction laws (capped by `mu |f_n|`) and the adhesion (added to the normal force). Each part
/// is an enum matched per contact; a part that is absent costs one predictable branch, so a
/// frictionless linear pair evaluates the spring-dashpot and nothing else.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairLaw<R: Real = f64> {
    /// Normal contact law.
    pub normal: NormalModel<R>,
    /// Friction (sliding, rolling, torsion).
    pub friction: FrictionModel<R>,
    /// Adhesion.
    pub adhesion: AdhesionModel<R>,
}

impl<R: Real> PairLaw<R> {
    /// The forces and torques of one contact sample (one per lane), updating its history:
    /// the normal law (force `f_n`), the friction laws (capped by `mu |f_n|`), the adhesion
    /// (added to the normal force), in MercuryDPM's order. The one composition of the laws:
    /// [`PairLaw::compute`] (one contact) and the core's vectorised kernel (lanes) both call it.
    #[inline(always)]
    pub fn forces(&self, inp: &Kinematics<R>, history: &mut Springs<R>) -> Forces<R> {
        let normal_force = self.normal.force(inp, history);
        let mut out = Forces { normal_force, tangential_force: V3::zero(), torque: V3::zero() };
        if !matches!(self.friction, FrictionModel { tangential: TangentialModel::None, rolling: None, torsion: None }) {
            self.friction.apply(inp, normal_force.abs(), history, &mut out);
        }
        if !matches!(self.adhesion, AdhesionModel::None) {
            let window = inp.window.then(|| inp.normal_velocity.abs() * inp.dt);
            out.normal_force += self.adhesion.force(inp.overlap, inp.radius, window, &mut history.bonded);
        }
        out
    }
}

impl PairLaw {
    /// The parts present, by kind: laws with the same shape can share lanes.
    fn shape(&self) -> (u8, u8, bool, bool, u8) {
        let n = match self.normal {
            NormalModel::LinearViscoelastic(_) => 0,
            NormalModel::HertzianViscoelastic(_) => 1,
            NormalModel::LinearPlasticViscoelastic(_) => 2,
        };
        let t = match self.friction.tangential {
            TangentialModel::None => 0,
            TangentialModel::Sliding(_) => 1,
            TangentialModel::Mindlin(_) => 2,
        };
        let a = match self.adhesion {
            AdhesionModel::None => 0,
            AdhesionModel::Reversible(_) => 1,
            AdhesionModel::Irreversible(_) => 2,
            AdhesionModel::Jkr(_) => 3,
        };
        (n, t, self.friction.rolling.is_some(), self.friction.torsion.is_some(), a)
    }

    /// Whether `other` has the same parts (so that the two can share lanes).
    pub fn same_shape(&self, other: &Self) -> bool {
        self.shape() == other.shape()
    }

    /// This law in every lane.
    #[inline(always)]
    pub fn splat<R: Real>(&self) -> PairLaw<R> {
        Self::gather(|_| self)
    }

    /// Lane `l` takes the law `get(l)`; every lane's law must have the shape of lane 0's
    /// ([`Self::same_shape`]).
    #[inline(always)]
    pub fn gather<'a, R: Real>(get: impl Fn(usize) -> &'a Self) -> PairLaw<R> {
        let first = get(0);
        let normal = match first.normal {
            NormalModel::LinearViscoelastic(_) => {
                NormalModel::LinearViscoelastic(Params::gather(|l| match get(l).normal {
                    NormalModel::LinearViscoelastic(x) => x,
                    _ => unreachable!("lanes of different shapes"),
                }))
            }
            NormalModel::HertzianViscoelastic(_) => {
                NormalModel::HertzianViscoelastic(Params::gather(|l| match get(l).normal {
                    NormalModel::HertzianViscoelastic(x) => x,
                    _ => unreachable!("lanes of different shapes"),
                }))
            }
            NormalModel::LinearPlasticViscoelastic(_) => {
                NormalModel::LinearPlasticViscoelastic(Params::gather(|l| match get(l).normal {
                    NormalModel::LinearPlasticViscoelastic(x) => x,
                    _ => unreachable!("lanes of different shapes"),
                }))
            }
        };
        let tangential = match first.friction.tangential {
            TangentialModel::None => TangentialModel::None,
            TangentialModel::Sliding(_) => {
                TangentialModel::Sliding(Params::gather(|l| match get(l).friction.tangential {
                    TangentialModel::Sliding(x) => x,
                    _ => unreachable!("lanes of different shapes"),
                }))
            }
            TangentialModel::Mindlin(_) => {
                TangentialModel::Mindlin(Params::gather(|l| match get(l).friction.tangential {
                    TangentialModel::Mindlin(x) => x,
                    _ => unreachable!("lanes of different shapes"),
                }))
            }
        };
        let rolling = first.friction.rolling.map(|_| {
            Params::gather(|l| get(l).friction.rolling.unwrap_or_else(|| unreachable!("lanes of different shapes")))
        });
        let torsion = first.friction.torsion.map(|_| {
            Params::gather(|l| get(l).friction.torsion.unwrap_or_else(|| unreachable!("lanes of different shapes")))
        });
        let lin = |l: usize| match get(l).adhesion {
            AdhesionModel::Reversible(x) | AdhesionModel::Irreversible(x) => x,
            _ => unreachable!("lanes of different shapes"),
        };
        let adhesion = match first.adhesion {
            AdhesionModel::None => AdhesionModel::None,
            AdhesionModel::Reversible(_) => AdhesionModel::Reversible(Params::gather(lin)),
            AdhesionModel::Irreversible(_) => AdhesionModel::Irreversible(Params::gather(lin)),
            AdhesionModel::Jkr(_) => AdhesionModel::Jkr(Params::gather(|l| match get(l).adhesion {
                AdhesionModel::Jkr(x) => x,
                _ => unreachable!("lanes of different shapes"),
            })),
        };
        PairLaw { normal, friction: FrictionModel { tangential, rolling, torsion }, adhesion }
    }
}

impl From<NormalModel> for PairLaw {
    fn from(normal: NormalModel) -> Self {
        Self::new(normal)
    }
}

impl PairLaw {
    /// A frictionless, non-adhesive law.
    pub fn new(normal: NormalModel) -> Self {
        Self { normal, friction: FrictionModel::NONE, adhesion: AdhesionModel::None }
    }

    /// Replaces the friction part.
    #[must_use]
    pub fn with_friction(mut self, friction: FrictionModel) -> Self {
        self.friction = friction;
        self
    }

    /// Replaces the adhesion part.
    #[must_use]
    pub fn with_adhesion(mut self, adhesion: AdhesionModel) -> Self {
        self.adhesion = adhesion;
        self
    }

    /// The composition in words, e.g. `"linear + sliding friction"`,
    /// `"Hertz + Mindlin + rolling + torsion"`.
    pub fn description(&self) -> String {
        let mut parts = vec![match self.normal {
            NormalModel::LinearViscoelastic(_) => "linear",
            NormalModel::HertzianViscoelastic(_) => "Hertz",
            NormalModel::LinearPlasticViscoelastic(l) if l.constant_unloading_stiffness => "Walton-Braun",
            NormalModel::LinearPlasticViscoelastic(_) => "linear plastic",
        }];
        match self.friction.tangential {
            TangentialModel::None => {}
            TangentialModel::Sliding(s) if s.stiffness == 0.0 => parts.push("viscous friction"),
            TangentialModel::Sliding(_) => parts.push("sliding friction"),
            TangentialModel::Mindlin(_) => parts.push("Mindlin"),
        }
        if self.friction.rolling.is_some() {
            parts.push("rolling");
        }
        if self.friction.torsion.is_some() {
            parts.push("torsion");
        }
        match self.adhesion {
            AdhesionModel::None => {}
            AdhesionModel::Reversible(_) => parts.push("reversible adhesion"),
            AdhesionModel::Irreversible(_) => parts.push("irreversible adhesion"),
            AdhesionModel::Jkr(_) => parts.push("JKR adhesion"),
        }
        parts.join(" + ")
    }

    /// MercuryDPM's name of the composition without the suffix, e.g.
    /// `LinearViscoelasticSlidingFrictionReversibleAdhesive`.
    pub fn kind(&self) -> String {
        format!("{}{}{}", self.normal.kind(), self.friction.kind(), self.adhesion.kind())
    }

    /// [`Self::kind`] for messages, naming exactly the parts present (see
    /// [`FrictionModel::label`]).
    pub fn label(&self) -> String {
        format!("{}{}{}", self.normal.kind(), self.friction.label(), self.adhesion.kind())
    }

    /// The forces of one contact, updating its history (a pure function of its arguments).
    /// A default (zeroed) history is a new contact. The formulas are [`PairLaw::forces`] on
    /// one lane (`f64`); the energy is that of the state after the step.
    #[inline]
    pub fn compute(&self, input: &ContactInput, history: &mut ContactHistory) -> ContactOutput {
        let mut springs = Springs::from(&*history);
        let f = self.forces(&Kinematics::from(input), &mut springs);
        *history = springs.into();
        ContactOutput {
            normal_force: f.normal_force,
            tangential_force: f.tangential_force.into(),
            torque: f.torque.into(),
            elastic_energy: self.elastic_energy_at(input.overlap, input.radius, history),
        }
    }

    /// Whether the elastic energy depends on the effective radius (Hertz, Luding's variable
    /// unloading stiffness, Mindlin, JKR), so that [`Self::elastic_energy`] cannot give it.
    pub fn energy_needs_radius(&self) -> bool {
        let normal = match &self.normal {
            NormalModel::LinearViscoelastic(_) => false,
            NormalModel::HertzianViscoelastic(_) => true,
            NormalModel::LinearPlasticViscoelastic(l) => !l.constant_unloading_stiffness,
        };
        normal
            || matches!(self.friction.tangential, TangentialModel::Mindlin(_))
            || matches!(self.adhesion, AdhesionModel::Jkr(_))
    }

    /// Elastic energy of a contact at `overlap` with `history`: normal spring, sliding,
    /// rolling and torsion springs, adhesive potential (the same as
    /// [`ContactOutput::elastic_energy`] after the step).
    ///
    /// **Radius-dependent laws** ([`Self::energy_needs_radius`]: Hertz, Luding's plastic law,
    /// Mindlin, JKR) need the effective radius: this method returns NaN for them; use
    /// [`Self::elastic_energy_at`] (or the energy returned by [`Self::compute`]).
    pub fn elastic_energy(&self, overlap: f64, history: &ContactHistory) -> f64 {
        if self.energy_needs_radius() { f64::NAN } else { self.elastic_energy_at(overlap, f64::NAN, history) }
    }

    /// Elastic energy of a contact at `overlap` with effective radius `radius` and `history`.
    pub fn elastic_energy_at(&self, overlap: f64, radius: f64, history: &ContactHistory) -> f64 {
        self.normal.elastic_energy(overlap, radius, history)
            + self.friction.elastic_energy(overlap, radius, history)
            + self.adhesion.elastic_energy(overlap, radius, history)
    }

    /// How far apart (as a positive distance beyond touching, i.e. at overlap `-range`) the law
    /// can still produce a force, besides the window of the integrator: the reach of adhesive
    /// laws. Zero for non-adhesive laws.
    pub fn range(&self) -> f64 {
        self.adhesion.range()
    }

    /// Which parts of [`ContactHistory`] the law keeps between steps.
    pub fn history_layout(&self) -> HistoryLayout {
        let f = &self.friction;
        HistoryLayout {
            sliding: match &f.tangential {
                TangentialModel::None => false,
                TangentialModel::Sliding(s) => s.active() && s.stiffness > 0.0,
                TangentialModel::Mindlin(m) => m.friction_coefficient_static > 0.0,
            },
            rolling: f.rolling.is_some_and(|r| r.friction_coefficient_static > 0.0 && r.stiffness > 0.0),
            torsion: f.torsion.is_some_and(|t| t.friction_coefficient_static > 0.0 && t.stiffness > 0.0),
            max_overlap: matches!(self.normal, NormalModel::LinearPlasticViscoelastic(_)),
            bonded: self.adhesion.has_history(),
        }
    }

    /// Which parts of the contact machinery the law uses: tangential forces (rotation and
    /// contact-point velocities), rolling/torsion torques, and history (springs, plastic
    /// maximum overlap, irreversible bond). A frictionless linear or Hertz law uses none.
    pub fn features(&self) -> LawFeatures {
        LawFeatures {
            tangential: self.friction.tangential_active(),
            rolling_or_torsion: self.friction.spin_active(),
            history: self.friction.has_history()
                || matches!(self.normal, NormalModel::LinearPlasticViscoelastic(_))
                || self.adhesion.has_history(),
        }
    }

    /// Collision time of an isolated pair of effective mass `m` (where it does not depend on
    /// the impact: linear law, Walton-Braun without dissipation and cohesion). See
    /// [`Self::collision_time_at`].
    pub fn collision_time(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        self.normal.collision_time(reduced_mass)
    }

    /// Collision time of a head-on collision at normal speed `v` of a pair with effective
    /// mass `m` and radius `R*` (Hertz: [`HertzViscoelastic::collision`]).
    pub fn collision_time_at(&self, reduced_mass: f64, radius: f64, speed: f64) -> Result<f64, ContactError> {
        match &self.normal {
            NormalModel::HertzianViscoelastic(h) => Ok(h.collision(reduced_mass, radius, speed)?.time),
            n => n.collision_time(reduced_mass),
        }
    }

    /// Normal restitution of an isolated pair of effective mass `m` (linear law; Hertz, where
    /// it is a constant), see [`Self::restitution_at`].
    pub fn restitution(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        self.normal.restitution(reduced_mass)
    }

    /// Normal restitution at impact speed `v` (adds Luding's plastic laws without dissipation
    /// and cohesion, [`LinearPlasticViscoelastic::restitution_at`]).
    pub fn restitution_at(&self, reduced_mass: f64, radius: f64, speed: f64) -> Result<f64, ContactError> {
        match &self.normal {
            NormalModel::LinearPlasticViscoelastic(p) => p.restitution_at(reduced_mass, radius, speed),
            n => n.restitution(reduced_mass),
        }
    }

    /// Velocity-Verlet stability limit `2/omega_max` of an isolated pair of solid spheres with
    /// effective mass `m`: the largest of `omega^2 = k_n/m` (normal; plastic: k2),
    /// `3.5 k_t/m` (sliding spring: the contact point's effective mass includes rotation,
    /// `1 + m r^2/I = 7/2`) and `10 k/m` (rolling and torsion springs, lever 2R*; the value for
    /// a sphere on a wall, which bounds the pair value). Hertz and Mindlin stiffnesses depend
    /// on the overlap: [`Self::critical_time_step_at`]. Dense packings are unstable well below
    /// this limit (see [`LinearViscoelastic::critical_time_step`]).
    pub fn critical_time_step(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        let m = positive("reduced mass", reduced_mass)?;
        let dt_n = self.normal.critical_time_step(m)?;
        let w2 = self.spring_omega2(m, None)?;
        Ok(if w2 > 0.0 { dt_n.min(2.0 / w2.sqrt()) } else { dt_n })
    }

    /// [`Self::critical_time_step`] for a collision at normal speed `v` with effective radius
    /// `R*`: Hertz uses its tangent stiffness `2 E* sqrt(R* delta_max)`, Mindlin `8 G*
    /// sqrt(R* delta_max)`.
    pub fn critical_time_step_at(&self, reduced_mass: f64, radius: f64, speed: f64) -> Result<f64, ContactError> {
        let m = positive("reduced mass", reduced_mass)?;
        let r = positive("effective radius", radius)?;
        let v = positive("impact speed", speed)?;
        // Normal limit, and the largest overlap (undamped bound for the linear laws).
        let (dt_n, dmax) = match &self.normal {
            NormalModel::HertzianViscoelastic(h) => {
                let c = h.collision(m, r, v)?;
                let k_tan = 2.0 * h.elastic_modulus * (r * c.max_overlap).sqrt();
                (2.0 * (m / k_tan).sqrt(), c.max_overlap)
            }
            NormalModel::LinearViscoelastic(l) => (l.critical_time_step(m), v * (m / l.stiffness).sqrt()),
            NormalModel::LinearPlasticViscoelastic(p) => {
                (p.critical_time_step(m), v * (m / p.loading_stiffness).sqrt())
            }
        };
        let w2 = self.spring_omega2(m, Some((r, dmax)))?;
        Ok(if w2 > 0.0 { dt_n.min(2.0 / w2.sqrt()) } else { dt_n })
    }

    /// Largest squared angular frequency of the friction springs (see
    /// [`Self::critical_time_step`]); `overlap` = (R*, delta) for the Mindlin stiffness.
    fn spring_omega2(&self, m: f64, overlap: Option<(f64, f64)>) -> Result<f64, ContactError> {
        let f = &self.friction;
        let mut w2: f64 = 0.0;
        match &f.tangential {
            TangentialModel::None => {}
            TangentialModel::Sliding(s) => w2 = w2.max(3.5 * s.stiffness / m),
            TangentialModel::Mindlin(mi) => match overlap {
                Some((r, d)) => w2 = w2.max(3.5 * mi.stiffness(d, r) / m),
                None => return Err(velocity_dependent("critical time step", "Mindlin")),
            },
        }
        if let Some(r) = &f.rolling {
            w2 = w2.max(10.0 * r.stiffness / m);
        }
        if let Some(t) = &f.torsion {
            w2 = w2.max(10.0 * t.stiffness / m);
        }
        Ok(w2)
    }

    /// Recommended time step: MercuryDPM's fiftieth of the collision time (linear law;
    /// plastic: of the stiffest branch), but not above a tenth of the spring limit
    /// [`Self::critical_time_step`]. Hertz: [`Self::recommended_time_step_at`].
    pub fn recommended_time_step(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        let base = match &self.normal {
            NormalModel::LinearViscoelastic(l) => l.recommended_time_step(reduced_mass)?,
            NormalModel::LinearPlasticViscoelastic(p) => p.recommended_time_step(reduced_mass)?,
            NormalModel::HertzianViscoelastic(_) => {
                return Err(velocity_dependent("recommended time step", "HertzianViscoelastic"));
            }
        };
        Ok(base.min(0.1 * self.critical_time_step(reduced_mass)?))
    }

    /// Recommended time step for impacts up to normal speed `v` with effective radius `R*`:
    /// a fiftieth of the collision time (Hertz: at speed `v`, the shortest collision up to
    /// it), but not above a tenth of [`Self::critical_time_step_at`].
    pub fn recommended_time_step_at(&self, reduced_mass: f64, radius: f64, speed: f64) -> Result<f64, ContactError> {
        let base = match &self.normal {
            NormalModel::HertzianViscoelastic(h) => h.collision(reduced_mass, radius, speed)?.time / 50.0,
            NormalModel::LinearViscoelastic(l) => l.recommended_time_step(reduced_mass)?,
            NormalModel::LinearPlasticViscoelastic(p) => p.recommended_time_step(reduced_mass)?,
        };
        Ok(base.min(0.1 * self.critical_time_step_at(reduced_mass, radius, speed)?))
    }
}

/// MercuryDPM's mixing rule `2/(1/a + 1/b)`, zero when either value is zero (an infinite
/// value gives twice the other).
pub fn harmonic_mean(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 { 0.0 } else { 2.0 / (1.0 / a + 1.0 / b) }
}

/// All species of a simulation and the resolved law of every pair.
///
/// Adding a species creates its mixed pairs with every existing species (harmonic means, as
/// MercuryDPM's `SpeciesHandler::addObject`; [`Species::mix`]); [`SpeciesTable::set_mixed`]
/// overrides a pair. Walls have species like particles: a wall contact uses the pair of the
/// particle's and the wall's species. Pairs whose laws are of different kinds cannot be mixed:
/// [`SpeciesTable::try_add`] refuses such a species, [`SpeciesTable::add`] accepts it and gives
/// the pair the law of the lower-index species until it is set explicitly, and
/// [`SpeciesTable::check`] reports pairs still in that state.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpeciesTable {
    species: Vec<Species>,
    /// Row-major `n x n` table of pair laws, symmetric.
    pairs: Vec<PairLaw>,
    /// Pairs set explicitly by the user (kept when species are added).
    overridden: Vec<(usize, usize)>,
    /// Pairs that could not be mixed and are not overridden.
    unmixed: Vec<(usize, usize)>,
}

impl SpeciesTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// The mixed law of `a` and `b` (b <= a), or the fallback and whether mixing failed.
    fn mixed(&self, a: usize, b: usize) -> (PairLaw, bool) {
        match mix_laws(a, &self.species[a], b, &self.species[b]) {
            Ok(l) => (l, false),
            Err(_) => (self.species[a.min(b)].pair_law(), true),
        }
    }

    fn set_unmixed(&mut self, a: usize, b: usize, unmixed: bool) {
        let key = (a.min(b), a.max(b));
        self.unmixed.retain(|k| *k != key);
        if unmixed {
            self.unmixed.push(key);
        }
    }

    /// Adds a species and returns its index (see the type's documentation for pairs that
    /// cannot be mixed).
    pub fn add(&mut self, species: Species) -> usize {
        let old_n = self.species.len();
        self.species.push(species);
        let n = old_n + 1;
        let mut pairs = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                if a < old_n && b < old_n {
                    pairs.push(self.pairs[a * old_n + b]);
                } else {
                    let (law, failed) = self.mixed(a, b);
                    if failed && a >= b {
                        self.unmixed.push((b, a));
                    }
                    pairs.push(law);
                }
            }
        }
        self.pairs = pairs;
        old_n
    }

    /// Adds a species if it can be mixed with every species already present.
    pub fn try_add(&mut self, species: Species) -> Result<usize, ContactError> {
        let n = self.species.len();
        for (b, other) in self.species.iter().enumerate() {
            mix_laws(n, &species, b, other)?;
        }
        Ok(self.add(species))
    }

    /// Overrides the law between species `a` and `b` (both orders).
    pub fn set_mixed(&mut self, a: usize, b: usize, law: PairLaw) -> Result<(), ContactError> {
        self.check_index(a)?;
        self.check_index(b)?;
        let n = self.species.len();
        self.pairs[a * n + b] = law;
        self.pairs[b * n + a] = law;
        let key = (a.min(b), a.max(b));
        if !self.overridden.contains(&key) {
            self.overridden.push(key);
        }
        self.set_unmixed(a, b, false);
        Ok(())
    }

    /// Whether the pair `(a, b)` was set explicitly.
    pub fn is_overridden(&self, a: usize, b: usize) -> bool {
        self.overridden.contains(&(a.min(b), a.max(b)))
    }

    /// Fails with [`ContactError::Unmixable`] if some pair could not be mixed and was not set
    /// with [`Self::set_mixed`].
    pub fn check(&self) -> Result<(), ContactError> {
        match self.unmixed.iter().min() {
            None => Ok(()),
            Some(&(a, b)) => mix_laws(a, &self.species[a], b, &self.species[b]).map(|_| ()),
        }
    }

    fn check_index(&self, index: usize) -> Result<(), ContactError> {
        if index < self.species.len() {
            Ok(())
        } else {
            Err(ContactError::NoSuchSpecies { index, count: self.species.len() })
        }
    }

    /// Number of species.
    pub fn len(&self) -> usize {
        self.species.len()
    }

    /// True when there are no species.
    pub fn is_empty(&self) -> bool {
        self.species.is_empty()
    }

    /// The species with index `i`.
    pub fn get(&self, i: usize) -> Option<&Species> {
        self.species.get(i)
    }

    /// Mutable access to species `i`; mixed pairs that were not overridden are re-mixed.
    pub fn update(&mut self, i: usize, f: impl FnOnce(&mut Species)) -> Result<(), ContactError> {
        self.check_index(i)?;
        f(&mut self.species[i]);
        let n = self.species.len();
        for b in 0..n {
            if !self.is_overridden(i, b) {
                let (law, failed) = self.mixed(i.max(b), i.min(b));
                self.pairs[i * n + b] = law;
                self.pairs[b * n + i] = law;
                self.set_unmixed(i, b, failed);
            }
        }
        Ok(())
    }

    /// Iterates over the species in index order.
    pub fn iter(&self) -> impl Iterator<Item = &Species> {
        self.species.iter()
    }

    /// The union of the features of every pair law (what the scene needs).
    pub fn features(&self) -> LawFeatures {
        self.pairs.iter().fold(LawFeatures::default(), |f, p| f.union(p.features()))
    }

    /// The union of the history layouts of every pair law.
    pub fn history_layout(&self) -> HistoryLayout {
        self.pairs.iter().fold(HistoryLayout::default(), |h, p| h.union(p.history_layout()))
    }

    /// A pair law of the composition every pair shares (the same parts, parameters possibly
    /// per pair), if they all share one.
    pub fn uniform_shape(&self) -> Option<&PairLaw> {
        let first = self.pairs.first()?;
        self.pairs.iter().all(|p| p.same_shape(first)).then_some(first)
    }

    /// The law every pair shares, if they all share one.
    pub fn uniform_law(&self) -> Option<&PairLaw> {
        let first = self.pairs.first()?;
        self.pairs.iter().all(|p| p == first).then_some(first)
    }

    /// The largest [`PairLaw::range`] of any pair.
    pub fn max_range(&self) -> f64 {
        self.pairs.iter().fold(0.0, |r, p| r.max(p.range()))
    }

    /// The law between species `a` and `b`. Panics on an out-of-range index (callers
    /// validate species indices when particles and walls are added).
    #[inline(always)]
    pub fn pair(&self, a: usize, b: usize) -> &PairLaw {
        &self.pairs[a * self.species.len() + b]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn mixing_uses_harmonic_means() {
        let mut t = SpeciesTable::new();
        t.add(Species::linear(2000.0, 100.0, 1.0).unwrap());
        t.add(Species::linear(1000.0, 300.0, 0.0).unwrap());
        let NormalModel::LinearViscoelastic(l) = t.pair(0, 1).normal else { panic!("linear expected") };
        assert_eq!(l.stiffness, 150.0);
        assert_eq!(l.dissipation, 0.0);
        assert_eq!(t.pair(0, 1), t.pair(1, 0));
        let NormalModel::LinearViscoelastic(own) = t.pair(1, 1).normal else { panic!("linear expected") };
        assert_eq!(own.stiffness, 300.0);
        assert!(t.check().is_ok());
    }

    #[test]
    fn override_survives_adding_species() {
        let mut t = SpeciesTable::new();
        t.add(Species::linear(1.0, 1.0, 0.0).unwrap());
        t.add(Species::linear(1.0, 3.0, 0.0).unwrap());
        let law = PairLaw::new(NormalModel::LinearViscoelastic(LinearViscoelastic::new(7.0, 0.5).unwrap()));
        t.set_mixed(0, 1, law).unwrap();
        t.add(Species::linear(1.0, 5.0, 0.0).unwrap());
        assert_eq!(*t.pair(1, 0), law);
        assert!(t.set_mixed(0, 9, law).is_err());
    }

    /// Hertz mixing of species moduli E/(2(1-nu^2)) is the exact two-material E*.
    #[test]
    fn hertz_mixing_is_exact_contact_mechanics() {
        let a = Species::hertz_mindlin(2700.0, 7.0e10, 0.33, 0.5, 0.4).unwrap();
        let b = Species::hertz_mindlin(8900.0, 1.2e11, 0.35, 0.5, 0.4).unwrap();
        let m = a.mix(&b).unwrap();
        let NormalModel::HertzianViscoelastic(h) = m.normal else { panic!("hertz expected") };
        let e_star = crate::effective_modulus(7.0e10, 0.33, 1.2e11, 0.35).unwrap();
        assert!((h.elastic_modulus / e_star - 1.0).abs() < 1e-14);
        let TangentialModel::Mindlin(mi) = m.friction.tangential else { panic!("mindlin expected") };
        let g_star = crate::effective_shear_modulus(7.0e10, 0.33, 1.2e11, 0.35).unwrap();
        assert!((mi.shear_modulus / g_star - 1.0).abs() < 1e-14);
    }

    #[test]
    fn unmixable_pairs_are_reported_until_overridden() {
        let mut t = SpeciesTable::new();
        t.add(Species::linear(1.0, 1.0, 0.0).unwrap());
        let hertz = Species::hertz(1.0, 1e9, 0.3, 0.9).unwrap();
        assert!(matches!(t.try_add(hertz.clone()), Err(ContactError::Unmixable { part: "normal", .. })));
        assert_eq!(t.len(), 1);
        t.add(hertz);
        let e = t.check().unwrap_err();
        assert!(e.to_string().contains("species 0 and 1"), "{e}");
        assert_eq!(*t.pair(0, 1), t.get(0).unwrap().pair_law());
        t.set_mixed(0, 1, t.get(1).unwrap().pair_law()).unwrap();
        assert!(t.check().is_ok());
    }

    #[test]
    fn features_are_truthful() {
        let lin = Species::linear(1.0, 1.0, 0.0).unwrap();
        assert_eq!(lin.pair_law().features(), LawFeatures::default());
        let fr =
            lin.clone().with_sliding_friction(Friction { stiffness: 1.0, dissipation: 0.0, coefficient: 0.5 }).unwrap();
        let f = fr.pair_law().features();
        assert!(f.tangential && f.history && !f.rolling_or_torsion);
        let visc = lin.clone().with_viscous_friction(ViscousFriction { dissipation: 1.0, coefficient: 0.5 }).unwrap();
        let f = visc.pair_law().features();
        assert!(f.tangential && !f.history);
        let zero_mu =
            lin.clone().with_sliding_friction(Friction { stiffness: 1.0, dissipation: 0.0, coefficient: 0.0 }).unwrap();
        assert_eq!(zero_mu.pair_law().features(), LawFeatures::default());
        let roll =
            lin.clone().with_rolling_friction(Friction { stiffness: 1.0, dissipation: 0.0, coefficient: 0.1 }).unwrap();
        let f = roll.pair_law().features();
        assert!(!f.tangential && f.rolling_or_torsion && f.history && f.needs_rotation());
        let plastic = Species::linear_plastic(1.0, 1.0, 2.0, 0.0, 0.1, 0.0).unwrap();
        assert!(plastic.pair_law().features().history);
        let irr = lin.clone().with_irreversible_adhesion(Adhesion { max_force: 1.0, stiffness: 10.0 }).unwrap();
        assert!(irr.pair_law().features().history);
        assert_eq!(irr.pair_law().range(), 0.1);
        let rev = lin.with_reversible_adhesion(Adhesion { max_force: 1.0, stiffness: 10.0 }).unwrap();
        assert!(!rev.pair_law().features().history);
        // A frictionless species mixed with a frictional one: frictionless (harmonic mean 0).
        let mut t = SpeciesTable::new();
        t.add(Species::linear(1.0, 1.0, 0.0).unwrap());
        t.add(fr);
        assert_eq!(t.pair(0, 1).features(), LawFeatures::default());
        assert!(t.features().tangential);
    }

    #[test]
    fn species_names_follow_mercurydpm() {
        let s = Species::linear(1.0, 1.0, 0.0).unwrap();
        assert_eq!(s.kind(), "LinearViscoelasticSpecies");
        let s = s
            .with_sliding_friction(Friction { stiffness: 1.0, dissipation: 0.0, coefficient: 0.5 })
            .unwrap()
            .with_reversible_adhesion(Adhesion { max_force: 1.0, stiffness: 1.0 })
            .unwrap();
        assert_eq!(s.kind(), "LinearViscoelasticSlidingFrictionReversibleAdhesiveSpecies");
        // MercuryDPM's class for Mindlin with rolling resistance holds torsion as well (zero
        // here): restart files name it; messages name what the species has.
        let f = |coefficient| Friction { stiffness: 1.0, dissipation: 0.0, coefficient };
        let hm = Species::hertz_mindlin(1.0, 1e9, 0.3, 0.9, 0.3).unwrap().with_rolling_friction(f(0.1)).unwrap();
        assert_eq!(hm.kind(), "HertzianViscoelasticMindlinRollingTorsionSpecies");
        assert_eq!(hm.label(), "HertzianViscoelasticMindlinRollingSpecies");
        let hmt = hm.clone().with_torsion_friction(f(0.1)).unwrap();
        assert_eq!(hmt.label(), "HertzianViscoelasticMindlinRollingTorsionSpecies");
        assert_eq!(hmt.kind(), hmt.label());
        let lin = Species::linear(1.0, 1.0, 0.0).unwrap().with_sliding_friction(f(0.5)).unwrap();
        let rolling = lin.clone().with_rolling_friction(f(0.1)).unwrap();
        assert_eq!(rolling.kind(), "LinearViscoelasticFrictionSpecies");
        assert_eq!(rolling.label(), "LinearViscoelasticSlidingFrictionRollingSpecies");
        let torsion = lin.clone().with_torsion_friction(f(0.1)).unwrap();
        assert_eq!(torsion.label(), "LinearViscoelasticSlidingFrictionTorsionSpecies");
        let both = rolling.with_torsion_friction(f(0.1)).unwrap();
        assert_eq!(both.label(), "LinearViscoelasticFrictionSpecies");
        assert_eq!(lin.label(), lin.kind());
        let wb = Species::walton_braun(1.0, 1.0, 2.0, 0.0, 0.1, 0.0)
            .unwrap()
            .with_jkr_adhesion(Jkr { surface_energy: 0.1, reach: 1e-6 })
            .unwrap();
        assert_eq!(wb.kind(), "LinearPlasticViscoelasticJKRAdhesiveSpecies");
    }

    #[test]
    fn elastic_energy_includes_springs_and_needs_radius_where_it_must() {
        let s = Species::linear(1.0, 100.0, 0.0)
            .unwrap()
            .with_sliding_friction(Friction { stiffness: 10.0, dissipation: 0.0, coefficient: 0.5 })
            .unwrap();
        let law = s.pair_law();
        let h = ContactHistory { sliding: DVec3::new(0.1, 0.0, 0.0), ..ContactHistory::default() };
        assert!((law.elastic_energy(0.2, &h) - (0.5 * 100.0 * 0.04 + 0.5 * 10.0 * 0.01)).abs() < 1e-15);
        let hz = Species::hertz(1.0, 1e9, 0.3, 0.9).unwrap().pair_law();
        assert!(hz.energy_needs_radius());
        assert!(hz.elastic_energy(1e-6, &ContactHistory::default()).is_nan());
        assert!(hz.elastic_energy_at(1e-6, 1e-3, &ContactHistory::default()) > 0.0);
    }

    #[test]
    fn rayleigh_time_step_of_a_hertz_mindlin_species() {
        let s = Species::hertz_mindlin(2800.0, 4.8e10, 0.2, 1.0, 0.35).unwrap();
        let dt = s.rayleigh_time_step(0.01).unwrap();
        let g = 4.8e10 / 2.4;
        let expect = crate::rayleigh_time_step(0.01, 2800.0, g, 0.2).unwrap();
        assert!((dt / expect - 1.0).abs() < 1e-12, "{dt} vs {expect}");
        assert!(Species::linear(1.0, 1.0, 0.0).unwrap().rayleigh_time_step(0.01).is_err());
    }

    #[test]
    fn time_step_helpers() {
        let lin = Species::linear(1.0, 1e4, 0.0).unwrap().pair_law();
        let m = 1e-3;
        assert_eq!(lin.critical_time_step(m).unwrap(), 2.0 * (m / 1e4f64).sqrt());
        let fr = Species::linear(1.0, 1e4, 0.0)
            .unwrap()
            .with_sliding_friction(Friction { stiffness: 1e4, dissipation: 0.0, coefficient: 0.5 })
            .unwrap()
            .pair_law();
        assert!((fr.critical_time_step(m).unwrap() - 2.0 * (m / 3.5e4f64).sqrt()).abs() < 1e-15);
        let hz = Species::hertz_mindlin(2800.0, 4.8e10, 0.2, 0.9, 0.35).unwrap().pair_law();
        assert!(hz.collision_time(m).is_err());
        assert!(hz.critical_time_step(m).is_err());
        let tc = hz.collision_time_at(5.8643e-3, 0.005, 20.0).unwrap();
        assert!(tc > 40e-6 && tc < 45e-6, "{tc}");
        assert!(hz.recommended_time_step_at(5.8643e-3, 0.005, 20.0).unwrap() <= tc / 50.0);
        assert!(hz.critical_time_step_at(5.8643e-3, 0.005, 20.0).unwrap() > tc / 50.0);
        // Hertz restitution is a constant of the law.
        assert!((hz.restitution(1.0).unwrap() - 0.9).abs() < 1e-14);
        assert!((lin.recommended_time_step(m).unwrap() - lin.collision_time(m).unwrap() / 50.0).abs() < 1e-18);
    }
}
