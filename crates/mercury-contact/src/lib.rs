//! # Brief overview
//!
//! Species (materials) and the contact laws between them: MercuryDPM's library of contact
//! laws, composed per species as **normal x friction x adhesion**, so a scene pays only for
//! what it uses.
//!
//! - [`Species`]: a material: density plus the three parts of its contact law,
//!   [`NormalModel`], [`FrictionModel`] and [`AdhesionModel`]. Built with constructors such as
//!   [`Species::linear`], [`Species::hertz`], [`Species::hertz_mindlin`],
//!   [`Species::linear_plastic`], [`Species::walton_braun`] and the `with_*` builders.
//! - Normal laws: [`LinearViscoelastic`] (spring-dashpot), [`HertzViscoelastic`] (Hertz with a
//!   restitution-preserving dashpot), [`LinearPlasticViscoelastic`] (Luding's elasto-plastic
//!   hysteretic law; Walton-Braun with a constant unloading stiffness).
//! - Friction: [`SlidingFriction`] (Cundall-Strack spring-dashpot with a Coulomb cap, or
//!   viscous-Coulomb without spring), [`MindlinFriction`] (Hertz-Mindlin no-slip stiffness),
//!   [`RollingFriction`] and [`TorsionFriction`] (Luding's rolling and torsion resistance).
//! - Adhesion: [`LinearAdhesion`] (reversible or irreversible, MercuryDPM's laws) and
//!   [`JkrAdhesion`] (linear JKR with pull-off force `(3/2) pi w R*`).
//! - [`PairLaw`]: the resolved law of one species *pair*; [`PairLaw::compute`] is what the
//!   engine calls for every contact and step.
//! - [`SpeciesTable`]: all species of a simulation and the law of every species pair: mixed
//!   automatically (MercuryDPM's harmonic means) unless overridden. Wall species are ordinary
//!   species.
//!
//! Contact laws are pure functions of (overlap, relative motion, history): they perform no
//! I/O, hold no particle state and never look at positions. Sign conventions: the unit normal
//! `n` points from particle `j` to particle `i`; the normal relative velocity is
//! `v_n = (v_i - v_j) . n` (negative while approaching); a positive normal force is repulsive.
//!
//! Units: SI or any consistent system; stiffness is force per length, dissipation force per
//! velocity (except the dimensionless Hertz and Mindlin dissipation parameters), density mass
//! per volume (per area for 2D disks), moduli force per area, surface energy energy per area.

#![deny(missing_docs)]

mod adhesion;
mod friction;
mod hertz;
mod interaction;
mod linear;
mod plastic;
mod real;
mod species;
mod tsuji;

pub use adhesion::{AdhesionModel, JkrAdhesion, LinearAdhesion};
pub use friction::{
    FrictionModel, MindlinFriction, RollingFriction, SlidingFriction, TangentialModel, TorsionFriction, coulomb,
    rotate_into_plane,
};
pub use hertz::{
    HertzCollision, HertzViscoelastic, effective_modulus, effective_shear_modulus, hertz_dissipation_without_tension,
    mercurydpm_hertz_dissipation, rayleigh_time_step,
};
pub use interaction::{
    ContactHistory, ContactInput, ContactOutput, Forces, HistoryLayout, Kinematics, LawFeatures, Springs,
};
pub use linear::LinearViscoelastic;
pub use plastic::LinearPlasticViscoelastic;
pub use real::{LaneMask, Lanes, MAX_LANES, Mask, Params, Real, V3};
pub use species::{
    Adhesion, Friction, Jkr, Mindlin, NormalModel, PairLaw, Species, SpeciesTable, ViscousFriction, harmonic_mean,
};
pub use tsuji::{tsuji_damping, tsuji_restitution};

/// Errors raised for invalid contact-law parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContactError {
    /// A parameter was out of its accepted range.
    #[error("{name} = {} is out of range: expected {expected}", mercury_fmt::exact(*.value))]
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// The dashpot is so strong that the contact is overdamped: no collision time exists.
    #[error(
        "contact is overdamped (dissipation {} >= 2 sqrt(k m) = {}): no collision time or restitution",
        mercury_fmt::exact(*.dissipation), mercury_fmt::num(*.critical)
    )]
    Overdamped {
        /// Dissipation given.
        dissipation: f64,
        /// Critical dissipation for the given mass.
        critical: f64,
    },
    /// A species index was out of range.
    #[error("species {index} does not exist (there are {count} species)")]
    NoSuchSpecies {
        /// Index asked for.
        index: usize,
        /// Number of species.
        count: usize,
    },
    /// Two species whose laws are of different kinds cannot be mixed automatically; set the
    /// pair explicitly with [`SpeciesTable::set_mixed`].
    #[error(
        "species {a} and {b} cannot be mixed automatically: their {part} laws differ ({law_a} vs {law_b}); set the pair with set_mixed"
    )]
    Unmixable {
        /// First species index (or `usize::MAX` when mixing species outside a table).
        a: usize,
        /// Second species index.
        b: usize,
        /// Which part: "normal", "tangential friction" or "adhesion".
        part: &'static str,
        /// Kind of the first species' law.
        law_a: &'static str,
        /// Kind of the second species' law.
        law_b: &'static str,
    },
    /// The quantity asked for does not exist for this law as asked (for example the collision
    /// time of a Hertz law, which depends on the impact velocity: use the `_at` variant).
    #[error("{quantity} is not defined for the {law} law without {missing}")]
    NotApplicable {
        /// What was asked for.
        quantity: &'static str,
        /// The law.
        law: &'static str,
        /// What would make it defined.
        missing: &'static str,
    },
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, ContactError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ContactError::OutOfRange { name, value, expected: "a finite number > 0" })
    }
}

/// Checks that `value` is finite and non-negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, ContactError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ContactError::OutOfRange { name, value, expected: "a finite number >= 0" })
    }
}

/// Checks that a restitution coefficient lies in (0, 1].
pub(crate) fn restitution_in_range(value: f64) -> Result<f64, ContactError> {
    if value > 0.0 && value <= 1.0 {
        Ok(value)
    } else {
        Err(ContactError::OutOfRange { name: "restitution", value, expected: "a number in (0, 1]" })
    }
}

/// Reduced (effective) mass `m1 m2 / (m1 + m2)`; an infinite mass (fixed particle or wall,
/// given as `f64::INFINITY`) gives the other mass.
pub fn reduced_mass(m1: f64, m2: f64) -> f64 {
    if m1.is_infinite() {
        m2
    } else if m2.is_infinite() {
        m1
    } else {
        m1 * m2 / (m1 + m2)
    }
}
