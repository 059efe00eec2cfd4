//! # Brief overview
//!
//! `mercury` simulates granular materials with soft spheres (and 2D disks): the discrete
//! particle method of MercuryDPM, in Rust. This crate is the facade: it re-exports the
//! focused crates and adds the glue a driver needs.
//!
//! - [`core`]: [`Simulation`], [`Particle`], the solve loop and its [`Hooks`].
//! - [`contact`]: species and contact laws ([`Species`], [`LinearViscoelastic`]).
//! - [`geometry`]: vectors and walls ([`Wall`], [`InfiniteWall`]).
//! - [`broad_phase`]: neighbour search.
//! - [`io`]: MercuryDPM's files ([`FileOutput`], [`read_restart`]) and ParaView's
//!   ([`VtkOutput`]).
//! - [`post`]: time-averaged depth profiles (density, velocity, stress) and flow-law fits.
//! - [`cg`]: coarse-grained fields (MercuryCG): density, velocity, stress, fabric,
//!   temperature on grids, from files or a running simulation.
//! - [`check`]: NaN-propagating maxima for the error accumulations of checks.
//! - [`fmt`]: numbers for people (four significant digits, no `-0`), used by every message.
//! - [`driver`]: common command-line options and [`driver::run`], which builds or restores a
//!   simulation, runs it and writes its files.
//! - [`memory`]: the memory guard (a run's estimated memory against what the machine has).
//!
//! ```no_run
//! use mercury::prelude::*;
//!
//! let mut sim = Simulation::new("bounce");
//! sim.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
//! sim.set_time_step(1e-5).unwrap();
//! sim.set_time_max(1.0).unwrap();
//! sim.add_species(Species::linear(2000.0, 1e4, 0.0).unwrap());
//! sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
//! sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, 0.1), 0.005)).unwrap();
//! let mut out = FileOutput::new("out/bounce", "bounce", OutputSettings::every(100)).unwrap();
//! sim.solve(&mut NoHooks, &mut out).unwrap();
//! ```

//!
//! Contact laws take their parameters by name, and a law from a contact time names the mass
//! it is for (the README's example):
//!
//! ```
//! use mercury::prelude::*;
//! let law = LinearViscoelastic::for_equal_particles(1e-3, 0.8, particle_mass(2500.0, 5e-3, Dimension::Three))?;
//! let grain = Species::new(2500.0, NormalModel::LinearViscoelastic(law))?
//!     .with_sliding_friction(Friction { stiffness: 2.0 / 7.0 * law.stiffness, coefficient: 0.5, ..Friction::default() })?
//!     .with_rolling_friction(Friction { stiffness: 2.0 / 7.0 * law.stiffness, coefficient: 0.1, ..Friction::default() })?;
//! assert_eq!(grain.kind(), "LinearViscoelasticFrictionSpecies");
//! # Ok::<(), mercury::contact::ContactError>(())
//! ```

#![deny(missing_docs)]

pub mod driver;
pub mod faults;
pub mod memory;
#[cfg(feature = "plot")]
pub mod plot;

pub use mercury_cg as cg;
pub use mercury_check as check;
pub use mercury_contact as contact;
pub use mercury_core as core;
pub use mercury_fmt as fmt;
pub use mercury_geometry as geometry;
pub use mercury_hgrid as broad_phase;
pub use mercury_io as io;
pub use mercury_post as post;

pub use mercury_contact::{LinearViscoelastic, NormalModel, PairLaw, Species, SpeciesTable};
pub use mercury_core::{
    BoxError, CoreError, Dimension, Energies, EscapePolicy, HookState, Hooks, Integrator, NoHooks, NoOutput, Output,
    OutputEvent, Particle, Particles, RunSummary, Simulation, SolveError,
};
pub use mercury_core::{
    DeletionBoundary, DeletionRegion, DischargeRecord, InsertionBoundary, InsertionRegion, OpeningSnapshot,
    RadiusDistribution,
};
pub use mercury_geometry::{DQuat, DVec3, InfiniteWall, Wall, WallShape};
pub use mercury_io::{FileKind, FileOutput, FileSpec, IoError, OutputSettings, VtkFormat, VtkOutput, read_restart};

/// Everything a driver usually needs, in one `use mercury::prelude::*;`.
pub mod prelude {
    pub use crate::driver::{self, DriverArgs, OutputFile};
    pub use crate::fmt::Num;
    pub use mercury_contact::{
        Adhesion, Friction, Jkr, LinearViscoelastic, Mindlin, NormalModel, PairLaw, Species, ViscousFriction,
        reduced_mass,
    };
    pub use mercury_core::{
        BoxError, Dimension, EscapePolicy, HookState, Hooks, Integrator, NoHooks, NoOutput, Particle, Simulation,
        particle_mass,
    };
    pub use mercury_geometry::{DQuat, DVec3, InfiniteWall, Wall};
    pub use mercury_io::{FileOutput, FileSpec, OutputSettings, StateReader, StateWriter, VtkFormat, VtkOutput};
}
