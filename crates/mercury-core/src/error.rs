//! Errors of the engine core.

use mercury_contact::ContactError;
use mercury_geometry::GeometryError;

/// Boxed error returned by user hooks and output sinks.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Errors raised by the engine core: invalid settings or input values.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// A value was out of its accepted range.
    #[error("{field} = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// What was set (for example `particle 3 radius`).
        field: String,
        /// The offending value, as text.
        value: String,
        /// What is accepted.
        expected: String,
    },
    /// A species index did not exist.
    #[error("{what} refers to species {index}, but only {count} species exist")]
    NoSuchSpecies {
        /// Who referred to it.
        what: String,
        /// Index asked for.
        index: usize,
        /// Number of species.
        count: usize,
    },
    /// The time step exceeds the integrator's stability limit for a species pair.
    #[error(
        "time step {} is above the stability limit {} for {pair} ({detail}): use a time step <= {} (for example --dt auto)",
        mercury_fmt::exact(*.dt), mercury_fmt::num(*.limit), mercury_fmt::num(*.limit)
    )]
    TimeStepTooLarge {
        /// The time step asked for.
        dt: f64,
        /// The largest accepted time step.
        limit: f64,
        /// The species pair that sets the limit.
        pair: String,
        /// Integrator, what sets the limit (the normal contact or a friction spring or dashpot,
        /// with its contact time or damping rate and critical ratio) and dt over the limit.
        detail: String,
    },
    /// A setting required to run was missing.
    #[error("cannot run: {0}")]
    Incomplete(String),
    /// The initial contacts overlap beyond the overlap blow-up criterion (particles at the
    /// same point, a particle inside a wall): the run would stop at its first check.
    #[error("before the first step: {0}")]
    InitialOverlap(String),
    /// An invalid contact-law parameter.
    #[error(transparent)]
    Contact(#[from] ContactError),
    /// Invalid wall geometry.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
}

impl CoreError {
    /// `value` is echoed as given ([`mercury_fmt::Echo`]: the shortest digits that read back
    /// to it, scientific when long).
    pub(crate) fn range(field: impl Into<String>, value: impl mercury_fmt::Echo, expected: &str) -> Self {
        Self::OutOfRange { field: field.into(), value: value.echo(), expected: expected.into() }
    }
}

/// Errors that end a run.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// The settings do not allow a run.
    #[error(transparent)]
    Settings(#[from] CoreError),
    /// `setup_initial_conditions` failed.
    #[error("setting up the initial conditions failed: {0}")]
    Setup(BoxError),
    /// The run blew up: non-finite state, or particles moving more than their radius per step.
    #[error(
        "the run blew up at t = {} (step {step}), particles {}: {cause}",
        mercury_fmt::num(*.time),
        .particles.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", ")
    )]
    BlowUp {
        /// Simulated time at detection.
        time: f64,
        /// Steps taken.
        step: u64,
        /// Indices of the particles concerned (at most 10, fastest first).
        particles: Vec<usize>,
        /// What was seen and the likely cause.
        cause: String,
    },
    /// The output sink failed (disk full, unwritable folder...).
    #[error("writing output failed at t = {}: {source}", mercury_fmt::num(*.time))]
    Output {
        /// Simulated time of the failure.
        time: f64,
        /// What went wrong.
        source: BoxError,
    },
    /// A particle left the domain along an axis with no wall or boundary to hold it
    /// ([`crate::EscapePolicy::Error`]).
    #[error(
        "particle id {id} (index {index}) left the domain at t = {}: position {} is outside [{}, {}] x [{}, {}] x [{}, {}] (no wall or boundary holds it; set the escape policy to delete to let particles leave)",
        mercury_fmt::num(*.time),
        mercury_fmt::vector_sig(&[.position.x, .position.y, .position.z], 10),
        mercury_fmt::exact(.min.x), mercury_fmt::exact(.max.x), mercury_fmt::exact(.min.y),
        mercury_fmt::exact(.max.y), mercury_fmt::exact(.min.z), mercury_fmt::exact(.max.z)
    )]
    Escape {
        /// Simulated time at the end of the step in which it left.
        time: f64,
        /// The particle's id.
        id: u64,
        /// Its index.
        index: usize,
        /// Its position.
        position: glam::DVec3,
        /// Domain minimum corner.
        min: glam::DVec3,
        /// Domain maximum corner.
        max: glam::DVec3,
    },
}
