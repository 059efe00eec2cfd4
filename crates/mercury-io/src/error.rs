//! Errors of the I/O crate: every one names the file, and where it applies the line and field.

use std::path::PathBuf;

/// An I/O or format error.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system refused a read or write.
    #[error("{action} {path}: {source}")]
    Os {
        /// What was attempted ("cannot write", "cannot read", ...).
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file's content does not match its format.
    #[error("{path}:{line}: {field}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The field (key) concerned.
        field: String,
        /// What was expected and what was found.
        message: String,
    },
    /// A scene key overridden on the command line (`--set KEY=VALUE`) is wrong: the error
    /// names the override instead of a line.
    #[error("{path}: --set {set}: {field}{message}")]
    Override {
        /// The scene file.
        path: PathBuf,
        /// The override as given (`species.grain.friction.coefficient=-1`).
        set: String,
        /// The field concerned, followed by `: ` (empty when the override itself is malformed).
        field: String,
        /// What was expected and what was found.
        message: String,
    },
    /// A resumed run found an output file shorter than when its restart file was written.
    #[error(
        "{path} has {found} bytes, fewer than the {expected} it had when the restart file was written: it is not this run's file (move it away, or resume with --out into another folder)"
    )]
    Resume {
        /// The file.
        path: PathBuf,
        /// Its length now.
        found: u64,
        /// Its length at the restart point.
        expected: u64,
    },
    /// A section of a restart file's trailing block was given an invalid name or line.
    #[error("restart section [{section}]: {message}")]
    Section {
        /// The section's name.
        section: String,
        /// What is wrong.
        message: String,
    },
    /// A mesh file (STL, OBJ) that cannot be read or holds a broken triangle.
    #[error("{path}: {message}")]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong (naming the triangle where one is at fault).
        message: String,
    },
    /// The file parsed, but the values describe an invalid simulation.
    #[error("{path}: {source}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What the engine rejected.
        source: mercury_core::CoreError,
    },
}

impl IoError {
    pub(crate) fn os(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Os { action, path: path.into(), source }
    }
}
