//! # Brief overview
//!
//! The engine core of mercury: the [`Simulation`] (MercuryDPM's `DPMBase`) with its
//! [`Particles`] (one contiguous array per quantity), walls, species, contacts, the velocity
//! Verlet [`Integrator`] and the solve loop ([`Simulation::solve`]), which calls user
//! [`Hooks`] and an [`Output`] sink.
//!
//! **Architecture invariant:** this crate performs no file I/O. Output goes through the
//! [`Output`] trait, implemented by `mercury-io`; restart files are read there and turned into
//! a `Simulation` with [`Simulation::restore_particle`] and friends.
//!
//! **Determinism:** every sum (forces on a particle, energies) runs in an order fixed by
//! particle indices and contact order, never by timing; the random generator is a seeded PCG64
//! owned by the simulation.

#![deny(missing_docs)]

pub mod boundaries;
mod coincident;
mod contacts;
mod describe;
mod error;
mod escape;
mod forces;
mod integrate;
pub mod memory;
mod neighbors;
mod observe;
mod pairs;
mod particles;
mod periodic;
mod planar;
mod simd;
mod simulation;
mod solve;
mod state;
mod timestep;

pub use boundaries::{
    DeletionBoundary, DeletionRegion, DischargeRecord, InsertionBoundary, InsertionRegion, OpeningSnapshot,
    RadiusDistribution,
};
pub use coincident::COINCIDENT_TOLERANCE;
pub use contacts::{ContactDetail, PairContact, Partner, WallContactRecord};
pub use error::{BoxError, CoreError, SolveError};
pub use escape::EscapePolicy;
pub use integrate::{Integrator, STABILITY_SAFETY};
pub use memory::MemoryEstimate;
pub use observe::Energies;
pub use particles::{Particle, ParticleState, Particles};
pub use periodic::{LeesEdwards, Periodicity};
pub use simd::SimdLevel;
pub use simulation::{Dimension, Simulation, particle_inertia, particle_mass};
pub use solve::{
    Hooks, NoHooks, NoOutput, OVERLAP_CHECK_INTERVAL, OVERLAP_LIMIT, Output, OutputEvent, Outputs, RunSummary,
};
pub use state::{HookState, RESERVED_SECTION_NAMES, Section};
pub use timestep::{
    ACCURACY_STEPS_PER_CONTACT, AUTO_STEPS_PER_CONTACT, DENSE_PACKING_RATIO, PairTimeStep, RAYLEIGH_BOUND_LABEL,
    RAYLEIGH_FRACTION, RESTITUTION_TOLERANCE, TimeStepAnalysis, dashpot_limit, rayleigh_time_of,
    restitution_error_bound, steps_for_restitution_error,
};

pub use glam::{DQuat, DVec3};
pub use mercury_contact as contact;
pub use mercury_geometry as geometry;
pub use rand_pcg::Pcg64;
