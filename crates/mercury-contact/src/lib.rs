//! # Brief overview
//!
//! Species (materials) and the contact laws between them.
//!
//! - [`Species`]: a material: density plus a contact law ([`NormalModel`]).
//! - [`LinearViscoelastic`]: the linear spring-dashpot `f_n = k delta - gamma v_n`, with the
//!   seed's helpers between (contact time, restitution, mass) and (k, gamma).
//! - [`SpeciesTable`]: all species of a simulation and the law of every species *pair*: mixed
//!   automatically (MercuryDPM's harmonic means) unless overridden.
//!
//! Contact laws are pure functions of (overlap, relative motion, history): they perform no
//! I/O, hold no particle state and never look at positions. Sign conventions: the unit normal
//! `n` points from particle `j` to particle `i`; the normal relative velocity is
//! `v_n = (v_i - v_j) . n` (negative while approaching); a positive normal force is repulsive.
//!
//! Units: SI or any consistent system; stiffness is force per length, dissipation force per
//! velocity, density mass per volume (per area for 2D disks).

#![deny(missing_docs)]

mod interaction;
mod linear;
mod species;

pub use interaction::{ContactHistory, ContactInput, ContactOutput, LawFeatures};
pub use linear::LinearViscoelastic;
pub use species::{NormalModel, PairLaw, Species, SpeciesTable, harmonic_mean};

/// Errors raised for invalid contact-law parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContactError {
    /// A parameter was out of its accepted range.
    #[error("{name} = {value} is out of range: expected {expected}")]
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
        "contact is overdamped (dissipation {dissipation} >= 2 sqrt(k m) = {critical}): no collision time or restitution"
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
