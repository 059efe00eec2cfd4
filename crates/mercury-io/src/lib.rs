//! # Brief overview
//!
//! MercuryDPM's file formats for mercury, and the file output sink.
//!
//! - [`FileOutput`]: implements the core's `Output` trait; writes `NAME.data`, `NAME.fstat`,
//!   `NAME.ene`, `NAME.restart` into a folder, each with its own [`FileSpec`].
//! - [`formats`]: the record writers (and [`DataRecord`] / [`EneRecord`] for reading back).
//! - [`read_restart`] / [`write_restart`]: restart files in MercuryDPM 1.0's layout (which
//!   MercuryDPM reads as they are) plus a trailing block with mercury's exact state, so a run
//!   continues bit for bit; MercuryDPM's own restart files read too.
//! - [`VtkOutput`] ([`vtk`]): ParaView files (`NAME_N.vtu` per saved step, `NAME.pvd`),
//!   and [`vtk::write_data_series`] to convert a `.data` file.
//! - [`read_scene`] ([`scene`]): TOML scene files, validated and built into a `Simulation`.
//! - [`flows`]: the discharge curve (`NAME.discharge`) and depth profiles (`NAME.profile`)
//!   of the flow drivers.
//! - [`cg`]: coarse-grained fields (`NAME.stat`, `.vti` + `.pvd`) and the in-run
//!   [`cg::CgOutput`]; [`snapshots`]: `.data` + `.fstat` records as `mercury_cg::Snapshot`s;
//!   [`binary`]: mercury's binary particle file (`.mbin`); [`trajectory`]: extended XYZ and
//!   LAMMPS dump files for VMD and OVITO, and the sink writing them during a run.
//! - [`TrackOutput`] ([`track`]): chosen particles' state every N steps (`NAME.track`).
//! - [`fmt_g`] / [`fmt_exact`]: C++-stream number formatting and exact round-trip
//!   formatting.
//! - [`state_io`]: the hooks' state (scene actions still to come, accumulators, who wrote
//!   the run) as `[name]` sections of the restart file's trailing block, with
//!   [`StateWriter`] / [`StateReader`] for their lines.
//!
//! **Architecture invariant:** this is the only crate that defines file schemas. Errors name
//! the file, the line and the field.

#![deny(missing_docs)]

pub mod binary;
pub mod cg;
mod error;
pub mod flows;
pub mod formats;
mod interaction_io;
pub mod mesh_file;
mod num;
mod output;
mod parse;
mod read;
mod restart;
pub mod scene;
pub mod snapshots;
mod species_io;
pub mod state_io;
pub mod track;
pub mod trajectory;
pub mod vtk;
mod wall_io;
pub mod wall_loads;

pub use error::IoError;
pub use formats::{DATA_COLUMNS_2D, DATA_COLUMNS_3D, DataRecord, EneRecord};
pub use num::{fmt_exact, fmt_g};
pub use output::{FileKind, FileOutput, FileSpec, OutputSettings, write_atomic};
pub use read::{parse_data, parse_ene, read_data, read_ene};
pub use restart::{
    FileLengths, MercuryDpmExtras, RESERVED_SECTIONS, RESTART_LAYOUT, Restart, RestartExtras, RestartSection,
    RestartSource, SectionLine, WRITER, parse_restart, read_restart, write_restart, write_restart_with,
    write_restart_with_lengths,
};
pub use scene::{BuiltScene, Scene, parse_scene, read_scene};
pub use state_io::{StateReader, StateWriter};
pub use track::{TrackOutput, read_track};
pub use trajectory::{TrajectoryFormat, TrajectoryOutput};
pub use vtk::{VtkFormat, VtkOutput};
pub use wall_loads::{WallLoadOutput, read_wall_loads};

/// Reads a whole text file, naming it in the error; a file that is not UTF-8 text is a format
/// error naming the line of the first invalid byte.
pub fn read_text(path: &std::path::Path) -> Result<String, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os("cannot read", path, e))?;
    String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..good].iter().filter(|&&b| b == b'\n').count() + 1;
        IoError::Format {
            path: path.to_path_buf(),
            line,
            field: "text".into(),
            message: format!("not UTF-8 text (byte {} is not; a binary file?)", good + 1),
        }
    })
}
